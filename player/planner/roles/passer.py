"""The passer (issue 17): the passing challenge's role, for every robot of the team.

A robot plays on its side of the middle band (player/planner/challenge_band.py). It waits at its spot facing the
ball (wait_for_pass; with the ball lost it searches it, search_ball) until the ball lies on its side and it is the
nearest of its side's robots to it (by the mates' messages); then it goes to the ball (go_to_ball), grabs it,
turns with it towards the pass (align_to_goal, the pass's aim standing in for the goal) and kicks (kick_ball).
The pass is chosen by player/planner/passing.py (a mate beyond the band that can meet the ball, facing it); with
none to be had it aims at the home spot of a robot across the band. From the turn on, the role tells the mate
(`intent`: its team message's pass_to, pass_x, pass_y) until PASS_TOLD s after the kick. A robot told that a
pass is coming to it receives it (receive_pass: walk to meet the ball, face it, stop it), then takes it on:
grab, turn, pass back across. Only a kick played (its SUCCESS, or FAILED: it missed) counts as a pass; a set-up that
ran out of time (TIMEOUT) goes to the ball afresh, one that could not get the ball off the chin (HOLD_LIMIT) lets
go first (release_ball), and neither tells the mate a pass.
"""

from __future__ import annotations

import dataclasses
import math

from player.planner.actions.action import Action, Cause
from player.planner.actions.receive_pass import ReceivePass
from player.planner.actions.wait_for_pass import WaitForPass
from player.planner.basic_skills import BasicSkills
from player.planner.challenge_band import BAND, home, side, side_of
from player.planner.kick_model import KickModel, load_kick_model
from player.planner.passing import PASS_TOLD, PassChoice, aim_point, choose_pass, telling
from player.planner.roles.role import ActionMaker, Role
from player.planner.team_view import MateState
from player.planner.world_model import WorldModel
from protocol.messages import MotionRequest
from protocol.teammessage import NO_PASS

WAIT, SEARCH, RECEIVE, GO, GRAB, ALIGN, KICK, RELEASE = (
    "wait_for_pass", "search_ball", "receive_pass", "go_to_ball", "grab_ball", "align_to_goal", "kick_ball",
    "release_ball",
)  # fmt: skip
KICKED = (Cause.SUCCESS, Cause.FAILED)  # a kick's halts after which a kick was played (FAILED: it missed)
BEYOND = 0.15  # m past the band's edge a pass must arrive
TAKE_NEAR = 0.6  # m: a ball we see this near, on our side, is ours whatever the mates' poses say


