"""3D field view: carpet, lines, goals, beacons, and the ball and robot from ground truth and odometry."""

from __future__ import annotations

import math

import numpy as np
import viser
import viser.transforms as vtf

from protocol import field as F
from protocol.angles import wrap
from protocol.messages import GroundTruth, Odometry, Pose2D
from protocol.robot import BODY_HEIGHT, BODY_LENGTH, BODY_WIDTH, HEAD_RADIUS, NECK_BASE_X, STAND_HIND_SHOULDER_HEIGHT
from protocol.schema import Message
from station.panels.base import Panel

RGB = tuple[int, int, int]
COLOURS: dict[str, RGB] = {
    F.YELLOW: (235, 200, 20),
    F.SKYBLUE: (70, 170, 235),
    F.PINK: (240, 90, 170),
    F.WHITE: (245, 245, 245),
    "carpet": (30, 110, 45),
    "ball": (255, 110, 0),
    "robot": (90, 90, 100),
    "odometry": (150, 60, 200),
    "pole": (200, 200, 200),
}
LINE_Z = 0.002  # m, lines drawn just above the carpet so they are not hidden in it
CIRCLE_SEGMENTS = 64
# Moves smaller than these are not sent: every scene update costs a software-WebGL browser a
# full redraw, so a robot standing still should cost nothing (see FieldView).
MIN_MOVE = 0.002  # m
MIN_TURN = math.radians(0.5)  # rad


def compose(a: Pose2D, b: Pose2D) -> Pose2D:
    """The pose `b` (given in frame `a`) in `a`'s parent frame."""
    c, s = math.cos(a.theta), math.sin(a.theta)
    return Pose2D(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, a.theta + b.theta)


def inverse(a: Pose2D) -> Pose2D:
    """The pose whose composition with `a` is the identity."""
    c, s = math.cos(a.theta), math.sin(a.theta)
    return Pose2D(-c * a.x - s * a.y, s * a.x - c * a.y, -a.theta)


#: Mesh options: no shadows (see FieldView).
FLAT = {"cast_shadow": False, "receive_shadow": False}


