"""MatchFeed: the match's officials as a station link (MatchState about twice a second), for the match station.

The world knows physics, not rules, so the GameController's state, the referee's calls and what the teams'
radios say are not the world's to stream: the runner serves them on a StationServer of its own (the dock's
protocol, so the station's PlayerLink connects to it as to a player's dock). It also names each player's dock,
so that the station can link to the one robot it shows in detail, and to no other. The officials take no
orders about the game from a station; the commands the runner gives the feed (start and stop recording) are
answered on the runner's thread, in `answer()`.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from protocol.command_table import CommandTable
from protocol.messages import MatchCall, MatchPenalty, MatchRobot, MatchState
from protocol.station_server import StationServer
from protocol.teammessage import TeamMessage
from station.match.game_controller import GameController

log = logging.getLogger("station.match.feed")

FEED_INTERVAL = 0.5  # s of wall time between MatchState messages (the runner sends and records them)
LATEST_CALLS = 12  # calls a MatchState lists
RATE_WINDOW = 5.0  # s of wall time the team-message rate is taken over
FEED_STREAMS = (MatchState.TYPE,)


@dataclass(frozen=True)
class RecordingStatus:
    """The match recording as a MatchState tells it: where, whether it is being finished, what it dropped."""

    directory: str = ""  # "": not recording
    finishing: bool = False  # stopped, its logs still being closed
    dropped: int = 0  # player messages it could not keep up with


@dataclass
class _Radio:
    """What one robot's team messages said (the TeamEar's thread writes, the runner's reads: under the lock)."""

    latest: TeamMessage | None = None
    count: int = 0
    heard_at: collections.deque[float] = field(default_factory=lambda: collections.deque(maxlen=256))  # monotonic s


class MatchFeed:
    """A StationServer streaming `match_state`; `heard()` from the team ear, `publish()` from the runner's loop."""

    def __init__(
        self,
        port: int = 0,
        host: str = "127.0.0.1",
        commands: Mapping[str, Callable[..., tuple[str, Any]]] | None = None,
    ) -> None:
        """`commands`: name -> handler (protocol/command_table.py) a station may call, besides ping."""
        self.commands = CommandTable()
        for name, handler in (commands or {}).items():
            self.commands.add(name, handler)
        self.server = StationServer(
            owner="officials",
            what="match feed",
            port=port,
            log=log,
            name="officials",
            team=0,
            number=0,
            streams=FEED_STREAMS,
            commands=self.commands.names,
            host=host,
        )
        self._lock = threading.Lock()
        self._radios: dict[tuple[str, int], _Radio] = collections.defaultdict(_Radio)

    @property
    def port(self) -> int:
        """Where the feed listens."""
        return self.server.port

    def start(self) -> MatchFeed:
        """Listen (OSError naming the server if the port is taken)."""
        self.server.start()
        return self

    def stop(self) -> None:
        """Close every station link; safe to call twice."""
        self.server.stop()

    def __enter__(self) -> MatchFeed:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def heard(self, colour: str, message: TeamMessage) -> None:
        """A team message of `colour` that decoded (any thread)."""
        with self._lock:
            radio = self._radios[(colour, message.number)]
            radio.latest = message
            radio.count += 1
            radio.heard_at.append(time.monotonic())

    def answer(self) -> None:
        """Run the stations' commands waiting, and answer them (the caller's thread: the runner's loop)."""
        for station, command in self.server.take_commands():
            self.server.reply(station, self.commands.execute(command))

    def publish(self, state: MatchState) -> None:
        """Send `state` (see `state()`) to the stations listening; answer their commands."""
        self.answer()
        if self.server.wants(MatchState.TYPE):
            self.server.publish(state)

    def state(
        self,
        now: float,
        gc: GameController,
        calls: Sequence[dict[str, object]],
        docks: dict[tuple[str, int], str],
        restarts: Callable[[str, int], int],
        recording: RecordingStatus = RecordingStatus(),
    ) -> MatchState:
        """The MatchState of the match now (`calls`: the runner's record, `docks`: each robot's HOST:PORT,
        `recording`: the match recording's)."""
        penalties = []
        for colour, number in docks:
            penalty = gc.penalty(colour, number)
            if penalty is not None:
                penalties.append(MatchPenalty(colour, number, penalty.call.value, max(0.0, penalty.until - now)))
        latest = [
            MatchCall(float(str(c["time"])), str(c["source"]), str(c["kind"]), str(c["text"]))
            for c in calls[-LATEST_CALLS:]
        ]
        wall = time.monotonic()
        robots = []
        with self._lock:
            for (colour, number), dock in docks.items():
                radio = self._radios.get((colour, number), _Radio())
                recent = sum(1 for t in radio.heard_at if wall - t <= RATE_WINDOW)
                message = radio.latest
                robots.append(
                    MatchRobot(
                        colour,
                        number,
                        dock,
                        role=message.role if message is not None else "",
                        ball_age=message.ball_age if message is not None else -1.0,
                        messages=radio.count,
                        message_rate=recent / RATE_WINDOW,
                        last_message_age=wall - radio.heard_at[-1] if radio.heard_at else -1.0,
                        restarts=restarts(colour, number),
                    )
                )
        return MatchState(
            time=now,
            state=gc.state,
            first_half=gc.first_half,
            secs_remaining=gc.remaining,
            kicking=gc.kicking if gc.state != "FINISHED" else "",
            score=(gc.score("red"), gc.score("blue")),
            messages_left=(gc.messages_left("red"), gc.messages_left("blue")),
            penalties=tuple(penalties),
            calls=tuple(latest),
            robots=tuple(robots),
            recording=recording.directory,
            recording_finishing=recording.finishing,
            recording_dropped=recording.dropped,
        )
