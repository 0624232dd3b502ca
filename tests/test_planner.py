"""The multi-layer planner (report Sec. 5.1) driven with synthetic inputs: roles' state machines, the factory,
game states, the head override, the monitor message and a broken planner.toml. No simulator here.

A scene is a robot pose and a ball position on the field (our frame); the inputs are what the robot
would estimate of it: the ball egocentric (as My Environment gives it), the pose as localization does.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from player.config_file import ConfigError
from player.planner.actions.action import Cause
from player.planner.actions.kick_ball import SETTLE
from player.planner.actions.positioning import GuardGoal, fit_shot
from player.planner.actions.release_ball import RELEASE_LIMIT
from player.planner.ball_chaser import BallChaser, Chaser
from player.planner.basic_skills import FEET_TILT, kick_spots
from player.planner.factory import ACTIONS, ROLES, PlanFactory
from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.planner import MultiLayerPlanner
from player.planner.world_model import BallMemory, WorldModel
from protocol import field
from protocol.codec import decode, encode
from protocol.messages import (
    Environment,
    EnvironmentObject,
    GameState,
    HeadRequest,
    MotionRequest,
    PlannerState,
    PoseEstimate,
)

FRAME = 1.0 / 30.0  # s
PARAMS = PlannerParams()  # the defaults (the shipped file is checked to load in its own test)


class Crisp:
    """A head tracker that pans to the ball's bearing and tilts down more the nearer it is (what tests read)."""

    def angles(self, distance: float, bearing: float) -> tuple[float, float, float]:
        return -math.atan2(0.25, distance), bearing, 0.0


def planner(**changes: object) -> MultiLayerPlanner:
    return MultiLayerPlanner(dataclasses.replace(PARAMS, **changes), tracker=Crisp())


def scene(
    time: float,
    robot: tuple[float, float, float] | None,
    ball: tuple[float, float] | None,
    *,
    state: str = "PLAYING",
    penalty: str = "NONE",
    number: int = 2,
    ball_velocity: tuple[float, float] = (0.0, 0.0),
    truth: tuple[float, float, float] | None = None,
) -> PlannerInputs:
    """Inputs for a robot believing itself at `robot` (None: no pose) and seeing the ball at field point `ball`.

    The ball's egocentric estimate is computed from `truth` (default: the believed pose), so a test can
    give the planner a pose that is off. `ball_velocity` is in the field frame.
    """
    seen_from = truth or robot
    objects = []
    if ball is not None and seen_from is not None:
        x, y, th = seen_from
        d = math.hypot(ball[0] - x, ball[1] - y)
        b = math.remainder(math.atan2(ball[1] - y, ball[0] - x) - th, math.tau)
        c, s = math.cos(th), math.sin(th)
        vx, vy = ball_velocity
        objects.append(EnvironmentObject("ball", "ball", d, b, 0.9, 10, 0.0, (c * vx + s * vy, -s * vx + c * vy)))
    pose = None if robot is None else PoseEstimate(time, *robot, 0.9, "sloc")
    game = GameState(state, penalty=penalty, team=1, kicking_team=1)
    return PlannerInputs(time, game, Environment(time, round(time * 30), tuple(objects)), pose, number, 1)


def run(p: MultiLayerPlanner, seconds: float, start: float, **scene_args: object) -> tuple[float, MotionRequest]:
    """Step `p` for `seconds` with the same scene; the time after and the last request."""
    t, request = start, MotionRequest()
    while t < start + seconds - 1e-9:
        request = p.step(scene(t, **scene_args))  # type: ignore[arg-type]
        t += FRAME
    return t, request


def sweeps(p: MultiLayerPlanner, start: float, **scene_args: object) -> bool:
    """Whether the head looks both near and far, left and right, over the next two scan periods."""
    heads = [p.step(scene(start + i * FRAME, **scene_args)).head for i in range(180)]  # type: ignore[arg-type]
    pans, tilts = [h.pan for h in heads], [h.tilt for h in heads]
    return min(pans) < -1.0 and max(pans) > 1.0 and max(tilts) - min(tilts) > 0.3


def causes(p: MultiLayerPlanner) -> list[tuple[str, str, str]]:
    assert p.state is not None
    return [(h.action, h.cause, h.next_action) for h in p.state.history]


def local(robot: tuple[float, float, float], point: tuple[float, float]) -> tuple[float, float]:
    """A field point in the robot frame of `robot`."""
    x, y, th = robot
    c, s = math.cos(th), math.sin(th)
    return c * (point[0] - x) + s * (point[1] - y), -s * (point[0] - x) + c * (point[1] - y)


