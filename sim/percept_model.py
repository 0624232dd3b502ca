"""SimulatedPercepts: a stand-in for vision, percepts computed from ground truth with noise (not from images).

Where vision (report Chapter 3) is not wanted (runs without a camera: the localization harness,
benchmarks, `cerberus-player --sim-percepts`), Percepts and LinePercepts come from this sensor
model instead of the camera image: for the true robot pose and head pan, every landmark (beacon,
goal centre) and the ball within the camera's horizontal field of view and distance range is seen
with probability `detection`, at its true distance and bearing plus noise: a distance error
relative to the distance and growing with it (vision judges distance from apparent size, and a
pixel's error matters more the smaller the object: 2.5 % at 1 m, 7.5 % at 3 m), and an absolute
bearing error (head angles and body sway); now and then (`false_rate`) a percept carries the wrong
landmark's name, as a misread beacon would. Other robots (a many-robot world's: their uniform and true
position, given by the caller) are seen by the same rules, within `robot_max_distance`, as vision's robot percepts
(player.vision.robots: kind "robot", named by the uniform, "red" or "blue", distance and bearing to the robot's
centre), nearest first after the other objects; their uniform is never misread. Field lines are clipped to
the ground the camera sees (a trapezoid in front of the head, from `line_near` to `line_far`),
their ends blurred with noise. Occlusion (a robot hiding the ball or another robot), the image and the camera's
tilt are not modelled.
Everything is seeded: the same seed and the same poses give the same percepts (the sensor model's own
stream of the seed, protocol.random_streams: not the one MCL draws from the same seed; in a many-robot world,
sim.arena, each robot has a stream of its own). The model's input is a robot's true pose and head pan, wherever
they come from: SimBody's ground truth (StandIn) or a many-robot world's truth (sim.arena.Arena.percepts).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from protocol import field, random_streams
from protocol import robot as spec
from protocol.angles import wrap
from protocol.messages import GroundTruth, LinePercept, LinePercepts, Percept, Percepts, Pose2D, SensorFrame

_PAN = spec.JOINT_INDEX["head_pan"]


@dataclass(frozen=True)
class PerceptModelConfig:
    """The sensor model's settings (SI units)."""

    field_of_view: float = spec.CAMERA_FOV_H  # rad, horizontal
    min_distance: float = 0.15  # m
    max_distance: float = 4.5  # m, landmarks farther are not seen
    ball_max_distance: float = 3.0  # m
    robot_max_distance: float = 3.0  # m, farther robots are not seen (vision finds few beyond: tests/bench/robots.py)
    detection: float = 0.9  # probability that a landmark in view is seen in a frame
    distance_noise: float = 0.025  # relative standard deviation of a distance 1 m away; grows with the distance
    bearing_noise: float = math.radians(2.0)  # rad, standard deviation of a bearing
    false_rate: float = 0.02  # probability per percept that it names the wrong landmark
    confidence: float = 0.9  # reported confidence of every percept
    lines: bool = True  # see field lines
    line_near: float = 0.25  # m, nearest ground in view, along the camera's axis
    line_far: float = 1.6  # m, farthest ground lines are seen on
    line_noise: float = 0.02  # m, standard deviation of each end of a seen line
    line_min_length: float = 0.15  # m, shorter pieces are not seen
    line_confidence: float = 0.8


LANDMARKS: tuple[tuple[str, str, float, float], ...] = tuple(
    [("beacon", b.name, b.x, b.y) for b in field.BEACONS]
    + [("goal", name, x, y) for name, (x, y) in field.GOAL_CENTRES.items()]
)
SEGMENTS = np.array([(s.x0, s.y0, s.x1, s.y1) for s in field.line_segments()])
ROBOT = "robot"  # Percept.kind of a robot (as player.vision.robots names it)


@dataclass(frozen=True)
class OtherRobot:
    """Another robot of the world, as the sensor model needs it: its uniform and its true position."""

    uniform: str  # "red" or "blue"
    x: float  # m, field frame
    y: float  # m


