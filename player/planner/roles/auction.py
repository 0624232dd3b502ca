"""Roles by auction: Cerberus 2005's market-driven team play (Kose et al. 2003; RULES-2006.md "Team communication").

Every field player bids for each role (its costs, in metres, each weighted, planner.toml's auction_*):

- attacker: its distance to the ball plus the ball's distance to the opponent goal, plus how far it stands on the
  goal's side of the ball (auction_ahead: it must walk round the ball to play it towards the goal), plus
  auction_fallen if it lies; auction_no_ball if it knows of no ball. A player that has lost sight of the ball bids
  on its mates' ball (the team ball) for TEAM_BALL_GRACE s even where its planner leaves that ball to its own
  eyes: a ball hidden for a moment behind an opponent in a scrum does not hand the attack to a mate a metre away;
  after that it bids no ball (its planner searches and never walks to a ball that near: with the attack kept, nobody
  played the ball);
- defender, supporter: its distance to the place that role would hold now (the positioning actions' own targets,
  the very actions the roles play, from the planner's factory: one supporter's lane side, held SIDE_HOLD s after
  a change and kept up by the bid every frame whatever role we hold, serves the bid and the walk).

The cheapest attack bid attacks; of three or more bidders, of the others the one that gains most by defending
rather than supporting (lowest defend - support) defends; the rest support; the goalie (player 1) stays goalie.
Two field players (3 a side, or a mate penalised) are an attacker and a supporter, as issue 15 has it ("the
cheapest becomes attacker, the next supporter, the rest defend"): a pass (issue 17) needs a mate in a lane ahead of
the ball, and the goalie keeps the goal; but while the ball lies deep in our half (nearer our goal line than
supporter_fall_back, supporter_fall_back_margin more to come back) that supporter defends (`falls_back`): a
lane ahead of a ball there waits for a clear, where a defender between the ball and our goal clears a loose one.
The band is the player's own (the role it plays, not the one its last message told: that message may wait on the
budget for seconds, and a ball jittering at the bare line flipped the role each frame). A player its mates do not
count (back from a penalty) supports where their supporter falls back: one defender, not two.
Ties go to the lower player number. Hysteresis: a role's holder (the player whose last message claims it) keeps
it unless a challenger bids auction_margin less (the attack), auction_split_margin less (the defender of the rest:
the places' distances swing by metres as the supporter's place jumps between its lane and a scrum, and with the
attack's margin the two swapped every second or so in camera matches).

A loose ball that the supporter is clearly nearer than the attacker is the supporter's at once (`_takes`): it plays
the attacker without waiting for its message to tell the team (0.5 s or more). A take starts on a ball we see, with
no mate seen at it, no scrum there within SCRUM_HOLD s (SupportPosition's), no pass of a mate's under way to
another player, and the attacker's last message neither putting its own recent ball at its feet (issue 15: do not
charge a mate that holds the ball) nor its attack cost on our ball, less what it may have walked since that message
(max_forward x the message's age), within auction_take_margin of ours. A take then holds while our role holds the
ball, else while the ball is known (seen within ball_lost_time: a ball under the chin is not seen) and no message
of the attacker's heard since makes it none (it came to the ball meanwhile), for at most auction_take_time s
unless the auction gives us the attack meanwhile (a take the team never confirms must not leave two attackers for
good); after one, none for auction_take_time s. Its claim stays the auction's: the hysteresis still decides who
holds the attack once the messages are out.

Every player computes the assignment the same way from the same bids: the mates' as their messages say, and its
own as its last message said, held exactly as the mates hold it (PlannerInputs.told: none when it is stale, from
before the change of ends or the kick-off, penalised, or not sent yet), so all agree without a negotiator. A
player the mates do not count is left out of the assignment too and plays what the others leave (`left_over`)
until its next message goes. Its bid of now gives the role it would claim (`Claim`); when that differs from what
it told, it has news to send, and the change happens for everyone with that message. With no mate heard the
roles fall back to planner.toml's, by number; so they do with only the goalie heard (it never bids: a field player
hearing only it would attack alone, and so would each of its mates). Field mates heard that make no bid
(penalised) leave the roles to those who bid: a field player whose field mates are all penalised attacks (in a
match, player 3 defended by its number for 18 s while 2 and 4 were out, and nobody attacked).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TypeVar

import numpy as np

from player.planner.actions.positioning import DefendPosition, KeepPosition, SupportPosition
from player.planner.inputs import PlannerInputs
from player.planner.obstacles import mate_at_ball
from player.planner.params import PlannerParams
from player.planner.roles.role import ActionMaker
from player.planner.team_view import Claim, MateState, team_ball
from player.planner.world_model import OPPONENT_GOAL, WorldModel
from protocol.teammessage import NO_PASS, TeamMessage

GOALIE_NUMBER = 1
GOALIE, ATTACKER, DEFENDER, SUPPORTER = "goalie", "attacker", "defender", "supporter"
#: s after our own ball is lost that we still bid on the mates' ball: long enough for a ball hidden a moment, short
#: enough that a player whose planner leaves a ball that near to its eyes (and so searches) hands the attack on.
TEAM_BALL_GRACE = 1.5


@dataclass(frozen=True)
class Bid:
    """One player's bids (m) and the role its last message claims (for the hysteresis)."""

    number: int
    attack: float
    defend: float
    support: float
    holds: str = ""  # the role it claims to play now

    @classmethod
    def of(cls, message: TeamMessage) -> Bid | None:
        """The bid a message makes (None: it makes none: penalised, the goalie's, or without costs)."""
        costs = (message.attack_cost, message.defend_cost, message.support_cost)
        if message.penalised or message.number == GOALIE_NUMBER or min(costs) < 0:
            return None
        return cls(message.number, *costs, holds=message.role)


