"""Player status panel: the health of the player's loop (PlayerStatus, about once a second)."""

from __future__ import annotations

import viser

from protocol.messages import PlayerStatus
from protocol.schema import Message
from station.panels.base import HtmlPanel
from station.panels.html import table


class StatusPanel(HtmlPanel):
    """Frame, camera rate, real-time factor, Core time, crashes, dropped monitor messages, stations, refusals."""

    message_types = (PlayerStatus.TYPE,)

    def __init__(self, server: viser.ViserServer, waiting: str = "no player status yet") -> None:
        """`waiting`: shown until the first status, saying what the panel waits for."""
        super().__init__(server, waiting)

    def draw(self, latest: dict[str, Message]) -> None:
        status = latest[PlayerStatus.TYPE]
        assert isinstance(status, PlayerStatus)
        rows = [
            ["frame", f"{status.frame}"],
            ["simulated time", f"{status.time:.1f} s"],
            ["camera", f"{status.camera_fps:.1f} fps"],
            ["real-time factor", f"{status.real_time_factor:.2f}"],
            ["Core time (median)", f"{status.core_ms:.1f} ms"],
            ["crashes", f"{status.crashes}"],
            ["dropped monitor msgs", f"{status.dropped}"],
            ["stations", f"{status.stations}"],
            ["commands refused (busy)", f"{status.refused}"],
        ]
        self.show(table(rows))
