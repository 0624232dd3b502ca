"""The world's place_robots (sim/server.py): several robots and the ball placed in one world frame, by one station
command, each placement checked first; a wrong one refused naming its robot and why, the others placed; and the
officials' side of it (station/match/robot_placements.py)."""

from __future__ import annotations

import pytest

from protocol.messages import Command, CommandResult, WorldTruth
from sim.arena import ArenaConfig
from sim.server import WorldOptions
from station.match.robot_placements import RobotPlacement, place_robots_args, read_answer
from tests.world_rig import RunningWorld

AT = 0.03  # m: a robot placed stands this near its place in the next frame's truth


def command(station, name: str, **args) -> CommandResult:
    station.send(Command(7, name, args))
    while True:
        message = station.receive(10).message
        if isinstance(message, CommandResult):
            return message


def next_truth(station) -> WorldTruth:
    """The first WorldTruth the station receives from now on."""
    while True:
        message = station.receive(10).message
        if isinstance(message, WorldTruth):
            return message


def where(truth: WorldTruth) -> dict[tuple[str, int], tuple[float, float]]:
    return {(r.colour, r.number): (r.pose.x, r.pose.y) for r in truth.robots}


@pytest.fixture
def world():
    options = WorldOptions(percepts="model", wait_players=0)  # no player: the world runs at real time
    with RunningWorld(ArenaConfig(red=2, blue=2, camera=False), options) as running:
        yield running


def test_several_robots_and_the_ball_are_placed_in_one_frame_and_a_wrong_placement_is_refused_naming_it(world):
    station = world.station({WorldTruth.TYPE: 1000.0})
    before = where(next_truth(station))
    robots = [
        {"colour": "red", "number": 1, "x": -1.0, "y": 0.5, "theta": 0.5},
        {"colour": "red", "number": 3, "x": -1.0, "y": -0.5},  # no red 3 in this world
        {"colour": "blue", "number": 1, "x": 1.0, "y": 0.5, "theta": 3.0},
        {"colour": "blue", "number": 2, "x": 9.0, "y": 0.0},  # off the carpet
    ]
    result = command(station, "place_robots", robots=robots, ball={"x": 0.4, "y": -0.3})
    assert result.ok, result.text
    assert result.value["placed"] == [0, 2] and result.value["ball"] == "placed"
    refused = dict(result.value["refused"])
    assert set(refused) == {1, 3}
    assert "no robot 'red' 3" in refused[1], refused
    assert refused[3].startswith("blue 2: x must be within"), refused
    assert "robots[1] refused" in result.text and "2 of 4 robots placed" in result.text
    # The first frame after the command shows every robot placed and the ball where they were put: one frame.
    truth = next_truth(station)
    now = where(truth)
    assert now[("red", 1)] == pytest.approx((-1.0, 0.5), abs=AT)
    assert now[("blue", 1)] == pytest.approx((1.0, 0.5), abs=AT)
    assert truth.ball[:2] == pytest.approx((0.4, -0.3), abs=0.02)
    assert now[("blue", 2)] == pytest.approx(before[("blue", 2)], abs=AT), "the refused robot was not moved"
    station.close()


def test_a_robot_twice_in_a_batch_and_a_wrong_ball_are_refused_the_rest_placed(world):
    station = world.station({WorldTruth.TYPE: 1000.0})
    twice = [
        {"colour": "red", "number": 1, "x": -1.2, "y": 0.3},
        {"colour": "red", "number": 1, "x": 0.0, "y": 0.0},
        {"colour": "blue", "number": 1, "theta": 1.0, "y": 0.0},  # no x
        {"colour": "blue", "number": 2, "x": 1.0, "y": 0.0, "speed": 2},
    ]
    result = command(station, "place_robots", robots=twice, ball={"x": "centre", "y": 0.0})
    assert result.ok and result.value["placed"] == [0]
    refused = dict(result.value["refused"])
    assert refused[1].startswith("red 1: placed twice in one batch (robots[0] and [1])"), refused
    assert refused[2] == "'blue' 1: x is missing" and "unknown key 'speed'" in refused[3], refused
    assert result.value["ball"].startswith("ball: x must be a finite number"), result.value
    assert where(next_truth(station))[("red", 1)] == pytest.approx((-1.2, 0.3), abs=AT)
    station.close()


@pytest.mark.parametrize(
    ("robots", "names"),
    [
        ({"colour": "red", "number": 1, "x": 0.0, "y": 0.0}, "robots must be a list"),
        ([{"colour": "red", "number": 1, "x": 0.0, "y": 0.0}] * 17, "17 placements, more than the 16 one batch"),
    ],
)
def test_a_batch_that_is_not_a_list_of_at_most_max_placements_is_refused_whole(world, robots, names):
    station = world.station({WorldTruth.TYPE: 1000.0})
    before = where(next_truth(station))
    result = command(station, "place_robots", robots=robots)
    assert not result.ok and names in result.text, result.text
    after = where(next_truth(station))
    assert all(after[key] == pytest.approx(before[key], abs=AT) for key in before), "nothing was placed"
    station.close()


def test_the_officials_read_the_world_s_answer_by_robot_and_refuse_one_that_is_not_an_answer(world):
    station = world.station({})
    placements = [RobotPlacement("blue", 2, (1.0, -0.5, 0.0)), RobotPlacement("blue", 3, (1.0, 0.5, 0.0))]
    result = command(station, "place_robots", **place_robots_args(placements, (0.0, 0.0)))
    answer = read_answer(placements, result.value)
    assert answer.placed == (placements[0],) and answer.ball == "placed"
    assert list(answer.refused) == [("blue", 3)] and "no robot 'blue' 3" in answer.refused[("blue", 3)]
    wrongs = (
        None,
        {"placed": [0], "refused": [], "ball": None},
        {"placed": [0, 0], "refused": [], "ball": None},
        {"placed": [0, 1], "refused": [7], "ball": None},  # a refusal that is not [index, why]
        {"placed": [0], "refused": [["1", "why"]], "ball": None},
    )
    for wrong in wrongs:
        with pytest.raises(ValueError, match="place_robots: "):
            read_answer(placements, wrong)
    station.close()
