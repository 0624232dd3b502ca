"""Arena: one PyBullet world (field, goals, beacons, ball) with up to two teams of four robots in uniforms.

The world of a match (DESIGN.md, "A match"; issue 14). Robots are named by uniform colour and player number
(RobotId); each has its own sim.robot_driver.RobotDriver (the same per-robot part SimBody has: queue of joint
targets, held target, accelerometer, camera) and its own sensor model (sim.percept_model), and wears its team's
uniform (red or blue patches on the torso's top and sides, labelled ROBOT_RED / ROBOT_BLUE in the label image).
The world knows physics, not rules: the referee acts on it from outside (place_robot, place_ball, hold).

Time is lockstep: `advance()` runs the physics to the next camera frame (k/30 s), every robot executing its own
queue on the shared 8 ms motion-frame schedule; `sense(robot)` and `percepts(robot)` are then what that robot
senses at the frame just reached, and `truth()` is every robot's and the ball's truth (WorldTruth). A frame
of a server: advance(); for each claimed robot sense() (and percepts() for `--percepts model`); write() each
answer. With `render_workers` (sim/render_pool.py) the cameras are drawn in worker processes mirroring the
world, byte for byte the images drawn here; `render(robots)` names the cameras of a frame, and without it the
first sense() of a frame draws those of every robot sensed in the frame before. Only clean views are drawn ahead:
each robot's sensor noise and accelerometer are read when that robot is sensed, so the pool changes nothing a
robot senses. A pool that fails is closed (logged, `render_failure` says why) and the cameras are drawn here from
then on: the world does not die of a worker. A placement (place_robot, place_ball) is seen at once, by truth()
and by every robot sensed after it, in this frame too. The same seed and the same calls give the same world,
byte for byte, with or without workers; the seed enters only where noise does (images, accelerometer, the sensor
model), each robot with streams of its own (protocol.random_streams.robot_stream).

Robots collide with each other by their torso boxes, head spheres and paw spheres (sim/robot.py: the legs'
boxes are visual only, as for SimBody's robot, whose physics must not change); a robot's uniform is visual.

Start positions: the rules' kick-off set-up (RULES-2006.md, protocol.field.kickoff_position): red defends the
yellow goal (at -x), blue the sky-blue goal, each team in its own half, the goalie (1) in its goal area, the
kicking team's player 2 just behind the ball on the centre spot. Or a placement file, TOML:

    kick_off = "blue"            # optional: the team kicking off in the default set-up (else ArenaConfig's)
    [red.1]                      # a robot, by colour and number; robots not listed keep the default set-up
    x = -2.4                     # m, field frame (the yellow goal at -x); on the carpet
    y = 0.0                      # m
    theta = 0.0                  # rad, optional (default 0), counter-clockwise from +x
    [ball]                       # optional: the ball (default: the centre spot)
    x = 0.5
    y = 0.0

A bad file (not TOML, an unknown key or table, a robot not in this arena, a position off the carpet) is refused
with a PlacementError naming the file and the entry.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from protocol import field, random_streams
from protocol import robot as spec
from protocol.messages import JointTargets, LinePercepts, Percepts, Pose2D, RobotTruth, SensorFrame, WorldTruth
from sim.camera import Camera
from sim.config import ConfigFieldError, SimConfig, SimConfigError
from sim.falls import down
from sim.lockstep import LockstepWorld
from sim.percept_model import OtherRobot, SimulatedPercepts
from sim.render_pool import RenderPool, RenderPoolError, camera_pose, world_state
from sim.robot import add_robot
from sim.robot_driver import RobotDriver
from sim.world import build_world

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 reads TOML with tomli (a dependency there)
    import tomli as tomllib

COLOURS = ("red", "blue")  # the uniforms, in the order robots are built
TEAM_SIZE = 4  # robots a team at most (RULES-2006.md), numbers 1..4
#: The goal each colour defends (RULES-2006.md: red defends the yellow goal).
DEFENDS: dict[str, str] = {"red": field.YELLOW, "blue": field.SKYBLUE}
MAX_RENDER_WORKERS = 16  # processes
MAX_BALL_SPEED = 10.0  # m/s, the fastest ball place_ball takes (a hard kick is about 2 m/s)
_PAN = spec.JOINT_INDEX["head_pan"]
log = logging.getLogger("sim.arena")


@dataclass(frozen=True, order=True)
class RobotId:
    """A robot of the arena: its uniform colour and player number."""

    colour: str  # "red" or "blue" (the uniform)
    number: int  # 1..4, the player number (1: the goalie)

    def __post_init__(self) -> None:
        if self.colour not in COLOURS:
            raise ValueError(f"RobotId.colour: must be one of {COLOURS}, got {self.colour!r}")
        if isinstance(self.number, bool) or not isinstance(self.number, int) or not 1 <= self.number <= TEAM_SIZE:
            raise ValueError(f"RobotId.number: must be an int in 1..{TEAM_SIZE}, got {self.number!r}")

    @property
    def index(self) -> int:
        """0..7, this robot's place among all possible robots (red 1..4, then blue 1..4): its random streams'."""
        return COLOURS.index(self.colour) * TEAM_SIZE + self.number - 1

    def __str__(self) -> str:
        return f"{self.colour} {self.number}"


class ArenaConfigError(ConfigFieldError):
    """An ArenaConfig field is out of range; `field` names it."""

    settings = "ArenaConfig"


@dataclass(frozen=True)
class ArenaConfig:
    """Settings of a many-robot world. Units: SI; image levels 0..255. The physics and camera settings mean what
    SimConfig's do (and are checked alike)."""

    red: int = 4  # robots in red, 0..4
    blue: int = 4  # robots in blue, 0..4
    seed: int = 0  # seeds every random stream (each robot's image noise, accelerometer, sensor model)
    camera: bool = True  # False: no images rendered (the `--percepts model` runs)
    placement: Path | None = None  # a placement file (module docstring); None: the kick-off set-up
    kick_off: str = "red"  # the team kicking off in the default set-up
    physics_hz: int = 250  # Hz, physics steps per second (a multiple of 125)
    solver_iterations: int = 10
    distortion: float = 1.0  # strength of the radial colour distortion
    noise_sigma: float = 2.0  # image levels, per-pixel sensor noise
    accel_noise: float = 0.05  # m/s^2, accelerometer noise
    render_workers: int = 0  # processes rendering cameras besides this one (sim/render_pool.py); 0: all here
    new_goal: str = ""  # the goal of this colour is the new-goal challenge's frame (sim/world.py); "": none

    def __post_init__(self) -> None:
        for name, most in (("red", TEAM_SIZE), ("blue", TEAM_SIZE), ("render_workers", MAX_RENDER_WORKERS)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= most:
                raise ArenaConfigError(name, f"must be an int in 0..{most}, got {value!r}")
        if self.kick_off not in COLOURS:
            raise ArenaConfigError("kick_off", f"must be one of {COLOURS}, got {self.kick_off!r}")
        if self.new_goal not in ("", *field.GOAL_CENTRES):
            raise ArenaConfigError(
                "new_goal", f"must be '' or one of {tuple(field.GOAL_CENTRES)}, got {self.new_goal!r}"
            )
        if self.new_goal and self.render_workers:  # the workers build the normal goals (sim/render_pool.py)
            raise ArenaConfigError("new_goal", "needs render_workers 0 (the render pool draws the normal goals)")
        if self.placement is not None and not isinstance(self.placement, Path):
            raise ArenaConfigError("placement", f"must be a pathlib.Path or None, got {self.placement!r}")
        try:
            self.sim_config()
        except SimConfigError as error:  # the same checks as SimConfig's, named as ours
            raise ArenaConfigError(error.field, error.text) from None

    def sim_config(self) -> SimConfig:
        """The physics and camera settings as a SimConfig (validated by it)."""
        names = ("seed", "camera", "physics_hz", "solver_iterations", "distortion", "noise_sigma", "accel_noise")
        return SimConfig(**{name: getattr(self, name) for name in names})  # type: ignore[arg-type]

    def robot_ids(self) -> tuple[RobotId, ...]:
        """The robots of this arena: red 1..red, then blue 1..blue."""
        return tuple(
            RobotId(c, n) for c, count in (("red", self.red), ("blue", self.blue)) for n in range(1, count + 1)
        )

    def replace(self, **changes: object) -> ArenaConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


# --- placement ---------------------------------------------------------------------------------------------------


class PlacementError(ValueError):
    """A placement file was refused; the text names the file and the entry."""


@dataclass(frozen=True)
class Placement:
    """Where the robots (x, y, theta: m, m, rad, field frame) and the ball (x, y) start."""

    robots: dict[RobotId, tuple[float, float, float]]
    ball: tuple[float, float]


def kickoff_placement(robots: tuple[RobotId, ...], kick_off: str = "red") -> Placement:
    """The rules' kick-off set-up: each team in its own half, `kick_off`'s player 2 behind the ball on the spot."""
    poses = {}
    for rid in robots:
        x, y, theta = field.kickoff_position(rid.number, kicking=rid.colour == kick_off)
        poses[rid] = field.team_frame(x, y, theta, DEFENDS[rid.colour])
    return Placement(poses, (0.0, 0.0))


def load_placement(path: Path, robots: tuple[RobotId, ...], kick_off: str = "red") -> Placement:
    """A placement file (module docstring) for an arena of `robots`; robots it leaves out keep the kick-off set-up
    (`kick_off` kicking, unless the file names another team)."""
    try:
        doc = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as error:
        raise PlacementError(f"{path}: cannot read: {error}") from None
    except tomllib.TOMLDecodeError as error:
        raise PlacementError(f"{path}: not TOML: {error}") from None
    unknown = sorted(set(doc) - {"kick_off", "ball", *COLOURS})
    if unknown:
        raise PlacementError(f"{path}: [{unknown[0]}]: unknown entry (known: kick_off, ball, red, blue)")
    kick_off = doc.get("kick_off", kick_off)
    if kick_off not in COLOURS:
        raise PlacementError(f"{path}: kick_off: must be one of {COLOURS}, got {kick_off!r}")
    default = kickoff_placement(robots, kick_off)
    poses = dict(default.robots)
    for colour in COLOURS:
        team = doc.get(colour, {})
        if not isinstance(team, dict):
            raise PlacementError(f"{path}: {colour}: must be a table of robots ([{colour}.1] ...)")
        for number, entry in team.items():
            where = f"{path}: [{colour}.{number}]"
            rid = next((r for r in robots if r.colour == colour and str(r.number) == number), None)
            if rid is None:
                here = ", ".join(map(str, robots)) or "none"
                raise PlacementError(f"{where}: no such robot in this arena (robots: {here})")
            x, y, theta = _entry(where, entry, ("x", "y"), ("theta",))
            poses[rid] = (x, y, theta)
    ball = default.ball
    if "ball" in doc:
        ball = _entry(f"{path}: [ball]", doc["ball"], ("x", "y"), ())[:2]  # type: ignore[assignment]
    return Placement(poses, ball)


def _entry(where: str, entry: object, required: tuple[str, ...], optional: tuple[str, ...]) -> tuple[float, ...]:
    """The numbers of one placement entry (required keys, then optional ones defaulting to 0), checked."""
    if not isinstance(entry, dict):
        raise PlacementError(f"{where}: must be a table with {', '.join(required + optional)}")
    unknown = sorted(set(entry) - set(required) - set(optional))
    if unknown:
        raise PlacementError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(required + optional)})")
    values = []
    for key in required + optional:
        if key not in entry and key in required:
            raise PlacementError(f"{where}: {key} is missing")
        value = entry.get(key, 0.0)
        try:
            _check_position(key, value)
        except ValueError as error:
            raise PlacementError(f"{where}: {error}") from None
        values.append(float(value))
    return tuple(values)


