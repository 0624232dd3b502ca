"""Stay on the carpet (issue 15): the walk never carries the robot's centre out over the carpet's edge.

The referee takes a robot out for 30 s when its body centre is beyond the carpet's edge (leaving the field;
station/match/referee.py). The carpet ends only BORDER_SIDE (0.2 m) beyond the side lines and BORDER_END (0.3 m)
behind the goal lines (protocol/field.py), and in matches our robots walked off it going round a ball on a line to
get behind it (the kick's set-up circling the ball, the way round to a ball in the corner by our goal line). By the
robot's own pose estimate (our team's field frame), once its centre lies within edge_margin of an edge, the part
of the walk's velocity that points out over that edge is cut, in the field frame; turning, walking along the edge
and walking back in are left alone. A special action (a kick) is not touched, nor is a walk by an estimate less sure
than edge_confidence: a wrong estimate at the edge (one stuck there) would otherwise stop the robot in mid-field.
"""

from __future__ import annotations

import dataclasses
import math

from player.planner.pushing import WALKING
from protocol import field
from protocol.messages import MotionRequest, PoseEstimate

HALF_LENGTH = field.CARPET_LENGTH / 2  # m, the carpet's end behind each goal line, from the centre
HALF_WIDTH = field.CARPET_WIDTH / 2  # m, its side, from the centre


def keep_on_carpet(
    request: MotionRequest, pose: PoseEstimate | None, margin: float, confidence: float
) -> MotionRequest:
    """`request` with its velocity's outward part cut where `pose` lies within `margin` m of the carpet's edge; as
    it is with no pose, or one less sure than `confidence` (a wrong estimate at the edge would freeze the walk)."""
    if pose is None or pose.confidence < confidence or request.special_action not in WALKING:
        return request
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    vx, vy = c * request.forward - s * request.left, s * request.forward + c * request.left  # m/s, field frame
    out_x = abs(pose.x) >= HALF_LENGTH - margin and vx * pose.x > 0.0
    out_y = abs(pose.y) >= HALF_WIDTH - margin and vy * pose.y > 0.0
    if not (out_x or out_y):
        return request
    vx, vy = (0.0 if out_x else vx), (0.0 if out_y else vy)
    return dataclasses.replace(request, forward=c * vx + s * vy, left=-s * vx + c * vy)
