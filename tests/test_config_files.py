"""The shipped TOML files under player/config/ state, in each key's comment, the unit and range the code declares.

A range is declared once, in code: the parameter dataclass's field (player/config_file.py's `number`, `integer`,
`numbers`) or, for the walk, walk_params.py's specs (which also write walk.toml). A TOML comment restates it for the
reader as `# UNIT, LOW..HIGH: what it means`, and this test keeps the two the same: a range changed on one side only
fails here, naming the file, the key and both ranges.
"""

from __future__ import annotations

import ast
import dataclasses
import math
import operator
import re
from collections.abc import Callable
from typing import Any, NamedTuple

import pytest

from player.config_file import CONFIG_DIR
from player.localization.mcl import MCLParams
from player.localization.my_environment import MEParams
from player.localization.observation_model import ObservationParams
from player.localization.seen_robots import SeenRobotsParams
from player.localization.sloc import SLocParams
from player.localization.srl import SRLParams
from player.motion.walk_params import DEFAULT_PATH, NUMERIC, load_walk_params
from player.planner.params import PlannerParams
from player.vision.lines import LineConfig
from player.vision.objects import ObjectConfig
from player.vision.robots import RobotConfig
from player.vision.vision import RegionConfig


class Range(NamedTuple):
    """A declared range: unit, lowest and highest value."""

    unit: str
    lower: float
    upper: float


def field_ranges(cls: type) -> dict[str, Range]:
    """The ranges a config_file dataclass declares in its fields' metadata (numbers, integers, lists of numbers)."""
    return {
        f.name: Range(f.metadata["unit"], *f.metadata["range"])
        for f in dataclasses.fields(cls)
        if f.metadata.get("kind") in ("number", "integer", "numbers")
    }


def walk_ranges() -> dict[str, Range]:
    return {key: Range(spec.unit, spec.lower, spec.upper) for key, spec in NUMERIC.items()}


#: (file, table; "" for the top level) -> the ranges the code declares for it. Every table of every shipped file is
#: here: grnn.toml's ranges live in player/vision/grnn.py alone and its comments state none, so it has no ranges to
#: compare (and a range written into one of its comments fails, as it would have no declaration to agree with).
DECLARED: dict[tuple[str, str], Callable[[], dict[str, Range]]] = {
    ("mcl.toml", "observation"): lambda: field_ranges(ObservationParams),
    ("mcl.toml", "mcl"): lambda: field_ranges(MCLParams),
    ("mcl.toml", "srl"): lambda: field_ranges(SRLParams),
    ("sloc.toml", "sloc"): lambda: field_ranges(SLocParams),
    ("me.toml", "me"): lambda: field_ranges(MEParams),
    ("me.toml", "robots"): lambda: field_ranges(SeenRobotsParams),
    ("planner.toml", "planner"): lambda: field_ranges(PlannerParams),
    ("vision.toml", "regions"): lambda: field_ranges(RegionConfig),
    ("vision.toml", "lines"): lambda: field_ranges(LineConfig),
    ("vision.toml", "objects"): lambda: field_ranges(ObjectConfig),
    ("vision.toml", "robots"): lambda: field_ranges(RobotConfig),
    ("walk.toml", ""): walk_ranges,
    ("grnn.toml", "grnn"): dict,
}

TABLE = re.compile(r"^\[(\w+)\]")
KEY = re.compile(r"^(\w+)\s*=\s*[^#]*?(?:#\s*(.*))?$")  # our values hold no '#'
RANGE = re.compile(r"^(?P<unit>[^,:]+?), (?P<lower>-?[\w.^/*+-]+?)\.\.(?P<upper>-?[\w.^/*+-]+?)(?=$|[:;,\s(])")
OPERATORS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}


def comments(text: str) -> dict[tuple[str, str], str]:
    """(table, key) -> the comment on that key's line ("" when it has none)."""
    found, table = {}, ""
    for line in text.splitlines():
        if m := TABLE.match(line):
            table = m.group(1)
        elif m := KEY.match(line):
            found[table, m.group(1)] = (m.group(2) or "").strip()
    return found


def value_of(text: str) -> float:
    """The number a comment writes as 0.001, 1e6, -pi, pi/2 or 2^32-1."""

    def evaluate(node: ast.AST) -> float:
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return node.value
        if isinstance(node, ast.Name) and node.id == "pi":
            return math.pi
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -evaluate(node.operand)
        if isinstance(node, ast.BinOp) and type(node.op) in OPERATORS:
            return OPERATORS[type(node.op)](evaluate(node.left), evaluate(node.right))
        raise ValueError(f"not a number: {text!r}")

    return evaluate(ast.parse(text.replace("^", "**"), mode="eval").body)


