"""Kick ball (Fig. 5.2): put the ball where the kick's paw swings, play the kick, then step back and look.

After a grab, an align or a dribble the ball lies at the chest, centred between the front paws, where no kick
reaches it: a paw swings in its leg's plane, 7.6 cm to the side (and in the simulator only the paws of a leg
collide). So a kick whose action file names a `ball` spot is set up first (Basic Skills, place_ball): back off until
the camera sees the ball ahead of the paws, then walk sideways and in until it lies at the spot, within
kick_setup_tolerance forward and sideways, turning meanwhile to hold the aim (the target goal's bearing, which a
pass's aim point stands in for: the walk turns by itself as it steps sideways and back, and a pass's set-up drifted
0.13 rad off the heading its align reached) until it lies within kick_setup_aim, and stand still for SETTLE while
both stay within HYSTERESIS tolerances (a noisy estimate does not restart the wait). The kick starts from a stopped
walk: started mid-step it would begin from wherever the paws happen to be, and the body lurches by a few centimetres
as the kick's first keyframe sets the legs. A large turn gets more time: from the ball's release (the turn cannot
begin before), the aim's turn at kick_setup_turn is added to kick_setup_time, up to as much again (turn_time; a
start 0.75 rad off the goal, released after 1.1 s, was still 0.36 rad off at 3 s and kicked nothing). When that time
runs out, a ball within HYSTERESIS tolerances of the spot, with the aim within HYSTERESIS times kick_setup_aim, is
kicked (the kick was tuned with the ball up to 12 mm off it); any other is not (a kick from wherever the ball lay
sent a pass 27 deg off): the set-up halts with TIMEOUT, no kick played, and the role goes to the ball afresh (the
attacker then dribbles in, the passer tells no pass; HOLD_LIMIT if the ball is still held: the role lets go first).

A kick the role makes `aimed` False (the goalie's and defender's clears, the baseline's chaser) holds no aim: it
neither turns nor waits for one, and kicks as soon as the ball lies at the spot (a clear in front of our goal must
not wait up to kick_setup_time to turn to the opponent goal).

The set-up is also how a hold ends (HoldAware: the hold that began at the grab; a dribble or an align
at the hold's limit hands over to the kick): while the hold runs it walks straight back (Basic Skills'
let_go; once the ball is seen ahead of the paws, sideways too), and once the ball is seen off the chin the
hold is over (follow_chin), however long the rest of the set-up takes (a later sighting near the chin does
not begin a hold again: the estimate's margin reaches over the way to the spot, and each new let-go backed
the robot off anew until the set-up ran out of time). But a ball seen back at the chin and on there (`back`) is
the referee's hold all the same: past holding_limit, or at the time's end, the set-up halts with HOLD_LIMIT and
the role lets go (a set-up that timed out with the ball there was followed by a grab whose hold began afresh,
and called). A kick is never played from the chin to shorten a
hold: the paw swings past a ball between the front legs, the robot steps onto it and tips over backwards
(the --sim-percepts demo did). A set-up that has not seen the ball leave the chin by the let-go's deadline
(let_go_overdue) halts with HOLD_LIMIT, and the role lets go.

Then the kick special action for kick_duration; then a short step back with the head down for at
most LOOK_TIME. A ball seen still within MISSED of the robot means the kick missed (FAILED); seen
farther, or not at all, the kick is done.
"""

from __future__ import annotations

from player.planner.actions.action import Cause, Hold, HoldAware, Step, watch_chin
from player.planner.basic_skills import PAW_CLEARANCE, BasicSkills
from player.planner.params import PlannerParams
from player.planner.world_model import Ball, WorldModel

LOOK_TIME = 1.0  # s of stepping back to look after the kick
BACK_SPEED = 0.08  # m/s
LOOK_AT = 0.3  # m ahead: where the head looks meanwhile
MISSED = 0.4  # m: the ball seen nearer than this after the kick did not go anywhere
SETTLE = 0.25  # s of standing still with the ball at the spot before the kick (a stopping walk brings its paws home)
START_WAIT = 1.0  # s the motion may take to start the kick asked (it waits for the walk to stop: ~0.5 s)
HYSTERESIS = 2.0  # standing still, the ball counts as at the spot within this many tolerances (noise: no dithering)


