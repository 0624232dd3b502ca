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
from station.match.game_controller import GOALIE, STATE_KINDS, GameController, GameSettings
from station.match.placement import CLEARANCE, clear_place, hand_placement, kickoff_place, parking_place, return_place
from station.match.referee import RefereeCall, illegal_at_kick_off, in_own_penalty_area, own_goal_sign
from station.match.rules import Call
from station.match.runner import Match, MatchConfig
from station.player_process import WorldProcess, free_port

HALF_X, HALF_Y = field.FIELD_LENGTH / 2, field.FIELD_WIDTH / 2
ROBOTS = [(colour, number) for colour in ("red", "blue") for number in range(1, 5)]
IN_PLACE = 0.1  # m: a robot this near its kick-off place stands there
CARRIED = 1.0  # s of game time after half time: the officials have carried every robot (one command)
STAGED_OFF_SIDE = ("red", 2)  # held in the opponents' half through the first READY: placed by hand at SET
PENALISED_BEFORE = ("blue", 2)  # penalised 1 s before half time: released at half time, carried
PENALISED_AT = ("red", 1)  # penalised in the half-time frame itself: stays off through the second half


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
    # First half: red defends the yellow goal at -x, blue the sky-blue one at +x; red kicks off.
    assert "opponents' half" in illegal_at_kick_off(Pose2D(0.5, 0.0, 0.0), "red", True, "red")
    assert "off the field" in illegal_at_kick_off(Pose2D(-0.5, -HALF_Y - 0.1, 0.0), "blue", True, "red")
    assert "centre circle" in illegal_at_kick_off(Pose2D(0.1, 0.0, 0.0), "blue", True, "red")
    assert illegal_at_kick_off(Pose2D(-0.1, 0.0, 0.0), "red", True, "red") is None  # the kicker may
    # Second half: red defends the sky-blue goal at +x, blue the yellow one at -x; blue kicks off.
    assert "opponents' half" in illegal_at_kick_off(Pose2D(-0.5, 0.0, 0.0), "red", False, "blue")
    assert "off the field" in illegal_at_kick_off(Pose2D(0.5, HALF_Y + 0.1, 0.0), "red", False, "blue")
    assert "centre circle" in illegal_at_kick_off(Pose2D(0.1, 0.0, 0.0), "red", False, "blue")
    assert illegal_at_kick_off(Pose2D(-0.1, 0.0, 0.0), "blue", False, "blue") is None  # the kicker may
    assert illegal_at_kick_off(Pose2D(0.5, 0.0, 0.0), "red", False, "blue") is None


def test_a_robot_placed_by_hand_goes_to_its_defending_place_outside_the_centre_circle() -> None:
    for first_half in (True, False):
        for colour, number in ROBOTS:
            x, y, theta = hand_placement(colour, number, first_half)
            assert (x, y, theta) == kickoff_place(colour, number, first_half, "blue" if colour == "red" else "red")
            assert math.hypot(x, y) > field.CENTRE_CIRCLE_RADIUS + 0.5, f"{colour} {number}: not behind the ball"
            assert illegal_at_kick_off(Pose2D(x, y, theta), colour, first_half, colour) is None


def test_a_taken_spot_gives_way_to_a_free_one_nearer_the_own_goal() -> None:
    spot = kickoff_place("red", 3, True, "red")  # red defends -x in the first half
    assert clear_place(spot, "red", True, [(spot[0] + 0.35, spot[1])]) == spot
    x, y, theta = clear_place(spot, "red", True, [(spot[0] + 0.1, spot[1] - 0.05)])
    assert x == pytest.approx(spot[0] - CLEARANCE) and y == spot[1] and theta == spot[2]
    # The goalie's spot, taken, with no room behind it: beside it, still on the field.
    goalie = kickoff_place("blue", 1, True, "red")
    x, y, _ = clear_place(goalie, "blue", True, [goalie[:2]])
    assert abs(x) < HALF_X and abs(y) < HALF_Y and math.dist((x, y), goalie[:2]) >= CLEARANCE
    everywhere = [(a / 10, b / 10) for a in range(-30, 31) for b in range(-20, 21)]
    assert clear_place(spot, "red", True, everywhere) is None


@pytest.mark.parametrize("colour", ["green", "Red", ""])
def test_a_colour_not_red_or_blue_is_named(colour: str) -> None:
    for place in (
        lambda: parking_place(colour, 1, True),
        lambda: return_place(colour, True, 0.0),
        lambda: kickoff_place(colour, 1, True, "red"),
        lambda: kickoff_place("red", 1, True, colour),
        lambda: hand_placement(colour, 1, True),
        lambda: illegal_at_kick_off(Pose2D(0.0, 0.0, 0.0), colour, True, "red"),
    ):
        with pytest.raises(ValueError, match=f"colour {colour!r}"):
            place()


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
    assert kinds.index(("released_at_half_time", "red", 2)) < kinds.index(("half_time", None, None)), "as it ends"