def stated_range(comment: str) -> Range | None:
    """The `UNIT, LOW..HIGH` a comment begins with, or None."""
    m = RANGE.match(comment)
    return Range(m["unit"], value_of(m["lower"]), value_of(m["upper"])) if m else None


def disagreements(file: str, text: str) -> list[str]:
    """Where the comments of the TOML `text` (the shipped `file`) and the code's declared ranges differ."""
    stated = comments(text)
    tables = {table for table, _ in stated}
    problems = [f"{file}: [{t}] has no entry in DECLARED" for t in sorted(tables) if (file, t) not in DECLARED]
    for (table, key), comment in sorted(stated.items()):
        if (file, table) not in DECLARED:
            continue
        declared = DECLARED[file, table]().get(key)
        where = f"{file}: {f'{table}.' if table else ''}{key}"
        try:
            said = stated_range(comment)
        except ValueError as exc:
            problems.append(f"{where}: {exc}")
            continue
        if declared is None and said is not None:
            problems.append(f"{where}: the comment states {said} but the code declares no range")
        elif declared is not None and said is None:
            problems.append(f"{where}: the comment should begin '{declared.unit}, LOW..HIGH' ({declared}): {comment!r}")
        elif declared is not None and said is not None and not agree(declared, said):
            problems.append(f"{where}: the comment states {said}, the code declares {declared}")
    for (file_, table), ranges in DECLARED.items():
        if file_ == file:
            problems += [f"{file}: {table}.{key}: not in the file" for key in ranges() if (table, key) not in stated]
    return problems


def agree(declared: Range, said: Range) -> bool:
    return declared.unit == said.unit and all(
        math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0) for a, b in zip(declared[1:], said[1:])
    )


def test_every_shipped_comment_states_the_declared_unit_and_range() -> None:
    files = sorted(CONFIG_DIR.glob("*.toml"))
    assert {p.name for p in files} == {file for file, _ in DECLARED}
    problems = [p for path in files for p in disagreements(path.name, path.read_text("utf-8"))]
    assert not problems, "player/config/ comments and the code disagree:\n" + "\n".join(problems)


@pytest.mark.parametrize(
    "line, words",
    [
        ("particles = 1000  # particles, 1..100000", "states Range(unit='particles', lower=1, upper=100000)"),
        ("particles = 1000  # samples, 1..1000000", "states Range(unit='samples'"),
        ("particles = 1000  # 1..1000000: no unit", "should begin 'particles, LOW..HIGH'"),
        ("particles = 1000", "should begin 'particles, LOW..HIGH'"),
        ("seed = 0  # 1, 0..2^31-1", "the code declares Range(unit='1', lower=0, upper=4294967295)"),
        ("seed = 0  # 1, 0..two", "not a number: 'two'"),
        ("jitter_heading = 0.02  # rad, 0..pi", "upper=3.14159"),
    ],
)
def test_a_comment_that_disagrees_is_named(line: str, words: str) -> None:
    text = (CONFIG_DIR / "mcl.toml").read_text("utf-8")
    key = line.split(" ")[0]
    changed = re.sub(rf"^{key} = .*$", line, text, count=1, flags=re.MULTILINE)
    assert changed != text
    problems = disagreements("mcl.toml", changed)
    assert len(problems) == 1 and problems[0].startswith(f"mcl.toml: mcl.{key}: ") and words in problems[0], problems


def test_ranges_in_a_comment_read_as_the_code_writes_them() -> None:
    assert stated_range("rad, -pi..pi/2: a heading") == Range("rad", -math.pi, math.pi / 2)
    assert stated_range("1, 0..2^32-1: a seed") == Range("1", 0, 2**32 - 1)
    assert stated_range("s, 0.01..1e6") == Range("s", 0.01, 1e6)
    assert stated_range("m/s, 0..0.5 (the walk engine's own limit)") == Range("m/s", 0.0, 0.5)
    assert stated_range("Y channel levels (0..255); the table keeps 16") is None
    assert stated_range("true: blend the heading") is None


def test_a_range_stated_where_none_is_declared_and_a_table_without_declaration_are_named() -> None:
    problems = disagreements("grnn.toml", "[grnn]\ncutoff = 3.0  # sigmas, 1..10\n[other]\nx = 1\n")
    assert problems == [
        "grnn.toml: [other] has no entry in DECLARED",
        "grnn.toml: grnn.cutoff: the comment states Range(unit='sigmas', lower=1, upper=10) but the code declares "
        "no range",
    ]


def test_the_shipped_walk_toml_is_what_its_specs_write() -> None:
    """walk.toml is generated (WalkParams.to_toml, what the station's save writes): its comments come from NUMERIC."""
    assert load_walk_params().to_toml() == DEFAULT_PATH.read_text("utf-8")
