"""The planner's kick in the simulator, from where the planner kicks it: the ball held at the chest after a dribble.

The whole player runs on a simulated robot (camera, vision, My Environment, S-Loc, the planner's kick action,
motion; station/kick_trial.py); the simulator's truth only judges where the ball went.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from player.planner.params import PlannerParams
from protocol import field
from station.kick_trial import KickTrial

pytestmark = pytest.mark.timeout(300)


def test_the_forward_kick_from_the_chest_shoots_the_ball_forward():
    """The held ball lies between the front paws; the kick action walks it in front of the kicking paw first.
    Kicked at once from the chest, as before, the ball moved about 0.1 m."""
    params = dataclasses.replace(PlannerParams.load(), kick_action="kick_forward")
    with KickTrial((-1.2, 0.3, 0.2), seed=5, camera=True, params=params) as trial:
        outcome = trial.run()
    forward = outcome.travel * math.cos(outcome.direction)
    assert outcome.upright, "the robot stays on its legs"
    assert outcome.cause == "success", "the kick action sees the ball gone"
    assert forward > 0.8, f"the ball went {forward:.2f} m forward ({math.degrees(outcome.direction):.0f} deg)"
    assert abs(outcome.direction) < math.radians(20), f"{math.degrees(outcome.direction):.0f} deg off straight"
    # The direction counts from the kick's own start, after the set-up's turn to the goal (the robot began 0.3 rad
    # off it): the heading then is the turned one, not the set-up's first (one run: 0.13 rad off the goal).
    bx, by, heading = outcome.start
    goal = math.atan2(-by, field.FIELD_LENGTH / 2 - bx)  # rad: the goal centre's direction from the ball
    assert abs(math.remainder(heading - goal, math.tau)) < 0.2, (
        f"heading {heading:.2f} rad at the kick, goal {goal:.2f}"
    )
