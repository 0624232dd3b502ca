"""Kick ball (Fig. 5.2): put the ball where the kick's paw swings, play the kick, then step back and look.

After a grab, an align or a dribble the ball lies at the chest, centred between the front paws, where
no kick reaches it: a paw swings in its leg's plane, 7.6 cm to the side (and in the simulator only the
paws of a leg collide). So a kick whose action file names a `ball` spot is set up first (Basic Skills,
place_ball): back off until the camera sees the ball, then walk until it lies at the spot, within
kick_setup_tolerance forward and sideways, and stand still for SETTLE while it stays within HYSTERESIS
tolerances (a noisy estimate does not restart the wait). The kick starts from a stopped walk: started
mid-step it would begin from wherever the paws happen to be, and the body lurches by a few centimetres
as the kick's first keyframe sets the legs. A set-up longer than kick_setup_time kicks from wherever
the ball is.

The set-up is also how a hold ends (HoldAware: the hold that began at the grab; a dribble or an align
at the hold's limit hands over to the kick): while the hold runs it walks straight back (Basic Skills'
let_go), and once the ball is seen off the chin the hold is over (follow_chin), however long the rest
of the set-up takes. A kick is never played from the chin to shorten a hold: the paw swings past a
ball between the front legs, the robot steps onto it and tips over backwards (the --sim-percepts demo
did). A set-up that has not seen the ball leave the chin by the let-go's deadline (let_go_overdue)
halts with HOLD_LIMIT, and the role lets go.

Then the kick special action for kick_duration; then a short step back with the head down for at
most LOOK_TIME. A ball seen still within MISSED of the robot means the kick missed (FAILED); seen
farther, or not at all, the kick is done.
"""

from __future__ import annotations

from player.planner.actions.action import Cause, HoldAware, Step
from player.planner.basic_skills import BasicSkills
from player.planner.world_model import WorldModel

LOOK_TIME = 1.0  # s of stepping back to look after the kick
BACK_SPEED = 0.08  # m/s
LOOK_AT = 0.3  # m ahead: where the head looks meanwhile
MISSED = 0.4  # m: the ball seen nearer than this after the kick did not go anywhere
SETTLE = 0.25  # s of standing still with the ball at the spot before the kick (a stopping walk brings its paws home)
START_WAIT = 1.0  # s the motion may take to start the kick asked (it waits for the walk to stop: ~0.5 s)
HYSTERESIS = 2.0  # standing still, the ball counts as at the spot within this many tolerances (noise: no dithering)


class KickBall(HoldAware):
    """The kick named in planner.toml (kick_action); halts with SUCCESS, FAILED (missed) or HOLD_LIMIT (the set-up
    could not get the ball off the chin in time)."""

    name = "kick_ball"
    ends_hold = True

    def reset(self) -> None:
        super().reset()
        self.asked: float | None = None  # s, when the kick was first asked (None: setting up)
        self.kicked: float | None = None  # s, when the motion began the kick (it waits for the walk to stop)
        self.settling: float | None = None  # s, since when the ball has lain at the spot (None: it does not)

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
        """The walk that puts the ball at the kick's spot, or None once it lies there (or time is up): kick."""
        p = self.params
        spot = skills.kick_spot(p.kick_action)
        if spot is None or self.elapsed(world.time) >= p.kick_setup_time:
            return None  # kick from where the ball is
        self.follow_chin(world)
        if self.let_go_overdue(world):
            return Cause.HOLD_LIMIT
        if self.held is not None:
            return skills.let_go()  # first off the chin, then to the spot
        ball = world.ball if world.ball is not None and world.ball.fresh else None
        near = p.kick_setup_tolerance * (HYSTERESIS if self.settling is not None else 1.0)
        if ball is None or abs(ball.x - spot[0]) > near or abs(ball.y - spot[1]) > near:
            self.settling = None
            return skills.place_ball(ball, spot)
        if self.settling is None:
            self.settling = world.time
        if world.time - self.settling >= SETTLE:
            return None
        return skills.walk(0.0, 0.0, 0.0, skills.look_down(ball.bearing))