def at_spot(robot: tuple[float, float, float]) -> tuple[float, float]:
    """The field point where the shipped kick (kick_action) wants the ball, for a robot at `robot`."""
    sx, sy = kick_spots()[PARAMS.kick_action]
    x, y, th = robot
    c, s = math.cos(th), math.sin(th)
    return x + c * sx - s * sy, y + s * sx + c * sy


# --- the factory (Sec. 5.1.3) ----------------------------------------------------------------------


def test_the_factory_hands_back_the_same_action_reset():
    factory = PlanFactory(PARAMS)
    for name in ACTIONS:
        first = factory.action(name)
        first.started = 12.0  # memory, as a first step leaves it
        made = factory.created
        again = factory.action(name)
        assert again is first, name
        assert again.started is None, f"{name} is not reset"
        assert factory.created == made, "nothing new is made on reuse"


def test_the_factory_hands_back_the_same_role_reset():
    factory = PlanFactory(PARAMS)
    p = MultiLayerPlanner(PARAMS, tracker=Crisp())
    p.factory = factory
    run(p, 1.0, 0.0, robot=(-1.0, 0.0, 0.0), ball=(0.0, 0.0))  # the attacker plays: an action and a halt
    role = factory.role("attacker")
    assert role is p.role, "the planner's attacker is the factory's"
    assert role.action is None and role.last_cause is None and role.transitions == []
    for name in ROLES:
        assert factory.role(name) is factory.role(name)


def test_the_factory_names_the_choices_for_an_unknown_name():
    factory = PlanFactory(PARAMS)
    with pytest.raises(ValueError, match="no action named 'fly'.*search_ball"):
        factory.action("fly")
    with pytest.raises(ValueError, match="no role named 'keeper'.*goalie"):
        factory.role("keeper")


# --- the attacker (Fig. 5.2) -----------------------------------------------------------------------


def test_attacker_searches_turning_towards_where_the_ball_was_last_seen():
    p = planner()
    robot = (-1.0, 0.0, 0.0)
    t, _ = run(p, 0.5, 0.0, robot=robot, ball=(-1.0, -1.0))  # seen on the right
    t, request = run(p, PARAMS.ball_lost_time + 0.5, t, robot=robot, ball=None)
    assert p.state is not None and p.state.action == "search_ball"
    assert ("go_to_ball", "ball lost", "search_ball") in causes(p)
    assert request.turn < 0, "turns right, where it went"
    assert sweeps(p, t, robot=robot, ball=None), "the head sweeps"
    t, request = run(p, 0.2, t, robot=robot, ball=(0.5, 1.0))
    assert causes(p)[-1] == ("search_ball", "success", "go_to_ball")


def test_attacker_search_times_out_and_searches_again():
    p = planner(search_time_limit=2.0)
    run(p, 2.5, 0.0, robot=(0.0, 0.0, 0.0), ball=None)
    assert causes(p) == [("search_ball", "timeout", "search_ball")]


def test_attacker_goes_behind_the_ball_grabs_aligns_and_kicks():
    p = planner()
    ball = (1.0, 0.0)
    # Far behind the ball: walk at it.
    t, request = run(p, 0.3, 0.0, robot=(-0.5, 0.0, 0.0), ball=ball)
    assert p.state.action == "go_to_ball" and request.forward > 0.2 and abs(request.left) < 0.02
    # On the goal's side of the ball: walk round it, not through it (the request leads off the line).
    t, request = run(p, 0.1, t, robot=(1.6, 0.05, math.pi), ball=ball)
    assert p.state.action == "go_to_ball"
    sideways = math.atan2(request.left, request.forward)
    assert abs(sideways) > 0.3 or abs(request.turn) > 0.3, request
    # Just behind it, facing the goal: grab.
    t, request = run(p, 0.1, t, robot=(0.7, 0.0, 0.0), ball=ball)
    assert p.state.action == "grab_ball" and 0 < request.forward <= PARAMS.grab_speed
    # At the chest, the goal off to the left: align (turn about the ball: turning left, stepping right).
    t, request = run(p, 0.1, t, robot=(0.86, 0.0, -0.8), ball=(0.86 + 0.14 * math.cos(-0.8), 0.14 * math.sin(-0.8)))
    assert p.state.action == "align_to_goal"
    assert request.turn > 0 and request.left < 0, request
    # Aligned, the goal 1.8 m away (farther than kick_range): kick all the same (Fig. 5.2), no dribble first. Put
    # the ball where the kick's paw swings, then kick, for kick_duration; the ball goes off: after it again.
    t, request = run(p, 0.1, t, robot=(0.86, 0.0, 0.0), ball=(1.0, 0.0))
    assert causes(p)[-1] == ("align_to_goal", "success", "kick_ball")
    assert request.special_action == "" and request.forward < 0, "backs off the ball at the chest first"
    t, request = run(p, SETTLE + 0.1, t, robot=(0.86, 0.0, 0.0), ball=at_spot((0.86, 0.0, 0.0)))
    assert request.special_action == PARAMS.kick_action
    t, request = run(p, PARAMS.kick_duration - 0.2, t, robot=(0.86, 0.0, 0.0), ball=at_spot((0.86, 0.0, 0.0)))
    t, request = run(p, 0.3, t, robot=(0.86, 0.0, 0.0), ball=(1.6, 0.1))
    assert causes(p)[-1] == ("kick_ball", "success", "go_to_ball")
    assert request.special_action == "", "walks again"


