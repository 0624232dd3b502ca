"""WalkTrial: the player's MotionManager driving a simulated robot in lockstep, without the rest of the player.

For tests, benchmarks and calibration of the walk: request a walk or a special action for some
simulated seconds and read the simulator's truth against the motion's own odometry. The loop is the
Core's (observe, step up to the next camera frame, write, read) with no camera, vision or dock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.motion.manager import MotionManager
from player.motion.walk_params import WalkParams
from protocol.angles import wrap
from protocol.messages import GroundTruth, HeadRequest, MotionRequest, SensorFrame
from protocol.robot import CAMERA_FPS
from sim.body import SimBody
from sim.config import SimConfig

FALL_TILT = 1.0  # rad of roll or pitch: beyond it the robot has fallen
STANDING_HEIGHT = 0.07  # m, body centre above the carpet when on its legs


def upright(truth: GroundTruth) -> bool:
    """On its legs: neither rolled nor pitched past FALL_TILT, body above STANDING_HEIGHT."""
    return (
        abs(truth.robot_roll) < FALL_TILT
        and abs(truth.robot_pitch) < FALL_TILT
        and truth.robot_height > STANDING_HEIGHT
    )


@dataclass(frozen=True)
class Displacement:
    """A motion in the robot frame at its start: forward, left (m) and turn (rad, CCW)."""

    forward: float
    left: float
    turn: float

    @property
    def distance(self) -> float:
        return math.hypot(self.forward, self.left)


def displacement(x0: float, y0: float, th0: float, x1: float, y1: float, th1: float) -> Displacement:
    """The motion from pose 0 to pose 1, in the frame of pose 0."""
    c, s = math.cos(th0), math.sin(th0)
    dx, dy = x1 - x0, y1 - y0
    return Displacement(c * dx + s * dy, -s * dx + c * dy, wrap(th1 - th0))


class WalkTrial:
    """One simulated robot driven by a MotionManager; `run()` advances simulated time."""

    def __init__(self, params: WalkParams | None = None, seed: int = 0, config: SimConfig | None = None) -> None:
        self.body = SimBody(config or SimConfig(seed=seed, camera=False))
        self.motion = MotionManager(params=params)
        self.frame: SensorFrame = self.body.read()
        self.motion.sync(self.frame.time, self.frame.joints)
        self.falls = 0

    @property
    def time(self) -> float:
        """s, simulated time."""
        return self.frame.time

    def truth(self) -> GroundTruth:
        """The simulator's truth now."""
        return self.body.ground_truth()

    def run(self, seconds: float, request: MotionRequest | None = None, stop_on_fall: bool = False) -> bool:
        """Drive with `request` (default: stand) for `seconds` s; True if the robot stayed upright throughout."""
        request = request or MotionRequest(head=HeadRequest(), special_action="stand")
        end = self.frame.time + seconds
        stayed = True
        while self.frame.time < end - 1e-9:
            self.motion.observe(self.frame)
            self.body.write(self.motion.step(request, self.frame.time + 1.0 / CAMERA_FPS))
            self.frame = self.body.read()
            if stayed and not upright(self.truth()):
                stayed = False
                self.falls += 1
                if stop_on_fall:
                    break
        return stayed

    def walk(self, seconds: float, forward: float = 0.0, left: float = 0.0, turn: float = 0.0) -> bool:
        """Walk at (m/s, m/s, rad/s CCW) for `seconds`; True if upright throughout."""
        return self.run(seconds, MotionRequest(forward, left, turn, HeadRequest(), special_action=""))

    def place(self, x: float = -1.0, y: float = 0.0, theta: float = 0.0, roll: float = 0.0) -> None:
        """Teleport the robot (standing, or lying with `roll`) and start the motion afresh from there."""
        self.body.place_robot(x, y, theta, roll)
        self.motion.walk.reset()
        self.motion.playing = None
        self.frame = self.body.read()
        self.motion.sync(self.frame.time, self.frame.joints)

    def close(self) -> None:
        self.body.close()

    def __enter__(self) -> WalkTrial:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
