"""The kick's set-up (player/planner/actions/kick_ball.py, BasicSkills.place_ball) driven with synthetic world
models: it holds the aim while it walks the ball to the kick's spot, does not start the hold over once the ball is
off the chin, and when its time is up does not kick a ball that lies far off the spot. No simulator here (the
simulated kick is tests/test_kick_sim.py; the set-up's accuracy is tests/bench/kicks.py's)."""

from __future__ import annotations

import math

import pytest

from player.config_file import ConfigError
from player.planner.actions.action import Cause
from player.planner.actions.kick_ball import SETTLE, KickBall, turn_time
from player.planner.basic_skills import BasicSkills, kick_spots
from player.planner.params import PlannerParams
from player.planner.world_model import Ball, WorldModel
from protocol.messages import GameState, MotionRequest

PARAMS = PlannerParams()
SPOT = kick_spots()[PARAMS.kick_action]  # m, robot frame
FRAME = 1.0 / 30.0  # s


def world(time: float, ball: tuple[float, float] | None, goal_bearing: float = 0.0) -> WorldModel:
    """A frame with the ball seen at robot-frame `ball` (None: not seen) and the goal 1.5 m away at `goal_bearing`."""
    seen = None if ball is None else Ball(ball[0], ball[1], (0.0, 0.0), 0.0)
    goal = (1.5 * math.cos(goal_bearing), 1.5 * math.sin(goal_bearing))
    return WorldModel(time, GameState("PLAYING"), 2, 1, None, seen, seen, goal, None)


def steps(kick: KickBall, skills: BasicSkills, start: float, seconds: float, **frame: object) -> tuple[float, object]:
    """Step `kick` for `seconds` with the same frame; the time after and the last step."""
    t, step = start, None
    while t < start + seconds - 1e-9:
        step = kick.step(world(t, **frame), skills)  # type: ignore[arg-type]
        if isinstance(step, Cause):
            return t, step
        t += FRAME
    return t, step


def fresh() -> tuple[KickBall, BasicSkills]:
    return KickBall(PARAMS), BasicSkills(PARAMS)


def test_the_set_up_turns_to_the_aim_within_its_limit_and_kicks_only_once_aimed():
    kick, skills = fresh()
    t, step = steps(kick, skills, 0.0, 0.5, ball=SPOT, goal_bearing=0.3)  # at the spot, the goal 0.3 rad left
    assert isinstance(step, MotionRequest) and step.special_action == "", "no kick: not aimed"
    assert step.turn == PARAMS.kick_setup_turn, "turns left towards the aim, at the set-up's limit"
    t, step = steps(kick, skills, t, 0.1, ball=SPOT, goal_bearing=-0.03)  # aimed now (within kick_setup_aim)
    assert isinstance(step, MotionRequest) and (step.forward, step.left, step.turn) == (0.0, 0.0, 0.0), "stands"
    t, step = steps(kick, skills, t, SETTLE + 0.1, ball=SPOT, goal_bearing=-0.03)
    assert isinstance(step, MotionRequest) and step.special_action == PARAMS.kick_action


def test_no_turn_while_the_ball_lies_beside_the_paws_or_unseen():
    kick, skills = fresh()
    _, step = steps(kick, skills, 0.0, 0.2, ball=None, goal_bearing=0.3)
    assert isinstance(step, MotionRequest) and step.forward < 0 and step.turn == 0.0, "backs off, not turning"
    beside = (SPOT[0] - 0.04, SPOT[1])
    _, step = steps(kick, skills, 0.2, 0.1, ball=beside, goal_bearing=0.3)
    assert isinstance(step, MotionRequest) and step.forward < 0 and step.turn == 0.0 and step.left == 0.0


def test_a_turn_with_the_ball_at_the_spot_walks_with_the_ball_s_swing():
    """The ball at the spot (x, y) = (0.17, -0.10) m, the aim 0.3 rad left: the robot turns left at w > 0. A ball
    lying still on the field appears, in the turning robot's frame, to move at -w z x (x, y) = (w y, -w x) m/s; the
    walk (forward, left) moves it by -(forward, left). To keep it at the spot the two cancel: forward = w y and
    left = -w x, so with the spot right of the axis (y < 0) and ahead (x > 0) both are negative: the robot backs
    and steps right as it turns left, orbiting the ball."""
    _, skills = fresh()
    ball = Ball(SPOT[0], SPOT[1], (0.0, 0.0), 0.0)
    request = skills.place_ball(ball, SPOT, 0.3)
    w = request.turn
    assert w > 0, "turns left, towards the aim"
    assert request.forward < 0 and request.left < 0, f"forward {request.forward:.3f}, left {request.left:.3f}"
    assert math.isclose(request.forward, w * SPOT[1]) and math.isclose(request.left, -w * SPOT[0])