def check_pose(x: object, y: object, theta: object, roll: object = 0.0) -> None:
    """A ValueError naming the value unless (x, y) is on the carpet (m) and theta, roll are angles (rad): what
    Arena.place_robot takes (a batch checks every placement with it before it places any)."""
    for key, value in (("x", x), ("y", y), ("theta", theta), ("roll", roll)):
        _check_position(key, value)


def _check_position(key: str, value: object) -> None:
    """A ValueError naming `key` unless `value` is a finite number on the carpet (x, y) or an angle (theta)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{key} must be a finite number, got {value!r}")
    limit = {"x": field.CARPET_LENGTH / 2, "y": field.CARPET_WIDTH / 2}.get(key, 2 * math.pi)  # m, m or rad
    if abs(value) > limit:
        raise ValueError(f"{key} must be within +-{limit:g}, got {value:g}")


# --- the arena ---------------------------------------------------------------------------------------------------


class Arena(LockstepWorld):
    """Many robots in one PyBullet world, in lockstep simulated time (see the module docstring)."""

    def __init__(self, config: ArenaConfig | None = None) -> None:
        self.config = cfg = config if config is not None else ArenaConfig()
        self.robots: tuple[RobotId, ...] = cfg.robot_ids()
        placement = (
            kickoff_placement(self.robots, cfg.kick_off)
            if cfg.placement is None
            else load_placement(cfg.placement, self.robots, cfg.kick_off)
        )
        super().__init__(cfg.physics_hz, cfg.solver_iterations)
        self._pool: RenderPool | None = None
        self._asked: dict[RobotId, int] = {}  # the last frame each robot was sensed (or rendered by name) at
        self._dressed = False  # every uniform is on its robot as the robots are now (for a picture)
        #: Why the render pool failed (it was closed and the cameras are drawn in process since); None: it did not.
        self.render_failure: str | None = None
        try:
            self.world = build_world(self.client, cfg.new_goal)
            self._drivers: dict[RobotId, RobotDriver] = {}
            self._models: dict[RobotId, SimulatedPercepts] = {}
            for rid in self.robots:
                self._drivers[rid] = self._build_robot(rid)
                self._models[rid] = SimulatedPercepts(seed=cfg.seed, robot=rid.index)
            self._pool = (
                RenderPool([rid.colour for rid in self.robots], cfg.physics_hz, cfg.render_workers)
                if cfg.camera and cfg.render_workers
                else None
            )
            self.start_clock(tuple(self._drivers.values()))
            for rid, pose in placement.robots.items():
                self.place_robot(rid, *pose)
            self.place_ball(*placement.ball)
        except BaseException:  # nothing leaks: the workers stopped, the client disconnected
            self.close()
            raise

    def _build_robot(self, rid: RobotId) -> RobotDriver:
        cfg = self.config
        robot = add_robot(self.world, cfg.physics_hz, rid.colour)
        camera = None
        if cfg.camera:
            rng = random_streams.robot_stream(cfg.seed, random_streams.CAMERA, rid.index)
            camera = Camera(self.world, cfg.distortion, cfg.noise_sigma, rng)
        accel_rng = random_streams.robot_stream(cfg.seed, random_streams.ACCELEROMETER, rid.index)
        return RobotDriver(robot, camera, accel_rng, cfg.accel_noise, cfg.physics_hz)

    # --- time -------------------------------------------------------------------------------------------------

    def advance(self) -> None:
        """Run the physics to the next camera frame (k/30 s); every robot executes its own queue, held ones hold."""
        self._check_open()
        self.clock.advance()
        self._dressed = False

    # --- one robot --------------------------------------------------------------------------------------------

    def write(self, robot: RobotId, targets: JointTargets) -> None:
        """Queue joint targets for `robot` (as SimBody.write: rows per motion frame, clamped; a bad shape or a
        non-finite target is refused with a ValueError naming JointTargets.positions)."""
        self._driver(robot).write(targets)

    def sense(self, robot: RobotId) -> SensorFrame:
        """What `robot` senses at the frame just reached (its image rendered if config.camera).

        With render workers, the first robot of a frame whose camera is not drawn yet has it drawn at once with
        those of every robot sensed in the frame before (the claimed ones, as a rule), shared among the workers: a
        caller that senses its robots one by one gets the pool's speed without naming them (`render` names them).
        Only the clean views are drawn ahead: the sensor's noise and the accelerometer are read here, for this
        robot alone, so a robot nobody senses draws nothing, and pooled and in-process runs sense the same."""
        driver = self._driver(robot)
        frame = self._reached()
        if driver.needs_view(frame):
            self._dress()
            if self._pool is not None:
                watched = [rid for rid in self.robots if self._asked.get(rid) == frame - 1]
                self._draw([*watched, robot], frame)
        self._asked[robot] = frame
        return driver.sense(self.clock.step, frame)

    def render(self, robots: Sequence[RobotId] | None = None) -> None:
        """Draw the cameras of `robots` (default: all) for the frame just reached, at once: shared among the
        render workers and this process when there are workers; `sense()` then adds each one's sensor."""
        frame = self._reached()
        chosen = self.robots if robots is None else tuple(robots)
        self._draw(chosen, frame)
        self._asked.update(dict.fromkeys(chosen, frame))

    def _draw(self, robots: Sequence[RobotId], frame: int) -> None:
        """Draw the clean views of `robots`' cameras not yet drawn for `frame` and store them on their drivers:
        with the pool if there is one (in process if it fails: the world does not die of a worker)."""
        todo = [d for d in dict.fromkeys(self._driver(rid) for rid in robots) if d.needs_view(frame)]
        if todo:
            self._dress()
        views = None
        if self._pool is not None and len(todo) > 1:
            state = world_state(self.world, [d.robot for d in self._drivers.values()])
            local = todo[0].camera
            assert local is not None  # a pool only with cameras
            try:
                views = self._pool.render(state, [camera_pose(d.robot) for d in todo], local)
            except RenderPoolError as error:
                self._drop_pool(error)
        if views is None:
            views = [driver.clean_view() for driver in todo]
        for driver, view in zip(todo, views):
            driver.store_view(frame, view)

    def _dress(self) -> None:
        """Put every robot's uniform on it as it stands now, once between a change and a picture (a uniform is a
        body of its own, out of the physics: sim/robot.py)."""
        if not self._dressed:
            for driver in self._drivers.values():
                driver.robot.dress()
            self._dressed = True

    def _drop_pool(self, error: RenderPoolError) -> None:
        """Close a failed pool: from now on every camera is drawn in this process (byte for byte the same)."""
        self.render_failure = str(error)
        log.warning("Arena: render pool failed, cameras drawn in process from now on: %s", error)
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.close()

    def labels(self, robot: RobotId) -> np.ndarray | None:
        """The label image (uint8, sim.labels.Label values) of `robot`'s last sensed frame; None before, or without
        a camera."""
        return self._driver(robot).labels

    def percepts(self, robot: RobotId) -> tuple[Percepts, LinePercepts]:
        """The sensor model's percepts (sim.percept_model) for `robot` at the frame just reached: from its true
        pose and head pan, the ball and the other robots, with its own stream of noise."""
        driver = self._driver(robot)
        frame = self._reached()
        pose, _, _, _ = self._pose(driver)
        pan = float(driver.robot.joint_angles()[_PAN])
        (x, y, _), _ = self.world.ball_state()
        others = []
        for rid, other in self._drivers.items():
            if rid != robot:
                at, _, _, _ = self._pose(other)
                others.append(OtherRobot(rid.colour, at.x, at.y))
        return self._models[robot].sense(self.time, frame, pose, pan, (x, y), others)

    def place_robot(self, robot: RobotId, x: float, y: float, theta: float, roll: float = 0.0) -> None:
        """Teleport `robot` to (x, y, theta), field frame (on the carpet), standing (or limp, if held limp); drops
        its queue. A `roll` (rad) lays it over (as SimBody.place_robot). Seen at once: in truth(), and by every
        robot sensed after it, in this frame too (the frame's views drawn before are dropped)."""
        driver = self._driver(robot)
        check_pose(x, y, theta, roll)
        driver.place(float(x), float(y), float(theta), float(roll))
        self._invalidate()

    def place_ball(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
        """Put the ball at (x, y) on the carpet (field frame), rolling at (vx, vy) m/s (each within 10 m/s). Seen at
        once, as a robot's placement (place_robot)."""
        self._check_open()
        _check_position("x", x)
        _check_position("y", y)
        for key, value in (("vx", vx), ("vy", vy)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(value) <= MAX_BALL_SPEED:
                raise ValueError(f"place_ball: {key} must be a number within +-{MAX_BALL_SPEED:g} m/s, got {value!r}")
        self.world.place_ball(float(x), float(y), float(vx), float(vy))
        self._invalidate()

    def _invalidate(self) -> None:
        """The world was changed between frames: every view and SensorFrame of this frame is stale."""
        for driver in self._drivers.values():
            driver.invalidate()
        self._dressed = False

    def hold(self, robot: RobotId, mode: str) -> None:
        """What `robot` does without a player: "stand" holds the stand pose (queue dropped), "limp" unpowers its
        joints (and a placement keeps it limp); a later write() takes it back."""
        self._driver(robot).hold(mode)

    @property
    def render_pids(self) -> tuple[int, ...]:
        """Process ids of the render workers (none without); for benches."""
        return () if self._pool is None else self._pool.pids

    @property
    def render_local_cpu(self) -> float:
        """s, CPU time this process spent drawing its own share of the render pool's cameras (0 without a pool);
        for benches."""
        return 0.0 if self._pool is None else self._pool.local_cpu

    def body_id(self, robot: RobotId) -> int:
        """`robot`'s PyBullet body id in `client` (for tests and benches that look at contacts)."""
        return self._driver(robot).robot.body

    def refused(self, robot: RobotId) -> int:
        """Writes refused for `robot` so far (bad shape, non-finite target, queue full)."""
        return self._driver(robot).refused

    def pending(self, robot: RobotId) -> int:
        """Motion frames queued for `robot` and not yet executed."""
        return self._driver(robot).pending

    # --- truth ------------------------------------------------------------------------------------------------

    def truth(self) -> WorldTruth:
        """Every robot's and the ball's truth now (ground truth: never for a player)."""
        self._check_open()
        robots = []
        for rid, driver in self._drivers.items():
            pose, height, roll, pitch = self._pose(driver)
            robots.append(RobotTruth(rid.colour, rid.number, pose, height, roll, pitch, down(height, roll, pitch)))
        ball, ball_velocity = self.world.ball_state()
        return WorldTruth(self.time, self.clock.frame - 1, tuple(robots), ball, ball_velocity)

    def _pose(self, driver: RobotDriver) -> tuple[Pose2D, float, float, float]:
        """A robot's pose (field frame), body height (m), roll and pitch (rad)."""
        pos, quat = self.client.getBasePositionAndOrientation(driver.robot.body)
        roll, pitch, yaw = self.client.getEulerFromQuaternion(quat)
        return Pose2D(float(pos[0]), float(pos[1]), float(yaw)), float(pos[2]), float(roll), float(pitch)

    def close(self) -> None:
        """Stop the render workers and disconnect from PyBullet; the arena can no longer be used."""
        if self._pool is not None:
            self._pool.close()
            self._pool = None
        super().close()

    # --- internals ---------------------------------------------------------------------------------------------

    def _driver(self, robot: RobotId) -> RobotDriver:
        self._check_open()
        driver = self._drivers.get(robot) if isinstance(robot, RobotId) else None
        if driver is None:
            here = ", ".join(map(str, self.robots)) or "none"
            raise ValueError(f"Arena: no robot {robot!r} in this world (robots: {here})")
        return driver

    def _reached(self) -> int:
        """The camera frame just reached; a RuntimeError before the first advance()."""
        if self.clock.frame == 0:
            raise RuntimeError("Arena: no camera frame reached yet: call advance() first")
        return self.clock.frame - 1
