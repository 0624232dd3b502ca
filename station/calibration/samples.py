"""Labelled camera frames from the simulator: its segmentation (sim.labels.Label) mapped to colour classes.

The camera robot (red 1 of a sim.arena.Arena) is placed at random poses looking at random things of
the field (the ball, a goal, a beacon, a line) with random head angles; the arena's other robots, in
red and blue uniforms, stand in its view or elsewhere on the field, so that the uniforms' patches are
learnt too. Every rendered frame comes with the exact label of each pixel, which
station.calibration.labels turns into the Colour the table should give it. Background and robots'
shells are UNKNOWN: they are samples too (a colour table must not call the hall beyond the carpet
white).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from player.vision.grnn import ColourSamples
from protocol import field
from protocol import robot as spec
from protocol.angles import wrap
from protocol.messages import JointTargets
from protocol.posture import stand_pose
from sim.arena import Arena, ArenaConfig, RobotId
from station.calibration.labels import colours_from_labels

FRAMES_PER_POSE = 3  # camera frames rendered at each random pose (the head is still moving in the first ones)
BALL_NEAR = 0.6  # probability that the ball is put in front of the robot (else anywhere on the carpet)
MARGIN = 0.15  # m, the robot stays this far inside the field lines (clear of goals and beacons)
CAMERA_ROBOT = RobotId("red", 1)  # the robot whose camera renders the frames
OTHERS = 3  # robots besides it: red 2, blue 1, blue 2
IN_VIEW = 0.7  # probability that another robot is put in the camera's view (else anywhere on the field)
VIEW_DISTANCE = (0.3, 2.5)  # m, from the camera robot, of a robot put in view
VIEW_HALF_ANGLE = 0.5  # rad, either side of the head's direction
ROBOT_CLEARANCE = 0.4  # m, between robot centres (teleported robots must not overlap)
BALL_CLEARANCE = 0.25  # m, between a robot centre and the ball
SPOT_ATTEMPTS = 200  # random spots tried per robot (the first half in view, when it is to be in view)


@dataclass(frozen=True)
class LabelledFrame:
    """One camera image (H x W x 3 uint8 YUV) with the true Colour (H x W uint8) and sim Label of each pixel."""

    yuv: np.ndarray
    colours: np.ndarray
    labels: np.ndarray

    def samples(self) -> ColourSamples:
        """Every pixel of the frame as a training sample."""
        return ColourSamples.from_image(self.yuv, self.colours)


def frames_samples(frames: list[LabelledFrame], count: int, rng: np.random.Generator) -> ColourSamples:
    """`count` samples drawn from the pixels of `frames`, spread evenly over the colour classes."""
    return ColourSamples.concat([f.samples() for f in frames]).balanced(count, rng)


def _targets() -> list[tuple[float, float, float]]:
    """Points worth looking at (x, y, height): goal mouths, beacons' bands, field line spots."""
    points = [(gx, gy, field.GOAL_HEIGHT / 2) for gx, gy in field.GOAL_CENTRES.values()]
    points += [(b.x, b.y, field.BEACON_TOP / 2) for b in field.BEACONS]
    hx, hy = field.FIELD_LENGTH / 2, field.FIELD_WIDTH / 2
    points += [(0.0, 0.0, 0.0), (0.0, hy, 0.0), (0.0, -hy, 0.0), (hx - field.PENALTY_BOX_DEPTH, 0.0, 0.0)]
    points += [(-hx + field.PENALTY_BOX_DEPTH, 0.0, 0.0)]
    return points