def test_after_a_missed_kick_the_attacker_dribbles_into_the_goal():
    p = planner()
    t, _ = run(p, 0.1, 0.0, robot=(1.9, 0.0, 0.0), ball=(2.2, 0.0))
    t, _ = run(p, 0.1, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))
    assert p.state.action == "kick_ball"
    spot = at_spot((2.06, 0.0, 0.0))
    t, request = run(p, SETTLE + PARAMS.kick_duration + 0.1, t, robot=(2.06, 0.0, 0.0), ball=spot)  # did not move
    assert ("kick_ball", "failed", "go_to_ball") in causes(p)
    t, request = run(p, 0.2, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))  # at the chest again
    assert p.state.action == "dribble" and request.forward > 0, "no second kick: dribbles on"
    t, _ = run(p, 1.0, t, robot=(2.3, 0.0, 0.0), ball=(2.44, 0.0))
    assert p.state.action == "dribble", "even within kick range"


def test_a_missed_kick_is_forgotten_once_the_dribble_after_it_lets_go():
    """The miss holds for the hold after it (a dribble, not the same set-up again), not for good: remembered for
    good, one set-up disturbed in a scrum left a match's attacker dribbling 0.35 m a hold, letting go and grabbing
    again for the rest of its turn. Once that hold's let-go is over, the next grab kicks."""
    p = planner()
    t, _ = run(p, 0.1, 0.0, robot=(1.9, 0.0, 0.0), ball=(2.2, 0.0))
    t, _ = run(p, 0.1, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))
    t, _ = run(p, SETTLE + PARAMS.kick_duration + 0.1, t, robot=(2.06, 0.0, 0.0), ball=at_spot((2.06, 0.0, 0.0)))
    assert ("kick_ball", "failed", "go_to_ball") in causes(p)
    t, _ = run(p, 0.2, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))  # at the chest again
    assert p.state.action == "dribble"
    # the staged ball stays at the chest: the let-go ends at its limit (release_ball.py), not on the ball seen off
    let_go = RELEASE_LIMIT * PARAMS.release_time + 0.1
    t, request = run(p, PARAMS.holding_limit + let_go, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))
    after = causes(p)[causes(p).index(("dribble", "hold limit", "release_ball")) :]
    assert after[1:] == [
        ("release_ball", "success", "go_to_ball"),
        ("go_to_ball", "success", "grab_ball"),
        ("grab_ball", "success", "align_to_goal"),
        ("align_to_goal", "success", "kick_ball"),
    ], after
    assert request.special_action == "" and request.forward < 0, "the kick's set-up backs off the ball"


def test_after_a_kick_set_up_that_walked_onto_the_ball_again_the_attacker_lets_go_then_dribbles():
    """The set-up let the ball go, then walked in onto it and stayed (the ball back at the chin): it halts at the
    hold's limit and the attacker lets go; the hold after that dribbles, as after a set-up's TIMEOUT, rather than set
    up the same kick again (go, grab, align, kick, hold limit, let go could loop with no kick played)."""
    p = planner()
    t, _ = run(p, 0.1, 0.0, robot=(1.9, 0.0, 0.0), ball=(2.2, 0.0))
    t, _ = run(p, 0.1, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))
    assert p.state.action == "kick_ball"
    t, _ = run(p, 0.3, t, robot=(2.06, 0.0, 0.0), ball=(2.36, 0.0))  # off the chin: released
    t, _ = run(p, PARAMS.holding_limit + 0.2, t, robot=(2.06, 0.0, 0.0), ball=(2.24, -0.01))  # back at the chin
    assert ("kick_ball", "hold limit", "release_ball") in causes(p)
    let_go = RELEASE_LIMIT * PARAMS.release_time + 0.1
    t, request = run(p, let_go + 0.5, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))
    after = causes(p)[causes(p).index(("kick_ball", "hold limit", "release_ball")) :]
    assert ("align_to_goal", "success", "dribble") in after, after


