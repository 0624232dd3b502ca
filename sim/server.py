"""The world server of `cerberus-sim`: one Arena, a body link per robot, and a station link.

**Body links** (protocol/body_link.py). A player connects, shakes hands (role "body", the token beyond
loopback) and claims a robot by its GameController team number and player number; the world maps team
numbers to colours (`red_team`, `blue_team`). A robot already claimed, an unknown one, a wrong version or a
malformed claim is refused with an Error naming why (counted). Each camera frame the world sends every
claimed robot its BodyFrame and takes its BodyTargets back.

**One frame in flight.** A link is sent frame n only if its player answered the last frame it was sent (or
has just claimed); otherwise frame n is dropped for that robot (counted), so a player that falls behind
reads the newest frame when it is ready, never a queue of old ones.

**Pipelined lockstep** (`pipeline`, the default). The world makes frame n+1 (physics, the cameras, sensing,
encoding) while its players think about frame n, then waits for their answers to n and sends n+1: the targets
answering frame n start at frame n+1 (a frame, 33 ms, later than in the exact lockstep; a robot's own latency),
and the world's work and its players' overlap. It stays lockstep: the same seed and the same players give the
same world, byte for byte. A robot a station places does not execute its player's answers to frames from before
the move, however late they come (a placement drops a robot's targets, as in the exact lockstep). A link whose
player was late on its last frame gets no frame prepared ahead (it would likely be dropped, a render for nothing):
its next frame is prepared when it is sent. Without `pipeline` (exact
lockstep) the answers to frame n are written before the world advances: they start at frame n, and the world and
its players take turns.

**Lockstep.** A frame advances once every connected player has answered the frame it was sent, or
`step_timeout` s of wall time after the frame was sent: a late player's robot keeps executing its last
targets (the arena holds the last row), and the lateness is counted per robot (WorldStatus on the station
link, and `summary()` at exit). A player late LATE_RUN frames in a row is not waited for (counted) until it
answers its frame, so a silent player slows the world for a few timeouts, not forever. Before the world
starts it waits until `wait_players` robots are claimed (so that a match starts with everyone, the same way
at the same seed); once started it never waits for a player that is not connected: with none connected it
runs on at real time (nothing to wait for, and no core spent racing ahead). `realtime` paces every frame to
the wall clock and waits for nobody: a player that falls behind loses frames.

**Faults.** A link that closes (the player stopped, crashed or was killed) leaves its robot held, standing
or limp (`on_disconnect`); the world goes on, and a player claiming it again drives it. A frame above
the body link's MAX_FRAME, one that does not decode, a message other than BodyTargets, or targets the arena
refuses (wrong shape, not finite) close that link with an Error naming why (counted per robot as
`refused`). What a player sends costs the world at most one frame's bytes and one answer per link, and at
most MAX_LINKS links are served at once, of which at most MAX_OPENING before their claim, MAX_OPENING_PER_HOST
from one host (but the world's own address, where local players come from): peers that never claim cannot
take the places of claimed players, nor a remote one those of players elsewhere (refused "busy", counted;
a player tries again). Refusals and failed openings are counted in WorldStatus and logged the 1st, 2nd, 4th... time.

**Tokens.** The station link has a token of its own (`station_token`), needed beyond loopback and never the
players' (`token`): a player does not get the truth or the referee's powers.

**The station link** (the dock's protocol, protocol/station_server.py): WorldTruth every frame and
WorldStatus about once a second, by subscription; the commands place_ball, place_robot, place_robots (several
robots and the ball in one frame: `_place_robots`), hold and release (what a referee and a GameController do),
status, and pause, resume and step (a coach's freeze frame). A robot a station holds ignores its player's
targets (its player still gets its frames and its answers still count) until it is released.

**Pause.** A paused world sends no frames: its players wait in their body's read (their docks and consoles
still answer), the simulated time stands still, and so do the officials' clocks, which run on the world's
truth. Commands are still served (a ball placed while paused is where it shows at the next frame). `step`
advances one camera frame in lockstep, as a running world would, and pauses again.

PyBullet is used by one thread only: the world's (`run`). The links' threads touch the links alone.
"""

from __future__ import annotations

import logging
import math
import socket
import statistics
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from protocol.body_link import (
    BODY_LINK_VERSION,
    CLAIM_TIMEOUT,
    HELLO_TIMEOUT,
    MAX_FRAME,
    PERCEPTS_MODES,
    ROLE,
    BodyFrame,
    BodyTargets,
    Claim,
    Claimed,
    RobotLink,
    WorldStatus,
)
from protocol.command_table import CommandTable
from protocol.errors import ProtocolError, clip, quote
from protocol.framing import Connection, ConnectionClosed, Outgoing, fault_code
from protocol.messages import Error, Welcome, WorldTruth
from protocol.robot import CAMERA_FPS
from protocol.schema import PROTOCOL_VERSION
from protocol.station_server import StationServer
from protocol.tcp_server import REFUSAL_LINGER, Outbox, TcpServer, is_loopback
from protocol.throttle import worth_logging
from sim.arena import Arena, RobotId, check_pose
from sim.stage_times import StageTimes

log = logging.getLogger("sim.server")

