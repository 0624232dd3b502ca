"""The robot as objects (report Sec. 6.4, Fig. 6.8): a Robot of four Legs, a Head and a Tail, each of Joints.

A Joint knows its range and speed limit; a Leg's `move_to` runs the inverse kinematics
(player.motion.kinematics) and sets its three joints; `Robot.frame` turns the joints' wishes into
one 8 ms row of targets that no joint can follow faster than its speed limit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from player.motion.kinematics import LegSolution, inverse, leg_geometry
from player.motion.limits import LOWER, MAX_SPEED, UPPER
from protocol import robot
from protocol.robot import JointSpec

MAX_STEP = MAX_SPEED * robot.MOTION_FRAME  # rad, the most a joint moves in one motion frame


@dataclass
class Joint:
    """One joint: its spec (range, speed limit), index in protocol.robot.JOINTS, and the angle wanted now."""

    spec: JointSpec
    index: int
    angle: float = 0.0  # rad, the target set for the next frame

    def __post_init__(self) -> None:
        self._lower, self._upper = self.spec.lower, self.spec.upper  # rad, read ~80 times a camera frame

    def set(self, angle: float) -> bool:
        """Want `angle` (rad), limited to the range; True if it had to be limited."""
        a = float(angle)
        a = a if a > self._lower else self._lower  # JointSpec.clamp's min(upper, max(lower, a)), NaN and all
        self.angle = a if a < self._upper else self._upper
        return self.angle != angle


def _joints(names: tuple[str, ...]) -> tuple[Joint, ...]:
    return tuple(Joint(robot.JOINTS[robot.JOINT_INDEX[n]], robot.JOINT_INDEX[n]) for n in names)


@dataclass
class Leg:
    """Rotator, abductor and knee of one leg; `move_to` places the paw."""

    name: str
    joints: tuple[Joint, ...] = field(init=False)
    last: LegSolution | None = field(default=None, init=False)  # the last move_to's solution

    def __post_init__(self) -> None:
        self.joints = _joints(tuple(f"{self.name}_{j}" for j in robot.LEG_JOINTS))
        self.geometry = leg_geometry(self.name)

    def move_to(self, point: tuple[float, float, float]) -> LegSolution:
        """Put the paw centre at `point` (m, from the rotator axis, body frame), or as near as it reaches."""
        hint = self.last.angles if self.last is not None and self.last.clamped else None  # search on from there
        solution = inverse(self.geometry, point, hint)
        for joint, angle in zip(self.joints, solution.angles):
            joint.set(angle)
        self.last = solution
        return solution


@dataclass
class Head:
    """Tilt, pan and nod (report: pan, tilt, roll), and the mouth."""

    joints: tuple[Joint, ...] = field(default_factory=lambda: _joints((*robot.HEAD_JOINTS, "mouth")))

    def point(self, tilt: float, pan: float, nod: float) -> None:
        """Want these head angles (rad), each limited to its range."""
        for joint, angle in zip(self.joints, (tilt, pan, nod)):
            joint.set(angle)


@dataclass
class Tail:
    """Tilt and pan of the tail."""

    joints: tuple[Joint, ...] = field(default_factory=lambda: _joints(("tail_tilt", "tail_pan")))


class Robot:
    """Four legs, a head and a tail; every joint in protocol.robot.JOINTS order."""

    def __init__(self, initial: np.ndarray) -> None:
        self.legs = {name: Leg(name) for name in robot.LEGS}
        self.head = Head()
        self.tail = Tail()
        joints = [j for leg in self.legs.values() for j in leg.joints] + list(self.head.joints) + list(self.tail.joints)
        self.joints: tuple[Joint, ...] = tuple(sorted(joints, key=lambda j: j.index))
        assert [j.index for j in self.joints] == list(range(robot.NUM_JOINTS))
        self.current = np.clip(np.asarray(initial, dtype=np.float32), LOWER, UPPER)  # rad, the last row sent
        self.set_angles(self.current)

    def set_angles(self, angles: np.ndarray) -> None:
        """Want every joint at `angles` (rad, JOINTS order)."""
        for joint, angle in zip(self.joints, angles):
            joint.set(float(angle))

    def wanted(self) -> np.ndarray:
        """The joints' wishes (rad, JOINTS order)."""
        return np.array([j.angle for j in self.joints], dtype=np.float32)

    def frame(self, dt: float = robot.MOTION_FRAME) -> np.ndarray:
        """The next row of targets: each joint moves towards its wish by at most its speed limit x `dt`."""
        max_step = MAX_STEP if dt == robot.MOTION_FRAME else MAX_SPEED * dt
        # np.clip's values (max_step > 0: no signed zero to tell them apart) without its Python wrapper's cost
        step = np.minimum(np.maximum(self.wanted() - self.current, -max_step), max_step)
        self.current = (self.current + step).astype(np.float32)
        return self.current.copy()

    def reset(self, angles: np.ndarray) -> None:
        """Start from `angles` (rad, e.g. measured): the next rows move on from there."""
        self.current = np.clip(np.asarray(angles, dtype=np.float32), LOWER, UPPER)
        self.set_angles(self.current)
