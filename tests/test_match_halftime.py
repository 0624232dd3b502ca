"""Half time (issue 15): the teams change ends, and the officials carry every robot to its kick-off place in its
new half (station/match/placement.py, the runner's half-time part); at SET a robot not in a legal kick-off
position is placed by the referee. The places themselves, the GameController's half time, and a whole match of
real cerberus-sim and cerberus-player processes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from protocol import field
from protocol.messages import Pose2D, WorldTruth
from station.match.game_controller import GOALIE, GameController, GameSettings
from station.match.placement import illegal_at_kick_off, kickoff_place, parking_place, return_place
from station.match.referee import in_own_penalty_area, own_goal_sign
from station.match.rules import Call
from station.match.runner import Match, MatchConfig

HALF_X, HALF_Y = field.FIELD_LENGTH / 2, field.FIELD_WIDTH / 2
ROBOTS = [(colour, number) for colour in ("red", "blue") for number in range(1, 5)]
IN_PLACE = 0.1  # m: a robot this near its kick-off place stands there
CARRIED = 1.0  # s of game time after half time: the officials have carried every robot (8 + 8 commands, a frame each)


@pytest.mark.parametrize("first_half", [True, False])
def test_kick_off_places_are_in_each_team_s_own_half_and_the_goalies_in_their_goals(first_half: bool) -> None:
    for kicking in ("red", "blue"):
        places = {robot: kickoff_place(*robot, first_half, kicking) for robot in ROBOTS}
        for (colour, number), (x, y, theta) in places.items():
            sign = own_goal_sign(colour, first_half)
            assert sign * x > 0 and abs(x) < HALF_X and abs(y) < HALF_Y, f"{colour} {number} at ({x}, {y})"
            assert math.cos(theta) == pytest.approx(-sign), "facing the goal it attacks"
            assert illegal_at_kick_off(Pose2D(x, y, theta), colour, first_half, kicking) is None
            if number == GOALIE:
                assert in_own_penalty_area(x, y, colour, first_half), f"{colour}'s goalie in its goal"
        for a in places:
            for b in places:
                assert a == b or math.dist(places[a][:2], places[b][:2]) > 0.3, f"{a} and {b} one on the other"
        # The kicking team's player 2 stands behind the ball on the centre spot, the other's further back.
        kicker = places[(kicking, 2)]
        other = places[("blue" if kicking == "red" else "red", 2)]
        assert math.hypot(kicker[0], kicker[1]) < field.CENTRE_CIRCLE_RADIUS + 0.1 < math.hypot(other[0], other[1])


def test_half_time_turns_every_team_s_places_to_the_other_end() -> None:
    for colour, number in ROBOTS:
        first, second = kickoff_place(colour, number, True, "red"), kickoff_place(colour, number, False, "red")
        assert (second[0], second[1]) == pytest.approx((-first[0], -first[1]))
        parked_first, parked_second = parking_place(colour, number, True), parking_place(colour, number, False)
        assert abs(parked_first[1]) > HALF_Y and abs(parked_first[1]) < field.CARPET_WIDTH / 2, "on the border"
        assert parked_second[0] == -parked_first[0] and parked_second[1] == parked_first[1]
        assert own_goal_sign(colour, False) * parked_second[0] > 0, "beside its new half"
    x, y, theta = return_place("blue", False, ball_y=0.5)
    assert x < 0 and y == pytest.approx(-HALF_Y + 0.15) and theta == pytest.approx(math.pi / 2)


def test_illegal_kick_off_positions_are_named() -> None:
    # Second half: red defends the sky-blue goal at +x, blue the yellow one at -x; blue kicks off.
    assert "opponents' half" in illegal_at_kick_off(Pose2D(-0.5, 0.0, 0.0), "red", False, "blue")
    assert "off the field" in illegal_at_kick_off(Pose2D(0.5, HALF_Y + 0.1, 0.0), "red", False, "blue")
    assert "centre circle" in illegal_at_kick_off(Pose2D(0.1, 0.0, 0.0), "red", False, "blue")
    assert illegal_at_kick_off(Pose2D(-0.1, 0.0, 0.0), "blue", False, "blue") is None  # the kicker may
    assert illegal_at_kick_off(Pose2D(0.5, 0.0, 0.0), "red", False, "blue") is None


def test_no_penalty_outlasts_half_time() -> None:
    gc = GameController(GameSettings(half=10.0, ready_time=1.0, set_time=1.0, penalty_time=30.0))
    gc.start(0.0)
    gc.update(1.0)  # SET
    gc.update(2.0)  # PLAYING from 2 s
    assert gc.state == "PLAYING"
    gc.penalise("red", 2, Call.BALL_HOLDING, 8.0, "staged")
    gc.update(12.0)  # half time, 26 s of the penalty left
    assert not gc.first_half and gc.penalty("red", 2) is None
    kinds = [(e.kind, e.colour, e.number) for e in gc.events if e.time == 12.0]
    assert kinds.index(("released", "red", 2)) < kinds.index(("half", None, None)), "released as the half ends"


class WatchedMatch(Match):
    """A match that keeps the world's truth of the frame each state of the second half began in (as the
    officials saw it, before they acted on it), and how near each robot came to its new kick-off place in the
    first CARRIED s of the second half."""

    def __init__(self, config: MatchConfig) -> None:
        super().__init__(config)
        self.second_half: dict[str, WorldTruth] = {}
        self.nearest: dict[tuple[str, int], float] = {}  # m, each robot's nearest to its kick-off place, CARRIED s

    def _frame(self, truth: WorldTruth) -> None:
        super()._frame(truth)
        if self.gc.first_half:
            return
        self.second_half.setdefault(self.gc.state, truth)
        if truth.time - self.second_half["READY"].time <= CARRIED:
            for robot in truth.robots:
                x, y, _ = kickoff_place(robot.colour, robot.number, False, self.gc.kicking)
                off = math.dist((robot.pose.x, robot.pose.y), (x, y))
                key = (robot.colour, robot.number)
                self.nearest[key] = min(self.nearest.get(key, math.inf), off)


def test_at_half_time_the_officials_carry_every_robot_to_its_new_half(tmp_path: Path) -> None:
    config = MatchConfig(
        red="cerberus",
        blue="fixed",  # our planner on both sides, roles by number on blue's
        players=2,
        half=6.0,
        ready_time=45.0,  # READY ends when all stand still (the runner's READY_MIN, SETTLE_TIME), or after this
        percepts="model",
        seed=5,
        summary=tmp_path / "summary.json",
        red_team=63,
        blue_team=64,  # team ports no other test uses
    )
    match = WatchedMatch(config)
    result = match.run(progress=lambda _line: None)
    calls = json.loads((tmp_path / "summary.json").read_text())["calls"]
    half_time = next(c["time"] for c in calls if c["kind"] == "half")
    second = [c for c in calls if c["time"] >= half_time]
    states = [c["text"] for c in second if c["kind"] == "state"]
    assert states[0].startswith("READY: second half, blue kicks off"), states
    assert states[2] == "PLAYING: kick-off for blue", "the team that did not kick off first kicks off the second half"
    assert not [c for c in calls if c["kind"] == "command_failed"]
    # The start of the second half: within CARRIED s of half time every robot stood at its kick-off place in its
    # new half (the goalies' places are in their goals: the tests above).
    assert len(match.nearest) == 4 and max(match.nearest.values()) < IN_PLACE, match.nearest
    # At SET, after READY (each player on its own), every robot is still in its new half. Not asserted: that the
    # goalies are still in their goals. Carried, a player's localization is kidnapped (its estimate turned with
    # the frame at the change of ends, player/core.py, as if it had stayed put), and a goalie may wander in READY
    # till it recovers: in one of four runs the red goalie walked into its goal, fell and was taken out.
    at_set = match.second_half["SET"]
    assert len(at_set.robots) == 4
    for robot in at_set.robots:
        where = f"{robot.colour} {robot.number} at ({robot.pose.x:.2f}, {robot.pose.y:.2f}) at SET"
        assert own_goal_sign(robot.colour, False) * robot.pose.x > 0, f"{where}: not in its new half"
    assert result.team_messages["red"] > 0, "the players played (cerberus talks in PLAYING only)"
    assert result.crashes == {}
