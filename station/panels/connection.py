"""Connection panel: is the station talking to the player, and to which one."""

from __future__ import annotations

from html import escape

import viser

from station.link import CONNECTED, CONNECTING, LinkState
from station.panels.html import BAD, BUSY, GOOD, QUIET, banner

#: The id of the banner's element on the page (tests and users find the state by it).
ELEMENT_ID = "station-connection"
#: Why a match station links to no player: on purpose, so the banner says it calmly (no "retrying").
NO_ROBOT = "no robot picked"


class ConnectionPanel:
    """Shows a LinkState: connected (with the player's name, team and number), connecting, or why not."""

    def __init__(self, server: viser.ViserServer, target: str, replay_only: bool = False) -> None:
        """`target` names where the station looks for the player (e.g. "127.0.0.1:54000" or a log file).
        `replay_only`: no player is linked on purpose (a station for logs), which the banner says calmly."""
        self._target = target
        self._replay_only = replay_only
        self._html = server.gui.add_html(self._render(LinkState(CONNECTING)))

    def retarget(self, target: str) -> None:
        """Name another player (the match station's robot shown in detail changed); shown with the next state."""
        self._target = target

    def show_state(self, state: LinkState) -> None:
        """Display `state`; safe from any thread (a viser handle update is atomic)."""
        self._html.content = self._render(state)

    @property
    def content(self) -> str:
        """The HTML now shown (for tests)."""
        return self._html.content

    def _render(self, state: LinkState) -> str:
        if self._replay_only:
            lines = [
                "no player linked: this station plays recorded logs (Replay, below)",
                "<i>to watch a player live, start the station with --player HOST:PORT</i>",
            ]
            return banner("\u25b6 replay only", lines, QUIET, ELEMENT_ID)
        target = f"player at <b>{escape(self._target)}</b>"
        if state.phase == CONNECTED and state.welcome is not None:
            w = state.welcome
            lines = [
                target,
                f"name <b>{escape(w.name)}</b> &middot; team <b>{w.team}</b> &middot; number <b>{w.number}</b>",
            ]
            return banner("\u25cf connected", lines, GOOD, ELEMENT_ID)
        if state.phase == CONNECTING:
            return banner("\u25cc connecting\u2026", [target], BUSY, ELEMENT_ID)
        reason = state.reason or "unknown reason"
        if reason == NO_ROBOT:
            return banner("\u25cb no robot picked", [escape(self._target)], QUIET, ELEMENT_ID)
        lines = [target, escape(reason)]
        if reason != "stopped":
            lines.append("<i>retrying by itself</i>")
        return banner("\u25cb disconnected", lines, BAD, ELEMENT_ID)
