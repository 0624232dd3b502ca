"""The field and its robots as Foxglove's 3D scene (`foxglove.SceneUpdate`), from protocol's facts alone.

Foxglove's well-known schemas are a wire format like ours, so what both the player's live server
(player.foxglove) and the station's exporter draw lives here: the field (lines, goals, beacons), a robot
body, the ball, the Foxglove time stamp and rotations. Also the truth's scenes (GroundTruth of one robot,
WorldTruth of a match's world): protocol defines the truth messages, and only the composition root hands
them to the player's live server, as it hands them to the dock.

Frames: "field" is protocol's field frame of the yellow-defending team (yellow goal at -x, DESIGN.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CubePrimitive,
    CylinderPrimitive,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    Vector3,
)

from protocol import field, robot
from protocol.foxglove_conversion import Conversion, json_conversion
from protocol.log_format import NS
from protocol.messages import GroundTruth, WorldTruth

FIELD_FRAME = "field"
FIELD_TOPIC = "/scene/field"
TRUTH_TOPIC = "/scene/truth"
CIRCLE_POINTS = 48  # points of the centre circle's line strip
LINE_HEIGHT = 0.002  # m, lines drawn just above the carpet
CARPET_THICKNESS = 0.01  # m
ARROW_LENGTH = 0.15  # m, the heading arrow of a robot

#: RGBA (0..1) of the field's and the teams' colours.
COLOURS: dict[str, tuple[float, float, float, float]] = {
    "carpet": (0.12, 0.55, 0.16, 1.0),
    field.WHITE: (1.0, 1.0, 1.0, 1.0),
    field.YELLOW: (0.95, 0.85, 0.0, 1.0),
    field.SKYBLUE: (0.25, 0.67, 0.95, 1.0),
    field.PINK: (1.0, 0.35, 0.78, 1.0),
    "ball": (1.0, 0.5, 0.0, 1.0),
    "red": (0.8, 0.0, 0.08, 1.0),
    "blue": (0.08, 0.16, 0.8, 1.0),
    "robot": (0.85, 0.85, 0.85, 1.0),
    "estimate": (0.0, 0.9, 0.9, 0.5),
}


def timestamp(ns: int) -> Timestamp:
    """A Foxglove time stamp from a log time (ns)."""
    return Timestamp(ns // NS, ns % NS)


def colour(name: str, alpha: float | None = None) -> Color:
    """A Foxglove colour from COLOURS' name (alpha: override its opacity)."""
    r, g, b, a = COLOURS[name]
    return Color(r=r, g=g, b=b, a=a if alpha is None else alpha)


def quaternion_rpy(roll: float, pitch: float, yaw: float) -> Quaternion:
    """The rotation Rz(yaw) Ry(pitch) Rx(roll) (PyBullet's order; rad) as a quaternion."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return Quaternion(
        x=sr * cp * cy - cr * sp * sy,
        y=cr * sp * cy + sr * cp * sy,
        z=cr * cp * sy - sr * sp * cy,
        w=cr * cp * cy + sr * sp * sy,
    )


def quaternion_matrix(m: np.ndarray) -> Quaternion:
    """A rotation matrix (3 x 3, columns: the rotated axes) as a quaternion (Shepperd's method)."""
    m = np.asarray(m, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s
    return Quaternion(x=float(x), y=float(y), z=float(z), w=float(w))


def pose(x: float, y: float, z: float, orientation: Quaternion | None = None) -> Pose:
    """A Foxglove pose at (x, y, z) m, unrotated by default."""
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=orientation or Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))


def _field_lines() -> LinePrimitive:
    points = []
    for s in field.line_segments():
        points += [Point3(x=s.x0, y=s.y0, z=LINE_HEIGHT), Point3(x=s.x1, y=s.y1, z=LINE_HEIGHT)]
    r = field.CENTRE_CIRCLE_RADIUS
    for i in range(CIRCLE_POINTS):  # the centre circle as segments, in the same line list
        for k in (i, i + 1):
            a = 2 * math.pi * k / CIRCLE_POINTS
            points.append(Point3(x=r * math.cos(a), y=r * math.sin(a), z=LINE_HEIGHT))
    return LinePrimitive(
        type=LinePrimitiveLineType.LineList,
        pose=pose(0.0, 0.0, 0.0),
        thickness=field.LINE_WIDTH,
        points=points,
        color=colour(field.WHITE),
    )


def _goal(name: str) -> list[CubePrimitive]:
    """A goal's back wall and two side walls, as cubes in its colour."""
    gx, _ = field.GOAL_CENTRES[name]
    out = 1.0 if gx > 0 else -1.0  # behind the goal line, away from the field
    h, w, d, t = field.GOAL_HEIGHT, field.GOAL_WIDTH, field.GOAL_DEPTH, field.GOAL_WALL
    walls = [((gx + out * (d + t / 2), 0.0), (t, w + 2 * t))]
    walls += [((gx + out * d / 2, side * (w + t) / 2), (d, t)) for side in (-1.0, 1.0)]
    return [
        CubePrimitive(pose=pose(cx, cy, h / 2), size=Vector3(x=sx, y=sy, z=h), color=colour(name))
        for (cx, cy), (sx, sy) in walls
    ]


