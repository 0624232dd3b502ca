"""Lockstep: a world's simulated clock, the same for SimBody (one robot) and Arena (many).

Time runs in physics steps (SimConfig.physics_hz). Every 8 ms motion frame (protocol.robot.MOTION_FRAME) starts
each robot's next target (sim.robot_driver.RobotDriver.motion_frame) before the step; camera frame k is taken at
the first physics step at or after k/30 s (exact integers, no drift).
"""

from __future__ import annotations

from collections.abc import Sequence
from types import TracebackType
from typing import TypeVar

import pybullet
from pybullet_utils.bullet_client import BulletClient

from protocol import robot as spec
from sim.robot_driver import RobotDriver
from sim.world import configure_physics

CAMERA_FPS = round(spec.CAMERA_FPS)  # frames per second, an integer for exact frame times


def frame_step(frame: int, physics_hz: int) -> int:
    """The physics step camera frame `frame` is taken at: the first at or after frame / 30 s."""
    return -(-frame * physics_hz // CAMERA_FPS)


class Lockstep:
    """Steps a client's physics from camera frame to camera frame, giving `drivers` their 8 ms motion frames."""

    def __init__(self, client: BulletClient, physics_hz: int, drivers: Sequence[RobotDriver]) -> None:
        self.physics_hz = physics_hz
        self.step = 0  # physics steps done
        self.frame = 0  # number of the next camera frame
        self._drivers = tuple(drivers)
        self._steps_per_motion = round(physics_hz * spec.MOTION_FRAME)
        self._step_simulation = client.stepSimulation  # bound once: BulletClient makes a partial per access

    @property
    def time(self) -> float:
        """s, simulated time now."""
        return self.step / self.physics_hz

    def advance(self) -> int:
        """Run the physics to camera frame `frame`, each driver starting a motion frame every 8 ms; returns that
        frame's number (`frame` is then the next one)."""
        until = frame_step(self.frame, self.physics_hz)
        step, spm, drivers, step_simulation = self.step, self._steps_per_motion, self._drivers, self._step_simulation
        while step < until:
            if step % spm == 0:
                for driver in drivers:
                    driver.motion_frame()
            step_simulation()
            step += 1
        self.step = step
        self.frame += 1
        return self.frame - 1


_World = TypeVar("_World", bound="LockstepWorld")


class LockstepWorld:
    """What SimBody and Arena share: a PyBullet client of their own (DIRECT, physics configured), its Lockstep
    clock (`start_clock` once the robots are built), simulated time and frame, and closing."""

    def __init__(self, physics_hz: int, solver_iterations: int) -> None:
        self.client = BulletClient(pybullet.DIRECT)
        self._closed = False
        self._physics_hz = physics_hz
        self._clock: Lockstep | None = None
        configure_physics(self.client, physics_hz, solver_iterations)

    def start_clock(self, drivers: Sequence[RobotDriver]) -> Lockstep:
        """The world's clock, stepping `drivers` (every robot of the world), from step 0."""
        self._clock = Lockstep(self.client, self._physics_hz, drivers)
        return self._clock

    @property
    def clock(self) -> Lockstep:
        """The world's Lockstep clock."""
        if self._clock is None:
            raise RuntimeError(f"{type(self).__name__}: the clock has not started")
        return self._clock

    @property
    def time(self) -> float:
        """s, simulated time now."""
        return self.clock.time

    @property
    def frame(self) -> int:
        """Number of the next camera frame (the one the next read() or advance() reaches)."""
        return self.clock.frame

    def close(self) -> None:
        """Disconnect from PyBullet; the world can no longer be used."""
        if not self._closed:
            self._closed = True
            self.client.disconnect()

    def __enter__(self: _World) -> _World:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"{type(self).__name__} is closed")
