"""MotionRun: the player's MotionManager alone driving a simulated robot, for tests, benchmarks and calibration.

Request a walk or a special action for some simulated seconds and read the simulator's truth against the
motion's own odometry: sim.harness's loop with station.player_controllers' MotionController, no camera,
vision or dock. Not the gait training's trials (sim.training_supervisor), nor the robot's beacon-to-beacon
trials (the player's walk_trial command).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.motion.manager import MotionManager
from player.motion.walk_params import WalkParams
from protocol.angles import wrap
from protocol.messages import HeadRequest, MotionRequest
from sim.body import SimBody
from sim.config import SimConfig
from sim.harness import BodyOwner, Harness
from station.player_controllers import STAND, MotionController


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


class MotionRun(BodyOwner):
    """One simulated robot driven by a MotionManager; `run()` advances simulated time."""

    def __init__(self, params: WalkParams | None = None, seed: int = 0, config: SimConfig | None = None) -> None:
        self.controller = MotionController(params)
        self.harness = Harness(SimBody(config or SimConfig(seed=seed, camera=False)), self.controller)
        self.body = self.harness.body
        self.harness.settle(0.0)  # the first frame, read now: a run's seconds count from the frame in hand
        self.falls = 0  # runs in which the robot went down (sim.falls)

    @property
    def motion(self) -> MotionManager:
        """The player's motion engine (its parameters, actions, odometry)."""
        return self.controller.motion

    def run(self, seconds: float, request: MotionRequest | None = None) -> bool:
        """Drive with `request` (default: stand) for `seconds` s; True if the robot stayed up throughout."""
        self.controller.request = request or STAND
        fell = self.harness.run(seconds).fell
        self.falls += fell
        return not fell

    def walk(self, seconds: float, forward: float = 0.0, left: float = 0.0, turn: float = 0.0) -> bool:
        """Walk at (m/s, m/s, rad/s CCW) for `seconds`; True if up throughout."""
        return self.run(seconds, MotionRequest(forward, left, turn, HeadRequest(), special_action=""))

    def place(self, x: float = -1.0, y: float = 0.0, theta: float = 0.0, roll: float = 0.0) -> None:
        """Teleport the robot (standing, or lying with `roll`) and start the motion afresh from there."""
        self.harness.place(x, y, theta, roll)
        self.harness.settle(0.0)  # the frame it lands on, as in __init__
