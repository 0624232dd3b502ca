"""Avoid pushing for more than 3 s (issue 15): back off from an opponent we have been in contact with for a while.

The referee calls pushing when an opponent stays within PUSH_DISTANCE of a robot, within PUSH_CONE of its heading,
for more than PUSHING_TIME (3 s; station/match/referee.py, rules.py); planner.toml holds copies of those numbers
(push_distance, push_cone), with push_margin added for the error of our estimate of the other robot. We judge it
from the robots My Environment remembers: an opponent in contact ahead of us for push_back_off_after s (1.5 s), and
the guard takes the walk over for back_off_time s, walking back and turning away from it, and on while the contact
is still seen, up to back_off_limit s; then the role's own request again. A kick under way (a special action) is not
broken off. Until then, a walk goes no nearer to an opponent seen within push_brake_distance ahead: its forward
speed is cut to 0 and it side-steps away at push_brake_step, round the opponent, until that lies outside the cone
(for push_brake_time at a stretch at most: then the contact's clock and the back-off take over). Nearer than two
noses touching, the robots' heads and paws lock, and in the world a robot so locked dragged the other back with it
through a whole back-off; and with no way round, an attacker braked behind an opponent standing at the ball stood
there for good (the walk to a ball goes straight at it in its last 0.25 m, obstacles.py).

The contact counts on through gaps of up to push_contact_gap s in which no opponent is seen in contact: the referee's
clock runs on the truth, which does not flicker, while our sighting of a robot right ahead does (the head follows
the ball, the robot leaves the camera's view, and a robot blocking our walk is moved past us by the odometry of a walk
that goes nowhere): in a match a supporter was called for pushing a robot it saw in contact for 1.2 s of the 3 s.
The goalie is guarded too outside its own penalty area (by its pose estimate, penalty_area_margin inside the area's
lines counting as in it): the referee calls goalie pushing there (station/match/referee.py); a goalie that walked back
to its goal behind an opponent after a kick-off was called. With the ball at our chin the back-off does not turn: a
turn sweeps the held ball along between the paws, and in matches robots that backed off turning while they let go of
the ball, two opponents pressing on it, held it past the referee's 3 s.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from player.planner.params import PlannerParams
from player.planner.penalty_area import in_own_area
from player.planner.world_model import SeenRobot
from protocol.messages import MotionRequest, PoseEstimate

WALKING = ("", "stand")  # special actions the guard may take over (the walk, standing); a kick is left alone


class PushGuard:
    """Watches for contact with an opponent ahead; `step` passes the role's request on, or backs off instead."""

    def __init__(self, params: PlannerParams) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Forget any contact and any back-off under way."""
        self.contact_since: float | None = None  # s: in contact since
        self.contact_seen = 0.0  # s: contact last seen (the contact goes on through gaps of push_contact_gap)
        self.backing_from = 0.0  # s: the back-off under way began
        self.backing_until: float | None = None  # s: backing off at least until
        self.turn = 0.0  # rad/s of the back-off under way
        self.back_offs = 0  # backed off so far (for tests and the curious)
        self.brakes = 0  # frames whose forward walk was cut so far (the same)
        self.braking_since: float | None = None  # s: the forward walk cut since

    def contact(self, robots: Sequence[SeenRobot], reach: float | None = None) -> SeenRobot | None:
        """The nearest opponent in contact ahead of us: within `reach` m (default push_distance + push_margin),
        inside push_cone."""
        p = self.params
        reach = p.push_distance + p.push_margin if reach is None else reach
        for robot in robots:
            if not robot.mate and robot.distance <= reach and abs(math.atan2(robot.y, robot.x)) <= p.push_cone:
                return robot
        return None

    def guards(self, role: str, pose: PoseEstimate | None) -> bool:
        """Whether a robot playing `role` at `pose` (our field frame; None: unknown) is guarded: a field player
        always, the goalie unless it is, by its estimate, penalty_area_margin inside its own penalty area."""
        if role != "goalie":
            return True
        return pose is None or not in_own_area(pose.x, pose.y, -self.params.penalty_area_margin)

    def step(
        self, time: float, robots: Sequence[SeenRobot], request: MotionRequest, holding: bool = False
    ) -> MotionRequest:
        """`request`, or the back-off walk (the request's head kept) when contact has lasted long enough; `holding`:
        the ball is at our chin, and the back-off walks straight back (a turn sweeps the ball along with it)."""
        p = self.params
        pushed = self.contact(robots)
        if self.backing_until is not None:
            still = pushed is not None and time - self.backing_from < p.back_off_limit
            if time < self.backing_until or still:
                return self._back_off(request, holding)
        self.backing_until = None
        if pushed is not None:
            self.contact_seen = time
            self.turn = -math.copysign(p.back_off_turn, pushed.y)  # away from it: it lies left, turn right
            if self.contact_since is None:
                self.contact_since = time
        elif self.contact_since is not None and time - self.contact_seen > p.push_contact_gap:
            self.contact_since = None  # the contact is over
        if request.special_action not in WALKING:
            return request
        if self.contact_since is None or time - self.contact_since < p.push_back_off_after:
            return self._braked(time, request, robots)
        self.contact_since = None
        self.backing_from, self.backing_until = time, time + p.back_off_time
        self.back_offs += 1
        return self._back_off(request, holding)

    def _braked(self, time: float, request: MotionRequest, robots: Sequence[SeenRobot]) -> MotionRequest:
        """`request` with no forward walking, and a side step away, while an opponent is seen within
        push_brake_distance ahead (for push_brake_time at most at a stretch)."""
        p = self.params
        near = self.contact(robots, p.push_brake_distance)
        if near is None or request.forward <= 0.0:
            self.braking_since = None
            return request
        if self.braking_since is None:
            self.braking_since = time
        if time - self.braking_since > p.push_brake_time:
            return request  # a stretch this long: the contact's own clock and back-off take over
        self.brakes += 1
        left = -math.copysign(p.push_brake_step, near.y)  # round it: it lies left, step right
        return dataclasses.replace(request, forward=0.0, left=left)

    def _back_off(self, request: MotionRequest, holding: bool) -> MotionRequest:
        return MotionRequest(-self.params.back_off_speed, 0.0, 0.0 if holding else self.turn, request.head)