def test_after_a_kick_set_up_that_timed_out_the_attacker_dribbles_into_the_goal():
    """A set-up that never gets the ball to the spot (here it stays 0.3 m ahead) halts with TIMEOUT, no kick played;
    the next attempt dribbles rather than set up again (go, grab, align, kick, time-up could loop for ever)."""
    p = planner(kick_setup_time=1.0)
    t, _ = run(p, 0.1, 0.0, robot=(1.9, 0.0, 0.0), ball=(2.2, 0.0))
    t, _ = run(p, 0.1, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))
    assert p.state.action == "kick_ball"
    t, request = run(p, 1.2, t, robot=(2.06, 0.0, 0.0), ball=(2.36, 0.1))  # seen off the chin, never at the spot
    assert request.special_action == "" and ("kick_ball", "timeout", "go_to_ball") in causes(p)
    t, request = run(p, 0.3, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))  # at the chest again
    assert p.state.action == "dribble" and request.forward > 0, "no second set-up: dribbles on"


def test_the_kick_walks_the_held_ball_to_where_the_paw_swings_then_kicks():
    """The ball at the chest lies between the paws: back off until it is in view and off the chin (the hold is
    over), step sideways once it lies ahead of the paws, stand still a moment with it at the kick's spot, then kick
    (the shipped forward kick)."""
    p = planner()
    robot = (2.06, 0.0, 0.0)
    t, _ = run(p, 0.1, 0.0, robot=(1.9, 0.0, 0.0), ball=(2.2, 0.0))
    t, _ = run(p, 0.1, t, robot=robot, ball=(2.2, 0.0))
    assert p.state.action == "kick_ball"
    sx, sy = p.skills.kick_spot(PARAMS.kick_action)
    assert sy < -0.05, "the forward kick's paw is the right one"
    t, request = run(p, 0.5, t, robot=robot, ball=None)  # under the chin, out of view
    assert request.special_action == "" and request.forward < 0 and request.left == 0
    assert request.head.tilt == FEET_TILT, "the head down, where the ball will come into view"
    t, request = run(p, 0.1, t, robot=robot, ball=(2.06 + sx - 0.04, 0.0))  # in view, still beside the paws
    assert request.forward < 0 and request.left == 0, "no sidestep yet: the paw would sweep the ball along"
    t, request = run(p, 0.1, t, robot=robot, ball=(2.06 + sx, 0.0))  # ahead of the paws, still under the chin
    assert request.forward < 0 and request.left > 0, "the hold goes on: back off the chin, and sideways already"
    assert request.turn == 0, "no turn with the ball at the chin"
    t, request = run(p, 0.1, t, robot=robot, ball=(2.06 + sx + 0.06, 0.0))  # off the chin, to the paw's left
    assert request.left > 0 and abs(request.turn) < 1e-9, "steps left, not turning: the goal is ahead"
    assert request.forward == 0, "sideways first: closing in diagonally would walk the ball back across the chin"
    t, request = run(p, 0.1, t, robot=robot, ball=at_spot(robot))
    assert request.special_action == "" and (request.forward, request.left) == (0.0, 0.0), "stands still first"
    t, request = run(p, SETTLE, t, robot=robot, ball=at_spot(robot))
    assert request.special_action == PARAMS.kick_action
    assert [c for c in causes(p) if c[0] == "kick_ball"] == [], "kicking: the action goes on"


def test_a_kick_set_up_that_takes_too_long_does_not_kick_blind():
    """Time up with the ball still under the chin: no kick (the paw would swing past it and the robot step onto
    it), the hold ends by a let-go."""
    p = planner(kick_setup_time=1.0)
    t, _ = run(p, 0.1, 0.0, robot=(1.9, 0.0, 0.0), ball=(2.2, 0.0))
    t, _ = run(p, 0.1, t, robot=(2.06, 0.0, 0.0), ball=(2.2, 0.0))
    t, request = run(p, 0.8, t, robot=(2.06, 0.0, 0.0), ball=None)
    assert request.special_action == ""
    t, request = run(p, 0.3, t, robot=(2.06, 0.0, 0.0), ball=None)
    assert request.special_action == ""
    assert ("kick_ball", "hold limit", "release_ball") in causes(p)


