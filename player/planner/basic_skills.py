"""The Basic Skills layer (report Sec. 5.1.4): the robot driver the actions use.

Walk to a pose, turn to a direction, walk about the ball, track the ball with the head (the fuzzy or
the crisp tracker, by planner.toml's head_tracker), search (head scan while turning), grab, put the
ball where a kick wants it, kick, stand. Each skill returns the MotionRequest (or its head part) for
this frame; how the walk and the special actions are carried out is the motion engine's business,
except where a kick's paw swings through, which its action file says (the `ball` line).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from player.motion.special_actions import DEFAULT_DIR, load_actions
from player.planner.head_tracking import HeadTracker
from player.planner.obstacles import steer_around
from player.planner.params import PlannerParams
from player.planner.penalty_area import in_own_area, keep_out, way_round
from player.planner.world_model import Ball, SeenRobot, WorldModel
from protocol import field
from protocol.angles import wrap
from protocol.messages import HeadRequest, MotionRequest

#: a field-frame rule for a point to walk to: (world, x, y) -> (x, y), m (legal_point, legal_way)
FieldRule = Callable[[WorldModel, float, float], tuple[float, float]]
LOOK_STRAIGHT = HeadRequest()  # tilt, pan, nod 0: level, ahead
NEAR = 0.5  # m: nearer than this to a pose, the robot turns to the pose's heading instead of facing the way
SCAN_PERIOD = 3.0  # s, one side-to-side sweep of the search
SCAN_DISTANCES = (0.35, 1.5)  # m: a sweep looks at the ground this far ahead, in turn
SCAN_PAN = 1.3  # rad, either side
GLANCE_PERIOD = 6.0  # s: a robot holding a position looks away from the ball this often ...
GLANCE_TIME = 2.0  # s: ... for this long, at the far field (one sweep of the engine's scan, half each way)
#: The head down and the nose down: the camera sees the ground from under the chin outwards, so a ball 0.15-0.3 m
#: ahead of the body centre stays in view (the trackers aim higher and lose a ball nearer than about 0.18 m).
FEET_TILT = -0.8  # rad
FEET_NOD = -0.26  # rad
#: A ball nearer than its kick spot by more than this lies beside the paws, not ahead of them: walking sideways
#: then would sweep it along with the paw, so the set-up backs off first.
PAW_CLEARANCE = 0.02  # m
#: Ahead of the paws, a ball off the spot's line by more than this is walked sideways only, not closed in on: the
#: spot lies beside the chin, and a diagonal walk took the ball back across it (which began the hold again).
SIDEWAYS_FIRST = 0.03  # m


def kick_spots(folder: str | Path = DEFAULT_DIR) -> dict[str, tuple[float, float]]:
    """Where each kick wants the ball (m, robot frame): the `ball` lines of the special-action files in `folder`."""
    return {name: action.ball for name, action in load_actions(folder).items() if action.ball is not None}


def clamp(value: float, limit: float) -> float:
    """`value` limited to [-limit, limit]."""
    return max(-limit, min(limit, value))


def swing(turn: float, x: float, y: float) -> tuple[float, float]:
    """The walk (forward, left, m/s) that keeps a ball lying still at robot-frame (x, y) m where it is while the robot
    turns at `turn` rad/s CCW: the turn moves it in the robot's frame at (turn * y, -turn * x) m/s, and the walk
    moves it by -(forward, left), so the two cancel. The turn about the ball of an orbit and of a kick's set-up."""
    return turn * y, -turn * x