STEP_TIMEOUT = 1.0  # s of wall time the world waits for a player's answer before moving on
MAX_LINKS = 16  # body links served at once (8 robots, and room for claims refused while they are taken)
MAX_OPENING = 8  # body links served before their claim (a match's 8 players starting at once): 8 claimed + 8
MAX_OPENING_PER_HOST = 2  # of those, from one host other than the world's own address (its local players')
LATE_RUN = 3  # lockstep frames in a row a player may be late before the world stops waiting for it
FAREWELL_S = 1.0  # s a closing link has to send its Error, and the player to read it
STATUS_INTERVAL = 1.0  # s of wall time between WorldStatus messages
HOLD_MODES = ("stand", "limp")
PLACEMENT_KEYS = ("colour", "number", "x", "y", "theta", "roll")  # of a place_robots entry: the first 4 required
MAX_PLACEMENTS = 16  # in one place_robots: twice the robots a match has (a batch's cost is bounded)
FRAME_PERIOD = 1.0 / CAMERA_FPS  # s, simulated, between camera frames
WORLD_STREAMS = (WorldTruth.TYPE, WorldStatus.TYPE)
STEP_SAMPLES = 64  # frames the median step time is taken over
PAUSED_POLL = 0.02  # s of wall time a paused world sleeps between looks at its stations' commands
MAX_STEPS = 30  # frames a paused world may be asked to step ahead at once (one second of play)
MAX_BEHIND = 1.0  # s a paced world may fall behind the wall clock and make up for; beyond, its pace starts anew
#: s of wall time the world waits, after posting a frame, for the links' writers to put it on the wire: idle, it
#: leaves them the interpreter, instead of their contending for it with its next frame's physics (CPU for both,
#: and the frame late by a switch interval); a slow peer costs the world this much at most per frame.
HANDOFF_S = 0.002


@dataclass(frozen=True)
class WorldOptions:
    """How the world serves its robots (`cerberus-sim`'s options but the arena's own)."""

    host: str = "127.0.0.1"  # where the body and station links listen (beyond loopback needs a token)
    port: int = 0  # body links (0: a free port)
    station_port: int = 0  # the station link (0: a free port)
    token: str | None = None  # what players must present on the body link
    station_token: str | None = None  # what stations must present on the station link (never `token`)
    percepts: str = "camera"  # PERCEPTS_MODES
    realtime: bool = False  # pace frames to the wall clock
    step_timeout: float = STEP_TIMEOUT  # s of wall time, lockstep
    on_disconnect: str = "stand"  # HOLD_MODES: what a robot does when its player's link closes
    red_team: int = 1  # GameController team number of the red robots
    blue_team: int = 2  # of the blue robots
    wait_players: int = 1  # claims before the world starts (0: start at once; at most the robots placed)
    pipeline: bool = True  # the next frame made while the players think (their targets start a frame later)

    def __post_init__(self) -> None:
        if not is_loopback(self.host) and not (self.token and self.station_token):
            raise ValueError(
                f"beyond loopback ({self.host}) the body link needs a token (--token) and the station link "
                "one of its own (--station-token)"
            )
        if self.token and self.station_token == self.token:
            raise ValueError(
                "the station token is the players' token: a player could then read the truth and move robots; "
                "give the station link a token of its own"
            )
        if self.percepts not in PERCEPTS_MODES:
            raise ValueError(f"percepts: one of {PERCEPTS_MODES}, not {self.percepts!r}")
        if self.on_disconnect not in HOLD_MODES:
            raise ValueError(f"on_disconnect: one of {HOLD_MODES}, not {self.on_disconnect!r}")
        if not (math.isfinite(self.step_timeout) and 0 < self.step_timeout <= 60):
            raise ValueError(f"step_timeout: s in (0, 60], not {self.step_timeout!r}")
        for name in ("red_team", "blue_team"):
            if not 0 <= getattr(self, name) <= 254:
                raise ValueError(f"{name}: a team number in 0..254, not {getattr(self, name)!r}")
        if self.red_team == self.blue_team:
            raise ValueError(f"red_team and blue_team are both {self.red_team}: a claim could not tell them apart")
        if not 0 <= self.wait_players <= 8:
            raise ValueError(f"wait_players: 0..8, not {self.wait_players!r}")


@dataclass
class RobotStats:
    """What one robot's links did, over the world's life (RobotLink counts it)."""

    claims: int = 0
    frames: int = 0
    answered: int = 0
    late: int = 0
    dropped: int = 0  # frames not sent: its player had not answered the one before
    prepared_unsent: int = 0  # of those, frames prepared ahead all the same (pipelined): a render for nothing
    not_waited: int = 0  # lockstep frames not waited for (its player late LATE_RUN frames in a row)
    dropped_closed: int = 0  # frames dropped unsent by the outbox of links that are closed now
    refused: int = 0
    #: ms from a frame's sending to its answer (the link both ways and the player's own time), latest frames
    replies: deque[float] = field(default_factory=lambda: deque(maxlen=STEP_SAMPLES))


class _Refusal(Exception):
    """A claim the world refuses: the Error's code and text."""

    def __init__(self, code: str, text: str) -> None:
        super().__init__(text)
        self.code, self.text = code, text