def test_attacker_releases_the_ball_at_the_holding_limit():
    p = planner(align_tolerance=0.01)  # hard to satisfy: aligning goes on until the limit
    t, _ = run(p, 0.1, 0.0, robot=(-0.5, 0.0, 0.0), ball=(-0.2, 0.0))
    t, _ = run(p, 0.1, t, robot=(-0.34, 0.0, 0.05), ball=(-0.2, 0.0))
    assert p.state.action == "align_to_goal"
    start = t
    while p.state.action == "align_to_goal" and t < start + 10:
        t, request = run(p, FRAME, t, robot=(-0.34, 0.0, math.pi), ball=None)  # the goal behind, the ball held
        assert p.state.action != "align_to_goal" or request.turn != 0, "turns about the ball meanwhile"
    released = [h for h in p.state.history if h.cause == "hold limit"]
    assert [(h.action, h.next_action) for h in released] == [("align_to_goal", "release_ball")], "the goal is behind"
    assert released[0].time - start == pytest.approx(PARAMS.holding_limit, abs=0.2), "at the limit, not before"
    assert released[0].time - start < 2.5, "well before the referee's 3 s"


def test_attacker_kicks_at_the_holding_limit_if_nearly_aligned():
    # Facing 0.15 rad right of the goal (within kick_anyway), 0.5 m from its line: the forward kick pulls 0.05 rad
    # further right (kick_forward.kick.toml), 0.1 m right of the goal's centre, so it goes in.
    p = planner(align_tolerance=0.01)
    t, _ = run(p, 0.1, 0.0, robot=(1.9, 0.0, -0.15), ball=(2.2, 0.0))
    t, _ = run(p, 0.1, t, robot=(2.06, 0.0, -0.15), ball=(2.2, 0.0))
    assert p.state.action == "align_to_goal"
    t, _ = run(p, PARAMS.holding_limit + 0.2, t, robot=(2.06, 0.0, -0.15), ball=None)
    assert ("align_to_goal", "hold limit", "kick_ball") in causes(p)


def test_attacker_lets_go_at_the_holding_limit_rather_than_kick_the_ball_out():
    # Far out near the left side line, the grab facing the goal; the align turns the wrong way and at the limit
    # faces 0.57 rad left of it (within kick_anyway): the kick model sends the ball over the side line (the
    # bench's out-of-play failure), so the ball is let go instead.
    p = planner(align_tolerance=0.01)
    t, _ = run(p, 0.1, 0.0, robot=(-1.3, 1.5, -0.2), ball=(-1.0, 1.5))
    t, _ = run(p, 0.1, t, robot=(-1.14, 1.5, -0.2), ball=(-1.0, 1.5))
    assert p.state.action == "align_to_goal"
    t, _ = run(p, PARAMS.holding_limit + 0.2, t, robot=(-1.14, 1.5, 0.2), ball=None)
    released = [(h.action, h.next_action) for h in p.state.history if h.cause == "hold limit"]
    assert released == [("align_to_goal", "release_ball")]


def test_attacker_goes_after_a_ball_that_rolls_off_the_chest():
    p = planner(kick_action="")  # no kick: aligned, it dribbles (with one it would kick at once)
    t, _ = run(p, 0.1, 0.0, robot=(-1.5, 0.0, 0.0), ball=(-1.2, 0.0))
    t, _ = run(p, 0.1, t, robot=(-1.36, 0.0, 0.0), ball=(-1.2, 0.0))
    t, _ = run(p, 0.1, t, robot=(-1.36, 0.0, 0.0), ball=(-1.2, 0.0))
    assert p.state.action == "dribble"
    t, _ = run(p, 0.1, t, robot=(-1.2, 0.0, 0.0), ball=(-0.6, 0.3))  # seen away from the chest
    assert causes(p)[-1] == ("dribble", "failed", "go_to_ball")


# --- goalie, defender, supporter --------------------------------------------------------------------


