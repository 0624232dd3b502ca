"""The 2006 Four-Legged League match rules we play by (shared/reference/RULES-2006.md), as numbers and a call table.

Where the 2006 rule book is lost, the figure comes from its nearest relative, as RULES-2006.md says; each
constant names its source in a comment. Times are seconds of game time (the world's simulated time).
"""

from __future__ import annotations

from enum import Enum

from protocol.gamecontroller import PENALTIES

# --- time -----------------------------------------------------------------------------------------------
HALF = 600.0  # s, one half (2006: two halves of 10 minutes); a match setting in simulation
READY_TIME = 45.0  # s, READY before SET at the latest (GameController3's default: 45 s)
SET_TIME = 5.0  # s, SET before the referee's whistle (our choice: the 2006 referee whistled by hand)
PENALTY_TIME = 30.0  # s, a penalised robot is out this long (2006: 30 s)

# --- what the referee judges ------------------------------------------------------------------------------
BALL_HOLDING_TIME = 3.0  # s, a field player holding the ball longer is penalised
GOALIE_HOLDING_TIME = 5.0  # s, the goalie inside its own penalty area
HOLDING_DISTANCE = 0.5  # m, moving the ball this far while holding it is ball holding too
PUSHING_TIME = 3.0  # s, pushing another robot longer (later rule books)
FALLEN_TIME = 10.0  # s, a fallen robot not up in this time is taken out (request for pick-up; issue 15)
GAME_STUCK_TIME = 30.0  # s, no robot touches the ball this long: the game is restarted (later)

# --- team communication ----------------------------------------------------------------------------------
# Issue 15 sets the budget at 1,200 messages a team per 10-minute half (the modern limit, GameController3's
# team_message.rs has 1,200 a game plus 60 an extra minute; RULES-2006.md). We follow the issue: the budget is
# per half, refilled at half time.
MESSAGES_PER_HALF = 1200  # a team's team messages in a 10-minute half
MESSAGES_PER_EXTRA_MINUTE = 60
STANDARD_HALF = HALF  # s, the half the budget is written for


def message_budget(half: float) -> int:
    """A team's team messages for one half of `half` s: 1,200 for 10 minutes, 60 more for each minute beyond,
    and pro rata (2 a second) for a shorter simulated half."""
    if half >= STANDARD_HALF:
        return MESSAGES_PER_HALF + round(MESSAGES_PER_EXTRA_MINUTE * (half - STANDARD_HALF) / 60.0)
    return round(MESSAGES_PER_HALF * half / STANDARD_HALF)


class Call(Enum):
    """The referee's 2006 penalty calls (RULES-2006.md); the value is how the rule book names it."""

    BALL_HOLDING = "ball holding"
    GOALIE_PUSHING = "goalie pushing"
    PLAYER_PUSHING = "player pushing"
    ILLEGAL_DEFENDER = "illegal defender"
    LEAVING_THE_FIELD = "leaving the field"
    REQUEST_FOR_PICKUP = "request for pick-up"
    MANUAL = "taken out by hand"  # a station's command, not a 2006 call

    @property
    def code(self) -> int:
        """The v18 penalty code this call is sent as (CALL_CODES)."""
        return CALL_CODES[self]


#: The 2005-era struct had codes of its own (1 ball holding ... 9 damage); our packets are version 18, whose
#: penalty field carries the modern codes (protocol.gamecontroller.PENALTIES), so each call maps to the nearest.
CALL_CODES: dict[Call, int] = {
    Call.BALL_HOLDING: 1,  # ILLEGAL_BALL_CONTACT: the modern name of holding
    Call.GOALIE_PUSHING: 2,  # PUSHING
    Call.PLAYER_PUSHING: 2,  # PUSHING
    Call.ILLEGAL_DEFENDER: 5,  # ILLEGAL_POSITION
    Call.LEAVING_THE_FIELD: 6,  # LEAVING_THE_FIELD
    Call.REQUEST_FOR_PICKUP: 7,  # REQUEST_FOR_PICKUP
    Call.MANUAL: 15,  # MANUAL
}
assert set(CALL_CODES) == set(Call) and all(code in PENALTIES for code in CALL_CODES.values())