class SimulatedPercepts:
    """Percepts and line percepts of one frame from the true pose (see the module docstring)."""

    def __init__(self, config: PerceptModelConfig | None = None, seed: int = 0, robot: int | None = None) -> None:
        """`robot`: that robot's own stream (>= 0) in a many-robot world; None: the single robot's stream."""
        self.config = config if config is not None else PerceptModelConfig()
        key = random_streams.PERCEPT_MODEL  # not MCL's stream of the same seed
        self.rng = random_streams.stream(seed, key) if robot is None else random_streams.robot_stream(seed, key, robot)

    def sense(
        self,
        time: float,
        frame: int,
        robot: Pose2D,
        pan: float,
        ball: tuple[float, float] | None = None,
        others: Sequence[OtherRobot] = (),
    ) -> tuple[Percepts, LinePercepts]:
        """What the robot at `robot` (field frame) with the head panned `pan` (rad, CCW) sees; `others`: the other
        robots of its world (not itself)."""
        cfg, rng = self.config, self.rng
        objects: list[Percept] = []
        targets = list(LANDMARKS)
        if ball is not None:
            targets.append(("ball", "ball", ball[0], ball[1]))
        for kind, name, x, y in targets:
            far = cfg.ball_max_distance if kind == "ball" else cfg.max_distance
            seen = self._detected(robot, pan, x, y, far)
            if seen is None:
                continue
            if kind != "ball" and rng.random() < cfg.false_rate:
                kind, name = LANDMARKS[rng.integers(len(LANDMARKS))][:2]  # a misread: any landmark's name
            position = None if kind == "ball" else next((px, py) for _, n, px, py in LANDMARKS if n == name)
            objects.append(Percept(kind, name, *self._noisy(*seen), cfg.confidence, position))
        robots = []
        for other in others:
            seen = self._detected(robot, pan, other.x, other.y, cfg.robot_max_distance)
            if seen is not None:
                robots.append(Percept(ROBOT, other.uniform, *self._noisy(*seen), cfg.confidence))
        objects.extend(sorted(robots, key=lambda p: p.distance))  # nearest first, as vision gives them
        lines = self._lines(robot, pan) if cfg.lines else ()
        return Percepts(time, frame, tuple(objects)), LinePercepts(time, frame, lines)

    def _detected(self, robot: Pose2D, pan: float, x: float, y: float, far: float) -> tuple[float, float] | None:
        """The true distance (m) and bearing (rad) of the field point (x, y) from the robot at `robot`, head panned
        `pan`, if it is seen this frame; None when it lies out of view (beyond the field of view, nearer than
        min_distance, farther than `far` m) or is missed (1 - detection)."""
        cfg = self.config
        dx, dy = x - robot.x, y - robot.y
        d = math.hypot(dx, dy)
        bearing = wrap(math.atan2(dy, dx) - robot.theta)
        if not cfg.min_distance <= d <= far or abs(wrap(bearing - pan)) > cfg.field_of_view / 2:
            return None
        return None if self.rng.random() > cfg.detection else (d, bearing)

    def _noisy(self, d: float, bearing: float) -> tuple[float, float]:
        """A true distance (m) and bearing (rad) as seen: with the distance's relative and the bearing's noise."""
        cfg, rng = self.config, self.rng
        relative = cfg.distance_noise * d  # distance from apparent size: a pixel's error weighs more far away
        seen_d = max(0.01, d * (1.0 + relative * rng.standard_normal()))
        return seen_d, wrap(bearing + cfg.bearing_noise * rng.standard_normal())

    def sense_frame(
        self, frame: SensorFrame, robot: Pose2D, ball: tuple[float, float] | None, others: Sequence[OtherRobot] = ()
    ) -> tuple[Percepts, LinePercepts]:
        """`sense` with the time, frame number and measured head pan of a SensorFrame."""
        return self.sense(frame.time, frame.frame, robot, float(frame.joints[_PAN]), ball, others)

    def _lines(self, robot: Pose2D, pan: float) -> tuple[LinePercept, ...]:
        cfg, rng = self.config, self.rng
        yaw = robot.theta + pan
        c, s = math.cos(yaw), math.sin(yaw)
        out = []
        for x0, y0, x1, y1 in SEGMENTS:
            # The segment in the camera's ground frame (x along the view, y left), clipped to the trapezoid.
            a = _to_frame(x0 - robot.x, y0 - robot.y, c, s)
            b = _to_frame(x1 - robot.x, y1 - robot.y, c, s)
            clipped = _clip(a, b, cfg.line_near, cfg.line_far, math.tan(cfg.field_of_view / 2))
            if clipped is None:
                continue
            (ax, ay), (bx, by) = clipped
            if math.hypot(bx - ax, by - ay) < cfg.line_min_length:
                continue
            # Back to the robot frame (rotate by the pan), then blur the ends.
            cp, sp = math.cos(pan), math.sin(pan)
            ends = [(cp * u - sp * v, sp * u + cp * v) for u, v in ((ax, ay), (bx, by))]
            blur = cfg.line_noise * rng.standard_normal(4)
            ends = [(u + blur[2 * i], v + blur[2 * i + 1]) for i, (u, v) in enumerate(ends)]
            ends.sort(key=lambda e: math.hypot(*e))  # nearer end first
            (u0, v0), (u1, v1) = ends
            dx, dy = u1 - u0, v1 - v0
            length = math.hypot(dx, dy)
            normal_distance = (u0 * dy - v0 * dx) / length  # signed distance of the origin to the line
            nx, ny = dy / length, -dx / length
            if normal_distance < 0:
                nx, ny, normal_distance = -nx, -ny, -normal_distance
            out.append(
                LinePercept(
                    u0, v0, u1, v1, normal_distance, math.atan2(ny, nx), (0.0, 0.0, 0.0, 0.0), 0, cfg.line_confidence
                )
            )
        return tuple(out)


