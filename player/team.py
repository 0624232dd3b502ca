"""Team play, the player's side (issue 15): team messages in and out, the mates' states, our ends.

- In: the latest message of each mate (player/communication.py keeps them, and refuses and counts junk, foreign
  and oversized ones), with its age; a mate not heard for mate_stale s is left out, as is a message with a value
  that is not a finite number or out of range (`faults`: a confidence outside [0, 1], a pose or ball off the
  carpet, a bid above mate_cost_limit), each counted; so are messages heard before a change of ends or before
  PLAYING starts again (after a goal). Our own last message is held exactly as the mates hold it (`own`), so that
  the auction counts us only when they do.
- Out: what the player tells its mates (protocol.teammessage.TeamMessage: pose, ball in the field frame, fallen,
  penalised, the role it claims and its bids), with any part the mates would refuse sent as unknown (`clean`),
  sent on news (the mates hold none of ours, the role it claims changed, the ball seen after it was lost, the
  pose moved send_moved, fallen or penalised changed) and as a heartbeat (at least every mate_stale / 2 s),
  never more often than the budget allows: the GameController's packets carry the messages our team may still
  send (about 1,200 a game), less the team's messages heard and sent since, and a packet never raises it within
  a half (it may be older than messages we heard: Communication.budget_left); the Pacer spreads what is left
  over the time left, in tokens (a bucket of send_burst, never more than our share of what is left), and keeps
  budget_reserve of it unspent. Only in PLAYING, and not while the GameController is silent (no packet for
  gc_timeout: no budget would reflect what went).
- The team ball and the claims: player/planner/team_view.py (the planner's side, without the radio).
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

from player.communication import Communication
from player.planner.params import PlannerParams
from player.planner.pass_play import INTENT_LIMIT
from player.planner.team_view import Claim, MateState
from protocol import field
from protocol.errors import ProtocolError
from protocol.gamecontroller import MAX_PLAYERS
from protocol.messages import Environment, GameState, PoseEstimate
from protocol.teammessage import NEVER_SEEN, NO_PASS, TeamMessage, pack_team_message, unpack_team_message

log = logging.getLogger("player.team")

#: The goal each uniform colour defends in the first half (2006 rule book; RULES-2006.md "Teams, time, colours").
FIRST_HALF_GOAL = {"red": field.YELLOW, "blue": field.SKYBLUE}
BALL_SEEN = 0.3  # s: our ball this young is seen now (the planner's FRESH)
#: A message's numbers by the part they tell (`faults` checks each part, `clean` resets it as a whole).
PARTS = {
    "pose": ("x", "y", "theta", "confidence"),
    "ball": ("ball_x", "ball_y", "ball_age", "ball_confidence"),
    "bids": ("attack_cost", "defend_cost", "support_cost"),
    "pass": ("pass_to", "pass_x", "pass_y"),  # issue 17's pass intent
}
UNSET = TeamMessage(0, 0)  # every field at its default: a part unknown
#: news the mates act on at once (the auction, a pass on its way, a robot out): always a token kept for it; a ball
#: seen again or a pose moved (about every second of a walk) is news that leaves one (a pass decided at the grab
#: waited up to 4 s for a token the walk's "moved" news had spent, and was kicked before it was told)
URGENT = frozenset({"role", "fallen", "penalised", "pass"})
KEEPALIVE = 0.5  # of mate_stale: silence after which a heartbeat takes the last token (the mates keep us)


def defended_goal(game: GameState, default: str) -> str:
    """The goal we defend now: by our colour from the GameController (red: yellow, blue: sky blue), else
    `default` (--defend), in the first half; the other one in the second."""
    return field.defended_goal(FIRST_HALF_GOAL.get(game.colour, default), game.first_half)


def news(message: TeamMessage, told: TeamMessage, ball_lost: bool, moved: float) -> str | None:
    """What in `message` is news to mates who hold `told`: the role it claims (role), fallen, penalised, the pass
    intent (pass), the ball seen now after it was lost (`ball_lost`: ball), the pose moved more than `moved` m
    (moved); None."""
    if message.role != told.role:
        return "role"
    if message.fallen != told.fallen:
        return "fallen"
    if message.penalised != told.penalised:
        return "penalised"
    if message.pass_to != told.pass_to:
        return "pass"
    if ball_lost and 0 <= message.ball_age <= BALL_SEEN:
        return "ball"
    if math.hypot(message.x - told.x, message.y - told.y) > moved:
        return "moved"
    return None


@dataclass(frozen=True)
class TeamNews:
    """What the player knows this frame that its mates may want: its estimates, whether it lies, its claim."""

    pose: PoseEstimate | None
    environment: Environment | None  # My Environment's (our own ball, robot frame)
    fallen: bool
    claim: Claim | None


def compose(team: int, number: int, game: GameState, news: TeamNews) -> TeamMessage:
    """The message telling `news`, as our estimates give it (unchecked: see `clean`). No pose: sent with confidence
    0; a ball without a pose we believe in: as never seen."""
    pose = news.pose if news.pose is not None else PoseEstimate(0.0, 0.0, 0.0, 0.0, 0.0, "")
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
        pass_to=claim.pass_to,
        pass_x=claim.pass_x,
        pass_y=claim.pass_y,
    )
    if ball is None or not pose.confidence > 0:
        return message
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    bx, by = ball.distance * math.cos(ball.bearing), ball.distance * math.sin(ball.bearing)
    return dataclasses.replace(
        message,
        ball_x=pose.x + c * bx - s * by,
        ball_y=pose.y + s * bx + c * by,
        ball_age=max(0.0, ball.age) if math.isfinite(ball.age) else ball.age,  # NaN must meet the check, not pass as 0
        ball_confidence=ball.confidence,
    )


def faults(message: TeamMessage, params: PlannerParams) -> dict[str, str]:
    """The parts of `message` (pose, ball, bids, pass) that no mate may believe, each with why: not_finite (a
    number that is not finite), out_of_range (a confidence outside [0, 1], a ball age below -1, a pose or ball more
    than mate_field_margin off the carpet, a bid above mate_cost_limit, a pass to a number beyond MAX_PLAYERS or to
    a point off the carpet). A junk part must not take the team ball, the auction or a receiver's walk over; an
    empty dict: all is believable."""
    m, p = message, params
    half_x, half_y = field.CARPET_LENGTH / 2 + p.mate_field_margin, field.CARPET_WIDTH / 2 + p.mate_field_margin
    in_range = {
        "pose": abs(m.x) <= half_x and abs(m.y) <= half_y and 0.0 <= m.confidence <= 1.0,
        "ball": abs(m.ball_x) <= half_x
        and abs(m.ball_y) <= half_y
        and m.ball_age >= NEVER_SEEN
        and 0.0 <= m.ball_confidence <= 1.0,
        "bids": max(m.attack_cost, m.defend_cost, m.support_cost) <= p.mate_cost_limit,
        "pass": 0 <= m.pass_to <= MAX_PLAYERS and abs(m.pass_x) <= half_x and abs(m.pass_y) <= half_y,
    }
    found = {}
    for part, names in PARTS.items():
        if not all(math.isfinite(getattr(m, name)) for name in names):
            found[part] = "not_finite"
        elif not in_range[part]:
            found[part] = "out_of_range"
    return found


def clean(message: TeamMessage, params: PlannerParams) -> tuple[TeamMessage, tuple[str, ...]]:
    """`message` with every part `faults` finds reset to its default (a pose: unknown, and then the ball too, which
    came through it; a ball: never seen; bids: none), so that the mates believe all of it as we do; and the parts
    reset."""
    found = faults(message, params)
    parts = tuple(part for part in PARTS if part in found or (part == "ball" and "pose" in found))
    defaults = {name: getattr(UNSET, name) for part in parts for name in PARTS[part]}
    return (dataclasses.replace(message, **defaults) if defaults else message), parts


class Pacer:
    """When the budget lets us send: a bucket of tokens, filled at our share of the budget left over the time
    left (less budget_reserve), at most send_burst; URGENT news takes a token, other news and a heartbeat one while
    another is kept for urgent news, and no two messages come within send_min_interval. A heartbeat after
    KEEPALIVE x mate_stale s of silence takes the last token: the mates must not drop us as stale. Nothing is sent
    once the budget left is down to team_size (one message each may be on its way), nor while the GameController
    is silent (`silent`)."""

    def __init__(self, params: PlannerParams) -> None:
        self.params = params
        self.tokens = params.send_burst  # messages we may send now (a full bucket at the start)
        #: s, the half's length: the longest secs_remaining heard, at least half the game (a player restarted
        #: late in a half must not take the time left for a whole half and overspend)
        self.half_length = params.game_length / 2
        self.silent = False  # the GameController has not been heard for gc_timeout: send nothing
        self._filled: float | None = None  # s, when the bucket was last filled
        self._sent: float | None = None  # s, when we last sent

    def rate(self, game: GameState, budget: int | None) -> float:
        """Messages per second we may send from now on: our share of the budget left over the time it must last (the
        half left, or with budget_refill "game" in the first half, the half left and the second half)."""
        p = self.params
        if budget is None:  # no GameController yet: the league's budget over the whole game
            budget, left = p.game_messages, p.game_length
        else:  # the half left, and with a budget for the game the second half too
            self.half_length = max(self.half_length, float(game.secs_remaining))
            whole_game = p.budget_refill == "game" and game.first_half
            left = max(0.0, float(game.secs_remaining)) + (self.half_length if whole_game else 0.0)
        if budget <= p.team_size:
            return 0.0
        return (1.0 - p.budget_reserve) * (budget - p.team_size) / (p.team_size * max(left, 1.0))

    def update(self, now: float, game: GameState, budget: int | None, silent: bool = False) -> None:
        """Fill the bucket for the time since the last update; never above our share of the budget left (what
        the team saved up must not overdraw it before the GameController's next word). `budget`: the team's
        messages left as we reckon it (Communication.budget_left); `silent`: the GameController went quiet."""
        p = self.params
        rate = self.rate(game, budget)
        if self._filled is not None:
            self.tokens = min(p.send_burst, self.tokens + rate * max(0.0, now - self._filled))
        if budget is not None:
            self.tokens = min(self.tokens, max(0.0, budget - p.team_size) / p.team_size)
        self._filled, self.silent = now, silent

    def may_send(self, now: float, reason: str | None) -> bool:
        """Whether a message with news `reason` (news(); None: a heartbeat) may go now: URGENT news needs a token,
        other news two (one is kept for urgent news), a heartbeat two and send_heartbeat s of silence, or one
        after KEEPALIVE x mate_stale s; all need send_min_interval since the last one, and a GameController that
        is not silent."""
        p = self.params
        since = math.inf if self._sent is None else now - self._sent
        if self.silent or since < p.send_min_interval:
            return False
        if reason in URGENT or since >= KEEPALIVE * p.mate_stale:
            return self.tokens >= 1.0
        if reason is not None:
            return self.tokens >= 2.0
        return self.tokens >= 2.0 and since >= p.send_heartbeat

    def spend(self, now: float) -> None:
        """One message went."""
        self.tokens -= 1.0
        self._sent = now


class TeamChannel:
    """The team's messages for the Core: the mates' states in (`mates`), ours out (`tell`), through Communication,
    and ours as the mates hold it (`own`)."""

    def __init__(self, communication: Communication, params: PlannerParams | None = None) -> None:
        self.communication = communication
        self.params = params if params is not None else PlannerParams.load()
        self.pacer = Pacer(self.params)
        self.told: TeamMessage | None = None  # our last message sent, as the mates decoded it
        self.told_at: float | None = None  # s, when
        self.sent: Counter[str] = Counter()  # messages sent, by the news that sent them
        self.refused: Counter[str] = Counter()  # mates' messages left out (stale, not_finite, out_of_range), their
        # pass intents told too long (pass_overlong), ours not sent (why)
        self.cleaned: Counter[str] = Counter()  # parts of our own messages sent as unknown (pose, ball, bids)
        self._counted: dict[int, float] = {}  # player number -> receive time of its message counted in `refused`
        #: player number -> its pass intent (pass_to, pass_x, pass_y), when we first heard it (s), and whether it was
        #: counted in `refused` (pass_overlong); one entry a player number, as `_counted`
        self._intents: dict[int, tuple[tuple[int, float, float], float, bool]] = {}
        self._ball_lost = True  # our ball was lost since our last message
        self._defending: str | None = None  # the goal we defended at the last `mates`
        self._state: str | None = None  # the game state at the last `mates`
        self._since = -math.inf  # s, since when messages hold (those before: another half, or before the kick-off)

    def mates(self, now: float, defending: str | None = None, game: GameState | None = None) -> tuple[MateState, ...]:
        """The mates heard within mate_stale s, by number, each with its latest message. A message left out, stale
        or one `faults` finds junk in, is counted once (refused: stale, not_finite, out_of_range). `defending`: the
        goal we defend now, `game`: the game as last heard (None: not checked). Messages heard before a change of
        ends (half time: they are in the other team's frame) or before PLAYING starts again (after a goal: bids and
        balls from before the kick-off) are left out, ours too (`own`): all heard before the packet that told it,
        which reached the mates as it reached us (a mate's first word after it is not lost to our frame's lag)."""
        changed_at = now - game.last_packet_age if game is not None and game.last_packet_age is not None else now
        if defending is not None and defending != self._defending:
            if self._defending is not None:
                self._since = changed_at
            self._defending = defending
        if game is not None and game.state != self._state:
            if game.state == "PLAYING" and self._state is not None:
                self._since = changed_at
            self._state = game.state
        out = []
        for number, (received, message) in sorted(self.communication.team_mates().items()):
            if received < self._since:
                continue  # the mate's words from before: not counted, they are not wrong
            age = now - received
            problem = self._problem(message, received, now)
            if problem is None:
                out.append(MateState(self._held_intent(message, received), max(0.0, age)))
            elif self._counted.get(number) != received:  # at most one entry a player number: bounded
                self._counted[number] = received
                self._refuse(problem, f"player {number}'s team message left out ({problem}, {age:.1f} s old)")
        return tuple(out)

    def _held_intent(self, message: TeamMessage, received: float) -> TeamMessage:
        """`message`, its pass intent left out (counted once in `refused` as pass_overlong) once it has been told
        for more than pass_play.py's INTENT_LIMIT since we first heard it: no pass takes that long, and a forged or
        stuck intent would keep the mate it names receiving."""
        if message.pass_to == NO_PASS:
            self._intents.pop(message.number, None)
            return message
        intent = (message.pass_to, message.pass_x, message.pass_y)
        held = self._intents.get(message.number)
        if held is None or held[0] != intent:
            self._intents[message.number] = (intent, received, False)
            return message
        _, first, counted = held
        if received - first <= INTENT_LIMIT:
            return message
        if not counted:
            self._intents[message.number] = (intent, first, True)
            self._refuse(
                "pass_overlong", f"player {message.number}'s pass intent to {message.pass_to} told too long: left out"
            )
        return dataclasses.replace(message, pass_to=NO_PASS, pass_x=0.0, pass_y=0.0)

    def own(self, now: float) -> MateState | None:
        """Our last message as the mates hold it now, with its age: None if they hold none (none sent yet, or it is
        stale, or from before the change of ends or the kick-off, as `mates` leaves theirs out)."""
        told, at = self.told, self.told_at
        if told is None or at is None or at < self._since or self._stale(at, now):
            return None
        return MateState(told, max(0.0, now - at))

    def tell(self, now: float, game: GameState, news: TeamNews) -> str | None:
        """Send our message if there is news (or a heartbeat is due) and the budget allows; the reason it went
        (first, again, role, fallen, penalised, ball, moved, heartbeat), or None. The budget is the team's as we
        reckon it (the GameController's last word less the team's messages since); while the GameController is
        silent (no packet for gc_timeout) nothing goes: no budget would reflect it."""
        age = game.last_packet_age
        silent = age is not None and age > self.communication.gc_timeout
        if silent and not self.pacer.silent:
            log.warning("no GameController packet for %.1f s: team messages stop until it is heard", age)
        self.pacer.update(now, game, self.communication.budget_left, silent)
        if game.state != "PLAYING":
            return None
        message, parts = clean(compose(self.communication.team, self.communication.number, game, news), self.params)
        for part in parts:  # said once, counted always
            self.cleaned[part] += 1
            if self.cleaned[part] == 1:
                log.warning(
                    "our team message's %s is not believable (not finite or out of range): sent as unknown", part
                )
        if not (0 <= message.ball_age <= self.params.ball_lost_time):
            self._ball_lost = True
        reason = self._news(message, now)
        if not self.pacer.may_send(now, reason):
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

    def _problem(self, message: TeamMessage, received: float, now: float) -> str | None:
        """Why a mate's message received at `received` is left out at `now` (stale, not_finite, out_of_range)."""
        if self._stale(received, now):
            return "stale"
        found = faults(message, self.params).values()
        if "not_finite" in found:
            return "not_finite"
        return "out_of_range" if found else None

    def _stale(self, received: float, now: float) -> bool:
        """Whether a message received (ours: sent) at `received` is too old to hold at `now`."""
        return now - received > self.params.mate_stale

    def _news(self, message: TeamMessage, now: float) -> str | None:
        """What in `message` is news to our mates, or None."""
        told = self.told
        if told is None:
            return "first"
        if self.own(now) is None:
            return "again"  # the mates hold none of ours (stale, or from before the kick-off or half time)
        return news(message, told, self._ball_lost, self.params.send_moved)

    def _refuse(self, reason: str, text: str) -> None:
        self.refused[reason] += 1
        if self.refused[reason] == 1:
            log.warning("%s [%s]", text, reason)
