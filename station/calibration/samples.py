"""Labelled camera frames from the simulator: its segmentation (sim.labels.Label) mapped to colour classes.

The simulated robot is placed at random poses looking at random things of the field (the ball, a
goal, a beacon, a line) with random head angles; every rendered frame comes with the exact label of
each pixel, which station.calibration.labels turns into the Colour the table should give it.
Background and robots are UNKNOWN: they are samples too (a colour table must not call the hall
beyond the carpet white).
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
from sim.body import SimBody
from sim.config import SimConfig
from station.calibration.labels import colours_from_labels

FRAMES_PER_POSE = 3  # camera frames rendered at each random pose (the head is still moving in the first ones)
BALL_NEAR = 0.6  # probability that the ball is put in front of the robot (else anywhere on the carpet)
MARGIN = 0.15  # m, the robot stays this far inside the field lines (clear of goals and beacons)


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
    """Renders labelled frames from a local simulator at random robot and head poses (seeded)."""

    def __init__(self, seed: int = 0, distortion: float = 1.0, noise_sigma: float = 2.0) -> None:
        self.body = SimBody(SimConfig(seed=seed, camera=True, distortion=distortion, noise_sigma=noise_sigma))
        self._rng = np.random.default_rng(seed)
        self._targets = _targets()

    def close(self) -> None:
        self.body.close()

    def __enter__(self) -> SimFrameSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _new_pose(self) -> None:
        """Put the robot somewhere in the field facing a random target, the ball near it, the head aimed."""
        rng = self._rng
        tx, ty, tz = self._targets[rng.integers(len(self._targets))]
        hx, hy = field.FIELD_LENGTH / 2 - MARGIN, field.FIELD_WIDTH / 2 - MARGIN
        distance, bearing = rng.uniform(0.4, 3.5), rng.uniform(-math.pi, math.pi)
        x = float(np.clip(tx + distance * math.cos(bearing), -hx, hx))
        y = float(np.clip(ty + distance * math.sin(bearing), -hy, hy))
        to_target = math.atan2(ty - y, tx - x)
        theta = to_target + rng.normal(0.0, 0.3)
        self.body.place_robot(x, y, theta)
        if rng.random() < BALL_NEAR:
            d, a = rng.uniform(0.25, 2.0), theta + rng.uniform(-0.5, 0.5)
            bx, by = x + d * math.cos(a), y + d * math.sin(a)
        else:
            bx, by = rng.uniform(-hx, hx), rng.uniform(-hy, hy)
        cx, cy = field.CARPET_LENGTH / 2 - 0.05, field.CARPET_WIDTH / 2 - 0.05
        self.body.place_ball(float(np.clip(bx, -cx, cx)), float(np.clip(by, -cy, cy)))
        # Head: pan towards the target (the body's heading is noisy), tilt down by more when it is near.
        pose = stand_pose().astype(np.float64)
        pan = wrap(to_target - theta) + rng.normal(0.0, 0.25)
        tilt = -math.atan2(0.25 - tz, math.hypot(tx - x, ty - y)) + rng.normal(0.0, 0.25)
        for joint, value in (("head_pan", pan), ("head_tilt", tilt), ("head_nod", rng.uniform(-0.1, 0.4))):
            pose[spec.JOINT_INDEX[joint]] = spec.JOINTS[spec.JOINT_INDEX[joint]].clamp(value)
        self.body.write(JointTargets(np.tile(pose, (FRAMES_PER_POSE * 5, 1)).astype(np.float32)))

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
            frame = self.body.read()
            assert frame.image is not None and self.body.labels is not None
            labels = self.body.labels.copy()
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
    """`count` labelled frames from a fresh simulator seeded with `seed` (radial distortion on)."""
    with SimFrameSource(seed) as source:
        return source.frames(count, progress, stop)
