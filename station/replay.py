"""Replay: plays a recorded log into the station's monitors, as if the player were sending it.

The sink is `StationUI.handle`, the very function live messages go to, so every
monitor shows replayed data through its live display code. A thread paces playing
by the log's own times at a speed from 0.1x to 10x; stepping moves one camera frame
(the log's frame timeline) forward or back; seeking shows the state at any time:
the monitors are reset and given the newest message of each stream before that
time (and the log lines and crash reports of the seconds before), which is
what they would show had they watched the log up to there (log lines: the last
EVENT_WINDOW seconds' worth; the crash list holds every crash anyway).

While playing, a tick delivers every event (log line, crash report) but only the
newest message of each other stream: a monitor shows only the newest anyway, and
at 10x this is what keeps up (messages skipped this way are not even decoded).
Stepping delivers every message of the frame.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from protocol.log_reader import LogReader
from protocol.messages import EVENT_STREAMS
from protocol.schema import Message
from protocol.throttle import worth_logging

log = logging.getLogger(__name__)

MIN_SPEED = 0.1
MAX_SPEED = 10.0
TICK = 1.0 / 60.0  # s of wall time between deliveries while playing
EVENT_HISTORY = 100  # log lines and crash reports shown after a seek, at most ...
EVENT_WINDOW = 2.0  # s of log time before the moment sought: ... from this far back
MAX_CATCH_UP = 0.25  # s of wall time one tick may cover (after a stall the replay slows rather than floods)


@dataclass(frozen=True)
class ReplayState:
    """Where the replay is: the log, the time (s), the frame (index in the timeline and camera frame number)."""

    path: str = ""
    playing: bool = False
    speed: float = 1.0
    loop: bool = False
    time: float = 0.0  # s, log time now shown
    start: float = 0.0  # s
    end: float = 0.0  # s
    frame_index: int = -1  # position in the frame timeline, -1 before the first frame
    frame_count: int = 0
    frame_number: int = -1  # the camera frame number now shown, -1 if none

    @property
    def open(self) -> bool:
        return bool(self.path)


class Replay:
    """Plays one log at a time into `sink`; `reset` (optional) clears the monitors before a seek."""

    def __init__(
        self,
        sink: Callable[[Message], None],
        reset: Callable[[], None] | None = None,
        tick: float = TICK,
    ) -> None:
        self._sink = sink
        self._reset = reset
        self._tick = tick
        self._lock = threading.RLock()
        self._wake = threading.Condition(self._lock)
        self.reader: LogReader | None = None
        self._next = 0  # index of the next message to deliver; every message before it is shown
        self._time = 0.0  # s, log time now shown
        self._playing = False
        self._speed = 1.0
        self._loop = False
        self._stop = False
        self.delivered = 0  # messages given to the sink
        self.sink_errors = 0
        self._listeners: list[Callable[[Message], None]] = []
        self._thread = threading.Thread(target=self._run, name="replay", daemon=True)
        self._thread.start()

    # --- the log -----------------------------------------------------------------------

    def open(self, path: str | Path) -> LogReader:
        """Open a log (LogError if it is not one) and show its first frame, paused."""
        reader = LogReader(path)
        with self._lock:
            old, self.reader = self.reader, reader
            self._playing = False
            if old is not None:
                old.close()
            first = reader.times[reader.frames[0]] if len(reader.frames) else reader.start
            self._seek_locked(float(first))
        log.info("replay: %s (%d messages, %.1f s)", path, len(reader), reader.duration)
        return reader

    def close(self) -> None:
        """Close the log (the monitors keep what they show)."""
        with self._lock:
            self._playing = False
            if self.reader is not None:
                self.reader.close()
            self.reader = None

    def stop(self) -> None:
        """End the thread and close the log; safe to call twice."""
        with self._lock:
            self._stop = True
            self._wake.notify_all()
        if self._thread is not threading.current_thread():
            self._thread.join(2.0)
        self.close()

    def add_listener(self, listener: Callable[[Message], None]) -> None:
        """Also give every delivered message to `listener` (offline re-processing)."""
        with self._lock:
            self._listeners.append(listener)

    # --- controls (any thread) -------------------------------------------------------------

    def play(self) -> None:
        """Play from here (from the start if at the end)."""
        with self._lock:
            if self.reader is None:
                return
            if self._next >= len(self.reader):
                self._seek_locked(self.reader.start)
            self._playing = True
            self._wake.notify_all()

    def pause(self) -> None:
        with self._lock:
            self._playing = False

    def toggle(self) -> None:
        """Play if paused, pause if playing."""
        with self._lock:
            if self._playing:
                self.pause()
            else:
                self.play()

    @property
    def speed(self) -> float:
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        """Playing speed, clamped to 0.1x..10x."""
        with self._lock:
            self._speed = min(max(float(value), MIN_SPEED), MAX_SPEED)

    @property
    def loop(self) -> bool:
        return self._loop

    @loop.setter
    def loop(self, value: bool) -> None:
        with self._lock:
            self._loop = bool(value)

    def step(self, frames: int = 1) -> None:
        """Pause and move `frames` camera frames forward (> 0) or back (< 0)."""
        with self._lock:
            reader = self.reader
            if reader is None or not len(reader.frames):
                return
            self._playing = False
            k = self._frame_index()
            target = min(max(k + frames, 0), len(reader.frames) - 1)
            t = float(reader.times[reader.frames[target]])
            if frames > 0 and target > k:
                self._deliver(range(self._next, reader.index_after(t)))  # every message of the frames passed
                self._next = reader.index_after(t)
                self._time = t
            else:
                self._seek_locked(t)

    def seek_time(self, t: float) -> None:
        """Show the log as it was at log time `t` (s), clamped to the log (keeps playing if playing)."""
        with self._lock:
            if self.reader is not None:
                self._seek_locked(min(max(t, self.reader.start), self.reader.end))

    def seek_frame_index(self, k: int) -> None:
        """Show frame `k` of the log's frame timeline (0 = its first camera frame)."""
        with self._lock:
            reader = self.reader
            if reader is None or not len(reader.frames):
                return
            k = min(max(int(k), 0), len(reader.frames) - 1)
            self._seek_locked(float(reader.times[reader.frames[k]]))

    def seek_frame_number(self, number: int) -> bool:
        """Show camera frame `number`; False (and no move) if the log does not hold that frame."""
        with self._lock:
            reader = self.reader
            if reader is None:
                return False
            k = reader.find_frame(number)
            if k is None or reader.frame_number(int(reader.frames[k])) != number:
                return False
            self.pause()
            self._seek_locked(float(reader.times[reader.frames[k]]))
            return True

    def holds_frame(self, number: int) -> bool:
        """Whether the open log holds camera frame `number`."""
        with self._lock:
            reader = self.reader
            if reader is None:
                return False
            k = reader.find_frame(number)
            return k is not None and reader.frame_number(int(reader.frames[k])) == number

    @property
    def state(self) -> ReplayState:
        """A snapshot of where the replay is."""
        with self._lock:
            reader = self.reader
            if reader is None:
                return ReplayState(speed=self._speed, loop=self._loop)
            k = self._frame_index()
            number = -1
            if k >= 0:
                try:
                    number = reader.frame_number(int(reader.frames[k]))
                except Exception:  # a damaged chunk: warned by the reader
                    number = -1
            return ReplayState(
                str(reader.path),
                self._playing,
                self._speed,
                self._loop,
                self._time,
                reader.start,
                reader.end,
                k,
                len(reader.frames),
                number,
            )

    # --- inside ----------------------------------------------------------------------------

    def _frame_index(self) -> int:
        """Index in the frame timeline of the newest frame shown (-1 before the first)."""
        assert self.reader is not None
        return int(np.searchsorted(self.reader.frames, self._next, side="left")) - 1

    def _seek_locked(self, t: float) -> None:
        reader = self.reader
        assert reader is not None
        i = reader.index_after(t)
        shown = set(reader.state_at(i, exclude=EVENT_STREAMS))
        since = reader.index_after(t - EVENT_WINDOW)
        for name in EVENT_STREAMS:  # the log lines of the last seconds (not from chunks far back: seeks stay fast)
            positions = reader.positions(name)
            a, k = np.searchsorted(positions, (since, i), side="left")
            shown.update(int(p) for p in positions[max(int(a), int(k) - EVENT_HISTORY) : int(k)])
        if self._reset is not None:
            try:
                self._reset()
            except Exception:
                log.exception("replay: resetting the monitors failed")
        self._deliver(sorted(shown))
        self._next, self._time = i, t

    def _deliver(self, indices: Iterable[int]) -> None:
        reader = self.reader
        assert reader is not None
        for i in indices:
            item = reader.get(i)
            if item is None:
                continue  # damaged: the reader warned
            self.delivered += 1
            for fn in (self._sink, *self._listeners):
                try:
                    fn(item.message)
                except Exception:
                    self.sink_errors += 1
                    if worth_logging(self.sink_errors):
                        name = item.message.TYPE
                        log.exception("replay: a monitor failed on %s (%d failures)", name, self.sink_errors)

    def _coalesced(self, start: int, stop: int) -> list[int]:
        """Indices start..stop-1 to deliver while playing: every event, the newest of each other stream."""
        reader = self.reader
        assert reader is not None
        keep: list[int] = []
        for name in reader.types:
            positions = reader.positions(name)
            a, b = np.searchsorted(positions, (start, stop), side="left")
            if a == b:
                continue
            if name in EVENT_STREAMS:
                keep.extend(int(p) for p in positions[a:b])
            else:
                keep.append(int(positions[b - 1]))
        return sorted(keep)

    def _run(self) -> None:
        last = time.monotonic()
        while True:
            with self._lock:
                while not self._stop and not (self._playing and self.reader is not None):
                    self._wake.wait()
                    last = time.monotonic()
                if self._stop:
                    return
                now = time.monotonic()
                elapsed, last = min(now - last, MAX_CATCH_UP), now
                self._advance(elapsed * self._speed)
            time.sleep(self._tick)

    def _advance(self, seconds: float) -> None:
        reader = self.reader
        assert reader is not None
        target = self._time + seconds
        stop = reader.index_after(target)
        self._deliver(self._coalesced(self._next, stop))
        self._next, self._time = stop, min(target, reader.end)
        if self._next >= len(reader):
            if self._loop and len(reader):
                self._seek_locked(reader.start)
            else:
                self._playing = False
