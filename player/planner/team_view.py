"""The planner's view of its team (issue 15): the mates' states, the team ball, and the claim a planner tells.

What the planner reads of its mates' words and what it would tell them, without the radio: player/team.py
(the TeamChannel) fills these from the Communication object, and the planner never touches a socket.
Everything here is the mates' own beliefs; no ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from player.planner.params import PlannerParams
from protocol.teammessage import NO_BID, NO_PASS, TeamMessage


@dataclass(frozen=True)
class MateState:
    """A team mate as its latest message tells (or our own message as the mates hold it): the message and how
    long ago it came (s)."""

    message: TeamMessage
    age: float  # s since it was received (ours: since it was sent)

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
    """What a planner tells its mates of its part in the auction: the role it claims, and its bids (m); and a pass
    under way (issue 17): to whom, and where it should arrive (m, field frame)."""

    role: str
    attack: float = NO_BID
    defend: float = NO_BID
    support: float = NO_BID
    pass_to: int = NO_PASS
    pass_x: float = 0.0
    pass_y: float = 0.0


@runtime_checkable
class Claims(Protocol):
    """A planner that takes part in the auction: its claim after the last frame (None before one)."""

    claim: Claim | None
