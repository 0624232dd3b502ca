"""The motion engine's player commands: walk, walk parameters and special actions (registered by the Core).

walk {forward, left, turn}      drive the walk from the station (m/s, m/s, rad/s CCW) until release_motion
release_motion                  give walking and special actions back to the planner
special_action {name}           play a special action now (then hold its end) until release_motion
list_actions                    the special actions' names
set_walk_params {key: value}    change walk parameters (validated; the rest stay)
get_walk_params                 the parameters in use, with units and ranges
reset_walk_params               back to the parameters loaded at start
save_walk_params {path?}        write the parameters in use as a walk.toml (default: the file loaded at start)
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from player.motion.walk_params import CHOICES, NUMERIC, WalkConfigError, save_walk_params

if TYPE_CHECKING:
    from player.commands import CommandTable
    from player.motion.manager import MotionManager


def _number(name: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number of {unit}, got {value!r}")
    return float(value)


class MotionCommands:
    """The handlers, bound to one MotionManager."""

    def __init__(self, motion: MotionManager) -> None:
        self.motion = motion

    def register(self, table: CommandTable) -> None:
        """Add every motion command to the player's command table."""
        for name in (
            "walk",
            "release_motion",
            "special_action",
            "list_actions",
            "set_walk_params",
            "get_walk_params",
            "reset_walk_params",
            "save_walk_params",
        ):
            table.add(name, getattr(self, name))

    def walk(self, forward: float = 0.0, left: float = 0.0, turn: float = 0.0) -> tuple[str, Any]:
        """Walk at forward (m/s), left (m/s), turn (rad/s, counter-clockwise); 0, 0, 0 stops (and stands)."""
        f, lt, t = _number("forward", forward, "m/s"), _number("left", left, "m/s"), _number("turn", turn, "rad/s")
        p = self.motion.params
        for key, value, limit, unit in (
            ("forward", f, p.max_forward, "m/s"),
            ("left", lt, p.max_left, "m/s"),
            ("turn", t, p.max_turn, "rad/s"),
        ):
            if abs(value) > limit + 1e-9:
                raise ValueError(f"{key} {value:g} {unit} is beyond the walk's limit of +/-{limit:g} {unit}")
        self.motion.drive(f, lt, t)
        return f"walking forward {f:.3f} m/s, left {lt:.3f} m/s, turn {t:.3f} rad/s", None

    def release_motion(self) -> tuple[str, Any]:
        """The planner walks and chooses special actions again."""
        self.motion.release()
        return "motion back with the planner", None

    def special_action(self, name: str = "") -> tuple[str, Any]:
        """Play special action `name` now."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"name must be one of {', '.join(self.motion.action_names)}, got {name!r}")
        self.motion.play(name)
        return f"playing {name} ({self.motion.actions[name].duration:.2f} s)", None

    def list_actions(self) -> tuple[str, Any]:
        """The special actions by name, with their durations (s)."""
        actions = self.motion.actions
        return ", ".join(actions), {name: a.duration for name, a in actions.items()}

    def set_walk_params(self, **changes: Any) -> tuple[str, Any]:
        """Change some walk parameters (by the report's names; see get_walk_params)."""
        if not changes:
            raise ValueError("name at least one parameter, e.g. set_walk_params pStep=40")
        try:
            params = self.motion.params.replace(source="set_walk_params", **changes)
        except WalkConfigError as exc:
            raise ValueError(f"{exc.key}: {str(exc).split(': ', 2)[-1]}") from None
        reach = self.motion.set_params(params)
        text = "walk parameters: " + ", ".join(f"{k}={v}" for k, v in changes.items())
        return text + (f" ({reach})" if reach else ""), params.values()

    def get_walk_params(self) -> tuple[str, Any]:
        """The parameters in use, their units and ranges, and the choices of gait and locus."""
        values = self.motion.params.values()
        specs = {k: {"unit": s.unit, "lower": s.lower, "upper": s.upper, "integer": s.integer, "text": s.text}
                 for k, s in NUMERIC.items()}
        value = {"values": values, "specs": specs, "choices": {k: list(v) for k, v in CHOICES.items()}}
        return f"{values['gait']} gait, {values['locus']} locus, pStep {values['pStep']}", value

    def reset_walk_params(self) -> tuple[str, Any]:
        """Back to the parameters loaded at start."""
        reach = self.motion.set_params(self.motion.defaults)
        text = f"walk parameters from {self.motion.defaults.source}"
        return text + (f" ({reach})" if reach else ""), self.motion.defaults.values()

    def save_walk_params(self, path: str = "") -> tuple[str, Any]:
        """Write the parameters in use to `path` (a .toml file; default: the file loaded at start)."""
        if not isinstance(path, str):
            raise ValueError(f"path must be a string, got {path!r}")
        target = Path(path) if path else Path(self.motion.defaults.source)
        try:
            written = save_walk_params(self.motion.params, target)
        except WalkConfigError as exc:
            raise ValueError(str(exc)) from None
        return f"saved to {written}", str(written)