def test_a_carry_is_one_world_frame_keeps_clear_of_robots_skips_a_refused_one_and_stops_at_a_link_fault() -> None:
    station_port = free_port()
    extra = ["--station-port", str(station_port), "--red", "1", "--blue", "1", "--wait-players", "0"]
    world = WorldProcess(free_port(), extra=[*extra, "--percepts", "model", "--seed", "3"], quiet=True)
    match = Match(MatchConfig(players=1, red_team=65, blue_team=66))
    stack: list = []
    world.start()
    try:
        world.wait_listening(60.0)
        match._watch_world(stack, station_port)
        truth = match._next_truth(timeout=30.0)
        assert truth is not None, "no truth from the world"
        match._see(truth)
        one_spot = (-1.0, 0.5, 0.0)  # all asked to the same spot: the second is set down beside it
        robots = [("red", 1), ("red", 3), ("blue", 1)]
        outcomes = match._carry(robots, lambda _c, _n: one_spot, truth, ball=(0.5, 0.5))
        assert outcomes[("red", 1)] == (True, "placed at (-1.00, 0.50)")
        plain, text = outcomes[("red", 3)]  # there is no red 3: refused alone, the others placed
        assert not plain and "no robot 'red' 3 in this world" in text and text.endswith("left where it stood"), text
        plain, text = outcomes[("blue", 1)]
        assert not plain and text.endswith("was taken"), text
        assert match._poses[("blue", 1)][0] > -1.0, "shifted towards blue's own goal (+x in the first half)"
        assert match._moved == {("red", 1), ("blue", 1)} and match._ball_at == (0.5, 0.5)
        # Every robot and the ball stand where they were put in the first frame that comes after the command.
        after = match._next_truth(timeout=10.0)
        while after is not None and after.frame <= truth.frame:
            after = match._next_truth(timeout=10.0)
        while match._truths:  # the newest frame: after the command's answer
            after = match._next_truth(timeout=0.0)
        assert after is not None
        for robot in after.robots:
            assert math.dist((robot.pose.x, robot.pose.y), match._poses[(robot.colour, robot.number)]) < 0.03
        assert math.dist(after.ball[:2], (0.5, 0.5)) < 0.05
        assert not [c for c in match.result.calls if c["kind"] == "command_failed"], "a refusal in a batch is no fault"
        refused = [c["text"] for c in match.result.calls if c["kind"] == "placement_refused"]
        assert len(refused) == 1 and refused[0].startswith("place_robots red 3: "), refused
        world.stop()
        outcomes = match._carry([("red", 1), ("blue", 1)], lambda c, n: kickoff_place(c, n, True, "red"), truth)
        assert outcomes == {key: (False, "not placed: a link fault stopped the carry") for key in outcomes}
        assert set(outcomes) == {("red", 1), ("blue", 1)}
        failed = [c for c in match.result.calls if c["kind"] == "command_failed"]
        assert len(failed) == 1 and match.result.carries_stopped == 1, "one command, one fault"
        stopped = [c["text"] for c in match.result.calls if c["kind"] == "carry_stopped"]
        assert stopped == ["carrying red 1, blue 1: a link fault; the carry stops, the robots stay where they stood"]
    finally:
        for stop in reversed(stack):
            stop()
        world.stop()


class WatchedMatch(Match):
    """A match that keeps the world's truth of the frame each state of the second half began in (as the
    officials saw it, before they acted on it), and how near each robot came to its new kick-off place in the
    first CARRIED s of the second half. Staged, as the officials would: STAGED_OFF_SIDE is put into the
    opponents' half at the first READY and held there (the world's place_robot and hold), till PLAYING; the
    referee penalises PENALISED_BEFORE 1 s of play before half time and PENALISED_AT in the half-time frame."""

    def __init__(self, config: MatchConfig) -> None:
        super().__init__(config)
        self.second_half: dict[str, WorldTruth] = {}
        self.nearest: dict[tuple[str, int], float] = {}  # m, each robot's nearest to its kick-off place, CARRIED s
        self.last_set: WorldTruth | None = None  # the first half's last frame in SET (after the placements)
        self.commands: list[tuple[float, str]] = []  # (s of game time of the frame, name) of every world command
        self._frame_time = 0.0
        self._staged: set[str] = set()
        judge = self.referee.judge
        self.referee.judge = lambda truth, gc: [*judge(truth, gc), *self._staged_penalties(truth)]  # type: ignore

    def _staged_penalties(self, truth: WorldTruth) -> list[RefereeCall]:
        before = self.gc.first_half and self.gc.state == "PLAYING" and self.gc.remaining <= 1.0
        for (colour, number), when in ((PENALISED_BEFORE, before), (PENALISED_AT, not self.gc.first_half)):
            if when and colour + str(number) not in self._staged:
                self._staged.add(colour + str(number))
                return [RefereeCall(truth.time, "penalty", "staged", colour, number, Call.BALL_HOLDING)]
        return []

    def _ask(self, name: str, **args: object):
        self.commands.append((self._frame_time, name))
        return super()._ask(name, **args)

    def _frame(self, truth: WorldTruth) -> None:
        self._frame_time = truth.time
        colour, number = STAGED_OFF_SIDE
        if self.gc.first_half and self.gc.state == "READY" and "off side" not in self._staged:
            self._staged.add("off side")
            self._command("place_robot", colour=colour, number=number, x=0.8, y=0.4, theta=math.pi)
            self._command("hold", colour=colour, number=number, mode="stand")
        super()._frame(truth)
        if self.gc.first_half and self.gc.state == "SET":
            self.last_set = truth
        if self.gc.first_half and self.gc.state == "PLAYING" and "released" not in self._staged:
            self._staged.add("released")
            self._command("release", colour=colour, number=number)
        if self.gc.first_half:
            return
        self.second_half.setdefault(self.gc.state, truth)
        if "READY" not in self.second_half:
            raise AssertionError(f"the second half began in {self.gc.state}, not READY")
        if truth.time - self.second_half["READY"].time <= CARRIED:
            for robot in truth.robots:
                x, y, _ = kickoff_place(robot.colour, robot.number, False, self.gc.kicking)
                off = math.dist((robot.pose.x, robot.pose.y), (x, y))
                key = (robot.colour, robot.number)
                self.nearest[key] = min(self.nearest.get(key, math.inf), off)