#: Field players bidding from which one of them defends (fewer: an attacker and a supporter).
DEFENDING_TEAM = 3


def assign(bids: Sequence[Bid], margin: float, split_margin: float | None = None) -> dict[int, str]:
    """Player number -> role for the field players bidding (the goalie is not among them): the attack's hysteresis
    `margin` (m), the defender's of the rest `split_margin` (None: `margin`)."""
    left = sorted(bids, key=lambda b: b.number)
    roles: dict[int, str] = {}
    picks: list[tuple[str, Callable[[Bid], float], float]] = [(ATTACKER, lambda b: b.attack, margin)]
    if len(bids) >= DEFENDING_TEAM:
        split = margin if split_margin is None else split_margin
        picks.append((DEFENDER, lambda b: b.defend - b.support, split))
    for role, cost, hold in picks:
        if left:
            winner = _cheapest(left, cost, role, hold)
            roles[winner.number] = role
            left = [b for b in left if b is not winner]
    roles.update((b.number, SUPPORTER) for b in left)
    return roles


def _cheapest(bids: list[Bid], cost: Callable[[Bid], float], role: str, margin: float) -> Bid:
    """The lowest bid for `role`, its holder's taken `margin` lower; a tie to the lower number (bids are sorted)."""
    return min(bids, key=lambda b: cost(b) - (margin if b.holds == role else 0.0))


def _as_sent(*costs: float) -> tuple[float, ...]:
    """`costs` as a team message carries them (float32): our bid of now against the mates' to the last bit, or
    an exact tie would go to each of two players, each taking its unrounded bid for the lower."""
    return tuple(float(c) for c in np.array(costs, dtype=np.float32))


def _ahead_of(ball: tuple[float, float], robot: tuple[float, float], to_goal: float) -> float:
    """How far (m) the robot stands on the opponent goal's side of the ball, along the line from the ball to that
    goal's centre (0: level with the ball or behind it); `to_goal` is the ball's distance to that centre."""
    if to_goal < 1e-6:
        return 0.0
    ux, uy = (OPPONENT_GOAL[0] - ball[0]) / to_goal, (OPPONENT_GOAL[1] - ball[1]) / to_goal
    return max(0.0, (robot[0] - ball[0]) * ux + (robot[1] - ball[1]) * uy)


def attack_cost(ball: tuple[float, float], robot: tuple[float, float], fallen: bool, params: PlannerParams) -> float:
    """The attack bid (m) of a robot at field point `robot` for the ball at field point `ball`."""
    p = params
    to_goal = math.hypot(OPPONENT_GOAL[0] - ball[0], OPPONENT_GOAL[1] - ball[1])
    cost = p.auction_ball_weight * math.hypot(ball[0] - robot[0], ball[1] - robot[1])
    cost += p.auction_goal_weight * to_goal
    cost += p.auction_ahead * _ahead_of(ball, robot, to_goal)
    return cost + (p.auction_fallen if fallen else 0.0)


def falls_back(ball: tuple[float, float] | None, falling_back: bool, params: PlannerParams) -> bool:
    """Whether a supporter of a team without a defender defends: the ball (field frame; None: not known) lies
    nearer our goal line than supporter_fall_back, or, for one that already does (`falling_back`), than
    supporter_fall_back_margin beyond it; with no ball known it keeps what it did."""
    if ball is None:
        return falling_back
    line = params.supporter_fall_back + (params.supporter_fall_back_margin if falling_back else 0.0)
    return ball[0] < line


