"""The kick model (issue 17): where a kick sends the ball, measured in the simulator, stored beside its action file.

Each kick the player ships (player/config/actions/NAME.txt) may have a model in NAME.kick.toml beside it: the ball's
direction (rad, CCW from the robot's forward when the kick itself starts, after the set-up's turn to the aim), its
travel (m, from where it lay then to where it stopped) and the spread of both (standard deviations over the measured
kicks), and how many kicks it was measured on. `station/kick_model_tool.py` (`cerberus kick-model`) measures and
writes it. The planner predicts with it where a kick from here would leave the ball (`landing`), and how far the
ball may stray (`miss_radius`). A broken file raises ConfigError naming the file and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from player.config_file import check, integer, load, number
from player.motion.special_actions import DEFAULT_DIR
from protocol import field

SUFFIX = ".kick.toml"
TABLE = "kick"


@dataclass(frozen=True)
class KickModel:
    """One kick's measured effect on the ball (robot frame when the kick itself starts, the set-up done)."""

    direction: float = number(0.0, -math.pi, math.pi, "rad")  # mean direction the ball goes, CCW from forward
    travel: float = number(1.0, 0.0, 10.0, "m")  # median distance the ball travels until it stops
    direction_spread: float = number(0.1, 0.0, math.pi, "rad")  # standard deviation of the direction
    travel_spread: float = number(0.2, 0.0, 10.0, "m")  # standard deviation of the travel
    runs: int = integer(1, 1, 10_000, "kicks")  # kicks it was measured on

    def __post_init__(self) -> None:
        check(self)

    def landing(self, ball: tuple[float, float], heading: float) -> tuple[float, float]:
        """Where the ball at `ball` (m) stops when a robot facing `heading` (rad) kicks it: same frame as `ball`."""
        angle = heading + self.direction
        return ball[0] + self.travel * math.cos(angle), ball[1] + self.travel * math.sin(angle)

    def miss_radius(self, sigmas: float = 2.0) -> float:
        """m: how far from `landing` the ball may stop, `sigmas` standard deviations of both spreads combined."""
        return sigmas * math.hypot(self.travel_spread, self.travel * self.direction_spread)

    def stays_in_play(self, ball: tuple[float, float], heading: float, sigmas: float = 1.0) -> bool:
        """Whether a kick of the ball at `ball` by a robot facing `heading` (our field frame, +x the goal we attack)
        leaves it in the field or sends it into that goal, `sigmas` miss radii clear of the lines: not out over
        a side line, nor over a goal line beside a goal, nor towards our own goal line."""
        margin = self.miss_radius(sigmas)
        half_x, half_y = field.FIELD_LENGTH / 2, field.FIELD_WIDTH / 2
        x, y = self.landing(ball, heading)
        if abs(y) > half_y - margin or x < -half_x + margin:
            return False
        if x <= half_x - margin:
            return True
        if x - ball[0] <= 0.0:
            return False  # lands past the goal line going away from it: the ball began there
        # Past the opponent goal line: in play only through the goal mouth (the straight path's crossing point).
        crossing = y + (half_x - x) * (y - ball[1]) / (x - ball[0])
        return abs(crossing) < field.GOAL_WIDTH / 2 - margin / 2


def model_path(kick: str, folder: str | Path = DEFAULT_DIR) -> Path:
    """Where the model of kick `kick` lives: beside its action file."""
    return Path(folder) / f"{kick}{SUFFIX}"


def load_kick_model(kick: str, folder: str | Path = DEFAULT_DIR) -> KickModel:
    """The stored model of `kick` (ConfigError naming the file and key when missing or broken)."""
    return load(KickModel, model_path(kick, folder), TABLE)


def write_kick_model(kick: str, model: KickModel, note: str, folder: str | Path = DEFAULT_DIR) -> Path:
    """Write `model` beside `kick`'s action file, with `note` (how it was measured) as a comment; the path."""
    path = model_path(kick, folder)
    lines = [f"# The kick model of {kick} (player/planner/kick_model.py). {note}", f"[{TABLE}]"]
    lines += [
        f"direction = {model.direction:.4f}  # rad, -pi..pi: mean direction of the ball, CCW from forward",
        f"travel = {model.travel:.3f}  # m, 0..10: median travel until the ball stops",
        f"direction_spread = {model.direction_spread:.4f}  # rad, 0..pi: standard deviation of the direction",
        f"travel_spread = {model.travel_spread:.3f}  # m, 0..10: standard deviation of the travel",
        f"runs = {model.runs}  # kicks, 1..10000: measured on",
    ]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
