"""The Core object (report Sec. 2.2.1): per camera frame, vision -> localization -> planner -> motion.

The Core owns the modules and calls them in order, once per camera frame, in
`step()`. A module that raises does not stop the robot: the Core records a crash
report and carries on with that module's last good output. The Core knows the
Dock (stations) and the Communication object (GameController, team mates) only as
optional outlets; the modules know neither.
"""

from __future__ import annotations

import logging
import statistics
import time as wallclock
import traceback
from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

from player.body import Body
from player.commands import CommandTable
from player.communication import Communication
from player.dock import Dock
from player.localization.landmarks import LandmarkMap
from player.localization.my_environment import MyEnvironment
from player.localization.report import localization_report
from player.localization.switch import LocalizerSwitch
from player.motion.commands import MotionCommands
from player.motion.manager import MotionManager
from player.motion.trial import WalkTrials
from player.planner.inputs import PlannerInputs
from player.planner.stand_and_scan import StandAndScan
from player.vision.colour_table import ColourTable, add_colour_table_command, load_colour_table
from player.vision.vision import Vision, VisionResult
from protocol import field, robot
from protocol.messages import (
    CameraImage,
    CrashReport,
    Environment,
    GameState,
    JointStates,
    LinePercepts,
    MotionRequest,
    Odometry,
    Percepts,
    PlannerState,
    PlayerStatus,
    PoseEstimate,
    SensorFrame,
    TextLog,
)

log = logging.getLogger("player.core")
T = TypeVar("T")
CAMERA_PERIOD = 1.0 / robot.CAMERA_FPS  # s
STATUS_INTERVAL = 1.0  # s of wall time between PlayerStatus messages
DEFAULT_GAME = GameState(state="PLAYING")  # without a Communication object (tests, offline runs)
DEFAULT_NUMBER = 2  # player number without a Communication object (the attacker, by planner.toml)