class KickBall(HoldAware):
    """The kick named in planner.toml (kick_action); halts with SUCCESS, FAILED (missed), TIMEOUT (the set-up ran out
    of time with the ball off the spot or the aim off: no kick played) or HOLD_LIMIT (the set-up could not get the
    ball off the chin in time, or the ball came back to the chin and stayed: `back`). `aimed` (set by the role when
    it makes the action; True after a reset): hold the aim, the target goal's bearing, during the set-up; False: kick
    as soon as the ball lies at the spot."""

    name = "kick_ball"
    ends_hold = True

    def reset(self) -> None:
        super().reset()
        self.aimed = True  # the role's to say (Role.entered): False for a kick that need not face the goal
        self.asked: float | None = None  # s, when the kick was first asked (None: setting up)
        self.kicked: float | None = None  # s, when the motion began the kick (it waits for the walk to stop)
        self.settling: float | None = None  # s, since when the ball has lain at the spot (None: it does not)
        #: The ball has been seen off the chin in this set-up: the hold is over, and a sighting near the chin later
        #: (the estimate's margin reaches over the path to the spot) does not begin it again and back off anew
        self.released = False
        #: The ball seen back at the chin after the release (within the referee's own radius, no margin: the margin
        #: reaches over the way to the spot), and on there (the set-up walked in onto it): a hold of
        #: the referee's all the same, and kept past holding_limit the set-up halts with HOLD_LIMIT, letting go. In a
        #: match a set-up stood 1 s with the ball at the chin, timed out, and the grab, align and dribble that followed
        #: began a hold of their own: called for holding 3 s after the ball first came back.
        self.back: Hold | None = None
        self.more_time: float | None = None  # s the set-up gets beyond kick_setup_time for its turn (None: not yet)

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        p = self.params
        if not p.kick_action:
            return Cause.SUCCESS
        if self.asked is None:
            setup = self.set_up(world, skills)
            if setup is not None:
                return setup
            self.asked = world.time
        if self.kicked is None:
            if world.motion_action != p.kick_action and world.time - self.asked < START_WAIT:
                return skills.kick(p.kick_action)  # not started yet: kick_duration counts from its start
            self.kicked = world.time if world.motion_action == p.kick_action else self.asked  # else never started
        elapsed = world.time - self.kicked
        if elapsed < p.kick_duration or world.motion_action == p.kick_action:  # asked on while it plays
            return skills.kick(p.kick_action)
        ball = world.ball
        if ball is not None and ball.seen_now:
            return Cause.FAILED if ball.distance < MISSED else Cause.SUCCESS
        if elapsed >= p.kick_duration + LOOK_TIME:
            return Cause.SUCCESS
        return skills.walk(-BACK_SPEED, 0.0, 0.0, skills.look(LOOK_AT, 0.0))

    def set_up(self, world: WorldModel, skills: BasicSkills) -> Step | None:
        """The walk that puts the ball at the kick's spot facing the aim, or None once it lies there (or time is up
        with it near the spot): kick. Time up with it elsewhere, or unseen: TIMEOUT (HOLD_LIMIT if still held)."""
        p = self.params
        spot = skills.kick_spot(p.kick_action)
        if spot is None or p.kick_setup_time == 0:
            return None  # kick from where the ball is
        if not self.released:
            self.follow_chin(world)
        else:
            self.back = watch_chin(world, self.back, margin=0.0)  # well in: the margin reaches over the way to the spot
        ball = world.ball if world.ball is not None and world.ball.fresh else None
        self.released = self.released or (self.held is None and ball is not None)
        if self.let_go_overdue(world) or (self.back is not None and world.time - self.back.since > p.holding_limit):
            return Cause.HOLD_LIMIT
        aim = world.goal_bearing() if self.aimed else None  # what the align turned to (None: the heading stays)
        if self.more_time is None and self.released and ball is not None:
            self.more_time = turn_time(aim, p)  # the turn begins now: the ball is off the chin, in view
        if self.elapsed(world.time) >= p.kick_setup_time + (self.more_time or 0.0):
            return self.time_up(ball, spot, aim)
        if self.held is not None and (ball is None or ball.x < spot[0] - PAW_CLEARANCE):
            return skills.let_go()  # first off the chin, then to the spot
        widen = HYSTERESIS if self.settling is not None else 1.0
        aimed = aim_within(aim, p.kick_setup_aim * widen)
        if (
            ball is None
            or self.held is not None
            or not (near_spot(ball, spot, p.kick_setup_tolerance * widen) and aimed)
        ):
            self.settling = None
            turning = ball is not None and self.held is None  # no turn with the ball at the chin: it sweeps it along
            return skills.place_ball(ball, spot, aim if turning else None, back_off=self.held is not None)
        if self.settling is None:
            self.settling = world.time
        if world.time - self.settling >= SETTLE:
            return None
        return skills.walk(0.0, 0.0, 0.0, skills.look_down(ball.bearing))

    def time_up(self, ball: Ball | None, spot: tuple[float, float], aim: float | None) -> Cause | None:
        """The set-up's time is up: kick (None) a ball within HYSTERESIS tolerances of the spot (the kick was tuned
        with the ball up to 12 mm off it) with the aim (rad, None: none held) within HYSTERESIS kick_setup_aims, else
        give up rather than kick blind: a ball still held, or back at the chin, with HOLD_LIMIT (the role lets go),
        any other with TIMEOUT
        (the role goes to the ball afresh). A kick from wherever the ball lay sent a pass 27 deg off, with the ball
        15 cm right of the body's axis."""
        if self.held is not None:
            return Cause.HOLD_LIMIT
        p = self.params
        at_spot = ball is not None and near_spot(ball, spot, p.kick_setup_tolerance * HYSTERESIS)
        if at_spot and aim_within(aim, p.kick_setup_aim * HYSTERESIS):
            return None  # a spot near the chin (the head kick's) may lie within the chin's radius: kicked all the same
        return Cause.HOLD_LIMIT if self.back is not None else Cause.TIMEOUT


def turn_time(aim: float | None, params: PlannerParams) -> float:
    """s of set-up time a turn to `aim` (rad, robot frame, None: none held) gets beyond kick_setup_time: its own
    time at kick_setup_turn, at most kick_setup_time again. Counted from the ball's release, when the turn may begin,
    so the hold (the referee's 3 s) gains nothing: let_go_overdue still bounds it."""
    if aim is None:
        return 0.0
    return min(abs(aim) / params.kick_setup_turn, params.kick_setup_time)


def near_spot(ball: Ball, spot: tuple[float, float], near: float) -> bool:
    """Whether `ball` lies within `near` m of `spot` (robot frame), forward and sideways."""
    return abs(ball.x - spot[0]) <= near and abs(ball.y - spot[1]) <= near


def aim_within(aim: float | None, limit: float) -> bool:
    """Whether the aim (rad, robot frame; None: none held) lies within `limit` rad of straight ahead."""
    return aim is None or abs(aim) <= limit
