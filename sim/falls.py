"""When the simulated robot has fallen: one definition on the simulator's truth, for tests, benches and training.

A robot is down when its body's up axis leans more than FALL_TILT from the vertical (the angle itself, not the
roll and the pitch apart: a robot lying over a diagonal leans more than either says), or when its body centre
is lower than FALL_HEIGHT (the legs no longer carry it: belly on the carpet, legs folded or splayed, though
level). Measured on the simulated robot (tests/test_falls.py): standing, walking in every gait and every special
action lean at most 0.72 rad (kick_forward) with the body centre at 0.086 m at the lowest (the bound); a robot
lying on its side leans 1.8 rad at 0.066 m, on its back 2.7 rad at 0.079 m, on its belly 0 rad at 0.040 m.
"""

from __future__ import annotations

import math

from protocol.messages import GroundTruth

FALL_TILT = 1.0  # rad between the body's up axis and the vertical
FALL_HEIGHT = 0.07  # m, body centre above the carpet


def tilt(truth: GroundTruth) -> float:
    """rad, the angle between the body's up axis and the vertical (0 level, pi upside down)."""
    return math.acos(max(-1.0, min(1.0, math.cos(truth.robot_roll) * math.cos(truth.robot_pitch))))


def fallen(truth: GroundTruth) -> bool:
    """Whether the robot is down: leaning more than FALL_TILT, or its body centre below FALL_HEIGHT."""
    return tilt(truth) > FALL_TILT or truth.robot_height < FALL_HEIGHT
