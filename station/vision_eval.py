"""Judging vision against the simulator: scenes rendered at chosen poses, and the truth of what they show.

A Scene places the robot (field frame), its head (tilt, pan, nod) and the ball; SceneRenderer
renders it with a local SimBody (waiting until the head has reached its angles) and returns the
frame, the label image, the ground-truth classified image and the simulator's ground truth, with
the camera's true pose. The helpers put field things into the robot frame (the frame percepts
are in) and say which landmarks the camera sees in full. Used by tests/test_vision*.py and
tests/bench/vision.py.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from player.vision.camera_geometry import CameraPose
from protocol import field
from protocol import robot as spec
from protocol.angles import wrap
from protocol.messages import GroundTruth, JointTargets, SensorFrame
from protocol.posture import stand_pose
from sim.body import SimBody
from sim.camera import Camera
from sim.config import SimConfig
from sim.labels import GOAL_LABELS, Label
from station.calibration.labels import colours_from_labels

SETTLE_FRAMES = 10  # camera frames for the head to reach its angles and the body to settle (0.33 s)
MARGIN = 2.0  # px, a landmark "in full view" stays this far inside the image


@dataclass(frozen=True)
class Scene:
    """Where the robot stands (field frame), where it looks, and where the ball lies (None: far away)."""

    robot: tuple[float, float, float]  # m, m, rad
    head: tuple[float, float, float] = (0.0, 0.0, 0.0)  # rad: tilt, pan, nod
    ball: tuple[float, float] | None = None  # m, field frame


@dataclass(frozen=True)
class Rendered:
    """A rendered scene: the robot's frame, the labels and true colours of its pixels, the truth."""

    scene: Scene
    frame: SensorFrame
    labels: np.ndarray  # sim.labels.Label per pixel
    colours: np.ndarray  # the ground-truth classified image (Colour per pixel)
    truth: GroundTruth
    camera: CameraPose  # the simulator's camera, in the field frame (for projecting field points)

    def to_robot(self, x: float, y: float) -> tuple[float, float]:
        """A field-frame point in the robot frame (origin below the body centre, x forward)."""
        r = self.truth.robot
        c, s = math.cos(r.theta), math.sin(r.theta)
        dx, dy = x - r.x, y - r.y
        return c * dx + s * dy, -s * dx + c * dy

    def egocentric(self, x: float, y: float) -> tuple[float, float]:
        """(distance m, bearing rad) of a field point from the robot."""
        rx, ry = self.to_robot(x, y)
        return math.hypot(rx, ry), math.atan2(ry, rx)

    def pixel(self, x: float, y: float, z: float) -> np.ndarray | None:
        """The image point of a field-frame point, through the true camera; None if behind it."""
        return self.camera.pixel(np.array([x, y, z]))

    def in_image(self, uv: np.ndarray | None, margin: float = MARGIN) -> bool:
        """Whether an image point lies inside the image, `margin` px from its borders."""
        if uv is None:
            return False
        height, width = self.labels.shape
        return bool(margin - 0.5 <= uv[0] <= width - 0.5 - margin and margin - 0.5 <= uv[1] <= height - 0.5 - margin)

    def label_at(self, uv: np.ndarray) -> int:
        """The label of the pixel holding image point uv."""
        return int(self.labels[int(round(uv[1])), int(round(uv[0]))])

    def beacon_in_full_view(self, beacon: field.Beacon) -> bool:
        """Both coloured bands inside the image and showing (the middle of each band is its label)."""
        z0 = field.BEACON_BASE_HEIGHT + field.BEACON_BAND_HEIGHT
        corners = [self.pixel(beacon.x, beacon.y, z) for z in (z0, z0 + 2 * field.BEACON_BAND_HEIGHT)]
        if not all(self.in_image(c) for c in corners):
            return False
        for k, colour in ((1, beacon.bands[1]), (2, beacon.bands[2])):
            middle = self.pixel(beacon.x, beacon.y, field.BEACON_BASE_HEIGHT + (k + 0.5) * field.BEACON_BAND_HEIGHT)
            if middle is None or not self.in_image(middle, 0.0):
                return False
            want = (
                Label.BEACON_PINK
                if colour == field.PINK
                else {field.YELLOW: Label.BEACON_YELLOW, field.SKYBLUE: Label.BEACON_SKYBLUE}[colour]
            )
            # The band's middle, or a pixel beside it (the axis may fall on an edge of the rendering).
            u, v = int(round(middle[0])), int(round(middle[1]))
            window = self.labels[max(0, v - 1) : v + 2, max(0, u - 1) : u + 2]
            if not (window == want).any():
                return False
        return True

    def goal_in_full_view(self, colour: str) -> bool:
        """All eight corners of the goal's box inside the image, and goal-coloured pixels in it."""
        gx, gy = field.GOAL_CENTRES[colour]
        back = gx + math.copysign(field.GOAL_DEPTH, gx)
        w = field.GOAL_WIDTH / 2
        corners = [self.pixel(x, y, z) for x in (gx, back) for y in (gy - w, gy + w) for z in (0.0, field.GOAL_HEIGHT)]
        if not all(self.in_image(c) for c in corners):
            return False
        return bool((self.labels == GOAL_LABELS[colour]).sum() >= 40)

    def beacons_in_view(self) -> list[str]:
        """Names of the beacons whose bands both show in full."""
        return [b.name for b in field.BEACONS if self.beacon_in_full_view(b)]

    def goals_in_view(self) -> list[str]:
        """Colours of the goals in full view."""
        return [colour for colour in field.GOAL_CENTRES if self.goal_in_full_view(colour)]

    def ball_visible(self, min_pixels: int = 4) -> bool:
        """Whether at least min_pixels of the ball show."""
        return bool((self.labels == Label.BALL).sum() >= min_pixels)

    def lines_in_robot_frame(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The straight field lines (protocol.field.line_segments) as robot-frame segments (start, end)."""
        return [
            (np.array(self.to_robot(s.x0, s.y0)), np.array(self.to_robot(s.x1, s.y1))) for s in field.line_segments()
        ]

    def visible_lines(self, min_length: float = 0.3, max_distance: float = 4.0, step: float = 0.02) -> list[int]:
        """Indices (in protocol.field.line_segments) of the straight lines of which at least `min_length` (m)
        shows within max_distance of the robot: points every `step` m along the line whose pixel, or one
        beside it, shows a line."""
        height, width = self.labels.shape
        out = []
        for k, seg in enumerate(field.line_segments()):
            length = math.hypot(seg.x1 - seg.x0, seg.y1 - seg.y0)
            seen = 0
            for t in np.linspace(0.0, 1.0, max(2, int(length / step))):
                x, y = seg.x0 + t * (seg.x1 - seg.x0), seg.y0 + t * (seg.y1 - seg.y0)
                if self.egocentric(x, y)[0] > max_distance:
                    continue
                uv = self.pixel(x, y, 0.0)
                if not self.in_image(uv, 1.0):
                    continue
                u, v = int(round(uv[0])), int(round(uv[1]))  # type: ignore[index]
                if (self.labels[max(0, v - 1) : v + 2, max(0, u - 1) : u + 2] == Label.LINE).any():
                    seen += 1
            if seen * step >= min_length:
                out.append(k)
        return out


class SceneRenderer:
    """Renders Scenes with one local simulator (camera on, seeded)."""

    def __init__(self, seed: int = 0, distortion: float = 1.0, noise_sigma: float = 2.0) -> None:
        self.body = SimBody(SimConfig(seed=seed, camera=True, distortion=distortion, noise_sigma=noise_sigma))

    def close(self) -> None:
        self.body.close()

    def __enter__(self) -> SceneRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def render(self, scene: Scene) -> Rendered:
        """Place everything, hold the head at its angles until it got there, and take the frame."""
        body = self.body
        body.place_robot(*scene.robot)
        bx, by = scene.ball if scene.ball is not None else (0.0, field.CARPET_WIDTH / 2 - 0.05)
        if scene.ball is None:
            bx = -field.CARPET_LENGTH / 2 + 0.05  # in a corner, out of the way
        body.place_ball(bx, by)
        pose = stand_pose().astype(np.float64)
        for name, value in zip(spec.HEAD_JOINTS, scene.head):
            pose[spec.JOINT_INDEX[name]] = spec.JOINTS[spec.JOINT_INDEX[name]].clamp(value)
        rows = round(SETTLE_FRAMES / spec.CAMERA_FPS / spec.MOTION_FRAME) + 8
        body.write(JointTargets(np.tile(pose, (rows, 1)).astype(np.float32)))
        for _ in range(SETTLE_FRAMES):
            frame = body.read()
        assert body.labels is not None and frame.image is not None
        eye, rotation = Camera.pose(*body.robot.head_pose())
        return Rendered(
            scene,
            frame,
            body.labels.copy(),
            colours_from_labels(body.labels),
            body.ground_truth(),
            CameraPose(eye, rotation),
        )

    def render_all(self, scenes: list[Scene]) -> Iterator[Rendered]:
        """Render scenes one after another."""
        for scene in scenes:
            yield self.render(scene)


def look_at(robot: tuple[float, float, float], target: tuple[float, float, float]) -> tuple[float, float, float]:
    """Head angles (tilt, pan, nod) pointing the camera roughly at a field point from a robot pose.

    Pan turns towards the target; the nod looks down at targets below the camera (about 0.2 m
    high), and the tilt (which only lowers the neck) takes over where the nod's range ends.
    """
    x, y, theta = robot
    tx, ty, tz = target
    pan = wrap(math.atan2(ty - y, tx - x) - theta)
    distance = math.hypot(tx - x, ty - y)
    below = math.atan2(0.2 - tz, max(distance, 0.05))  # rad the target lies below the camera's horizontal
    stand_pitch = 0.25  # rad, the standing body's nose-down pitch (protocol.posture.stand_body_pose)
    nod = -(below - stand_pitch)  # the camera is pitched down with the body already
    lowest = spec.JOINTS[spec.JOINT_INDEX["head_nod"]].lower
    tilt = min(0.0, nod - lowest)  # what the nod cannot do, the tilt does (it pitches the head down too)
    return (tilt, pan, max(nod, lowest))


def random_scenes(count: int, seed: int = 0) -> list[Scene]:
    """`count` scenes: the robot inside the field facing a random target (ball, beacon, goal or line point),
    the head aimed at it with some error, the ball often in view."""
    rng = np.random.default_rng(seed)
    targets: list[tuple[float, float, float]] = [(b.x, b.y, 0.3) for b in field.BEACONS]
    targets += [(gx, gy, 0.15) for gx, gy in field.GOAL_CENTRES.values()]
    hx, hy = field.FIELD_LENGTH / 2 - 0.2, field.FIELD_WIDTH / 2 - 0.2
    scenes = []
    for _ in range(count):
        kind = rng.integers(3)
        x, y = float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy))
        if kind == 0:  # the ball, near
            d, a = rng.uniform(0.3, 2.5), rng.uniform(-math.pi, math.pi)
            ball = (float(np.clip(x + d * math.cos(a), -hx, hx)), float(np.clip(y + d * math.sin(a), -hy, hy)))
            target = (ball[0], ball[1], field.BALL_RADIUS)
        else:
            target = (
                targets[rng.integers(len(targets))]
                if kind == 1
                else (float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy)), 0.0)
            )
            ball = None
            if rng.random() < 0.5:
                d, a = rng.uniform(0.3, 2.5), rng.uniform(-math.pi, math.pi)
                ball = (float(np.clip(x + d * math.cos(a), -hx, hx)), float(np.clip(y + d * math.sin(a), -hy, hy)))
        theta = math.atan2(target[1] - y, target[0] - x) + float(rng.normal(0.0, 0.4))
        tilt, pan, nod = look_at((x, y, theta), target)
        head = (
            float(np.clip(tilt + rng.normal(0.0, 0.1), -1.3, 0.0)),
            float(np.clip(pan + rng.normal(0.0, 0.1), -1.5, 1.5)),
            float(np.clip(nod + rng.normal(0.0, 0.1), -0.26, 0.78)),
        )
        scenes.append(Scene((x, y, theta), head, ball))
    return scenes