def test_off_the_chin_the_hold_is_over_for_the_whole_set_up():
    """The spot lies beside the chin: a sighting within the chin's margin on the way there (the estimate's error,
    HOLD_MARGIN) does not begin the hold again, nor send the robot straight back off the ball anew."""
    kick, skills = fresh()
    t, _ = steps(kick, skills, 0.0, 0.3, ball=(0.14, 0.0))  # at the chin: the hold begins
    assert kick.held is not None
    t, _ = steps(kick, skills, t, 0.1, ball=(0.24, 0.0))  # seen off the chin: over
    assert kick.held is None
    _, step = steps(kick, skills, t, 0.1, ball=(0.172, -0.071))  # within the chin's margin, on the spot's line
    assert kick.held is None, "no new hold"
    assert isinstance(step, MotionRequest) and step.forward > 0, "closes in on the spot, not backing off again"


def test_a_ball_back_at_the_chin_and_on_there_is_let_go_before_the_referee_s_call():
    """Off the chin, then walked in onto it again and kept there (in a match a set-up stood 1 s so, timed out, and
    the grab that followed began its own hold: called 3 s after the ball came back): the set-up halts with
    HOLD_LIMIT (the role lets go) once the ball has lain back at the chin holding_limit, short of the rule's 3 s."""
    kick, skills = fresh()
    t, _ = steps(kick, skills, 0.0, 0.3, ball=(0.14, 0.0))
    t, _ = steps(kick, skills, t, 0.2, ball=(0.24, 0.0))  # released
    back = t
    t, step = steps(kick, skills, t, 3.0, ball=(0.18, -0.01))  # back at the chin (the referee's 0.05 m)
    assert step is Cause.HOLD_LIMIT, step
    assert PARAMS.holding_limit <= t - back <= PARAMS.holding_limit + 0.1
    # Passing the chin's margin on the way to the spot is no hold: the set-up goes on.
    kick, skills = fresh()
    t, _ = steps(kick, skills, 0.0, 0.3, ball=(0.14, 0.0))
    t, _ = steps(kick, skills, t, 0.2, ball=(0.24, 0.0))
    t, step = steps(kick, skills, t, 0.5, ball=(0.18, -0.01))
    t, step = steps(kick, skills, t, PARAMS.holding_limit, ball=(SPOT[0], SPOT[1] + 0.03))
    assert not isinstance(step, Cause), step


def test_time_up_with_the_ball_back_at_the_chin_lets_go():
    """The set-up's time running out with the ball back at the chin: HOLD_LIMIT (let go), not TIMEOUT (which sends
    the role to grab the ball where it lies, beginning a hold the referee's clock does not know of)."""
    kick, skills = fresh()
    t, _ = steps(kick, skills, 0.0, 0.3, ball=(0.14, 0.0))
    t, _ = steps(kick, skills, t, PARAMS.kick_setup_time - 0.5, ball=(0.3, 0.0))  # released, never at the spot
    _, step = steps(kick, skills, t, 1.0, ball=(0.18, -0.01))
    assert step is Cause.HOLD_LIMIT, step


def test_sideways_first_then_in():
    _, skills = fresh()
    request = skills.place_ball(Ball(SPOT[0] + 0.06, SPOT[1] + 0.1, (0.0, 0.0), 0.0), SPOT, 0.0)
    assert request.forward == 0.0 and request.left > 0, "off the spot's line: sideways only"
    request = skills.place_ball(Ball(SPOT[0] + 0.06, SPOT[1] + 0.01, (0.0, 0.0), 0.0), SPOT, 0.0)
    assert request.forward > 0, "on its line: closes in"


def test_time_up_kicks_a_ball_near_the_spot_nearly_aimed():
    kick, skills = fresh()
    near = (SPOT[0] + 1.5 * PARAMS.kick_setup_tolerance, SPOT[1])  # outside the tolerance, within twice it
    nearly = 1.5 * PARAMS.kick_setup_aim  # rad: likewise
    limit = PARAMS.kick_setup_time + turn_time(nearly, PARAMS)
    t, step = steps(kick, skills, 0.0, limit + 0.1, ball=near, goal_bearing=nearly)
    assert isinstance(step, MotionRequest) and step.special_action == PARAMS.kick_action


