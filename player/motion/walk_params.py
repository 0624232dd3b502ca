"""The walk engine's parameters (report Sec. 6.5) and their file, player/config/walk.toml.

The 11 parameters of the report keep its names (pStep, fLocH, ...); the gait and locus are chosen in
the same file, with the speed and acceleration limits and the odometry calibration. Every value is
checked against its range; an error names the file and the key.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from player.config_file import ConfigError
from player.motion.gaits import GAITS
from player.motion.loci import LOCI

DEFAULT_PATH = Path(__file__).resolve().parent.parent / "config" / "walk.toml"


@dataclass(frozen=True)
class ParameterSpec:
    """One numeric parameter: unit, allowed range, whether it is an integer, and what it means."""

    unit: str
    lower: float
    upper: float
    text: str
    integer: bool = False


#: The 11 parameters of Sec. 6.5, in the report's order.
REPORT_PARAMETERS: dict[str, ParameterSpec] = {
    "pStep": ParameterSpec("frames", 16, 120, "8 ms motion frames in one full step cycle", integer=True),
    "fLocH": ParameterSpec("m", 0.004, 0.04, "height radius of the front legs' locus"),
    "fLocDH": ParameterSpec("m", 0.0, 0.035, "front locus: ellipse centre above the ground (hermite)"),
    "bLocH": ParameterSpec("m", 0.004, 0.04, "height radius of the rear legs' locus"),
    "bLocDH": ParameterSpec("m", 0.0, 0.035, "rear locus: ellipse centre above the ground (hermite)"),
    "hF": ParameterSpec("m", 0.07, 0.13, "height of the front shoulders (rotator axes) above the ground"),
    "hB": ParameterSpec("m", 0.08, 0.14, "height of the rear hips (rotator axes) above the ground"),
    "fs0": ParameterSpec("m", -0.01, 0.04, "front paws outwards of their shoulders"),
    "ff0": ParameterSpec("m", -0.04, 0.06, "front paws ahead of their shoulders"),
    "bs0": ParameterSpec("m", -0.01, 0.04, "rear paws outwards of their hips"),
    "bf0": ParameterSpec("m", -0.06, 0.04, "rear paws ahead of their hips"),
}

#: Limits of the requests the engine follows, and the odometry calibration.
OTHER_PARAMETERS: dict[str, ParameterSpec] = {
    "max_forward": ParameterSpec("m/s", 0.0, 0.5, "fastest forward/backward request followed"),
    "max_left": ParameterSpec("m/s", 0.0, 0.4, "fastest sideways request followed"),
    "max_turn": ParameterSpec("rad/s", 0.0, 4.0, "fastest turn request followed"),
    "accel_forward": ParameterSpec("m/s^2", 0.05, 5.0, "how fast the executed forward speed follows the request"),
    "accel_left": ParameterSpec("m/s^2", 0.05, 5.0, "how fast the executed sideways speed follows the request"),
    "accel_turn": ParameterSpec("rad/s^2", 0.1, 20.0, "how fast the executed turn rate follows the request"),
    "odometry_forward": ParameterSpec("1", 0.2, 2.0, "measured / executed forward distance (calibration)"),
    "odometry_backward": ParameterSpec("1", 0.2, 2.0, "measured / executed backward distance (calibration)"),
    "odometry_left": ParameterSpec("1", 0.2, 2.0, "measured / executed sideways distance (calibration)"),
    "odometry_turn": ParameterSpec("1", 0.2, 2.0, "measured / executed turn angle (calibration)"),
    "odometry_left_turn": ParameterSpec("rad/m", -5.0, 5.0, "turn measured per metre of executed leftward walk"),
    "odometry_forward_speed": ParameterSpec(
        "s/m", -5.0, 5.0, "change of odometry_forward per m/s of executed forward speed (calibration)"
    ),
    "odometry_backward_speed": ParameterSpec(
        "s/m", -5.0, 5.0, "change of odometry_backward per m/s of executed backward speed (calibration)"
    ),
    "odometry_creep": ParameterSpec(
        "m/s", -0.1, 0.1, "forward drift while stepping, whatever the request (calibration)"
    ),
    "odometry_turn_forward": ParameterSpec(
        "s/m", -5.0, 5.0, "change of odometry_turn per m/s of executed forward or backward speed (calibration)"
    ),
    "odometry_turn_left": ParameterSpec(
        "s/m", -5.0, 5.0, "change of odometry_turn per m/s of executed sideways speed (calibration)"
    ),
}

NUMERIC: dict[str, ParameterSpec] = {**REPORT_PARAMETERS, **OTHER_PARAMETERS}
CHOICES: dict[str, tuple[str, ...]] = {"gait": tuple(GAITS), "locus": LOCI}


class WalkConfigError(ConfigError):
    """A walk parameter is missing, unknown or out of range; the message names the file and key."""


@dataclass(frozen=True)
class WalkParams:
    """Validated walk parameters; SI units (see REPORT_PARAMETERS and OTHER_PARAMETERS)."""

    gait: str
    locus: str
    pStep: int  # noqa: N815 (the report's names)
    fLocH: float  # noqa: N815
    fLocDH: float  # noqa: N815
    bLocH: float  # noqa: N815
    bLocDH: float  # noqa: N815
    hF: float  # noqa: N815
    hB: float  # noqa: N815
    fs0: float
    ff0: float
    bs0: float
    bf0: float
    max_forward: float
    max_left: float
    max_turn: float
    accel_forward: float
    accel_left: float
    accel_turn: float
    odometry_forward: float
    odometry_backward: float
    odometry_left: float
    odometry_turn: float
    odometry_left_turn: float
    odometry_forward_speed: float
    odometry_backward_speed: float
    odometry_creep: float
    odometry_turn_forward: float
    odometry_turn_left: float
    source: str = dataclasses.field(default="walk parameters", compare=False)  # where they came from, for errors

    def __post_init__(self) -> None:
        for key, choices in CHOICES.items():
            value = getattr(self, key)
            if value not in choices:
                raise WalkConfigError(self.source, key, f"must be one of {', '.join(choices)}, got {value!r}")
        for key, spec in NUMERIC.items():
            value = getattr(self, key)
            number_kind = "an integer" if spec.integer else "a number"
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise WalkConfigError(self.source, key, f"must be {number_kind} ({spec.unit}), got {value!r}")
            if spec.integer and value != int(value):
                raise WalkConfigError(self.source, key, f"must be an integer ({spec.unit}), got {value!r}")
            if not spec.lower <= value <= spec.upper:
                raise WalkConfigError(
                    self.source, key, f"must be in {spec.lower:g}..{spec.upper:g} {spec.unit}, got {value:g}"
                )
            object.__setattr__(self, key, int(value) if spec.integer else float(value))
        for height, dh in (("fLocH", "fLocDH"), ("bLocH", "bLocDH")):
            if getattr(self, dh) > 0.9 * getattr(self, height):
                raise WalkConfigError(
                    self.source, dh, f"must be at most 0.9 x {height} (the ellipse must rise above the ground)"
                )

    # --- views ---------------------------------------------------------------------

    def values(self) -> dict[str, Any]:
        """Every parameter by name (gait, locus, then the numbers), without `source`."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "source"}

    def replace(self, source: str | None = None, **changes: Any) -> WalkParams:
        """A copy with some parameters changed (validated); unknown names raise WalkConfigError."""
        for key in changes:
            if key not in self.values():
                raise WalkConfigError(
                    source or self.source, key, f"unknown parameter; parameters: {', '.join(self.values())}"
                )
        return dataclasses.replace(self, source=source or self.source, **changes)

    def to_toml(self) -> str:
        """The parameters as a walk.toml file (with units and ranges as comments)."""
        lines = [
            "# Walk engine parameters (report Sec. 6.5), SI units. Loaded by player/motion/walk_params.py;",
            "# every value is checked against the range in its comment.",
            "",
        ]
        for key, choices in CHOICES.items():
            lines.append(f'{key} = "{getattr(self, key)}"  # one of {", ".join(choices)}')
        lines.append("")
        lines.append("# The report's 11 parameters.")
        for key, spec in REPORT_PARAMETERS.items():
            lines.append(_toml_line(key, getattr(self, key), spec))
        lines.append("")
        lines.append("# Request limits, and the odometry calibration (tests/bench/calibrate_odometry.py measures it).")
        for key, spec in OTHER_PARAMETERS.items():
            lines.append(_toml_line(key, getattr(self, key), spec))
        return "\n".join(lines) + "\n"


