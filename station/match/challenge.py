"""`cerberus challenge`: the report's technical challenges (Ch. 7, issue 17) with real players in the shared world.

The runner writes a placement file (sim/arena.py's format), starts the world (cerberus-sim, `--percepts camera` by
default) and one real player daemon per robot that plays (`cerberus-player --body`, PLAYING from the start: the
challenges have no GameController; each player gets GameController ports of its own that nobody sends on), then
watches the world's truth over its station link, frame by frame, with the challenge's referee, until the time is
up. The officials' parts are reused from the match (station/match/runner.py: the team ear, the processes;
station/match/team_ports.py: the team numbers, held till the end); the referees are the challenges' own.

- passing: three red robots on either side of the middle band (player/planner/challenge_band.py), the passing
  planner (`--planner passing`), 2 minutes; station/match/passing_referee.py counts the passes; the summary gives
  them with their points and times, the passes tried and the completion, and the pass intents heard.
- new-goal: the world's new goal (`cerberus-sim --new-goal`: the attacked goal is a frame with an empty middle,
  sim/world.py), one attacker (the multi-layer planner) and static robots at various orientations, 3 minutes;
  station/match/new_goal_referee.py counts goals through the frame and the attacker's collisions.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import queue
import socket
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from protocol.gamecontroller import TEAM_PORT_BASE
from protocol.messages import WorldTruth
from protocol.teammessage import NO_PASS, TeamMessage
from station.link import PlayerLink
from station.match.deferred_interrupt import deferred_interrupt
from station.match.gc_link import LOOPBACK_BROADCAST
from station.match.runner import PLAYER_START_TIMEOUT, PLAYER_STOP_GRACE, WORLD_SILENCE, TeamEar
from station.match.stop_together import stop_together
from station.match.team_ports import TeamPorts
from station.match.world_truth_link import world_truth_link
from station.player_process import LOOPBACK, PlayerProcess, WorldProcess, free_port

TRUTH_QUEUE = 64  # world frames waiting for the referee at most (the oldest is dropped and counted)
TRACK_EVERY = 2.0  # s of simulated time between the summary's snapshots of the world


class ChallengeReferee(Protocol):
    """A challenge's referee: judges one world frame; a ball to put back (m, world frame) or None."""

    def judge(self, truth: WorldTruth) -> tuple[float, float] | None: ...

    def summary(self) -> dict[str, object]: ...


@dataclass(frozen=True)
class Setup:
    """A challenge's world and players: the robots placed (colour, number, x, y, theta), the ball, which robots
    have a player and with which options, the world's own options, and the time (s)."""

    robots: tuple[tuple[str, int, float, float, float], ...]
    ball: tuple[float, float]
    players: tuple[int, ...]  # red numbers with a player daemon
    player_options: tuple[str, ...]
    world_options: tuple[str, ...]
    duration: float  # s of simulated time
    referee: Callable[[], ChallengeReferee]


@dataclass(frozen=True)
class ChallengeConfig:
    """One challenge run (the CLI's options)."""

    kind: str  # a key of SETUPS (station/match/challenge_cli.py fills it)
    seed: int = 0
    duration: float | None = None  # s; None: the challenge's own
    percepts: str = "camera"
    summary: Path | None = None
    quiet: bool = True


@dataclass
class ChallengeResult:
    """What the challenge's summary holds."""

    challenge: str
    seed: int
    duration: float  # s of simulated time judged
    wall_time: float = 0.0  # s
    referee: dict[str, object] = field(default_factory=dict)
    intents: int = 0  # team messages heard that told a new pass intent
    team_messages: int = 0
    largest_message: int = 0  # bytes
    balls_put_back: int = 0
    dropped_frames: int = 0  # world frames the referee did not judge (it fell behind)
    #: every TRACK_EVERY s: the time, the ball (x, y) and each robot (colour number: x, y, theta), world frame
    track: list[dict[str, object]] = field(default_factory=list)
    settings: dict[str, str] = field(default_factory=dict)