class FieldView(Panel):
    """Builds the static field once, then moves the robot, its odometry ghost and the ball at each render.

    The odometry pose lives in the robot's own odometry frame; it is shown
    anchored so that it starts where ground truth says the robot was when the
    first odometry arrived (`realign()` re-anchors, e.g. after a player restart).

    Cheap to draw on purpose: in headless Chromium with SwiftShader, 10 scene
    updates a second with shadows and the environment map on cut the camera
    monitor from 30 to 2-5 images a second and left the page unresponsive;
    without shadows and environment map it kept 20-25, and with a still scene 30.
    So: no shadows, plain lights, and nothing sent for a marker that did not move.
    """

    message_types = (GroundTruth.TYPE, Odometry.TYPE)

    def __init__(self, server: viser.ViserServer, root: str = "/field") -> None:
        super().__init__()
        self._scene = server.scene
        self._root = root
        self._truth: GroundTruth | None = None
        self._anchor: Pose2D | None = None  # odometry frame in the field frame
        self._placed: dict[str, tuple[float, ...]] = {}  # scene name -> last (x, y, z, roll, pitch, yaw) sent
        self._scene.configure_default_lights(True, cast_shadow=False)
        self._scene.configure_environment_map(None)
        # Without the environment map only the default lights' tops are lit: a sky/ground light fills the sides.
        self._scene.add_light_hemisphere(f"{root}/light", intensity=2.0)
        self._build_static()
        self.robot = self.add_robot(f"{root}/robot", COLOURS["robot"], opacity=None)
        self.odometry = self.add_robot(f"{root}/odometry", COLOURS["odometry"], opacity=0.35)
        self.ball = self._scene.add_icosphere(
            f"{root}/ball", radius=F.BALL_RADIUS, color=COLOURS["ball"], position=(0.0, 0.0, F.BALL_RADIUS), **FLAT
        )
        for node in (self.robot, self.odometry, self.ball):
            node.visible = False  # until the first message places it

    def realign(self) -> None:
        """Re-anchor the odometry ghost on the robot's true pose at the next odometry message."""
        with self._lock:
            self._anchor = None

    def draw(self, latest: dict[str, Message]) -> None:
        truth = latest.get(GroundTruth.TYPE)
        odometry = latest.get(Odometry.TYPE)
        with self._lock:
            if isinstance(truth, GroundTruth):
                self._truth = truth
            truth = self._truth
            if isinstance(odometry, Odometry) and self._anchor is None:
                # No truth (a real robot): the odometry frame is taken as the field frame.
                start = truth.robot if truth is not None else Pose2D(0.0, 0.0, 0.0)
                self._anchor = compose(start, inverse(odometry.pose))
            anchor = self._anchor
        height = STAND_HIND_SHOULDER_HEIGHT
        if isinstance(truth, GroundTruth):
            height = truth.robot_height
        if isinstance(truth, GroundTruth) and GroundTruth.TYPE in latest:
            pose = truth.robot
            self.place(self.robot, (pose.x, pose.y, height, truth.robot_roll, truth.robot_pitch, pose.theta))
            self.place(self.ball, (*truth.ball, 0.0, 0.0, 0.0))
        if isinstance(odometry, Odometry) and anchor is not None:
            pose = compose(anchor, odometry.pose)
            self.place(self.odometry, (pose.x, pose.y, height, 0.0, 0.0, pose.theta))

    # --- building ----------------------------------------------------------------

    def _build_static(self) -> None:
        scene, root = self._scene, self._root
        scene.add_box(
            f"{root}/carpet",
            color=COLOURS["carpet"],
            dimensions=(F.CARPET_LENGTH, F.CARPET_WIDTH, 0.01),
            position=(0.0, 0.0, -0.005),
            **FLAT,
        )
        segments = [((s.x0, s.y0, LINE_Z), (s.x1, s.y1, LINE_Z)) for s in F.line_segments()]
        angles = np.linspace(0.0, 2 * math.pi, CIRCLE_SEGMENTS + 1)
        ring = [(F.CENTRE_CIRCLE_RADIUS * math.cos(a), F.CENTRE_CIRCLE_RADIUS * math.sin(a), LINE_Z) for a in angles]
        segments += list(zip(ring[:-1], ring[1:]))
        scene.add_line_segments(
            f"{root}/lines", points=np.array(segments, np.float32), colors=COLOURS[F.WHITE], thickness=F.LINE_WIDTH
        )
        for colour, (x, y) in F.GOAL_CENTRES.items():
            self._add_goal(f"{root}/goal_{colour}", x, y, COLOURS[colour])
        for beacon in F.BEACONS:
            self._add_beacon(beacon)

    def _add_goal(self, name: str, x: float, y: float, colour: RGB) -> None:
        """Back wall and two side walls behind the goal line at (x, y); the mouth faces the field centre."""
        out = math.copysign(1.0, x)  # +1 behind +x, -1 behind -x
        wall, depth, height, width = F.GOAL_WALL, F.GOAL_DEPTH, F.GOAL_HEIGHT, F.GOAL_WIDTH
        self._scene.add_box(
            f"{name}/back",
            color=colour,
            dimensions=(wall, width + 2 * wall, height),
            position=(x + out * (depth + wall / 2), y, height / 2),
            **FLAT,
        )
        for side in (-1.0, 1.0):
            self._scene.add_box(
                f"{name}/side{int(side):+d}",
                color=colour,
                dimensions=(depth, wall, height),
                position=(x + out * depth / 2, y + side * (width / 2 + wall / 2), height / 2),
                **FLAT,
            )

    def _add_beacon(self, beacon: F.Beacon) -> None:
        name = f"{self._root}/beacons/{beacon.name}"
        self._scene.add_cylinder(
            f"{name}/pole",
            radius=F.BEACON_RADIUS * 0.6,
            height=F.BEACON_BASE_HEIGHT,
            color=COLOURS["pole"],
            position=(beacon.x, beacon.y, F.BEACON_BASE_HEIGHT / 2),
            **FLAT,
        )
        for i, band in enumerate(beacon.bands):
            z = F.BEACON_BASE_HEIGHT + (i + 0.5) * F.BEACON_BAND_HEIGHT
            self._scene.add_cylinder(
                f"{name}/band{i}",
                radius=F.BEACON_RADIUS,
                height=F.BEACON_BAND_HEIGHT,
                color=COLOURS[band],
                position=(beacon.x, beacon.y, z),
                **FLAT,
            )

    def add_robot(self, name: str, colour: RGB, opacity: float | None) -> viser.FrameHandle:
        """A frame at the robot's body centre: torso box, and a head sphere so the heading reads at a glance."""
        frame = self._scene.add_frame(name, show_axes=False)
        body = (BODY_LENGTH, BODY_WIDTH, BODY_HEIGHT)
        self._scene.add_box(f"{name}/body", color=colour, dimensions=body, opacity=opacity, **FLAT)
        self._scene.add_icosphere(
            f"{name}/head",
            radius=HEAD_RADIUS,
            color=colour,
            opacity=opacity,
            position=(NECK_BASE_X + HEAD_RADIUS / 2, 0.0, BODY_HEIGHT / 2 + HEAD_RADIUS),
            **FLAT,
        )
        # A heading arrow on the carpet: the robot is small at field scale, the arrow reads from afar.
        arrow = np.array(
            [
                [(0.0, 0.0, 0.0), (0.30, 0.0, 0.0)],
                [(0.30, 0.0, 0.0), (0.22, 0.05, 0.0)],
                [(0.30, 0.0, 0.0), (0.22, -0.05, 0.0)],
            ],
            np.float32,
        )
        self._scene.add_line_segments(f"{name}/heading", points=arrow, colors=colour, thickness=0.02)
        return frame

    def place(self, node: viser.SceneNodeHandle, pose: tuple[float, ...]) -> None:
        """Move `node` to (x, y, z, roll, pitch, yaw) and show it, unless it is already (nearly) there."""
        last = self._placed.get(node.name)
        if last is not None and node.visible:
            moved = max(abs(a - b) for a, b in zip(pose[:3], last[:3]))
            turned = max(abs(wrap(a - b)) for a, b in zip(pose[3:], last[3:]))
            if moved < MIN_MOVE and turned < MIN_TURN:
                return
        self._placed[node.name] = pose
        node.position = pose[:3]
        node.wxyz = vtf.SO3.from_rpy_radians(*pose[3:]).wxyz
        node.visible = True