def _toml_line(key: str, value: float, spec: ParameterSpec) -> str:
    text = str(int(value)) if spec.integer else repr(round(float(value), 6))
    return f"{key} = {text}  # {spec.unit}, {spec.lower:g}..{spec.upper:g}: {spec.text}"


def load_walk_params(path: str | Path = DEFAULT_PATH) -> WalkParams:
    """Read and validate a walk.toml; WalkConfigError names the file and key of any problem."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise WalkConfigError(source, "(file)", f"cannot be read: {exc.strerror or exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise WalkConfigError(source, "(syntax)", str(exc)) from None
    return params_from_mapping(data, source)


def params_from_mapping(data: dict[str, Any], source: str) -> WalkParams:
    """WalkParams from a plain map with every parameter; names the missing or unknown key."""
    names = [f.name for f in dataclasses.fields(WalkParams) if f.name != "source"]
    for key in data:
        if key not in names:
            raise WalkConfigError(source, key, f"unknown parameter; parameters: {', '.join(names)}")
    for key in names:
        if key not in data:
            raise WalkConfigError(source, key, "missing")
    return WalkParams(source=source, **data)


def save_walk_params(params: WalkParams, path: str | Path) -> Path:
    """Write `params` as a walk.toml at `path` (its folder must exist); returns the path written."""
    path = Path(path)
    if path.suffix != ".toml":
        raise WalkConfigError(str(path), "(file)", "must end in .toml")
    try:
        path.write_text(params.to_toml(), encoding="utf-8")
    except OSError as exc:
        raise WalkConfigError(str(path), "(file)", f"cannot be written: {exc.strerror or exc}") from None
    return path