def _beacon(b: field.Beacon) -> list[CylinderPrimitive]:
    """A beacon's white pole and its three bands, bottom to top."""
    d = 2 * field.BEACON_RADIUS
    parts = [
        CylinderPrimitive(
            pose=pose(b.x, b.y, field.BEACON_BASE_HEIGHT / 2),
            size=Vector3(x=d, y=d, z=field.BEACON_BASE_HEIGHT),
            color=colour(field.WHITE),
        )
    ]
    for i, band in enumerate(b.bands):
        z = field.BEACON_BASE_HEIGHT + (i + 0.5) * field.BEACON_BAND_HEIGHT
        parts.append(
            CylinderPrimitive(
                pose=pose(b.x, b.y, z), size=Vector3(x=d, y=d, z=field.BEACON_BAND_HEIGHT), color=colour(band)
            )
        )
    return parts


def field_scene(ns: int = 0) -> SceneUpdate:
    """The field: carpet, lines, goals and beacons (entities that never expire)."""
    carpet = CubePrimitive(
        pose=pose(0.0, 0.0, -CARPET_THICKNESS / 2),
        size=Vector3(x=field.CARPET_LENGTH, y=field.CARPET_WIDTH, z=CARPET_THICKNESS),
        color=colour("carpet"),
    )
    cylinders = [part for b in field.BEACONS for part in _beacon(b)]
    cubes = [carpet] + [wall for name in field.GOALS for wall in _goal(name)]
    entity = SceneEntity(
        timestamp=timestamp(ns),
        frame_id=FIELD_FRAME,
        id="field",
        cubes=cubes,
        cylinders=cylinders,
        lines=[_field_lines()],
    )
    return SceneUpdate(entities=[entity])


def robot_entity(
    ns: int,
    name: str,
    x: float,
    y: float,
    theta: float,
    *,
    height: float | None = None,
    roll: float = 0.0,
    pitch: float = 0.0,
    colour_name: str = "robot",
    alpha: float = 1.0,
) -> SceneEntity:
    """A robot's body (a box of protocol.robot's size) and heading arrow at a field-frame pose; `height`: its body
    centre above the carpet (m; None: standing height)."""
    z = robot.STAND_HIND_SHOULDER_HEIGHT if height is None else height
    body = CubePrimitive(
        pose=pose(x, y, z, quaternion_rpy(roll, pitch, theta)),
        size=Vector3(x=robot.BODY_LENGTH, y=robot.BODY_WIDTH, z=robot.BODY_HEIGHT),
        color=colour(colour_name, alpha),
    )
    arrow = ArrowPrimitive(
        pose=pose(x, y, z + robot.BODY_HEIGHT, quaternion_rpy(0.0, 0.0, theta)),
        shaft_length=ARROW_LENGTH * 0.7,
        shaft_diameter=0.015,
        head_length=ARROW_LENGTH * 0.3,
        head_diameter=0.04,
        color=colour(colour_name, alpha),
    )
    return SceneEntity(timestamp=timestamp(ns), frame_id=FIELD_FRAME, id=name, cubes=[body], arrows=[arrow])


def ball_entity(ns: int, name: str, position: Sequence[float], alpha: float = 1.0) -> SceneEntity:
    """The ball (a sphere of its size) at a field-frame position (m; z: its centre)."""
    d = 2 * field.BALL_RADIUS
    x, y, z = (float(v) for v in position)
    sphere = SpherePrimitive(pose=pose(x, y, z), size=Vector3(x=d, y=d, z=d), color=colour("ball", alpha))
    return SceneEntity(timestamp=timestamp(ns), frame_id=FIELD_FRAME, id=name, spheres=[sphere])


def truth_scene(msg: GroundTruth, ns: int) -> list[tuple[str, SceneUpdate]]:
    """One robot's world as the simulator has it: the robot and the ball at truth."""
    r = msg.robot
    entities = [
        robot_entity(
            ns, "robot truth", r.x, r.y, r.theta, height=msg.robot_height, roll=msg.robot_roll, pitch=msg.robot_pitch
        ),
        ball_entity(ns, "ball truth", msg.ball),
    ]
    return [(TRUTH_TOPIC, SceneUpdate(entities=entities))]


def world_scene(msg: WorldTruth, ns: int) -> list[tuple[str, SceneUpdate]]:
    """A match's world as the simulator has it: every robot in its uniform's colour, and the ball."""
    entities = [
        robot_entity(
            ns,
            f"{r.colour} {r.number}",
            r.pose.x,
            r.pose.y,
            r.pose.theta,
            height=r.height,
            roll=r.roll,
            pitch=r.pitch,
            colour_name=r.colour if r.colour in COLOURS else "robot",
        )
        for r in msg.robots
    ]
    entities.append(ball_entity(ns, "ball truth", msg.ball))
    return [(TRUTH_TOPIC, SceneUpdate(entities=entities))]


#: The truth's conversions: its scene, and the whole message as JSON (ball velocity, fallen flags: no place in
#: the scene). The exporter uses them; the player's live server gets them from its composition root only.
TRUTH_CONVERSIONS: tuple[Conversion, ...] = (
    Conversion(GroundTruth.TYPE, {TRUTH_TOPIC: SceneUpdate}, truth_scene),
    json_conversion(GroundTruth),
    Conversion(WorldTruth.TYPE, {TRUTH_TOPIC: SceneUpdate}, world_scene),
    json_conversion(WorldTruth),
)