def _pose(truth: WorldTruth, robot: tuple[str, int]) -> tuple[float, float]:
    (pose,) = [(r.pose.x, r.pose.y) for r in truth.robots if (r.colour, r.number) == robot]
    return pose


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
    half_time = next(c["time"] for c in calls if c["kind"] == "half_time")
    # The first SET: the robot held in the opponents' half was placed by hand at its defending kick-off place.
    placed = [c for c in calls if c["kind"] == "placed" and c["time"] < half_time]
    off_side = " ".join(map(str, STAGED_OFF_SIDE))
    assert [c["robot"] for c in placed] == [off_side], placed
    assert "opponents' half" in placed[0]["text"] and "placed at" in placed[0]["text"], placed[0]
    assert match.last_set is not None
    spot = hand_placement(*STAGED_OFF_SIDE, True)
    assert math.dist(_pose(match.last_set, STAGED_OFF_SIDE), spot[:2]) < IN_PLACE, "at its spot through SET"
    second = [c for c in calls if c["time"] >= half_time]
    states = [c["text"] for c in second if c["kind"] in STATE_KINDS.values()]
    assert states[0].startswith("READY: second half, blue kicks off"), states
    assert states[2] == "PLAYING: kick-off for blue", "the team that did not kick off first kicks off the second half"
    assert not [c for c in calls if c["kind"] in ("command_failed", "carry_stopped", "placement_refused")]
    # The half-time frame's world commands: PENALISED_AT taken off (placed, held), PENALISED_BEFORE released, and
    # the carry of every robot in play and the ball in one command (it was 2 a robot, and the ball's).
    at_half_time = [name for t, name in match.commands if t == half_time]
    assert at_half_time == ["place_robot", "hold", "release", "place_robots"], at_half_time
    # The penalty just before half time ended there (the GameController's release), and the robot was carried.
    before = " ".join(map(str, PENALISED_BEFORE))
    released = [c["text"] for c in second if c["kind"] == "released_at_half_time"]
    assert f"{before} back in play (half time)" in released, released
    # The start of the second half: within CARRIED s of half time every robot in play stood at its kick-off place
    # in its new half (the goalies' places are in their goals: the tests above).
    carried = {key: off for key, off in match.nearest.items() if key != PENALISED_AT}
    assert len(carried) == 3 and max(carried.values()) < IN_PLACE, match.nearest
    # At SET, after READY (each player on its own), every robot in play is still in its new half, and the goalie
    # in play (blue's; red's is penalised) in its goal: carried, a player seeds its localization at its kick-off
    # place (player/core.py), so it knows where it was put (before that, its estimate turned as if it had stayed
    # put, and a goalie wandered in READY: in one of four runs red's walked into its goal, fell, was taken out).
    at_set = match.second_half["SET"]
    assert len(at_set.robots) == 4
    for robot in at_set.robots:
        where = f"{robot.colour} {robot.number} at ({robot.pose.x:.2f}, {robot.pose.y:.2f}) at SET"
        assert own_goal_sign(robot.colour, False) * robot.pose.x > 0, f"{where}: not in its new half"
        if (robot.colour, robot.number) == ("blue", GOALIE):
            assert in_own_penalty_area(robot.pose.x, robot.pose.y, "blue", False), f"{where}: not in its goal"
    # The robot penalised in the half-time frame was not carried on: it waits at its parking place, penalised.
    parked = parking_place(*PENALISED_AT, False)
    assert math.dist(_pose(at_set, PENALISED_AT), parked[:2]) < IN_PLACE, "penalised: off the field"
    assert result.team_messages["red"] > 0, "the players played (cerberus talks in PLAYING only)"
    assert result.crashes == {} and result.carries_stopped == 0