class ModuleFault(RuntimeError):
    """Raised inside a module on request (the `fault` command), to test crash handling."""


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
        planner: Any = None,
        defend: str = field.YELLOW,
    ) -> None:
        self.body = body
        self.dock = dock
        self.communication = communication
        self.realtime = realtime
        self.planner = planner if planner is not None else StandAndScan()  # has .step(PlannerInputs) and .head
        self.motion = MotionManager()
        self.commands = CommandTable(self)
        # Vision's colour table (report 3.1): the shipped default unless given; set_colour_table swaps it.
        self.colour_table = colour_table if colour_table is not None else load_colour_table()
        add_colour_table_command(self.commands, lambda table: setattr(self, "colour_table", table))
        self.vision = Vision()  # report Chapter 3: classified image, regions, lines, percepts (vision.toml)
        MotionCommands(self.motion).register(self.commands)
        WalkTrials(self).register(self.commands)  # robot-in-the-loop walk training (Sec. 6.5)
        #: The goal our team defends in the first half (--defend); the other one after half time (_change_ends).
        self.defend = field.check_goal(defend)
        #: The landmarks of the goal defended now: localization, ME and the planner work in that team's frame.
        self.landmarks = LandmarkMap(self.defend)
        self.me = MyEnvironment(landmarks=self.landmarks)  # My Environment (report 4.1)
        # S-Loc on ME by default (report 4.2); set_localizer switches
        self.localization = LocalizerSwitch(landmarks=self.landmarks)
        self.localization.register(self.commands)
        #: Instead of vision's percepts (--sim-percepts, tests): a stand-in giving (Percepts, LinePercepts) per frame.
        self.percept_stand_in: Callable[[SensorFrame], tuple[Percepts, LinePercepts | None]] | None = None
        self.frame: SensorFrame | None = None
        self.crashes = 0
        self._last_good: dict[str, Any] = {"planner": MotionRequest()}
        self._faults: set[str] = set()
        self._core_ms: deque[float] = deque(maxlen=64)
        self._pace_origin: tuple[float, float] | None = None  # (wall, sim) at the first frame
        self._status_at = (wallclock.monotonic(), 0.0, 0)  # (wall, sim time, frame)
        self._rates = (0.0, 0.0)  # camera frames per wall second, real-time factor

    # --- one frame ---------------------------------------------------------------

    def step(self) -> SensorFrame:
        """Read one camera frame, run every module, and queue the motion for the next frame."""
        frame = self.body.read()
        started = wallclock.perf_counter()
        if self.frame is None:
            self.motion.sync(frame.time, frame.joints)
        self.frame = frame
        self.motion.observe(frame)  # accelerometer (falls) and time (odometry)
        self._serve_commands()
        game = self.communication.game_state() if self.communication else DEFAULT_GAME
        self._change_ends(field.defended_goal(self.defend, game.first_half))
        vision = self._run("vision", self.vision.process, frame, self.colour_table)  # report Chapter 3
        percepts, lines = self._perceive(frame, vision)
        odometry = self.motion.odometry
        environment = self._run("environment", self.me.update, percepts, odometry)
        pose = self._run("localization", self.localization.update, environment, percepts, lines, odometry)
        request = self._run("planner", self.planner.step, self._planner_inputs(frame, game, environment, pose))
        targets = self._run("motion", self.motion.step, request, frame.time + CAMERA_PERIOD)
        if targets is not None:
            self.body.write(targets)
        self._core_ms.append((wallclock.perf_counter() - started) * 1000)
        self._report(frame)
        self._publish(frame, game)
        self._pace(frame.time)
        return frame

    def run(self, should_stop: Callable[[], bool]) -> None:
        """Step until `should_stop()` is true."""
        while not should_stop():
            self.step()

    # --- crash handling ----------------------------------------------------------

    def _run(self, module: str, fn: Callable[..., T], *args: Any) -> T:
        """Call one module; on an exception report it and return the module's last good output."""
        try:
            if module in self._faults:
                self._faults.discard(module)
                raise ModuleFault(f"fault injected into {module}")
            out = fn(*args)
        except Exception as exc:
            self.crashes += 1
            report = CrashReport(
                time=self.frame.time if self.frame else 0.0,
                frame=self.frame.frame if self.frame else -1,
                module=module,
                exception=f"{type(exc).__name__}: {exc}",
                traceback=traceback.format_exc(),
            )
            log.error("module %s raised %s at frame %d; using its last output", module, report.exception, report.frame)
            if self.dock:
                self.dock.publish(report)
            return self._last_good.get(module)  # type: ignore[return-value]
        self._last_good[module] = out
        return out

    def inject_fault(self, module: str) -> None:
        """Make `module` raise on its next call (for tests and the station's crash viewer)."""
        if module not in ("vision", "environment", "localization", "planner", "motion"):
            raise ValueError(f"no module named {module!r}; modules: vision, environment, localization, planner, motion")
        self._faults.add(module)

    # --- outlets -----------------------------------------------------------------

    def _change_ends(self, defending: str) -> None:
        """Defend the goal `defending` from now on: ME, the localizer and the planner take that team's map."""
        if defending == self.landmarks.defending:
            return
        log.info("defending the %s goal: our field frame turns half a turn", defending)
        self.landmarks = LandmarkMap(defending)
        self.me.use_map(self.landmarks)
        self.localization.use_map(self.landmarks)

    def _report(self, frame: SensorFrame) -> None:
        """What the GameController's return packets say: the pose in our frame (as the estimate), and the ball."""
        if self.communication is not None:
            fallen = self.motion.fallen
            r = localization_report(self.localization.estimate, self._last_good.get("environment"))
            self.communication.set_report(fallen=fallen, x=r.x, y=r.y, theta=r.theta, ball_age=r.ball_age,
                                          ball_x=r.ball_x, ball_y=r.ball_y)  # fmt: skip

    def _perceive(self, frame: SensorFrame, vision: VisionResult | None) -> tuple[Percepts, LinePercepts | None]:
        """This frame's percepts: from the stand-in if one is set, else from vision (none if it failed at once)."""
        if self.percept_stand_in is not None:
            return self.percept_stand_in(frame)
        if vision is not None:
            return vision.percepts, vision.lines
        return Percepts(frame.time, frame.frame), None

    def _planner_inputs(
        self, frame: SensorFrame, game: GameState, environment: Environment | None, pose: PoseEstimate | None
    ) -> PlannerInputs:
        """What the planner is given: the game, the robot's own estimates (never the truth) and who it is."""
        number = self.communication.number if self.communication is not None else DEFAULT_NUMBER
        return PlannerInputs(frame.time, game, environment, pose, number, game.team, self.landmarks.defending)

    def _serve_commands(self) -> None:
        if self.dock is None:
            return
        for station, command in self.dock.take_commands():
            self.dock.reply(station, self.commands.execute(command))

    def _publish(self, frame: SensorFrame, game: GameState) -> None:
        dock = self.dock
        if dock is None:
            return
        if frame.image is not None and dock.wants(CameraImage.TYPE):
            dock.publish(CameraImage(frame.time, frame.frame, frame.image))
        if dock.wants("ground_truth"):
            truth = self.body.ground_truth()
            if truth is not None:
                dock.publish(truth)
        if dock.wants(Odometry.TYPE):
            dock.publish(Odometry(frame.time, self.motion.odometry))  # from the executed walk
        if dock.wants(JointStates.TYPE):
            targets = self.motion.current
            dock.publish(JointStates(frame.time, frame.joints, targets.astype(frame.joints.dtype)))
        if dock.wants(GameState.TYPE):
            dock.publish(game)
        vision = self._last_good.get("vision")
        if vision is not None:  # the monitors of report Fig. 3.1, each only while a station wants it
            for message in (vision.classified, vision.regions, vision.percepts, vision.lines):
                if message is not None and dock.wants(message.TYPE):
                    dock.publish(message)
        environment = self._last_good.get("environment")
        if environment is not None and dock.wants(Environment.TYPE):
            dock.publish(environment)
        for message in self.localization.monitor(dock.wants):  # pose_estimate, particles
            dock.publish(message)
        planner_state = getattr(self.planner, "state", None)  # the multi-layer planner's monitor
        if isinstance(planner_state, PlannerState) and dock.wants(PlannerState.TYPE):
            dock.publish(planner_state)
        now = wallclock.monotonic()
        wall0, sim0, frame0 = self._status_at
        elapsed = now - wall0
        if elapsed >= STATUS_INTERVAL:
            self._status_at = (now, frame.time, frame.frame)
            self._rates = ((frame.frame - frame0) / elapsed, (frame.time - sim0) / elapsed)
            dock.publish(self.status())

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


class DockLogHandler(logging.Handler):
    """Forwards the player's log records to the stations as TextLog messages."""

    def __init__(self, dock: Dock, clock: Callable[[], float]) -> None:
        super().__init__(logging.INFO)
        self.dock = dock
        self.clock = clock

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.dock.publish(TextLog(self.clock(), record.levelname, record.name, record.getMessage()))
        except Exception:  # a log handler must never raise into the caller
            self.handleError(record)