def at_its_ball(mate: MateState, params: PlannerParams) -> bool:
    """Whether a mate's message puts the ball it saw within ball_lost_time s (as of now) within mate_ball_radius m
    of its own pose: it is at the ball, holding or playing it."""
    m, age = mate.message, mate.ball_age
    near = math.hypot(m.ball_x - m.x, m.ball_y - m.y) <= params.mate_ball_radius
    return age is not None and age <= params.ball_lost_time and m.confidence > 0.0 and near


Place = TypeVar("Place", bound=KeepPosition)


def _place(make_action: ActionMaker, kind: type[Place]) -> Place:
    """The positioning action of type `kind` (by its name) of `make_action`."""
    action = make_action(kind.name)
    assert isinstance(action, kind), kind.name
    return action


class Auction:
    """Our bids each frame, and the role the team's bids give us."""

    def __init__(self, params: PlannerParams, make_action: ActionMaker) -> None:
        """`make_action` is the planner's factory's (PlanFactory.action): the defender's and supporter's places are
        worked out by the very actions those roles play, so that a place's state (the supporter's lane side, held
        a while) is one for the bid and the walk."""
        self.params = params
        self._support = _place(make_action, SupportPosition)  # its scrum's memory also holds off a take
        self._places: dict[str, KeepPosition] = {
            DEFENDER: _place(make_action, DefendPosition),
            SUPPORTER: self._support,
        }
        self._take_since: float | None = None  # s: when the take of a loose ball under way began (None: none)
        self._take_ended = -math.inf  # s: when the last take ended, since the auction last gave us another role
        self._falling_back = False  # the supporter of a team without a defender defends (`falls_back`'s band)

    def bid(self, inputs: PlannerInputs, world: WorldModel, holds: str) -> Bid:
        """Our bid of now, from our own view of the moment (`world`, the team ball included)."""
        p = self.params
        pose = world.pose
        unknown = Bid(inputs.number, p.auction_no_ball, p.auction_no_ball, p.auction_no_ball, holds)
        if pose is None or not all(math.isfinite(v) for v in (pose.x, pose.y, pose.theta)):
            return unknown
        places = []
        for action in self._places.values():
            target = action.target(world)
            places.append(p.auction_no_ball if target is None else math.hypot(target[0] - pose.x, target[1] - pose.y))
        ball = world.ball.field_position if world.ball is not None else None
        last = world.last_ball
        if ball is None and last is not None and not last.shared and last.age <= p.ball_lost_time + TEAM_BALL_GRACE:
            shared = team_ball(inputs.mates, p)
            ball = (shared.x, shared.y) if shared is not None else None
        if ball is None:
            return replace(unknown, defend=_as_sent(places[0])[0], support=_as_sent(places[1])[0])
        attack = attack_cost(ball, (pose.x, pose.y), inputs.fallen, p)
        return Bid(inputs.number, *_as_sent(attack, *places), holds)

    def decide(self, inputs: PlannerInputs, world: WorldModel, holding: bool = False) -> tuple[str, Claim]:
        """The role to play in PLAYING, and our claim (the role our bid of now would give, and that bid);
        `holding`: our role has the ball at the chin (a take under way holds on, the ball unseen there)."""
        fixed = self.params.role_for(inputs.number)
        told = inputs.told.message if inputs.told is not None else None
        now = self.bid(inputs, world, told.role if told is not None else "")
        if inputs.number == GOALIE_NUMBER:
            return GOALIE, Claim(GOALIE)
        ball = world.ball.field_position if world.ball is not None else None
        self._falling_back = falls_back(ball, self._falling_back, self.params)
        # The goalie never bids, so hearing only it says nothing of our field mates (their messages may wait on the
        # budget after a kick-off, or be lost): each would attack alone. Penalised field mates do count as heard.
        heard = [m for m in inputs.mates if m.number not in (inputs.number, GOALIE_NUMBER)]
        mates = [b for b in (Bid.of(m.message) for m in heard) if b is not None]
        if not heard:  # no field mate heard (none, only the goalie, or the fixed team): roles by number
            return fixed, Claim(fixed, now.attack, now.defend, now.support)
        margin, split = self.params.auction_margin, self.params.auction_split_margin
        claim = Claim(
            self._placed(assign([now, *mates], margin, split), inputs.number), now.attack, now.defend, now.support
        )
        known = Bid.of(told) if told is not None and told.number == inputs.number else None
        if known is None:  # the mates count us out (no message of ours that they hold bids): what they leave
            self._clear_take()  # none while uncounted
            theirs = assign(mates, margin, split)
            if self._falling_back and SUPPORTER in theirs.values() and DEFENDER not in theirs.values():
                return SUPPORTER, claim  # their supporter falls back and defends: we are not a second defender
            return self._placed({**theirs, inputs.number: left_over(theirs)}, inputs.number), claim
        role = self._placed(assign([known, *mates], margin, split), inputs.number)
        return (ATTACKER if self._takes(role, now, heard, world, holding) else role), claim

    def _placed(self, roles: dict[int, str], number: int) -> str:
        """Our role of `roles` (all the field players', ours among them), the supporter of a team without a
        defender defending while the ball lies deep in our half (`falls_back`)."""
        role = roles[number]
        if role != SUPPORTER or DEFENDER in roles.values():
            return role
        return DEFENDER if self._falling_back else role

    def _takes(self, role: str, now: Bid, heard: Sequence[MateState], world: WorldModel, holding: bool) -> bool:
        """Whether we, the auction's supporter (`role`), play the attacker on a take of a loose ball this frame:
        one under way while it holds (`_take_holds`), auction_take_time s at most; a new one starts
        (`_take_starts`) auction_take_time s after the last ended at the earliest."""
        p = self.params
        if role != SUPPORTER:  # the auction gives us the attack (the take confirmed), or another place
            self._clear_take()
            return False
        since = self._take_since
        if since is not None:
            if self._take_holds(since, now, heard, world, holding):
                return True
            self._take_since = None
            self._take_ended = min(world.time, since + p.auction_take_time)
            return False
        if world.time - self._take_ended < p.auction_take_time or not self._take_starts(now, heard, world):
            return False
        self._take_since = world.time
        return True

    def _take_holds(self, since: float, now: Bid, heard: Sequence[MateState], world: WorldModel, holding: bool) -> bool:
        """Whether the take begun at `since` (s) holds: within auction_take_time s, while our role holds the ball
        (`holding`), else while the ball is known (ours, seen within ball_lost_time s: one under the chin is not
        seen) and no attacker's message heard since the take began makes it none (`_outbids`: the attacker came
        to the ball meanwhile)."""
        p = self.params
        if world.time - since > p.auction_take_time:
            return False
        if holding:
            return True
        ball = world.ball
        if ball is None or ball.shared or ball.age > p.ball_lost_time:
            return False
        attacker = _attacker(heard)
        if attacker is None or attacker.age >= world.time - since or ball.field_position is None:
            return True  # no word of the attacker since the take began
        return self._outbids(now, attacker, ball.field_position)

    def _clear_take(self) -> None:
        """No take under way, none ended: the auction gave us a role other than supporter."""
        self._take_since, self._take_ended = None, -math.inf

    def _take_starts(self, now: Bid, heard: Sequence[MateState], world: WorldModel) -> bool:
        """Whether a take of a loose ball starts now: a ball we see, no mate seen at it, no scrum there lately, no
        mate's pass under way to another player, and an attacker heard that we outbid (`_outbids`)."""
        p = self.params
        ball = world.ball
        if ball is None or not ball.fresh or ball.field_position is None:
            return False
        if mate_at_ball(ball, world.robots, p.mate_ball_radius) is not None or self._support.scrum_recent(world.time):
            return False
        if any(m.message.pass_to not in (NO_PASS, world.number) for m in heard):
            return False
        attacker = _attacker(heard)
        return attacker is not None and self._outbids(now, attacker, ball.field_position)

    def _outbids(self, now: Bid, attacker: MateState, ball: tuple[float, float]) -> bool:
        """Whether our attack bid of now is auction_take_margin below the one the `attacker`'s last message makes
        on our `ball` (field frame), from its pose there less the way it may have walked since at max_forward, and
        that message does not put it at its own ball (`at_its_ball`). No pose told: no distance to compare."""
        p = self.params
        m = attacker.message
        if m.confidence <= 0.0 or at_its_ball(attacker, p):
            return False
        theirs = attack_cost(ball, (m.x, m.y), m.fallen, p)
        theirs -= p.auction_ball_weight * p.max_forward * attacker.age  # it may have walked that much nearer since
        return now.attack + p.auction_take_margin <= theirs


def _attacker(heard: Sequence[MateState]) -> MateState | None:
    """The first mate heard whose message claims the attack (not penalised), if any."""
    return next((m for m in heard if m.message.role == ATTACKER and not m.message.penalised), None)


def left_over(roles: dict[int, str]) -> str:
    """The role a player the others do not count plays, as the last of a team of them and it (`assign`): the first
    of attacker and (with DEFENDING_TEAM players, it included) defender none of them took, else supporter (never a
    second attacker; no defender missing where the auction would give one)."""
    wanted = (ATTACKER, DEFENDER) if len(roles) + 1 >= DEFENDING_TEAM else (ATTACKER,)
    return next((r for r in wanted if r not in roles.values()), SUPPORTER)
