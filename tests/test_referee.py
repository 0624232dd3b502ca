"""The simulated referee (sim/referee.py): its geometry, its decisions on a real PyBullet ball, and --sim-referee."""

from __future__ import annotations

import logging
import time

import pytest

from protocol import field
from protocol.framing import Connection
from protocol.messages import Subscribe, TextLog
from sim.body import SimBody
from sim.config import SimConfig
from sim.referee import GOAL_PAUSE, OUT_DELAY, THROW_IN_INSET, Placement, Referee, goal_at, is_out, throw_in_point
from station.player_process import PlayerProcess
from tests.rigs import private_gc

HX, HY = field.FIELD_LENGTH / 2, field.FIELD_WIDTH / 2  # m, the goal lines and side lines
OVER = field.LINE_WIDTH / 2 + field.BALL_RADIUS  # m, a ball centre this far beyond a line's centre is wholly over it
FRAME = 1 / 30  # s, a camera frame


# --- geometry -----------------------------------------------------------------------------


def test_a_goal_is_the_ball_wholly_over_the_goal_line_between_the_posts():
    assert goal_at(HX + OVER + 0.01, 0.0) == field.SKYBLUE
    assert goal_at(-HX - OVER - 0.01, 0.3) == field.YELLOW
    assert goal_at(HX + OVER - 0.01, 0.0) is None  # still touching the line: no goal yet
    assert goal_at(HX + 0.15, field.GOAL_WIDTH / 2 + 0.05) is None  # beside the goal
    assert goal_at(HX + field.GOAL_DEPTH + 0.05, 0.0) is None  # behind the goal's back wall
    assert goal_at(0.0, 0.0) is None


def test_out_is_wholly_over_a_side_line_or_a_goal_line_outside_the_goal():
    assert not is_out(1.0, HY + OVER - 0.01) and is_out(1.0, HY + OVER + 0.01)
    assert is_out(-1.0, -HY - OVER - 0.01)
    assert is_out(HX + OVER + 0.01, 0.8)  # over the goal line beside the goal
    assert not is_out(HX + 0.15, 0.0)  # in the goal: a goal, not an out
    assert not is_out(0.0, 0.0) and not is_out(HX - 0.1, HY - 0.1)


def test_the_throw_in_point_is_inset_from_the_side_line_where_the_ball_went_out():
    inset_y = HY - THROW_IN_INSET
    assert throw_in_point(0.5, HY + 0.1) == pytest.approx((0.5, inset_y))
    assert throw_in_point(-1.2, -HY - 0.1) == pytest.approx((-1.2, -inset_y))
    assert throw_in_point(2.6, HY + 0.1) == pytest.approx((HX - THROW_IN_INSET, inset_y))  # not nearer a goal line
    # Over a goal line beside the goal: the end of that side's throw-in line, never in front of the goal.
    assert throw_in_point(HX + 0.1, 0.6) == pytest.approx((HX - THROW_IN_INSET, inset_y))
    assert throw_in_point(-HX - 0.1, -0.5) == pytest.approx((-HX + THROW_IN_INSET, -inset_y))
    for x, y in ((0.5, HY + 0.1), (HX + 0.1, 0.6), (-HX - 0.2, -HY - 0.2)):
        px, py = throw_in_point(x, y)
        assert not is_out(px, py) and goal_at(px, py) is None


# --- decisions ----------------------------------------------------------------------------


def test_a_goal_is_counted_once_and_the_ball_goes_to_the_centre_spot_after_the_pause():
    ref = Referee()
    assert ref.decide(10.0, HX + 0.15, 0.0) is None and ref.score == {field.YELLOW: 0, field.SKYBLUE: 1}
    assert ref.decide(10.0 + GOAL_PAUSE - FRAME, HX + 0.15, 0.0) is None  # the viewer sees the ball in the goal
    assert ref.score[field.SKYBLUE] == 1  # counted once, not every frame
    assert ref.decide(10.0 + GOAL_PAUSE, HX + 0.15, 0.0) == Placement(0.0, 0.0, "goal")
    assert ref.decide(10.0 + GOAL_PAUSE + FRAME, 0.0, 0.0) is None
    ref.decide(20.0, -HX - 0.15, 0.1)
    assert ref.score == {field.YELLOW: 1, field.SKYBLUE: 1}
    assert ref.score_text() == "yellow goal 1 : sky-blue goal 1"


def test_a_ball_out_for_a_moment_plays_on_and_one_out_longer_is_thrown_in_where_it_went_out():
    ref = Referee()
    assert ref.decide(1.0, 0.5, HY + 0.1) is None
    assert ref.decide(1.0 + OUT_DELAY / 2, 0.5, HY - 0.1) is None  # back in by itself
    assert ref.decide(1.0 + OUT_DELAY + FRAME, 0.5, HY - 0.1) is None
    assert ref.decide(5.0, 0.7, HY + 0.06) is None  # out again, at x 0.7
    assert ref.decide(5.0 + OUT_DELAY - FRAME, 0.9, HY + 0.5) is None
    assert ref.decide(5.0 + OUT_DELAY, 0.9, HY + 0.5) == Placement(0.7, HY - THROW_IN_INSET, "out")
    assert ref.score == {field.YELLOW: 0, field.SKYBLUE: 0}