def test_goalie_stands_between_ball_and_goal_and_meets_a_shot():
    p = planner()
    goal_x = -field.FIELD_LENGTH / 2 + PARAMS.goalie_depth
    robot = (goal_x, 0.0, 0.0)
    t, request = run(p, 0.2, 0.0, robot=robot, ball=(0.0, 1.5), number=1)
    assert p.state.role == "goalie" and p.state.action == "guard_goal"
    assert request.left > 0, "steps left, towards the line from the goal to the ball"
    # A shot from the left wing towards the right post: met where it will pass the goalie.
    t, request = roll(p, 0.3, t, robot, (-1.0, 1.0), (-1.0, -0.9))
    assert request.left < 0, "steps right, where the shot will cross"
    assert p.state.action == "guard_goal"
    # Still rolling in, near the goal: blocked where it will pass (y = 0.15), not run at.
    t, request = roll(p, 0.2, t, robot, (-2.0, 0.4), (-1.0, -0.5))
    assert p.state.action == "guard_goal" and request.left > 0
    # A ball lying still (its velocity estimate a shot's, but its places not moving) is no shot: the goalie
    # holds its place between the ball and the goal (to the left), not where that velocity would take it.
    t, request = run(p, 0.3, t, robot=robot, ball=(-1.0, 1.0), ball_velocity=(-1.0, -0.9), number=1)
    assert request.left > 0


def roll(
    p: MultiLayerPlanner,
    seconds: float,
    start: float,
    robot: tuple[float, float, float],
    ball: tuple[float, float],
    velocity: tuple[float, float],
) -> tuple[float, MotionRequest]:
    """As `run`, for goalie `p` at `robot`, the ball rolling from field point `ball` at `velocity` (m/s)."""
    t, request = start, MotionRequest()
    while t < start + seconds - 1e-9:
        dt = t - start
        place = (ball[0] + velocity[0] * dt, ball[1] + velocity[1] * dt)
        request = p.step(scene(t, robot, place, ball_velocity=velocity, number=1))
        t += FRAME
    return t, request


def shot_requests(believed: tuple[float, float, float], truth: tuple[float, float, float]) -> list[MotionRequest]:
    """The goalie's requests, frame by frame, while a ball rolls at it from (-1.0, -0.2) at 1 m/s to pass the
    goal line at y = -0.15 (field frame), the goalie at `truth` believing itself at `believed`."""
    p, out = planner(), []
    start, velocity = (-1.0, -0.2), (-1.0, 0.05 / 1.5)
    for i in range(20):  # 0.67 s: the ball comes within 0.5 m of the goalie
        t = i * FRAME
        ball = (start[0] + velocity[0] * t, start[1] + velocity[1] * t)
        out.append(p.step(scene(t, believed, ball, ball_velocity=velocity, truth=truth, number=1)))
        assert p.state.action == "guard_goal"
    return out


def test_goalie_blocks_a_shot_where_it_passes_it_whatever_its_pose_estimate():
    """The block is worked out in the robot frame: 0.35 m of error in the pose estimate (as S-Loc has had in the
    bench's shots) changes none of its steps; the goalie 0.3 m right of the goal centre steps left."""
    goal_x = -field.FIELD_LENGTH / 2 + PARAMS.goalie_depth
    truth = (goal_x, -0.3, 0.0)
    right = shot_requests(truth, truth)
    off = shot_requests((goal_x, 0.05, 0.2), truth)
    block = slice(4, None)  # from the 5th frame: the ball's places span SHOT_SPAN (10 cm at 1 m/s)
    assert all(r.left > 0.1 and r.turn == 0.0 for r in right[block])  # to the shot line's point nearest to it
    steps = [v for r in right[block] for v in (r.forward, r.left, r.turn)]
    assert steps == pytest.approx([v for r in off[block] for v in (r.forward, r.left, r.turn)])


def test_a_still_ball_whose_velocity_swings_and_a_shot_going_wide_are_not_blocked():
    goal_x = -field.FIELD_LENGTH / 2 + PARAMS.goalie_depth
    guard = GuardGoal(PARAMS)
    for i in range(10):  # a ball lying 1 m out, its velocity estimate swinging as My Environment's does
        swing = (-0.35, 0.5) if i % 2 else (0.3, -0.5)
        inputs = scene(i * FRAME, (goal_x, 0.0, 0.0), (goal_x + 1.0, 0.1), ball_velocity=swing, number=1)
        assert guard.crossing(WorldModel.build(inputs, BallMemory(), PARAMS.ball_lost_time)) is None
    wide = scene(1.0, (goal_x, 0.0, 0.0), (goal_x + 1.0, 1.0), ball_velocity=(-1.0, 0.0), number=1)
    assert guard.crossing(WorldModel.build(wide, BallMemory(), PARAMS.ball_lost_time)) is None  # 1 m to the side


