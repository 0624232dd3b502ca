"""The team messages of a match, broken down (issue 15: a team must never go over its budget).

The GameController counts every team message it hears against the team's budget for the half, in every game
state. The summary says who spent it: by team and half, by the GameController's state when the message was
counted (INITIAL, READY, SET, PLAYING, FINISHED), by sender, and by the reason the sender had, read off the wire
as the player's TeamChannel decides it (player/team.py `news`): the sender's first message of the half, a role
change, a pass intent begun or ended, fallen or penalised changed, the ball seen again, the pose moved, else a
heartbeat. The reason is inferred from the message and the sender's previous one; a message that does not decode
as ours counts as `undecoded`.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from player.planner.params import PlannerParams
from player.team import news
from protocol.gamecontroller import MAX_PLAYERS
from protocol.teammessage import TeamMessage

HALVES = ("first", "second")


def reason(message: TeamMessage, before: TeamMessage | None, params: PlannerParams) -> str:
    """Why the sender sent `message`, `before` being its previous one this half (None: none), as player/team.py
    decides it with `params` (send_moved, ball_lost_time): first, role, fallen, penalised, pass, ball, moved or
    heartbeat (no news: the mates' "again" after a kick-off counts here too)."""
    if before is None:
        return "first"
    lost = not 0.0 <= before.ball_age <= params.ball_lost_time
    return news(message, before, lost, params.send_moved) or "heartbeat"


@dataclass
class HalfTally:
    """One team's messages in one half."""

    total: int = 0
    by_state: Counter[str] = field(default_factory=Counter)
    by_sender: Counter[str] = field(default_factory=Counter)  # player number (str), or "undecoded"
    by_reason: Counter[str] = field(default_factory=Counter)

    def summary(self) -> dict[str, object]:
        """As the match summary holds it (plain dicts, sorted keys)."""
        return {
            "total": self.total,
            "by_state": dict(sorted(self.by_state.items())),
            "by_sender": dict(sorted(self.by_sender.items())),
            "by_reason": dict(sorted(self.by_reason.items())),
        }


class MessageTally:
    """Team messages by team, half, game state, sender and reason (module docstring). Bounded: one previous
    message a team and player number, a counter entry a state, sender or reason."""

    def __init__(self, colours: tuple[str, ...], params: PlannerParams | None = None) -> None:
        self.params = params if params is not None else PlannerParams.load()  # our players' send_moved, ...
        self._halves = {(colour, half): HalfTally() for colour in colours for half in HALVES}
        self._last: dict[tuple[str, str, int], TeamMessage] = {}  # (colour, half, number) -> its last message

    def count(self, colour: str, first_half: bool, state: str, message: TeamMessage | None) -> None:
        """One message of `colour` counted while the GameController was in `state` (of the first half or not)."""
        half = HALVES[0] if first_half else HALVES[1]
        tally = self._halves[(colour, half)]
        tally.total += 1
        tally.by_state[state] += 1
        if message is None or not 1 <= message.number <= MAX_PLAYERS:  # keyed by number: a bad one must not grow
            tally.by_sender["undecoded"] += 1
            tally.by_reason["undecoded"] += 1
            return
        key = (colour, half, message.number)
        tally.by_sender[str(message.number)] += 1
        tally.by_reason[reason(message, self._last.get(key), self.params)] += 1
        self._last[key] = message

    def summary(self) -> dict[str, dict[str, dict[str, object]]]:
        """colour -> half -> its HalfTally's summary."""
        out: dict[str, dict[str, dict[str, object]]] = {}
        for (colour, half), tally in self._halves.items():
            out.setdefault(colour, {})[half] = tally.summary()
        return out
