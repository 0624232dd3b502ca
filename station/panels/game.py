"""Game state panel: the game as the player knows it (GameController or defaults)."""

from __future__ import annotations

from html import escape

import viser

from protocol.messages import GameState
from protocol.schema import Message
from station.panels.base import HtmlPanel
from station.panels.html import BAD, BUSY, GOOD, QUIET, banner, table

#: Banner colours of the game states.
STATE_COLOURS = {"PLAYING": GOOD, "READY": BUSY, "SET": BUSY, "FINISHED": QUIET, "INITIAL": QUIET, "STANDBY": QUIET}


def clock_text(seconds: int) -> str:
    """A game clock's seconds as m:ss."""
    sign = "-" if seconds < 0 else ""
    return f"{sign}{abs(seconds) // 60}:{abs(seconds) % 60:02d}"


class GamePanel(HtmlPanel):
    """State, score, half and clock, set play, penalty, and the GameController link's health."""

    message_types = (GameState.TYPE,)

    def __init__(self, server: viser.ViserServer) -> None:
        super().__init__(server, "no game state yet")

    def draw(self, latest: dict[str, Message]) -> None:
        game = latest[GameState.TYPE]
        assert isinstance(game, GameState)
        colours = BAD if game.penalty != "NONE" else STATE_COLOURS.get(game.state, QUIET)
        headline = [
            f"score <b>{game.our_score} : {game.their_score}</b> &middot; "
            f"{'first' if game.first_half else 'second'} half &middot; {clock_text(game.secs_remaining)} left",
        ]
        if game.penalty != "NONE":
            headline.append(f"penalised: <b>{escape(game.penalty)}</b>, {game.secs_till_unpenalised} s to go")
        age = "never" if game.last_packet_age is None else f"{game.last_packet_age:.1f} s ago"
        rows = [
            ["set play", escape(game.set_play)],
            ["team / kicking", f"{game.team} / {game.kicking_team}"],
            ["secondary time", f"{game.secondary_time} s"],
            ["GC packets ok / bad", f"{game.packets_received} / {game.packets_rejected}"],
            ["last GC packet", age],
        ]
        self.show(banner(game.state, headline, colours) + table(rows))
