"""The match referee: judges the 2006 rules from the world's truth and calls them to the GameController.

Once per camera frame `MatchReferee.judge(truth, game)` looks at every robot's and the ball's truth (the
world's WorldTruth: only the officials see it) and returns its calls, each with its reason and the truth
that caused it. The match runner carries them out: a goal or a penalty through the GameController
(station/match/game_controller.py), the ball or a robot moved through the world's station link. The referee
knows the rules, not the physics; the world knows physics, not the rules (DESIGN.md, "A match").

What is judged (RULES-2006.md; the geometry of goals and throw-ins is sim/referee.py's, shared):
- a goal: the ball wholly inside a goal, in PLAYING; the team not defending that goal scores;
- a kick-off shot may not score: until the ball has been touched outside the centre circle, or by the
  other team, a goal of the kicking team is refused and the ball is thrown in as out over the goal line;
- the ball out (over a side or goal line, OUT_DELAY s): thrown in on the throw-in line, THROW_IN_BACK m
  behind where it went out, towards the goal of the team that touched it last;
- ball holding: the ball under a robot's chin (within HOLD_RADIUS of its chin point) for more than
  BALL_HOLDING_TIME s (the goalie: GOALIE_HOLDING_TIME in its own penalty area), or carried more than
  HOLDING_DISTANCE m so;
- illegal defender: a field player with both front shoulders in its own penalty area;
- pushing: an opponent within PUSH_DISTANCE in front of a robot (within PUSH_CONE of its heading) for more
  than PUSHING_TIME s; the goalie is not called while in its own penalty area;
- leaving the field: the body centre beyond the carpet's edge;
- a fallen robot not up within FALLEN_TIME s: taken out, as a request for pick-up;
- game stuck: no robot touches the ball for GAME_STUCK_TIME s: the ball goes back to the centre spot.
READY judges the robots only (falls, leaving the field); SET and PLAYING's calls need PLAYING.

At SET, `judge_kick_off` calls each robot not in a legal kick-off position (`illegal_at_kick_off`: on the
field in its own half, and outside the centre circle if the other team kicks off), a "placed" call: the runner
places it by hand (a later rule, the SPL's manual placement: station/match/placement.py's hand_placement).
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass, field

from protocol import field as pitch
from protocol import robot as spec
from protocol.angles import wrap
from protocol.messages import Pose2D, RobotTruth, WorldTruth
from sim.referee import THROW_IN_INSET, goal_at, is_out, throw_in_point
from station.match import rules
from station.match.game_controller import COLOURS, GOALIE, GameController, check_colour
from station.match.rules import Call

OUT_DELAY = 1.0  # s, the ball out this long is thrown in (a moment's excursion plays on)
THROW_IN_BACK = 1.0  # m, a throw-in goes this far towards the own goal of the team that played the ball out
HOLD_RADIUS = 0.05  # m, the ball's centre this near a robot's chin point is held (our figure)
CHIN_X = 0.14  # m, the chin point ahead of the body centre, where a held ball sits (the ERS-7's head)
TOUCH_MARGIN = 0.02  # m, the ball this near a robot's outline (beyond its radius) touches it
OUTLINE_X = (-0.10, 0.16)  # m, the robot's outline from behind its rump to its nose, along its heading
OUTLINE_Y = 0.08  # m, half its width, paws included
PUSH_DISTANCE = 0.25  # m, centre to centre: two robots this near are in contact
PUSH_CONE = math.radians(45.0)  # rad, the other robot within this of a robot's heading is pushed by it


@dataclass(frozen=True)
class RefereeCall:
    """One decision: what, why, and the truth that caused it; the match runner carries it out."""

    time: float  # s, game time
    kind: str  # "goal", "kick_off_goal", "ball_out", "game_stuck", "penalty", "placed" (by hand, at SET)
    reason: str  # for people and the log
    colour: str | None = None  # the scoring team (goal) or the penalised robot's team
    number: int | None = None  # the penalised robot
    call: Call | None = None  # the penalty's call
    ball: tuple[float, float] | None = None  # m, where the ball is to be put, field frame of the world
    evidence: dict[str, object] = field(default_factory=dict)  # the truth behind it (positions, times)


def defended_goal(colour: str, first_half: bool) -> str:
    """The goal colour `colour` defends: red the yellow goal and blue the sky-blue one, the other after half time."""
    return pitch.defended_goal(pitch.YELLOW if colour == "red" else pitch.SKYBLUE, first_half)


def own_goal_sign(colour: str, first_half: bool) -> float:
    """-1 if `colour`'s own goal is at -x of the world's frame, +1 if at +x."""
    return math.copysign(1.0, pitch.GOAL_CENTRES[defended_goal(colour, first_half)][0])


def in_own_penalty_area(x: float, y: float, colour: str, first_half: bool) -> bool:
    """Whether (x, y) lies in `colour`'s own penalty area (lines included)."""
    depth = own_goal_sign(colour, first_half) * x - (pitch.FIELD_LENGTH / 2 - pitch.PENALTY_BOX_DEPTH)
    return depth >= 0.0 and abs(y) <= pitch.PENALTY_BOX_WIDTH / 2


