"""The ES init file (report Sec. 6.5): the engine's settings, one field per line, in the report's order.

The printed list has no offspring count; "number of all parents in one population" is mu, so our
file names lambda too, right after mu (READING-GUIDE erratum 11). The fields:

    parameters      number of parameters (genes), n
    mu              number of all parents in one population
    lambda          number of offspring per generation (erratum 11)
    rho             number of parents used for cross over
    neighbourhood   neighbourhood used to find parents for cross over (ranks, see es.py)
    tau_i           tau_i value (individual learning rate)
    tau_o           tau_o value (overall learning rate)
    best            number of overall best individuals stored
    generations     maximum generation number
    base            base genes (n numbers)
    max             maximum value of genes (n numbers)
    min             minimum value of genes (n numbers)
    sigma_min       minimum sigma (n numbers, or one for every gene)
    sigma_max       maximum sigma (n numbers, or one for every gene)

then, optionally and in any order, `names` (n gene names; a walk training needs the walk engine's
names, e.g. pStep fLocH ...), `selection` (comma or plus) and `initial` (uniform or base).

A line is `[name:] value...  [# comment]`; blank lines and comments are skipped. The name is
optional for the report's fields (they are known by their place) but, when given, must be the
field's. Every error names the file, the line and the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from station.training.es import ESConfig, ESConfigError

#: The report's fields in its order, lambda after mu (erratum 11): (name, kind).
FIELDS: tuple[tuple[str, str], ...] = (
    ("parameters", "int"),
    ("mu", "int"),
    ("lambda", "int"),
    ("rho", "int"),
    ("neighbourhood", "int"),
    ("tau_i", "float"),
    ("tau_o", "float"),
    ("best", "int"),
    ("generations", "int"),
    ("base", "vector"),
    ("max", "vector"),
    ("min", "vector"),
    ("sigma_min", "sigmas"),
    ("sigma_max", "sigmas"),
)
OPTIONAL = ("names", "selection", "initial")
ALIASES = {"neighborhood": "neighbourhood", "lam": "lambda"}
#: init-file field -> ESConfig field
_CONFIG_KEY = {
    "parameters": "n_params",
    "lambda": "lam",
    "best": "n_best",
    "generations": "max_generations",
    "max": "upper",
    "min": "lower",
}


class InitFileError(ValueError):
    """A line of an init file is wrong; the message names the file, the line and the field."""

    def __init__(self, source: str, line: int, key: str, text: str) -> None:
        where = f"{source}:{line}" if line else source
        super().__init__(f"{where}: {key}: {text}")
        self.source = source
        self.line = line
        self.key = key


@dataclass(frozen=True)
class _Line:
    number: int
    key: str | None
    words: tuple[str, ...]


def load_init_file(path: str | Path) -> ESConfig:
    """Read and check an init file; InitFileError names the line of any problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InitFileError(
            str(path), 0, "(file)", f"cannot be read: {getattr(exc, 'strerror', None) or exc}"
        ) from None
    return parse_init_file(text, str(path))