def _outgoing_bytes(out: Outgoing) -> int:
    return len(out.body)


@dataclass(frozen=True)
class _Exchange:
    """A frame sent and the answers to come: who was claimed then, who was sent it, who is waited for, until when
    (perf_counter s), and whether the world keeps the wall clock's pace instead of waiting."""

    frame: int
    links: list[BodyLink]
    sent: list[BodyLink]
    waited: list[BodyLink]
    deadline: float
    paced: bool


@dataclass(eq=False)
class BodyLink:
    """One player's link to its robot, from the claim to the close."""

    robot: RobotId
    team: int  # the GameController team number it was claimed by
    conn: Connection
    address: str
    #: What waits to be sent: one frame at most (an older one not yet sent is dropped), and Errors.
    outbox: Outbox[Outgoing] = field(default_factory=lambda: Outbox(1, _outgoing_bytes))
    answer: BodyTargets | None = None  # the latest answer not yet used (guarded by the server's condition)
    #: The frame posted and not yet answered, and when (perf_counter s); None: the next frame may go (guarded
    #: likewise).
    in_flight: tuple[int, float] | None = None
    late_run: int = 0  # lockstep frames in a row it was waited for in vain (guarded likewise)
    #: Its player had not answered the last frame it was sent when that frame's exchange ended (the world's
    #: thread): its next frame is not prepared ahead, as it would likely be dropped.
    was_late: bool = False
    closed: bool = False  # its reader has ended (guarded by the server's condition)


