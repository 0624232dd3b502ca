"""Odometry for localization: the motion between two dead-reckoning poses, and its effect on poses and records.

The Core hands every localization module the robot's cumulative odometry (a Pose2D in its own
odometry frame). Each module keeps an OdometryTracker and takes the motion since its last update
as (forward, left, turn) in the robot frame at the start of that motion; the first update moves
nothing. The two ways that motion is applied, in our frame (x forward, y left, theta CCW):

- a pose in the field frame (S-Loc, particles): reading guide erratum 5 (Eqs. 4.39-4.41);
- an egocentric record (distance, bearing) of My Environment: erratum 4 (Eqs. 4.1-4.4).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from protocol.angles import wrap
from protocol.messages import Pose2D

__all__ = ["NO_MOTION", "Motion", "OdometryTracker", "motion_between", "move_pose", "move_records", "wrap"]


class Motion(NamedTuple):
    """A displacement of the robot: forward and left (m) in its frame at the start, then a turn (rad, CCW).

    A NamedTuple, immutable like a frozen dataclass but made in a quarter of the time (one per module per frame)."""

    forward: float = 0.0
    left: float = 0.0
    turn: float = 0.0


NO_MOTION = Motion()


def motion_between(previous: Pose2D, current: Pose2D) -> Motion:
    """The motion that takes the odometry pose `previous` to `current` (both in the odometry frame)."""
    c, s = math.cos(previous.theta), math.sin(previous.theta)
    dx, dy = current.x - previous.x, current.y - previous.y
    return Motion(c * dx + s * dy, -s * dx + c * dy, wrap(current.theta - previous.theta))


def move_pose(x: float, y: float, theta: float, m: Motion) -> tuple[float, float, float]:
    """A field-frame pose after the robot made motion `m` (erratum 5, Eqs. 4.39-4.41); theta wrapped."""
    c, s = math.cos(theta), math.sin(theta)
    return x + m.forward * c - m.left * s, y + m.forward * s + m.left * c, wrap(theta + m.turn)


def move_records(distance: np.ndarray, bearing: np.ndarray, m: Motion) -> tuple[np.ndarray, np.ndarray]:
    """Egocentric records (m, rad) as seen after the robot made motion `m` (erratum 4, Eqs. 4.1-4.4)."""
    c = distance * np.cos(bearing) - m.forward  # Eq. 4.1, erratum 4: forward is the cos-component
    s = distance * np.sin(bearing) - m.left  # Eq. 4.2
    return np.hypot(c, s), np.arctan2(s, c) - m.turn  # Eqs. 4.3, 4.4 (erratum 4: the turn is subtracted; 8: atan2)


class OdometryTracker:
    """Turns cumulative odometry poses into the motion since the previous one."""

    def __init__(self) -> None:
        self._last: Pose2D | None = None

    def motion(self, odometry: Pose2D) -> Motion:
        """The motion from the last pose given to `odometry` (none the first time, or after `reset`)."""
        last, self._last = self._last, odometry
        if last is None:
            return NO_MOTION
        return motion_between(last, odometry)

    def reset(self) -> None:
        """Forget the last pose (the next one moves nothing)."""
        self._last = None
