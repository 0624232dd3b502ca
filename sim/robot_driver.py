"""RobotDriver: one simulated robot's part of lockstep time, the same for SimBody (one robot) and Arena (many).

Per robot: the queue of joint targets (one row per 8 ms motion frame, protocol.robot.MOTION_FRAME), the target
held when the queue runs dry (or no target at all: limp), the accelerometer and its noise, and the head camera.
The physics steps belong to the world and are shared: sim.lockstep.Lockstep steps a client and starts each
driver's motion frame every 8 ms, so that one robot alone steps exactly as it did before there were many.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from protocol import robot as spec
from protocol.messages import JointTargets, SensorFrame
from protocol.posture import stand_pose
from sim.camera import Camera
from sim.robot import Accelerometer, Robot

_LOWER = np.array([j.lower for j in spec.JOINTS])  # rad
_UPPER = np.array([j.upper for j in spec.JOINTS])  # rad
HOLD_MODES = ("stand", "limp")  # what a robot without a player does (RobotDriver.hold)
MAX_QUEUED = 1250  # motion frames (10 s) a robot's queue may hold: a write beyond it is refused, not queued


def stand_row() -> tuple[float, ...]:
    """The stand pose as one row of joint targets (plain floats: cheap to compare and to hand to PyBullet)."""
    return tuple(float(a) for a in stand_pose())


class RobotDriver:
    """One robot's targets, motion frames and senses; the world around it steps the physics (Lockstep)."""

    def __init__(
        self,
        robot: Robot,
        camera: Camera | None,
        accel_rng: np.random.Generator,
        accel_noise: float,
        physics_hz: int,
    ) -> None:
        self.robot = robot
        self.camera = camera
        #: The last label image (uint8, 160 x 208, sim.labels.Label values); None without a camera.
        self.labels: np.ndarray | None = None
        self._hz = physics_hz
        self._queue: deque[tuple[float, ...]] = deque()  # rad, one row of targets per motion frame
        self._target = stand_row()
        self._limp = False
        self._accel = Accelerometer()
        self._accel_rng = accel_rng
        self._accel_noise = accel_noise
        self._last_read_step = 0
        self._reading: tuple[int, np.ndarray] | None = None  # (camera frame, m/s^2): the frame's accelerometer
        self._view: tuple[int, np.ndarray, np.ndarray] | None = None  # (camera frame, clean YUV, labels)
        self._sensed: SensorFrame | None = None
        self.refused = 0  # writes refused (bad shape, non-finite, queue full)

    @property
    def pending(self) -> int:
        """Motion frames queued and not yet executed."""
        return len(self._queue)

    @property
    def limp(self) -> bool:
        """Whether the joints are unpowered (hold("limp")) until the next queued target runs."""
        return self._limp

    def write(self, targets: JointTargets) -> None:
        """Queue joint targets (rad, frames x 18, JOINTS order), one row per motion frame; clamped to the ranges.

        Rows run in the order written, after those already queued; `targets.time` is not used. A bad shape, a
        non-finite target or more rows than the queue may hold (MAX_QUEUED) is refused with a ValueError naming
        the field, nothing is queued, and `refused` counts it.
        """
        rows = np.asarray(targets.positions, dtype=np.float64)
        if rows.ndim != 2 or rows.shape[1] != spec.NUM_JOINTS:
            self._refuse(f"expected shape (frames, {spec.NUM_JOINTS}), got {rows.shape}")
        if len(self._queue) + len(rows) > MAX_QUEUED:
            self._refuse(f"{len(rows)} rows on {len(self._queue)} queued: more than {MAX_QUEUED} motion frames")
        if not np.all(np.isfinite(rows)):
            self._refuse("every target must be finite")
        self._queue.extend(map(tuple, np.clip(rows, _LOWER, _UPPER).tolist()))

    def _refuse(self, why: str) -> None:
        self.refused += 1
        raise ValueError(f"JointTargets.positions: {why}")

    def motion_frame(self) -> None:
        """Start an 8 ms motion frame: the next queued target, or the one held (nothing while limp and idle)."""
        if self._queue:
            self._target = self._queue.popleft()
            self._limp = False
        if not self._limp:
            self.robot.command(self._target)

    def hold(self, mode: str) -> None:
        """Drop the queue and hold: "stand" servos to the stand pose, "limp" unpowers the joints.

        A later write() takes the robot back at its first motion frame."""
        if mode not in HOLD_MODES:
            raise ValueError(f"hold: mode must be one of {HOLD_MODES}, got {mode!r}")
        self._queue.clear()
        self._target = stand_row()
        self._limp = mode == "limp"
        if self._limp:
            self.robot.relax()

    def place(self, x: float, y: float, theta: float, roll: float = 0.0) -> None:
        """Teleport the robot (stand pose) to (x, y, theta), field frame; drops queued targets and this frame's views.

        A `roll` (rad; +pi/2 lays it on its right side, -pi/2 on its left) drops it lying over instead. A robot
        held limp stays limp (a referee moving a robot without a player does not power it); otherwise it stands.
        The accelerometer starts again at rest: sensed again in this frame, it reads gravity in the new pose."""
        self._queue.clear()
        self._target = stand_row()
        self.robot.reset(x, y, theta, self._target, roll)
        if self._limp:
            self.robot.relax()
        self._accel.reset(np.zeros(3))
        self._reading = None
        self.invalidate()

    def invalidate(self) -> None:
        """Forget this frame's clean view and SensorFrame (the world was changed: a robot or the ball placed), so
        that the next sense() draws the world as it is now; the frame's accelerometer reading is kept."""
        self._sensed = None
        self._view = None

    def sensed(self, frame: int) -> bool:
        """Whether the robot has sensed camera frame `frame` already (and nothing was placed since)."""
        return self._sensed is not None and self._sensed.frame == frame

    def needs_view(self, frame: int) -> bool:
        """Whether sensing camera frame `frame` would draw the camera's clean view (no view stored, not sensed)."""
        stored = self._view is not None and self._view[0] == frame
        return self.camera is not None and not stored and not self.sensed(frame)

    def clean_view(self) -> tuple[np.ndarray, np.ndarray]:
        """The camera's clean image and labels (Camera.clean) from the head's pose now."""
        assert self.camera is not None, "clean_view: the robot has no camera"
        return self.camera.clean(*Camera.pose(*self.robot.head_pose()))

    def store_view(self, frame: int, view: tuple[np.ndarray, np.ndarray]) -> None:
        """Keep `view`, camera frame `frame`'s clean image and labels drawn ahead (here or by sim.render_pool), for
        sense() to add the sensor to: drawing a view draws no noise, so it changes nothing the robot senses."""
        self._view = (frame, view[0], view[1])

    def sense(self, step: int, frame: int) -> SensorFrame:
        """What the robot senses at physics step `step`, camera frame `frame`: its image (the stored clean view of
        the frame, else one drawn now, plus the sensor's noise) if it has a camera, joints and accelerometer.

        Sensing again at the same frame returns the same SensorFrame (no second draw of noise), unless the world
        was changed in between (invalidate): then the image is drawn again, the accelerometer's reading kept."""
        if self._sensed is not None and self._sensed.frame == frame:
            return self._sensed
        robot = self.robot
        if self._reading is None or self._reading[0] != frame:  # once a frame: a finite difference over a frame
            _, rotation = robot.base_pose()
            interval = (step - self._last_read_step) / self._hz
            self._last_read_step = step
            accel = self._accel.sample(robot.base_velocity(), rotation, interval)
            if self._accel_noise > 0:
                accel = accel + self._accel_rng.normal(0.0, self._accel_noise, 3)
            self._reading = (frame, accel.astype(np.float32))
        image = None
        if self.camera is not None:
            view = self._view[1:] if self._view is not None and self._view[0] == frame else self.clean_view()
            image, self.labels = self.camera.sensor(view[0]), view[1]
            self._view = None
        self._sensed = SensorFrame(
            time=step / self._hz,
            frame=frame,
            image=image,
            joints=robot.joint_angles(),
            accel=self._reading[1],
        )
        return self._sensed
