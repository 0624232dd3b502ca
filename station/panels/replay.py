"""Replay and recording panel: open a log, play/pause, speed, step a frame back or forward, a timeline that
seeks, loop; and start/stop recording what the station receives (live only).

The replay itself is station.replay.Replay, which feeds the same StationUI.handle as
the live link: every monitor shows replayed data as it shows live data. While a log
is open the live messages are held back (the page shows one source at a time);
"Back to live" closes the log.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from html import escape
from pathlib import Path

import viser

from protocol.log_format import SUFFIX, LogError
from protocol.log_reader import LogReader
from station.panels.base import Panel
from station.panels.html import BAD, BUSY, GOOD, QUIET, banner, note
from station.recording import StationRecorder
from station.replay import MAX_SPEED, MIN_SPEED, Replay, ReplayState

log = logging.getLogger(__name__)

#: The id of the replay state banner on the page (tests and users find the state by it).
ELEMENT_ID = "station-replay"
SPEEDS = ("0.1x", "0.25x", "0.5x", "1x", "2x", "5x", "10x")
STEP_BACK, PLAY, PAUSE, STEP_FORWARD = "\u25c0 frame", "\u25b6 play", "\u275a\u275a pause", "frame \u25b6"
MAX_LISTED = 30  # logs offered in the drop-down (newest first)


def list_logs(directory: Path) -> list[str]:
    """The .mcap files in `directory`, newest first (names sort by time)."""
    try:
        return sorted((str(p) for p in directory.glob(f"*{SUFFIX}")), reverse=True)[:MAX_LISTED]
    except OSError:
        return []


class ReplayPanel(Panel):
    """The replay's controls and state, and the station's record button (when a `recorder` is given)."""

    def __init__(
        self,
        server: viser.ViserServer,
        replay: Replay,
        recorder: StationRecorder | None = None,
        log_directory: Path = Path("logs"),
        on_open: Callable[[Path], None] | None = None,
        on_close: Callable[[], None] | None = None,
    ) -> None:
        """`on_open(path)` runs after a log opens (e.g. load its crash log); `on_close()` after "Back to live"."""
        super().__init__()
        self.replay = replay
        self.recorder = recorder
        self.log_directory = Path(log_directory)
        self._on_open = on_open
        self._on_close = on_close
        self._quiet = threading.local()  # set while the panel itself moves a control: not a user's seek
        gui = server.gui
        self._state = gui.add_html(self._render_state(ReplayState(), ""))
        # Never disabled: viser 1.1 does not re-enable a button group in the browser (without a log they do nothing).
        self.transport = gui.add_button_group("Replay", (STEP_BACK, PLAY, PAUSE, STEP_FORWARD))
        self.timeline = gui.add_slider("Frame", 0, 1, 1, 0, disabled=True, hint="drag to seek")
        self.speed = gui.add_dropdown("Speed", SPEEDS, initial_value="1x")
        self.loop = gui.add_checkbox("Loop", False, hint="start again at the end")
        found = list_logs(self.log_directory)
        self.logs = gui.add_dropdown("Recent logs", found or ["(none)"], hint=f".mcap files in {self.log_directory}")
        self.path = gui.add_text("Log file", found[0] if found else "", hint="path of an .mcap log")
        self.open_button = gui.add_button("Open log", icon=viser.Icon.FOLDER_OPEN)
        self.live_button = gui.add_button("Back to live", visible=False, icon=viser.Icon.PLUG_CONNECTED)
        self._message = ""
        self.record_button: viser.GuiButtonHandle | None = None
        self._record_note: viser.GuiHtmlHandle | None = None
        if recorder is not None:
            self.record_button = gui.add_button("Start recording", icon=viser.Icon.PLAYER_RECORD, color="red")
            self._record_note = gui.add_html(note(recorder.describe()))
            self.record_button.on_click(lambda _event: self.toggle_recording())
        self.transport.on_click(lambda event: self._transport(event.target.value))
        self.timeline.on_update(lambda _event: self._seek(int(self.timeline.value)))
        self.speed.on_update(lambda _event: self._set_speed(self.speed.value))
        self.loop.on_update(lambda _event: setattr(self.replay, "loop", bool(self.loop.value)))
        self.logs.on_update(lambda _event: self._pick(self.logs.value))
        self.open_button.on_click(lambda _event: self.open(self.path.value))
        self.live_button.on_click(lambda _event: self.back_to_live())
        self._shown: tuple[object, ...] = ()

    # --- actions (GUI callbacks and tests) ---------------------------------------------

    @property
    def showing_replay(self) -> bool:
        """Whether a log is open (the live feed is then held back)."""
        return self.replay.reader is not None

    def open(self, path: str | Path) -> bool:
        """Open a log and show its first frame; False (and a message on the panel) if it cannot be read."""
        text = str(path).strip()
        if not text:
            self._message = "type the path of a log, or pick one"
            return False
        try:
            reader = self.replay.open(text)
        except LogError as exc:
            self._message = str(exc)
            log.warning("replay: %s", exc)
            return False
        self.opened(text, reader)
        if self._on_open is not None:
            try:
                self._on_open(Path(text))
            except Exception:
                log.exception("replay: on_open failed")
        return True

    def opened(self, path: str | Path, reader: LogReader) -> None:
        """Show that `reader` (at `path`) was opened, with its warnings if it is damaged."""
        self._message = "; ".join(reader.warnings[:3])
        self.path.value = str(path)
        with self._lock:
            self._shown = ()

    def back_to_live(self) -> None:
        """Close the log; the live feed shows again."""
        self.replay.close()
        self._message = ""
        if self._on_close is not None:
            self._on_close()

    def toggle_recording(self) -> None:
        """Start recording (a new log) or stop it."""
        if self.recorder is None:
            return
        try:
            if self.recorder.recording:
                path = self.recorder.stop()
                self._message = f"recorded {path}"
                self.logs.options = list_logs(self.log_directory) or ["(none)"]
            else:
                self._message = f"recording to {self.recorder.start()}"
        except LogError as exc:
            self._message = str(exc)

    def _transport(self, button: str) -> None:
        if button == PLAY:
            self.replay.play()
        elif button == PAUSE:
            self.replay.pause()
        elif button == STEP_BACK:
            self.replay.step(-1)
        elif button == STEP_FORWARD:
            self.replay.step(1)

    def _seek(self, k: int) -> None:
        if getattr(self._quiet, "on", False):
            return
        self.replay.seek_frame_index(k)

    def _set_speed(self, text: str) -> None:
        try:
            self.replay.speed = min(max(float(text.rstrip("x")), MIN_SPEED), MAX_SPEED)
        except ValueError:
            pass

    def _pick(self, value: str) -> None:
        if value and value != "(none)":
            self.path.value = value

    # --- drawing -------------------------------------------------------------------------

    def forget(self) -> None:
        """Nothing to forget: the panel shows the replay's state, not messages."""

    def render(self) -> None:
        state = self.replay.state
        recording = self.recorder.describe() if self.recorder is not None else ""
        shown = (state, self._message, recording, self.recorder.recording if self.recorder else False)
        with self._lock:
            if shown == self._shown:
                return
            self._shown = shown
        html = self._render_state(state, self._message)
        if self._state.content != html:
            self._state.content = html
        is_open = state.open and state.frame_count > 0
        self.timeline.disabled = not is_open
        self.live_button.visible = state.open and self._on_close is not None
        self._quiet.on = True
        try:
            top = max(state.frame_count - 1, 1)
            if self.timeline.max != top:
                self.timeline.max = top
            k = max(state.frame_index, 0)
            if self.timeline.value != k:
                self.timeline.value = k
        finally:
            self._quiet.on = False
        if self.record_button is not None and self._record_note is not None and self.recorder is not None:
            label = "Stop recording" if self.recorder.recording else "Start recording"
            if self.record_button.label != label:
                self.record_button.label = label
            html = note(recording)
            if self._record_note.content != html:
                self._record_note.content = html

    @staticmethod
    def _render_state(state: ReplayState, message: str) -> str:
        extra = [escape(message)] if message else []
        if not state.open:
            return banner("replay: no log open", [*extra, "open a recorded log below"], QUIET, ELEMENT_ID)
        name = escape(Path(state.path).name)
        if state.frame_count == 0:
            return banner("replay: empty log", [name, *extra], BAD, ELEMENT_ID)
        where = (
            f"frame <b>{state.frame_index + 1}</b> / {state.frame_count} &middot; camera frame "
            f"<b>{state.frame_number}</b>"
        )
        when = f"t = {state.time:.2f} s of {state.start:.2f}..{state.end:.2f} s"
        title = f"\u25b6 playing {state.speed:g}x" if state.playing else "\u275a\u275a paused"
        if state.loop:
            title += " \u00b7 loop"
        return banner(title, [name, where, when, *extra], GOOD if state.playing else BUSY, ELEMENT_ID)
