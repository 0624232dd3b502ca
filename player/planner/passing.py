"""The pass choice (issue 17): to which mate, and where, a kick of ours should send the ball.

From the mates' team messages (player/planner/team_view.py's MateState: their pose estimates) and the kick model
(player/planner/kick_model.py: the kick sends the ball `travel` m in `direction`), the passer weighs each mate:
aimed straight at the mate, the ball rolls through the mate's place if the mate is nearer than the kick's travel,
else stops short of it; the mate must walk to the point of the ball's path nearest to it, and get there before
the ball has stopped rolling (player/planner/intercept.py's roll). A mate is left out when it is fallen,
penalised, lost (pose confidence below MIN_CONFIDENCE), its message is stale, it looks away from the ball (its
heading more than LOOKING_AWAY from the bearing of the ball: it would not see the pass coming), when an
opponent My Environment remembers stands in the pass's lane (`in_lane`), or when the caller's own rule (`allowed`,
e.g. the challenge's band) says no. Of the rest, the one with the shortest walk is chosen. All of it is the robot's
own belief and its mates' words; no ground truth.

The lane: ahead of the ball, an opponent within LANE_CLEARANCE of the ball's path blocks it, and within
LANE_CLEARANCE of where the ball stops; but at the ball the lane narrows to LANE_NEAR, widening to LANE_CLEARANCE
over LANE_WIDENS, and an opponent beside or behind the ball is not in it. An opponent at the ball is in the scrum,
not on the line: the kicked ball is past it in a blink, too soon for it to step in, unless its body stands on the
path (in matches the ball is in a scrum most of the time, an opponent always within LANE_CLEARANCE of the ball, and
the old lane, the segment's LANE_CLEARANCE all round the ball, refused every pass).

Where we see a mate in our uniform within SEEN_MATE of where its message puts it, the pass is laid to where we
see it (by our own pose estimate, like the ball and the opponents): the pass's line, its clearance from the
opponents and the turn to it are then relative to what the robot's eyes see, whatever its heading error (0.2 rad
of it put an opponent 0.46 m off the line on it, by the mate's own word, in a staged game).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from player.planner.intercept import launch_speed, roll_time, rolled
from player.planner.kick_model import KickModel
from player.planner.team_view import MateState
from player.planner.world_model import WorldModel
from protocol.angles import wrap

LOOKING_AWAY = 1.4  # rad: a mate whose heading is farther than this from the bearing of the ball looks away
LANE_CLEARANCE = 0.35  # m: an opponent nearer than this to the ball's path blocks the pass (beyond LANE_WIDENS)
#: m: at the ball, an opponent's centre nearer the ball's path than this blocks it: half its length with the head
#: (0.12 m) and the ball's radius, its body on the path (the ball is past it before it can step in)
LANE_NEAR = 0.17
LANE_WIDENS = 0.6  # m from the ball along the path where the lane has widened to LANE_CLEARANCE (0.4 s of the roll)
MIN_CONFIDENCE = 0.3  # [0, 1]: a mate less sure of its pose than this is not passed to
MATE_AGE = 6.0  # s: a mate's message older than this is too old to pass on (a still mate sends every 3 s or so,
# planner.toml's send_heartbeat, later when the budget is short; one that moved 0.3 m sends at once)
MATE_SPEED = 0.15  # m/s: the walk a mate is counted on to make towards the ball (its average with turning)
MIN_PASS = 0.6  # m: a mate nearer the ball than this is not passed to (it may as well take the ball)
PASS_HEARD = 6.0  # s: a mate's pass intent older than this is over
PASS_TOLD = 4.0  # s after the kick the pass is still told (the mate is on its way to the ball)
AIM = 2.0  # m: the aim point stands this far from the ball along the kick's heading
SEEN_MATE = 0.8  # m: a mate seen this near where it says it stands, or near the pass's target, is the one passed to

Point = tuple[float, float]


@dataclass(frozen=True)
class PassChoice:
    """A pass: to which mate, the point it should meet the ball (m, field frame), the heading to kick in (rad,
    field frame: the robot faces this, the kick's own direction added, to send the ball at the mate), and the
    mate's walk to the point (m) and the ball's time to get there (s)."""

    mate: int
    target: Point
    heading: float
    walk: float
    time: float


def segment_distance(p: Point, a: Point, b: Point) -> float:
    """m from point `p` to the segment a-b."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = dx * dx + dy * dy
    t = 0.0 if n == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / n))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def lane_clearance(along: float) -> float:
    """m: how far from the pass's path an opponent `along` m ahead of the ball on it must stand not to block it."""
    return LANE_NEAR + (LANE_CLEARANCE - LANE_NEAR) * min(1.0, along / LANE_WIDENS)


def in_lane(p: Point, ball: Point, end: Point) -> bool:
    """Whether an opponent at `p` blocks the pass from `ball` to `end` (where the ball stops): ahead of the ball
    within lane_clearance of the path, or within LANE_CLEARANCE of the end; beside or behind the ball it does not."""
    dx, dy = end[0] - ball[0], end[1] - ball[1]
    length = math.hypot(dx, dy)
    if length == 0.0:
        return False
    along = ((p[0] - ball[0]) * dx + (p[1] - ball[1]) * dy) / length
    if along <= 0.0:
        return False
    if along >= length:
        return math.dist(p, end) < LANE_CLEARANCE
    across = abs((p[1] - ball[1]) * dx - (p[0] - ball[0]) * dy) / length
    return across < lane_clearance(along)


