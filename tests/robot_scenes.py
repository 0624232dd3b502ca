"""Arena scenes for judging robot detection (tests/test_vision_robots.py, tests/bench/robots.py).

A camera robot (red 1) stands at a known pose looking ahead; other robots, in red and blue uniforms, and
optionally one without a uniform (sim.robot.add_robot with none, as SimBody's own robot) stand at known
distances and bearings from it. Vision runs on the camera robot's frame with the shipped colour table; the
truth is where each robot's centre is in the camera robot's frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from player.vision.colour_table import load_colour_table
from player.vision.vision import Vision, VisionResult
from protocol.messages import SensorFrame
from sim.arena import Arena, ArenaConfig, RobotId
from sim.robot import Robot, add_robot
from sim.robot_driver import stand_row

CAMERA = RobotId("red", 1)
SETTLE_FRAMES = 8  # camera frames after placing, for the robots to stand still and the head to reach its angle


@dataclass(frozen=True)
class Placed:
    """A robot put in the scene: its uniform ("red", "blue" or "" for none), its centre's distance (m) and
    bearing (rad) from the camera robot, robot frame, and its heading (rad, 0: facing as the camera robot)."""

    uniform: str
    distance: float
    bearing: float
    heading: float = math.pi / 2  # side on: both the top and a side patch show

    @property
    def xy(self) -> tuple[float, float]:
        return self.distance * math.cos(self.bearing), self.distance * math.sin(self.bearing)


class RobotScenes:
    """An arena of red robots, blue robots and (optionally) one robot without a uniform, placed on demand."""

    def __init__(self, red: int = 2, blue: int = 2, plain: bool = True, seed: int = 0) -> None:
        self.arena = Arena(ArenaConfig(red=red, blue=blue, seed=seed))
        self.vision = Vision(load_colour_table())
        self.plain: Robot | None = add_robot(self.arena.world, self.arena.config.physics_hz) if plain else None
        self._parked = 0

    def close(self) -> None:
        self.arena.close()

    def __enter__(self) -> RobotScenes:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def show(
        self, placed: list[Placed], ball: tuple[float, float] | None = None
    ) -> tuple[SensorFrame, VisionResult, np.ndarray]:
        """Place the camera robot at (-1, 0) facing +x, the robots of `placed` (each uniform's robots taken in the
        arena's order; the others parked out of view behind the camera robot), the ball at `ball` (robot frame, or
        out of view); settle; sense and run vision. Returns the frame, vision's result and the label image."""
        arena = self.arena
        origin = (-1.0, 0.0)
        arena.place_robot(CAMERA, *origin, 0.0)
        free = {colour: [r for r in arena.robots if r.colour == colour and r != CAMERA] for colour in ("red", "blue")}
        for p in placed:
            x, y = origin[0] + p.xy[0], origin[1] + p.xy[1]
            theta = p.heading
            if p.uniform == "":
                assert self.plain is not None, "a scene without the plain robot"
                self.plain.reset(x, y, theta, stand_row())
                self.plain.command(stand_row())
                continue
            arena.place_robot(free[p.uniform].pop(0), x, y, theta)
        for k, rid in enumerate(free["red"] + free["blue"]):  # out of view: behind the camera robot, in a row
            arena.place_robot(rid, origin[0] - 1.0, -1.2 + 0.6 * k, 0.0)
        if self.plain is not None and all(p.uniform for p in placed):
            self.plain.reset(origin[0] - 1.0, 1.2, 0.0, stand_row())
            self.plain.command(stand_row())
        if ball is None:
            arena.place_ball(origin[0] - 0.6, 1.6)  # out of view, behind
        else:
            arena.place_ball(origin[0] + ball[0], origin[1] + ball[1])
        for _ in range(SETTLE_FRAMES):
            arena.advance()
        frame = arena.sense(CAMERA)
        labels = arena.labels(CAMERA)
        assert labels is not None
        return frame, self.vision.process(frame), labels.copy()


def robot_percepts(result: VisionResult) -> list[tuple[str, float, float]]:
    """(team colour, distance m, bearing rad) of every robot percept of a vision result."""
    return [(p.name, p.distance, p.bearing) for p in result.percepts.objects if p.kind == "robot"]


def match(
    found: list[tuple[str, float, float]], truth: Placed, bearing_window: float = math.radians(8.0)
) -> tuple[str, float, float] | None:
    """The percept of `found` nearest in bearing to `truth` within `bearing_window` rad, or None."""
    near = [f for f in found if abs(math.remainder(f[2] - truth.bearing, math.tau)) <= bearing_window]
    return min(near, key=lambda f: abs(math.remainder(f[2] - truth.bearing, math.tau))) if near else None