def test_bad_delays_are_refused():
    with pytest.raises(ValueError, match="goal_pause"):
        Referee(goal_pause=-1.0)


# --- on a real PyBullet ball ----------------------------------------------------------------


def twin_bodies() -> tuple[SimBody, SimBody]:
    """Two identical bodies without camera, robot standing at (-1, 0); the first one refereed."""
    refereed, plain = (SimBody(SimConfig(camera=False)) for _ in range(2))
    refereed.referee = Referee()
    return refereed, plain


def run(bodies: tuple[SimBody, ...], seconds: float) -> None:
    """Read camera frames from every body for `seconds` of simulated time."""
    for _ in range(round(seconds / FRAME)):
        for body in bodies:
            body.read()


def test_a_ball_in_the_goal_is_counted_and_back_on_the_centre_spot_after_the_pause(caplog):
    refereed, plain = twin_bodies()
    with refereed, plain, caplog.at_level(logging.INFO, logger="sim.referee"):
        for body in (refereed, plain):
            body.place_ball(HX + 0.15, 0.1)
        run((refereed, plain), GOAL_PAUSE - 0.2)
        assert refereed.referee.score[field.SKYBLUE] == 1
        assert refereed.ground_truth().ball[0] > HX + OVER  # still in the goal while the viewer looks
        run((refereed, plain), 0.4)
        truth = refereed.ground_truth()
        assert truth.ball[:2] == pytest.approx((0.0, 0.0), abs=1e-3) and max(map(abs, truth.ball_velocity)) < 0.01
        assert truth.robot == plain.ground_truth().robot  # the robot is not touched
        assert refereed.referee.score == {field.YELLOW: 0, field.SKYBLUE: 1}
    texts = [r.getMessage() for r in caplog.records if r.name == "sim.referee"]
    assert texts[0].startswith("referee: goal in the sky-blue goal (yellow goal 0 : sky-blue goal 1)")
    assert texts[1].startswith("referee: ball on the centre spot")


def test_a_ball_rolled_over_the_side_line_comes_back_inset_where_it_went_out(caplog):
    with SimBody(SimConfig(camera=False)) as body, caplog.at_level(logging.INFO, logger="sim.referee"):
        body.referee = Referee()
        body.place_ball(0.5, HY - 0.5, 0.0, 1.0)  # rolls about 1.5 m: well over the side line
        run((body,), 0.5)
        assert not is_out(*body.ground_truth().ball[:2])
        run((body,), 0.5)
        assert is_out(*body.ground_truth().ball[:2])  # out, and left there for a moment
        run((body,), OUT_DELAY + 0.1)
        ball = body.ground_truth().ball
        assert ball[:2] == pytest.approx((0.5, HY - THROW_IN_INSET), abs=0.01)
    assert any("ball out at (0.50, 1.8" in r.getMessage() and "thrown in at (0.50, 1.40) m" in r.getMessage()
               for r in caplog.records)


def test_a_ball_on_the_field_is_never_touched(caplog):
    refereed, plain = twin_bodies()
    with refereed, plain, caplog.at_level(logging.INFO, logger="sim.referee"):
        for body in (refereed, plain):
            body.place_ball(-0.5, -0.5, 0.8, 0.6)  # rolls about 1.5 m, stops on the field
        for _ in range(90):  # 3 s
            run((refereed, plain), FRAME)
            assert refereed.ground_truth() == plain.ground_truth()
        assert refereed.ground_truth().ball[0] > 0.3  # it did roll
    assert not [r for r in caplog.records if r.name == "sim.referee"]


# --- the player option --------------------------------------------------------------------


def test_a_player_with_sim_referee_logs_the_goal_and_the_ball_back_to_the_station():
    # The attacker (player 2) of the demo, without camera and as fast as it can: it scores within seconds.
    options = ["--no-camera", "--sim-percepts", "--state", "PLAYING", "--sim-referee", *private_gc()]
    player = PlayerProcess(0, extra=options, realtime=False, quiet=True).start()
    try:
        conn = Connection.connect("127.0.0.1", player.wait_listening(60.0))
        conn.client_handshake("station")
        conn.send(Subscribe({"text_log": 100.0}))
        texts: list[str] = []
        deadline = time.monotonic() + 60.0
        while not any("ball on the centre spot" in t for t in texts) and time.monotonic() < deadline:
            try:
                message = conn.receive(timeout=0.5).message
            except TimeoutError:
                continue
            if isinstance(message, TextLog) and message.source == "sim.referee":
                texts.append(message.text)
        conn.close()
    finally:
        player.stop()
    assert texts[:2] == [
        "referee: goal in the sky-blue goal (yellow goal 0 : sky-blue goal 1); "
        "the ball goes back to the centre spot in 2 s",
        "referee: ball on the centre spot; play on (yellow goal 0 : sky-blue goal 1)",
    ], texts
