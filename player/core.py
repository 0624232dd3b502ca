"""The Core object (report Sec. 2.2.1): per camera frame, vision -> localization -> planner -> motion.

The Core owns the modules and calls them in order, once per camera frame, in
`step()`. Every stage of a frame (a module, and the Core's own work around them:
commands, the change of ends, writing to the body, the outlets) runs contained: one
that raises does not stop the robot. The Core records a crash report naming the
stage and carries on with that stage's fallback, never a replay of an earlier frame's
output: a failing vision or My Environment sees nothing this frame, a failing
localizer leaves its own estimate as it was, a failing planner stands still, a
failing motion engine holds the standing posture (see `_fallbacks`). A command
whose answer fails loses no other command. The Core knows the Dock (stations), the
Communication object (GameController) and the TeamChannel (team mates, player/team.py:
their states in, ours out) only as optional outlets; the modules know none of them (the
planner is handed the mates' states). Per-frame hooks (`add_hook`) let the composition
root add outlets of its own (the truth monitor of a simulated body), which the Core never reads.

The Core wires no features: the composition root (player/__main__.py, `build_core`) attaches
the colour-table command and the beacon walk trials. The Core's own commands (status, the
station's head, fault) are here, beside what they work on; the planner is swapped only by
`swap_planner`.
"""

from __future__ import annotations

import logging
import statistics
import threading
import time as wallclock
import traceback
from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from player.body import Body
from player.commands import CommandTable
from player.communication import Communication
from player.dock import Dock
from player.localization.landmarks import LandmarkMap
from player.localization.localizer import Placement
from player.localization.my_environment import MyEnvironment
from player.localization.report import localization_report
from player.localization.switch import LocalizerSwitch
from player.monitors import FrameMonitors, publish_monitors
from player.motion.commands import MotionCommands
from player.motion.manager import MotionManager
from player.outlets import FrameBatch, Sink
from player.planner.inputs import PlannerInputs
from player.planner.interface import Planner, check_planner
from player.planner.stand_and_scan import StandAndScan
from player.planner.team_view import Claims, MateState
from player.team import TeamChannel, TeamNews, defended_goal
from player.vision.colour_table import ColourTable, load_colour_table
from player.vision.vision import Vision, VisionResult
from protocol import field, robot
from protocol.messages import (
    PLAYER_STREAMS,
    Command,
    CommandResult,
    CrashReport,
    Environment,
    GameState,
    HeadRequest,
    JointTargets,
    LinePercepts,
    MotionRequest,
    Percepts,
    PlayerStatus,
    PoseEstimate,
    SensorFrame,
)
from protocol.posture import stand_pose
from protocol.schema import Message, to_plain

log = logging.getLogger("player.core")
T = TypeVar("T")
CAMERA_PERIOD = 1.0 / robot.CAMERA_FPS  # s
# s: a frame this far ahead of the motion engine's clock (frames the world ran on without us, e.g. a player slow to
# start) restarts the engine from the measured joints; catching up would send seconds of targets in one answer, more
# than the body link's frame or the body's queue takes, and the frame would go unanswered
MOTION_GAP = 0.5
# s: a frame this far ahead of the motion engine's clock (a stall shorter than MOTION_GAP) moves the clock on to the
# frame, keeping the joints: targets for time already past would queue behind the body's and delay every move after
MOTION_LAG = 1.5 * CAMERA_PERIOD
STATUS_INTERVAL = 1.0  # s of wall time between PlayerStatus messages
DEFAULT_GAME = GameState(state="PLAYING")  # without a Communication object (tests, offline runs)
DEFAULT_NUMBER = 2  # player number without a Communication object (the attacker, by planner.toml)
#: What a failing planner is replaced by: stand still, the head looking ahead (as a penalised robot does).
STAND_STILL = MotionRequest(head=HeadRequest(), special_action="stand")
#: The stages of a frame, in order, as crash reports and the `fault` command name them.
STAGES = (
    "observe",
    "commands",
    "game",
    "change_ends",
    "vision",
    "perceive",
    "environment",
    "localization",
    "mates",
    "planner",
    "motion",
    "write",
    "report",
    "tell",
    "publish",
    "send",
)


