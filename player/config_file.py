"""Module parameters from TOML files under player/config/: declared once, validated, errors naming file and key.

A module declares its parameters as a frozen dataclass whose fields carry their range and unit
(`number`, `integer`, `choice`, `flag`, `numbers`) and calls `check(self)` in `__post_init__`, so a copy made
with `dataclasses.replace` (the `set` command) is checked too. `load(cls, path, table)` reads one
table of a TOML file into it: an unknown key, a value of the wrong type or out of its range, a
missing table or a file that does not parse raises ConfigError naming the file and the key. Keys
left out take the dataclass's defaults, so a file lists only what it changes (the shipped files
list every key, with units and ranges as comments; the range is declared here, in the field, and
tests/test_config_files.py checks that each comment states the same).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, TypeVar

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

CONFIG_DIR = Path(__file__).resolve().parent / "config"
C = TypeVar("C")


class ConfigError(ValueError):
    """A parameter (or its file) is bad; the message names where (file or class) and the key."""

    def __init__(self, source: str, key: str, text: str) -> None:
        super().__init__(f"{source}: {key}: {text}")
        self.source = source
        self.key = key
        self.text = text


def number(default: float, lower: float, upper: float, unit: str) -> Any:
    """A float parameter in lower..upper (unit for messages); ints are taken as floats."""
    return dataclasses.field(default=default, metadata={"kind": "number", "range": (lower, upper), "unit": unit})


def integer(default: int, lower: int, upper: int, unit: str) -> Any:
    """An int parameter in lower..upper."""
    return dataclasses.field(default=default, metadata={"kind": "integer", "range": (lower, upper), "unit": unit})


def choice(default: str, choices: tuple[str, ...]) -> Any:
    """A text parameter, one of `choices`."""
    return dataclasses.field(default=default, metadata={"kind": "choice", "choices": choices})


def flag(default: bool) -> Any:
    """A true/false parameter."""
    return dataclasses.field(default=default, metadata={"kind": "flag"})


def numbers(default: tuple[float, ...], lower: float, upper: float, unit: str, min_length: int = 1) -> Any:
    """A tuple of floats, each in lower..upper, at least `min_length` of them (a TOML array)."""
    meta = {"kind": "numbers", "range": (lower, upper), "unit": unit, "min_length": min_length}
    return dataclasses.field(default=default, metadata=meta)


def check(obj: Any) -> None:
    """Validate and normalise every declared field of the dataclass instance `obj` (call from __post_init__)."""
    where = type(obj).__name__
    for f in dataclasses.fields(obj):
        kind = f.metadata.get("kind")
        if kind is None:
            continue
        value = getattr(obj, f.name)
        object.__setattr__(obj, f.name, _checked(where, f.name, value, f.metadata))


def _checked(where: str, key: str, value: Any, meta: Any) -> Any:
    kind = meta["kind"]
    if kind == "choice":
        if value not in meta["choices"]:
            raise ConfigError(where, key, f"must be one of {', '.join(meta['choices'])}, got {value!r}")
        return value
    if kind == "flag":
        if not isinstance(value, bool):
            raise ConfigError(where, key, f"must be true or false, got {value!r}")
        return value
    if kind == "numbers":
        if not isinstance(value, (tuple, list)) or len(value) < meta["min_length"]:
            raise ConfigError(where, key, f"must be a list of at least {meta['min_length']} numbers, got {value!r}")
        return tuple(_number(where, f"{key}[{i}]", v, meta) for i, v in enumerate(value))
    if kind == "integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(where, key, f"must be an integer ({meta['unit']}), got {value!r}")
        lo, hi = meta["range"]
        if not lo <= value <= hi:
            raise ConfigError(where, key, f"must be in {lo}..{hi} {meta['unit']}, got {value}")
        return value
    return _number(where, key, value, meta)


def _number(where: str, key: str, value: Any, meta: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(where, key, f"must be a finite number ({meta['unit']}), got {value!r}")
    lo, hi = meta["range"]
    if not lo <= value <= hi:
        raise ConfigError(where, key, f"must be in {lo:g}..{hi:g} {meta['unit']}, got {value:g}")
    return float(value)


def read_toml(path: str | Path) -> dict[str, Any]:
    """The parsed TOML file; ConfigError naming the file if it cannot be read or parsed."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(str(path), "(file)", f"cannot be read: {exc.strerror or exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "(syntax)", str(exc)) from None


def from_table(cls: type[C], data: dict[str, Any], source: str, table: str) -> C:
    """An instance of dataclass `cls` from the TOML table `data[table]`; errors name `source` and table.key."""
    section = data.get(table)
    if not isinstance(section, dict):
        raise ConfigError(source, f"[{table}]", "missing table")
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    for key in section:
        if key not in names:
            raise ConfigError(source, f"{table}.{key}", f"unknown parameter; parameters: {', '.join(names)}")
    try:
        return cls(**section)
    except ConfigError as exc:
        raise ConfigError(source, f"{table}.{exc.key}", exc.text) from None


def load(cls: type[C], path: str | Path, table: str) -> C:
    """Read table `table` of the TOML file at `path` into dataclass `cls` (see the module docstring)."""
    return from_table(cls, read_toml(path), str(path), table)
