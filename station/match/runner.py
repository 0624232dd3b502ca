"""`cerberus match`: two teams play a whole match in one shared world, with no hand on them.

The runner starts the world (cerberus-sim), one real player daemon per robot (`cerberus-player --body`), and
the officials: the GameController (game_controller.py, its UDP side gc_link.py) and the referee
(referee.py), which watch the world's truth over its station link and act through it (DESIGN.md, "A match").
Each world frame: the GameController's clocks advance to the frame's time, the referee judges it, and the
calls are carried out (a goal or a penalty told to the GameController, the ball or a robot moved by the
world); a player that crashes is restarted and counted, as a robot is rebooted in a game.

A penalised robot is taken off the field (held standing on the carpet's border beside its own half) for the
penalty's time, then put back at the halfway line on the side away from the ball (RULES-2006.md); a robot out
for good (MAX_RESTARTS) is carried off to the same border and held limp. At half time the penalties end, the
teams change ends and the officials carry every robot in play to its kick-off place in its new half (a robot
penalised in the half-time frame itself stays off). At SET a robot the referee finds not in a legal kick-off
position is placed by hand at its team's defending kick-off place, outside the centre circle: a later rule (the
SPL's manual placement) that the 2006 text lacks, played by its spirit (a robot placed by hand gets no better
spot than it earned). No robot is set down within 0.3 m of another: a taken spot gives way to one nearer its own
goal, said in the call (station/match/placement.py has the places). Such a carry is one world command, all its
robots placed in one world frame (robot_placements.py): the officials' thread waits a world frame per command.
At the end one line is printed (`red 1 : 3 blue`) and, with `summary`, a JSON file written: the score, the
goals with time, team and scorer, the penalties by team and call, the team messages per team and the largest
(and broken down by half, state, sender and reason: message_tally.py), ball possession by team, the passes
each team tried and completed (game_passes.py: from the truth and the pass intents heard), the seed and the
settings.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import logging
import math
import re
import select
import socket
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from protocol.errors import ProtocolError
from protocol.gamecontroller import MAX_PLAYERS, TEAM_PORT_BASE
from protocol.messages import CommandResult, MatchState, TextLog, WorldTruth
from protocol.teammessage import TeamMessage, unpack_team_message
from station.link import PlayerLink
from station.match.deferred_interrupt import deferred_interrupt
from station.match.game_controller import COLOURS, EventKind, GameController, GameEvent, GameSettings
from station.match.game_passes import GamePasses
from station.match.gc_link import LOOPBACK_BROADCAST, GameControllerLink
from station.match.match_feed import FEED_INTERVAL, MatchFeed, RecordingStatus
from station.match.match_recording import MatchRecording, new_recording_directory, player_directory
from station.match.message_tally import MessageTally
from station.match.placement import Place, clear_place, hand_placement, kickoff_place, parking_place, return_place
from station.match.players_up import PLAYERS_UP_TIMEOUT, PlayersUp
from station.match.referee import MatchReferee, RefereeCall, tell_game, touches
from station.match.robot_placements import RobotPlacement, place_robots_args, read_answer
from station.match.rules import HALF, READY_TIME
from station.match.stop_together import stop_together
from station.match.team_ports import TeamPorts
from station.match.world_truth_link import world_truth_link
from station.player_process import LOOPBACK, DaemonProcess, PlayerProcess, WorldProcess, free_port
from station.recording import DEFAULT_DIRECTORY

log = logging.getLogger("station.match")

#: How each kind of team plays: the player daemon's options (issue 15).
TEAM_KINDS: dict[str, tuple[str, ...]] = {
    "cerberus": (),  # our planner, roles by auction, team messages, passing (issue 17)
    "cerberus-nopass": ("--passing", "off"),  # our planner with passing off (the bench's passing ablation)
    "fixed": ("--team-comm", "off"),  # our planner, roles by number, no team messages (the ablation)
    "baseline": ("--planner", "chaser", "--team-comm", "off"),  # four ball chasers, no roles, no messages
}
SETTLE_SPEED = 0.02  # m/s: in READY, robots slower than this for SETTLE_TIME are in place
SETTLE_TIME = 1.5  # s
READY_MIN = 5.0  # s of READY before the referee may call everyone in place
PLAYER_START_TIMEOUT = 300.0  # s, a player's dock must listen by then: on a cold numba cache it compiles its planner's
# and walk's kernels first (4 players on 2 busy cores: over 120 s, and the match failed to start; issue 15)
TRUTH_QUEUE = 4  # world frames kept for the officials; an older one is dropped and counted
WORLD_SILENCE = 60.0  # s of wall time without a world frame and not paused: the world is stuck, the match ends
STATUS_TIMEOUT = 5.0  # s the world may take to answer `status` (a paused world still answers)
FINISH_TIMEOUT = 120.0  # s the match's end waits for a recording stopped from the station to be finished
PLAYER_STOP_GRACE = 5.0  # s the players have, all together, from SIGTERM to their exit; then SIGKILL
MAX_RESTARTS = 5  # restarts of one player; after that its robot stays out (held limp) and the match goes on
DONE, REFUSED, LINK_FAULT = "done", "refused", "link fault"  # a world command's outcome (_command)
STATION_LISTENING = re.compile(r"station: http://(?P<host>[^:\s]+):(?P<port>\d+)")  # the station's first line


@dataclass(frozen=True)
class MatchConfig:
    """One match's settings (the CLI's options)."""

    red: str = "cerberus"  # TEAM_KINDS
    blue: str = "baseline"
    players: int = 4  # per team
    half: float = HALF  # s of game time
    seed: int = 0
    percepts: str = "camera"  # camera (each player's vision) or model (the sensor model's percepts)
    realtime: bool = False
    record: Path | None = None  # a directory for the world's, the officials' and every player's logs
    record_into: Path = DEFAULT_DIRECTORY  # where a recording started from the station goes (a new directory)
    summary: Path | None = None
    station_port: int | None = None  # the match station on this web port (the world, the officials, any player)
    red_team: int | None = None  # GameController team numbers; None: a free pair (team ports no other match uses)
    blue_team: int | None = None
    ready_time: float = READY_TIME  # s, READY at the longest
    quiet: bool = True  # the children's output not passed on

    def __post_init__(self) -> None:
        for colour in COLOURS:
            if getattr(self, colour) not in TEAM_KINDS:
                raise ValueError(f"--{colour} {getattr(self, colour)!r}: one of {', '.join(TEAM_KINDS)}")
        if not 1 <= self.players <= 4:
            raise ValueError(f"--players {self.players}: 1..4 a team")
        if self.percepts not in ("camera", "model"):
            raise ValueError(f"--percepts {self.percepts!r}: camera or model")
        teams = (self.red_team, self.blue_team)
        if (self.red_team is None) != (self.blue_team is None):
            raise ValueError("--red-team and --blue-team: give both, or neither (a free pair)")
        if self.red_team is not None and (self.red_team == self.blue_team or not all(0 <= n <= 254 for n in teams)):
            raise ValueError(f"--red-team {teams[0]} --blue-team {teams[1]}: two different numbers in 0..254")


@dataclass
class MatchResult:
    """What the match summary holds (written as JSON)."""

    score: dict[str, int]
    goals: list[dict[str, object]] = field(default_factory=list)
    penalties: dict[str, dict[str, int]] = field(default_factory=dict)  # colour -> call -> count
    calls: list[dict[str, object]] = field(default_factory=list)  # every referee call and GameController event
    team_messages: dict[str, int] = field(default_factory=dict)
    #: colour -> half -> total, by_state, by_sender, by_reason (message_tally.py): who spent the budget
    message_tally: dict[str, dict[str, dict[str, object]]] = field(default_factory=dict)
    largest_message: dict[str, int] = field(default_factory=dict)  # bytes
    possession: dict[str, float] = field(default_factory=dict)  # share of PLAYING time, by team
    crashes: dict[str, int] = field(default_factory=dict)  # "red 2" -> restarts
    role_changes: dict[str, int] = field(default_factory=dict)  # by team: roles claimed in team messages changed
    undecoded_messages: dict[str, int] = field(default_factory=dict)  # by team: team messages not ours
    passes: dict[str, dict[str, object]] = field(
        default_factory=dict
    )  # by team: announced, announced_completed, ... (game_passes.py)
    dropped_frames: int = 0  # world frames the officials did not judge (they fell behind)
    carries_stopped: int = 0  # carries (half time, SET) stopped at a link fault, the rest of the robots left
    seed: int = 0
    settings: dict[str, object] = field(default_factory=dict)
    game_time: float = 0.0  # s
    wall_time: float = 0.0  # s
    initial_wait: float = 0.0  # s of wall time INITIAL waited for every player to keep pace (players_up.py)

    def line(self) -> str:
        """The one result line: 'red 1 : 3 blue'."""
        return f"red {self.score['red']} : {self.score['blue']} blue"


class TeamEar:
    """Listens to both teams' team messages (the broadcast ports): `on_message(colour, size, message or None)`
    for each (None: it does not decode as ours)."""

    def __init__(self, ports: dict[str, int], on_message: Callable[[str, int, TeamMessage | None], None]) -> None:
        self._on_message = on_message
        self._sockets: dict[socket.socket, str] = {}
        for colour, port in ports.items():
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind((LOOPBACK_BROADCAST, port))
            self._sockets[sock] = colour
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="team-ear", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        for sock in self._sockets:
            sock.close()

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select(list(self._sockets), [], [], 0.1)
            for sock in ready:
                try:
                    data = sock.recv(65535)
                except OSError:
                    continue
                try:
                    message: TeamMessage | None = unpack_team_message(data)
                except ProtocolError:
                    message = None
                try:
                    self._on_message(self._sockets[sock], len(data), message)
                except Exception:  # noqa: BLE001  (the ear must live: one bad message is logged, not fatal)
                    log.exception("match: a team message could not be counted")


class Match:
    """One match: `run()` starts every process, plays both halves and stops them all (Ctrl-C too)."""

    def __init__(self, config: MatchConfig) -> None:
        self.config = config
        red_team, blue_team = config.red_team, config.blue_team
        #: the team ports held till the match ends (team_ports.py: a match started beside this one must not pick them)
        self._ports: TeamPorts | None = None
        if red_team is None or blue_team is None:
            self._ports = TeamPorts()
            red_team, blue_team = self._ports.numbers
        try:
            self.settings = GameSettings(
                red_team=red_team,
                blue_team=blue_team,
                players=config.players,
                half=config.half,
                ready_time=config.ready_time,
            )
            self.gc = GameController(self.settings)
        except BaseException:
            self.close()
            raise
        chosen = {"red_team": str(self.settings.red_team), "blue_team": str(self.settings.blue_team)}
        self.referee = MatchReferee()
        self.result = MatchResult(
            score={c: 0 for c in COLOURS},
            seed=config.seed,
            settings={**{k: str(v) for k, v in dataclasses.asdict(config).items()}, **chosen},
        )
        # The newest world frames, the oldest dropped (counted): officials judge the present, not a backlog.
        self._truths: collections.deque[WorldTruth] = collections.deque(maxlen=TRUTH_QUEUE)
        self._truth_ready = threading.Condition()
        #: the messages heard (team, message or None: undecoded), for the budget
        self._heard: collections.deque[tuple[str, TeamMessage | None]] = collections.deque()
        self.tally = MessageTally(COLOURS)  # the messages counted, broken down
        self._players: dict[tuple[str, int], PlayerProcess] = {}
        self._messages: collections.Counter[str] = collections.Counter()
        self._largest: dict[str, int] = {c: 0 for c in COLOURS}
        self._message_lock = threading.Lock()  # the TeamEar's thread and ours
        self._roles: dict[tuple[str, int], str] = {}  # the role each robot last claimed
        self._role_changes: collections.Counter[str] = collections.Counter()
        self._undecoded: collections.Counter[str] = collections.Counter()
        self._possession: collections.Counter[str] = collections.Counter()
        self.passes = GamePasses()  # the passes tried and completed, by team
        self._last_time: float | None = None
        self._events_handled = 0  # GameController events carried out
        self._moving_since = 0.0  # s, game time a robot last moved in READY
        self._ready_since = 0.0  # s, game time READY began
        self._last_poses: dict[tuple[str, int], tuple[float, float]] = {}
        # Where each robot stands now (m): this frame's truth, updated by each placement the officials made since
        # (no robot is set down on another); and the robots placed or released this frame (their truth is stale).
        self._poses: dict[tuple[str, int], tuple[float, float]] = {}
        self._moved: set[tuple[str, int]] = set()
        self._ball_at: tuple[float, float] | None = None  # m, where the officials put the ball this frame, if they did
        self.recording: MatchRecording | None = None  # --record's, or the station's (record_start, record_stop)
        # Recordings the station stopped, being closed on threads of their own (8 links and 8 recorders take
        # a while: the officials' loop must not miss the world's frames meanwhile).
        self._finishing: list[tuple[MatchRecording, threading.Thread]] = []
        self.world_silence = WORLD_SILENCE  # s (tests shorten it)
        # INITIAL lasts until every player keeps pace with the world (players_up.py), PLAYERS_UP_TIMEOUT at most.
        self.players_up = PlayersUp([(c, n) for c in COLOURS for n in range(1, config.players + 1)])
        self.players_up_timeout = PLAYERS_UP_TIMEOUT  # s of wall time (tests shorten it)
        self._initial_since: float | None = None  # monotonic s of the first world frame
        self.world: WorldProcess | None = None
        self.link: PlayerLink | None = None
        # The officials' station link: MatchState for the match station, and the station's recording commands.
        self.feed = MatchFeed(commands={"record_start": self._record_start, "record_stop": self._record_stop})
        self.world_station_port = 0  # the world's station link, once started
        self._feed_at = 0.0  # monotonic s of the last MatchState

    # --- the match --------------------------------------------------------------------------------------------

    def close(self) -> None:
        """Let the team ports go (run does at its end; a match made and never run should)."""
        if self._ports is not None:
            self._ports.close()

    def run(self, progress: Callable[[str], None] = print) -> MatchResult:
        """Play the match; every process started is stopped at the end, on an error and on Ctrl-C."""
        started = time.monotonic()
        stack: list[Callable[[], None]] = []
        try:
            self._start(stack, progress)
            self._play(progress)
        finally:
            # People press Ctrl-C twice, or once more as the match ends: a SIGINT now waits till every process is
            # stopped and the summary written (issue 15's review: it cut the stops short and left children).
            with deferred_interrupt():
                _unwind(stack)
                self.close()
                self.result.wall_time = time.monotonic() - started
                self._finish()
        return self.result

    def _start(self, stack: list[Callable[[], None]], progress: Callable[[str], None]) -> None:
        cfg = self.config
        world_port, station_port = free_port(), free_port()
        self.world_station_port = station_port
        gc_port, return_port = free_port(kind=socket.SOCK_DGRAM), free_port(kind=socket.SOCK_DGRAM)
        if cfg.record is not None:
            self.recording = MatchRecording(cfg.record, self._metadata(), players_record_themselves=True)
        stack.append(self._close_recording)  # --record's, or one the station started and did not stop
        world_args = [
            "--station-port",
            str(station_port),
            "--seed",
            str(cfg.seed),
            "--red",
            str(cfg.players),
            "--blue",
            str(cfg.players),
            "--red-team",
            str(self.settings.red_team),
            "--blue-team",
            str(self.settings.blue_team),
            "--percepts",
            cfg.percepts,
            "--wait-players",
            str(2 * cfg.players),
        ]
        if cfg.realtime:
            world_args.append("--realtime")
        self.world = WorldProcess(world_port, extra=world_args, quiet=cfg.quiet)
        with deferred_interrupt():  # a Ctrl-C inside Popen would leave a child we do not know (deferred_interrupt.py)
            self.world.start()
            stack.append(self.world.stop)
        self.world.wait_listening(60.0)
        progress(f"match: world on {LOOPBACK}:{self.world.port}; {2 * cfg.players} players starting")
        self._start_officials(stack, gc_port, return_port)
        stack.append(self._stop_players)  # before the first starts: a failure part way stops those started
        for colour in COLOURS:
            for number in range(1, cfg.players + 1):
                with deferred_interrupt():
                    self._players[(colour, number)] = self._player(colour, number, world_port, gc_port, return_port)
        for player in self._players.values():
            player.wait_listening(PLAYER_START_TIMEOUT)
        self._watch_world(stack, station_port)
        if cfg.station_port is not None:
            with deferred_interrupt():
                stack.append(self._start_station(cfg.station_port))

    def _start_officials(self, stack: list[Callable[[], None]], gc_port: int, return_port: int) -> None:
        """The team ear, the GameController's UDP link and the officials' feed (each stop pushed on `stack`)."""
        ear = TeamEar({c: TEAM_PORT_BASE + self.settings.team_number(c) for c in COLOURS}, self._heard_message)
        ear.start()
        stack.append(ear.stop)
        self.gc_link = GameControllerLink(host=LOOPBACK_BROADCAST, port=gc_port, return_port=return_port)
        self.gc_link.start()
        stack.append(self.gc_link.stop)
        self.gc_link.set_packet(self.gc.packet())
        self.feed.start()
        stack.append(self.feed.stop)

    def _watch_world(self, stack: list[Callable[[], None]], station_port: int) -> None:
        """The officials' link to the world's station port: its truth, every frame, queued for `_play`."""
        self.link = world_truth_link(station_port, self._queue_truth, "match", on_status=self.players_up.see)
        stack.append(self.link.stop)

    def _player(self, colour: str, number: int, world_port: int, gc_port: int, return_port: int) -> PlayerProcess:
        cfg = self.config
        body = (
            "--body",
            f"tcp://{LOOPBACK}:{world_port}",
            "--team",
            str(self.settings.team_number(colour)),
            "--number",
            str(number),
        )
        extra = [
            "--gc-host",
            LOOPBACK_BROADCAST,
            "--gc-port",
            str(gc_port),
            "--gc-return-port",
            str(return_port),
            "--seed",
            str(cfg.seed * 16 + COLOURS.index(colour) * 8 + number),
            *TEAM_KINDS[getattr(cfg, colour)],
        ]
        if cfg.record is not None:
            directory = player_directory(cfg.record, colour, number)
            directory.mkdir(parents=True, exist_ok=True)
            extra += ["--record", str(directory)]
        player = PlayerProcess(0, body=body, extra=extra, realtime=False, quiet=cfg.quiet, name=f"{colour}-{number}")
        return player.start()

    def _start_station(self, web_port: int) -> Callable[[], None]:
        """The match station on `web_port`: the world's station link and the officials' feed (which names the
        players' docks)."""
        argv = [sys.executable, "-m", "station", "--world", f"{LOOPBACK}:{self.world_station_port}"]
        argv += ["--match", f"{LOOPBACK}:{self.feed.port}", "--port", str(web_port)]
        # A DaemonProcess: its own session, SIGTERM when the match dies (no orphan), and reaped when stopped.
        station = DaemonProcess(argv, web_port, STATION_LISTENING, "station").start()
        return station.stop

    def _publish_feed(self, now: float) -> None:
        """The match as it stands, to the match station and into the world's log (every FEED_INTERVAL s)."""
        wall = time.monotonic()
        if wall - self._feed_at < FEED_INTERVAL:
            return
        self._feed_at = wall
        docks = self._docks()
        recording = self.recording
        if recording is not None:
            recording.follow(docks)  # a player restarted has a new dock
        state = self.feed.state(now, self.gc, self.result.calls, docks, self._restarts, self._recording_status())
        self.feed.publish(state)
        self._write(state)  # the match replay's game board and team table

    def _recording_status(self) -> RecordingStatus:
        """The recording in progress, else the one the station stopped that is still being finished."""
        if self.recording is not None:
            return RecordingStatus(str(self.recording.directory), False, self.recording.dropped)
        self._finishing = [(r, closer) for r, closer in self._finishing if closer.is_alive()]
        if self._finishing:
            recording = self._finishing[0][0]
            return RecordingStatus(str(recording.directory), True, recording.dropped)
        return RecordingStatus()

    def _docks(self) -> dict[tuple[str, int], str]:
        return {key: f"{LOOPBACK}:{p.port}" if p.port else "" for key, p in self._players.items()}

    # --- recording ----------------------------------------------------------------------------------------------

    def _metadata(self) -> dict[str, str]:
        return {"match": json.dumps(self.result.settings)}

    def _write(self, message: TextLog | WorldTruth | MatchState) -> None:
        if self.recording is not None:
            self.recording.write(message)

    def _record_start(self) -> tuple[str, Any]:
        """The station's record_start: a new recording under `record_into`, from now on (the feed's command)."""
        if self.recording is not None:
            return f"already recording into {self.recording.describe()}", {"directory": str(self.recording.directory)}
        directory = new_recording_directory(self.config.record_into)
        self.recording = MatchRecording(directory, self._metadata(), players_record_themselves=False)
        self.recording.follow(self._docks())
        self._record("match", "recording", f"started into {directory}", self.result.game_time, None, None, {})
        return f"recording into {self.recording.describe()}", {"directory": str(directory)}

    def _record_stop(self) -> tuple[str, Any]:
        """The station's record_stop: finish the recording it started (ValueError naming why not)."""
        recording = self.recording
        if recording is None:
            raise ValueError("not recording (record_start first)")
        if recording.by_players:
            raise ValueError(f"the recording into {recording.directory} was asked by --record: it runs to the end")
        self._record("match", "recording", f"stopped into {recording.directory}", self.result.game_time, None, None, {})
        self.recording = None
        # Closing every player's link and log takes a while: on a thread of its own, so that the officials
        # judge every frame meanwhile; the feed says "finishing" till it is done.
        closer = threading.Thread(target=self._finish_recording, args=(recording,), name="match-recording-close")
        closer.start()
        self._finishing.append((recording, closer))
        return f"finishing {recording.describe()}", {"directory": str(recording.directory)}

    @staticmethod
    def _finish_recording(recording: MatchRecording) -> None:
        try:
            recording.close()
        except Exception:  # noqa: BLE001  (a thread of its own: said in the log, the match goes on)
            log.exception("match: the recording into %s could not be finished", recording.directory)

    def _close_recording(self) -> None:
        """At the match's end: the recording in progress closed, and those being finished waited for."""
        recording, self.recording = self.recording, None
        if recording is not None:
            recording.close()
        for stopped, closer in self._finishing:
            closer.join(FINISH_TIMEOUT)
            if closer.is_alive():
                log.warning("match: the recording into %s is still being finished", stopped.directory)
        self._finishing = []

    def _restarts(self, colour: str, number: int) -> int:
        return self.result.crashes.get(f"{colour} {number}", 0)

    def _stop_players(self) -> None:
        """Every player stopped all together, SIGKILL after PLAYER_STOP_GRACE s (stop_together.py)."""
        stop_together(list(self._players.values()), PLAYER_STOP_GRACE)

    def _play(self, progress: Callable[[str], None]) -> None:
        last_progress = 0.0
        heard_world = time.monotonic()
        paused = False  # the world said so at the last look (a silence ago), and sent no frame since
        while self.gc.state != "FINISHED":
            truth = self._next_truth(timeout=FEED_INTERVAL)
            if truth is None:  # a paused world (a freeze frame): the station is still answered and fed
                self.feed.answer()
                self._publish_feed(self.result.game_time)
                self._check_processes()
                if time.monotonic() - heard_world > self.world_silence:
                    paused = self._check_paused(was_paused=paused)
                    heard_world = time.monotonic()  # asked again after another silence
                continue
            heard_world = time.monotonic()
            paused = False
            if self.gc.state == "INITIAL":
                self._start_when_up(truth)
            self._frame(truth)
            self._check_processes()
            self._publish_feed(truth.time)
            if truth.time - last_progress >= 30.0:
                last_progress = truth.time
                half = "first" if self.gc.first_half else "second"
                progress(f"match: {truth.time:6.1f} s, {half} half, {self.gc.state}, {self.gc.score_text()}")

    def _start_when_up(self, truth: WorldTruth) -> None:
        """INITIAL -> READY once every player keeps pace with the world (else READY, SET and PLAYING ran by while
        players still compiling let their robots stand: issue 15), or after players_up_timeout s of wall time
        (a call names the players still lagging)."""
        now = time.monotonic()
        if self._initial_since is None:
            self._initial_since = now
        waited = now - self._initial_since
        if not self.players_up.up:
            if waited < self.players_up_timeout:
                return
            lagging = ", ".join(f"{name} ({why})" for name, why in self.players_up.lagging.items())
            text = f"not every player keeps pace after {waited:.0f} s (lagging: {lagging}): the game starts anyway"
            self._record("match", "players_not_up", text, truth.time, None, None, {})
        self.result.initial_wait = round(waited, 1)
        self.gc.start(truth.time)

    def _frame(self, truth: WorldTruth) -> None:
        """One frame of the world: clocks, the referee's calls carried out, the packet, the statistics."""
        self._see(truth)
        self.gc.update(truth.time)
        with self._message_lock:
            heard, self._heard = self._heard, collections.deque()
        for colour, message in heard:  # the messages heard since the last frame, against the budget, at its time
            self.tally.count(colour, self.gc.first_half, self.gc.state, message)
            self.gc.count_message(colour, truth.time)
        for call in self.referee.judge(truth, self.gc):
            self._on_call(call, truth)
        self._carry_out_events(truth)
        if self.gc.state == "READY":  # after the events: a READY begun this frame has its own clocks
            self._check_in_place(truth)
            self._carry_out_events(truth)  # its SET
        self.gc_link.set_packet(self.gc.packet())
        if self.gc.state == "PLAYING":
            self.passes.judge(truth)
        else:
            self.passes.drop("play stopped")
        if self.gc.state == "PLAYING" and self._last_time is not None:
            holder = self._ball_holder(truth)
            if holder is not None:
                self._possession[holder] += truth.time - self._last_time
        self._last_time = truth.time
        self._write(truth)
        self.result.game_time = truth.time

    # --- carrying out ------------------------------------------------------------------------------------------

    def _see(self, truth: WorldTruth) -> None:
        """A new frame: every robot stands where its truth says, and none was moved in it yet."""
        self._poses = {(r.colour, r.number): (r.pose.x, r.pose.y) for r in truth.robots}
        self._moved = set()
        self._ball_at = None

    def _on_call(self, call: RefereeCall, truth: WorldTruth) -> None:
        self._record("referee", call.kind, call.reason, call.time, call.colour, call.number, call.evidence)
        if call.kind == "goal" or call.ball is not None:
            self.passes.drop(call.kind)  # the ball is put back: no pass on its way arrives
        changed = tell_game(self.gc, call)
        if call.kind == "goal" and changed:
            scorer = call.evidence.get("last_touch")
            goal = {"time": round(call.time, 2), "team": call.colour, "scorer": " ".join(map(str, scorer or ()))}
            self.result.goals.append(goal)
        elif call.kind == "penalty":
            assert call.colour is not None and call.number is not None and call.call is not None
            counts = self.result.penalties.setdefault(call.colour, {})
            counts[call.call.value] = counts.get(call.call.value, 0) + 1
            self._take_off(call.colour, call.number)
        elif call.ball is not None:  # ball out, a kick-off goal refused, the game stuck
            self._command("place_ball", x=call.ball[0], y=call.ball[1])

    def _carry_out_events(self, truth: WorldTruth) -> None:
        """The GameController's events not carried out yet (the clocks' and the calls' alike)."""
        for event in self.gc.events[self._events_handled :]:
            self._on_event(event, truth)
        self._events_handled = len(self.gc.events)

    def _on_event(self, event: GameEvent, truth: WorldTruth) -> None:
        self._record("gamecontroller", event.kind, event.text, event.time, event.colour, event.number, {})
        if event.kind in (EventKind.RELEASED, EventKind.RELEASED_AT_HALF_TIME):
            assert event.colour is not None and event.number is not None
            if self.gc.penalty(event.colour, event.number) is not None:
                pass  # penalised again in this frame (the referee judged before these events): it stays off
            elif event.kind == EventKind.RELEASED_AT_HALF_TIME:  # the half-time carry that follows places it
                self._command("release", colour=event.colour, number=event.number)
            else:
                self._put_back(event.colour, event.number, truth)
        elif event.kind == EventKind.HALF_TIME:
            self._change_ends(truth)
        elif event.kind == EventKind.SET:
            self._place_illegal(truth)
        elif event.kind == EventKind.READY:  # a half begins, or after a goal
            if self._ball_at != (0.0, 0.0):  # not there yet (the half-time carry puts it there)
                self._command("place_ball", x=0.0, y=0.0)
            self._moving_since = self._ready_since = event.time
            self._last_poses.clear()  # where the robots stood in an earlier READY says nothing of their speed now

    def _in_play(self, colour: str, number: int) -> bool:
        """Whether robot `colour` `number` is in play: not penalised, and its player not out for good."""
        return self.gc.penalty(colour, number) is None and self._restarts(colour, number) < MAX_RESTARTS

    def _take_off(self, colour: str, number: int, mode: str = "stand") -> None:
        """Carry a robot off the field to its parking place and hold it there (`mode`: stand, or limp)."""
        self._place(colour, number, parking_place(colour, number, self.gc.first_half))
        self._command("hold", colour=colour, number=number, mode=mode)

    def _put_back(self, colour: str, number: int, truth: WorldTruth) -> None:
        spot = return_place(colour, self.gc.first_half, truth.ball[1])
        free = clear_place(spot, colour, self.gc.first_half, self._others(colour, number))
        self._place(colour, number, spot if free is None else free)  # none free: the rules' spot, as before
        self._command("release", colour=colour, number=number)

    def _change_ends(self, truth: WorldTruth) -> None:
        """Half time: the teams change ends, and the officials carry every robot in play to its kick-off place in
        its new half, and the ball to the centre spot, in one world frame. A penalty is over at half time (the
        GameController released it, and the runner sent the release): that robot is carried too; one penalised
        in the half-time frame itself (the referee judged it before this carry) serves its penalty in the second
        half, off the field. A carry not plain (a fallback spot, a refusal) is a `carried` call."""
        robots = [(r.colour, r.number) for r in truth.robots if self._in_play(r.colour, r.number)]
        outcomes = self._carry(
            robots, lambda c, n: kickoff_place(c, n, self.gc.first_half, self.gc.kicking), truth, ball=(0.0, 0.0)
        )
        for (colour, number), (plain, text) in outcomes.items():
            if not plain:
                self._record("referee", "carried", f"{colour} {number} {text}", truth.time, colour, number, {})

    def _place_illegal(self, truth: WorldTruth) -> None:
        """SET: each robot the referee calls not legally placed (MatchReferee.judge_kick_off) is placed by hand at
        its team's defending kick-off place (placement.hand_placement: a later rule, the SPL's manual placement,
        which the 2006 text lacks), its `placed` call saying why and where it went. A robot out for good is not
        judged, nor one placed or released this frame: this frame's truth shows it where it was."""
        out = {key for key in self._poses if self._restarts(*key) >= MAX_RESTARTS}
        calls = self.referee.judge_kick_off(truth, self.gc, skip=self._moved | out)
        robots = [(call.colour, call.number) for call in calls if call.colour is not None and call.number is not None]
        outcomes = self._carry(robots, lambda c, n: hand_placement(c, n, self.gc.first_half), truth)
        for call, (colour, number) in zip(calls, robots):
            text = outcomes.get((colour, number), (False, "not placed: the carry stopped"))[1]
            reason = f"{colour} {number} {call.reason}: {text}"
            self._record("referee", call.kind, reason, call.time, colour, number, call.evidence)

    def _carry(
        self,
        robots: list[tuple[str, int]],
        spot: Callable[[str, int], Place],
        truth: WorldTruth,
        ball: tuple[float, float] | None = None,
    ) -> dict[tuple[str, int], tuple[bool, str]]:
        """Carry `robots` to their `spot`s, and the ball to `ball` if given, in one world frame (the world's
        place_robots). A robot goes to its spot, or to a fallback if another robot stands, or is set down, within
        placement.CLEARANCE of it (the robots carried are lifted together: where they stood is free); with no
        free spot near, it is parked off the field. Each robot's outcome: (plain: set down at its spot, what
        happened). A placement the world refuses leaves that robot where it stood (the others are placed); a link
        fault stops the carry (each costs up to 2 x 5 s: the officials' thread must not stall), a
        `carry_stopped` call, counted."""
        carried = set(robots)
        taken = [pose for key, pose in self._poses.items() if key not in carried]
        placements: list[RobotPlacement] = []
        outcomes: dict[tuple[str, int], tuple[bool, str]] = {}
        for colour, number in robots:
            target = spot(colour, number)
            free = clear_place(target, colour, self.gc.first_half, taken)
            if free is None:
                free = parking_place(colour, number, self.gc.first_half)
                outcomes[(colour, number)] = (False, f"not placed: no free spot near {_where(target)}, parked")
            elif free == target:
                outcomes[(colour, number)] = (True, f"placed at {_where(target)}")
            else:
                outcomes[(colour, number)] = (False, f"placed at {_where(free)}: its spot {_where(target)} was taken")
            taken.append((free[0], free[1]))
            placements.append(RobotPlacement(colour, number, free))
        if not placements and ball is None:
            return outcomes
        outcome, refused = self._place_robots(placements, ball)
        if outcome == LINK_FAULT:
            return self._stop_carry(robots, truth)
        for placement in placements:
            key = (placement.colour, placement.number)
            if outcome == REFUSED or key in refused:
                why = refused.get(key, "the world refused the carry")
                outcomes[key] = (False, f"not placed at {_where(placement.place)}: {why}; left where it stood")
        return outcomes

    def _stop_carry(self, robots: list[tuple[str, int]], truth: WorldTruth) -> dict[tuple[str, int], tuple[bool, str]]:
        """A link fault while carrying `robots`: the carry stops, none of them carried (counted, a call, logged)."""
        self.result.carries_stopped += 1
        names = ", ".join(f"{colour} {number}" for colour, number in robots)
        text = f"carrying {names}: a link fault; the carry stops, the robots stay where they stood"
        log.warning("match: %s", text)
        self._record("match", "carry_stopped", text, truth.time, None, None, {})
        return {key: (False, "not placed: a link fault stopped the carry") for key in robots}

    def _others(self, colour: str, number: int) -> list[tuple[float, float]]:
        """Where every robot but `colour` `number` stands now (m): this frame's truth and the placements since."""
        return [pose for key, pose in self._poses.items() if key != (colour, number)]

    def _place(self, colour: str, number: int, place: Place) -> str:
        """Put robot `colour` `number` at `place` (world frame), standing: the world's place_robot; its outcome
        (DONE, REFUSED, LINK_FAULT). Done, the robot stands there now, and was moved this frame."""
        x, y, theta = place
        outcome = self._command("place_robot", colour=colour, number=number, x=x, y=y, theta=theta)
        if outcome == DONE:
            self._placed(colour, number, place)
        return outcome

    def _place_robots(
        self, placements: list[RobotPlacement], ball: tuple[float, float] | None
    ) -> tuple[str, dict[tuple[str, int], str]]:
        """Set `placements` down and the ball at `ball` (if given) in one world frame: the world's place_robots.
        Its outcome (DONE: some or all placed, REFUSED: none, LINK_FAULT) and the robots it refused, with why.
        Those placed stand there now, and were moved this frame."""
        outcome, result = self._ask("place_robots", **place_robots_args(placements, ball))
        if outcome != DONE or result is None:
            return outcome, {}
        try:
            answer = read_answer(placements, result.value)
        except ValueError as exc:  # the world's answer unread: what it placed is unknown, as at a refusal
            self._record("match", "command_failed", str(exc), self.result.game_time, None, None, {})
            return REFUSED, {}
        for placement in answer.placed:
            self._placed(placement.colour, placement.number, placement.place)
        for (colour, number), why in answer.refused.items():  # said and counted: a call of its own
            self._record(
                "match",
                "placement_refused",
                f"place_robots {colour} {number}: {why}",
                self.result.game_time,
                colour,
                number,
                {},
            )
        if answer.ball == "placed":
            self._ball_at = ball
        return DONE, answer.refused

    def _placed(self, colour: str, number: int, place: Place) -> None:
        """Robot `colour` `number` was set down at `place`: it stands there now, moved this frame."""
        self._poses[(colour, number)] = (place[0], place[1])
        self._moved.add((colour, number))

    def _check_in_place(self, truth: WorldTruth) -> None:
        """READY ends early once every robot has stood still for SETTLE_TIME (all walked to their places)."""
        dt = truth.time - (self._last_time if self._last_time is not None else truth.time)
        moving = False
        for robot in truth.robots:
            key = (robot.colour, robot.number)
            before = self._last_poses.get(key)
            self._last_poses[key] = (robot.pose.x, robot.pose.y)
            if self.gc.penalty(robot.colour, robot.number) is not None or before is None or dt <= 0:
                continue
            if math.dist(before, (robot.pose.x, robot.pose.y)) / dt > SETTLE_SPEED:
                moving = True
        if moving:
            self._moving_since = truth.time
        if truth.time - self._moving_since >= SETTLE_TIME and truth.time - self._ready_since >= READY_MIN:
            self.gc.all_in_place(truth.time)

    def _command(self, name: str, **args: object) -> str:
        """Send a command to the world (`_ask`); its outcome: DONE, REFUSED or LINK_FAULT."""
        return self._ask(name, **args)[0]

    def _ask(self, name: str, **args: object) -> tuple[str, CommandResult | None]:
        """Send a command to the world; tried twice, and a failure is a call in the summary (the match goes on).
        The outcome, DONE, REFUSED (the world's answer) or LINK_FAULT (no answer, twice), and the world's result
        when it answered."""
        assert self.link is not None
        why, outcome, result = "", LINK_FAULT, None
        for _ in range(2):
            try:
                result = self.link.command(name, dict(args), timeout=5.0)
            except Exception as exc:  # noqa: BLE001  (a link fault is reported like a refusal)
                why = f"failed: {exc}"
                continue
            if result.ok:
                return DONE, result
            why, outcome = f"refused: {result.text}", REFUSED
            break  # a refusal is the world's answer: asking again gives the same
        colour, number = args.get("colour"), args.get("number")
        self._record(
            "match",
            "command_failed",
            f"world command {name} {args} {why}",
            self.result.game_time,
            colour if isinstance(colour, str) else None,
            number if isinstance(number, int) else None,
            {},
        )
        return outcome, result

    # --- watching ------------------------------------------------------------------------------------------

    def _queue_truth(self, message: object) -> None:
        assert isinstance(message, WorldTruth)
        with self._truth_ready:
            if len(self._truths) == self._truths.maxlen:
                self.result.dropped_frames += 1  # the officials fell behind: counted, in the summary
            self._truths.append(message)
            self._truth_ready.notify()

    def _next_truth(self, timeout: float) -> WorldTruth | None:
        with self._truth_ready:
            if not self._truths:
                self._truth_ready.wait(timeout)
            return self._truths.popleft() if self._truths else None

    def _heard_message(self, colour: str, size: int, message: TeamMessage | None) -> None:
        with self._message_lock:
            self._messages[colour] += 1
            self._largest[colour] = max(self._largest[colour], size)
            if message is None:
                self._undecoded[colour] += 1
            else:
                self.passes.heard(colour, message, self.result.game_time)  # a bad number is refused there, counted
                if 1 <= message.number <= MAX_PLAYERS:  # keyed by number: a bad one must not grow the maps
                    before = self._roles.get((colour, message.number))
                    if before is not None and before != message.role:
                        self._role_changes[colour] += 1
                    self._roles[(colour, message.number)] = message.role
                    self.feed.heard(colour, message)
            self._heard.append((colour, message))  # counted against the budget on the officials' thread (_frame)

    def _ball_holder(self, truth: WorldTruth) -> str | None:
        """The team of the robot touching the ball now, if one team's does."""
        ball = (truth.ball[0], truth.ball[1])
        teams = {r.colour for r in truth.robots if touches(r.pose, ball)}
        return teams.pop() if len(teams) == 1 else None

    def _check_paused(self, was_paused: bool) -> bool:
        """No world frame for `world_silence` s: whether a station paused the world (it says so in `status`).
        Not paused: RuntimeError, the world is stuck; unless it was paused at the last look (`was_paused`): then
        it was resumed since, maybe a moment ago, and has had less than a silence to send its next frame."""
        assert self.link is not None
        stuck = f"match: no world frame for {self.world_silence:g} s"
        try:
            result = self.link.command("status", {}, timeout=STATUS_TIMEOUT)
        except Exception as exc:  # noqa: BLE001  (any link fault: the world cannot say it is paused)
            raise RuntimeError(f"{stuck} and no answer to status ({exc}): the world is stuck") from exc
        paused = result.ok and isinstance(result.value, dict) and result.value.get("paused") is True
        if not paused and not was_paused:
            raise RuntimeError(f"{stuck} and not paused ({result.text}): the world is stuck")
        return paused

    def _check_processes(self) -> None:
        """A player that exited is restarted (a robot rebooted in a game) and counted; the world must live."""
        if self.world is not None and self.world.returncode is not None:
            raise RuntimeError(f"match: the world exited with code {self.world.returncode}")
        for key, player in list(self._players.items()):
            if player.returncode is None:
                continue
            name = f"{key[0]} {key[1]}"
            if self.result.crashes.get(name, 0) >= MAX_RESTARTS:
                continue  # out for good (held limp when it last failed)
            self.result.crashes[name] = self.result.crashes.get(name, 0) + 1
            if self.result.crashes[name] == MAX_RESTARTS:
                text = f"player {name} exited {MAX_RESTARTS} times (code {player.returncode}); its robot stays out"
                self._record("match", "crash", text, self.result.game_time, key[0], key[1], {})
                self._take_off(key[0], key[1], mode="limp")  # carried off the field, not left limp where it fell
                self.players_up.drop(key)  # never claimed again: INITIAL must not wait for it
                continue
            log.warning("match: player %s exited with code %s; restarting it", name, player.returncode)
            self._record(
                "match",
                "crash",
                f"player {name} exited with code {player.returncode}; restarted",
                self.result.game_time,
                key[0],
                key[1],
                {},
            )
            with deferred_interrupt():
                player.restart()

    def _record(
        self, source: str, kind: str, text: str, t: float, colour: str | None, number: int | None, evidence: dict
    ) -> None:
        entry = {"time": round(t, 3), "source": source, "kind": kind, "text": text}
        if colour is not None:
            entry["robot" if number is not None else "team"] = f"{colour} {number}" if number is not None else colour
        if evidence:
            entry["evidence"] = {k: v for k, v in evidence.items()}
        self.result.calls.append(entry)
        log.info("match %7.2f s: %s %s: %s", t, source, kind, text)
        self._write(TextLog(t, "INFO", f"match.{source}", f"{kind}: {text}"))

    def _finish(self) -> None:
        self.result.score = {c: self.gc.score(c) for c in COLOURS}
        with self._message_lock:
            self.result.team_messages = {c: self._messages[c] for c in COLOURS}
            self.result.largest_message = dict(self._largest)
            self.result.role_changes = {c: self._role_changes[c] for c in COLOURS}
            self.result.undecoded_messages = {c: self._undecoded[c] for c in COLOURS}
        self.result.message_tally = self.tally.summary()  # the officials' thread's, as _frame
        self.result.passes = self.passes.summary()
        played = sum(self._possession.values())
        self.result.possession = {c: (self._possession[c] / played if played else 0.0) for c in COLOURS}
        if self.result.dropped_frames:
            log.warning("match: the officials missed %d world frames (they fell behind)", self.result.dropped_frames)
        if self.config.summary is not None:
            self.config.summary.write_text(json.dumps(dataclasses.asdict(self.result), indent=2, default=str))


def _unwind(stack: list[Callable[[], None]]) -> None:
    """Every stop of `stack`, the last pushed first, each even if one before failed; a KeyboardInterrupt (or any
    BaseException) of one is raised again once all have run, an error is logged."""
    interrupted: BaseException | None = None
    for stop in reversed(stack):
        try:
            stop()
        except Exception as exc:  # noqa: BLE001  (stopping the rest matters more)
            log.warning("match: stopping: %s", exc)
        except BaseException as exc:  # noqa: BLE001  (the rest first: then it goes on)
            interrupted = interrupted or exc
    if interrupted is not None:
        raise interrupted


def _where(place: Place) -> str:
    """A place as the calls say it: '(x, y)' in m, world frame."""
    return f"({place[0]:.2f}, {place[1]:.2f})"