class Passer(Role):
    """Passes across the band and receives passes; `mates` are set by the planner each frame."""

    name = "passer"
    initial = WAIT

    def __init__(self, make_action: ActionMaker, params) -> None:  # noqa: ANN001  (PlannerParams, as Role)
        self.model: KickModel = load_kick_model(params.kick_action or "kick_forward")
        self.mates: tuple[MateState, ...] = ()
        self.number = 0  # our player number, from the world model each frame
        super().__init__(make_action, params)

    def reset(self) -> None:
        super().reset()
        self.choice: PassChoice | None = None  # the pass under way (frozen from the turn on)
        self.kicked_at: float | None = None  # s, when the pass's kick halted
        self.passes = 0  # kicks made as passes (for the curious)

    # --- what the team is told ----------------------------------------------------------------------------

    def intent(self, now: float) -> tuple[int, float, float]:
        """(pass_to, pass_x, pass_y) for our team message: the pass under way, else NO_PASS."""
        choice = self.choice
        told = self.action is not None and self.action.name in (ALIGN, KICK)
        recent = self.kicked_at is not None and now - self.kicked_at <= PASS_TOLD
        if choice is None or not (told or recent):
            return NO_PASS, 0.0, 0.0
        return choice.mate, choice.target[0], choice.target[1]

    def told_me(self, world: WorldModel) -> MateState | None:
        """The mate whose message says a pass is coming to us, if one does."""
        return telling(self.mates, world.number)

    # --- whose ball --------------------------------------------------------------------------------------

    def mine(self, world: WorldModel) -> bool:
        """The ball lies on our side (or in the band on our side of the middle) and no mate of our side is nearer, or
        we see it within TAKE_NEAR."""
        ball = world.ball.field_position if world.ball is not None else None
        if ball is None or world.pose is None:
            return False
        ours = side(world.number)
        if side_of(ball[0]) not in (ours, 0.0) or (side_of(ball[0]) == 0.0 and ball[0] * ours < 0):
            return False
        assert world.ball is not None
        if world.ball.fresh and world.ball.distance < TAKE_NEAR:
            return True  # at our feet, by our own eyes: the mates' poses must not leave it lying between us
        me = math.dist((world.pose.x, world.pose.y), ball)
        for mate in self.mates:
            m = mate.message
            if side(m.number) == ours and not (m.fallen or m.penalised) and math.dist((m.x, m.y), ball) < me:
                return False
        return True

    def allowed(self, mate: MateState, target: tuple[float, float]) -> bool:
        """A pass goes across the band: to a robot of the other side, arriving beyond the band."""
        theirs = -side(self.number)
        return side(mate.number) == theirs and target[0] * theirs > BAND + BEYOND

    # --- the role ----------------------------------------------------------------------------------------

    def step(self, world: WorldModel, skills: BasicSkills) -> MotionRequest:
        """As Role.step, with the pass's aim standing in for the goal we attack."""
        self.number = world.number
        if self.action is None or self.action.name in (WAIT, SEARCH, RECEIVE, GO, GRAB):
            self.choice = self.plan(world)
        aim = self.aim(world)
        return super().step(dataclasses.replace(world, target_goal=aim) if aim is not None else world, skills)

    def plan(self, world: WorldModel) -> PassChoice | None:
        """The pass to make from where the ball is now: the pass choice's, else at the home of a robot across."""
        choice = choose_pass(world, self.mates, self.model, self.allowed)
        ball = world.ball.field_position if world.ball is not None else None
        if choice is not None or ball is None:
            return choice
        across = 2 if side(world.number) < 0 else 1
        target = home(across)
        heading = math.atan2(target[1] - ball[1], target[0] - ball[0]) - self.model.direction
        return PassChoice(across, target, heading, math.dist(ball, target), 0.0)

    def aim(self, world: WorldModel) -> tuple[float, float] | None:
        """The point (robot frame) to turn and kick towards (passing.py's aim_point for the pass under way)."""
        return aim_point(world, self.choice, self.model) if self.choice is not None else None

    def entered(self, action: Action) -> None:
        if isinstance(action, WaitForPass):
            action.mine = self.mine

    def interrupt(self, current: str, world: WorldModel) -> str | None:
        told = self.told_me(world)
        if current in (WAIT, SEARCH):
            if told is not None:
                return RECEIVE
            return None  # wait_for_pass halts by itself when the ball is ours
        if current == RECEIVE and told is not None and isinstance(self.action, ReceivePass):
            self.action.told = (told.message.pass_x, told.message.pass_y)
        if current in (GO, GRAB) and not self.mine(world):
            return WAIT
        return None

    def next_action(self, halted: str, cause: Cause, world: WorldModel) -> str:
        if halted == KICK and cause in KICKED:
            self.kicked_at = world.time
            self.passes += 1
            return WAIT
        if halted == KICK and cause is Cause.HOLD_LIMIT:
            return RELEASE  # the set-up could not get the ball off the chin: let go, as the attacker does
        if halted in (KICK, RELEASE):
            return GO if self.mine(world) else WAIT  # no kick played (the set-up's TIMEOUT), or let go: afresh
        if cause is Cause.BALL_LOST:
            return SEARCH
        if halted == SEARCH or (cause in (Cause.TIMEOUT, Cause.INTERRUPTED) and halted in (WAIT, RECEIVE, GO)):
            return GO if self.mine(world) else WAIT
        if halted in (WAIT, RECEIVE):
            return GO
        if halted == GO:
            return GRAB if cause is Cause.SUCCESS else WAIT
        if halted == GRAB:
            return ALIGN if cause is Cause.SUCCESS else GO
        if halted == ALIGN:
            bearing = world.goal_bearing()
            aligned = bearing is not None and abs(bearing) <= self.params.kick_anyway
            if cause is Cause.SUCCESS or (cause is Cause.HOLD_LIMIT and aligned):
                return KICK
            return RELEASE if cause is Cause.HOLD_LIMIT else GO  # at the hold's limit with the ball at the chin: let go
        return WAIT
