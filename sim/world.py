"""The robot's world in PyBullet: carpet, white lines, the two goals, the four beacons and the ball.

For the new-goal challenge (issue 17, report Sec. 7.2.3) one goal may be the new goal instead: a frame with an
empty middle, two posts and a crossbar in the goal's colour standing on the goal line, with no back and no side
walls, so that a ball kicked between the posts rolls through (`build_world(new_goal=COLOUR)`).

Every dimension comes from protocol.field. The physics ground is an infinite plane. The carpet is not drawn by
TinyRenderer: a flat rectangle of one colour, it is what a camera's ray meets when it meets nothing else above the
floor, and sim/camera.py fills those pixels in itself (`World.floor`), for a fraction of the cost of rasterising
it (about 5 of a camera's 10 CPU ms at 8 robots; more when the camera looks down). The ground's visual shape is
transparent, which TinyRenderer skips. The lines are visual-only meshes tiled into small cells (TinyRenderer's
cost grows with the screen area of each triangle, and large triangles crossing the camera plane are the worst).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as dataclass_field

import numpy as np
from pybullet_utils.bullet_client import BulletClient

from protocol import field
from sim.labels import BEACON_BAND_LABELS, GOAL_LABELS, Label, LabelMap

GRAVITY = 9.81  # m/s^2

#: Colours of the world (RGBA, 0..1), by protocol.field's colour names and a few of our own.
COLOURS: dict[str, tuple[float, float, float, float]] = {
    "carpet": (0.13, 0.55, 0.18, 1.0),
    "line": (0.97, 0.97, 0.97, 1.0),
    "ball": (1.0, 0.42, 0.0, 1.0),
    field.YELLOW: (1.0, 0.85, 0.05, 1.0),
    field.SKYBLUE: (0.25, 0.65, 1.0, 1.0),
    field.PINK: (1.0, 0.35, 0.65, 1.0),
    field.WHITE: (0.97, 0.97, 0.97, 1.0),
}

LINE_TILE = 0.25  # m, longest piece of a line quad
LINE_LIFT = 0.002  # m, lines float this far above the carpet (visual only)
CIRCLE_SEGMENTS = 32  # pieces of the centre circle

# Contact properties (tuned: a ball rolled at 1 m/s stops after about 1.5 m, at 0.5 m/s after 0.45 m, at 2 m/s
# after 4.4 m; see tests/test_sim.py).
CARPET_FRICTION = 1.0  # lateral friction coefficient of the ground
BALL_MASS = 0.045  # kg
BALL_FRICTION = 0.8  # lateral friction coefficient
BALL_ROLLING_FRICTION = 0.0015  # rolling friction coefficient (about 0.25 m/s^2 of deceleration)
BALL_SPINNING_FRICTION = 0.001  # spinning friction coefficient
BALL_LINEAR_DAMPING = 0.1  # Bullet's velocity damping per second (fraction)
BALL_ANGULAR_DAMPING = 0.0  # Bullet's angular velocity damping per second (fraction)
BALL_RESTITUTION = 0.3


def configure_physics(client: BulletClient, physics_hz: int, solver_iterations: int) -> None:
    """Gravity, the fixed time step and solver settings, chosen for determinism and speed."""
    client.setGravity(0.0, 0.0, -GRAVITY)
    client.setPhysicsEngineParameter(
        fixedTimeStep=1.0 / physics_hz,
        numSubSteps=0,
        numSolverIterations=solver_iterations,
        deterministicOverlappingPairs=1,
    )


def _quads_mesh(quads: list[np.ndarray], z: float) -> tuple[list[list[float]], list[int]]:
    """Vertices and triangle indices of planar quads (each 4 x 2 corners, counter-clockwise from above) at height z."""
    vertices: list[list[float]] = []
    indices: list[int] = []
    for quad in quads:
        base = len(vertices)
        vertices.extend([float(x), float(y), z] for x, y in quad)
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3])
    return vertices, indices


def flat_visual(
    client: BulletClient, quads: list[np.ndarray], z: float, rgba: tuple[float, float, float, float]
) -> int:
    """A visual shape of horizontal quads facing up, of colour `rgba`."""
    vertices, indices = _quads_mesh(quads, z)
    normals = [[0.0, 0.0, 1.0]] * len(vertices)
    return client.createVisualShape(
        client.GEOM_MESH, vertices=vertices, indices=indices, normals=normals, rgbaColor=rgba
    )


def carpet_quad() -> np.ndarray:
    """The carpet's outline, CARPET_LENGTH x CARPET_WIDTH, as one quad (4 x 2 corners, counter-clockwise)."""
    x, y = field.CARPET_LENGTH / 2, field.CARPET_WIDTH / 2
    return np.array([[-x, -y], [x, -y], [x, y], [-x, y]])


