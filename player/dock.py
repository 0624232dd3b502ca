"""The Dock object (report Sec. 2.2.3): the TCP link between the player and its stations.

A station server (protocol/station_server.py: handshake, stream subscriptions at a rate, commands
for the Core, bounded queues and the refusals of bad input) that names the player in what it tells
stations, and listens on the player's port by default.
"""

from __future__ import annotations

import logging
from typing import Any

from protocol.station_server import DEFAULT_MAX_STATIONS, Station, StationServer

__all__ = ["DEFAULT_MAX_STATIONS", "DEFAULT_PORT", "Dock", "Station"]

DEFAULT_PORT = 54000


class Dock(StationServer):
    """The player's station server: see protocol.station_server.StationServer for what it takes (`options`)."""

    def __init__(self, *, port: int = DEFAULT_PORT, **options: Any) -> None:
        super().__init__(owner="player", what="dock", port=port, log=logging.getLogger("player.dock"), **options)
