"""Head ball tracking (report Sec. 5.2): head angles that keep a ball at (distance, bearing) in the middle of the image.

Two trackers with one interface, `angles(distance, bearing) -> (tilt, pan, nod)` (m, rad CCW from
forward -> rad, within the joints' ranges):

- FuzzyHeadTracker: the report's way, a Mamdani FIS read from a MATLAB .fis file (inputs
  `distance` and `orientation`, outputs `nod`, `pan` and `tilt`); the shipped
  player/config/head_tracking.fis is designed from the robot's geometry by
  player/planner/head_tracking_design.py. Tuning it needs no code change, only the file.
- CrispHeadTracker: the geometric look-at (player.motion.head_kinematics.look_at) of the ball's
  centre from the standing robot's camera.

player/config/planner.toml picks one (`head_tracker = "fis"` or `"crisp"` in [planner], read by
player/planner/params.py); `make_tracker(kind)` builds it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Protocol

import numpy as np

from player.config_file import CONFIG_DIR
from player.motion.head_kinematics import look_at
from player.motion.kinematics import body_from_ground
from player.planner.fis import DEFAULT_POINTS, FisEngine, FisError, load_fis
from protocol import robot
from protocol.angles import wrap, wrap_array
from protocol.field import BALL_RADIUS
from protocol.posture import stand_body_pose

TRACKERS = ("fis", "crisp")  # the names planner.toml's head_tracker takes
DEFAULT_FIS = CONFIG_DIR / "head_tracking.fis"  # the shipped FIS
FIS_INPUTS = ("distance", "orientation")  # m, rad (the report's names)
FIS_OUTPUTS = ("tilt", "pan", "nod")  # rad
_JOINTS = tuple(robot.JOINTS[robot.JOINT_INDEX[name]] for name in robot.HEAD_JOINTS)  # tilt, pan, nod


class HeadTracker(Protocol):
    """Anything that aims the head at a ball."""

    def angles(self, distance: float, bearing: float) -> tuple[float, float, float]:
        """(tilt, pan, nod) in rad for a ball `distance` m away at `bearing` rad (CCW from forward)."""
        ...


def _checked(distance: float, bearing: float) -> tuple[float, float]:
    if not (math.isfinite(distance) and math.isfinite(bearing)) or distance < 0:
        raise ValueError(f"head tracking: distance must be a finite number >= 0 m and bearing finite, "
                         f"got {distance!r}, {bearing!r}")
    return float(distance), wrap(float(bearing))


class CrispHeadTracker:
    """The geometric look-at: the camera's axis through the ball's centre, for the standing robot."""

    def __init__(self, body_height: float | None = None, body_pitch: float | None = None) -> None:
        """Body centre height (m) and pitch (rad, nose down); the standing posture's by default."""
        height, pitch = stand_body_pose()
        self.body_height = height if body_height is None else body_height
        self.body_pitch = pitch if body_pitch is None else body_pitch

    def target(self, distance: float, bearing: float) -> np.ndarray:
        """The ball's centre in the body frame (m) for a ball at (distance, bearing) on the ground."""
        distance, bearing = _checked(distance, bearing)
        ground = (distance * math.cos(bearing), distance * math.sin(bearing), BALL_RADIUS - self.body_height)
        return np.array(body_from_ground(self.body_pitch, ground))

    def angles(self, distance: float, bearing: float) -> tuple[float, float, float]:
        """(tilt, pan, nod) rad; out of reach (a ball under the chin or behind), the nearest aim."""
        aim = look_at(self.target(distance, bearing))
        return aim.tilt, aim.pan, aim.nod


class FuzzyHeadTracker:
    """The head-tracking FIS of a .fis file (report Sec. 5.2)."""

    def __init__(self, path: str | Path = DEFAULT_FIS, num_points: int = DEFAULT_POINTS) -> None:
        """FisError naming the file if it is malformed or lacks the inputs and outputs named above."""
        self.path = Path(path)
        system = load_fis(self.path)
        try:
            self._inputs = [system.input_index(name) for name in FIS_INPUTS]
            self._outputs = [system.output_index(name) for name in FIS_OUTPUTS]
        except KeyError as exc:
            raise FisError(str(self.path), None, f"a head-tracking FIS needs inputs {', '.join(FIS_INPUTS)} and "
                                                 f"outputs {', '.join(FIS_OUTPUTS)}: {exc.args[0]}") from None
        self.engine = FisEngine(system, num_points)
        self._lower = np.array([j.lower for j in _JOINTS])
        self._upper = np.array([j.upper for j in _JOINTS])
        self.angles(1.0, 0.0)  # compiles (or loads) the FIS kernel now, not at the first ball seen in play

    def angles(self, distance: float, bearing: float) -> tuple[float, float, float]:
        """(tilt, pan, nod) rad; inputs beyond the FIS's ranges count as at their ends."""
        tilt, pan, nod = self.angles_many(np.array([distance]), np.array([bearing]))[0]
        return float(tilt), float(pan), float(nod)

    def angles_many(self, distances: np.ndarray, bearings: np.ndarray) -> np.ndarray:
        """(N x 3) tilt, pan, nod for N balls (one vectorised FIS evaluation)."""
        d, b = np.asarray(distances, dtype=np.float64), np.asarray(bearings, dtype=np.float64)
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(b))) or np.any(d < 0):
            raise ValueError("head tracking: distances must be finite numbers >= 0 m and bearings finite")
        rows = np.empty((d.size, len(self.engine.input_names)))
        rows[:, self._inputs[0]] = d.ravel()
        rows[:, self._inputs[1]] = wrap_array(b).ravel()
        out = self.engine.evaluate(rows, clip=True)[:, self._outputs]
        return np.clip(out, self._lower, self._upper)


def make_tracker(kind: str, fis: str | Path = DEFAULT_FIS) -> HeadTracker:
    """The tracker called `kind` ("fis": FuzzyHeadTracker of the file `fis`; "crisp": CrispHeadTracker).

    ValueError for another name; FisError naming the file and line for a broken .fis file.
    """
    if kind == "crisp":
        return CrispHeadTracker()
    if kind == "fis":
        return FuzzyHeadTracker(fis)
    raise ValueError(f"head tracker must be one of {', '.join(TRACKERS)}, got {kind!r}")
