"""Positioning actions: walk to a field pose worked out afresh each frame and hold it, watching the ball.

READY's kick-off position, the goalie's place between ball and goal, the defender's place and the supporter's
(a passing lane ahead of the ball, or close in on a scrum). They need the pose estimate (without one the robot
stands and looks). They never finish on their own, except when the ball comes into the zone where the role plays
it (BALL_NEAR).
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from player.planner.actions.action import Action, Cause, Step
from player.planner.basic_skills import BasicSkills
from player.planner.kick_model import load_kick_model
from player.planner.obstacles import mate_at_ball, steer_around
from player.planner.params import PlannerParams
from player.planner.passing import LANE_CLEARANCE, opponents, segment_distance
from player.planner.penalty_area import AREA_FRONT, AREA_HALF_WIDTH
from player.planner.world_model import OPPONENT_GOAL, OWN_GOAL, Ball, SeenRobot, WorldModel
from protocol import field
from protocol.angles import wrap
from protocol.messages import HeadRequest

#: Field pose: x, y (m), theta (rad), our field frame.
FieldPose = tuple[float, float, float]
Point = tuple[float, float]  # m, our field frame
HALF_WIDTH = field.FIELD_WIDTH / 2  # m
HALF_LENGTH = field.FIELD_LENGTH / 2  # m
# m/s: a ball rolling towards the goalie faster than this is a shot to block (My Environment's velocity of a ball
# lying still reads up to about 0.5 m/s while the robot turns; a shot at 1.2 m/s still comes in at about 1 m/s)
SHOT_SPEED = 0.4
# m/s: a ball rolling towards our goal line faster than this (field frame) is a shot: the goalie leaves a chase for
# its line and does not run at it (twice SHOT_SPEED: above the velocity My Environment reads a still ball at)
SHOT_IN = 0.8
SHOT_REACH = field.GOAL_WIDTH  # m: a shot passing the goalie farther to its side than this is not its to block
SHOT_TRACK = 8  # frames (about 0.27 s at 30 Hz): the ball's latest places a shot's line is fitted to
SHOT_SPAN = 0.1  # m: the places must span this much to fit a line
SHOT_HOLD = 0.5  # s: a shot is blocked this long after the fit's time for the ball to pass the goalie
SHOT_AGE = 0.4  # s: places older than this leave the track (a glance away, a lost ball, a jump of the pose estimate)
SHOT_LONGEST = 2.0  # s: a shot is blocked at most this long after its latest fit
# m: a shot's line must cross our goal line within this of the goal's middle (the goal's half width, the ball's
# radius, and the pose estimate's error), else it goes wide and is not blocked
SHOT_ON_GOAL = field.GOAL_WIDTH / 2 + field.BALL_RADIUS + 0.1
BLOCK_INSIDE = 0.1  # m: the block point stays this far inside our penalty area (and off our goal line)
BLOCK_X = (OWN_GOAL[0] + BLOCK_INSIDE, AREA_FRONT - BLOCK_INSIDE)  # m: the block point's field x, least and most
BLOCK_Y = AREA_HALF_WIDTH - BLOCK_INSIDE  # m: the block point's farthest |field y|
FRONT_BEARING = math.pi / 2 + 0.3  # rad: without a pose, a ball within this bearing is in front of the goalie
SHOT_STILL = 3  # frames: a ball seen this many in a row not rolling at the goalie ends a shot
STANCE_SWITCH = 0.2  # rad: the ball this far beyond straight ahead on the other side turns the goalie's stance over
WATCH_CLOSELY = 1.0  # m: the goalie never looks away from a ball this near
# The supporter's place (SupportPosition).
LEFT, RIGHT = 1.0, -1.0  # the sides of the kick's line, looking from the ball towards the goal
NO_BALL_PLACE = (-1.0, 0.0, 0.0)  # m, m, rad: with no ball known, a metre behind the centre spot, facing the goal
SIDE_MARGIN = 0.3  # m: the place stays this far inside the field lines (the robot's half length and the pose's error)
SIDE_RANGE = 2.0  # m: opponents this near the ball count for the lane's side
SIDE_HOLD = 3.0  # s: a side kept this long after a change (going over crosses the attacker's line)
SCRUM_HOLD = 1.0  # s: a scrum seen this recently still is one (My Environment loses robots hidden a moment)
BALL_CLEARANCE = 0.4  # m: the walk to the place passes the ball at least this far (not through the attacker's play)
PLACE_X = HALF_LENGTH - SIDE_MARGIN  # m: the farthest field x of the place (SIDE_MARGIN before their goal line)
PLACE_Y = HALF_WIDTH - SIDE_MARGIN  # m: the farthest |field y| of the place
THEIR_AREA_FRONT = -AREA_FRONT  # m, field x of the opponent penalty area's front line (ours mirrored)


class KeepPosition(Action):
    """Base: walk to `target(world)` and stay there (within `arrive_distance()`, twice that before moving again)."""

    needs_ball = False  # True: halt with BALL_LOST when the ball is not known (the role searches it)

    def arrive_distance(self) -> float:
        """m: the place is reached this near (planner.toml's arrive_distance unless a subclass holds it closer)."""
        return self.params.arrive_distance

    def reset(self) -> None:
        super().reset()
        self.arrived = False

    def target(self, world: WorldModel) -> FieldPose | None:
        """The pose to hold this frame (None: stand where it is)."""
        raise NotImplementedError

    def ball_near(self, world: WorldModel) -> bool:
        """Whether the ball has come where the role plays it (the action then halts with BALL_NEAR)."""
        return False

    def place_ball(self, world: WorldModel) -> Ball | None:
        """The ball the place is worked out from (None: not known; with needs_ball, the action halts)."""
        return world.ball

    def head(self, world: WorldModel, skills: BasicSkills) -> HeadRequest:
        """Where to look: the ball, with glances at the landmarks."""
        return skills.watch(world.ball)

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        if self.ball_near(world):
            return Cause.BALL_NEAR
        if self.needs_ball and self.place_ball(world) is None:
            return Cause.BALL_LOST
        head = self.head(world, skills)
        target = self.target(world)
        pose = world.pose
        if target is None or pose is None:
            return skills.stand(head)
        x, y, theta = target
        distance = math.hypot(x - pose.x, y - pose.y)
        turned = abs(wrap(theta - pose.theta))
        p = self.params
        slack = 2.0 if self.arrived else 1.0  # hysteresis: do not shuffle about the spot
        self.arrived = distance <= slack * self.arrive_distance() and turned <= slack * p.arrive_angle
        if self.arrived:
            return skills.stand(head)
        return skills.walk_to_field(world, *self.way(world, (x, y)), theta, head)

    def way(self, world: WorldModel, place: Point) -> Point:
        """The field point to walk to now on the way to `place` (the place itself unless a subclass goes round)."""
        return place


class GoToKickoff(KeepPosition):
    """READY: walk to our kick-off position (protocol.field.kickoff_position), facing the opponent goal."""

    name = "go_to_kickoff"

    def target(self, world: WorldModel) -> FieldPose | None:
        return field.kickoff_position(world.number, world.kicking)

    def head(self, world: WorldModel, skills: BasicSkills) -> HeadRequest:
        return HeadRequest(scan=True)  # where it goes matters, not the ball: landmarks for localization


class GuardGoal(KeepPosition):
    """Goalie (report Sec. 5.1: "a goalie's main aim is saving goal"): on a line goalie_depth in front of our goal,
    between the ball and the goal centre, turned goalie_stance_angle away from the ball and watching it.

    The stance: the walk is faster forward than sideways (walk.toml's max_forward 0.25, max_left 0.12 m/s; in the
    bench's shots a goalie asked to sidestep at full speed made about 0.08 m/s, one walking forward 0.25) and the
    robot longer than wide, so a goalie turned from the ball steps across a shot's way faster and covers more of
    it than one facing it (a goalie facing the ball let shots pass 0.1 to 0.2 m beside it, still stepping towards
    them); the head turns to the ball (the pan reaches 88 degrees). The side it turns to is kept until the ball is
    STANCE_SWITCH beyond the other side of straight ahead of the goal (no turning to and fro as the ball crosses
    the middle).

    A shot on its way is blocked (`crossing`): the goalie walks to the point of the shot's line nearest to it, the
    line fitted to the ball's latest places, at once and at full speed (goalie_block_gain), its eyes on the ball;
    it keeps doing so until the ball has had time to pass (the fit's speed, plus SHOT_HOLD) or is seen lying
    still, even when it loses sight of it (a ball at its feet): it never runs at a ball still rolling at it.
    """

    name = "guard_goal"

    def reset(self) -> None:
        super().reset()
        #: a shot's latest places: (time s, x m, y m), field frame (robot frame without a pose)
        self.track: deque[tuple[float, float, float]] = deque(maxlen=SHOT_TRACK)
        self.shot: Shot | None = None  # the shot being blocked
        self.still = 0  # frames in a row the ball was seen not rolling at us (a shot ends after SHOT_STILL)
        self.side = 0.0  # +1: turned right of the ball (it lies to our left), -1 left of it, 0: none yet
        self.passes: Point | None = None  # this frame's block point (robot frame), from `crossing`

    def target(self, world: WorldModel) -> FieldPose | None:
        x = OWN_GOAL[0] + self.params.goalie_depth
        ball = world.ball.field_position if world.ball is not None else None
        if ball is None:
            return x, 0.0, 0.0
        bx, by = ball
        y = by * (x - OWN_GOAL[0]) / max(bx - OWN_GOAL[0], 0.05)  # on the line from the goal centre to the ball
        y = max(-field.GOAL_WIDTH / 2, min(field.GOAL_WIDTH / 2, y))
        facing = math.atan2(by - y, bx - x)
        return x, y, wrap(facing - self.stance_side(facing) * self.params.goalie_stance_angle)

    def arrive_distance(self) -> float:
        """m: goalie_arrive_distance (in the bench the field players' 0.12 m, twice that before moving again, left
        the goalie standing up to 0.2 m off its place when the shot came)."""
        return self.params.goalie_arrive_distance

    def stance_side(self, facing: float) -> float:
        """+1 (turned right of the ball: it lies to our left) or -1, for the ball at `facing` (rad, field frame,
        from the guard point): the side that turns the robot towards the field's middle, kept until the ball lies
        STANCE_SWITCH beyond straight ahead on the other side."""
        if self.side == 0.0 or self.side * facing < -STANCE_SWITCH:
            self.side = 1.0 if facing >= 0.0 else -1.0
        return self.side

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        self.passes = self.crossing(world)
        if self.passes is None:
            return super().operate(world, skills)
        self.arrived = False  # after the block, walk back to the place before holding it again
        gain = self.params.goalie_block_gain
        return skills.walk(gain * self.passes[0], gain * self.passes[1], 0.0, skills.track_ball(world.ball))

    def crossing(self, world: WorldModel) -> Point | None:
        """The robot-frame point (m) to walk to against a shot on its way, or None if none is.

        A shot begins with a fresh ball in front (`in_front`) rolling at the goalie faster than SHOT_SPEED (My
        Environment's velocity) whose places (the latest SHOT_TRACK frames within SHOT_AGE, `fit_shot`) span
        SHOT_SPAN and whose line passes within SHOT_REACH of the goalie, ahead of the ball, and (with a pose) into
        our goal (`Shot.on_goal`). The point is the line's nearest to the goalie, from the latest fit (its line in
        the field frame, so that the goalie's own steps do not bend it; an error of the pose estimate cancels on the
        way there and back), kept inside our penalty area (BLOCK_X, BLOCK_Y: a cross's line drew the goalie out in
        front of it, and a shot's into its own goal). The shot ends when the ball has had time to pass (SHOT_HOLD
        after the fit's time to the point, at most SHOT_LONGEST), or is seen SHOT_STILL frames in a row not rolling
        at us (it lies still, or it bounced off): the places of a still ball, whose velocity My Environment reads
        as rolling now and then, do not span SHOT_SPAN. A ball not seen meanwhile (at the goalie's feet) leaves
        the shot as it was."""
        ball = world.ball
        if ball is not None and ball.fresh and in_front(world, ball):
            if rolling_at(ball, SHOT_SPEED):
                self.still = 0
                if ball.seen_now:
                    while self.track and self.track[0][0] < world.time - SHOT_AGE:
                        self.track.popleft()  # an old place would stretch the fit over seconds and slow it
                    place = world.to_field(ball.x, ball.y) or (ball.x, ball.y)
                    self.track.append((world.time, *place))
                    self.aim(world)
            elif ball.seen_now:
                self.still += 1
                if self.still >= SHOT_STILL:
                    self.track.clear()
                    self.shot = None
        if self.shot is not None and world.time > self.shot.until:
            self.track.clear()
            self.shot = None
        if self.shot is None:
            return None
        pose = world.pose
        if pose is None:
            return self.shot.nearest((0.0, 0.0))[0]
        x, y = self.shot.nearest((pose.x, pose.y))[0]
        foot = world.to_robot(min(max(x, BLOCK_X[0]), BLOCK_X[1]), min(max(y, -BLOCK_Y), BLOCK_Y))
        assert foot is not None
        return foot

    def aim(self, world: WorldModel) -> None:
        """The shot from the track (see `crossing`): kept while the places are too few to fit; dropped when the fit
        is slower than SHOT_SPEED, passes wide of the goalie or (with a pose) of our goal, or the ball has passed
        the goalie."""
        fit = fit_shot(self.track)
        if fit is None:
            return
        point, (vx, vy) = fit
        speed = math.hypot(vx, vy)
        if speed < SHOT_SPEED:
            self.shot = None  # no shot (and no direction to a ball standing still)
            return
        here = (world.pose.x, world.pose.y) if world.pose is not None else (0.0, 0.0)
        shot = Shot(point, (vx / speed, vy / speed), 0.0)
        foot, ahead = shot.nearest(here)
        if ahead <= 0.0 or math.dist(foot, here) > SHOT_REACH or (world.pose is not None and not shot.on_goal()):
            self.shot = None
            return
        self.shot = dataclasses.replace(shot, until=world.time + min(ahead / speed + SHOT_HOLD, SHOT_LONGEST))

    def head(self, world: WorldModel, skills: BasicSkills) -> HeadRequest:
        ball = world.ball
        # a ball at our feet or shot at us: no glances away (not on My Environment's velocity towards us alone: that
        # of a still ball swings above SHOT_SPEED and would cut into the glances for the localization)
        if ball is not None and (ball.distance < WATCH_CLOSELY or self.shot is not None or shot_at_goal(world)):
            return skills.track_ball(ball)
        return skills.watch(ball)

    def ball_near(self, world: WorldModel) -> bool:
        ball = world.ball
        if ball is None or ball.field_position is None or self.passes is not None or shot_coming(world):
            return False  # a shot on its way (or one beginning: its track is still short) is blocked, not run at
        return goalies_ball(ball.field_position, self.params)


def goalies_ball(ball: tuple[float, float], params: PlannerParams, slack: float = 0.0, side_slack: float = 0.0) -> bool:
    """Whether the ball (our field frame, m) is the goalie's to clear: within goalie_clear_distance + `slack` of our
    goal's centre, or in our penalty area grown by a field player's keep-out margin, and towards the field by its
    approach distance and `slack` too, sideways by `side_slack` only. In front of the area a field player cannot
    get behind the ball (its walk targets stay outside the area grown by the margin: penalty_area.py; it approaches
    from our goal's side), and in a match a ball lay 10 s at (-1.81, 0.51), 1.03 m from the goal, beyond the
    goalie's reach, while two mates walked round it, until an opponent scored with it. Beside the area it can (the
    approach point lies level with the ball): a zone grown sideways by the approach distance too sent the goalie
    out to 2.2 m from its goal."""
    bx, by = ball
    if math.hypot(bx - OWN_GOAL[0], by - OWN_GOAL[1]) <= params.goalie_clear_distance + slack:
        return True
    margin = params.penalty_area_margin
    return (
        bx < AREA_FRONT + margin + params.approach_distance + slack and abs(by) < AREA_HALF_WIDTH + margin + side_slack
    )


@dataclass(frozen=True)
class Shot:
    """A shot on its way: the ball's place at the fit's newest time and its unit direction (field frame; robot frame
    without a pose), and the time (s) by which it has passed the goalie."""

    point: Point
    direction: Point
    until: float

    def on_goal(self) -> bool:
        """Whether the line (field frame) crosses our goal line, heading there, within SHOT_ON_GOAL of its middle."""
        (px, py), (ux, uy) = self.point, self.direction
        if ux >= 0.0:
            return False
        return abs(py + (OWN_GOAL[0] - px) * uy / ux - OWN_GOAL[1]) <= SHOT_ON_GOAL

    def nearest(self, here: Point) -> tuple[Point, float]:
        """The point of the shot's line nearest to `here` (m), and how far ahead of the ball it lies (m, along the
        shot; negative: behind it)."""
        (px, py), (ux, uy) = self.point, self.direction
        ahead = (here[0] - px) * ux + (here[1] - py) * uy
        return (px + ahead * ux, py + ahead * uy), ahead


def rolling_at(ball: Ball, speed: float) -> bool:
    """Whether My Environment's velocity of `ball` (robot frame) brings it nearer to us faster than `speed` m/s."""
    if ball.distance <= 0.0:
        return False
    return -(ball.velocity[0] * ball.x + ball.velocity[1] * ball.y) / ball.distance > speed


def in_front(world: WorldModel, ball: Ball) -> bool:
    """Whether `ball` lies in front of the goalie: farther up the field than it (field frame, with a pose and the
    ball's field place), else within FRONT_BEARING. Not the robot frame's x > 0: the goalie stands turned
    goalie_stance_angle from the ball, and with its heading's error a shot at it came in from behind its side."""
    if world.pose is not None and ball.field_position is not None:
        return ball.field_position[0] > world.pose.x
    return abs(ball.bearing) < FRONT_BEARING


def shot_coming(world: WorldModel) -> bool:
    """Whether the ball, seen within FRESH, rolls at us faster than SHOT_SPEED (My Environment's velocity) or is shot
    at our goal (`shot_at_goal`)."""
    ball = world.ball
    if ball is None or not ball.fresh:
        return False
    return rolling_at(ball, SHOT_SPEED) or shot_at_goal(world)


def shot_at_goal(world: WorldModel) -> bool:
    """Whether the ball, seen within FRESH, rolls towards our goal line faster than SHOT_IN (My Environment's
    velocity, turned into the field frame by the pose estimate): above the velocity of a still ball."""
    ball = world.ball
    if ball is None or not ball.fresh or world.pose is None:
        return False
    c, s = math.cos(world.pose.theta), math.sin(world.pose.theta)
    return c * ball.velocity[0] - s * ball.velocity[1] < -SHOT_IN


def fit_shot(track: Sequence[tuple[float, float, float]]) -> tuple[Point, Point] | None:
    """The ball's place at the newest time (m) and its velocity (m/s) of the least-squares fit x(t), y(t) of the
    (time s, x m, y m) places, or None for fewer than three places or places spanning less than SHOT_SPAN from the
    first to the last (too short a track to fit a direction to)."""
    if len(track) < 3 or math.dist(track[0][1:], track[-1][1:]) < SHOT_SPAN:
        return None
    n = len(track)
    mt, mx, my = (sum(p[i] for p in track) / n for i in range(3))
    stt = sum((p[0] - mt) ** 2 for p in track)
    if stt <= 0.0:
        return None
    vx = sum((p[0] - mt) * (p[1] - mx) for p in track) / stt
    vy = sum((p[0] - mt) * (p[2] - my) for p in track) / stt
    dt = track[-1][0] - mt
    return (mx + vx * dt, my + vy * dt), (vx, vy)


class DefendPosition(KeepPosition):
    """Defender: halfway between the ball and our goal, not nearer the goal than defender_line; clears a near ball."""

    name = "defend_position"

    def target(self, world: WorldModel) -> FieldPose | None:
        line = self.params.defender_line
        ball = world.ball.field_position if world.ball is not None else None
        if ball is None:
            return line, 0.0, 0.0
        bx, by = ball
        x = max(line, (bx + OWN_GOAL[0]) / 2)
        y = by / 2
        return x, y, math.atan2(by - y, bx - x)

    def ball_near(self, world: WorldModel) -> bool:
        ball = world.ball
        if ball is None or not ball.fresh or ball.distance > self.params.defender_clear_distance:
            return False
        return ball.field_position is None or ball.field_position[0] < 0.0  # in our half


class SupportPosition(KeepPosition):
    """Supporter (issues 15, 17): in a passing lane ahead of the ball, or close in on a scrum to take a loose ball.

    The lane: supporter_distance from the ball, supporter_angle to one side of the line the attacker's kick would
    send the ball along (from the ball towards the opponent goal's centre, turned by the kick model's direction):
    the attacker, facing the goal at the grab, then turns as far to either side to pass (pass_decision.py weighs a
    pass only within turn_reach, about 40 degrees, of its heading), and a lane wide of the goal line clears an
    opponent standing in front of the ball (the one that makes a pass worth it). The side: the one with fewer
    opponents seen (on its pass line, then within SIDE_RANGE of the ball), the other when its place would leave the
    field, kept SIDE_HOLD s after a change (going over means crossing the attacker's line). In a scrum (an opponent
    and a mate nearer the ball than us, both within supporter_scrum_radius of it, seen in the last SCRUM_HOLD s) it
    closes in to supporter_scrum_distance, supporter_scrum_angle off the kick's line on its side, where a ball
    squeezed out towards the goal comes: it never stands on the attacker's line nor at the ball, and the auction
    hands it the attack when the ball comes to it. A scrum place an opponent stands on (within push reach:
    pushing.py) is left for the lane's. The way there goes round the ball (`way`). All of it from the robot's own
    belief: its pose, its ball (or the mates'), the robots My Environment remembers. Never deeper than our penalty
    area's front, always SIDE_MARGIN inside the field lines, never behind the ball (level with it where the field
    ends), never in the opponent's penalty area (`inside`); facing the ball. No offside in 2006 (RULES-2006.md):
    standing ahead of the ball is legal.
    """

    name = "support_position"
    needs_ball = True

    def __init__(self, params: PlannerParams) -> None:
        self.kick = load_kick_model(params.kick_action or "kick_forward")
        # The lane's side and the scrum's memory outlive a reset: the auction weighs this very action's place every
        # frame in PLAYING (its support bid, roles/auction.py), so they follow the play whatever role we hold, and a
        # supporter entering the role walks to the place its bid was for (a side chosen afresh there went to one
        # side while the bid, sent with the claim a frame before, was for the other). Their holds expire by time.
        self.side = 0.0  # +1: left of the kick's line (looking from the ball towards the goal), -1 right, 0: none yet
        self.side_since = -math.inf  # s: when the side was last changed
        self.scrum_seen = -math.inf  # s: when a scrum was last seen
        super().__init__(params)

    def reset(self) -> None:
        super().reset()
        self.scrum = False  # this frame's place is the scrum's

    def place_ball(self, world: WorldModel) -> Ball | None:
        """The ball we see or remember, else the last sighting (ours, or the mates' team ball) if it is at most
        team_ball_age old: a supporter that loses a ball at its own feet (under its chin in a scrum, where the mates'
        ball is left to its own eyes) walks to its place instead of searching on top of it (in a match one turned
        there for 17 s while the attacker kept off the mate at the ball)."""
        last = world.last_ball
        if world.ball is not None or last is None:
            return world.ball
        return last if last.age <= self.params.team_ball_age else None

    def target(self, world: WorldModel) -> FieldPose | None:
        p = self.params
        seen = self.place_ball(world)
        ball = seen.field_position if seen is not None else None
        if seen is None or ball is None:
            self.scrum = False
            return NO_BALL_PLACE
        line = math.atan2(OPPONENT_GOAL[1] - ball[1], OPPONENT_GOAL[0] - ball[0]) + self.kick.direction
        others = opponents(world)
        side = self.choose_side(world.time, ball, line, others)
        if in_scrum(seen, world.robots, p.supporter_scrum_radius):
            self.scrum_seen = world.time
        lane = self.inside(lane_point(ball, line, side, p.supporter_distance, p.supporter_angle), ball)
        x, y = lane
        self.scrum = self.scrum_recent(world.time)
        if self.scrum:
            close = self.inside(lane_point(ball, line, side, p.supporter_scrum_distance, p.supporter_scrum_angle), ball)
            reach = p.push_distance + p.push_margin  # an opponent standing there would be pushed
            self.scrum = all(math.dist(close, o) > reach for o in others)
            x, y = close if self.scrum else lane
        return x, y, math.atan2(ball[1] - y, ball[0] - x)

    def scrum_recent(self, now: float) -> bool:
        """Whether a scrum was seen at the ball within SCRUM_HOLD s of `now` (s), as of the last `target`."""
        return now - self.scrum_seen <= SCRUM_HOLD

    def way(self, world: WorldModel, place: Point) -> Point:
        """Round the ball, BALL_CLEARANCE wide, when the straight way to the place passes nearer (from behind the ball
        to a place ahead of it, it would cross the attacker's play and kick the ball), by obstacles.py's side-step
        point, the ball standing in for a robot in the way."""
        ball = world.ball
        here = world.to_robot(*place)
        if ball is None or here is None:
            return place
        stand_in = SeenRobot(ball.x, ball.y, "", False, ball.age, 1.0)
        step = steer_around(*here, (stand_in,), BALL_CLEARANCE, self.params.avoid_near)
        return place if step == here else (world.to_field(*step) or place)

    def inside(self, point: Point, ball: Point) -> Point:
        """`point` kept SIDE_MARGIN inside the field lines, never deeper than our penalty area's front grown by the
        keep-out margin (a place near the goal line beside the area was reached across the area's corner: an
        illegal-defender call in a match), never behind `ball` (level with it where the field ends: near their
        goal line the lane's bearing turns across the field, and a place behind the ball stands in the attacker's
        way round it), and out of the opponent's penalty area grown by that margin (the area is their goalie's,
        and a robot in it blocks the lanes to the goal): beside it, on the point's side unless that lies nearer
        the ball than supporter_scrum_distance (at the attacker's play), else on the other side."""
        margin = self.params.penalty_area_margin
        x = max(AREA_FRONT + margin, min(PLACE_X, point[0]), min(PLACE_X, ball[0]))
        y = max(-PLACE_Y, min(PLACE_Y, point[1]))
        edge = AREA_HALF_WIDTH + margin
        if x <= THEIR_AREA_FRONT - margin or abs(y) >= edge:
            return x, y
        near = edge if y >= 0.0 else -edge
        y = near if math.dist((x, near), ball) >= self.params.supporter_scrum_distance else -near
        return x, y

    def choose_side(self, now: float, ball: Point, line: float, others: list[Point]) -> float:
        """The lane's side this frame: kept SIDE_HOLD s after a change; then the side whose lane place lies in the
        field, of those the one whose pass line fewer opponents block (within passing.py's LANE_CLEARANCE of the
        kick's travel towards the place: the pass decision's own test), then the one with fewer opponents within
        SIDE_RANGE of the ball, on a tie the one we hold (at first the one nearer the field's long axis: more room).
        An opponent in front of the ball blocks the right lane sooner: the kick pulls left, so that lane lies nearer
        the goal's line."""
        if self.side != 0.0 and now - self.side_since < SIDE_HOLD:
            return self.side
        p = self.params

        def rank(side: float) -> tuple[bool, int, int, bool, float]:
            place = lane_point(ball, line, side, p.supporter_distance, p.supporter_angle)
            end = lane_point(ball, line, side, self.kick.travel, p.supporter_angle)
            blocking = sum(1 for o in others if segment_distance(o, ball, end) < LANE_CLEARANCE)
            count = sum(1 for o in others if math.dist(o, ball) <= SIDE_RANGE and side_of(ball, line, o) == side)
            return self.inside(place, ball) != place, blocking, count, side != self.side, abs(place[1])

        side = min((LEFT, RIGHT), key=rank)
        if side != self.side:
            self.side, self.side_since = side, now
        return side


def lane_point(ball: Point, line: float, side: float, distance: float, angle: float) -> Point:
    """The field point `distance` m from `ball`, `angle` rad to `side` (LEFT or RIGHT) of the direction `line`."""
    bearing = line + side * angle
    return ball[0] + distance * math.cos(bearing), ball[1] + distance * math.sin(bearing)


def side_of(ball: Point, line: float, point: Point) -> float:
    """LEFT or RIGHT: the side of the line from `ball` in direction `line` (rad) that `point` lies on."""
    across = math.cos(line) * (point[1] - ball[1]) - math.sin(line) * (point[0] - ball[0])
    return LEFT if across > 0.0 else RIGHT


def in_scrum(ball: Ball, robots: Sequence[SeenRobot], radius: float) -> bool:
    """Whether `ball` (robot frame) is in a scrum: an opponent and a mate nearer to it than we are (our attacker at
    it) both within `radius` m of it, of the robots My Environment remembers."""
    opponent = any(not r.mate and math.hypot(r.x - ball.x, r.y - ball.y) <= radius for r in robots)
    return opponent and mate_at_ball(ball, robots, radius) is not None
