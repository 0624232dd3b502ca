"""The attacker with passing in games (issue 17): roles/attacker.py's attacker, which also passes and receives.

- Pass: with the ball at the chest (the grab's success) the attacker weighs a pass against keeping the ball
  (pass_decision.py: only passes it can turn to with the ball within the holding limit). Passing, it turns with
  the ball towards the pass instead of the goal (align_to_goal, the pass's aim point, passing.py's aim_point,
  standing in for the goal) and kicks as soon as it is aligned (the holding limit's rules as the attacker's); the
  planner's PassPlay tells the mate. A pass that cannot be kicked (the ball lost, let go, a kick that misses) is
  abandoned and the attacker plays on as before.
- Line up: the approach faces the goal through the ball, and a mate beside or behind is then farther round than
  the hold's turn (most grabs in matches weighed no pass for it, "turn too wide"). Going to the ball within
  LINE_UP_RANGE, sure of its pose (MIN_CONFIDENCE, as for a mate), the attacker weighs a pass as if lined up for
  it (no turn with the ball). When it beats keeping the ball, lies farther from the goal's line than the grab can
  turn (turn_reach: a nearer one is left to the grab), and the robot already stands behind the ball for it (by
  approach_distance along the pass's line: go_to_ball walks straight to its point, no way round the ball), the
  approach lines up behind the ball towards the pass's aim instead of the goal, and the grab weighs it again, now
  with a short turn. No line-up is made for a backwards pass (BACKWARDS) nor for one the kick model lands out of
  play or in our area. The line-up follows its mate while that mate can take the pass and the robot stays behind
  the ball on its line (by half the approach's distance, where go_to_ball would go round); once dropped, the
  approach goes for the goal to its end, or, dropped within FINISH_RANGE of the ball, ends on the pass's line and
  the grab weighs the pass again (lining up for a pass behind the robot, round the ball, took 10 s in a staged game
  and lost the ball; switching back and forth would be as bad). A hold's end on the approach plays on for the
  goal, never kicks along a line-up no mate was told of.
- Receive: told a pass (PassPlay.heard), an attacker that does not hold the ball (searching it or going to it)
  receives it (receive_pass: the told point, then the intercept), and takes it on from the grab.

Everything else is the attacker's. Without a PassPlay, or with passing off, it is the attacker.
"""

from __future__ import annotations

import dataclasses
import logging
import math

from player.planner.actions.action import Action, Cause
from player.planner.actions.receive_pass import ReceivePass
from player.planner.basic_skills import BasicSkills
from player.planner.params import PlannerParams
from player.planner.pass_decision import OUR_END, decide_pass, lands_badly, turn_reach
from player.planner.pass_play import PassPlay
from player.planner.passing import MIN_CONFIDENCE, PassChoice, aim_point, opponents, pass_to
from player.planner.roles.attacker import ALIGN, GO, GRAB, KICK, SEARCH, Attacker
from player.planner.roles.role import ActionMaker
from player.planner.team_view import MateState
from player.planner.world_model import OPPONENT_GOAL, WorldModel
from protocol.angles import wrap
from protocol.messages import MotionRequest

log = logging.getLogger("player.planner.passing")
RECEIVE = ReceivePass.name
LOOSE = (SEARCH, GO)  # the actions without the ball at the chest, which a pass told to us interrupts
PASSING = (GRAB, ALIGN, KICK)  # the actions of a pass under way or on offer (its aim standing in for the goal)
#: verdicts of a grab weighed without a decision
NO_KICK, KICK_MISSED, NO_BALL = "no kick configured", "a kick missed: dribbling", "no ball or no pose"
LINE_UP_RANGE = 1.2  # m: the ball nearer than this, the approach weighs lining up for a pass
LINE_UP_MARGIN = 0.2  # m beyond LINE_UP_RANGE a line-up is kept (the ball's distance jitters by a few cm)
FINISH_RANGE = 0.6  # m: a line-up dropped with the ball nearer than this finishes the approach on the pass's line
BACKWARDS = -0.3  # cos of the pass's heading (field frame) below which no line-up is made: no backwards passes
BESIDE = "not behind the ball on its line"  # a line-up's refusal: go_to_ball would go round the ball


