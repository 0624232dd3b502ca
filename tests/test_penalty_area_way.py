"""The way round our penalty area (player/planner/penalty_area.py, issue 15's illegal defender): a field player beside
the area (between its side and our goal line) walks to a place in front of it by the area's corner, not across it.
Staged inputs through the whole planner, the robot moved by its own walk requests (tests/test_matchplay.py's walk)."""

from __future__ import annotations

import math

import pytest

from player.planner.penalty_area import AREA_FRONT, AREA_HALF_WIDTH, crosses, way_round
from tests.test_matchplay import front_legs_in_own_area, planner, walk
from tests.test_planner import PARAMS

MARGIN = PARAMS.penalty_area_margin


def test_the_way_crosses_the_area_only_through_it():
    assert crosses((-2.4, -1.0), (-1.3, 0.0), MARGIN), "from beside it, across its corner"
    assert not crosses((-1.5, -1.0), (-1.3, 0.5), MARGIN), "in front of it"
    assert not crosses((-2.4, -1.0), (-2.4, -2.0), MARGIN), "along its side, away from it"
    assert crosses((-1.5, -1.0), (-2.5, 1.0), MARGIN), "from in front to beyond its other side"


def test_the_way_round_goes_by_the_corner_on_our_side_then_straight():
    corner = way_round((-2.4, -1.0), (-1.3, 0.0), MARGIN)
    assert corner[0] > AREA_FRONT + MARGIN and corner[1] < -(AREA_HALF_WIDTH + MARGIN), corner
    assert not crosses((-2.4, -1.0), corner, MARGIN), "the way to the corner is clear"
    assert way_round(corner, (-1.3, 0.0), MARGIN) == (-1.3, 0.0), "from the corner, straight on"


@pytest.mark.parametrize("number, robot", [(3, (-2.6, -0.85, 0.6)), (4, (-2.6, 0.85, -0.6))])
def test_a_field_player_beside_our_area_walks_round_it_to_its_place(number: int, robot: tuple[float, float, float]):
    """The defender (3) or the supporter (4) beside the area, facing across it, the ball in the middle: its place
    lies in front of the area. Straight there it crossed the area's side, both front legs in the area."""
    poses = walk(planner(), robot, (0.0, 0.0), 10.0, number=number)
    assert not any(front_legs_in_own_area(pose) for pose in poses), next(p for p in poses if front_legs_in_own_area(p))
    x, y, _ = poses[-1]
    assert x > AREA_FRONT + MARGIN, f"got out in front of the area: ({x:.2f}, {y:.2f})"
    assert math.hypot(x - robot[0], y - robot[1]) > 0.8, "went on its way"


def test_a_place_kept_out_onto_the_front_line_is_walked_to_straight_from_a_hair_inside():
    """keep_out puts a place inside the area onto its grown front line; a pose estimate a hair behind that line must
    not send the robot CLEAR ahead of it and back again (it jittered across the line)."""
    front = AREA_FRONT + MARGIN
    place = (front, 0.3)
    assert way_round((front - 0.01, 0.25), place, MARGIN) == place
    assert way_round((front - 0.3, 0.0), (front - 0.3, 1.5), MARGIN) != (front - 0.3, 1.5), "deep inside: way out"


@pytest.mark.parametrize("robot", [(-1.6, 0.2, 2.6), (-1.7, -0.1, 2.2)])
def test_the_attacker_goes_to_a_ball_beside_our_area_round_its_corner(robot: tuple[float, float, float]):
    """A ball beside our area (as in a match: two illegal-defender calls at its front line), the attacker in front
    of the area: its walk to the approach point went straight across the area's corner, both front legs in it."""
    poses = walk(planner(), robot, (AREA_FRONT - 0.05, AREA_HALF_WIDTH + 0.7), 12.0, number=2)
    assert not any(front_legs_in_own_area(pose) for pose in poses), next(p for p in poses if front_legs_in_own_area(p))