def touches(pose: Pose2D, ball: tuple[float, float]) -> bool:
    """Whether the ball (centre, m) touches the robot's outline (a rectangle around its body and head)."""
    dx, dy = ball[0] - pose.x, ball[1] - pose.y
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    ahead, left = c * dx + s * dy, -s * dx + c * dy
    gap_x = max(OUTLINE_X[0] - ahead, 0.0, ahead - OUTLINE_X[1])
    gap_y = max(abs(left) - OUTLINE_Y, 0.0)
    return math.hypot(gap_x, gap_y) <= pitch.BALL_RADIUS + TOUCH_MARGIN


def chin(pose: Pose2D) -> tuple[float, float]:
    """The robot's chin point (m, field frame of the world), where a held ball sits."""
    return (pose.x + CHIN_X * math.cos(pose.theta), pose.y + CHIN_X * math.sin(pose.theta))


def front_shoulders(pose: Pose2D) -> list[tuple[float, float]]:
    """The two front shoulders' points on the ground (m, field frame of the world)."""
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    x, y = pose.x + c * spec.SHOULDER_X, pose.y + s * spec.SHOULDER_X
    return [(x - s * side, y + c * side) for side in (spec.SHOULDER_Y, -spec.SHOULDER_Y)]


@dataclass
class _Watch:
    """Per-robot timers (s, game time; None: not going on)."""

    holding_since: float | None = None
    holding_from: tuple[float, float] = (0.0, 0.0)  # m, where the hold began
    pushing_since: float | None = None
    fallen_since: float | None = None


