"""Reader of MATLAB's .fis text format (Fuzzy Logic Toolbox `readfis`/`writefis`), report Sec. 5.2.

    [System]                      Name, Type ('mamdani' or 'sugeno'), Version, NumInputs, NumOutputs,
                                  NumRules, AndMethod, OrMethod, ImpMethod, AggMethod, DefuzzMethod
    [Input1] ... [InputN]         Name, Range=[lower upper], NumMFs, MF1='name':'type',[params] ...
    [Output1] ... [OutputM]       the same (Sugeno outputs: 'constant' [c] or 'linear' [p1 ... pN c])
    [Rules]                       one line a rule: "i1 i2 ..., o1 o2 ... (weight) : connection"

Rule indices are 1-based MF numbers, 0 for don't care and negative for NOT; the connection is 1 for
AND and 2 for OR; weights are in 0..1. Blank lines and lines starting with % are skipped. A method
left out of [System] takes MATLAB's default for the system type (model.DEFAULT_METHODS). For a
Sugeno system ImpMethod and AggMethod must be known names but do not change the result: MATLAB's
Sugeno inference is always a product with the rule output and a sum.

Anything else is an error: FisError (a ValueError) naming the file and line.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from player.planner.fis import membership
from player.planner.fis.model import (
    AGG_METHODS,
    AND,
    AND_METHODS,
    DEFAULT_METHODS,
    IMP_METHODS,
    MAMDANI,
    MAMDANI_DEFUZZ,
    OR,
    OR_METHODS,
    SUGENO,
    SUGENO_DEFUZZ,
    TYPES,
    FisError,
    FuzzySystem,
    MembershipFunction,
    Rule,
    Variable,
)

SYSTEM_KEYS = ("Name", "Type", "Version", "NumInputs", "NumOutputs", "NumRules", "AndMethod", "OrMethod",
               "ImpMethod", "AggMethod", "DefuzzMethod")
REQUIRED_SYSTEM_KEYS = ("Name", "Type", "NumInputs", "NumOutputs", "NumRules")
VARIABLE_KEYS = ("Name", "Range", "NumMFs")  # plus MF1, MF2, ...
METHOD_CHOICES = {"AndMethod": AND_METHODS, "OrMethod": OR_METHODS, "ImpMethod": IMP_METHODS,
                  "AggMethod": AGG_METHODS}

_SECTION = re.compile(r"^\[\s*([A-Za-z]+)(\d*)\s*\]$")
_MF_KEY = re.compile(r"^MF(\d+)$")
_MF_VALUE = re.compile(r"^'(?P<name>[^']*)'\s*:\s*'(?P<type>[^']*)'\s*,\s*\[(?P<params>[^\]]*)\]$")
_RULE = re.compile(r"^(?P<indices>[^(]*)\((?P<weight>[^)]*)\)\s*:\s*(?P<connection>\S+)$")


class _Section:
    """One [Header] of the file and its Key=value lines (or, for [Rules], its raw lines)."""

    def __init__(self, title: str, line: int) -> None:
        self.title = title
        self.line = line
        self.entries: dict[str, tuple[str, int]] = {}  # key -> (value, line)
        self.rows: list[tuple[str, int]] = []  # [Rules] lines


def load_fis(path: str | Path) -> FuzzySystem:
    """The system in the .fis file at `path`; FisError naming the file (and line) if it is unreadable or wrong."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")  # a byte-order mark some editors write is not text
    except OSError as exc:
        raise FisError(str(path), None, f"cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise FisError(str(path), None, f"is not a text file ({exc.reason})") from None
    return parse_fis(text, source=str(path))


def parse_fis(text: str, source: str = "<fis>") -> FuzzySystem:
    """The system described by .fis `text`; `source` names it in errors (the file name)."""
    sections = _split_sections(text, source)
    if "System" not in sections:
        raise FisError(source, None, "no [System] section")
    system = sections["System"]
    header = _system_header(system, source)
    n_in, n_out, n_rules = header["NumInputs"], header["NumOutputs"], header["NumRules"]
    _check_section_numbers(sections, system, n_in, n_out, source)
    fis_type = header["Type"]
    inputs = tuple(_variable(sections[f"Input{i}"], "input", fis_type, n_in, source) for i in range(1, n_in + 1))
    outputs = tuple(_variable(sections[f"Output{i}"], "output", fis_type, n_in, source)
                    for i in range(1, n_out + 1))
    rules_section = sections.get("Rules")
    rows = rules_section.rows if rules_section else []
    if len(rows) != n_rules:
        line = rows[n_rules][1] if len(rows) > n_rules else system.entries["NumRules"][1]
        raise FisError(source, line, f"NumRules={n_rules} but the [Rules] section has {len(rows)} rule lines")
    rules = tuple(_rule(text_, line, inputs, outputs, fis_type, source) for text_, line in rows)
    return FuzzySystem(
        name=header["Name"], type=fis_type, inputs=inputs, outputs=outputs, rules=rules,
        and_method=header["AndMethod"], or_method=header["OrMethod"], imp_method=header["ImpMethod"],
        agg_method=header["AggMethod"], defuzz_method=header["DefuzzMethod"], version=header["Version"],
        source=source,
    )


def _split_sections(text: str, source: str) -> dict[str, _Section]:
    sections: dict[str, _Section] = {}
    current: _Section | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("%"):
            continue
        match = _SECTION.match(line)
        if match:
            title = match.group(1) + match.group(2)
            if match.group(1) not in ("System", "Input", "Output", "Rules") or (
                bool(match.group(2)) != (match.group(1) in ("Input", "Output"))
            ):
                raise FisError(source, number, f"unknown section {line}; sections: [System], [Input1].., "
                                               "[Output1].., [Rules]")
            if title in sections:
                raise FisError(source, number, f"second {line} section (the first is on line {sections[title].line})")
            current = sections[title] = _Section(title, number)
            continue
        if current is None:
            raise FisError(source, number, f"{line[:40]!r} is outside any section (the file starts with [System])")
        if current.title == "Rules":
            current.rows.append((line, number))
            continue
        key, eq, value = line.partition("=")
        key, value = key.strip(), value.strip()
        if not eq or not key:
            raise FisError(source, number, f"expected Key=value in [{current.title}], got {line[:40]!r}")
        known = SYSTEM_KEYS if current.title == "System" else VARIABLE_KEYS
        if key not in known and not (current.title != "System" and _MF_KEY.match(key)):
            names = ", ".join(known) + ("" if current.title == "System" else ", MF1, MF2, ...")
            raise FisError(source, number, f"unknown key {key!r} in [{current.title}]; keys: {names}")
        if key in current.entries:
            raise FisError(source, number, f"{key} given twice in [{current.title}] (also line "
                                           f"{current.entries[key][1]})")
        current.entries[key] = (value, number)
    return sections


def _system_header(system: _Section, source: str) -> dict:
    entries = system.entries
    for key in REQUIRED_SYSTEM_KEYS:
        if key not in entries:
            raise FisError(source, system.line, f"[System] has no {key}")
    header: dict = {"Name": _text(entries["Name"], source), "Version": "2.0"}
    if "Version" in entries:
        header["Version"] = _text(entries["Version"], source)
    fis_type = _text(entries["Type"], source).lower()
    if fis_type not in TYPES:
        raise FisError(source, entries["Type"][1], f"Type must be one of {', '.join(TYPES)}, got {fis_type!r}")
    header["Type"] = fis_type
    header["NumInputs"] = _integer(entries["NumInputs"], "NumInputs", 1, source)
    header["NumOutputs"] = _integer(entries["NumOutputs"], "NumOutputs", 1, source)
    header["NumRules"] = _integer(entries["NumRules"], "NumRules", 0, source)
    defuzz_choices = MAMDANI_DEFUZZ if fis_type == MAMDANI else SUGENO_DEFUZZ
    for key, choices in (*METHOD_CHOICES.items(), ("DefuzzMethod", defuzz_choices)):
        if key not in entries:
            header[key] = DEFAULT_METHODS[fis_type][key]
            continue
        value = _text(entries[key], source).lower()
        if value not in choices:
            raise FisError(source, entries[key][1], f"{key} of a {fis_type} system must be one of "
                                                    f"{', '.join(choices)}, got {value!r}")
        header[key] = value
    return header


def _check_section_numbers(sections: dict[str, _Section], system: _Section, n_in: int, n_out: int,
                           source: str) -> None:
    for kind, count, key in (("Input", n_in, "NumInputs"), ("Output", n_out, "NumOutputs")):
        for title, section in sections.items():
            if title.startswith(kind) and not 1 <= int(title[len(kind):]) <= count:
                raise FisError(source, section.line, f"[{title}] but {key}={count}")
        for i in range(1, count + 1):
            if f"{kind}{i}" not in sections:
                raise FisError(source, system.entries[key][1], f"{key}={count} but there is no [{kind}{i}] section")


def _variable(section: _Section, kind: str, fis_type: str, n_inputs: int, source: str) -> Variable:
    entries = section.entries
    for key in VARIABLE_KEYS:
        if key not in entries:
            raise FisError(source, section.line, f"[{section.title}] has no {key}")
    name = _text(entries["Name"], source)
    lower_upper = _numbers(entries["Range"], "Range", source)
    if len(lower_upper) != 2 or not lower_upper[0] < lower_upper[1]:
        raise FisError(source, entries["Range"][1], f"Range must be [lower upper] with lower < upper, got "
                                                    f"[{entries['Range'][0]}]")
    count = _integer(entries["NumMFs"], "NumMFs", 0, source)
    numbered = {int(m.group(1)): v for k, v in entries.items() if (m := _MF_KEY.match(k))}
    for index, (_, line) in numbered.items():
        if not 1 <= index <= count:
            raise FisError(source, line, f"MF{index} in [{section.title}] but NumMFs={count}")
    if len(numbered) != count:
        missing = min(set(range(1, count + 1)) - set(numbered))
        raise FisError(source, entries["NumMFs"][1], f"NumMFs={count} but [{section.title}] has no MF{missing}")
    sugeno_output = fis_type == SUGENO and kind == "output"
    mfs = tuple(_membership(numbered[i], section.title, sugeno_output, n_inputs, source) for i in range(1, count + 1))
    return Variable(name=name, range=(lower_upper[0], lower_upper[1]), mfs=mfs, line=section.line)


def _membership(entry: tuple[str, int], title: str, sugeno_output: bool, n_inputs: int,
                source: str) -> MembershipFunction:
    value, line = entry
    match = _MF_VALUE.match(value)
    if not match:
        raise FisError(source, line, f"expected MFn='name':'type',[parameters], got {value[:60]!r}")
    name, mf_type = match.group("name"), match.group("type")
    params = _numbers((match.group("params"), line), f"parameters of MF {name!r}", source)
    if sugeno_output:
        if mf_type not in membership.SUGENO_OUTPUTS:
            raise FisError(source, line, f"a Sugeno output MF must be constant or linear, got {mf_type!r}")
        expected, names = (1, "[c]") if mf_type == "constant" else (n_inputs + 1, f"[p1 .. p{n_inputs} c]")
        check = None
    else:
        if mf_type not in membership.SHAPES:
            extra = " (constant and linear are for Sugeno outputs only)" if mf_type in membership.SUGENO_OUTPUTS else ""
            raise FisError(source, line, f"unknown MF type {mf_type!r} in [{title}]{extra}; types: "
                                         f"{', '.join(membership.SHAPES)}")
        spec = membership.SHAPES[mf_type]
        expected, names, check = spec.num_params, spec.names, spec.check
    if len(params) != expected:
        raise FisError(source, line, f"{mf_type} takes {expected} parameters {names}, MF {name!r} has {len(params)}")
    problem = check(params) if check else None
    if problem:
        raise FisError(source, line, f"{mf_type} MF {name!r} {list(params)}: {problem}")
    return MembershipFunction(name=name, type=mf_type, params=params, line=line)


def _rule(text: str, line: int, inputs: tuple[Variable, ...], outputs: tuple[Variable, ...], fis_type: str,
          source: str) -> Rule:
    match = _RULE.match(text)
    if not match:
        raise FisError(source, line, f"expected a rule like '1 2, 1 (1) : 1', got {text[:60]!r}")
    head, comma, tail = match.group("indices").partition(",")
    n_in, n_out = len(inputs), len(outputs)
    if comma:
        ante_tokens, cons_tokens = head.split(), tail.replace(",", " ").split()
    else:  # old files: all indices in one list
        tokens = head.split()
        ante_tokens, cons_tokens = tokens[:n_in], tokens[n_in:]
    if len(ante_tokens) != n_in or len(cons_tokens) != n_out:
        raise FisError(source, line, f"a rule needs {n_in} input and {n_out} output indices, this one has "
                                     f"{len(ante_tokens)} and {len(cons_tokens)}")
    antecedent = tuple(_index_token(t, line, source) for t in ante_tokens)
    consequent = tuple(_index_token(t, line, source) for t in cons_tokens)
    for indices, variables, kind in ((antecedent, inputs, "input"), (consequent, outputs, "output")):
        for index, variable in zip(indices, variables):
            if abs(index) > len(variable.mfs):
                raise FisError(source, line, f"rule refers to MF {abs(index)} of {kind} {variable.name!r}, which "
                                             f"has {len(variable.mfs)}")
    if fis_type == SUGENO and any(c < 0 for c in consequent):
        raise FisError(source, line, "a Sugeno rule cannot negate its output (NOT of a constant or linear output)")
    weight = _float_token(match.group("weight").strip(), "rule weight", line, source)
    if not 0.0 <= weight <= 1.0:
        raise FisError(source, line, f"rule weight must be in 0..1, got {weight:g}")
    connection_text = match.group("connection")
    connection = _index_token(connection_text, line, source)
    if connection not in (AND, OR):
        raise FisError(source, line, f"rule connection must be 1 (AND) or 2 (OR), got {connection_text!r}")
    return Rule(antecedent=antecedent, consequent=consequent, weight=weight, connection=connection, line=line)


def _text(entry: tuple[str, int], source: str) -> str:
    """A quoted 'value' (quotes optional)."""
    value, line = entry
    if len(value) >= 2 and value[0] == value[-1] == "'":
        return value[1:-1]
    if "'" in value:
        raise FisError(source, line, f"unbalanced quotes in {value!r}")
    return value


def _integer(entry: tuple[str, int], key: str, lowest: int, source: str) -> int:
    value, line = entry
    number = _float_token(value, key, line, source)
    if number != int(number) or number < lowest:
        raise FisError(source, line, f"{key} must be a whole number >= {lowest}, got {value!r}")
    return int(number)


def _numbers(entry: tuple[str, int], what: str, source: str) -> tuple[float, ...]:
    """A MATLAB vector '[1 2.5 -3]' (brackets optional, spaces or commas between)."""
    value, line = entry
    inner = value.strip()
    if inner.startswith("[") and inner.endswith("]"):
        inner = inner[1:-1]
    return tuple(_float_token(token, what, line, source) for token in inner.replace(",", " ").split())


def _float_token(token: str, what: str, line: int, source: str) -> float:
    try:
        number = float(token)
    except ValueError:
        raise FisError(source, line, f"{what}: {token!r} is not a number") from None
    if not math.isfinite(number):
        raise FisError(source, line, f"{what}: {token!r} is not a finite number")
    return number


def _index_token(token: str, line: int, source: str) -> int:
    number = _float_token(token, "rule index", line, source)
    if number != int(number):
        raise FisError(source, line, f"rule index {token!r} is not a whole number")
    return int(number)