def looks_away(mate: MateState, ball: Point) -> bool:
    """Whether the mate's heading points more than LOOKING_AWAY away from the ball (it would not see it come)."""
    m = mate.message
    return abs(wrap(math.atan2(ball[1] - m.y, ball[0] - m.x) - m.theta)) > LOOKING_AWAY


def opponents(world: WorldModel) -> list[Point]:
    """The opponents My Environment remembers, field frame (none without a pose)."""
    out = []
    for robot in world.robots:
        if not robot.mate:
            at = world.to_field(robot.x, robot.y)
            if at is not None:
                out.append(at)
    return out


def seen_mate(world: WorldModel, near: Point) -> Point | None:
    """Where (field frame, by our pose estimate) we see the mate in our uniform nearest `near`, if one is within
    SEEN_MATE of it."""
    seen = [p for r in world.robots if r.mate and (p := world.to_field(r.x, r.y)) is not None]
    closest = min(seen, key=lambda p: math.dist(p, near), default=None)
    return closest if closest is not None and math.dist(closest, near) < SEEN_MATE else None


def pass_to(
    world: WorldModel, mate: MateState, model: KickModel, allowed: Callable[[MateState, Point], bool] | None = None
) -> PassChoice | str:
    """The pass to `mate` from the ball where we see it, or why there is none (a short reason)."""
    ball = world.ball.field_position if world.ball is not None else None
    if ball is None:
        return "no ball on the field (no pose)"
    m = mate.message
    if m.fallen or m.penalised:
        return "fallen or penalised"
    if mate.age > MATE_AGE or m.confidence < MIN_CONFIDENCE:
        return "stale or lost"
    if looks_away(mate, ball):
        return "looking away"
    at = seen_mate(world, (m.x, m.y)) or (m.x, m.y)  # where we see it, else where it says it stands
    distance = math.hypot(at[0] - ball[0], at[1] - ball[1])
    if distance < MIN_PASS:
        return "too near"
    bearing = math.atan2(at[1] - ball[1], at[0] - ball[0])
    meet = min(distance, model.travel)
    target = (ball[0] + meet * math.cos(bearing), ball[1] + meet * math.sin(bearing))
    walk = distance - meet
    speed = launch_speed(model.travel)
    rolling = roll_time(speed)
    if walk > MATE_SPEED * rolling + model.miss_radius(1.0):
        return "out of reach"
    end = (ball[0] + model.travel * math.cos(bearing), ball[1] + model.travel * math.sin(bearing))
    if any(in_lane(opponent, ball, end) for opponent in opponents(world)):
        return "opponent near the line"
    if allowed is not None and not allowed(mate, target):
        return "not allowed"
    arrival = _time_to(meet, speed, rolling)
    return PassChoice(m.number, target, wrap(bearing - model.direction), walk, arrival)


def choose_pass(
    world: WorldModel,
    mates: tuple[MateState, ...],
    model: KickModel,
    allowed: Callable[[MateState, Point], bool] | None = None,
) -> PassChoice | None:
    """The best pass (the mate with the shortest walk to the ball's path), or None when no mate can take one."""
    choices = [c for c in (pass_to(world, mate, model, allowed) for mate in mates) if isinstance(c, PassChoice)]
    return min(choices, key=lambda c: c.walk) if choices else None


def _time_to(distance: float, speed: float, rolling: float) -> float:
    """s a ball rolled at `speed` takes to cover `distance` m (at most `rolling`, when it stops)."""
    low, high = 0.0, rolling
    for _ in range(30):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if rolled(speed, mid) < distance else (low, mid)
    return high


def telling(mates: tuple[MateState, ...], number: int) -> MateState | None:
    """The mate whose message says a pass is coming to player `number`, if one does (within PASS_HEARD; a penalised
    mate's word is not believed: it is off the field, and its claim may outlive its pass)."""
    for mate in mates:
        m = mate.message
        if m.pass_to == number and mate.number != number and not m.penalised and mate.age <= PASS_HEARD:
            return mate
    return None


def aim_point(world: WorldModel, choice: PassChoice, model: KickModel) -> Point | None:
    """The point (robot frame) to turn and kick towards for `choice`: AIM m from the ball along the pass's heading.
    Where a mate in our uniform is seen within SEEN_MATE of the pass's target (by our pose estimate), the heading is
    taken towards the one seen instead: the turn is then as good as the robot's eyes, not its pose estimate's
    heading (which may be off by 0.3 rad or more near the middle of the field). None without a ball on the field."""
    ball = world.ball
    if ball is None or ball.field_position is None:
        return None
    target = world.to_robot(*choice.target)
    assert target is not None  # a ball with a field position means a pose
    seen = [r for r in world.robots if r.mate and math.dist((r.x, r.y), target) < SEEN_MATE]
    if seen:
        mate = min(seen, key=lambda r: math.dist((r.x, r.y), target))
        heading = math.atan2(mate.y - ball.y, mate.x - ball.x) - model.direction
        return ball.x + AIM * math.cos(heading), ball.y + AIM * math.sin(heading)
    bx, by = ball.field_position
    return world.to_robot(bx + AIM * math.cos(choice.heading), by + AIM * math.sin(choice.heading))