class Challenge:
    """One run: `run()` starts the world and the players, judges until the time is up, stops them all."""

    def __init__(self, config: ChallengeConfig, setup: Setup) -> None:
        self.config = config
        self.setup = setup
        self.referee = setup.referee()
        duration = config.duration if config.duration is not None else setup.duration
        self.duration = duration
        self.result = ChallengeResult(
            config.kind, config.seed, 0.0, settings={k: str(v) for k, v in dataclasses.asdict(config).items()}
        )
        self._truths: queue.Queue[WorldTruth] = queue.Queue(maxsize=TRUTH_QUEUE)
        self._intents: dict[int, int] = {}  # player number -> the pass_to it told last
        self.link: PlayerLink | None = None

    def run(self, progress: Callable[[str], None] = print) -> ChallengeResult:
        """Run the challenge; every process started is stopped at the end, on an error and on Ctrl-C."""
        started = time.monotonic()
        try:
            # Every process is stopped in the reverse order of its start, each even if another's stop fails, and a
            # second Ctrl-C waits till they are (deferred_interrupt.py).
            with tempfile.TemporaryDirectory(prefix="cerberus-challenge-") as folder:
                stack = contextlib.ExitStack()
                try:
                    self._start(Path(folder), stack, progress)
                    self._judge(progress)
                finally:
                    with deferred_interrupt():
                        stack.close()
        finally:
            self.result.wall_time = time.monotonic() - started
            self.result.referee = self.referee.summary()
            if self.config.summary is not None:
                self.config.summary.write_text(json.dumps(dataclasses.asdict(self.result), indent=2, default=str))
        return self.result

    def _start(self, folder: Path, stack: contextlib.ExitStack, progress: Callable[[str], None]) -> None:
        cfg, setup = self.config, self.setup
        placement = folder / "placement.toml"
        placement.write_text(placement_toml(setup.robots, setup.ball), encoding="utf-8")
        ports = stack.enter_context(TeamPorts())  # held till the end: a challenge or match beside it must not pick them
        team, other_team = ports.numbers
        reds = sum(1 for r in setup.robots if r[0] == "red")
        blues = sum(1 for r in setup.robots if r[0] == "blue")
        world_port, station_port = free_port(), free_port()
        world_args = [
            "--station-port", str(station_port), "--seed", str(cfg.seed), "--red", str(reds), "--blue", str(blues),
            "--red-team", str(team), "--blue-team", str(other_team), "--percepts", cfg.percepts,
            "--wait-players", str(len(setup.players)), "--placement", str(placement), *setup.world_options,
        ]  # fmt: skip
        world = WorldProcess(world_port, extra=world_args, quiet=cfg.quiet)
        world.start()
        stack.callback(world.stop)
        world.wait_listening(60.0)
        progress(f"challenge {cfg.kind}: world on {LOOPBACK}:{world.port}; {len(setup.players)} players starting")
        ear = TeamEar({"red": TEAM_PORT_BASE + team}, self._heard)
        ear.start()
        stack.callback(ear.stop)
        players: list[PlayerProcess] = []
        stack.callback(stop_together, players, PLAYER_STOP_GRACE)  # all together; those started, if one fails
        for number in setup.players:
            gc_port, return_port = free_port(kind=socket.SOCK_DGRAM), free_port(kind=socket.SOCK_DGRAM)
            body = ("--body", f"tcp://{LOOPBACK}:{world_port}", "--team", str(team), "--number", str(number))
            extra = [
                "--gc-host", LOOPBACK_BROADCAST, "--gc-port", str(gc_port), "--gc-return-port", str(return_port),
                "--state", "PLAYING", "--seed", str(cfg.seed * 16 + number), *setup.player_options,
            ]  # fmt: skip
            player = PlayerProcess(0, body=body, extra=extra, realtime=False, quiet=cfg.quiet, name=f"red-{number}")
            players.append(player.start())
        for player in players:
            player.wait_listening(PLAYER_START_TIMEOUT)
        self._players = players
        self.link = world_truth_link(station_port, self._queue_truth, "challenge")
        stack.callback(self.link.stop)

    def _judge(self, progress: Callable[[str], None]) -> None:
        heard = time.monotonic()
        shown = 0.0
        while True:
            truth = self._next_truth()
            if truth is None:
                if time.monotonic() - heard > WORLD_SILENCE:
                    raise RuntimeError(f"challenge: no world frame for {WORLD_SILENCE:g} s: the world is stuck")
                for player in self._players:
                    if player.returncode is not None:
                        raise RuntimeError(f"challenge: player {player.name} exited with code {player.returncode}")
                continue
            heard = time.monotonic()
            self.result.duration = truth.time
            if truth.time >= self.duration:
                return
            ball = self.referee.judge(truth)
            if ball is not None and self.link is not None:
                self.result.balls_put_back += 1
                self.link.command("place_ball", {"x": ball[0], "y": ball[1]}, timeout=5.0)
            if truth.time >= TRACK_EVERY * len(self.result.track):
                self.result.track.append(snapshot(truth))
            if truth.time - shown >= 30.0:
                shown = truth.time
                progress(f"challenge {self.config.kind}: {truth.time:5.1f} s, {self.referee.summary().get('line')}")

    def _next_truth(self) -> WorldTruth | None:
        """The next world frame, or None after a second without one."""
        try:
            return self._truths.get(timeout=1.0)
        except queue.Empty:
            return None

    def _queue_truth(self, message: object) -> None:
        assert isinstance(message, WorldTruth)
        if self._truths.full():
            self.result.dropped_frames += 1
            try:
                self._truths.get_nowait()
            except queue.Empty:
                pass
        self._truths.put_nowait(message)

    def _heard(self, colour: str, size: int, message: TeamMessage | None) -> None:
        self.result.team_messages += 1
        self.result.largest_message = max(self.result.largest_message, size)
        if message is None:
            return
        if message.pass_to != NO_PASS and self._intents.get(message.number) != message.pass_to:
            self.result.intents += 1
        self._intents[message.number] = message.pass_to


def snapshot(truth: WorldTruth) -> dict[str, object]:
    """The world at one frame, rounded to the centimetre and the hundredth of a radian, for the summary."""
    robots = {
        f"{r.colour} {r.number}": [round(r.pose.x, 2), round(r.pose.y, 2), round(r.pose.theta, 2)] for r in truth.robots
    }
    return {"time": round(truth.time, 1), "ball": [round(truth.ball[0], 2), round(truth.ball[1], 2)], "robots": robots}


def placement_toml(robots: tuple[tuple[str, int, float, float, float], ...], ball: tuple[float, float]) -> str:
    """A placement file (sim/arena.py's format) putting `robots` (colour, number, x, y, theta) and the ball."""
    lines = []
    for colour, number, x, y, theta in robots:
        lines += [f"[{colour}.{number}]", f"x = {x!r}", f"y = {y!r}", f"theta = {theta!r}"]
    lines += ["[ball]", f"x = {ball[0]!r}", f"y = {ball[1]!r}"]
    return "\n".join(lines) + "\n"
