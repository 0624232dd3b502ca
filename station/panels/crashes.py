"""Crashes panel: the crash list (time, module, exception, file:line, source line, frame), from crash logs
and crash reports, and a button that jumps the replay to a crash's frame when the open log holds it."""

from __future__ import annotations

import logging
from collections.abc import Callable
from html import escape
from pathlib import Path

import viser

from protocol.log_format import SUFFIX
from protocol.messages import CrashReport
from protocol.schema import Message
from station.crashlog import CRASH_SUFFIX, Crash, CrashList
from station.link import LinkError
from station.panels.base import Panel
from station.panels.head import CommandFn
from station.panels.html import FONT, note
from station.replay import Replay

log = logging.getLogger(__name__)

#: The id of the crash table on the page.
ELEMENT_ID = "station-crashes"
SHOWN_ROWS = 50  # newest crashes in the table
NO_CRASH = "(no crashes)"


class CrashesPanel(Panel):
    """Takes crash_report messages (live or replayed), loads crash log files, fetches the player's crash log."""

    message_types = (CrashReport.TYPE,)

    def __init__(
        self,
        server: viser.ViserServer,
        crashes: CrashList,
        replay: Replay,
        command: CommandFn | None = None,
        recordings: Callable[[], list[Path]] | None = None,
    ) -> None:
        """`recordings()`: logs to look in for a crash's frame when no log is open (the station's own)."""
        super().__init__()
        self.crashes = crashes
        self.replay = replay
        self._command = command
        self._recordings = recordings or list
        gui = server.gui
        self._table = gui.add_html(self._render_table([]))
        self.choice = gui.add_dropdown("Crash", [NO_CRASH], hint="pick one to see it in the replay")
        self.jump = gui.add_button("Show in replay", icon=viser.Icon.PLAYER_PLAY, hint="seek the replay to its frame")
        self.fetch = gui.add_button(
            "Fetch player's crash log", disabled=command is None, hint="the crash_log command (needs --crash-log)"
        )
        self.path = gui.add_text("Crash log file", "", hint=f"a crash log, e.g. logs/NAME{CRASH_SUFFIX}")
        self.load = gui.add_button("Load crash log")
        self._note = gui.add_html(note("crashes appear here as they are reported"))
        self._message = ""
        self._version = -1
        self._labels: dict[str, Crash] = {}
        self.jump.on_click(lambda _event: self.show_in_replay(self.choice.value))
        self.fetch.on_click(lambda _event: self.fetch_from_player())
        self.load.on_click(lambda _event: self.load_file(self.path.value))

    def handle(self, message: Message) -> None:
        if isinstance(message, CrashReport):
            self.crashes.add_report(message, "reported")

    def forget(self) -> None:
        """The list is of every crash known, not of the moment shown: a seek keeps it."""

    # --- actions ---------------------------------------------------------------------

    def load_file(self, path: str | Path) -> int:
        """Parse a crash log file into the list; how many crashes were new."""
        text = str(path).strip()
        if not text:
            self._message = "type the path of a crash log"
            return 0
        try:
            added, warnings = self.crashes.load_file(text)
        except OSError as exc:
            self._message = f"cannot read {text}: {exc.strerror or exc}"
            return 0
        self._message = f"{added} new crash(es) from {text}" + (f"; {'; '.join(warnings[:3])}" if warnings else "")
        return added

    def fetch_from_player(self) -> int:
        """Ask the player for its crash log (the crash_log command) and parse it; how many crashes were new."""
        if self._command is None:
            return 0
        try:
            result = self._command("crash_log", {})
        except LinkError as exc:
            self._message = f"crash log not fetched: {exc}"
            return 0
        if not result.ok or not isinstance(result.value, dict):
            self._message = f"crash log not fetched: {result.text}"
            return 0
        source = f"player:{result.value.get('path', '?')}"
        added, warnings = self.crashes.load_text(str(result.value.get("text", "")), source)
        self._message = f"{added} new crash(es) from the player" + (f"; {'; '.join(warnings[:3])}" if warnings else "")
        return added

    def show_in_replay(self, label: str) -> bool:
        """Seek the replay to the chosen crash's frame; opens the log the crash log sits beside if none is open."""
        crash = self._labels.get(label)
        if crash is None:
            self._message = "pick a crash first"
            return False
        frame = crash.entry.frame
        if frame is None:
            self._message = "this crash happened before the first frame"
            return False
        if self.replay.reader is None:  # the log beside the crash log, else the station's own recording
            candidates = [*self._recordings()]
            if crash.source.endswith(CRASH_SUFFIX):
                candidates.insert(0, Path(crash.source.removesuffix(CRASH_SUFFIX) + SUFFIX))
            for path in candidates:
                try:
                    if path.exists():
                        self.replay.open(path)
                        if self.replay.holds_frame(frame):
                            break
                        self.replay.close()
                except ValueError as exc:  # not a log (LogError)
                    log.info("crash %s: %s", label, exc)
        if self.replay.reader is None:
            self._message = "no open log holds this crash's frame: open the log recorded with it (Replay)"
            return False
        if not self.replay.seek_frame_number(frame):
            self._message = f"frame {frame} is not in {self.replay.reader.path.name}"
            return False
        self._message = f"replay at frame {frame} ({crash.entry.module} crashed there)"
        return True

    # --- drawing -----------------------------------------------------------------------

    def render(self) -> None:
        version = self.crashes.version
        items = self.crashes.items if version != self._version else None
        if items is not None:
            self._version = version
            self._labels = {}
            for crash in items:
                label = crash.label()
                while label in self._labels:
                    label += " "
                self._labels[label] = crash
            labels = list(self._labels)[::-1] or [NO_CRASH]
            self.choice.options = labels
            if self.choice.value not in labels:
                self.choice.value = labels[0]
            html = self._render_table(items)
            if self._table.content != html:
                self._table.content = html
        text = note(self._message or f"{len(self.crashes)} crash(es) known")
        if self._note.content != text:
            self._note.content = text

    @staticmethod
    def _render_table(items: list[Crash]) -> str:
        if not items:
            return f'<div id="{ELEMENT_ID}">{note("no crashes")}</div>'
        rows = []
        for crash in items[-SHOWN_ROWS:][::-1]:
            e = crash.entry
            file, line, _, source = e.location
            where = f"{Path(file).name}:{line}" if file else ""
            time_text = f"{e.time:.2f}" if e.time is not None else "-"
            frame_text = str(e.frame) if e.frame is not None else "-"
            rows.append(
                "<tr>"
                f'<td style="padding:1px 4px">{escape(time_text)}</td>'
                f'<td style="padding:1px 4px">{escape(frame_text)}</td>'
                f'<td style="padding:1px 4px"><b>{escape(e.module)}</b></td>'
                f'<td style="padding:1px 4px;color:#b3261e">{escape(e.exception)}</td>'
                "</tr><tr>"
                f'<td colspan="4" style="padding:0 4px 4px 12px;color:#555" title="{escape(file)}">'
                f"{escape(where)} <code>{escape(source)}</code></td></tr>"
            )
        head = "".join(
            f'<th style="padding:1px 4px;text-align:left">{h}</th>' for h in ("t (s)", "frame", "module", "exception")
        )
        return (
            f'<div id="{ELEMENT_ID}" style="margin:4px 8px;max-height:300px;overflow-y:auto">'
            f'<table style="border-collapse:collapse;{FONT}"><tr>{head}</tr>{"".join(rows)}</table></div>'
        )
