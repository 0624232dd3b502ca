"""MatchRecording: one match recording in progress, in the layout `cerberus-station --replay-match DIR` reads.

DIR/world.mcap holds the world's truth, the officials' MatchState and their lines (the runner writes them with
`write`); DIR/players/<colour>-<n>/*.mcap each player's own log. Who writes a player's log depends on when the
recording began:
- from the start (`cerberus match --record DIR`): the player itself (`cerberus-player --record`), every message;
- part way, from the station (`record_start` on the officials' feed): the player cannot be told to record, so a
  link to its dock takes its monitor streams at the station's rates (RECORDED_STREAMS) and records them
  (station/recording.py's StationRecorder). A dock sheds what a link cannot take, so such a log may miss
  frames under load; the player never waits for it. A restarted player (a new dock) is linked again. Eight
  docks send raw camera frames at 30 Hz into the runner's process, so each player's recorder queues at most
  PLAYER_QUEUE_BYTES (a player recording itself keeps the recorder's default): what a slow disk cannot take
  is dropped and counted (`dropped`, shown on the match station's page).
"""

from __future__ import annotations

import logging
import threading
from datetime import datetime
from pathlib import Path

from protocol.log_writer import LogWriter, log_file_name
from protocol.schema import Message
from station.address import parse_address
from station.link import PlayerLink
from station.recording import StationRecorder
from station.ui import DEFAULT_STREAMS

log = logging.getLogger("station.match.recording")

WORLD_LOG = "world.mcap"  # the name station/match_replay.py opens
RECORDED_STREAMS = DEFAULT_STREAMS  # Hz: a player's streams at the rates its tabs show them
LINK_NAME = "match recorder"  # how the docks' logs name the recorder's links
PLAYER_QUEUE_BYTES = 16 * 1024 * 1024  # bytes a player's recorder may queue (~5 s of its camera): 8 x 16 MB at most
RobotKey = tuple[str, int]


def player_directory(directory: Path, colour: str, number: int) -> Path:
    """Where robot (`colour`, `number`)'s logs go in a match recording."""
    return directory / "players" / f"{colour}-{number}"


def new_recording_directory(root: Path, when: datetime | None = None) -> Path:
    """A new directory under `root` named by the time (`match-2026-12-17T23-40-00`, a suffix if taken), as an
    absolute path (the page shows it, and the runner may have been started anywhere)."""
    root = root.resolve()
    stem = "match-" + log_file_name(when).removesuffix(".mcap")
    for n in range(1000):
        path = root / (stem if n == 0 else f"{stem}-{n}")
        try:
            path.mkdir(parents=True)
            return path
        except FileExistsError:
            continue
    raise OSError(f"{root}: 1000 match recordings named {stem}: choose another directory")


class MatchRecording:
    """A match recording into `directory`: `write` the world's messages, `follow` the players' docks, `close`."""

    def __init__(self, directory: Path, metadata: dict[str, str], players_record_themselves: bool) -> None:
        """Opens DIR/world.mcap (LogError, OSError if it cannot). `players_record_themselves`: the players were
        started with --record (else each is linked to by `follow`)."""
        self.directory = directory.resolve()
        self.by_players = players_record_themselves
        directory.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()  # guards the writer and the links: the runner's loop and its commands
        self._writer: LogWriter | None = LogWriter(directory / WORLD_LOG, metadata=metadata)
        self._links: dict[RobotKey, PlayerLink] = {}
        self._recorders: dict[RobotKey, StationRecorder] = {}

    @property
    def recording(self) -> bool:
        """Whether it is still being written."""
        with self._lock:
            return self._writer is not None

    def write(self, message: Message) -> None:
        """One message of the world's log (the truth, a MatchState, an officials' line)."""
        with self._lock:
            if self._writer is not None:
                self._writer.write(message)

    def follow(self, docks: dict[RobotKey, str]) -> None:
        """Record the players at these docks (HOST:PORT, "" while starting): new ones linked, moved ones linked
        again; nothing when the players record themselves."""
        if self.by_players:
            return
        with self._lock:
            if self._writer is None:
                return
            for key, dock in docks.items():
                link = self._links.get(key)
                if not dock or (link is not None and f"{link.host}:{link.port}" == dock):
                    continue
                if link is not None:
                    link.stop()
                recorder = self._recorders.get(key)
                if recorder is None:
                    recorder = StationRecorder(player_directory(self.directory, *key), queue_bytes=PLAYER_QUEUE_BYTES)
                    self._recorders[key] = recorder
                    recorder.start()
                host, port = parse_address(dock)
                link = self._links[key] = PlayerLink(host, port, streams=RECORDED_STREAMS, name=LINK_NAME)
                link.add_envelope_handler(recorder.on_envelope)
                link.start()

    @property
    def dropped(self) -> int:
        """Player messages the recorders could not queue (the disk fell behind), over every player."""
        with self._lock:
            recorders = list(self._recorders.values())
        return sum(r.last.dropped for r in recorders if r.last is not None)

    def written(self, key: RobotKey) -> dict[str, int]:
        """Messages of robot `key`'s log written so far, per message type (empty before it is first linked)."""
        with self._lock:
            recorder = self._recorders.get(key)
        last = recorder.last if recorder is not None else None
        return last.counts if last is not None else {}

    def linked_dock(self, key: RobotKey) -> str:
        """HOST:PORT of the dock robot `key` is recorded through ("" when none)."""
        with self._lock:
            link = self._links.get(key)
        return f"{link.host}:{link.port}" if link is not None else ""

    def close(self) -> Path:
        """Finish every log (their footers written); the directory. Safe to call twice."""
        with self._lock:
            writer, self._writer = self._writer, None
            links, self._links = list(self._links.values()), {}
            recorders = list(self._recorders.values())
        for link in links:
            link.stop()
        for recorder in recorders:
            recorder.stop()
        if writer is not None:
            writer.close()
            log.info("match: recorded into %s", self.directory)
        return self.directory

    def describe(self) -> str:
        """One line for the officials' feed: where it is written, and how to replay it."""
        return f"{self.directory} (replay: cerberus-station --replay-match {self.directory})"
