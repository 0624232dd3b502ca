"""When the simulated robot has fallen: one definition on the simulator's truth, for tests, benches and training.

A robot is down when its body's up axis leans more than FALL_TILT from the vertical (the angle itself, not the
roll and the pitch apart: a robot lying over a diagonal leans more than either says), or when its body centre
is lower than FALL_HEIGHT (the legs no longer carry it: belly on the carpet, legs folded or splayed, though
level). Measured on the simulated robot (tests/test_falls.py): standing, the default trot forwards, sideways and
turning, and the kicks lean at most 0.86 rad (kick_forward, from a stopped walk) with the body centre no lower
than 0.086 m; the lowest body the walk parameters allow (hF 0.07 m, hB 0.08 m) walks with its centre down to
about 0.073 m, which is why FALL_HEIGHT sits below it. A robot lying on its side leans 1.8 rad at 0.066 m, on its
back 2.7 rad at 0.079 m, on its belly 0 rad at 0.040 m; an absurd walk sinks it, level, to about 0.051 m.

The two definitions this one replaces differed: the locomotion trials' per-axis lean with a 0.07 m floor, and the
training supervisor's combined lean with a 0.05 m floor. Training now counts a level robot between 0.05 and
0.06 m as down, which no walk the parameters allow comes near.
"""

from __future__ import annotations

import math

from protocol.messages import GroundTruth

FALL_TILT = 1.0  # rad between the body's up axis and the vertical
FALL_HEIGHT = 0.06  # m, body centre above the carpet: below the lowest walk allowed (0.073 m), above a sunk one


def lean(roll: float, pitch: float) -> float:
    """rad, the angle between the body's up axis and the vertical of a body at `roll` and `pitch` (rad)."""
    return math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch))))


def tilt(truth: GroundTruth) -> float:
    """rad, the angle between the body's up axis and the vertical (0 level, pi upside down)."""
    return lean(truth.robot_roll, truth.robot_pitch)


def down(height: float, roll: float, pitch: float) -> bool:
    """Whether a body centre `height` m above the carpet at `roll`, `pitch` (rad) is down (see `fallen`)."""
    return lean(roll, pitch) > FALL_TILT or height < FALL_HEIGHT


def fallen(truth: GroundTruth) -> bool:
    """Whether the robot is down: leaning more than FALL_TILT, or its body centre below FALL_HEIGHT."""
    return down(truth.robot_height, truth.robot_roll, truth.robot_pitch)