def test_a_shot_line_is_fitted_to_places_spanning_enough_of_its_way():
    (x, y), (vx, vy) = fit_shot([(0.0, 1.0, 0.3), (0.1, 0.8, 0.26), (0.2, 0.6, 0.22)])
    assert (x, y, vx, vy) == pytest.approx((0.6, 0.22, -2.0, -0.4))
    assert fit_shot([(0.0, 1.0, 0.3), (0.1, 0.98, 0.3), (0.2, 0.96, 0.3)]) is None  # 4 cm: too short to fit to
    assert fit_shot([(0.0, 1.0, 0.3), (0.1, 0.8, 0.3)]) is None


def test_goalie_clears_a_ball_near_the_goal_then_guards_again():
    p = planner()
    robot = (-field.FIELD_LENGTH / 2 + 0.2, 0.0, 0.0)
    t, _ = run(p, 0.2, 0.0, robot=robot, ball=(-2.0, 0.2), number=1)
    assert causes(p)[-1] == ("guard_goal", "ball near", "go_to_ball")
    t, _ = run(p, 0.2, t, robot=robot, ball=(0.5, 0.0), number=1)  # the ball goes far: back in goal
    assert causes(p)[-1] == ("go_to_ball", "interrupted", "guard_goal")


def test_defender_holds_its_line_and_clears_a_near_ball_in_our_half():
    p = planner()
    t, request = run(p, 0.2, 0.0, robot=(-1.3, 0.0, 0.0), ball=(1.5, 1.0), number=3)
    assert p.state.role == "defender" and p.state.action == "defend_position"
    t, _ = run(p, 0.2, t, robot=(-1.3, 0.0, 0.0), ball=(-0.9, 0.1), number=3)
    assert causes(p)[-1] == ("defend_position", "ball near", "go_to_ball")
    t, _ = run(p, 0.2, t, robot=(-1.3, 0.0, 0.0), ball=(0.6, 0.1), number=3)  # gone up-field: back to the line
    assert causes(p)[-1] == ("go_to_ball", "interrupted", "defend_position")


def test_the_clears_and_the_baseline_kick_as_the_ball_lies_and_a_clear_that_timed_out_goes_to_the_ball():
    """The goalie's and defender's clears and the baseline's chaser make their kick not aimed (no turn to the
    opponent goal in front of ours); the attacker's and the passer's are aimed. A clear's set-up that ran out of time
    (no kick played) goes to the ball afresh, one still holding the ball lets go."""
    factory = PlanFactory(PARAMS)
    world = WorldModel.build(scene(0.0, (-1.3, 0.0, 0.0), (-0.9, 0.1)), BallMemory(), PARAMS.ball_lost_time)
    for name, aimed in (("goalie", False), ("defender", False), ("attacker", True), ("passer", True)):
        role = factory.role(name)
        kick = factory.action("kick_ball")
        role.entered(kick)
        assert kick.aimed is aimed, name
        if not aimed:
            assert role.next_action("kick_ball", Cause.TIMEOUT, world) == "go_to_ball", name
            assert role.next_action("kick_ball", Cause.HOLD_LIMIT, world) == "release_ball", name
    chaser = BallChaser(PARAMS, tracker=Crisp()).make_role(Chaser.name)
    kick = factory.action("kick_ball")
    chaser.entered(kick)
    assert kick.aimed is False, "the baseline as before the set-up held an aim"


def test_supporter_follows_behind_the_ball_and_searches_a_lost_one():
    p = planner()
    robot = (-2.0, 0.7, 0.0)
    t, request = run(p, 0.2, 0.0, robot=robot, ball=(1.0, 0.0), number=4)  # its place: (0, 0.7)
    assert p.state.role == "supporter" and p.state.action == "support_position"
    assert request.forward > 0, "moves up behind the ball"
    t, _ = run(p, PARAMS.ball_lost_time + 0.2, t, robot=robot, ball=None, number=4)
    assert p.state.action == "support_position", "lost a moment ago: its place behind the last sighting still"
    t, _ = run(p, PARAMS.team_ball_age - PARAMS.ball_lost_time, t, robot=robot, ball=None, number=4)
    assert ("support_position", "ball lost", "search_ball") in causes(p)


# --- game states ----------------------------------------------------------------------------------


@pytest.mark.parametrize("state", ["INITIAL", "FINISHED", "STANDBY"])
def test_initial_and_finished_stand(state):
    p = planner()
    _, request = run(p, 0.5, 0.0, robot=(-1.0, 0.0, 0.0), ball=(0.0, 0.0), state=state)
    assert request.special_action == "stand" and not request.head.scan
    assert p.state.role == "standing" and p.state.game_state == state


