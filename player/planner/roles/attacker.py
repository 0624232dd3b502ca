"""The attacker (report Fig. 5.2): search ball -> go to ball -> grab -> align to goal -> kick.

A ball lost on the way starts a new search. A hold (align, then dribble) is bounded by the holding limit
(within the league's 3 s, counted from the grab): past it the ball is kicked if the goal is nearly ahead (the
kick's set-up backs off the ball first, which ends the hold), else let go (release_ball: a step back) and
approached afresh.

Aligned, the attacker kicks (Fig. 5.2), however far the goal: a kick rolls the ball about 2 m towards it and the
attacker follows. It used to dribble a goal farther than kick_range first, but a dribble can carry the ball only
hold_carry (0.35 m) within the holding limit, and the kick's set-up after a dribble's hold limit has only
release_time left to get the ball off the chin: in a 4-a-side model match (seed 1) 15 dribbles ended at the hold
limit, 12 of their kicks' set-ups then ran out of the hold too and let go, and 24 grabs played 2 kicks (the baseline's
chasers, kicking from the grab: 31 grabs, 10 kicks). Our addition: once a kick has missed (the ball still at the
robot's feet), or a kick's set-up ran out of time without kicking (TIMEOUT), the next hold dribbles (into the goal
if it can) instead of setting up the same kick again; the let-go that ends that hold forgets the miss, and the
ball, moved on, is kicked again (remembered for good, one set-up disturbed in a scrum left the attacker dribbling
0.35 m a hold for the rest of its turn). No kick is played that the kick model (player/planner/kick_model.py) sends
out of play, from the pose estimate: over a side line, over the goal line beside the goal (a kick at the hold
limit from near a side line, up to kick_anyway off the goal, did), or back towards our own goal line; the ball is
dribbled (to within kick_range of the goal, then kicked) or let go instead.
"""

from __future__ import annotations

from player.planner.actions.action import Action, Cause
from player.planner.actions.align_to_goal import AT_CHEST
from player.planner.actions.dribble import Dribble
from player.planner.kick_model import KickModel, load_kick_model
from player.planner.params import PlannerParams
from player.planner.roles.role import ActionMaker, Role
from player.planner.world_model import WorldModel

SEARCH, GO, GRAB, ALIGN, DRIBBLE, KICK, RELEASE = (
    "search_ball",
    "go_to_ball",
    "grab_ball",
    "align_to_goal",
    "dribble",
    "kick_ball",
    "release_ball",
)


class Attacker(Role):
    """Scores goals."""

    name = "attacker"
    initial = SEARCH

    def __init__(self, make_action: ActionMaker, params: PlannerParams) -> None:
        self.model: KickModel = load_kick_model(params.kick_action or "kick_forward")
        super().__init__(make_action, params)

    def reset(self) -> None:
        super().reset()
        self.kick_missed = False  # memory: a kick left the ball where it was, or its set-up timed out (till a let-go)
        #: memory: a kick's set-up halted at the hold's limit (it walked onto the ball again): the let-go that
        #: follows must not forget it, or go, grab, align and the same set-up loop on with no kick played
        self.setup_held = False

    def entered(self, action: Action) -> None:
        if isinstance(action, Dribble) and self.kick_missed:
            action.stop_distance = 0.0  # into the goal

    def next_action(self, halted: str, cause: Cause, world: WorldModel) -> str:
        if cause is Cause.BALL_LOST:
            return SEARCH
        if cause is Cause.HOLD_LIMIT:  # grab, align, dribble (or a set-up): let go, by a kick if the goal is ahead
            self.setup_held = halted == KICK  # the set-up, with the ball back at its chin: let go, then dribble
            bearing = world.goal_bearing()
            aligned = bearing is not None and abs(bearing) <= self.params.kick_anyway
            kick = aligned and self.can_kick(world) and halted != KICK
            return KICK if kick else RELEASE  # a kick's set-up past the let-go's deadline: let go outright
        if halted == SEARCH:
            return GO if cause is Cause.SUCCESS else SEARCH
        if halted == GO:
            return GRAB if cause is Cause.SUCCESS else SEARCH
        if halted == GRAB:
            return ALIGN if cause is Cause.SUCCESS else GO
        if halted == ALIGN:
            return self.shoot_or_dribble(world) if cause is Cause.SUCCESS else GO
        if halted == DRIBBLE:
            return KICK if cause is Cause.SUCCESS and self.can_kick(world) else GO  # never a kick sent out of play
        if halted == RELEASE:
            # The hold after a miss is over: the ball has moved on, kick it again; after a set-up that held the
            # ball, dribble the next hold (as after a set-up's TIMEOUT).
            self.kick_missed, self.setup_held = self.setup_held, False
            return GO
        if cause in (Cause.FAILED, Cause.TIMEOUT):  # the kick missed (the ball is still here), or its set-up never
            self.kick_missed = True  # put the ball at the spot facing the goal: either way, dribble the next hold
            return GO  # (a set-up that does not converge would otherwise loop go, grab, align, kick, time-up)
        return GO  # after the kick: after the ball

    def shoot_or_dribble(self, world: WorldModel) -> str:
        """Aligned: kick, however far the goal, when a kick may be played (can_kick), else dribble towards it."""
        return KICK if self.can_kick(world) else DRIBBLE

    def can_kick(self, world: WorldModel) -> bool:
        """A kick is configured, none has missed, and the kick model keeps the ball at the chest in play (or sends
        it into the goal) from where the pose estimate puts us; with no pose, the goal's bearing decides alone."""
        if not self.params.kick_action or self.kick_missed:
            return False
        pose, ball = world.pose, world.to_field(AT_CHEST.x, AT_CHEST.y)
        return pose is None or ball is None or self.model.stays_in_play(ball, pose.theta)