def parse_init_file(text: str, source: str = "init file") -> ESConfig:
    """The ESConfig an init file's text describes; `source` names it in errors."""
    lines = _lines(text, source)
    values: dict[str, object] = {}
    where: dict[str, int] = {}
    n = 0
    for i, (name, kind) in enumerate(FIELDS):
        if i >= len(lines):
            last = lines[-1].number if lines else 0
            raise InitFileError(source, last, name, f"missing (the file ends after line {last}; fields: {_order()})")
        line = lines[i]
        if line.key is not None and line.key != name:
            raise InitFileError(
                source, line.number, line.key, f"expected field {name!r} here (fields in order: {_order()})"
            )
        values[name] = _value(line, name, kind, n, source)
        where[name] = line.number
        if name == "parameters":
            n = int(values[name])  # type: ignore[call-overload]
    for line in lines[len(FIELDS) :]:
        if line.key is None:
            raise InitFileError(
                source, line.number, "(extra)", f"unexpected line after the fields; optional: {', '.join(OPTIONAL)}"
            )
        if line.key not in OPTIONAL:
            raise InitFileError(source, line.number, line.key, f"unknown field; optional fields: {', '.join(OPTIONAL)}")
        if line.key in values:
            raise InitFileError(source, line.number, line.key, f"given twice (first on line {where[line.key]})")
        if line.key == "names":
            if len(line.words) != n:
                raise InitFileError(source, line.number, "names", f"expected {n} names, got {len(line.words)}")
            values["names"] = line.words
        else:
            if len(line.words) != 1:
                raise InitFileError(source, line.number, line.key, f"expected one word, got {len(line.words)}")
            values[line.key] = line.words[0]
        where[line.key] = line.number
    config = {_CONFIG_KEY.get(k, k): v for k, v in values.items()}
    try:
        return ESConfig(**config)  # type: ignore[arg-type]
    except ESConfigError as exc:
        key = {v: k for k, v in _CONFIG_KEY.items()}.get(exc.key, exc.key)
        line_no = where.get(key, where.get("sigma_max" if key == "sigma_min" else key, 0))
        raise InitFileError(source, line_no, key, str(exc).split(": ", 1)[1]) from None


def _order() -> str:
    return ", ".join(name for name, _ in FIELDS)


def _lines(text: str, source: str) -> list[_Line]:
    out = []
    for number, raw in enumerate(text.splitlines(), start=1):
        body = raw.split("#", 1)[0].strip()
        if not body:
            continue
        key: str | None = None
        head, sep, rest = body.partition(":")
        if sep:
            key = ALIASES.get(head.strip().lower(), head.strip().lower())
            if not key or " " in key:
                raise InitFileError(source, number, head.strip() or "(name)", "a field name is one word before ':'")
            body = rest.strip()
        words = tuple(body.split())
        if not words:
            raise InitFileError(source, number, key or "(value)", "no value")
        out.append(_Line(number, key, words))
    return out


def _value(line: _Line, name: str, kind: str, n: int, source: str) -> object:
    words = line.words
    if kind in ("int", "float"):
        if len(words) != 1:
            raise InitFileError(source, line.number, name, f"expected one number, got {len(words)} values")
        return _number(words[0], kind == "int", line.number, name, source)
    numbers = tuple(_number(w, False, line.number, name, source) for w in words)
    if kind == "sigmas" and len(numbers) == 1:
        return numbers * n
    if len(numbers) != n:
        allowed = f"{n} numbers (one per parameter)" + (" or one for all" if kind == "sigmas" else "")
        raise InitFileError(source, line.number, name, f"expected {allowed}, got {len(numbers)}")
    return numbers


def _number(word: str, integer: bool, number: int, name: str, source: str) -> float | int:
    try:
        value = float(word)
    except ValueError:
        raise InitFileError(source, number, name, f"{word!r} is not a number") from None
    if not math.isfinite(value):
        raise InitFileError(source, number, name, f"{word!r} is not a finite number")
    if integer:
        if value != int(value) or "." in word and not word.endswith(".0"):
            raise InitFileError(source, number, name, f"{word!r} is not a whole number")
        return int(value)
    return value


def format_init_file(config: ESConfig, comment: str = "") -> str:
    """The text of an init file describing `config` (with each field's name)."""

    def fmt(v: object) -> str:
        return " ".join(repr(x) for x in v) if isinstance(v, tuple) else repr(v)  # shortest exact decimals

    lines = [f"# {line}" for line in comment.splitlines()] if comment else []
    plain = {k: getattr(config, _CONFIG_KEY.get(k, k)) for k, _ in FIELDS}
    width = max(len(k) for k, _ in FIELDS) + 1
    lines += [f"{k + ':':<{width}} {fmt(v)}" for k, v in plain.items()]
    if config.names:
        lines.append(f"{'names:':<{width}} {' '.join(config.names)}")
    lines.append(f"{'selection:':<{width}} {config.selection}")
    lines.append(f"{'initial:':<{width}} {config.initial}")
    return "\n".join(lines) + "\n"