def test_ready_walks_towards_the_kickoff_position_and_stops_there():
    p = planner()
    target = field.kickoff_position(2, kicking=True)
    robot = (-2.0, 0.5, 0.0)
    _, request = run(p, 0.2, 0.0, robot=robot, ball=None, state="READY")
    assert p.state.role == "ready" and p.state.action == "go_to_kickoff"
    tx, ty = local(robot, target[:2])
    walk_dir = math.atan2(request.left, request.forward)
    assert request.forward > 0 and abs(math.remainder(walk_dir - math.atan2(ty, tx), math.tau)) < 0.3
    _, request = run(p, 0.2, 1.0, robot=target, ball=None, state="READY")
    assert request.special_action == "stand", "arrived: stands"


def test_set_stands_and_watches_the_ball():
    p = planner()
    _, request = run(p, 0.2, 0.0, robot=(-1.0, 0.0, 0.0), ball=(0.0, 0.5), state="SET")
    assert request.special_action == "stand"
    assert request.head.pan == pytest.approx(math.atan2(0.5, 1.0), abs=0.05), "the head follows the ball"
    t, request = run(p, PARAMS.ball_lost_time + 0.2, 1.0, robot=(-1.0, 0.0, 0.0), ball=None, state="SET")
    assert request.special_action == "stand"
    assert request.head.scan, "no ball: the head scans the field"


def test_a_penalised_robot_stands_until_unpenalised_then_starts_afresh():
    p = planner()
    t, _ = run(p, 1.0, 0.0, robot=(-1.0, 0.0, 0.0), ball=(0.0, 0.0))
    assert p.state.action == "go_to_ball"
    t, request = run(p, 2.0, t, robot=(-1.0, 0.0, 0.0), ball=(0.0, 0.0), penalty="PUSHING")
    assert request.special_action == "stand" and (request.forward, request.left, request.turn) == (0, 0, 0)
    assert p.state.game_state == "PENALISED" and p.state.role == "standing"
    t, request = run(p, FRAME, t, robot=(-1.0, 1.8, -math.pi / 2), ball=None)
    assert p.state.role == "attacker" and p.state.action == "search_ball", "the attacker again, from the start"


# --- the planner's interface ---------------------------------------------------------------------


def test_without_a_pose_the_attacker_still_goes_to_the_ball():
    p = planner()
    _, request = run(p, 0.3, 0.0, robot=None, ball=None)
    inputs = scene(0.4, None, None)
    ball = EnvironmentObject("ball", "ball", 1.0, 0.4, 0.9, 10, 0.0, (0.0, 0.0))
    request = p.step(dataclasses.replace(inputs, environment=Environment(0.4, 12, (ball,))))
    assert p.state.action == "go_to_ball" and request.turn > 0


def test_a_station_can_hold_the_head_and_give_it_back():
    p = planner()
    p.head = HeadRequest(tilt=-0.5, pan=0.7)
    _, request = run(p, 0.2, 0.0, robot=(-1.0, 0.0, 0.0), ball=(0.0, 0.0))
    assert (request.head.tilt, request.head.pan) == (-0.5, 0.7) and p.head.pan == 0.7
    p.head = HeadRequest(scan=True)  # head_scan on: the planner's again
    _, request = run(p, 0.2, 1.0, robot=(-1.0, 0.0, 0.0), ball=(0.0, 0.0))
    assert request.head.pan == pytest.approx(0.0, abs=0.05), "tracks the ball dead ahead"


def test_planner_state_is_a_registered_message_that_survives_the_wire():
    p = planner()
    run(p, 1.0, 0.0, robot=(-1.0, 0.0, 0.0), ball=(0.0, 0.0))
    state = p.state
    assert isinstance(state, PlannerState) and state.history
    assert decode(encode(state, 1)).message == state


def test_the_shipped_planner_toml_loads_and_a_broken_one_names_file_and_key(tmp_path):
    assert PlannerParams.load().role_for(1) == "goalie"
    bad = tmp_path / "planner.toml"
    bad.write_text('[planner]\nrole_2 = "striker"\n')
    with pytest.raises(ConfigError, match=r"planner.toml: planner.role_2: must be one of goalie"):
        PlannerParams.load(bad)
    bad.write_text("[planner]\nholding_limit = -3\n")
    with pytest.raises(ConfigError, match=r"planner.holding_limit: must be in 0.1..30 s"):
        PlannerParams.load(bad)
    bad.write_text("[planner\n")
    with pytest.raises(ConfigError, match=r"planner.toml: \(syntax\)"):
        PlannerParams.load(bad)


def test_causes_are_the_report_s_halts():
    assert {c.value for c in Cause} >= {"success", "timeout", "ball lost", "hold limit"}
