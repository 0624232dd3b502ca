"""StationApp: a viser server showing one player, live through a PlayerLink, or a recorded log (replay)."""

from __future__ import annotations

import logging
import threading
from collections.abc import Mapping
from pathlib import Path

import viser

from station.link import DISCONNECTED, LinkState, PlayerLink
from station.recording import DEFAULT_DIRECTORY
from station.ui import DEFAULT_STREAMS, StationUI

log = logging.getLogger(__name__)

LOOPBACK = "127.0.0.1"
RENDER_HZ = 10.0  # panels other than the camera; the 3D scene is drawn about 10 times a second anyway


class ServedPage:
    """A page served by viser on `_host` (set by the subclass with `server`): where to find it."""

    server: viser.ViserServer
    _host: str

    @property
    def port(self) -> int:
        """The web port actually used (viser moves to the next port if the asked one is busy)."""
        return self.server.get_port()

    @property
    def url(self) -> str:
        """Where to point a browser."""
        host = LOOPBACK if self._host in ("0.0.0.0", "") else self._host
        return f"http://{host}:{self.port}"


class StationApp(ServedPage):
    """Web station for the player at `player_host:player_port`, served on `host:port` (127.0.0.1 by default).

    The page has no authentication (viser has none): serve on another address
    only on a network you trust. `port=0` picks a free port; read `url`.
    """

    def __init__(
        self,
        player_host: str | None,
        player_port: int = 0,
        token: str | None = None,
        host: str = LOOPBACK,
        port: int = 8080,
        streams: Mapping[str, float] | None = None,
        replay: str | Path | None = None,
        log_directory: str | Path = DEFAULT_DIRECTORY,
    ) -> None:
        """`player_host` None: no player, replay only (the controls that command a player are disabled).
        `replay`: a log to open at once (LogError if it cannot be read); `log_directory`: where recordings go."""
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.link: PlayerLink | None = None
        if player_host is not None:
            self.link = PlayerLink(player_host, player_port, streams=dict(streams or DEFAULT_STREAMS), token=token)
        target = f"{player_host}:{player_port}" if player_host is not None else "no player (replay)"
        self.ui = StationUI(self.server, target, command=self.link.command if self.link is not None else None)
        if self.link is not None:
            for message_type in self.ui.message_types:
                self.link.add_handler(message_type, self.ui.handle_live)  # held back while a log is replayed
            self.link.on_state(self.ui.show_state)
        else:
            self.ui.show_state(LinkState(DISCONNECTED, "stopped"))
        self.ui.tools.attach(self.link, log_directory)
        self.ui.vision.connect(self.link.subscribe if self.link is not None else None)  # monitors ask for streams
        if replay is not None:
            try:
                self.ui.tools.open(replay)
            except BaseException:
                self.ui.tools.stop()
                self.server.stop()
                raise
        self._host = host
        self._stop = threading.Event()
        self._renderer = threading.Thread(target=self._render_loop, name="station-render", daemon=True)

    def start(self) -> StationApp:
        """Start the link and the render loop (the web server already runs)."""
        if self.link is not None:
            self.link.start()
        self._renderer.start()
        return self

    def stop(self) -> None:
        """Stop the link, the render loop and the web server; safe to call twice."""
        self._stop.set()
        if self.link is not None:
            self.link.stop()
        if self._renderer.is_alive():
            self._renderer.join(2.0)
        self.ui.tools.stop()
        self.server.stop()

    def __enter__(self) -> StationApp:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _render_loop(self) -> None:
        while not self._stop.wait(1.0 / RENDER_HZ):
            self.ui.render()