class MatchReferee:
    """Judges a match from the world's truth, frame by frame (module docstring); keeps its own timers."""

    def __init__(self) -> None:
        self._watch: dict[tuple[str, int], _Watch] = {}
        self._out_since: float | None = None
        self._out_at: tuple[float, float] = (0.0, 0.0)
        self._last_touch: tuple[str, int] | None = None  # the robot that touched the ball last
        self._last_touch_time = 0.0  # s
        self._kick_off: float | None = None  # the GameController's kick-off time being watched
        self._kick_off_over = True  # the ball has left the kick-off: a goal of the kicking team counts

    def judge(self, truth: WorldTruth, game: GameController) -> list[RefereeCall]:
        """The calls for this frame of `truth`, in the game `game` is running (it is read, not changed)."""
        now = truth.time
        robots = [r for r in truth.robots if game.penalty(r.colour, r.number) is None]
        calls: list[RefereeCall] = []
        if game.state in ("READY", "PLAYING"):
            for robot in robots:
                calls += self._robot_calls(robot, now, game.first_half)
        if game.state != "PLAYING":
            self._out_since = None
            self._last_touch_time = now
            return calls
        ball = (truth.ball[0], truth.ball[1])
        if game.kick_off_time != self._kick_off:
            self._kick_off, self._kick_off_over = game.kick_off_time, False
            self._last_touch, self._last_touch_time = None, game.kick_off_time or now  # stuck counts from here
        for robot in robots:
            if touches(robot.pose, ball):
                self._touched(robot, ball, now, game)
        penalised = {(c.colour, c.number) for c in calls}
        for robot in robots:
            if (robot.colour, robot.number) not in penalised:
                calls += self._play_calls(robot, robots, ball, now, game.first_half)
        return calls + self._ball_calls(ball, now, game)

    def judge_kick_off(
        self, truth: WorldTruth, game: GameController, skip: Collection[tuple[str, int]] = ()
    ) -> list[RefereeCall]:
        """At SET: a "placed" call for each robot in `truth` not in a legal kick-off position (its reason says
        why), for the runner to place by hand. A penalised robot is not judged, nor one in `skip` (the runner's:
        out for good, or placed this frame, where this frame's truth does not show it)."""
        calls: list[RefereeCall] = []
        for robot in truth.robots:
            key = (robot.colour, robot.number)
            if game.penalty(*key) is not None or key in skip:
                continue
            why = illegal_at_kick_off(robot.pose, robot.colour, game.first_half, game.kicking)
            if why is not None:
                where = {"robot": _rounded(robot.pose)}
                calls.append(RefereeCall(truth.time, "placed", why, robot.colour, robot.number, evidence=where))
        return calls

    # --- the robots ---------------------------------------------------------------------------------------

    def _robot_calls(self, robot: RobotTruth, now: float, first_half: bool) -> list[RefereeCall]:
        """Falls and leaving the field: judged in READY and PLAYING."""
        watch = self._watch.setdefault((robot.colour, robot.number), _Watch())
        pose = robot.pose
        where = {"robot": _rounded(pose)}
        if abs(pose.x) > pitch.CARPET_LENGTH / 2 or abs(pose.y) > pitch.CARPET_WIDTH / 2:
            self._forget(robot)
            return [self._penalty(robot, Call.LEAVING_THE_FIELD, now, "its body centre is beyond the carpet", where)]
        if not robot.fallen:
            watch.fallen_since = None
            return []
        if watch.fallen_since is None:
            watch.fallen_since = now
        if now - watch.fallen_since <= rules.FALLEN_TIME:
            return []
        self._forget(robot)
        text = f"fallen for {now - watch.fallen_since:.1f} s (more than {rules.FALLEN_TIME:g} s)"
        return [self._penalty(robot, Call.REQUEST_FOR_PICKUP, now, text, where)]

    def _play_calls(
        self, robot: RobotTruth, robots: list[RobotTruth], ball: tuple[float, float], now: float, first_half: bool
    ) -> list[RefereeCall]:
        """Ball holding, illegal defender and pushing: judged in PLAYING."""
        watch = self._watch.setdefault((robot.colour, robot.number), _Watch())
        pose = robot.pose
        where = {"robot": _rounded(pose), "ball": ball}
        goalie_home = robot.number == GOALIE and in_own_penalty_area(pose.x, pose.y, robot.colour, first_half)
        # Illegal defender: both front shoulders in the own penalty area.
        if robot.number != GOALIE and all(
            in_own_penalty_area(x, y, robot.colour, first_half) for x, y in front_shoulders(pose)
        ):
            self._forget(robot)
            return [self._penalty(robot, Call.ILLEGAL_DEFENDER, now, "both front legs in its own penalty area", where)]
        # Ball holding.
        cx, cy = chin(pose)
        if math.hypot(ball[0] - cx, ball[1] - cy) <= HOLD_RADIUS:
            if watch.holding_since is None:
                watch.holding_since, watch.holding_from = now, ball
            held = now - watch.holding_since
            carried = math.dist(ball, watch.holding_from)
            limit = rules.GOALIE_HOLDING_TIME if goalie_home else rules.BALL_HOLDING_TIME
            if held > limit or carried > rules.HOLDING_DISTANCE:
                self._forget(robot)
                text = f"held the ball {held:.1f} s (limit {limit:g} s), carried it {carried:.2f} m"
                return [self._penalty(robot, Call.BALL_HOLDING, now, text, where)]
        else:
            watch.holding_since = None
        # Pushing: an opponent in contact ahead of it.
        pushed = [r for r in robots if r.colour != robot.colour and _pushes(pose, r.pose)]
        if not pushed or goalie_home:
            watch.pushing_since = None
            return []
        if watch.pushing_since is None:
            watch.pushing_since = now
        if now - watch.pushing_since <= rules.PUSHING_TIME:
            return []
        self._forget(robot)
        call = Call.GOALIE_PUSHING if robot.number == GOALIE else Call.PLAYER_PUSHING
        victim = pushed[0]
        text = f"pushed {victim.colour} {victim.number} for {now - watch.pushing_since:.1f} s"
        return [self._penalty(robot, call, now, text, where)]

    def _penalty(self, robot: RobotTruth, call: Call, now: float, reason: str, evidence: dict) -> RefereeCall:
        return RefereeCall(now, "penalty", reason, robot.colour, robot.number, call, evidence=evidence)

    def _forget(self, robot: RobotTruth) -> None:
        """A robot taken out starts with clean timers when it comes back."""
        self._watch.pop((robot.colour, robot.number), None)

    # --- the ball -----------------------------------------------------------------------------------------

    def _touched(self, robot: RobotTruth, ball: tuple[float, float], now: float, game: GameController) -> None:
        self._last_touch, self._last_touch_time = (robot.colour, robot.number), now
        outside_circle = math.hypot(*ball) > pitch.CENTRE_CIRCLE_RADIUS
        if outside_circle or robot.colour != game.kicking:
            self._kick_off_over = True

    def _ball_calls(self, ball: tuple[float, float], now: float, game: GameController) -> list[RefereeCall]:
        evidence: dict[str, object] = {"ball": ball, "last_touch": self._last_touch}
        goal = goal_at(*ball)
        if goal is not None:
            scorer = next(c for c in COLOURS if defended_goal(c, game.first_half) != goal)
            if scorer == game.kicking and not self._kick_off_over:
                text = f"{scorer} scored straight from its kick-off: no goal, the ball is thrown in"
                return [
                    RefereeCall(now, "kick_off_goal", text, scorer, ball=self._throw_in(ball, game), evidence=evidence)
                ]
            self._reset_ball(now)
            text = f"the ball is wholly inside the {goal} goal"
            return [RefereeCall(now, "goal", text, scorer, evidence=evidence)]
        if is_out(*ball):
            if self._out_since is None:
                self._out_since, self._out_at = now, ball
            if now - self._out_since < OUT_DELAY:
                return []
            self._out_since = None
            self._last_touch_time = now
            text = f"the ball went out at ({self._out_at[0]:.2f}, {self._out_at[1]:.2f}) m"
            return [RefereeCall(now, "ball_out", text, ball=self._throw_in(self._out_at, game), evidence=evidence)]
        self._out_since = None
        if now - self._last_touch_time > rules.GAME_STUCK_TIME:
            self._reset_ball(now)
            text = f"no robot touched the ball for {rules.GAME_STUCK_TIME:g} s"
            return [RefereeCall(now, "game_stuck", text, ball=(0.0, 0.0), evidence=evidence)]
        return []

    def _throw_in(self, out_at: tuple[float, float], game: GameController) -> tuple[float, float]:
        """The throw-in point for a ball out at `out_at`: THROW_IN_BACK towards the last toucher's own goal."""
        x, y = throw_in_point(*out_at)
        if self._last_touch is not None:
            x += THROW_IN_BACK * own_goal_sign(self._last_touch[0], game.first_half)
        limit = pitch.FIELD_LENGTH / 2 - THROW_IN_INSET
        return (max(-limit, min(limit, x)), y)

    def _reset_ball(self, now: float) -> None:
        self._out_since, self._last_touch, self._last_touch_time = None, None, now


