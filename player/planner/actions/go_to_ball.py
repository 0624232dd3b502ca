"""Go to ball (Fig. 5.2): walk to a point behind the ball, on the line from the target goal through the ball.

From there the grab takes the ball at the chest already facing (roughly) the goal, so aligning with
the ball held is short. A robot on the goal's side of the ball walks round it, on its own side, first.
Robots seen in the way are walked round (basic skills' walk_to). A mate seen at the ball plays it: we keep
mate_keep_distance from the ball, facing it, instead of charging the mate. A field player's ball in our
penalty area is the goalie's: the walk stops at the area's margin and does not hand over to the grab. A ball just
outside it is approached from a side away from it (the approach point, and a way round the ball, never in it),
walked to by the area's corner where the straight way crosses it (basic skills' legal_way).
"""

from __future__ import annotations

import math

from player.planner.actions.action import Cause, HoldingAction, Step
from player.planner.basic_skills import BasicSkills
from player.planner.obstacles import mate_at_ball
from player.planner.world_model import Ball, WorldModel
from protocol.angles import wrap
from protocol.messages import HeadRequest, MotionRequest

AROUND = 0.2  # m: the way round the ball passes this much wider than the approach distance
FACING = 0.5  # rad: heading error to the approach line accepted at the hand-over
CENTRED = 0.35  # rad: the ball this close to straight ahead at the hand-over
TURN_STEP = math.radians(15.0)  # rad: the steps in which an approach through our penalty area is turned from it


class GoToBall(HoldingAction):
    """Halts with SUCCESS near the ball and behind it, BALL_LOST, HOLD_LIMIT (the ball seen at the chin too long
    while walking round it), or TIMEOUT."""

    name = "go_to_ball"
    holds_from_start = False  # a hold begins when the ball is seen at the chin, and ends when it is seen away

    @property
    def time_limit(self) -> float:
        return self.params.go_to_ball_time_limit

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        ball = world.ball
        if ball is None:
            return Cause.BALL_LOST
        p = self.params
        self.follow_chin(world)
        d = p.approach_distance
        ux, uy = legal_approach(world, skills, approach_direction(world))  # from the goal through the ball, mostly
        heading = math.atan2(-uy, -ux)  # facing the goal through the ball
        head = skills.track_ball(ball)
        if mate_at_ball(ball, skills.obstacles(world), p.mate_ball_radius) is not None:
            return keep_off(world, skills, ball, head)
        ready = ball.distance < p.approach_done and abs(ball.bearing) < CENTRED and abs(heading) < FACING
        if ready and not skills.ball_in_own_area(world):
            return Cause.SUCCESS
        behind = -(ball.x * ux + ball.y * uy)  # how far the robot (the origin) is behind the ball along u
        if behind < 0.5 * d:  # level with the ball or on the goal's side of it: go round
            side = 1.0 if ball.x * uy - ball.y * ux >= 0 else -1.0  # the side of the line we are on
            wx, wy = way_round(ball, (ux, uy), d, side)
            other = way_round(ball, (ux, uy), d, -side)
            if skills.target_in_own_area(world, wx, wy) and not skills.target_in_own_area(world, *other):
                wx, wy = other  # our side passes through our penalty area: round the other side
            return skills.walk_to(*skills.legal_way_target(world, wx, wy), None, head, skills.obstacles(world))
        tx, ty = skills.legal_way_target(world, ball.x + d * ux, ball.y + d * uy)  # by our area's corner if need be
        return skills.walk_to(tx, ty, wrap(heading), head, skills.obstacles(world))


def way_round(ball: Ball, u: tuple[float, float], d: float, side: float) -> tuple[float, float]:
    """The point a robot on the goal's side of the ball walks to first (robot frame): d + AROUND m off the line from
    the goal through the ball (unit vector `u`) on `side` (1: left of that line, -1: right), level with the approach
    point d behind the ball, so that the walk there crosses the hand-over to the approach (0.5 d behind) on its way
    instead of creeping up to it."""
    ux, uy = u
    reach = d + AROUND
    return ball.x + d * ux - side * reach * uy, ball.y + d * uy + side * reach * ux


def keep_off(world: WorldModel, skills: BasicSkills, ball: Ball, head: HeadRequest) -> MotionRequest:
    """Stand off a ball a mate plays: walk to the point mate_keep_distance from it on our side, facing it."""
    keep = skills.params.mate_keep_distance
    share = 1.0 - keep / max(ball.distance, 1e-6)
    tx, ty = skills.legal_way_target(world, ball.x * share, ball.y * share)
    return skills.walk_to(tx, ty, ball.bearing, head, skills.obstacles(world))


def legal_approach(world: WorldModel, skills: BasicSkills, u: tuple[float, float]) -> tuple[float, float]:
    """`u` (robot frame), or if our penalty area (grown by its margin) keeps the approach point (approach_distance
    behind the ball along it) from lying behind the ball (by half that distance, where the way round hands over), the
    direction nearest `u`, in steps of TURN_STEP either way, whose kept-out point does: a ball beside the area is
    taken from the side (its align then turns to the goal). `u` if there is none."""
    ball = world.ball
    assert ball is not None
    d = skills.params.approach_distance
    for k in range(round(math.pi / TURN_STEP) + 1):
        for sign in (1.0, -1.0) if k else (1.0,):
            a = sign * k * TURN_STEP
            vx, vy = u[0] * math.cos(a) - u[1] * math.sin(a), u[0] * math.sin(a) + u[1] * math.cos(a)
            tx, ty = skills.legal_target(world, ball.x + d * vx, ball.y + d * vy)
            if (tx - ball.x) * vx + (ty - ball.y) * vy >= 0.5 * d:
                return vx, vy
    return u


def approach_direction(world: WorldModel) -> tuple[float, float]:
    """Unit vector (robot frame) from the target goal through the ball; without a goal, from the ball to the robot."""
    ball = world.ball
    assert ball is not None
    goal = world.target_goal
    if goal is None:
        gx, gy = ball.x + ball.x, ball.y + ball.y  # as if the goal lay straight beyond the ball
    else:
        gx, gy = goal
    dx, dy = ball.x - gx, ball.y - gy
    n = math.hypot(dx, dy)
    if n < 1e-6:
        return -1.0, 0.0
    return dx / n, dy / n