def _to_frame(dx: float, dy: float, c: float, s: float) -> tuple[float, float]:
    return c * dx + s * dy, -s * dx + c * dy


def _clip(
    a: tuple[float, float], b: tuple[float, float], near: float, far: float, slope: float
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """Liang-Barsky: the part of segment a-b with near <= x <= far and |y| <= slope x, or None."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    t0, t1 = 0.0, 1.0
    # Each half-plane as p t <= q.
    planes = ((-dx, ax - near), (dx, far - ax), (dy - slope * dx, slope * ax - ay), (-dy - slope * dx, slope * ax + ay))
    for p, q in planes:
        if p == 0.0:
            if q < 0.0:
                return None
            continue
        t = q / p
        if p < 0.0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 > t1:
            return None
    return (ax + t0 * dx, ay + t0 * dy), (ax + t1 * dx, ay + t1 * dy)


class _SeededConfig(Protocol):
    seed: int


class TruthSource(Protocol):
    """What StandIn reads: a single-robot world's truth and its seed (SimBody is one)."""

    @property
    def config(self) -> _SeededConfig: ...

    def ground_truth(self) -> GroundTruth: ...


class StandIn:
    """Vision's stand-in for a player on a SimBody: each frame's percepts from the body's ground truth.

    Without a `model`, the sensor model is seeded with the body's seed (SimConfig.seed): another seed, other
    percepts."""

    def __init__(self, body: TruthSource, model: SimulatedPercepts | None = None) -> None:
        self.body = body
        self.model = model if model is not None else SimulatedPercepts(seed=body.config.seed)

    def __call__(self, frame: SensorFrame) -> tuple[Percepts, LinePercepts]:
        truth = self.body.ground_truth()
        return self.model.sense_frame(frame, truth.robot, truth.ball[:2])