@dataclass(frozen=True)
class Floor:
    """The carpet as a camera draws it (sim/camera.py): a rectangle at z = 0 centred on the origin, one colour."""

    body: int  # the ground's body id (labelled FIELD)
    half_length: float  # m, along x
    half_width: float  # m, along y
    rgba: tuple[float, float, float, float]  # its colour, lit as TinyRenderer lights a surface facing up


def _strip(x0: float, y0: float, x1: float, y1: float, width: float, extend: float) -> list[np.ndarray]:
    """A straight strip of `width` along a centre line, extended by `extend` at both ends, in pieces."""
    start, end = np.array([x0, y0]), np.array([x1, y1])
    length = float(np.linalg.norm(end - start))
    along = (end - start) / length
    across = np.array([-along[1], along[0]]) * width / 2
    start, end = start - along * extend, end + along * extend
    pieces = max(1, math.ceil((length + 2 * extend) / LINE_TILE))
    cuts = [start + (end - start) * k / pieces for k in range(pieces + 1)]
    return [np.array([a - across, b - across, b + across, a + across]) for a, b in zip(cuts[:-1], cuts[1:])]


def line_quads() -> list[np.ndarray]:
    """The white lines of protocol.field (straight lines and the centre circle) as quads."""
    half = field.LINE_WIDTH / 2
    quads: list[np.ndarray] = []
    for seg in field.line_segments():
        quads.extend(_strip(seg.x0, seg.y0, seg.x1, seg.y1, field.LINE_WIDTH, half))
    r_in, r_out = field.CENTRE_CIRCLE_RADIUS - half, field.CENTRE_CIRCLE_RADIUS + half
    for k in range(CIRCLE_SEGMENTS):
        a0, a1 = 2 * math.pi * k / CIRCLE_SEGMENTS, 2 * math.pi * (k + 1) / CIRCLE_SEGMENTS
        quads.append(
            np.array(
                [
                    [r_in * math.cos(a0), r_in * math.sin(a0)],
                    [r_out * math.cos(a0), r_out * math.sin(a0)],
                    [r_out * math.cos(a1), r_out * math.sin(a1)],
                    [r_in * math.cos(a1), r_in * math.sin(a1)],
                ]
            )
        )
    return quads


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: centre (m) and half extents (m), field frame."""

    centre: tuple[float, float, float]
    half: tuple[float, float, float]


def goal_boxes(colour: str) -> tuple[Box, ...]:
    """The walls of one goal (back, two sides, the bar over the mouth), outside its inner volume."""
    gx, gy = field.GOAL_CENTRES[colour]
    sign = math.copysign(1.0, gx)  # +1: the goal extends towards +x behind its line
    w, d, h, t = field.GOAL_WIDTH / 2, field.GOAL_DEPTH, field.GOAL_HEIGHT, field.GOAL_WALL
    back = Box((gx + sign * (d + t / 2), gy, h / 2), (t / 2, w + t, h / 2))
    sides = tuple(Box((gx + sign * d / 2, gy + s * (w + t / 2), h / 2), (d / 2, t / 2, h / 2)) for s in (-1, 1))
    bar = Box((gx + sign * t / 2, gy, h + t / 2), (t / 2, w + t, t / 2))
    return (back, *sides, bar)


NEW_GOAL_POST = 0.05  # m, side of the new goal's square posts and of its crossbar


def frame_boxes(colour: str) -> tuple[Box, ...]:
    """The new goal of `colour`: two posts and a crossbar on its goal line, the mouth as wide and high as a goal's
    (its inner edges where the normal goal's walls are), nothing behind."""
    gx, gy = field.GOAL_CENTRES[colour]
    sign = math.copysign(1.0, gx)
    w, h, p = field.GOAL_WIDTH / 2, field.GOAL_HEIGHT, NEW_GOAL_POST
    x = gx + sign * p / 2  # behind the line, as the normal goal's walls are
    posts = tuple(Box((x, gy + s * (w + p / 2), (h + p) / 2), (p / 2, p / 2, (h + p) / 2)) for s in (-1, 1))
    bar = Box((x, gy, h + p / 2), (p / 2, w, p / 2))
    return (*posts, bar)


@dataclass
class World:
    """The bodies of the field in one PyBullet client, and the label of each."""

    client: BulletClient
    ground: int  # the carpet
    lines: int
    goals: dict[str, int]
    beacons: dict[str, tuple[int, ...]]  # beacon name -> body ids: pole, then bands bottom to top
    ball: int
    labels: LabelMap = dataclass_field(default_factory=LabelMap)

    @property
    def floor(self) -> Floor:
        """The carpet, which the cameras draw themselves (the module docstring)."""
        return Floor(self.ground, field.CARPET_LENGTH / 2, field.CARPET_WIDTH / 2, COLOURS["carpet"])

    def place_ball(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
        """Put the ball on the carpet at (x, y), rolling without slip at (vx, vy) m/s."""
        r = field.BALL_RADIUS
        self.client.resetBasePositionAndOrientation(self.ball, [x, y, r], [0.0, 0.0, 0.0, 1.0])
        self.client.resetBaseVelocity(self.ball, [vx, vy, 0.0], [-vy / r, vx / r, 0.0])

    def ball_state(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Ball position (m) and velocity (m/s), field frame."""
        pos, _ = self.client.getBasePositionAndOrientation(self.ball)
        vel, _ = self.client.getBaseVelocity(self.ball)
        return tuple(map(float, pos)), tuple(map(float, vel))  # type: ignore[return-value]


def _static_boxes(client: BulletClient, boxes: tuple[Box, ...], colour: str) -> int:
    halves = [list(b.half) for b in boxes]
    centres = [list(b.centre) for b in boxes]
    n = len(boxes)
    col = client.createCollisionShapeArray(
        shapeTypes=[client.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=centres
    )
    vis = client.createVisualShapeArray(
        shapeTypes=[client.GEOM_BOX] * n,
        halfExtents=halves,
        visualFramePositions=centres,
        rgbaColors=[COLOURS[colour]] * n,
    )
    return client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis)


def _cylinder(client: BulletClient, x: float, y: float, z0: float, z1: float, colour: str) -> int:
    radius, length = field.BEACON_RADIUS, z1 - z0
    vis = client.createVisualShape(client.GEOM_CYLINDER, radius=radius, length=length, rgbaColor=COLOURS[colour])
    col = client.createCollisionShape(client.GEOM_CYLINDER, radius=radius, height=length)
    return client.createMultiBody(
        baseMass=0.0, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis, basePosition=[x, y, (z0 + z1) / 2]
    )


def _ball(client: BulletClient) -> int:
    r = field.BALL_RADIUS
    col = client.createCollisionShape(client.GEOM_SPHERE, radius=r)
    vis = client.createVisualShape(client.GEOM_SPHERE, radius=r, rgbaColor=COLOURS["ball"])
    ball = client.createMultiBody(
        baseMass=BALL_MASS, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis, basePosition=[0.0, 0.0, r]
    )
    client.changeDynamics(
        ball,
        -1,
        lateralFriction=BALL_FRICTION,
        rollingFriction=BALL_ROLLING_FRICTION,
        spinningFriction=BALL_SPINNING_FRICTION,
        linearDamping=BALL_LINEAR_DAMPING,
        angularDamping=BALL_ANGULAR_DAMPING,
        restitution=BALL_RESTITUTION,
    )
    return ball


def build_world(client: BulletClient, new_goal: str = "") -> World:
    """Create the field's bodies in `client` (physics configured separately) and label them; `new_goal`: the
    colour of the goal built as the new goal's frame (frame_boxes), "" for none."""
    # The ground: an infinite collision plane with the carpet as a transparent visual shape, which TinyRenderer
    # skips (the cameras draw the carpet: World.floor); without a visual shape it would be drawn with its collision
    # shape, a checkered plane.
    plane = client.createCollisionShape(client.GEOM_PLANE)
    carpet = flat_visual(client, [carpet_quad()], 0.0, (*COLOURS["carpet"][:3], 0.0))
    ground = client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=plane, baseVisualShapeIndex=carpet)
    client.changeDynamics(ground, -1, lateralFriction=CARPET_FRICTION, restitution=0.0)
    lines = client.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=-1,
        baseVisualShapeIndex=flat_visual(client, line_quads(), LINE_LIFT, COLOURS["line"]),
    )
    goals = {
        colour: _static_boxes(client, frame_boxes(colour) if colour == new_goal else goal_boxes(colour), colour)
        for colour in field.GOAL_CENTRES
    }
    beacons: dict[str, tuple[int, ...]] = {}
    for beacon in field.BEACONS:
        # The pole below the bands is white, like the bottom band (and labelled so).
        ids = [_cylinder(client, beacon.x, beacon.y, 0.0, field.BEACON_BASE_HEIGHT, field.WHITE)]
        for k, colour in enumerate(beacon.bands):
            z0 = field.BEACON_BASE_HEIGHT + k * field.BEACON_BAND_HEIGHT
            ids.append(_cylinder(client, beacon.x, beacon.y, z0, z0 + field.BEACON_BAND_HEIGHT, colour))
        beacons[beacon.name] = tuple(ids)
    world = World(client, ground, lines, goals, beacons, _ball(client))
    world.labels.add(ground, Label.FIELD)
    world.labels.add(lines, Label.LINE)
    world.labels.add(world.ball, Label.BALL)
    for colour, body in goals.items():
        world.labels.add(body, GOAL_LABELS[colour])
    for beacon in field.BEACONS:
        pole, *bands = beacons[beacon.name]
        world.labels.add(pole, Label.BEACON_WHITE)
        for body, colour in zip(bands, beacon.bands):
            world.labels.add(body, BEACON_BAND_LABELS[colour])
    return world
