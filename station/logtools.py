"""LogTools: the station's replay, recording, crash list, console and offline re-processing, on one page.

StationUI builds one and asks it for its panels where they go (the replay and
record controls on the left, crashes, console and offline in tabs on the right).
It knows the page only by the callbacks it is given: the replay feeds `show`
(StationUI.handle, the live link's sink; while a log is open the live feed is held
back, StationUI.handle_live), `forget` clears the monitors, and `panel_classes`
names the page's panel classes by message type (for the offline second set).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import viser

from protocol.schema import Message
from station.address import parse_address
from station.crashlog import CrashList, crash_log_beside
from station.link import PlayerLink
from station.panels.base import Panel
from station.panels.console import ConsolePanel
from station.panels.crashes import CrashesPanel
from station.panels.head import CommandFn
from station.panels.offline import OfflinePanel, PanelFactory
from station.panels.replay import ReplayPanel, list_logs
from station.recording import DEFAULT_DIRECTORY, StationRecorder
from station.replay import Replay


class LogTools:
    """The replay engine, the station's recorder and the crash list, and the panels that drive them."""

    def __init__(
        self,
        show: Callable[[Message], None],
        forget: Callable[[], None],
        panel_classes: Callable[[], dict[str, list[PanelFactory]]],
        target: str,
        command: CommandFn | None,
    ) -> None:
        """`show(message)` puts a replayed message on the page's monitors, `forget()` clears them, and
        `panel_classes()` gives the page's panel classes by the message type they draw (the offline tab
        builds its own from them). `target` is the player's HOST:PORT (live) or anything else (a replay);
        `command` is None in a replay."""
        self.command = command
        self._forget, self._panel_classes = forget, panel_classes
        self.replay = Replay(show, forget)
        self.recorder = StationRecorder(DEFAULT_DIRECTORY) if command is not None else None
        self.crashes = CrashList()
        try:
            self.player_host: str | None = parse_address(target)[0] if command is not None else None
        except ValueError:
            self.player_host = None
        self.replay_panel: ReplayPanel | None = None
        self.crashes_panel: CrashesPanel | None = None
        self.console_panel: ConsolePanel | None = None
        self.offline_panel: OfflinePanel | None = None

    # --- panels, each built where StationUI puts it ------------------------------------------

    def add_replay(self, server: viser.ViserServer) -> ReplayPanel:
        """Open/play/step/seek a log, and record (live only)."""
        self.replay_panel = ReplayPanel(
            server,
            self.replay,
            self.recorder,
            DEFAULT_DIRECTORY,
            on_open=self._opened,
            on_close=self._forget if self.command is not None else None,
        )
        return self.replay_panel

    def add_crashes(self, server: viser.ViserServer) -> CrashesPanel:
        self.crashes_panel = CrashesPanel(server, self.crashes, self.replay, self.command, self._recordings)
        return self.crashes_panel

    def add_console(self, server: viser.ViserServer) -> ConsolePanel:
        self.console_panel = ConsolePanel(server, self.player_host, self.command)
        return self.console_panel

    def add_offline(self, server: viser.ViserServer) -> OfflinePanel:
        self.offline_panel = OfflinePanel(server, self.replay, self._panel_classes)
        return self.offline_panel

    @property
    def panels(self) -> tuple[Panel, ...]:
        """The panels built so far (StationUI renders them and routes messages to them)."""
        found = (self.replay_panel, self.crashes_panel, self.console_panel, self.offline_panel)
        return tuple(p for p in found if p is not None)

    # --- wiring ------------------------------------------------------------------------------

    @property
    def showing_replay(self) -> bool:
        """Whether a log is open (the page then shows it instead of the live player)."""
        return self.replay.reader is not None

    def attach(self, link: PlayerLink | None, log_directory: str | Path = DEFAULT_DIRECTORY) -> None:
        """Record what `link` receives (live), into `log_directory`; the replay lists the logs there."""
        directory = Path(log_directory)
        if self.recorder is not None:
            self.recorder.directory = directory
            if link is not None:
                link.add_envelope_handler(self.recorder.on_envelope)
        if self.replay_panel is not None:
            self.replay_panel.log_directory = directory
            self.replay_panel.logs.options = list_logs(directory) or ["(none)"]

    def open(self, path: str | Path) -> None:
        """Open a log in the replay, as the Open button does; LogError if it cannot be read."""
        reader = self.replay.open(path)
        if self.replay_panel is not None:
            self.replay_panel.opened(path, reader)
        self._opened(Path(path))

    def stop(self) -> None:
        """Stop the replay's thread, finish a recording, close the console."""
        if self.recorder is not None:
            self.recorder.stop()
        if self.console_panel is not None:
            self.console_panel.close()
        self.replay.stop()

    def _opened(self, path: Path) -> None:
        beside = crash_log_beside(path)
        if beside.exists() and self.crashes_panel is not None:
            self.crashes_panel.load_file(beside)
        if self.offline_panel is not None:
            self.offline_panel.log_opened()

    def _recordings(self) -> list[Path]:
        """The station's own latest recording, if any (a crash seen live is in it)."""
        last = self.recorder.last if self.recorder is not None else None
        return [last.path] if last is not None else []
