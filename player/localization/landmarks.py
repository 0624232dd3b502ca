"""The landmarks localization knows (beacons, goals) and the field lines, in our team's field frame.

protocol.field gives them in the frame of the team that defends the yellow goal; a team defending
the sky-blue goal sees the field turned by half a turn ((x, y) -> (-x, -y)). Percepts name their
landmark (a beacon name, or a goal colour); their position is looked up here, in one place. The
Core gives every module the map of the goal its team defends now, and a new one when the teams
change ends (`pose_on` turns an estimate made on the other map).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from protocol import field
from protocol.angles import wrap
from protocol.messages import PoseEstimate

BEACON = "beacon"
GOAL = "goal"
BALL = "ball"


@dataclass(frozen=True)
class Landmark:
    """A static object at a known place: kind ("beacon" or "goal"), name, field position (m)."""

    kind: str
    name: str
    x: float
    y: float


class LandmarkMap:
    """Landmarks by name, and the straight field lines as an S x 4 array (x0, y0, x1, y1), in our frame."""

    def __init__(self, defending: str = field.YELLOW) -> None:
        sign = 1.0 if field.check_goal(defending) == field.YELLOW else -1.0
        marks = [Landmark(BEACON, b.name, sign * b.x, sign * b.y) for b in field.BEACONS]
        marks += [Landmark(GOAL, name, sign * x, sign * y) for name, (x, y) in field.GOAL_CENTRES.items()]
        self.defending = defending
        self.landmarks: tuple[Landmark, ...] = tuple(marks)
        self.index: dict[str, int] = {m.name: i for i, m in enumerate(marks)}
        self.positions = np.array([(m.x, m.y) for m in marks], dtype=np.float64)  # N x 2, m
        self.segments = sign * np.array(
            [(s.x0, s.y0, s.x1, s.y1) for s in field.line_segments()], dtype=np.float64
        )  # S x 4, m

    def find(self, kind: str, name: str) -> int:
        """The index of landmark `name` of `kind`, or -1 if there is none (a ball, a robot, a misnamed percept)."""
        i = self.index.get(name, -1)
        if i >= 0 and self.landmarks[i].kind != kind:
            return -1
        return i

    def __len__(self) -> int:
        return len(self.landmarks)


def pose_on(pose: PoseEstimate, landmarks: LandmarkMap) -> PoseEstimate:
    """`pose` in the frame of the team `landmarks` belong to: as it is if made on that team's map, else turned."""
    if pose.defending == landmarks.defending:
        return pose
    x, y, theta = field.half_turn(pose.x, pose.y, pose.theta)
    return dataclasses.replace(pose, x=x, y=y, theta=wrap(theta), defending=landmarks.defending)


#: The map of the team defending the yellow goal (the simulator's field frame).
DEFAULT_MAP = LandmarkMap()
