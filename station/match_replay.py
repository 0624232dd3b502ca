"""MatchReplay: a match recording (`cerberus match --record DIR`) played into the match station, as one timeline.

DIR/world.mcap holds the world's truth (WorldTruth), the officials' MatchState (about 2 Hz) and their TextLog
lines; DIR/players/<colour>-<n>/*.mcap each player's own log. The world's log drives the field, the game board
and the team table; the robot picked plays its player's log in the single-player tabs, kept at the same time
(a body-linked player's times are the world's). The events (goals, penalties, restarts) are listed from the
officials' lines, to seek to.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import viser

from protocol.log_format import LogError
from protocol.messages import TextLog, WorldTruth
from protocol.schema import Message
from station.panels.base import Panel
from station.panels.html import note
from station.replay import Replay

log = logging.getLogger(__name__)

WORLD_LOG = "world.mcap"
EVENT_KINDS = ("goal", "penalty", "crash")  # officials' lines listed as events (the GameController's and the runner's)
EVENT_SOURCES = ("match.gamecontroller", "match.match")


@dataclass(frozen=True)
class MatchEvent:
    """A moment to seek to: a goal, a penalty, a restarted player."""

    time: float  # s, game time
    kind: str
    text: str

    @property
    def label(self) -> str:
        """How the events list names it."""
        return f"{self.time:7.1f} s  {self.kind}: {self.text}"[:100]


def player_log(directory: Path, colour: str, number: int) -> Path:
    """The newest log of robot (`colour`, `number`) under a match recording; LogError naming what is missing."""
    folder = directory / "players" / f"{colour}-{number}"
    logs = sorted(folder.glob("*.mcap"))
    if not logs:
        raise LogError(f"no player log for {colour} {number}: {folder}/*.mcap is missing")
    return logs[-1]


class MatchReplay:
    """The world's log of a match recording, played into `sink` (`reset` clears the panels before a seek)."""

    def __init__(self, directory: str | Path, sink: Callable[[Message], None], reset: Callable[[], None]) -> None:
        """LogError if DIR/world.mcap cannot be read."""
        self.directory = Path(directory)
        self.replay = Replay(sink, reset)
        try:
            self.reader = self.replay.open(self.directory / WORLD_LOG)
        except BaseException:
            self.replay.stop()
            raise
        self.events = self._events()
        truths = self.reader.positions(WorldTruth.TYPE)
        self._truth_times = np.asarray(self.reader.times)[truths] if len(truths) else np.zeros(0)

    @property
    def time(self) -> float:
        """s, the game time shown."""
        return self.replay.state.time

    def step(self, frames: int = 1) -> None:
        """Pause and show the world `frames` truth frames later (or earlier, < 0)."""
        self.replay.pause()
        times = self._truth_times
        if not len(times):
            return
        k = int(np.searchsorted(times, self.time, side="right")) - 1 + frames
        self.replay.seek_time(float(times[min(max(k, 0), len(times) - 1)]))

    def stop(self) -> None:
        """End the replay's thread and close the log."""
        self.replay.stop()

    def _events(self) -> list[MatchEvent]:
        """The goals, penalties and restarts the officials logged, in time order."""
        found = []
        for i in self.reader.positions(TextLog.TYPE):
            entry = self.reader.get(int(i))
            line = entry.message if entry is not None else None
            if not isinstance(line, TextLog) or line.source not in EVENT_SOURCES:
                continue
            kind, _, text = line.text.partition(": ")
            if kind in EVENT_KINDS:
                found.append(MatchEvent(line.time, kind, text))
        return found


SPEEDS = ("0.1x", "0.25x", "0.5x", "1x", "2x", "5x", "10x")
NO_EVENT = "(events: goals, penalties, restarts)"
SLIDER_SLACK = 0.5  # s: a slider value this close to the time shown is the render's own update, not a seek


class MatchReplayControls(Panel):
    """Play, pause, step, speed, loop, a time slider and the events list of a MatchReplay; `follow()` after each
    action (the picked robot's log keeps up)."""

    def __init__(self, server: viser.ViserServer, match: MatchReplay, follow: Callable[[], None]) -> None:
        super().__init__()
        self.match, self._follow = match, follow
        gui = server.gui
        state = match.replay.state
        self.play = gui.add_button("Play / pause")
        back, forward = gui.add_button("Step back"), gui.add_button("Step forward")
        self.speed = gui.add_dropdown("Speed", SPEEDS, initial_value="1x")
        self.loop = gui.add_checkbox("Loop", False)
        self.time = gui.add_slider("Time s", min=state.start, max=max(state.end, state.start + 0.1), step=0.1,
                                   initial_value=state.time)  # fmt: skip
        labels = [NO_EVENT, *(event.label for event in match.events)]
        self.events = gui.add_dropdown("Event", labels, initial_value=NO_EVENT)
        self.line = gui.add_html(note("paused"))
        self.play.on_click(lambda _e: self._act(match.replay.toggle))
        back.on_click(lambda _e: self._act(lambda: match.step(-1)))
        forward.on_click(lambda _e: self._act(lambda: match.step(1)))
        self.speed.on_update(lambda _e: self._act(self._set_speed))
        self.loop.on_update(lambda _e: setattr(match.replay, "loop", bool(self.loop.value)))
        self.time.on_update(lambda _e: self._slid())
        self.events.on_update(lambda _e: self._act(self._go_to_event))

    def seek_event(self, index: int) -> None:
        """Show event `index` of the list (as picking it does)."""
        self.events.value = self.match.events[index].label

    def _act(self, action: Callable[[], None]) -> None:
        action()
        self._follow()

    def _set_speed(self) -> None:
        self.match.replay.speed = float(str(self.speed.value).rstrip("x"))

    def _slid(self) -> None:
        if abs(float(self.time.value) - self.match.time) > SLIDER_SLACK:
            self._act(lambda: self.match.replay.seek_time(float(self.time.value)))

    def _go_to_event(self) -> None:
        for event in self.match.events:
            if event.label == self.events.value:
                self.match.replay.pause()
                self.match.replay.seek_time(event.time)
                return

    def render(self) -> None:
        state = self.match.replay.state
        if abs(float(self.time.value) - state.time) > SLIDER_SLACK:
            self.time.value = state.time
        text = f"{'playing' if state.playing else 'paused'} at {state.time:.1f} s of {state.end:.1f} s"
        if self.line.content != note(text):
            self.line.content = note(text)

    def draw(self, latest: dict[str, Message]) -> None:
        """Nothing: this panel takes no messages (render draws the replay's state)."""
