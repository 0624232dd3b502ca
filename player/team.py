"""Team play, the player's side (issue 15): team messages in and out, the mates' states, the team ball, our ends.

- In: the latest message of each mate (player/communication.py keeps them, and refuses and counts junk, foreign
  and oversized ones), with its age; a mate not heard for mate_stale s is left out, as is a message with a value
  that is not a finite number, each counted.
- Out: what the player tells its mates (protocol.teammessage.TeamMessage: pose, ball in the field frame, fallen,
  penalised, the role it claims and its bids), sent on news (the role it claims changed, the ball seen after it
  was lost, the pose moved send_moved, fallen or penalised changed) and as a heartbeat, never more often than
  the budget allows: the GameController's packets carry the messages our team may still send (about 1,200 a
  game); the Pacer spreads what is left over the time left, in tokens (a bucket of send_burst), and keeps
  budget_reserve of it unspent. Only in PLAYING.
- The team ball: the mates' fresh ball estimates, weighted by their age and confidence (`team_ball`).
- Ends and colours (RULES-2006.md): the red team defends the yellow goal, the blue team the sky-blue goal, and
  the teams change ends at half time (`defended_goal`).

Everything here is the player's own belief and its mates' words; no ground truth.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections import Counter
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from player.communication import Communication
from player.planner.params import PlannerParams
from protocol import field
from protocol.errors import ProtocolError
from protocol.messages import Environment, GameState, PoseEstimate
from protocol.teammessage import NO_BID, TeamMessage, pack_team_message, unpack_team_message

log = logging.getLogger("player.team")

#: The goal each uniform colour defends in the first half (2006 rule book; RULES-2006.md "Teams, time, colours").
FIRST_HALF_GOAL = {"red": field.YELLOW, "blue": field.SKYBLUE}
BALL_SEEN = 0.3  # s: our ball this young is seen now (the planner's FRESH)
FLOAT_FIELDS = tuple(f.name for f in dataclasses.fields(TeamMessage) if f.type in ("float", float))


def defended_goal(game: GameState, default: str) -> str:
    """The goal we defend now: by our colour from the GameController (red: yellow, blue: sky blue), else
    `default` (--defend), in the first half; the other one in the second."""
    return field.defended_goal(FIRST_HALF_GOAL.get(game.colour, default), game.first_half)


@dataclass(frozen=True)
class MateState:
    """A team mate as its latest message tells: the message and how long ago it came (s)."""

    message: TeamMessage
    age: float  # s since it was received

    @property
    def number(self) -> int:
        return self.message.number

    @property
    def ball_age(self) -> float | None:
        """s since the mate saw the ball, as of now (None: it has not seen it)."""
        return None if self.message.ball_age < 0 else self.message.ball_age + self.age


@dataclass(frozen=True)
class TeamBall:
    """The ball as the mates see it: field frame (m), its age (s, weighted mean), and how many mates said so."""

    x: float
    y: float
    age: float
    mates: int


def team_ball(mates: tuple[MateState, ...], params: PlannerParams) -> TeamBall | None:
    """The mates' ball estimates fused: each weighs its pose confidence x ball confidence / (1 + age / scale);
    the weightiest one and those within team_ball_agree of it are averaged (a mate that is lost does not drag
    the others' ball). None if no mate on the field has seen the ball within team_ball_age."""
    estimates = []
    for mate in mates:
        m, age = mate.message, mate.ball_age
        if age is None or age > params.team_ball_age or m.penalised:
            continue
        weight = m.confidence * m.ball_confidence / (1.0 + age / params.team_ball_age_scale)
        if weight > 0:
            estimates.append((weight, m.ball_x, m.ball_y, age))
    if not estimates:
        return None
    _, bx, by, _ = max(estimates)
    agreeing = [e for e in estimates if math.hypot(e[1] - bx, e[2] - by) <= params.team_ball_agree]
    total = sum(e[0] for e in agreeing)
    x, y, age = (sum(e[0] * e[i] for e in agreeing) / total for i in (1, 2, 3))
    return TeamBall(x, y, age, len(agreeing))


@dataclass(frozen=True)
class Claim:
    """What a planner tells its mates of its part in the auction: the role it claims, and its bids (m)."""

    role: str
    attack: float = NO_BID
    defend: float = NO_BID
    support: float = NO_BID


@runtime_checkable
class Claims(Protocol):
    """A planner that takes part in the auction: its claim after the last frame (None before one)."""

    claim: Claim | None


@dataclass(frozen=True)
class TeamNews:
    """What the player knows this frame that its mates may want: its estimates, whether it lies, its claim."""

    pose: PoseEstimate | None
    environment: Environment | None  # My Environment's (our own ball, robot frame)
    fallen: bool
    claim: Claim | None


def compose(team: int, number: int, game: GameState, news: TeamNews) -> TeamMessage:
    """The message telling `news`: a pose that is not finite is sent with confidence 0, a ball without a pose (or
    not finite) as never seen."""
    pose = news.pose
    if pose is None or not all(math.isfinite(v) for v in (pose.x, pose.y, pose.theta, pose.confidence)):
        pose = PoseEstimate(0.0, 0.0, 0.0, 0.0, 0.0, "")
    ball = None
    if news.environment is not None:
        ball = next((o for o in news.environment.objects if o.kind == "ball"), None)
    claim = news.claim or Claim("")
    message = TeamMessage(
        team,
        number,
        pose.x,
        pose.y,
        pose.theta,
        pose.confidence,
        fallen=news.fallen,
        role=claim.role,
        attack_cost=claim.attack,
        defend_cost=claim.defend,
        support_cost=claim.support,
        penalised=game.penalty != "NONE",
    )
    if ball is None or pose.confidence <= 0 or not all(math.isfinite(v) for v in (ball.distance, ball.bearing)):
        return message
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    bx, by = ball.distance * math.cos(ball.bearing), ball.distance * math.sin(ball.bearing)
    return dataclasses.replace(
        message,
        ball_x=pose.x + c * bx - s * by,
        ball_y=pose.y + s * bx + c * by,
        ball_age=max(0.0, ball.age),
        ball_confidence=ball.confidence,
    )


def finite(message: TeamMessage) -> bool:
    """Whether every number in `message` is finite (a peer's NaN must not reach the auction or the team ball)."""
    return all(math.isfinite(getattr(message, name)) for name in FLOAT_FIELDS)


class Pacer:
    """When the budget lets us send: a bucket of tokens, filled at our share of the budget left over the time
    left (less budget_reserve), at most send_burst; news takes a token, a heartbeat one while another is kept
    for news, and no two messages come within send_min_interval. Nothing is sent once the budget left is down
    to team_size (one message each may be on its way)."""

    def __init__(self, params: PlannerParams) -> None:
        self.params = params
        self.tokens = params.send_burst  # messages we may send now (a full bucket at the start)
        self.half_length = 0.0  # s, the longest secs_remaining heard: the half's length
        self._filled: float | None = None  # s, when the bucket was last filled
        self._sent: float | None = None  # s, when we last sent

    def rate(self, game: GameState, budget: int | None) -> float:
        """Messages per second we may send from now on: our share of the budget left over the game left."""
        p = self.params
        if budget is None:  # no GameController yet: the league's budget over the whole game
            budget, left = p.game_messages, p.game_length
        else:
            self.half_length = max(self.half_length, float(game.secs_remaining))
            left = max(0.0, float(game.secs_remaining)) + (self.half_length if game.first_half else 0.0)
        if budget <= p.team_size:
            return 0.0
        return (1.0 - p.budget_reserve) * (budget - p.team_size) / (p.team_size * max(left, 1.0))

    def update(self, now: float, game: GameState, budget: int | None) -> None:
        """Fill the bucket for the time since the last update; never above our share of the budget left (what
        the team saved up must not overdraw it before the GameController's next word)."""
        p = self.params
        rate = self.rate(game, budget)
        if self._filled is not None:
            self.tokens = min(p.send_burst, self.tokens + rate * max(0.0, now - self._filled))
        if budget is not None:
            self.tokens = min(self.tokens, max(0.0, budget - p.team_size) / p.team_size)
        self._filled = now

    def may_send(self, now: float, news: bool) -> bool:
        """Whether a message may go now: news needs a token, a heartbeat two (one is kept for news) and
        send_heartbeat s of silence; both need send_min_interval since the last one."""
        p = self.params
        since = math.inf if self._sent is None else now - self._sent
        if since < p.send_min_interval:
            return False
        if news:
            return self.tokens >= 1.0
        return self.tokens >= 2.0 and since >= p.send_heartbeat

    def spend(self, now: float) -> None:
        """One message went."""
        self.tokens -= 1.0
        self._sent = now


class TeamChannel:
    """The team's messages for the Core: the mates' states in (`mates`), ours out (`tell`), through Communication."""

    def __init__(self, communication: Communication, params: PlannerParams | None = None) -> None:
        self.communication = communication
        self.params = params if params is not None else PlannerParams.load()
        self.pacer = Pacer(self.params)
        self.told: TeamMessage | None = None  # our last message sent, as the mates decoded it
        self.told_at: float | None = None  # s, when
        self.sent: Counter[str] = Counter()  # messages sent, by the news that sent them
        self.refused: Counter[str] = Counter()  # mates' messages left out (stale, not_finite), ours not sent (why)
        self._counted: dict[int, float] = {}  # player number -> receive time of its message counted in `refused`
        self._ball_lost = True  # our ball was lost since our last message
        self._defending: str | None = None  # the goal we defended at the last `mates`
        self._frame_since = -math.inf  # s, since when (messages heard before are in the other frame)

    def mates(self, now: float, defending: str | None = None) -> tuple[MateState, ...]:
        """The mates heard within mate_stale s, by number, each with its latest message. A message left out, stale
        or with a number that is not finite, is counted once (refused: stale, not_finite). `defending`: the goal we
        defend now (None: not checked); after it changes (half time), a message heard before is in the other team's
        frame: left out."""
        if defending is not None and defending != self._defending:
            if self._defending is not None:
                self._frame_since = now
            self._defending = defending
        out = []
        for number, (received, message) in sorted(self.communication.team_mates().items()):
            age = now - received
            if received < self._frame_since:
                continue  # the mate's words from the other half: not counted, they are not wrong
            problem = "stale" if age > self.params.mate_stale else None if finite(message) else "not_finite"
            if problem is None:
                out.append(MateState(message, max(0.0, age)))
            elif self._counted.get(number) != received:  # at most one entry a player number: bounded
                self._counted[number] = received
                self._refuse(problem, f"player {number}'s team message left out ({problem}, {age:.1f} s old)")
        return tuple(out)

    def tell(self, now: float, game: GameState, news: TeamNews) -> str | None:
        """Send our message if there is news (or a heartbeat is due) and the budget allows; the reason it went
        (first, role, fallen, penalised, ball, moved, heartbeat), or None."""
        self.pacer.update(now, game, self.communication.message_budget)
        if game.state != "PLAYING":
            return None
        message = compose(self.communication.team, self.communication.number, game, news)
        if not (0 <= message.ball_age <= self.params.ball_lost_time):
            self._ball_lost = True
        reason = self._news(message)
        if not self.pacer.may_send(now, reason is not None):
            return None
        reason = reason or "heartbeat"
        try:
            self.communication.send_team_message(message)
        except ProtocolError as exc:  # e.g. a role name too long for 128 bytes: said once, counted always
            self._refuse("not_encodable", f"our team message cannot be sent: {exc}")
            return None
        except RuntimeError as exc:  # Communication not started (or stopped): nothing to send through
            self._refuse("not_running", f"our team message cannot be sent: {exc}")
            return None
        self.pacer.spend(now)
        # As the mates decoded it (float32): our own bid must be theirs to the last bit, or a tie splits us.
        self.told, self.told_at = unpack_team_message(pack_team_message(message)), now
        self.sent[reason] += 1
        self._ball_lost = not 0 <= message.ball_age <= self.params.ball_lost_time  # what the mates know now
        return reason

    def _news(self, message: TeamMessage) -> str | None:
        """What in `message` is news to our mates, or None."""
        told = self.told
        if told is None:
            return "first"
        if message.role != told.role:
            return "role"
        if message.fallen != told.fallen:
            return "fallen"
        if message.penalised != told.penalised:
            return "penalised"
        if self._ball_lost and 0 <= message.ball_age <= BALL_SEEN:
            return "ball"
        if math.hypot(message.x - told.x, message.y - told.y) > self.params.send_moved:
            return "moved"
        return None

    def _refuse(self, reason: str, text: str) -> None:
        self.refused[reason] += 1
        if self.refused[reason] == 1:
            log.warning("%s [%s]", text, reason)