#: A per-frame hook (`Core.add_hook`): called after the Core's own messages with the frame and the outlet (the
#: frame's batch: what it publishes goes out with the Core's messages, in the `send` stage).
FrameHook = Callable[[SensorFrame, Sink], None]


class ModuleFault(RuntimeError):
    """Raised in a stage of the frame on request (the `fault` command), to test crash handling."""


class Core:
    """Runs the player's modules on every camera frame and drives the motion engine."""

    def __init__(
        self,
        body: Body,
        *,
        dock: Dock | None = None,
        communication: Communication | None = None,
        realtime: bool = False,
        colour_table: ColourTable | None = None,
        planner: Planner | None = None,
        defend: str = field.YELLOW,
        seed: int | None = None,
    ) -> None:
        """`seed`: the run's seed for the modules' random streams (MCL, SRL); None keeps their config files'."""
        self.body = body
        self.dock = dock
        self.communication = communication
        self.realtime = realtime
        self._planner: Planner = check_planner(planner) if planner is not None else StandAndScan()
        #: The head a station holds (set_head), kept across planner swaps; None: the planner's own.
        self._held_head: HeadRequest | None = None
        self.motion = MotionManager()
        self.commands = CommandTable()
        self._add_commands()
        # Vision's colour table (report 3.1): the shipped default unless given (the set_colour_table command swaps it).
        self.colour_table = colour_table if colour_table is not None else load_colour_table()
        self.vision = Vision()  # report Chapter 3: classified image, regions, lines, percepts (vision.toml)
        MotionCommands(self.motion).register(self.commands)
        #: The goal our team defends in the first half (--defend) until the GameController names our colour; the
        #: other one after half time (_change_ends).
        self.defend = field.check_goal(defend)
        #: Team messages in and out (the composition root attaches them); None: no mates, roles by number.
        self.team: TeamChannel | None = None
        #: The landmarks of the goal defended now: localization, ME and the planner work in that team's frame.
        self.landmarks = LandmarkMap(self.defend)
        self.me = MyEnvironment(landmarks=self.landmarks)  # My Environment (report 4.1)
        # S-Loc on ME by default (report 4.2); set_localizer switches
        self.localization = LocalizerSwitch(landmarks=self.landmarks, seed=seed)
        self.localization.register(self.commands)
        #: Instead of vision's percepts (--sim-percepts, tests): a stand-in giving (Percepts, LinePercepts) per frame.
        self.percept_stand_in: Callable[[SensorFrame], tuple[Percepts, LinePercepts | None]] | None = None
        self.frame: SensorFrame | None = None
        self.crashes = 0
        #: The game as last heard: a game state holds until the GameController changes it, so a failing `game`
        #: stage keeps it (a state, not a frame's output).
        self._game = DEFAULT_GAME if communication is None else GameState("INITIAL", team=communication.team)
        #: What a stage with an output gives in a frame in which it raises (the other stages give None). None of
        #: them is an earlier frame's output passed off as this frame's: stale percepts, or a ball ME saw frames
        #: ago at age 0, would steer the robot towards what is no longer there.
        self._fallbacks: dict[str, Callable[[], Any]] = {
            "game": lambda: self._game,
            "vision": lambda: None,  # nothing seen this frame: _perceive gives ME and the localizer no percepts
            "perceive": self._nothing_seen,
            "environment": lambda: None,  # no estimates this frame: the planner has no ball from ME, only its memory
            # The localizer's own estimate, as it stands without this frame's update: not a replay of an output
            # but the filter's state, which the next update moves on by all the odometry since (it is cumulative);
            # after a change of ends it is already turned into the new frame (use_map), which an output is not.
            "localization": lambda: self.localization.estimate,
            "mates": lambda: (),  # no mates heard this frame: roles by number, no team ball
            "planner": lambda: STAND_STILL,
            "motion": self._hold_stand,
        }
        #: The goal defended and kick-off place seeded in this INITIAL (None outside it): _change_ends seeds once.
        self._placed: tuple[str, tuple[float, float, float]] | None = None
        self._sync_motion = True  # start the motion engine from the measured joints (first frame, after a fault)
        self._hooks: dict[str, FrameHook] = {}
        self._faults: set[str] = set()
        self._batch: FrameBatch | None = None  # this frame's, from the publish stage to send
        self._batch_thread = 0  # the thread stepping the frame (threading.get_ident): the one that fills the batch
        self._core_ms: deque[float] = deque(maxlen=64)
        self._pace_origin: tuple[float, float] | None = None  # (wall, sim) at the first frame
        self._status_at = (wallclock.monotonic(), 0.0, 0)  # (wall, sim time, frame)
        self._rates = (0.0, 0.0)  # camera frames per wall second, real-time factor

    # --- one frame ---------------------------------------------------------------

    def step(self) -> SensorFrame:
        """Read one camera frame, run every stage (each contained: see `_run`), and queue the next frame's motion."""
        frame = self.frame = self.body.read()
        started = wallclock.perf_counter()
        run = self._run
        run("observe", self.motion.observe, frame)  # accelerometer (falls) and time (odometry)
        run("commands", self._serve_commands)
        game = run("game", self._game_state)
        run("change_ends", self._change_ends, game)
        vision = run("vision", self.vision.process, frame, self.colour_table)  # report Chapter 3
        percepts, lines = run("perceive", self._perceive, frame, vision)
        odometry = self.motion.odometry
        environment = run("environment", self.me.update, percepts, odometry)
        pose = run("localization", self.localization.update, environment, percepts, lines, odometry)
        mates = run("mates", self._mates, frame, game)
        request = run("planner", self._plan, frame, game, environment, pose, mates)
        targets = run("motion", self._move, frame, request)
        run("write", self.body.write, targets)
        run("report", self._report, environment)
        run("tell", self._tell, frame, game, pose, environment)
        if self.dock is not None:  # this frame's messages to the stations and sinks, sent together
            batch = FrameBatch(self.dock, ahead=PLAYER_STREAMS)  # (the hooks' streams are among them)
            self._batch, self._batch_thread = batch, threading.get_ident()  # a crash now goes out in it, in order
            try:
                run("publish", self._publish, frame, game, vision, environment, batch)
                for name, hook in self._hooks.items():  # the composition root's own outlets (the truth monitor)
                    run(name, hook, frame, batch)
            finally:
                self._batch = None  # a fault in send itself is reported at once: the batch may be what failed
            run("send", batch.send)
        self._core_ms.append((wallclock.perf_counter() - started) * 1000)  # every stage, the outlets too
        self._pace(frame.time)
        return frame

    def run(self, should_stop: Callable[[], bool]) -> None:
        """Step until `should_stop()` is true."""
        while not should_stop():
            self.step()

    # --- the planner and the station's head ---------------------------------------

    @property
    def planner(self) -> Planner:
        """The planner the Core steps each frame (changed only by `swap_planner`)."""
        return self._planner

    def swap_planner(self, planner: Planner) -> Planner:
        """Put `planner` in the current one's place and return that one: the one way to change the planner at run
        time (the beacon walk trials do, and give it back when they end). The head goes with the place: a head a
        station holds stays held by the new planner, else the new planner has the head to itself."""
        previous, self._planner = self._planner, check_planner(planner)
        planner.head = self._held_head if self._held_head is not None else HeadRequest(scan=True)
        return previous

    def resync_motion(self) -> None:
        """Start the motion engine from the measured joints on the next frame (the robot was moved)."""
        self._sync_motion = True

    def hold_head(self, request: HeadRequest) -> None:
        """A station's head: held where `request` says while its scan is off; with scan on, the planner's again."""
        self._held_head = None if request.scan else request
        self._planner.head = request

    # --- the Core's own commands (the table's others come from the modules and the composition root) ---

    def _add_commands(self) -> None:
        self.commands.add("status", self._status_command)
        self.commands.add("set_head", self._set_head_command)
        self.commands.add("head_scan", self._head_scan_command)
        self.commands.add("fault", self._fault_command)

    def _status_command(self) -> tuple[str, Any]:
        """The loop's health as a map."""
        s = self.status()
        return f"frame {s.frame}, {s.crashes} crashes, {s.stations} stations", to_plain(s)

    def _set_head_command(self, tilt: float = 0.0, pan: float = 0.0, nod: float = 0.0) -> tuple[str, Any]:
        """Hold the head at tilt/pan/nod (rad); stops the scan."""
        values = {"tilt": tilt, "pan": pan, "nod": nod}
        for key, v in values.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{key} must be a number of radians, got {v!r}")
        self.hold_head(HeadRequest(float(tilt), float(pan), float(nod), scan=False))
        return f"head at tilt {tilt:.2f}, pan {pan:.2f}, nod {nod:.2f} rad", None

    def _head_scan_command(self, on: bool = True) -> tuple[str, Any]:
        """Sweep the head across the field (on) or hold it where it is (off)."""
        old = self._planner.head
        self.hold_head(HeadRequest(old.tilt, old.pan, old.nod, scan=bool(on)))
        return ("scanning" if on else "scan off"), None

    def _fault_command(self, module: str = "planner") -> tuple[str, Any]:
        """Make a stage of the frame (a module, or e.g. write, publish) raise once, to see crash reports travel."""
        self.inject_fault(module)
        return f"fault armed in {module}", None

    # --- crash handling ----------------------------------------------------------

    def _run(self, stage: str, fn: Callable[..., T], *args: Any) -> T:
        """Call one stage; on an exception report it and return the stage's fallback (see `_fallbacks`; None
        for a stage without one)."""
        try:
            if stage in self._faults:
                self._faults.discard(stage)
                raise ModuleFault(f"fault injected into {stage}")
            out = fn(*args)
        except Exception as exc:
            self.crashes += 1
            report = CrashReport(
                time=self.frame.time if self.frame else 0.0,
                frame=self.frame.frame if self.frame else -1,
                module=stage,
                exception=f"{type(exc).__name__}: {exc}",
                traceback=traceback.format_exc(),
            )
            log.error("module %s raised %s at frame %d; using its fallback", stage, report.exception, report.frame)
            if self.dock:
                try:
                    self.publish(report)
                except Exception:  # the outlet itself may be what failed: the log line above still tells
                    log.exception("the crash report of %s could not be published", stage)
            return self._fallbacks[stage]() if stage in self._fallbacks else None  # type: ignore[no-any-return]
        return out

    def wants(self, stream: str) -> bool:
        """Whether the Core's outlet would take a message of `stream` now (none without one)."""
        return self.dock is not None and self.dock.wants(stream)

    def publish(self, msg: Message) -> None:
        """Send `msg` (a crash report, a log line: player/log_forwarder.py) on the Core's outlet: from the
        Core's thread between the publish stage and send, in this frame's batch, after what the frame published
        so far (a station sees the frame's monitors, then its crash); else at once. Nothing without an outlet."""
        if self._batch is not None and threading.get_ident() == self._batch_thread:
            self._batch.publish(msg)
        elif self.dock is not None:
            self.dock.publish(msg)

    def inject_fault(self, stage: str) -> None:
        """Make `stage` (one of STAGES, or a hook's name) raise on its next call (tests, the station's crash viewer)."""
        names = (*STAGES, *self._hooks)
        if stage not in names:
            raise ValueError(f"no stage named {stage!r}; stages: {', '.join(names)}")
        self._faults.add(stage)

    def add_hook(self, name: str, hook: FrameHook) -> None:
        """Call `hook(frame, outlet)` at the end of every frame while the Core has an outlet (a station or a
        recorder may want its messages); contained like a stage, under `name`."""
        if name in STAGES or name in self._hooks:
            raise ValueError(f"a stage or hook named {name!r} exists already")
        self._hooks[name] = hook

    def _nothing_seen(self) -> tuple[Percepts, LinePercepts | None]:
        """The percepts of a frame whose percepts failed: none (not the last frame's, which are stale)."""
        frame = self.frame
        assert frame is not None
        return Percepts(frame.time, frame.frame), None

    def _hold_stand(self) -> JointTargets:
        """The targets of a frame whose motion failed: hold the standing posture (a replay of the last
        targets would repeat a leg movement). The engine restarts from the measured joints next frame."""
        self._sync_motion = True
        frame = self.frame
        assert frame is not None
        return JointTargets(stand_pose()[np.newaxis, :], frame.time)  # the body holds the last row

    # --- the stages ------------------------------------------------------------------

    def _serve_commands(self) -> None:
        """Answer the commands that came in since the last frame (from stations, the console), each contained:
        one whose answer raises is reported under `commands`, and the others are answered all the same."""
        if self.dock is None:
            return
        for origin, command in self.dock.take_commands():
            self._run("commands", self._answer, origin, command)

    def _answer(self, origin: Any, command: Command) -> None:
        """Run `command` and reply to `origin`; if the reply raises, try a failed result instead, then re-raise."""
        assert self.dock is not None
        try:
            self.dock.reply(origin, self.commands.execute(command))
        except Exception as exc:  # e.g. a handler's value that cannot be encoded: the sender still hears of it
            text = f"{command.name}: the answer could not be sent: {type(exc).__name__}: {exc}"
            self.dock.reply(origin, CommandResult(command.id, False, text))
            raise

    def _change_ends(self, game: GameState) -> None:
        """Defend this half's goal (our colour's, else --defend's; player/team.py): at a change of ends ME, the
        localizer and the planner take that team's map. Then, if the officials have just put the robot at its
        kick-off place (rules, not ground truth: before a match, in INITIAL, and at half time, at the change of
        ends), the localizer takes that place as a hypothesis beside its estimate (the robot may not be there)."""
        defending = defended_goal(game, self.defend)
        changed = defending != self.landmarks.defending
        if changed:
            log.info("defending the %s goal: our field frame turns half a turn", defending)
            self.landmarks = LandmarkMap(defending)
            self.me.use_map(self.landmarks)
            self.localization.use_map(self.landmarks)
        number = self.communication.number if self.communication is not None else DEFAULT_NUMBER
        place = field.kickoff_position(number, kicking=game.kicking_team == game.team)
        # In INITIAL once per place and frame (the first packet may name our colour, so the frame, and the kick-off
        # team, so number 2's place); at the change of ends only at half time (not when a first packet outside
        # INITIAL names our colour: nobody carried the robot then).
        placed = (defending, place)
        if (game.state == "INITIAL" and placed != self._placed) or (changed and not game.first_half):
            log.info("put at the kick-off place (%.2f, %.2f, %.2f): seeding the localizer there", *place)
            self.me.reset()  # what ME remembers (landmarks, ball) may have been seen from elsewhere, before a carry
            self.localization.seed(Placement(*place))
        self._placed = placed if game.state == "INITIAL" else None

    def _game_state(self) -> GameState:
        """The game as the Communication object heard it (PLAYING without one)."""
        self._game = self.communication.game_state() if self.communication is not None else DEFAULT_GAME
        return self._game

    def _mates(self, frame: SensorFrame, game: GameState) -> tuple[MateState, ...]:
        """The team mates heard lately (none without team messages)."""
        return self.team.mates(frame.time, self.landmarks.defending, game) if self.team is not None else ()

    def _plan(
        self,
        frame: SensorFrame,
        game: GameState,
        environment: Environment | None,
        pose: PoseEstimate | None,
        mates: tuple[MateState, ...],
    ) -> MotionRequest:
        """The planner's request, given the game, the robot's own estimates (never the truth), its mates' words
        and who it is."""
        number = self.communication.number if self.communication is not None else DEFAULT_NUMBER
        told = self.team.own(frame.time) if self.team is not None else None  # as the mates hold it
        inputs = PlannerInputs(
            frame.time,
            game,
            environment,
            pose,
            number,
            game.team,
            self.landmarks.defending,
            mates=mates,
            told=told,
            fallen=self.motion.fallen,
            motion_action=self.motion.action,
        )
        return self._planner.step(inputs)

    def _move(self, frame: SensorFrame, request: MotionRequest) -> JointTargets:
        """The motion engine's targets up to the next camera frame (from the measured joints when resynced)."""
        gap = frame.time - self.motion.time
        if self._sync_motion or gap > MOTION_GAP:
            self.motion.sync(frame.time, frame.joints)
            self._sync_motion = False
        elif gap > MOTION_LAG:
            log.info("motion engine %.3f s behind the frame (a stall): its clock moves on to the frame", gap)
            self.motion.sync(frame.time)
        return self.motion.step(request, frame.time + CAMERA_PERIOD)

    def _perceive(self, frame: SensorFrame, vision: VisionResult | None) -> tuple[Percepts, LinePercepts | None]:
        """This frame's percepts: from the stand-in if one is set, else from vision (none if vision failed)."""
        if self.percept_stand_in is not None:
            return self.percept_stand_in(frame)
        if vision is not None:
            return vision.percepts, vision.lines
        return self._nothing_seen()

    # --- outlets -----------------------------------------------------------------

    def _report(self, environment: Environment | None) -> None:
        """What the GameController's return packets say: the pose in our frame (as the estimate), and this
        frame's ball from My Environment (none if ME failed)."""
        if self.communication is not None:
            fallen = self.motion.fallen
            r = localization_report(self.localization.estimate, environment)
            self.communication.set_report(
                fallen=fallen, x=r.x, y=r.y, theta=r.theta, ball_age=r.ball_age, ball_x=r.ball_x, ball_y=r.ball_y
            )

    def _tell(
        self, frame: SensorFrame, game: GameState, pose: PoseEstimate | None, environment: Environment | None
    ) -> None:
        """Our team message, when there is news and the budget allows (player/team.py decides)."""
        if self.team is not None:
            claim = self._planner.claim if isinstance(self._planner, Claims) else None
            self.team.tell(frame.time, game, TeamNews(pose, environment, self.motion.fallen, claim))

    def _publish(
        self,
        frame: SensorFrame,
        game: GameState,
        vision: VisionResult | None,
        environment: Environment | None,
        batch: FrameBatch,
    ) -> None:
        """This frame's monitor messages (player/monitors.py), and PlayerStatus once a second, into `batch`."""
        publish_monitors(
            batch, FrameMonitors(frame, game, vision, environment, self.motion, self.localization, self.planner)
        )
        self._publish_status(frame, batch)

    def _publish_status(self, frame: SensorFrame, outlet: Sink) -> None:
        """PlayerStatus, at most once every STATUS_INTERVAL of wall time, with the rates over that interval."""
        now = wallclock.monotonic()
        wall0, sim0, frame0 = self._status_at
        elapsed = now - wall0
        if elapsed >= STATUS_INTERVAL:
            self._status_at = (now, frame.time, frame.frame)
            self._rates = ((frame.frame - frame0) / elapsed, (frame.time - sim0) / elapsed)
            outlet.publish(self.status())

    def status(self) -> PlayerStatus:
        """Health of the loop: frame, rates over the last second, Core time, crashes, drops, stations, refusals."""
        fps, rtf = self._rates
        return PlayerStatus(
            time=self.frame.time if self.frame else 0.0,
            frame=self.frame.frame if self.frame else -1,
            camera_fps=fps,
            real_time_factor=rtf,
            core_ms=statistics.median(self._core_ms) if self._core_ms else 0.0,
            crashes=self.crashes,
            dropped=self.dock.dropped if self.dock else 0,
            stations=self.dock.station_count if self.dock else 0,
            refused=self.dock.refused if self.dock else 0,
            ik_calls=self.motion.reach.calls,
            ik_out_of_reach=self.motion.reach.out_of_reach,
        )

    def _pace(self, sim_time: float) -> None:
        """With --realtime, sleep so that simulated time keeps up with (not ahead of) the wall clock."""
        if not self.realtime:
            return
        now = wallclock.monotonic()
        if self._pace_origin is None:
            self._pace_origin = (now, sim_time)
            return
        wall0, sim0 = self._pace_origin
        ahead = (sim_time - sim0) - (now - wall0)
        if ahead > 0:
            wallclock.sleep(ahead)
        elif ahead < -0.5:
            self._pace_origin = (now, sim_time)  # fell behind (e.g. paused): do not rush to catch up
