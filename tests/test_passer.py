"""The passing challenge's role (player/planner/roles/passer.py) and its word to the mates, on staged positions:
whose ball it is, a pass only across the band, the pass intent in the team message (a change of it is news)."""

from __future__ import annotations

import dataclasses
import math

from player.planner.actions.action import Cause
from player.planner.params import PlannerParams
from player.planner.passing_planner import PassingPlanner
from player.planner.roles.passer import ALIGN, GO, KICK, RELEASE, WAIT, Passer
from player.planner.team_view import Claim, MateState
from player.team import TeamNews, clean, compose, faults
from protocol.messages import GameState, PoseEstimate
from protocol.teammessage import NO_PASS, TeamMessage
from tests.test_pass_choice import staged as staged_for_2


def staged(robot, ball):  # noqa: ANN001, ANN201  (as test_pass_choice's, for player 1: the -x side)
    return dataclasses.replace(staged_for_2(robot, ball), number=1)


def mate(number: int, x: float, y: float, theta: float) -> MateState:
    return MateState(TeamMessage(5, number, x, y, theta, 0.8), 0.2)


def passer() -> Passer:
    role = PassingPlanner().make_role(Passer.name)
    assert isinstance(role, Passer)
    return role


def test_the_ball_on_our_side_is_ours_only_if_no_mate_of_our_side_is_nearer() -> None:
    role = passer()
    world = staged((-0.85, 0.55, 0.0), (-0.2, 0.55))
    role.number = 1
    assert role.mine(world)
    role.mates = (mate(3, -0.3, 0.5, 0.0),)  # player 3 plays our side too, and stands nearer
    assert not role.mine(world)
    role.mates = (mate(2, -0.3, 0.5, 0.0),)  # player 2 plays the other side: not its ball
    assert role.mine(world)
    role.mates = (mate(3, -0.4, 0.5, 0.0),)
    assert role.mine(staged((-0.85, 0.55, 0.0), (-0.45, 0.55))), "a ball we see at our feet is ours"
    assert not role.mine(staged((-0.85, 0.55, 0.0), (0.6, 0.0))), "the ball across the band is theirs"


def test_a_pass_goes_across_the_band_to_a_mate_there() -> None:
    role = passer()
    role.number = 1
    world = staged((-0.85, 0.55, 0.0), (-0.7, 0.55))
    role.mates = (mate(3, -0.85, -0.55, 1.2), mate(2, 0.85, 0.0, math.pi))
    choice = role.plan(world)
    assert choice is not None and choice.mate == 2 and choice.target[0] > 0.3
    role.mates = (mate(3, -0.85, -0.55, 1.2),)  # nobody across: aimed at player 2's spot all the same
    fallback = role.plan(world)
    assert fallback is not None and fallback.mate == 2


def test_the_pass_intent_travels_in_the_team_message() -> None:
    pose = PoseEstimate(0.0, -0.8, 0.5, 0.0, 0.9, "sloc")
    news = TeamNews(pose, None, False, Claim("passer", pass_to=2, pass_x=0.9, pass_y=-0.1))
    message = compose(5, 1, GameState("PLAYING"), news)
    assert (message.pass_to, message.pass_x, message.pass_y) == (2, 0.9, -0.1)
    assert compose(5, 1, GameState("PLAYING"), TeamNews(pose, None, False, Claim("passer"))).pass_to == 0


def test_a_pass_intent_no_mate_may_believe_is_refused_as_a_part() -> None:
    """A NaN or off-carpet pass point, or a pass to player 99, would send the receiver walking nowhere."""
    params = PlannerParams.load()
    assert faults(TeamMessage(5, 1, pass_to=2, pass_x=0.9, pass_y=0.1), params) == {}
    assert faults(TeamMessage(5, 1, pass_to=2, pass_x=math.nan), params) == {"pass": "not_finite"}
    assert faults(TeamMessage(5, 1, pass_to=99, pass_x=0.9), params) == {"pass": "out_of_range"}
    cleaned, parts = clean(TeamMessage(5, 1, pass_to=2, pass_x=40.0), params)
    assert parts == ("pass",) and cleaned.pass_to == 0, "sent as no pass"


def test_only_a_kick_played_counts_as_a_pass() -> None:
    """A kick's set-up that ran out of time (TIMEOUT) played no kick: the passer goes to the ball afresh and tells
    no pass; one that could not get the ball off the chin (HOLD_LIMIT) lets go first. A kick played (SUCCESS, or
    FAILED: it missed) is a pass, told for PASS_TOLD."""
    role = passer()
    role.number = 1
    world = staged((-0.85, 0.55, 0.0), (-0.7, 0.55))
    role.mates = (mate(2, 0.85, 0.0, math.pi),)
    role.choice = role.plan(world)
    assert role.choice is not None
    assert role.next_action(KICK, Cause.TIMEOUT, world) == GO
    assert role.next_action(KICK, Cause.HOLD_LIMIT, world) == RELEASE
    assert role.next_action(RELEASE, Cause.SUCCESS, world) == GO
    assert role.passes == 0 and role.intent(world.time) == (NO_PASS, 0.0, 0.0), "no pass told without a kick"
    assert role.next_action(KICK, Cause.SUCCESS, world) == WAIT
    assert role.passes == 1 and role.intent(world.time)[0] == 2
    assert role.next_action(KICK, Cause.FAILED, world) == WAIT and role.passes == 2


def test_an_align_at_the_hold_limit_kicks_if_nearly_aimed_else_lets_go() -> None:
    """At the holding limit the ball is at the chin: nearly aimed (within kick_anyway) the passer kicks; else it
    lets go (release_ball) before going to the ball afresh, or the hold would run on into a ball-holding call."""
    role = passer()
    role.number = 1
    world = staged((-0.85, 0.55, 0.0), (-0.7, 0.55))
    facing = dataclasses.replace(world, target_goal=(2.0, 0.1))  # robot frame: the aim nearly ahead
    away = dataclasses.replace(world, target_goal=(0.5, 1.5))  # 1.25 rad to the left
    assert role.next_action(ALIGN, Cause.HOLD_LIMIT, facing) == KICK
    assert role.next_action(ALIGN, Cause.HOLD_LIMIT, away) == RELEASE
    assert role.next_action(ALIGN, Cause.FAILED, away) == GO