class BasicSkills:
    """The skills, with the planner's limits (PlannerParams) and a head tracker."""

    def __init__(
        self,
        params: PlannerParams,
        tracker: HeadTracker | None = None,
        spots: Mapping[str, tuple[float, float]] | None = None,
    ) -> None:
        """`spots`: where each kick wants the ball (default: the shipped action files' `ball` lines)."""
        self.params = params
        self.tracker = tracker
        self.spots = dict(spots) if spots is not None else kick_spots()
        self.clock = 0.0  # s, the frame's time (the planner sets it): what a scan without a start follows

    # --- the head ----------------------------------------------------------------------

    def track_ball(self, ball: Ball | None) -> HeadRequest:
        """Keep `ball` in view (Sec. 5.2); scan for it when there is none."""
        if ball is None:
            return HeadRequest(scan=True)  # the motion engine's sweep of the far field: landmarks for localization
        if self.tracker is not None:
            tilt, pan, nod = self.tracker.angles(ball.distance, ball.bearing)
            return HeadRequest(tilt=tilt, pan=pan, nod=nod)
        return HeadRequest(look_at=(ball.x, ball.y, field.BALL_RADIUS))  # the motion engine aims the camera

    # --- whole requests ----------------------------------------------------------------

    def stand(self, head: HeadRequest = LOOK_STRAIGHT) -> MotionRequest:
        """Stand still (the stand posture), the head as given."""
        return MotionRequest(head=head, special_action="stand")

    def walk(self, forward: float, left: float, turn: float, head: HeadRequest) -> MotionRequest:
        """Walk at (m/s, m/s, rad/s CCW), within the planner's limits."""
        p = self.params
        return MotionRequest(clamp(forward, p.max_forward), clamp(left, p.max_left), clamp(turn, p.max_turn), head)

    def walk_to(
        self, x: float, y: float, theta: float | None, head: HeadRequest, avoid: Sequence[SeenRobot] = ()
    ) -> MotionRequest:
        """Walk towards the robot-frame point (x, y), ending facing `theta` (rad, robot frame; None: the point).

        Far away it faces where it goes (turning first if that is beyond the walk cone); within NEAR it
        sidesteps the rest while turning to `theta`. A robot of `avoid` (nearest first) in the way is walked
        round by a side-step point beside it (obstacles.py), facing the way meanwhile.
        """
        p = self.params
        wx, wy = steer_around(x, y, avoid, p.avoid_clearance, p.avoid_near)
        if (wx, wy) != (x, y):
            x, y, theta = wx, wy, None
        distance = math.hypot(x, y)
        direction = math.atan2(y, x)
        if theta is None or distance > NEAR:
            face = direction if distance > p.arrive_distance else (theta if theta is not None else 0.0)
        else:
            share = distance / NEAR  # blend from facing the way to the final heading
            face = share * direction + (1 - share) * theta if abs(wrap(direction - theta)) < math.pi / 2 else theta
        turn = p.turn_gain * wrap(face)
        speed = min(p.max_forward, p.position_gain * distance)
        if distance > NEAR and abs(direction) > p.walk_cone:
            return self.walk(0.0, 0.0, turn, head)  # turn towards the point first
        return self.walk(speed * math.cos(direction), speed * math.sin(direction), turn, head)

    def walk_to_field(self, world: WorldModel, x: float, y: float, theta: float, head: HeadRequest) -> MotionRequest:
        """Walk to the field pose (x, y, theta) using the pose estimate, round the robots seen and, for a field
        player, kept out of our penalty area (`legal_point`) and walked to round it (penalty_area.way_round); stand
        if there is no pose."""
        x, y = self.legal_way(world, x, y)
        here = world.to_robot(x, y)
        if here is None or world.pose is None:
            return self.stand(head)
        return self.walk_to(here[0], here[1], wrap(theta - world.pose.theta), head, self.obstacles(world))

    def legal_way(self, world: WorldModel, x: float, y: float) -> tuple[float, float]:
        """The field point to walk to now on the way to (x, y): kept out of our penalty area (`legal_point`) and, for
        a field player whose straight way crosses it, by the area's corner (penalty_area.way_round)."""
        x, y = self.legal_point(world, x, y)
        if world.pose is not None and self.field_player(world):
            x, y = way_round((world.pose.x, world.pose.y), (x, y), self.params.penalty_area_margin)
        return x, y

    def legal_way_target(self, world: WorldModel, x: float, y: float) -> tuple[float, float]:
        """The robot-frame point (x, y) as `legal_way` walks to it now (unchanged without a pose)."""
        return self._via_field(world, x, y, self.legal_way)

    def field_player(self, world: WorldModel) -> bool:
        """Whether we play in the field (not the goalie, who may stand in its penalty area)."""
        return self.params.role_for(world.number) != "goalie"

    def obstacles(self, world: WorldModel) -> tuple[SeenRobot, ...]:
        """The robots a field player's walks go round (the goalie's behaviour is its role's own: none)."""
        return world.robots if self.field_player(world) else ()

    def legal_point(self, world: WorldModel, x: float, y: float) -> tuple[float, float]:
        """The field point (x, y), kept penalty_area_margin outside our penalty area for a field player (the
        illegal-defender rule, penalty_area.py)."""
        return keep_out(x, y, self.params.penalty_area_margin) if self.field_player(world) else (x, y)

    def ball_in_own_area(self, world: WorldModel) -> bool:
        """Whether a field player's ball is the goalie's to play: in our penalty area, or in front of it nearer its
        front line than penalty_area_margin, where a robot behind the ball facing the goal (as align leaves it)
        would stand in the area. A ball beside the area is ours, taken from a side away from it (go_to_ball)."""
        ball = world.ball
        if ball is None or ball.field_position is None or not self.field_player(world):
            return False
        x, y = ball.field_position
        return in_own_area(x - self.params.penalty_area_margin, y, 0.0)

    def target_in_own_area(self, world: WorldModel, x: float, y: float) -> bool:
        """Whether a field player's robot-frame point (x, y) lies in our penalty area grown by the margin (where
        `legal_target` would not let it walk); False without a pose."""
        there = world.to_field(x, y)
        return there is not None and self.field_player(world) and in_own_area(*there, self.params.penalty_area_margin)

    def legal_target(self, world: WorldModel, x: float, y: float) -> tuple[float, float]:
        """The robot-frame point (x, y) as `legal_point` keeps it (unchanged without a pose)."""
        return self._via_field(world, x, y, self.legal_point)

    @staticmethod
    def _via_field(world: WorldModel, x: float, y: float, rule: FieldRule) -> tuple[float, float]:
        """The robot-frame point (x, y) moved by `rule`, a field-frame rule (unchanged without a pose)."""
        there = world.to_field(x, y)
        if there is None:
            return x, y
        here = world.to_robot(*rule(world, *there))
        assert here is not None
        return here

    def turn_to(self, bearing: float, head: HeadRequest) -> MotionRequest:
        """Turn on the spot towards `bearing` (rad, robot frame)."""
        return self.walk(0.0, 0.0, self.params.turn_gain * wrap(bearing), head)

    def orbit(self, ball: Ball, turn: float, head: HeadRequest) -> MotionRequest:
        """Turn about the ball at the chest at `turn` rad/s CCW: walk sideways so that the ball stays ahead."""
        p = self.params
        radius = p.orbit_radius
        # The body centre walks a circle of this radius about the ball, held at the chest (where the camera cannot
        # see it: its estimate only corrects the distance, below).
        forward, left = swing(turn, radius, 0.0)
        forward += p.grab_speed * (ball.x - radius) / radius if ball.seen_now else 0.0
        return MotionRequest(clamp(forward, p.grab_speed), clamp(left, p.max_left), clamp(turn, p.max_turn), head)

    def watch(self, ball: Ball | None) -> HeadRequest:
        """Track the ball, but glance over the far field now and then (GLANCE_TIME every GLANCE_PERIOD s), so that
        localization keeps seeing landmarks while the robot holds a position."""
        if ball is None or self.clock % GLANCE_PERIOD < GLANCE_TIME:
            return HeadRequest(scan=True)
        return self.track_ball(ball)

    def look(self, distance: float, bearing: float) -> HeadRequest:
        """Look at the ground point at (distance m, bearing rad) with the head tracker (or the engine's aim)."""
        if self.tracker is not None:
            tilt, pan, nod = self.tracker.angles(distance, bearing)
            return HeadRequest(tilt=tilt, pan=pan, nod=nod)
        return HeadRequest(look_at=(distance * math.cos(bearing), distance * math.sin(bearing), field.BALL_RADIUS))

    def scan(self, elapsed: float) -> HeadRequest:
        """A search sweep `elapsed` s after it began: side to side, alternately near the feet and far away.

        The motion engine's own scan looks far only; a ball lying just in front of the robot is below it.
        """
        sweep = int(elapsed // SCAN_PERIOD)
        phase = 2 * math.pi * (elapsed % SCAN_PERIOD) / SCAN_PERIOD
        return self.look(SCAN_DISTANCES[sweep % len(SCAN_DISTANCES)], SCAN_PAN * math.sin(phase))

    def search(self, direction: float, elapsed: float) -> MotionRequest:
        """Turn on the spot towards `direction`'s side (sign) while the head sweeps near and far (`scan`)."""
        turn = math.copysign(self.params.search_turn, direction if direction != 0 else 1.0)
        return self.walk(0.0, 0.0, turn, self.scan(elapsed))

    def grab(self, ball: Ball, head: HeadRequest) -> MotionRequest:
        """Close in on the ball slowly, keeping it centred, until it is at the chest."""
        p = self.params
        forward = p.grab_speed if ball.x > p.grab_distance else 0.0
        return self.walk(forward, clamp(p.position_gain * ball.y, p.max_left), p.turn_gain * ball.bearing, head)

    def look_down(self, bearing: float) -> HeadRequest:
        """The head down towards `bearing` (rad): the ground just in front of the paws in view."""
        return HeadRequest(tilt=FEET_TILT, pan=bearing, nod=FEET_NOD)

    def kick_spot(self, name: str) -> tuple[float, float] | None:
        """Where kick `name` wants the ball (m, robot frame), or None if it takes the ball where it lies."""
        return self.spots.get(name)

    def place_ball(
        self, ball: Ball | None, spot: tuple[float, float], aim: float | None = None, back_off: bool = False
    ) -> MotionRequest:
        """Walk so that `ball` comes to lie at `spot` (m, robot frame), watching it, turning towards `aim`.

        No ball in view (None): a held ball lies under the chin, out of the camera's view and between the
        paws, so back off, looking between straight ahead (where it comes into view) and the spot. A ball
        nearer than the spot by more than PAW_CLEARANCE lies beside the paws: back off before stepping
        sideways, or the paw sweeps it along. Ahead of the paws it steps sideways first, and closes in only
        once the ball is within SIDEWAYS_FIRST of the spot's line: closing in diagonally walked the ball back
        across the chin. `aim` (rad, robot frame: the bearing the robot should face, None: keep the heading) is
        turned to at up to kick_setup_turn while the ball lies ahead of the paws, walking with the ball's swing
        about the body centre; `back_off` (the ball still held) walks back at release_speed meanwhile, off the
        chin.
        """
        p = self.params
        sx, sy = spot
        if ball is None:
            return self.walk(-p.kick_setup_speed, 0.0, 0.0, self.look_down(math.atan2(sy / 2, sx)))
        ex, ey = ball.x - sx, ball.y - sy
        if ex < -PAW_CLEARANCE:  # beside the paws: straight back, no sidestep, no turn (either sweeps it along)
            return self.walk(clamp(p.kick_setup_gain * ex, p.kick_setup_speed), 0.0, 0.0, self.look_down(ball.bearing))
        forward = clamp(p.kick_setup_gain * ex, p.kick_setup_speed)
        if back_off:
            forward = -p.release_speed
        elif ex > 0 and abs(ey) > SIDEWAYS_FIRST:
            forward = 0.0
        left = clamp(p.kick_setup_gain * ey, p.kick_setup_speed)
        turn = clamp(p.turn_gain * aim, p.kick_setup_turn) if aim is not None else 0.0
        # Walk with the turn's swing of the ball, as an orbit does, so that it stays where the walk above puts it.
        # Uncompensated, a turn left with the ball at the right paw drew it 3 cm/s nearer, and the back-off could not
        # take it to the spot in time.
        with_swing = swing(turn, ball.x, ball.y)
        return self.walk(forward + with_swing[0], left + with_swing[1], turn, self.look_down(ball.bearing))

    def let_go(self) -> MotionRequest:
        """Walk straight back off a ball at the chin (release_speed), the head down to where it comes into view."""
        return self.walk(-self.params.release_speed, 0.0, 0.0, self.look_down(0.0))

    def kick(self, name: str) -> MotionRequest:
        """Play the kick special action `name` (the motion engine starts it when the request changes to it)."""
        return MotionRequest(head=LOOK_STRAIGHT, special_action=name)