class PassingAttacker(Attacker):
    """The attacker; `play` (the planner's PassPlay) is handed over by the planner each frame."""

    def __init__(self, make_action: ActionMaker, params: PlannerParams) -> None:
        self.play: PassPlay | None = None
        super().__init__(make_action, params)

    def reset(self) -> None:
        super().reset()
        #: The intent (the mate telling it, the point told) our last receive was for: done with, by success or not,
        #: until the intent changes (a pass that never comes, or a forged intent, must not hold us forever).
        self.done: tuple[int, float, float] | None = None
        self._offered: PassChoice | None = None  # the pass a grab succeeding this frame would make
        self._verdict: tuple[str, ...] = ()  # why (or that) a grab succeeding this frame would pass (PassDecision)
        self._lined: PassChoice | None = None  # the pass this approach lines up for
        self._dropped = False  # this approach dropped its line-up: it goes for the goal to its end (or _finish)
        self._finish: PassChoice | None = None  # the dropped line-up's pass whose line this approach finishes on
        self._world: WorldModel | None = None  # this frame's world, the goal not replaced by a pass's aim

    def entered(self, action: Action) -> None:
        super().entered(action)
        if action.name == GO:  # a fresh approach weighs lining up again
            self._lined, self._dropped, self._finish = None, False, None

    def _passing(self) -> PassPlay | None:
        return self.play if self.play is not None and self.play.enabled else None

    def step(self, world: WorldModel, skills: BasicSkills) -> MotionRequest:
        self._world = world
        play = self._passing()
        name = self.action.name if self.action is not None else ""
        choice = play.preparing if play is not None else None
        self._offered, self._verdict = None, ()
        if play is not None and choice is None and name == GRAB:
            # Weighed before the grab's frame runs: should the grab succeed now, the align that follows in the same
            # frame turns to this pass already (it would otherwise find itself aligned to the goal, and kick there).
            choice = self._offered = self._weigh(play, world)
        elif play is not None and choice is None and name == GO:
            choice = self._line_up(play, world)
        if choice is not None and (name in PASSING or name == GO):
            aim = aim_point(world, choice, self.model)
            if aim is not None:
                world = dataclasses.replace(world, target_goal=aim)
        return super().step(world, skills)

    def _line_up(self, play: PassPlay, world: WorldModel) -> PassChoice | None:
        """The pass this approach lines up for (None: it goes for the goal)."""
        ball, pose = world.ball, world.pose
        if not self.can_pass():
            return None  # no pass can be kicked: the approach goes for the goal (and ends on no dropped pass's line)
        if self._dropped or ball is None or ball.field_position is None:
            return self._finish  # (after a drop near the ball: the pass's line to the approach's end)
        if self._lined is not None:
            return self._follow(play, world)
        if pose is None or pose.confidence < MIN_CONFIDENCE or ball.distance > LINE_UP_RANGE:
            return None  # (a robot unsure where it stands, as a mate would be, lines up for nothing)
        decision = decide_pass(world, play.mates, self.model, self.params, lined_up=True)
        if decision is None or decision.best is None or not decision.passes:
            return None
        bx, by = ball.field_position
        to_goal = math.atan2(OPPONENT_GOAL[1] - by, OPPONENT_GOAL[0] - bx)  # rad: the goal's approach faces this
        if abs(wrap(decision.best.heading - to_goal)) <= turn_reach(self.params):
            return None  # the grab after the goal's approach can turn to this pass: nothing to line up
        if self._refusal(world, decision.best, self.params.approach_distance) is not None:
            return None
        self._lined = decision.best
        play.line_ups += 1
        log.info("approach lined up for a pass to %d at %.2f s (%s)", self._lined.mate, world.time, decision)
        return self._lined

    def _follow(self, play: PassPlay, world: WorldModel) -> PassChoice | None:
        """The line-up follows its mate while that mate can take the pass, else it is dropped for this approach. A
        frame of low pose confidence, or the ball's distance jittering about LINE_UP_RANGE, does not clear it (that
        flapped, and the goal's approach then went round the ball): only the ball LINE_UP_MARGIN past the range does."""
        ball, lined = world.ball, self._lined
        assert ball is not None and ball.field_position is not None and lined is not None
        if ball.distance > LINE_UP_RANGE + LINE_UP_MARGIN:
            self._lined = None  # the ball went away: a new approach, in effect
            return None
        mate = next((m for m in play.mates if m.number == lined.mate), None)
        again = pass_to(world, mate, self.model) if mate is not None else "not heard"
        if isinstance(again, str):
            why: str | None = again
        else:  # half the approach's distance behind the ball: go_to_ball's own hand-over to going round it
            why = self._refusal(world, again, 0.5 * self.params.approach_distance)
            if why is None:
                self._lined = again
                return again
        self._lined, self._dropped = None, True
        if why != BESIDE and ball.distance < FINISH_RANGE:  # a new way round the ball now would cost more
            self._finish = lined  # the approach ends on the pass's line, and the grab weighs the pass again
        log.info("line-up dropped at %.2f s: %s%s", world.time, why, " (finishing on its line)" if self._finish else "")
        return self._finish

    def _refusal(self, world: WorldModel, choice: PassChoice, behind: float) -> str | None:
        """Why the approach cannot line up for `choice` (None: it can): a backwards pass (none is lined up for), a
        landing out of play or in our area, or the robot less than `behind` m behind the ball on the pass's line
        (go_to_ball would go round the ball)."""
        ball, pose = world.ball, world.pose
        assert ball is not None and ball.field_position is not None and pose is not None
        if math.cos(choice.heading) < BACKWARDS:
            return "backwards"
        if lands_badly(ball.field_position, choice, self.model):
            return OUR_END
        facing = choice.heading - pose.theta  # rad, robot frame: the heading lined up
        if ball.x * math.cos(facing) + ball.y * math.sin(facing) < behind:
            return BESIDE
        return None

    def _weigh(self, play: PassPlay, world: WorldModel) -> PassChoice | None:
        """The pass that beats keeping the ball from here (None: none does)."""
        if not self.can_pass():  # a pass decided now would be told to the mate and then dribbled (align's success)
            self._verdict = (NO_KICK if not self.params.kick_action else KICK_MISSED,)
            return None
        decision = decide_pass(world, play.mates, self.model, self.params)
        self._verdict = decision.verdict() if decision is not None else (NO_BALL,)
        if decision is None or not decision.passes:
            if log.isEnabledFor(logging.DEBUG):  # why each mate could not take a pass, what is in the way
                why = {m.number: (pass_to(world, m, self.model), round(m.age, 2)) for m in play.mates}
                log.debug("no pass at %.2f s: %s; mates %s; pose %s; opponents %s", world.time, decision, why,
                          world.pose, opponents(world))  # fmt: skip
            return None
        return decision.best

    def _decide(self, play: PassPlay, choice: PassChoice, world: WorldModel) -> None:
        """The grab succeeded with a pass on offer: it is made (told to the PassPlay)."""
        log.info("pass to %d decided at %.2f s (%s)", choice.mate, world.time, decide_pass(world, play.mates,
                 self.model, self.params))  # fmt: skip
        play.decided(choice)

    def interrupt(self, current: str, world: WorldModel) -> str | None:
        play = self._passing()
        heard = play.heard if play is not None else None
        if heard is None or _intent(heard) != self.done:
            self.done = None  # the pass is over or another is told: the next one told is received again
        if heard is None and current == RECEIVE:
            return GO  # the pass told is no longer told (its passer penalised, or it ended): play the ball as it lies
        if heard is None or self.done is not None:
            return super().interrupt(current, world)
        if current == RECEIVE and isinstance(self.action, ReceivePass):
            self.action.told = (heard.message.pass_x, heard.message.pass_y)
            return None
        return RECEIVE if current in LOOSE else None

    def next_action(self, halted: str, cause: Cause, world: WorldModel) -> str:
        play = self._passing()
        if play is None:
            return super().next_action(halted, cause, world)
        if halted == RECEIVE:
            self.done = _intent(play.heard) if play.heard is not None else None
            if cause is Cause.SUCCESS:
                play.took()
                return GRAB
            return SEARCH if cause is Cause.BALL_LOST else GO
        if play.preparing is not None:
            return self._passing_on(play, halted, cause, world)
        # The goal's world, not one whose goal a line-up or an offer replaced by the pass's aim: a hold's end on the
        # approach would kick towards a mate never told of a pass (no play.decided).
        following = super().next_action(halted, cause, self._world if self._world is not None else world)
        if halted == GRAB and cause is Cause.SUCCESS and self._verdict:
            play.verdicts.update(self._verdict)
            log.info("grab at %.2f s, player %d: %s; grabs so far %s", world.time, world.number, self._verdict,
                     dict(play.verdicts))  # fmt: skip
            if self._offered is not None:
                self._decide(play, self._offered, self._world if self._world is not None else world)
        return following

    def can_pass(self) -> bool:
        """A kick is configured and none has missed. Unlike a kick at goal, where the kick model lands the ball does
        not decide: the mate on its line stops it (the pass's cost weighed the chance it does not), and that landing
        hangs on our pose estimate's heading, while the turn to the pass followed the mate seen (aim_point): 0.2 rad
        of heading error put a pass to a mate 1.2 m ahead past the goal line beside the goal, and it was dropped."""
        return self.params.kick_action and not self.kick_missed

    def _passing_on(self, play: PassPlay, halted: str, cause: Cause, world: WorldModel) -> str:
        """The next action of a pass under way (`world`'s goal is the pass's aim)."""
        if halted == ALIGN and cause is Cause.SUCCESS:
            if self.can_pass():
                return KICK
            following = self.shoot_or_dribble(self._world if self._world is not None else world)
        else:
            following = super().next_action(halted, cause, world)
        if halted == KICK and cause is Cause.SUCCESS:
            play.kicked()
            log.info("pass kicked at %.2f s", world.time)
        elif halted == KICK or following not in (ALIGN, KICK):
            play.abandon()
            log.info("pass abandoned at %.2f s: %s halted (%s), then %s", world.time, halted, cause.value, following)
        return following


def _intent(mate: MateState) -> tuple[int, float, float]:
    """A mate's pass intent as a key: who tells it, and the point told."""
    return mate.number, mate.message.pass_x, mate.message.pass_y
