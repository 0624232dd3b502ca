"""Staying on the carpet (player/planner/carpet_edge.py): near the edge, the walk's part out over it is cut in the
field frame, whatever way the robot faces; turning, walking along the edge and back in, kicks, and walks by an
unsure or missing estimate are left alone. The whole planner's walk near the lines: tests/test_matchplay.py."""

from __future__ import annotations

import math

import pytest

from player.planner.carpet_edge import HALF_LENGTH, HALF_WIDTH, keep_on_carpet
from protocol.messages import MotionRequest, PoseEstimate

MARGIN = 0.2  # m
SURE = 0.3


def field_velocity(request: MotionRequest, theta: float) -> tuple[float, float]:
    c, s = math.cos(theta), math.sin(theta)
    return c * request.forward - s * request.left, s * request.forward + c * request.left


def guarded(x: float, y: float, theta: float, request: MotionRequest, confidence: float = 0.8) -> MotionRequest:
    return keep_on_carpet(request, PoseEstimate(0.0, x, y, theta, confidence, "sloc"), MARGIN, SURE)


@pytest.mark.parametrize("theta", [math.pi / 2, math.pi / 4, 0.0, -math.pi / 4, 3 * math.pi / 4])
def test_at_the_side_edge_the_outward_part_is_cut_whatever_the_heading(theta: float) -> None:
    """At y near +HALF_WIDTH, a walk with any outward (+y) part keeps only its part along the edge."""
    request = MotionRequest(0.3, 0.1, 0.5)
    vx, vy = field_velocity(request, theta)
    out = guarded(0.5, HALF_WIDTH - 0.1, theta, request)
    gx, gy = field_velocity(out, theta)
    if vy > 0:
        assert gy == pytest.approx(0.0, abs=1e-12) and gx == pytest.approx(vx)
    else:
        assert out == request, "inward: untouched"
    assert out.turn == request.turn and out.head == request.head


def test_in_a_corner_both_outward_parts_go_and_inward_walks_stay() -> None:
    out = guarded(HALF_LENGTH - 0.05, -(HALF_WIDTH - 0.05), -math.pi / 4, MotionRequest(0.3, 0.0, 0.0))
    assert (out.forward, out.left) == pytest.approx((0.0, 0.0), abs=1e-12), "towards the corner: stopped"
    back_in = MotionRequest(0.3, 0.0, 0.0)
    assert guarded(HALF_LENGTH - 0.05, -(HALF_WIDTH - 0.05), 3 * math.pi / 4, back_in) == back_in


def test_away_from_the_edge_kicks_unsure_or_missing_estimates_are_left_alone() -> None:
    out_walk = MotionRequest(0.3, 0.0, 0.0)
    assert guarded(0.0, HALF_WIDTH - MARGIN - 0.01, math.pi / 2, out_walk) == out_walk, "not yet within the margin"
    kick = MotionRequest(0.3, 0.0, 0.0, special_action="kick_forward")
    assert guarded(0.0, HALF_WIDTH - 0.05, math.pi / 2, kick) == kick
    assert guarded(0.0, HALF_WIDTH - 0.05, math.pi / 2, out_walk, confidence=SURE - 0.01) == out_walk
    assert keep_on_carpet(out_walk, None, MARGIN, SURE) == out_walk
    cut = guarded(0.0, HALF_WIDTH - 0.05, math.pi / 2, out_walk, confidence=SURE)
    assert cut.forward == pytest.approx(0.0, abs=1e-12)
