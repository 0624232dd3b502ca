"""SimBody: the simulated robot as a player Body (player/body.py), in lockstep simulated time.

Time runs in physics steps (SimConfig.physics_hz). Every 8 ms motion frame (protocol.robot.MOTION_FRAME)
starts by applying the next queued joint target (the last one is held when the queue is empty);
camera frame k is taken at the first physics step at or after k/30 s. `read()` advances to the next
camera frame and returns what the robot senses: the YUV image, measured joint angles and the
accelerometer (odometry is the player's, from its executed walk). `ground_truth()` is the
simulator's truth, kept apart. The robot's own part (queue, held target, accelerometer, camera) is a
sim.robot_driver.RobotDriver, the same one each robot of a many-robot world (sim.arena) has.
"""

from __future__ import annotations

import numpy as np

from protocol import random_streams
from protocol.messages import GroundTruth, JointTargets, Pose2D, SensorFrame
from sim.camera import Camera
from sim.config import SimConfig
from sim.lockstep import LockstepWorld
from sim.referee import Referee
from sim.robot import add_robot
from sim.robot_driver import RobotDriver
from sim.world import build_world


class SimBody(LockstepWorld):
    """A simulated ERS-7-like robot on the field; implements player.body.Body structurally.

    Extras for tests, training and monitors: `labels` (the last ground-truth label image, see
    sim.labels.Label), `place_robot`, `place_ball`, `time`, `frame`, `pending` (queued motion frames),
    and `referee` (a sim.referee.Referee that, when set, watches the ball every camera frame).
    """

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config if config is not None else SimConfig()
        cfg = self.config
        # The streams SeedSequence(seed).spawn(3) gave (the middle one was the retired odometry's): a seed gives
        # the images it gave.
        rng_camera = random_streams.stream(cfg.seed, random_streams.CAMERA)
        rng_accel = random_streams.stream(cfg.seed, random_streams.ACCELEROMETER)
        super().__init__(cfg.physics_hz, cfg.solver_iterations)
        self.world = build_world(self.client)
        self.robot = add_robot(self.world, cfg.physics_hz)
        self.camera = Camera(self.world, cfg.distortion, cfg.noise_sigma, rng_camera) if cfg.camera else None
        self._driver = RobotDriver(self.robot, self.camera, rng_accel, cfg.accel_noise, cfg.physics_hz)
        self.start_clock((self._driver,))
        #: Watches the ball once per camera frame, before the robot senses it; None: nobody does.
        self.referee: Referee | None = None
        self.place_robot(*cfg.start_pose)
        self.place_ball(*cfg.ball)

    # --- Body -----------------------------------------------------------------------------

    def read(self) -> SensorFrame:
        """Advance to the next camera frame (k/30 s) executing queued targets; return what the robot senses."""
        self._check_open()
        frame = self.clock.advance()
        if self.referee is not None:  # before sensing: the frame shows the ball where the referee put it
            self._follow_referee(self.referee)
        return self._driver.sense(self.clock.step, frame)

    def write(self, targets: JointTargets) -> None:
        """Queue joint targets (rad, frames x 18, JOINTS order), one row per motion frame; clamped to the ranges.

        Rows run in the order written, after those already queued; `targets.time` is not used.
        """
        self._check_open()
        self._driver.write(targets)

    def ground_truth(self) -> GroundTruth:
        """The simulator's truth now: robot pose (field frame), body height, roll, pitch, ball state."""
        self._check_open()
        pos, quat = self.client.getBasePositionAndOrientation(self.robot.body)
        roll, pitch, yaw = self.client.getEulerFromQuaternion(quat)
        ball, ball_velocity = self.world.ball_state()
        return GroundTruth(
            time=self.time,
            robot=Pose2D(float(pos[0]), float(pos[1]), float(yaw)),
            robot_height=float(pos[2]),
            robot_roll=float(roll),
            robot_pitch=float(pitch),
            ball=ball,
            ball_velocity=ball_velocity,
        )

    # --- extras ---------------------------------------------------------------------------

    @property
    def pending(self) -> int:
        """Motion frames queued and not yet executed."""
        return self._driver.pending

    @property
    def labels(self) -> np.ndarray | None:
        """The last label image (uint8, 160 x 208, sim.labels.Label values); None without a camera."""
        return self._driver.labels

    def place_robot(self, x: float, y: float, theta: float, roll: float = 0.0) -> None:
        """Teleport the robot, standing (stand_pose), to (x, y, theta) in the field frame; drops queued targets.

        A `roll` (rad; +pi/2 lays it on its right side, -pi/2 on its left) drops it lying over instead.
        """
        self._check_open()
        self._driver.place(x, y, theta, roll)

    def place_ball(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
        """Put the ball at (x, y) on the carpet (field frame), rolling at (vx, vy) m/s."""
        self._check_open()
        self.world.place_ball(x, y, vx, vy)

    def _follow_referee(self, referee: Referee) -> None:
        """Ask `referee` for its decision on the ball now and carry it out; the robot is left alone."""
        (x, y, _), _ = self.world.ball_state()
        placement = referee.decide(self.time, x, y)
        if placement is not None:
            self.place_ball(placement.x, placement.y)
