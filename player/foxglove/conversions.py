"""The player's messages as Foxglove's well-known messages (protocol.foxglove_conversion's Conversions).

Our message -> topic: Foxglove schema.

- camera_image (and sensor_frame's image) -> /camera/image: RawImage rgb8 (YUV converted as the station does,
  player.vision.display); /camera/calibration: CameraCalibration (the camera model: 208 x 160, 56.9 x 45.2 deg)
- classified_image -> /camera/classified: RawImage rgb8 in the monitor colours
- regions -> /camera/regions: ImageAnnotations, each region's bounding octagon
- percepts -> /camera/percepts: ImageAnnotations, ball circle, goal, beacon and robot boxes, the horizon
- line_percepts -> /camera/lines: ImageAnnotations, the lines' image segments
- joint_states (and sensor_frame's joints) -> /joints, /joints/targets: JointStates (measured, targets);
  /tf: FrameTransforms robot -> head -> camera (player.vision.camera_geometry's chain)
- pose_estimate -> /pose: PosesInFrame; /scene/estimate: SceneUpdate of the robot at its estimate;
  /tf: field -> robot, field -> odometry; /numbers/localization: JSON (confidence, pose)
- particles -> /particles: PosesInFrame (field frame; at most 200, every k-th); /numbers/particle_weights: JSON
- odometry -> /odometry: PosesInFrame (frame "odometry", which pose_estimate's field -> odometry on /tf places
  so that the latest odometry pose is at the estimate, as ROS's map -> odom); /numbers/walk: JSON walk speed from
  successive poses
- text_log, crash_report -> /log: Log
- player_status -> /numbers/status: JSON (Core time, real-time factor, camera rate, ...)

Kept as JSON as well, where Foxglove's schemas have no place for them (protocol.foxglove_conversion):
percepts (distance, bearing, confidence), particle weights, and whole the message types without a row here
(game_state, environment, planner_state, walk_trial_result, match messages, ...).

Image coordinates: our (u, v) names a pixel's centre; Foxglove's annotations put (0, 0) at the image's top-left
corner, so points are shifted by half a pixel (as the station's monitors draw them).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from foxglove.messages import (
    CameraCalibration,
    CircleAnnotation,
    Color,
    FrameTransform,
    FrameTransforms,
    ImageAnnotations,
    JointState,
    JointStates,
    Log,
    LogLevel,
    Point2,
    PointsAnnotation,
    PointsAnnotationType,
    Pose,
    PosesInFrame,
    Quaternion,
    RawImage,
    SceneUpdate,
    Timestamp,
    Vector3,
)

from player.vision.camera_geometry import CX, CY, FOCAL, CameraPose
from player.vision.colours import DISPLAY_RGB, Colour
from player.vision.display import classified_rgb, yuv_to_rgb
from player.vision.regions import octagons
from protocol import field, robot
from protocol.angles import wrap
from protocol.foxglove_conversion import Conversion, Converted, Json, finite, json_conversion, number_schema
from protocol.foxglove_scene import FIELD_FRAME, pose, quaternion_matrix, quaternion_rpy, robot_entity, timestamp
from protocol.messages import (
    CameraImage,
    ClassifiedImage,
    CrashReport,
    Environment,
    GameState,
    LinePercepts,
    Odometry,
    Particles,
    Percepts,
    PlannerState,
    PlayerStatus,
    Pose2D,
    PoseEstimate,
    Regions,
    SensorFrame,
    TextLog,
    WalkTrialResult,
)
from protocol.messages import JointStates as OurJointStates

ROBOT_FRAME, HEAD_FRAME, CAMERA_FRAME, ODOMETRY_FRAME = "robot", "head", "camera", "odometry"
IMAGE_TOPIC, CALIBRATION_TOPIC, CLASSIFIED_TOPIC = "/camera/image", "/camera/calibration", "/camera/classified"
REGIONS_TOPIC, PERCEPTS_TOPIC, LINES_TOPIC = "/camera/regions", "/camera/percepts", "/camera/lines"
JOINTS_TOPIC, TARGETS_TOPIC, TF_TOPIC = "/joints", "/joints/targets", "/tf"
POSE_TOPIC, ESTIMATE_TOPIC, PARTICLES_TOPIC, ODOMETRY_TOPIC = "/pose", "/scene/estimate", "/particles", "/odometry"
LOG_TOPIC, WEIGHTS_TOPIC = "/log", "/numbers/particle_weights"
MAX_PARTICLES_DRAWN = 200  # particles drawn of a sample set (every k-th)
STATUS_TOPIC, WALK_TOPIC, LOCALIZATION_TOPIC = "/numbers/status", "/numbers/walk", "/numbers/localization"
ANNOTATION_LINE = 1.0  # px, thickness of image annotations
JOINT_NAMES = tuple(j.name for j in robot.JOINTS)
#: The camera's optical frame (x right, y down, z forward: Foxglove's and ROS's convention) in the head frame.
OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
CAMERA_OFFSET = (robot.CAMERA_FORWARD, 0.0, robot.HEAD_TO_CAMERA)  # m, the camera from the nod axis, head frame

STATUS_SCHEMA = number_schema(
    "cerberus.status",
    {
        "core_ms": "ms, median Core time per frame",
        "real_time_factor": "simulated s per wall-clock s",
        "camera_fps": "camera frames processed per wall-clock s",
        "crashes": "module crash reports so far",
        "dropped": "monitor messages dropped for slow stations",
        "stations": "stations connected",
        "refused": "commands answered busy",
    },
)
WALK_SCHEMA = number_schema(
    "cerberus.walk",
    {
        "forward": "m/s, robot frame, from successive odometry poses",
        "left": "m/s",
        "turn": "rad/s, counter-clockwise",
    },
)
LOCALIZATION_SCHEMA = number_schema(
    "cerberus.localization",
    {
        "confidence": "0..1, the localizer's (S-Loc's) confidence",
        "x": "m, field frame (yellow goal at -x)",
        "y": "m",
        "theta": "rad",
    },
)
WEIGHTS_SCHEMA = {
    "title": "cerberus.particle_weights",
    "type": "object",
    "properties": {
        "localizer": {"type": "string"},
        "weight": {
            "type": "array",
            "items": {"type": ["number", "null"]},
            "description": "the weights of the particles drawn on /particles, in their order",
        },
    },
    "required": ["localizer", "weight"],
    "additionalProperties": False,
}
#: Python's logging levels (TextLog.level) as Foxglove's.
LOG_LEVELS = {
    "DEBUG": LogLevel.Debug,
    "INFO": LogLevel.Info,
    "WARNING": LogLevel.Warning,
    "ERROR": LogLevel.Error,
    "CRITICAL": LogLevel.Fatal,
}
ODOMETRY_LINK_AGE = 0.1  # s, the most an odometry pose may be older than an estimate to place the odometry frame


def _rgba(rgb: tuple[int, int, int], a: float = 1.0) -> Color:
    return Color(r=rgb[0] / 255, g=rgb[1] / 255, b=rgb[2] / 255, a=a)


def _point(u: float, v: float) -> Point2:
    """An image point (u, v: a pixel's centre) in Foxglove's image coordinates (module docstring)."""
    return Point2(x=float(u) + 0.5, y=float(v) + 0.5)


def _camera_header(ns: int, width: int, height: int) -> dict[str, Any]:
    """The fields a camera image and its calibration share: Foxglove pairs them by frame and size."""
    return {"timestamp": timestamp(ns), "frame_id": CAMERA_FRAME, "width": width, "height": height}


def _rgb_image(ns: int, rgb: np.ndarray) -> RawImage:
    h, w = rgb.shape[:2]
    return RawImage(
        **_camera_header(ns, w, h),
        encoding="rgb8",
        step=3 * w,
        data=np.ascontiguousarray(rgb).tobytes(),
    )


def camera_calibration(ns: int, width: int, height: int) -> CameraCalibration:
    """The camera model's pinhole (player.vision.camera_geometry) for a width x height image (another size than
    the camera's: the same field of view, so x scales with the width and y with the height)."""
    sx, sy = width / robot.CAMERA_WIDTH, height / robot.CAMERA_HEIGHT
    fx, fy, cx, cy = FOCAL * sx, FOCAL * sy, (CX + 0.5) * sx - 0.5, (CY + 0.5) * sy - 0.5
    return CameraCalibration(
        **_camera_header(ns, width, height),
        distortion_model="",
        D=[],
        K=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        P=[fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    )


def camera_image(image: np.ndarray, ns: int) -> Converted:
    """A YUV camera image as RGB (as the station shows it)."""
    return [(IMAGE_TOPIC, _rgb_image(ns, yuv_to_rgb(image)))]


def calibration(image: np.ndarray, ns: int) -> Converted:
    """The camera's calibration for an image of this one's size (its own conversion: a client watching the
    calibration alone costs no image conversion)."""
    height, width = image.shape[:2]
    return [(CALIBRATION_TOPIC, camera_calibration(ns, width, height))]


def classified(msg: ClassifiedImage, ns: int) -> Converted:
    """The classified image in the monitor colours."""
    return [(CLASSIFIED_TOPIC, _rgb_image(ns, classified_rgb(msg.image)))]


def regions(msg: Regions, ns: int) -> Converted:
    """Each region's bounding octagon, outlined in its colour class's display colour."""
    stamp = timestamp(ns)
    shapes = []
    for colour_value, corners in zip(msg.colour, octagons(msg.box, msg.diagonals)):
        rgb = DISPLAY_RGB.get(Colour(int(colour_value)), (0, 0, 0)) if colour_value < len(Colour) else (0, 0, 0)
        shapes.append(
            PointsAnnotation(
                timestamp=stamp,
                type=PointsAnnotationType.LineLoop,
                points=[_point(u, v) for u, v in corners],
                outline_color=_rgba(rgb),
                thickness=ANNOTATION_LINE,
            )
        )
    return [(REGIONS_TOPIC, ImageAnnotations(points=shapes))]


#: Outline colours of perceived objects: by name first (goal colours, uniforms), then by kind.
PERCEPT_RGB = {
    field.YELLOW: DISPLAY_RGB[Colour.YELLOW],
    field.SKYBLUE: DISPLAY_RGB[Colour.SKYBLUE],
    "red": DISPLAY_RGB[Colour.RED],
    "blue": DISPLAY_RGB[Colour.BLUE],
    "ball": DISPLAY_RGB[Colour.ORANGE],
    "goal": (255, 255, 255),
    "beacon": DISPLAY_RGB[Colour.PINK],
}
HORIZON_RGB = (255, 255, 0)
LINE_RGB = (255, 0, 255)


def percepts(msg: Percepts, ns: int) -> Converted:
    """The ball's fitted circle, a box round each goal, beacon and robot, and the horizon, over the camera."""
    stamp = timestamp(ns)
    circles, shapes = [], []
    for p in msg.objects:
        u0, v0, u1, v1 = p.image_box
        rgb = PERCEPT_RGB.get(p.name, PERCEPT_RGB.get(p.kind, (255, 255, 255)))
        if p.kind == "ball":
            circles.append(
                CircleAnnotation(
                    timestamp=stamp,
                    position=_point((u0 + u1) / 2, (v0 + v1) / 2),
                    diameter=float(max(u1 - u0, v1 - v0)),
                    thickness=ANNOTATION_LINE * 2,
                    outline_color=_rgba(rgb),
                )
            )
        else:
            corners = [_point(u0, v0), _point(u1, v0), _point(u1, v1), _point(u0, v1)]
            shapes.append(
                PointsAnnotation(
                    timestamp=stamp,
                    type=PointsAnnotationType.LineLoop,
                    points=corners,
                    outline_color=_rgba(rgb),
                    thickness=ANNOTATION_LINE,
                )
            )
    h0, h1 = msg.horizon
    if math.isfinite(h0) and math.isfinite(h1) and (h0, h1) != (0.0, 0.0):
        shapes.append(
            PointsAnnotation(
                timestamp=stamp,
                type=PointsAnnotationType.LineStrip,
                points=[_point(0, h0), _point(robot.CAMERA_WIDTH - 1, h1)],
                outline_color=_rgba(HORIZON_RGB),
                thickness=ANNOTATION_LINE,
            )
        )
    return [(PERCEPTS_TOPIC, ImageAnnotations(circles=circles, points=shapes))]


def lines(msg: LinePercepts, ns: int) -> Converted:
    """The perceived field lines' segments over the camera."""
    points = [_point(u, v) for line in msg.lines for u, v in (line.image[:2], line.image[2:])]
    shapes = (
        [
            PointsAnnotation(
                timestamp=timestamp(ns),
                type=PointsAnnotationType.LineList,
                points=points,
                outline_color=_rgba(LINE_RGB),
                thickness=ANNOTATION_LINE * 2,
            )
        ]
        if points
        else []
    )
    return [(LINES_TOPIC, ImageAnnotations(points=shapes))]


def head_transforms(joints: np.ndarray, ns: int) -> FrameTransforms:
    """robot -> head -> camera from the measured joint angles (the camera model's chain: the body's height, pitch
    and roll from the legs, the head's from tilt, pan and nod)."""
    cam = CameraPose.from_joints(joints)
    nod_axis = cam.position - cam.rotation @ np.array(CAMERA_OFFSET)
    stamp = timestamp(ns)
    x, y, z = (float(v) for v in nod_axis)
    cx, cy, cz = CAMERA_OFFSET
    return FrameTransforms(
        transforms=[
            FrameTransform(
                timestamp=stamp,
                parent_frame_id=ROBOT_FRAME,
                child_frame_id=HEAD_FRAME,
                translation=Vector3(x=x, y=y, z=z),
                rotation=quaternion_matrix(cam.rotation),
            ),
            FrameTransform(
                timestamp=stamp,
                parent_frame_id=HEAD_FRAME,
                child_frame_id=CAMERA_FRAME,
                translation=Vector3(x=cx, y=cy, z=cz),
                rotation=quaternion_matrix(OPTICAL),
            ),
        ]
    )


def _joint_states(ns: int, values: np.ndarray) -> JointStates:
    joints = [JointState(name=name, position=float(v)) for name, v in zip(JOINT_NAMES, values.tolist())]
    return JointStates(timestamp=timestamp(ns), joints=joints)


def joint_states(msg: OurJointStates, ns: int) -> Converted:
    """Measured and target joint angles, and the head's transforms from the measured ones."""
    out: Converted = [(JOINTS_TOPIC, _joint_states(ns, msg.positions)), (TARGETS_TOPIC, _joint_states(ns, msg.targets))]
    if msg.positions.shape == (robot.NUM_JOINTS,):
        out.append((TF_TOPIC, head_transforms(msg.positions, ns)))
    return out


def sensor_joints(msg: SensorFrame, ns: int) -> Converted:
    """A Body frame's (a station's or a test's recording) joints and head transforms."""
    out: Converted = [(JOINTS_TOPIC, _joint_states(ns, msg.joints))]
    if msg.joints.shape == (robot.NUM_JOINTS,):
        out.append((TF_TOPIC, head_transforms(msg.joints, ns)))
    return out


def _field_transform(stamp: Timestamp, child: str, x: float, y: float, theta: float) -> FrameTransform:
    """field -> `child`: a pose on the carpet (m, rad), in the field frame."""
    return FrameTransform(
        timestamp=stamp,
        parent_frame_id=FIELD_FRAME,
        child_frame_id=child,
        translation=Vector3(x=x, y=y, z=0.0),
        rotation=quaternion_rpy(0.0, 0.0, theta),
    )


def odometry_origin(estimate: tuple[float, float, float], odometry: Pose2D) -> tuple[float, float, float]:
    """Where the odometry frame's origin is in the field (x, y, theta) if the robot, at `odometry` in that frame,
    is at `estimate` in the field: estimate o odometry^-1 (ROS's map -> odom)."""
    x, y, theta = estimate
    turn = theta - odometry.theta
    c, s = math.cos(turn), math.sin(turn)
    return x - (c * odometry.x - s * odometry.y), y - (s * odometry.x + c * odometry.y), turn


def particles(msg: Particles, ns: int) -> Converted:
    """MCL's or SRL's samples as poses in the field frame, at most MAX_PARTICLES_DRAWN of them (every k-th: the
    sample set's spread, at a cost Foxglove and the exporter can carry at 30 Hz), and their weights as JSON (no
    place for them in PosesInFrame), in the same order."""
    step = max(1, -(-len(msg.x) // MAX_PARTICLES_DRAWN))
    x, y, theta = field.team_frame(msg.x[::step], msg.y[::step], msg.theta[::step], msg.defending)
    half = np.asarray(theta, np.float64) / 2  # a rotation about z: (0, 0, sin, cos) of half the angle
    poses = [
        Pose(position=Vector3(x=a, y=b, z=0.0), orientation=Quaternion(x=0.0, y=0.0, z=s, w=c))
        for a, b, s, c in zip(
            np.asarray(x, np.float64).tolist(),
            np.asarray(y, np.float64).tolist(),
            np.sin(half).tolist(),
            np.cos(half).tolist(),
        )
    ]
    weights = Json({"localizer": msg.localizer, "weight": [finite(w) for w in msg.weight[::step].tolist()]})
    return [
        (PARTICLES_TOPIC, PosesInFrame(timestamp=timestamp(ns), frame_id=FIELD_FRAME, poses=poses)),
        (WEIGHTS_TOPIC, weights),
    ]


class Localization:
    """The estimate and the odometry, which need each other: the estimate places the odometry frame in the field
    (field -> odometry on /tf, from the latest odometry pose), and successive odometry poses give the walk's
    speed in the robot frame (the executed walk). One per exported file or live server."""

    def __init__(self) -> None:
        self._last: tuple[float, float, float, float] | None = None  # the latest odometry: time (s), x, y, theta

    def estimate(self, msg: PoseEstimate, ns: int) -> Converted:
        """The estimate (our team's frame) in the field frame: a pose, the robot drawn there, field -> robot (and
        field -> odometry once an odometry pose of at most ODOMETRY_LINK_AGE before it is known), its numbers."""
        x, y, theta = field.team_frame(msg.x, msg.y, msg.theta, msg.defending)
        stamp = timestamp(ns)
        estimate = pose(x, y, 0.0, quaternion_rpy(0.0, 0.0, theta))
        transforms = [_field_transform(stamp, ROBOT_FRAME, x, y, theta)]
        last = self._last
        if last is not None and abs(msg.time - last[0]) <= ODOMETRY_LINK_AGE:
            origin = odometry_origin((x, y, theta), Pose2D(last[1], last[2], last[3]))
            transforms.append(_field_transform(stamp, ODOMETRY_FRAME, *origin))
        scene = SceneUpdate(entities=[robot_entity(ns, "robot estimate", x, y, theta, colour_name="estimate")])
        numbers = {"confidence": msg.confidence, "x": x, "y": y, "theta": theta}
        return [
            (POSE_TOPIC, PosesInFrame(timestamp=stamp, frame_id=FIELD_FRAME, poses=[estimate])),
            (ESTIMATE_TOPIC, scene),
            (TF_TOPIC, FrameTransforms(transforms=transforms)),
            (LOCALIZATION_TOPIC, Json({k: finite(v) for k, v in numbers.items()})),
        ]

    def odometry(self, msg: Odometry, ns: int) -> Converted:
        """The odometry pose in its frame, and the walk's speed since the previous one."""
        p = msg.pose
        here = pose(p.x, p.y, 0.0, quaternion_rpy(0.0, 0.0, p.theta))
        odometry = PosesInFrame(timestamp=timestamp(ns), frame_id=ODOMETRY_FRAME, poses=[here])
        out: Converted = [(ODOMETRY_TOPIC, odometry)]
        last, self._last = self._last, (msg.time, p.x, p.y, p.theta)
        if last is not None and msg.time > last[0]:
            dt = msg.time - last[0]
            dx, dy = p.x - last[1], p.y - last[2]
            c, s = math.cos(last[3]), math.sin(last[3])
            speed = {
                "forward": (c * dx + s * dy) / dt,
                "left": (c * dy - s * dx) / dt,
                "turn": wrap(p.theta - last[3]) / dt,
            }
            out.append((WALK_TOPIC, Json({k: finite(v) for k, v in speed.items()})))
        return out


def text_log(msg: TextLog, ns: int) -> Converted:
    """One line of the player's log."""
    return [
        (
            LOG_TOPIC,
            Log(
                timestamp=timestamp(ns),
                level=LOG_LEVELS.get(msg.level, LogLevel.Unknown),
                message=msg.text,
                name=msg.source,
            ),
        )
    ]


def crash_report(msg: CrashReport, ns: int) -> Converted:
    """A module's crash, as an error in the log with its traceback."""
    text = f"crash in {msg.module} at frame {msg.frame}: {msg.exception}\n{msg.traceback}"
    return [(LOG_TOPIC, Log(timestamp=timestamp(ns), level=LogLevel.Error, message=text, name=msg.module))]


def player_status(msg: PlayerStatus, ns: int) -> Converted:
    """The player loop's health as numbers to plot."""
    numbers = {name: float(getattr(msg, name)) for name in STATUS_SCHEMA["properties"]}
    return [(STATUS_TOPIC, Json({k: finite(v) for k, v in numbers.items()}))]


#: The player's streams kept whole as JSON, Foxglove having no schema for them (a live server declares them).
JSON_STREAMS = (GameState.TYPE, Environment.TYPE, PlannerState.TYPE, WalkTrialResult.TYPE)


def robot_conversions() -> list[Conversion]:
    """The player's conversions (a new Localization each time: one set per exported file or live server). The
    image and its calibration are separate conversions, so that a live server converts only what is watched."""
    localization = Localization()
    return [
        Conversion(CameraImage.TYPE, {IMAGE_TOPIC: RawImage}, lambda msg, ns: camera_image(msg.image, ns)),
        Conversion(
            CameraImage.TYPE, {CALIBRATION_TOPIC: CameraCalibration}, lambda msg, ns: calibration(msg.image, ns)
        ),
        Conversion(
            SensorFrame.TYPE,
            {IMAGE_TOPIC: RawImage},
            lambda msg, ns: camera_image(msg.image, ns) if msg.image is not None else [],
        ),
        Conversion(
            SensorFrame.TYPE,
            {CALIBRATION_TOPIC: CameraCalibration},
            lambda msg, ns: calibration(msg.image, ns) if msg.image is not None else [],
        ),
        Conversion(SensorFrame.TYPE, {JOINTS_TOPIC: JointStates, TF_TOPIC: FrameTransforms}, sensor_joints),
        Conversion(ClassifiedImage.TYPE, {CLASSIFIED_TOPIC: RawImage}, classified),
        Conversion(Regions.TYPE, {REGIONS_TOPIC: ImageAnnotations}, regions),
        Conversion(Percepts.TYPE, {PERCEPTS_TOPIC: ImageAnnotations}, percepts),
        json_conversion(Percepts),
        Conversion(LinePercepts.TYPE, {LINES_TOPIC: ImageAnnotations}, lines),
        Conversion(
            OurJointStates.TYPE,
            {JOINTS_TOPIC: JointStates, TARGETS_TOPIC: JointStates, TF_TOPIC: FrameTransforms},
            joint_states,
        ),
        Conversion(
            PoseEstimate.TYPE,
            {
                POSE_TOPIC: PosesInFrame,
                ESTIMATE_TOPIC: SceneUpdate,
                TF_TOPIC: FrameTransforms,
                LOCALIZATION_TOPIC: LOCALIZATION_SCHEMA,
            },
            localization.estimate,
        ),
        Conversion(Particles.TYPE, {PARTICLES_TOPIC: PosesInFrame, WEIGHTS_TOPIC: WEIGHTS_SCHEMA}, particles),
        Conversion(Odometry.TYPE, {ODOMETRY_TOPIC: PosesInFrame, WALK_TOPIC: WALK_SCHEMA}, localization.odometry),
        Conversion(TextLog.TYPE, {LOG_TOPIC: Log}, text_log),
        Conversion(CrashReport.TYPE, {LOG_TOPIC: Log}, crash_report),
        Conversion(PlayerStatus.TYPE, {STATUS_TOPIC: STATUS_SCHEMA}, player_status),
    ]