class SimFrameSource:
    """Renders labelled frames from a local arena at random robot and head poses (seeded)."""

    def __init__(self, seed: int = 0, distortion: float = 1.0, noise_sigma: float = 2.0) -> None:
        config = ArenaConfig(
            red=1 + OTHERS // 2, blue=OTHERS - OTHERS // 2, seed=seed, distortion=distortion, noise_sigma=noise_sigma
        )
        self.arena = Arena(config)
        self._others = [rid for rid in self.arena.robots if rid != CAMERA_ROBOT]
        self._rng = np.random.default_rng(seed)
        self._targets = _targets()

    def close(self) -> None:
        self.arena.close()

    def __enter__(self) -> SimFrameSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _new_pose(self) -> None:
        """Put the robot somewhere in the field facing a random target, the ball near it, the head aimed, and the
        other robots in its view or elsewhere, none overlapping."""
        rng = self._rng
        tx, ty, tz = self._targets[rng.integers(len(self._targets))]
        hx, hy = field.FIELD_LENGTH / 2 - MARGIN, field.FIELD_WIDTH / 2 - MARGIN
        distance, bearing = rng.uniform(0.4, 3.5), rng.uniform(-math.pi, math.pi)
        x = float(np.clip(tx + distance * math.cos(bearing), -hx, hx))
        y = float(np.clip(ty + distance * math.sin(bearing), -hy, hy))
        to_target = math.atan2(ty - y, tx - x)
        theta = to_target + rng.normal(0.0, 0.3)
        self.arena.place_robot(CAMERA_ROBOT, x, y, theta)
        if rng.random() < BALL_NEAR:
            d, a = rng.uniform(0.25, 2.0), theta + rng.uniform(-0.5, 0.5)
            bx, by = x + d * math.cos(a), y + d * math.sin(a)
        else:
            bx, by = rng.uniform(-hx, hx), rng.uniform(-hy, hy)
        cx, cy = field.CARPET_LENGTH / 2 - 0.05, field.CARPET_WIDTH / 2 - 0.05
        ball = (float(np.clip(bx, -cx, cx)), float(np.clip(by, -cy, cy)))
        self.arena.place_ball(*ball)
        # Head: pan towards the target (the body's heading is noisy), tilt down by more when it is near.
        pose = stand_pose().astype(np.float64)
        pan = wrap(to_target - theta) + rng.normal(0.0, 0.25)
        tilt = -math.atan2(0.25 - tz, math.hypot(tx - x, ty - y)) + rng.normal(0.0, 0.25)
        for joint, value in (("head_pan", pan), ("head_tilt", tilt), ("head_nod", rng.uniform(-0.1, 0.4))):
            pose[spec.JOINT_INDEX[joint]] = spec.JOINTS[spec.JOINT_INDEX[joint]].clamp(value)
        self.arena.write(CAMERA_ROBOT, JointTargets(np.tile(pose, (FRAMES_PER_POSE * 5, 1)).astype(np.float32)))
        placed = [(x, y)]
        for rid in self._others:
            ox, oy = self._free_spot(placed, ball, (x, y, theta + pan), hx, hy)
            placed.append((ox, oy))
            self.arena.place_robot(rid, ox, oy, float(rng.uniform(-math.pi, math.pi)))

    def _free_spot(
        self,
        placed: list[tuple[float, float]],
        ball: tuple[float, float],
        view: tuple[float, float, float],
        hx: float,
        hy: float,
    ) -> tuple[float, float]:
        """A robot's spot (field frame) clear of the robots `placed` and the ball: in the view (x, y, direction)
        with probability IN_VIEW, else anywhere on the field (where four robots and a ball always leave room)."""
        rng = self._rng
        near = rng.random() < IN_VIEW
        for attempt in range(SPOT_ATTEMPTS):
            if near and attempt < SPOT_ATTEMPTS // 2:
                d, a = rng.uniform(*VIEW_DISTANCE), view[2] + rng.uniform(-VIEW_HALF_ANGLE, VIEW_HALF_ANGLE)
                spot = (
                    float(np.clip(view[0] + d * math.cos(a), -hx, hx)),
                    float(np.clip(view[1] + d * math.sin(a), -hy, hy)),
                )
            else:
                spot = (float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy)))
            clear = all(math.dist(spot, p) >= ROBOT_CLEARANCE for p in placed)
            if clear and math.dist(spot, ball) >= BALL_CLEARANCE:
                return spot
        raise RuntimeError(f"SimFrameSource: no clear spot for a robot in {SPOT_ATTEMPTS} attempts")

    def frames(
        self,
        count: int,
        progress: Callable[[int, int], None] | None = None,
        stop: threading.Event | None = None,
    ) -> list[LabelledFrame]:
        """`count` labelled frames; `progress(done, count)` after each; stops early when `stop` is set."""
        out: list[LabelledFrame] = []
        while len(out) < count and not (stop is not None and stop.is_set()):
            if len(out) % FRAMES_PER_POSE == 0:
                self._new_pose()
            self.arena.advance()
            frame = self.arena.sense(CAMERA_ROBOT)
            labels = self.arena.labels(CAMERA_ROBOT)
            assert frame.image is not None and labels is not None
            labels = labels.copy()
            out.append(LabelledFrame(frame.image, colours_from_labels(labels), labels))
            if progress is not None:
                progress(len(out), count)
        return out


def render_frames(
    count: int,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
    stop: threading.Event | None = None,
) -> list[LabelledFrame]:
    """`count` labelled frames from a fresh arena seeded with `seed` (radial distortion on)."""
    with SimFrameSource(seed) as source:
        return source.frames(count, progress, stop)