def test_time_up_with_the_aim_far_off_gives_up_rather_than_kick():
    """The goal stays 0.3 rad off (the turn gets nowhere): after kick_setup_time and the turn's own time, no kick."""
    kick, skills = fresh()
    limit = PARAMS.kick_setup_time + turn_time(0.3, PARAMS)
    t, step = steps(kick, skills, 0.0, limit + 0.1, ball=SPOT, goal_bearing=0.3)
    assert step is Cause.TIMEOUT, f"the ball at the spot, the goal 0.3 rad off: no kick ({step})"
    assert t == pytest.approx(limit, abs=FRAME), "at the set-up's time and the turn's, not before"
    assert kick.asked is None, "the kick was never asked"


def test_a_large_turn_gets_more_time_from_the_release_up_to_the_set_up_s_own():
    """A start 0.75 rad off the goal (the kicks bench's) turned at kick_setup_turn after the ball's release: at
    kick_setup_time it was still 0.36 rad off, and the set-up gave up. Now the turn's own time is added."""
    assert turn_time(0.75, PARAMS) == pytest.approx(0.75 / PARAMS.kick_setup_turn)
    assert turn_time(-3.0, PARAMS) == PARAMS.kick_setup_time, "at most the set-up's time again"
    assert turn_time(None, PARAMS) == 0.0, "no aim held, no turn"
    kick, skills = fresh()
    t, step = steps(kick, skills, 0.0, PARAMS.kick_setup_time + 0.5, ball=SPOT, goal_bearing=0.75)
    assert isinstance(step, MotionRequest) and step.turn > 0, f"still turning to the aim ({step})"
    t, step = steps(kick, skills, t, 1.0, ball=SPOT, goal_bearing=0.02)  # aimed now
    assert isinstance(step, MotionRequest) and step.special_action == PARAMS.kick_action, "kicked"


def test_an_unaimed_kick_gets_no_more_time():
    kick, skills = fresh()
    kick.aimed = False
    far = (SPOT[0] + 0.05, SPOT[1] + 0.05)
    t, step = steps(kick, skills, 0.0, PARAMS.kick_setup_time + 0.1, ball=far)
    assert step is Cause.TIMEOUT and t == pytest.approx(PARAMS.kick_setup_time, abs=FRAME)


def test_a_kick_not_aimed_neither_turns_nor_waits_for_the_aim():
    """A clear (the role makes the kick not aimed): the ball at the spot, the goal 0.5 rad off, it stands still for
    SETTLE and kicks, well within the set-up's time."""
    kick, skills = fresh()
    kick.aimed = False
    t, step, turns = 0.0, None, []
    while t < SETTLE + 0.5 and not (isinstance(step, MotionRequest) and step.special_action):
        step = kick.step(world(t, SPOT, goal_bearing=0.5), skills)
        assert isinstance(step, MotionRequest), step
        turns.append(step.turn)
        t += FRAME
    assert isinstance(step, MotionRequest) and step.special_action == PARAMS.kick_action, "kicked"
    assert t < SETTLE + 0.2 and max(map(abs, turns)) == 0.0, "no turn, no wait for the aim"


def test_time_up_with_the_ball_far_off_the_spot_gives_up_rather_than_kick():
    kick, skills = fresh()
    far = (SPOT[0] + 0.05, SPOT[1] + 0.05)
    t, step = steps(kick, skills, 0.0, PARAMS.kick_setup_time + 0.1, ball=far)
    assert step is Cause.TIMEOUT, f"no blind kick ({step})"
    assert kick.asked is None, "the kick was never asked"


def test_no_set_up_time_kicks_at_once():
    params = PlannerParams(kick_setup_time=0.0)
    kick, skills = KickBall(params), BasicSkills(params)
    _, step = steps(kick, skills, 0.0, FRAME, ball=None)
    assert isinstance(step, MotionRequest) and step.special_action == params.kick_action, "kicked from the chest"


def test_a_set_up_turn_limit_of_zero_is_refused_naming_the_file_and_key(tmp_path):
    """kick_setup_turn 0 never turned: every aimed kick waited for the set-up's time-up, and then gave up unless it
    faced the aim already. The range starts at 0.1 rad/s; a kick that need not aim is the role's to say (`aimed`)."""
    path = tmp_path / "planner.toml"
    path.write_text("[planner]\nkick_setup_turn = 0.0\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"planner\.toml: planner\.kick_setup_turn: must be in 0\.1\.\.2 rad/s"):
        PlannerParams.load(path)
    path.write_text("[planner]\nkick_setup_turn = 0.1\n", encoding="utf-8")
    assert PlannerParams.load(path).kick_setup_turn == 0.1
