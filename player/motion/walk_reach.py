"""The walk within the legs' reach: the swing locus clipped to the knee's reach, and the check made when
walk parameters are set (issue 13).

A paw cannot come nearer its rotator axis than the fully bent knee allows (kinematics.reach_shell), and the
default locus asks for more lift than that: the hermite ellipse's apex (fLocH + fLocDH above the ground) lies
inside that inner shell. Such a locus is clipped, not refused: where it would leave the workspace the paw
flies along the shell, moved radially out from the rotator axis onto it (REACH_MARGIN beyond it). That is
the nearest reachable point, where the inverse kinematics put such a target before (at about 2.3 ms a
target), so the walk the robot executes, its speed and its odometry calibration stay as they were; only
the engine now plans it and says so. The clipping is stated when the parameters are set (walk.check_reach:
logged, and in set_walk_params' answer). Refusing would reject the shipped walk and much of what walk training explores,
for a locus the leg can still follow.

A stance point out of reach (the leg too short for the ground at a long stride or a high body) cannot be
clipped without the paw slipping or leaving the ground; the check states it as well, and the inverse
kinematics moves each such target to the nearest reachable point (counted in PlayerStatus). The check is
of the reach shell (the knee); a combined sideways and turning request may still push a paw a fraction of a
millimetre past the abductor's inward limit for a few frames (about 1 % of a leg's targets at that corner of
the limits; 0.17 % of the IK calls in 2 x 60 s of the attacker's play, tests/bench/player_frame.py), which
the inverse kinematics moves to the nearest point and counts too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vector = tuple[float, float, float]

#: m: the clipped locus keeps this far outside the inner shell, so that its points are reached exactly.
REACH_MARGIN = 1e-5
#: Points sampled along each locus and stance chord by the check.
CHECK_POINTS = 24


def clip_to_reach(point: Vector, shoulder: Vector, near: float) -> Vector:
    """`point` (walk frame, m) moved radially out from `shoulder` (the rotator axis) to at least `near` +
    REACH_MARGIN from it, if it is nearer."""
    dx, dy, dz = point[0] - shoulder[0], point[1] - shoulder[1], point[2] - shoulder[2]
    distance = math.sqrt(dx * dx + dy * dy + dz * dz)
    radius = near + REACH_MARGIN
    if distance >= radius or distance == 0.0:
        return point
    scale = radius / distance
    return (shoulder[0] + dx * scale, shoulder[1] + dy * scale, shoulder[2] + dz * scale)


@dataclass(frozen=True)
class WalkReach:
    """How the paw paths fit the legs' reach at the limits of the walk's requests (forward, left, turn each
    at -max, 0 or +max): the most a swing point is moved, and the farthest a stance point lies out of reach."""

    swing_clipped: dict[str, float]  # m, per leg: "lf", "rf", "lh", "rh" (0: the locus stays in reach)
    stance_beyond: dict[str, float]  # m, per leg (0: in reach)

    @property
    def in_reach(self) -> bool:
        """Whether the walk asks for nothing out of reach (no clipping, no stance beyond reach)."""
        return not any(self.swing_clipped.values()) and not any(self.stance_beyond.values())

    def text(self) -> str:
        """What was clipped or is out of reach, in a sentence or two ("" when everything is in reach)."""
        parts = []
        clipped = {leg: m for leg, m in self.swing_clipped.items() if m > 0}
        if clipped:
            each = ", ".join(f"{leg} {m * 1000:.1f} mm" for leg, m in clipped.items())
            parts.append(f"swing locus clipped to the legs' reach (moved by up to {each})")
        beyond = {leg: m for leg, m in self.stance_beyond.items() if m > 0}
        if beyond:
            each = ", ".join(f"{leg} {m * 1000:.1f} mm" for leg, m in beyond.items())
            parts.append(f"stance out of reach at the request limits (by up to {each}): moved to the nearest point")
        return "; ".join(parts)