def illegal_at_kick_off(pose: Pose2D, colour: str, first_half: bool, kicking: str) -> str | None:
    """Why a robot at `pose` may not stand there for a kick-off (None if it may): its centre must be on the
    field in its own half, and a robot of the team not kicking off outside the centre circle."""
    check_colour(colour, "referee")
    check_colour(kicking, "referee")
    if abs(pose.x) > pitch.FIELD_LENGTH / 2 or abs(pose.y) > pitch.FIELD_WIDTH / 2:
        return f"off the field at ({pose.x:.2f}, {pose.y:.2f})"
    if own_goal_sign(colour, first_half) * pose.x < 0.0:
        return f"in the opponents' half at ({pose.x:.2f}, {pose.y:.2f})"
    if colour != kicking and math.hypot(pose.x, pose.y) < pitch.CENTRE_CIRCLE_RADIUS:
        return f"in the centre circle at ({pose.x:.2f}, {pose.y:.2f}), the other team kicks off"
    return None


def _rounded(pose: Pose2D) -> tuple[float, float, float]:
    """A pose as a call's evidence gives it: to the mm and mrad."""
    return (round(pose.x, 3), round(pose.y, 3), round(pose.theta, 3))


def _pushes(pose: Pose2D, other_pose: Pose2D) -> bool:
    """Whether a robot at `pose` pushes one at `other_pose`: in contact, and the other ahead of it."""
    dx, dy = other_pose.x - pose.x, other_pose.y - pose.y
    if math.hypot(dx, dy) > PUSH_DISTANCE:
        return False
    return abs(wrap(math.atan2(dy, dx) - pose.theta)) <= PUSH_CONE


def tell_game(game: GameController, call: RefereeCall) -> bool:
    """Tell the GameController what `call` decides for the game: a goal scored, a robot penalised. True if the
    game changed (a refused goal, e.g. of a team over its budget, does not); ball placements are the world's."""
    if call.kind == "goal" and call.colour is not None:
        return game.goal(call.colour, call.time, call.reason)
    if call.kind == "penalty" and call.colour is not None and call.number is not None and call.call is not None:
        game.penalise(call.colour, call.number, call.call, call.time, call.reason)
        return True
    return False
