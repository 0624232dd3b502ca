"""The baseline team's planner (player/planner/ball_chaser.py): the ball chaser on a simulated robot with its
camera and vision (the simulator's truth only judges), and how cerberus-player picks it and the fixed team."""

from __future__ import annotations

import pytest

from player.__main__ import PLANNERS, CoreOptions, parse_args
from player.planner.ball_chaser import BallChaser
from player.planner.planner import MultiLayerPlanner
from station.planner_trial import PlannerTrial

pytestmark = pytest.mark.timeout(300)
BALL = (1.0, 0.1)  # m, the simulator's field frame: the goal the team attacks is at +x


def test_the_chaser_walks_to_the_ball_and_kicks_it_towards_the_goal() -> None:
    """The robot 0.9 m behind the ball and turned away from the goal, player 3 (a defender by number): it chases."""
    with PlannerTrial((0.1, -0.4, 0.8), BALL, seed=3, number=3, planner=BallChaser()) as trial:
        moved = trial.run(40.0, lambda truth: truth.ball[0] > BALL[0] + 0.8)
        state = trial.state
        assert state is not None and state.role == "chaser" and state.player_role == "defender"
        halts = [(h.action, h.cause, h.next_action) for h in state.history]
        assert ("go_to_ball", "success", "grab_ball") in halts, halts
        assert any(h[2] == "kick_ball" for h in halts), f"it kicked: {halts}"
        assert moved is not None, f"the ball went towards the goal: it lies at {trial.truth().ball}"


def test_cerberus_player_picks_the_chaser_and_the_fixed_team() -> None:
    chaser = parse_args(["--sim", "--planner", "chaser"])
    assert PLANNERS[chaser.planner] is BallChaser and not CoreOptions.from_args(chaser).team_comm, "no messages"
    assert CoreOptions.from_args(parse_args(["--sim"])).team_comm, "ours talks"
    fixed = parse_args(["--sim", "--team-comm", "off"])
    assert PLANNERS[fixed.planner] is MultiLayerPlanner and not CoreOptions.from_args(fixed).team_comm