class WorldServer:
    """An Arena served to players over body links and to stations over the station link (module docstring)."""

    def __init__(self, arena: Arena, options: WorldOptions = WorldOptions()) -> None:
        """Nothing listens before `start()`; `run()` then steps the world until told to stop."""
        if options.percepts == "camera" and not arena.config.camera:
            raise ValueError("percepts 'camera' needs an arena with cameras (ArenaConfig.camera)")
        if options.wait_players > len(arena.robots):
            raise ValueError(
                f"wait_players: {options.wait_players} claims asked for, but the world has "
                f"{len(arena.robots)} robots: it would never start"
            )
        self.arena, self.options = arena, options
        self.colours = {options.red_team: "red", options.blue_team: "blue"}  # team number -> colour
        self.stats = {robot: RobotStats() for robot in arena.robots}
        self.refused_claims = 0
        self.openings_lost = 0  # connections gone before their claim
        self._cond = threading.Condition()  # guards _links, _released and every link's answer and closed
        self._links: dict[RobotId, BodyLink] = {}
        self._released: list[RobotId] = []  # robots whose link closed, for the world thread to hold
        self._held: dict[RobotId, str] = {}  # robots a station holds (their players' targets are not used)
        self._started = options.wait_players == 0
        self._frame_now = (arena.frame, arena.time)  # what a Claimed tells (next frame, time), set by the world
        self._step_ms: deque[float] = deque(maxlen=STEP_SAMPLES)
        self._waited_s = 0.0  # s of wall time spent waiting for answers or the wall clock, over the world's life
        self._exchange: _Exchange | None = None  # the frame sent last and its answers to come (the world's thread)
        self._sent_frame = -1  # the last frame sent (the world's thread)
        self._stages = StageTimes()  # where the world thread's frames go (the world's thread)
        self._stage_ms: dict[str, float] = {}  # what _stages said at the last status
        #: Each robot placed, and the first frame that shows it where it was put: an answer to an earlier frame
        #: (pipelined, or late: taken after the placement) is from before the move, and not used (the world's
        #: thread; one entry per robot at most).
        self._placed: dict[RobotId, int] = {}
        self._pace_origin: tuple[float, float] | None = None  # (perf_counter s, simulated s) when pacing began
        self._status_at = (time.monotonic(), arena.time)
        self._rtf = 0.0
        self._paused = False  # a station paused the world (the world's thread alone reads and writes it)
        self._steps = 0  # frames a station asked for while paused (the world's thread)
        self.commands = CommandTable()
        for name, handler in (
            ("place_ball", self._place_ball),
            ("place_robot", self._place_robot),
            ("place_robots", self._place_robots),
            ("hold", self._hold),
            ("release", self._release_command),
            ("status", self._status_command),
            ("pause", self._pause),
            ("resume", self._resume),
            ("step", self._step_command),
        ):
            self.commands.add(name, handler)
        self.body_server = TcpServer(
            "body link",
            self._serve_link,
            host=options.host,
            port=options.port,
            token=options.token,
            max_connections=MAX_LINKS,
            refusal=self._full,
            max_unproven=MAX_OPENING,
            max_unproven_per_host=MAX_OPENING_PER_HOST,
            busy=self._busy,
        )
        self.station = StationServer(
            owner="world",
            what="station link",
            port=options.station_port,
            log=logging.getLogger("sim.station_link"),
            name="world",
            team=0,
            number=0,
            streams=WORLD_STREAMS,
            commands=self.commands.names,
            host=options.host,
            token=options.station_token,
        )

    # --- life -----------------------------------------------------------------------------------

    def start(self) -> None:
        """Listen on the body and station links; OSError naming the server if a port is taken."""
        self.body_server.start()
        try:
            self.station.start()
        except OSError:
            self.body_server.close()
            raise

    @property
    def port(self) -> int:
        """The body links' port."""
        return self.body_server.port

    @property
    def station_port(self) -> int:
        """The station link's port."""
        return self.station.port

    def run(self, should_stop: Callable[[], bool]) -> None:
        """Step the world until `should_stop()` is true (the one thread that uses the arena)."""
        while not should_stop():
            self.step()

    def step(self) -> None:
        """One turn of the world: the stations' commands, then (once started) one camera frame with its exchange.

        Exact lockstep: the world advances, sends the frame and takes its answers. Pipelined: the world advances
        and prepares the frame (physics, cameras, sensing, encoding) while its players think about the last one,
        then takes their answers and sends it."""
        turn, waited = time.perf_counter(), self._waited_s
        self._stages.skip()
        self._serve_commands()
        self._hold_released()
        if not self._started:
            self._publish_status()
            with self._cond:  # a claim wakes us
                self._cond.wait(0.05)
                self._started = sum(s.claims for s in self.stats.values()) >= self.options.wait_players
            return
        if self._paused:
            if self._steps == 0:
                self._publish_status()
                time.sleep(PAUSED_POLL)
                return
            self._steps -= 1
        stages = self._stages
        stages.lap("commands")
        self.arena.advance()
        stages.lap("physics")
        self._frame_now = (self.arena.frame - 1, self.arena.time)  # reached and not yet sent: a claim now gets it
        if self.station.wants(WorldTruth.TYPE):
            self.station.publish(self.arena.truth())
        stages.lap("truth")
        frames = self._prepare(self._expected())
        pipeline = self.options.pipeline
        if pipeline:
            self._collect()
        self._send(frames)
        self._frame_now = (self.arena.frame, self.arena.time)
        if not pipeline:
            self._collect()
        stages.frame()
        self._step_ms.append((time.perf_counter() - turn - (self._waited_s - waited)) * 1000)
        self._publish_status()

    def stop(self) -> None:
        """Stop listening, close every link and wait for their threads; safe to call twice."""
        self.body_server.close()
        with self._cond:
            links = list(self._links.values())
        for link in links:
            link.outbox.close()
            link.conn.close()
        self.station.stop()
        self.body_server.join()

    def status(self) -> WorldStatus:
        """How the world and each robot's link fare now."""
        with self._cond:
            claimed = {robot: link for robot, link in self._links.items() if not link.closed}
        robots = []
        for robot, s in self.stats.items():
            link = claimed.get(robot)
            dropped = s.dropped + s.dropped_closed + (link.outbox.dropped if link is not None else 0)
            held = self._held.get(robot, "" if link is not None else self.options.on_disconnect)
            with self._cond:
                reply_ms = statistics.median(s.replies) if s.replies else None
            robots.append(
                RobotLink(
                    robot.colour,
                    robot.number,
                    link is not None,
                    held,
                    s.claims,
                    s.frames,
                    s.answered,
                    s.late,
                    dropped,
                    s.refused,
                    reply_ms,
                    s.not_waited,
                )
            )
        step_ms = statistics.median(self._step_ms) if self._step_ms else 0.0
        frame, now = self._frame_now
        with self._cond:
            refused, lost = self.refused_claims, self.openings_lost
        busy = self.body_server.refused
        return WorldStatus(
            now, frame, self._rtf, step_ms, not self._started, tuple(robots), refused, busy, lost, self._stage_ms
        )

    def summary(self) -> list[str]:
        """One line per robot: its claims, frames, answers, lateness, drops and refusals (printed at exit)."""
        return [
            f"{r.colour} {r.number}: {r.claims} claims, {r.frames} frames sent, {r.answered} answered in time, "
            f"{r.late} late, {r.dropped} dropped, {r.not_waited} not waited for, {r.refused} links refused"
            for r in self.status().robots
        ] + [
            f"{self.refused_claims} claims refused, {self.body_server.refused} links refused at once (full, busy), "
            f"{self.openings_lost} gone before their claim"
        ]

    # --- one frame (the world's thread) ------------------------------------------------------------

    def _expected(self) -> list[BodyLink]:
        """The links the next frame is likely to go to, for it to be prepared: those with no frame in flight
        (answered, or just claimed), and when pipelined (the answers still to come) those sent the last frame,
        but for those late on the frame before it (each dropped frame would cost a render; should such a player
        answer in time after all, its frame is prepared when sent).

        Each robot's noise streams are its own and drawn only when it is sensed: a robot not prepared ahead
        changes no other robot's noise. In lockstep every player answers in time, nobody is late, and the same
        seed gives the same draws; only a late player (the wall clock's doing) changes its own robot's."""
        pipeline, last = self.options.pipeline, self._sent_frame
        with self._cond:
            return [
                link
                for link in self._links.values()
                if not link.closed
                and (link.in_flight is None or (pipeline and link.in_flight[0] == last and not link.was_late))
            ]

    def _prepare(self, links: list[BodyLink]) -> dict[BodyLink, tuple[int, Outgoing]]:
        """The frame just reached for each of `links`, sensed and encoded (cameras drawn together, shared among
        the render workers if any): link -> (frame, message). Only what is sent is seen by a player; a robot
        sensed and not sent (its player late) has drawn its noise for a frame that is dropped."""
        model, stages = self.options.percepts == "model", self._stages
        if not model and links:
            self.arena.render([link.robot for link in links])
            stages.lap("cameras")
        frames = {}
        for link in links:
            sensor = self.arena.sense(link.robot)
            percepts, lines = self.arena.percepts(link.robot) if model else (None, None)
            stages.lap("sensing")
            try:
                frames[link] = (sensor.frame, Outgoing.of(BodyFrame(sensor, percepts, lines), 0.0, MAX_FRAME))
            except ProtocolError as exc:  # a bug of ours, not the player's: say so and go on
                log.error("%s: cannot send its frame: %s", link.robot, exc)
            stages.lap("encoding")
        return frames

    def _send(self, frames: dict[BodyLink, tuple[int, Outgoing]]) -> None:
        """Send the frame just reached to each claimed robot whose player answered the last one it was sent (the
        others' frame is dropped, counted), from `frames` or prepared now; then start its exchange: lockstep, the
        answers awaited until `step_timeout` from now; paced, until the next frame is due."""
        with self._cond:
            links = [link for link in self._links.values() if not link.closed]
            ready = [link for link in links if link.in_flight is None]
        for link in links:
            if link.in_flight is not None:
                self.stats[link.robot].dropped += 1
        frames |= self._prepare([link for link in ready if link not in frames])  # answered late, or claimed since
        sent = []
        for link in ready:
            if link not in frames:
                continue
            frame, out = frames[link]
            with self._cond:
                link.in_flight = (frame, time.perf_counter())
            link.outbox.post(Outgoing(out.type, time.time(), out.body))  # the envelope's t: when it goes
            self.stats[link.robot].frames += 1
            sent.append(link)
        for link in frames.keys() - set(sent):
            self.stats[link.robot].prepared_unsent += 1
        self._hand_off(sent)
        self._stages.lap("sending")
        self._sent_frame = self.arena.frame - 1
        now = time.perf_counter()
        if self.options.realtime or not links:  # nobody to wait for: the wall clock's pace
            self._exchange = _Exchange(self._sent_frame, links, sent, [], self._pace_deadline(now), True)
            return
        self._pace_origin = None
        with self._cond:
            waited = [link for link in links if link.late_run < LATE_RUN]
        for link in links:
            if link not in waited:
                self.stats[link.robot].not_waited += 1
        self._exchange = _Exchange(self._sent_frame, links, sent, waited, now + self.options.step_timeout, False)

    def _hand_off(self, sent: list[BodyLink]) -> None:
        """Wait (HANDOFF_S at most, in all) for the writers of `sent` to have sent their frame; counted as waiting."""
        start = time.perf_counter()
        deadline = start + HANDOFF_S
        for link in sent:
            link.outbox.flush(max(0.0, deadline - time.perf_counter()))
        idle = time.perf_counter() - start
        self._waited_s += idle
        self._stages.waited(idle)

    def _collect(self) -> None:
        """The exchange of the frame sent last: wait for its answers (lockstep, until its deadline) or for the next
        frame's wall time (paced); write what came; count who was late (of those sent the frame)."""
        exchange, self._exchange = self._exchange, None
        if exchange is None:
            return
        waiting = time.perf_counter()
        if exchange.paced:
            rest = exchange.deadline - waiting
            if rest > 0:
                time.sleep(rest)
        waited = exchange.waited

        def answered() -> bool:
            return all(link.closed or link.in_flight is None for link in waited)

        with self._cond:
            self._cond.wait_for(answered, max(0.0, exchange.deadline - time.perf_counter()))
            answers = [(link, link.answer, link.closed, link.in_flight is None) for link in exchange.links]
            for link in exchange.links:
                link.answer = None
            for link in waited:
                if link.in_flight is not None:
                    link.late_run += 1  # waited for in vain (its reader sets it back to 0 at its answer)
        idle = time.perf_counter() - waiting
        self._waited_s += idle
        self._stages.waited(idle)
        sent = set(exchange.sent)
        for link, answer, closed, done in answers:
            if closed:
                continue
            stats = self.stats[link.robot]
            if link in sent:
                link.was_late = not done
                if done:
                    stats.answered += 1
                else:
                    stats.late += 1
                    log.debug("%s late for frame %d", link.robot, exchange.frame)
            if answer is None or link.robot in self._held or answer.frame < self._placed.get(link.robot, 0):
                continue
            try:
                self.arena.write(link.robot, answer.targets)
            except ValueError as exc:  # a wrong shape, a target that is not finite: close it on another thread
                self._unlist(link)  # first, here: the next frame must not go out on it
                self.body_server.spawn(self._close_link, f"body-close-{link.address}", link, "targets", str(exc))
        self._stages.lap("answers")

    def _pace_deadline(self, now: float) -> float:
        """When the next frame is due by the wall clock (perf_counter s): the world's time kept to the wall's since
        pacing began, so a slow frame is made up by the next ones; more than MAX_BEHIND s behind, it starts anew."""
        sim = self.arena.time
        if self._pace_origin is None or now - (self._pace_origin[0] + sim - self._pace_origin[1]) > MAX_BEHIND:
            self._pace_origin = (now, sim)
        wall, origin_sim = self._pace_origin
        return wall + (sim - origin_sim) + FRAME_PERIOD

    def _hold_released(self) -> None:
        """Hold the robots whose link closed since the last frame (unless a player claimed them meanwhile)."""
        with self._cond:
            released, self._released = self._released, []
            claimed = set(self._links)
        for robot in released:
            if robot not in claimed and robot not in self._held:
                self.arena.hold(robot, self.options.on_disconnect)

    def _publish_status(self) -> None:
        now = time.monotonic()
        wall, sim = self._status_at
        if now - wall < STATUS_INTERVAL:
            return
        self._rtf = (self.arena.time - sim) / (now - wall)
        self._status_at = (now, self.arena.time)
        self._stage_ms = self._stages.take()
        if self.station.wants(WorldStatus.TYPE):
            self.station.publish(self.status())

    # --- the station link's commands (the world's thread) -------------------------------------------

    def _serve_commands(self) -> None:
        for station, command in self.station.take_commands():
            result = self.commands.execute(command)
            if command.name not in ("status", "ping"):  # what moved the world or its robots, in the world's log
                log.info("station command %s %s: %s", command.name, clip(repr(command.args)), result.text)
            self.station.reply(station, result)

    def _robot(self, colour: str, number: int) -> RobotId:
        """The robot `colour` `number` of this world; ValueError naming it if there is none."""
        for robot in self.arena.robots:
            if robot.colour == colour and robot.number == number:
                return robot
        here = ", ".join(map(str, self.arena.robots)) or "none"
        raise ValueError(f"no robot {quote(colour)} {quote(number)} in this world (robots: {here})")

    def _place_ball(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> tuple[str, Any]:
        """Put the ball at (x, y) m, rolling at (vx, vy) m/s."""
        self.arena.place_ball(x, y, vx, vy)
        return f"ball at ({x:.2f}, {y:.2f})", None

    def _place_robot(
        self, colour: str, number: int, x: float, y: float, theta: float = 0.0, roll: float = 0.0
    ) -> tuple[str, Any]:
        """Teleport a robot, standing (or lying over by `roll`), to (x, y, theta), field frame."""
        robot = self._robot(colour, number)
        self.arena.place_robot(robot, x, y, theta, roll)
        self._placed[robot] = self.arena.frame  # the next frame reached is the first to show it there
        return f"{robot} at ({x:.2f}, {y:.2f}, {theta:.2f})", None

    def _place_robots(self, robots: object, ball: object = None) -> tuple[str, Any]:
        """Teleport several robots (and the ball, if given) in one world frame, between the same two physics steps:
        one command for what a referee does at once (a half time's carry, SET's placements). `robots`: a list of
        maps {colour, number, x, y, theta (0), roll (0)}, field frame; `ball`: {x, y} or None (it stands still).
        Every entry is checked before any is placed; one that is wrong (no such robot, a number off the carpet, a
        robot already in the batch) is refused naming the robot and why, and the others are placed. The value:
        {"placed": [index, ...], "refused": [[index, why], ...], "ball": "placed", a why, or None}. `robots` not a
        list, or longer than MAX_PLACEMENTS, is refused whole: nothing is placed."""
        if not isinstance(robots, list):
            raise ValueError(f"robots must be a list of placements, got {quote(robots)}")
        if len(robots) > MAX_PLACEMENTS:
            raise ValueError(f"robots: {len(robots)} placements, more than the {MAX_PLACEMENTS} one batch may hold")
        checked: dict[RobotId, tuple[int, tuple[float, float, float, float]]] = {}
        refused: list[list[Any]] = []
        for index, entry in enumerate(robots):
            try:
                robot, pose = self._checked_placement(entry)
                if robot in checked:
                    raise ValueError(f"{robot}: placed twice in one batch (robots[{checked[robot][0]}] and [{index}])")
            except ValueError as error:
                refused.append([index, clip(str(error))])
                continue
            checked[robot] = (index, pose)
        ball_outcome: str | None = None
        ball_at: tuple[float, float] | None = None
        if ball is not None:
            try:
                ball_at = _checked_ball(ball)
                ball_outcome = "placed"
            except ValueError as error:
                ball_outcome = clip(f"ball: {error}")
        for robot, (_, (x, y, theta, roll)) in checked.items():
            self.arena.place_robot(robot, x, y, theta, roll)
            self._placed[robot] = self.arena.frame  # the next frame reached is the first to show it there
        if ball_at is not None:
            self.arena.place_ball(*ball_at)
        text = f"{len(checked)} of {len(robots)} robots placed"
        text += "".join(f"; robots[{index}] refused: {why}" for index, why in refused)
        text += "" if ball is None else f"; ball {ball_outcome}"
        placed = sorted(index for index, _ in checked.values())
        return text, {"placed": placed, "refused": refused, "ball": ball_outcome}

    def _checked_placement(self, entry: object) -> tuple[RobotId, tuple[float, float, float, float]]:
        """One placement of a batch: its robot and (x, y, theta, roll), checked; ValueError naming it and why."""
        if not isinstance(entry, dict):
            raise ValueError(f"a placement must be a map {{colour, number, x, y, theta}}, got {quote(entry)}")
        name = f"{quote(entry.get('colour'))} {quote(entry.get('number'))}"
        unknown = sorted(map(str, set(entry) - set(PLACEMENT_KEYS)))
        if unknown:
            raise ValueError(f"{name}: unknown key {quote(unknown[0])} (known: {', '.join(PLACEMENT_KEYS)})")
        missing = [key for key in PLACEMENT_KEYS[:4] if key not in entry]
        if missing:
            raise ValueError(f"{name}: {missing[0]} is missing")
        robot = self._robot(entry["colour"], entry["number"])
        pose = (entry["x"], entry["y"], entry.get("theta", 0.0), entry.get("roll", 0.0))
        try:
            check_pose(*pose)
        except ValueError as error:
            raise ValueError(f"{robot}: {error}") from None
        return robot, (float(pose[0]), float(pose[1]), float(pose[2]), float(pose[3]))

    def _hold(self, colour: str, number: int, mode: str = "stand") -> tuple[str, Any]:
        """Take a robot from its player: it stands or goes limp, its player's targets unused, until released."""
        robot = self._robot(colour, number)
        if mode not in HOLD_MODES:
            raise ValueError(f"mode must be one of {HOLD_MODES}, not {quote(mode)}")
        self.arena.hold(robot, mode)
        self._held[robot] = mode
        return f"{robot} held ({mode})", None

    def _release_command(self, colour: str, number: int) -> tuple[str, Any]:
        """Give a held robot back to its player (its next targets drive it)."""
        robot = self._robot(colour, number)
        if self._held.pop(robot, None) is None:
            return f"{robot} was not held", None
        return f"{robot} released", None

    def _status_command(self) -> tuple[str, Any]:
        """The world's status as text and as a map."""
        status = self.status()
        value = {"frame": status.frame, "time": status.time, "waiting": status.waiting, "paused": self._paused}
        return "\n".join(self.summary()), value

    def _pause(self) -> tuple[str, Any]:
        """Stop sending frames (the players wait for the next one) until resume; step advances one."""
        self._paused, self._steps = True, 0
        return f"paused at frame {self.arena.frame}", {"paused": True, "frame": self.arena.frame}

    def _resume(self) -> tuple[str, Any]:
        """Run on from a pause (the pace of a --realtime world starts anew)."""
        was = self._paused
        self._paused, self._steps, self._pace_origin = False, 0, None
        return ("resumed" if was else "was not paused"), {"paused": False, "frame": self.arena.frame}

    def _step_command(self, frames: int = 1) -> tuple[str, Any]:
        """Advance a paused world by `frames` camera frames (1..MAX_STEPS), in lockstep, then pause again."""
        if not self._paused:
            raise ValueError("step: the world is running; pause it first")
        if not isinstance(frames, int) or not 1 <= frames <= MAX_STEPS:
            raise ValueError(f"step: frames must be an int in 1..{MAX_STEPS}, not {quote(frames)}")
        self._steps += frames
        return f"stepping {frames} frame(s) from frame {self.arena.frame}", {"frame": self.arena.frame}

    # --- body links (a thread each) -------------------------------------------------------------------

    def _full(self) -> bytes:
        return _refusal("full", f"the world serves at most {MAX_LINKS} body links at once; try again later")

    def _busy(self) -> bytes:
        return _refusal(
            "busy",
            f"the world serves at most {MAX_OPENING} body links before their claim "
            f"({MAX_OPENING_PER_HOST} from one host); try again later",
        )

    def _serve_link(self, sock: socket.socket, address: str) -> None:
        conn = Connection(sock, MAX_FRAME)
        try:
            link = self._open(conn, address)
        except ProtocolError as exc:  # refused, told why and counted (the handshake's own, or a claim's)
            with self._cond:
                refused = self.refused_claims
            if worth_logging(refused):
                log.warning("body link %s refused: %s (%d claims refused so far)", address, exc, refused)
            conn.close(REFUSAL_LINGER)
            return
        except (ConnectionClosed, TimeoutError, OSError) as exc:
            with self._cond:
                self.openings_lost += 1
                lost = self.openings_lost
            if worth_logging(lost):
                log.info("body link %s gone before its claim: %s (%d so far)", address, exc, lost)
            conn.close()
            return
        robot = link.robot
        try:
            frame, now = self._frame_now
            claimed = Claimed(robot.colour, robot.number, link.team, self.options.percepts, CAMERA_FPS, frame, now)
            conn.send(claimed)  # before the writer starts: the player hears Claimed before any frame
            log.info("body link %s claimed %s (team %d)", address, robot, link.team)
            self.body_server.spawn(self._write_loop, f"body-writer-{address}", link)
            self._read_loop(link)
        except OSError:  # gone before it heard Claimed
            pass
        finally:
            self._unlist(link)
            link.outbox.close()
            link.conn.close()
            log.info("body link %s (%s) closed", address, robot)

    def _open(self, conn: Connection, address: str) -> BodyLink:
        """Handshake and claim: the link of the robot claimed (listed); ProtocolError once refused and told why."""
        try:
            hello = conn.server_handshake(self.options.token, timeout=HELLO_TIMEOUT)
        except ProtocolError:
            self._count_refusal()
            raise
        try:
            if hello.role != ROLE:
                raise _Refusal("handshake", f"the world's body link takes role {ROLE!r}, not {quote(hello.role)}")
            conn.send(Welcome(PROTOCOL_VERSION, "world", 0, 0, (), ()))
            try:
                claim = conn.receive(CLAIM_TIMEOUT).message
            except ProtocolError as exc:
                raise _Refusal(fault_code(exc), f"{exc}; expected a claim") from None
            link = self._grant(claim, conn, address)
        except _Refusal as refusal:
            self._count_refusal()  # before the player hears it: what it reads next counts it
            try:
                conn.send(Error(refusal.code, clip(refusal.text)))
            except OSError:
                pass
            raise ProtocolError(f"{refusal.code}: {clip(refusal.text)}") from None
        return link

    def _count_refusal(self) -> None:
        with self._cond:
            self.refused_claims += 1

    def _grant(self, claim: object, conn: Connection, address: str) -> BodyLink:
        """The link to the robot `claim` asks for, listed; _Refusal naming why not."""
        if not isinstance(claim, Claim):
            raise _Refusal("claim", f"expected a claim, got {getattr(claim, 'TYPE', type(claim).__name__)}")
        if claim.version != BODY_LINK_VERSION:
            raise _Refusal("link_version", f"body link version {claim.version} is not {BODY_LINK_VERSION}")
        colour = self.colours.get(claim.team)
        if colour is None:
            raise _Refusal(
                "no_robot",
                f"team {claim.team} plays in neither colour (red is team "
                f"{self.options.red_team}, blue team {self.options.blue_team})",
            )
        try:
            robot = self._robot(colour, claim.number)
        except ValueError as exc:
            raise _Refusal("no_robot", f"team {claim.team} ({colour}): {exc}") from None
        with self._cond:
            held = self._links.get(robot)
            if held is not None:
                raise _Refusal("claimed", f"{robot} is claimed already (by {held.address})")
            link = self._links[robot] = BodyLink(robot, claim.team, conn, address)
            self.stats[robot].claims += 1
            self._cond.notify_all()
        self.body_server.proven(address)  # claimed: no longer one of the openings
        return link

    def _read_loop(self, link: BodyLink) -> None:
        while True:
            try:
                msg = link.conn.receive().message
            except ProtocolError as exc:  # a framing fault, or a message that does not decode
                self._close_link(link, fault_code(exc), str(exc))
                return
            except (ConnectionClosed, OSError):
                return
            if isinstance(msg, BodyTargets):
                with self._cond:
                    link.answer = msg  # only the latest is kept: a flood costs no memory
                    if link.in_flight is not None and msg.frame == link.in_flight[0]:
                        self.stats[link.robot].replies.append((time.perf_counter() - link.in_flight[1]) * 1000)
                        link.in_flight, link.late_run = None, 0  # answered: its next frame may go, and is waited for
                    self._cond.notify_all()
            else:
                self._close_link(link, "unexpected", f"the body link takes body_targets, not {msg.TYPE}")
                return

    def _unlist(self, link: BodyLink) -> None:
        """The robot of `link` is free from now on (held by the world's thread at its next frame); once."""
        with self._cond:
            if link.closed:
                return
            link.closed = True
            if self._links.get(link.robot) is link:
                del self._links[link.robot]
                self._released.append(link.robot)
            self._cond.notify_all()

    def _close_link(self, link: BodyLink, code: str, text: str) -> None:
        """Close `link` for what its player sent, with an Error saying why (counted); from any thread."""
        with self._cond:
            self.stats[link.robot].refused += 1
        self._unlist(link)  # before the player hears why: it may claim the robot again at once
        log.warning("body link %s (%s): %s; closing it", link.address, link.robot, clip(text))
        link.outbox.answer(Outgoing.of(Error(code, clip(f"{text}; closing the link")), time.time(), MAX_FRAME))
        link.outbox.flush(FAREWELL_S)
        link.outbox.close()
        link.conn.close(FAREWELL_S)

    def _write_loop(self, link: BodyLink) -> None:
        try:
            link.outbox.run(link.conn.send_all)
        finally:
            link.outbox.close()
            with self._cond:
                self.stats[link.robot].dropped_closed += link.outbox.dropped  # the writer is its last user


def _checked_ball(ball: object) -> tuple[float, float]:
    """A place_robots' ball {x, y} (m, on the carpet), checked; ValueError naming what is wrong."""
    if not isinstance(ball, dict) or set(ball) != {"x", "y"}:
        raise ValueError(f"must be a map {{x, y}}, got {quote(ball)}")
    check_pose(ball["x"], ball["y"], 0.0)
    return float(ball["x"]), float(ball["y"])


def _refusal(code: str, text: str) -> bytes:
    """The framed Error that refuses a connection at once (on the accept thread)."""
    return Outgoing.of(Error(code, text), time.time(), MAX_FRAME).framed(0, MAX_FRAME)
