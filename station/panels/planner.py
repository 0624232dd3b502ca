"""Planner monitor (report Sec. 5.1): the role, the current action, why the last action halted, and the history.

Fed by the player's planner_state stream (PlannerState). The banner shows the game state and the role
in use with the action running and for how long; below it the cause of the last halt and a table of the
latest halts, newest first: when, the action that halted over the one that followed (named with its
role when that is not the current one), and the cause.
"""

from __future__ import annotations

from html import escape

import viser

from protocol.messages import PlannerState, PlannerTransition
from protocol.schema import Message
from station.panels.base import HtmlPanel
from station.panels.html import BAD, BUSY, GOOD, QUIET, banner, note, table

ELEMENT_ID = "planner-monitor"  # the banner's HTML id (for browser tests)
SHOWN = 12  # halts listed
#: Banner colour by the cause of the last halt: success green, a limit or a loss amber, failures red.
CAUSE_COLOURS = {
    "success": GOOD,
    "ball near": GOOD,
    "timeout": BUSY,
    "hold limit": BUSY,
    "ball lost": BUSY,
    "interrupted": BUSY,
    "failed": BAD,
}


class PlannerPanel(HtmlPanel):
    """Role, action, last cause and recent halts of the player's multi-layer planner."""

    message_types = (PlannerState.TYPE,)

    def __init__(self, server: viser.ViserServer) -> None:
        super().__init__(server, "no planner state yet (the player's planner is not the multi-layer one?)")

    def draw(self, latest: dict[str, Message]) -> None:
        state = latest[PlannerState.TYPE]
        assert isinstance(state, PlannerState)
        role = escape(state.role)
        if state.role != state.player_role:
            role += f" <span style='color:#666'>(plays {escape(state.player_role)})</span>"
        lines = [
            f"role <b>{role}</b>",
            f"action <b>{escape(state.action)}</b> for {state.action_time:.1f} s",
            f"last halt: <b>{escape(state.last_cause) or 'none yet'}</b>",
        ]
        colours = BAD if state.game_state == "PENALISED" else CAUSE_COLOURS.get(state.last_cause, QUIET)
        rows = [[f"{h.time:.1f}", _halt(h, state.role), escape(h.cause)] for h in reversed(state.history[-SHOWN:])]
        history = table(rows, header=["t s", "halted &rarr; then", "cause"], align_right_from=3) if rows else None
        self.show(banner(state.game_state, lines, colours, ELEMENT_ID) + (history or note("no halts yet")))


def _halt(h: PlannerTransition, role: str) -> str:
    """The halted action over its successor (narrow enough for the side panel); another role's named."""
    other = f"<span style='color:#666'>{escape(h.role)}:</span> " if h.role != role else ""
    return f"{other}{escape(h.action)}<br>&rarr; {escape(h.next_action)}"
