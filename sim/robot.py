"""The ERS-7-like robot: a URDF generated from protocol.robot's dimensions, its joints and accelerometer.

Links (parent -> child, joint): torso -> {leg}_shoulder (rotator) -> {leg}_thigh (abductor) ->
{leg}_shin (knee, paw sphere at its end); torso -> neck (head_tilt) -> head_pan (head_pan) ->
head (head_nod) -> jaw (mouth); torso -> tail_base (tail_tilt) -> tail (tail_pan).
Joint axes follow the sign conventions at the top of protocol/robot.py. With all joints at 0 the
legs hang straight down, the neck points up, the head looks forward and the tail points backwards.
Only the torso, the head and the paws collide (boxes and spheres); self-collision is off, and robots in one
world collide with each other (PyBullet's default between bodies). A robot in a team wears its uniform: thin
coloured patches on the torso's top and sides (UNIFORM_PATCHES), a body of their own, massless and visual only,
that `dress()` puts on the torso before a picture is taken: the segmentation tells them apart from the shell, and
the robot's dynamics are the plain robot's (fixed links would cost every physics step: about 9 % at 8 robots).
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np
from pybullet_utils.bullet_client import BulletClient

from protocol import robot as spec
from protocol.posture import SHOULDER_Z, stand_body_pose
from sim.labels import UNIFORM_LABELS, Label
from sim.world import GRAVITY, World

# --- our choices, where protocol.robot and SPECS.md say nothing ------------------
SHOULDER_MASS = 0.01  # kg, the small link between rotator and abductor (taken from the upper leg)
NECK_MASS = 0.05  # kg, of MASS_HEAD
PAN_MASS = 0.01  # kg, of MASS_HEAD
JAW_MASS = 0.02  # kg, of MASS_HEAD
TAIL_BASE_MASS = 0.005  # kg, of MASS_TAIL
HEAD_CENTRE_X = 0.015  # m, head sphere centre ahead of the nod axis
JAW_PIVOT = (0.02, 0.0, -0.032)  # m, mouth axis in the head frame
TAIL_LENGTH = 0.08  # m
LEG_THICKNESS = 0.024  # m, square section of the upper and lower legs
NECK_RADIUS = 0.015  # m
PAW_FRICTION = 1.0  # lateral friction coefficient of the rubber paws

# Joint torque limits (N m) and the position gain rate (1/s): pybullet's position gain is per step,
# so kp = POSITION_GAIN_RATE / physics_hz keeps the servo's time constant when the rate changes.
# The servo runs at its maximum speed (SPECS.md) until it is 1 / POSITION_GAIN_RATE s from its target, then
# closes in exponentially. 90 % of a 0.05 rad leg step takes 28 ms at 75/s (13 ms time constant), 44 ms at the
# former 50/s, 9 ms at SPECS's 4.87 rad/s. 75/s is issue 13's choice: the walk, its locus as before, makes 0.33 m/s;
# at 100/s the forward kick, its keyframes set at 50/s, misses its aim by 10 deg (kicks.py's goal: 6) and the
# odometry errs more (station/training/walk_issue13_servo_rates.md).
LEG_TORQUE = 1.5  # N m
HEAD_TORQUE = 1.0  # N m
TAIL_TORQUE = 0.2  # N m, tail and mouth
POSITION_GAIN_RATE = 75.0  # 1/s
VELOCITY_GAIN = 1.0

COLOUR_BODY = (0.25, 0.25, 0.27, 1.0)  # RGBA, the robot's dark shell
COLOUR_JOINT = (0.12, 0.12, 0.12, 1.0)  # RGBA, joints and paws
LIMP_FRICTION = 0.02  # N m, what an unpowered joint's gears resist with (a limp robot folds, slowly)

#: Uniform colours (RGBA): a deep red and a dark blue. As the camera sees them (median YUV over a few views), red
#: is about (41, 112, 204): as red as the ball (89, 87, 196) and the beacons' pink (88, 136, 186) but darker by
#: some 45 levels, its U half way between theirs; blue about (29, 171, 113): as blue as the sky-blue goal
#: (89, 163, 82) but darker by 60 and redder by 30. The shell is (18, 130, 127). Today's colour classes
#: (player/vision/colours.py) have no red or blue: the colour table reads both uniforms as UNKNOWN.
UNIFORMS: dict[str, tuple[float, float, float, float]] = {
    "red": (0.80, 0.03, 0.06, 1.0),
    "blue": (0.08, 0.14, 0.72, 1.0),
}
UNIFORM_THICKNESS = 0.004  # m


@dataclass(frozen=True)
class Shape:
    """A geometric primitive in a link's frame: kind 'box' (size x, y, z), 'sphere' (r) or 'cylinder' (r, length)."""

    kind: str
    dims: tuple[float, ...]  # m
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)  # rad

    def inertia(self, mass: float) -> tuple[float, float, float]:
        """Principal moments (kg m^2) of a solid of this shape and `mass`, about its centre."""
        if self.kind == "box":
            x, y, z = self.dims
            return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)
        if self.kind == "sphere":
            i = 0.4 * mass * self.dims[0] ** 2
            return (i, i, i)
        r, h = self.dims
        side = mass * (3 * r * r + h * h) / 12
        return (side, side, 0.5 * mass * r * r)

    def urdf(self) -> str:
        """The <origin> and <geometry> elements of this shape."""
        if self.kind == "box":
            geometry = f'<box size="{_v(self.dims)}"/>'
        elif self.kind == "sphere":
            geometry = f'<sphere radius="{self.dims[0]:.6f}"/>'
        else:
            geometry = f'<cylinder radius="{self.dims[0]:.6f}" length="{self.dims[1]:.6f}"/>'
        return f'<origin xyz="{_v(self.xyz)}" rpy="{_v(self.rpy)}"/><geometry>{geometry}</geometry>'


@dataclass(frozen=True)
class LinkSpec:
    """One link: its mass sits in its first visual shape; `collisions` may be empty."""

    name: str
    mass: float  # kg
    visuals: tuple[Shape, ...]
    collisions: tuple[Shape, ...] = ()
    colour: tuple[float, float, float, float] = COLOUR_BODY
    # PyBullet keeps one colour per material name: every link of the robot shows the same "c" (as rendered, the
    # joints' dark COLOUR_JOINT). Kept so, for the robot's images to stay; the uniform's material has its own name.
    material: str = "c"

    def urdf(self) -> str:
        """The <link> element."""
        body = self.visuals[0]
        ixx, iyy, izz = body.inertia(self.mass)
        parts = [
            f'<link name="{self.name}"><inertial><origin xyz="{_v(body.xyz)}" rpy="{_v(body.rpy)}"/>'
            f'<mass value="{self.mass:.6f}"/>'
            f'<inertia ixx="{ixx:.9g}" ixy="0" ixz="0" iyy="{iyy:.9g}" iyz="0" izz="{izz:.9g}"/></inertial>'
        ]
        material = f'<material name="{self.material}"><color rgba="{_v(self.colour)}"/></material>'
        parts.extend(f"<visual>{shape.urdf()}{material}</visual>" for shape in self.visuals)
        parts.extend(f"<collision>{shape.urdf()}</collision>" for shape in self.collisions)
        parts.append("</link>")
        return "".join(parts)


@dataclass(frozen=True)
class JointLink:
    """A revolute joint of protocol.robot.JOINTS and the child link it moves."""

    joint: str  # name in protocol.robot.JOINT_NAMES
    parent: str
    xyz: tuple[float, float, float]  # m, joint origin in the parent link's frame
    axis: tuple[float, float, float]
    child: LinkSpec
    torque: float  # N m

    def urdf(self) -> str:
        """The <joint> and child <link> elements."""
        js = spec.JOINTS[spec.JOINT_INDEX[self.joint]]
        return (
            f'<joint name="{self.joint}" type="revolute"><parent link="{self.parent}"/>'
            f'<child link="{self.child.name}"/><origin xyz="{_v(self.xyz)}" rpy="0 0 0"/><axis xyz="{_v(self.axis)}"/>'
            f'<limit lower="{js.lower:.9g}" upper="{js.upper:.9g}" effort="{self.torque:.6g}"'
            f' velocity="{js.max_speed:.6g}"/>'
            f"</joint>{self.child.urdf()}"
        )


def _v(values: tuple[float, ...]) -> str:
    return " ".join(f"{x:.9g}" for x in values)


def _leg(leg: str) -> list[JointLink]:
    front, left = leg.endswith("f"), leg.startswith("l")
    side = 1.0 if left else -1.0
    shoulder = ((spec.SHOULDER_X if front else -spec.SHOULDER_X), side * spec.SHOULDER_Y, SHOULDER_Z)
    lower = spec.lower_leg_length(leg)
    shin = lower - spec.PAW_RADIUS
    paw = Shape("sphere", (spec.PAW_RADIUS,), (0.0, 0.0, -lower))
    return [
        JointLink(
            f"{leg}_rotator",
            "torso",
            shoulder,
            (0.0, -1.0, 0.0),
            LinkSpec(f"{leg}_shoulder", SHOULDER_MASS, (Shape("sphere", (0.015,)),), colour=COLOUR_JOINT),
            LEG_TORQUE,
        ),
        JointLink(
            f"{leg}_abductor",
            f"{leg}_shoulder",
            (0.0, 0.0, 0.0),
            (side, 0.0, 0.0),
            LinkSpec(
                f"{leg}_thigh",
                spec.MASS_UPPER_LEG - SHOULDER_MASS,
                (Shape("box", (LEG_THICKNESS, LEG_THICKNESS, spec.UPPER_LEG), (0.0, 0.0, -spec.UPPER_LEG / 2)),),
            ),
            LEG_TORQUE,
        ),
        JointLink(
            f"{leg}_knee",
            f"{leg}_thigh",
            (0.0, side * spec.KNEE_OFFSET, -spec.UPPER_LEG),
            (0.0, -1.0, 0.0) if front else (0.0, 1.0, 0.0),  # positive bends: front paw forward, hind paw back
            LinkSpec(
                f"{leg}_shin",
                spec.MASS_LOWER_LEG,
                (Shape("box", (LEG_THICKNESS, LEG_THICKNESS, shin), (0.0, 0.0, -shin / 2)), paw),
                (paw,),
            ),
            LEG_TORQUE,
        ),
    ]


def _head() -> list[JointLink]:
    head_mass = spec.MASS_HEAD - NECK_MASS - PAN_MASS - JAW_MASS
    head = Shape("sphere", (spec.HEAD_RADIUS,), (HEAD_CENTRE_X, 0.0, 0.0))
    return [
        JointLink(
            "head_tilt",
            "torso",
            (spec.NECK_BASE_X, 0.0, spec.NECK_BASE_Z),
            (0.0, -1.0, 0.0),
            LinkSpec(
                "neck", NECK_MASS, (Shape("cylinder", (NECK_RADIUS, spec.NECK_LENGTH), (0, 0, spec.NECK_LENGTH / 2)),)
            ),
            HEAD_TORQUE,
        ),
        JointLink(
            "head_pan",
            "neck",
            (0.0, 0.0, spec.NECK_LENGTH),
            (0.0, 0.0, 1.0),
            LinkSpec("head_pan", PAN_MASS, (Shape("sphere", (NECK_RADIUS,)),), colour=COLOUR_JOINT),
            HEAD_TORQUE,
        ),
        JointLink(
            "head_nod",
            "head_pan",
            (0.0, 0.0, 0.0),
            (0.0, -1.0, 0.0),
            LinkSpec("head", head_mass, (head,), (head,)),
            HEAD_TORQUE,
        ),
        JointLink(
            "mouth",
            "head",
            JAW_PIVOT,
            (0.0, -1.0, 0.0),  # negative opens: the jaw swings down
            LinkSpec("jaw", JAW_MASS, (Shape("box", (0.035, 0.03, 0.01), (0.0175, 0.0, 0.0)),), colour=COLOUR_JOINT),
            TAIL_TORQUE,
        ),
    ]


def _tail() -> list[JointLink]:
    root = (-spec.BODY_LENGTH / 2, 0.0, spec.BODY_HEIGHT / 2 - 0.01)
    tail = Shape("cylinder", (0.006, TAIL_LENGTH), (-TAIL_LENGTH / 2, 0.0, 0.0), (0.0, math.pi / 2, 0.0))
    return [
        JointLink(
            "tail_tilt",
            "torso",
            root,
            (0.0, 1.0, 0.0),  # the tail points backwards: +y lifts it
            LinkSpec("tail_base", TAIL_BASE_MASS, (Shape("sphere", (0.008,)),), colour=COLOUR_JOINT),
            TAIL_TORQUE,
        ),
        JointLink(
            "tail_pan",
            "tail_base",
            (0.0, 0.0, 0.0),
            (0.0, 0.0, -1.0),  # -z swings a backward tail left
            LinkSpec("tail", spec.MASS_TAIL - TAIL_BASE_MASS, (tail,)),
            TAIL_TORQUE,
        ),
    ]


def joint_links() -> tuple[JointLink, ...]:
    """Every joint with its child link, in protocol.robot.JOINTS order."""
    by_name = {j.joint: j for j in [*(x for leg in spec.LEGS for x in _leg(leg)), *_head(), *_tail()]}
    return tuple(by_name[name] for name in spec.JOINT_NAMES)


def _uniform_patches() -> tuple[tuple[str, Shape], ...]:
    """The uniform's patches (link name, shape in the torso frame): on the top and on both sides of the torso."""
    t, length = UNIFORM_THICKNESS, 0.7 * spec.BODY_LENGTH
    top_z, side_y = spec.BODY_HEIGHT / 2 + t / 2, spec.BODY_WIDTH / 2 + t / 2
    return (
        ("uniform_top", Shape("box", (length, 0.8 * spec.BODY_WIDTH, t), (0.0, 0.0, top_z))),
        ("uniform_left", Shape("box", (length, t, 0.7 * spec.BODY_HEIGHT), (0.0, side_y, 0.0))),
        ("uniform_right", Shape("box", (length, t, 0.7 * spec.BODY_HEIGHT), (0.0, -side_y, 0.0))),
    )


#: Names of the uniform's patches, in the order they are built.
UNIFORM_PATCHES: tuple[str, ...] = tuple(name for name, _ in _uniform_patches())


def torso() -> LinkSpec:
    """The base link: the torso box, centred on the body centre."""
    box = Shape("box", (spec.BODY_LENGTH, spec.BODY_WIDTH, spec.BODY_HEIGHT))
    return LinkSpec("torso", spec.MASS_BODY, (box,), (box,))


def _document(name: str, links: str) -> str:
    """A URDF document of `links`, one element a line (PyBullet's parser refuses it all on one line)."""
    return f'<?xml version="1.0"?><robot name="{name}">{links}</robot>'.replace("><", ">\n<")


def urdf() -> str:
    """The robot as a URDF document."""
    return _document("ers7", torso().urdf() + "".join(j.urdf() for j in joint_links()))


def uniform_urdf(uniform: str) -> str:
    """A uniform (a key of UNIFORMS) as a URDF document: one massless link in the torso's frame, its patches visual
    shapes, nothing that collides."""
    shapes = tuple(shape for _, shape in _uniform_patches())
    return _document("uniform", LinkSpec("uniform", 0.0, shapes, colour=UNIFORMS[uniform], material="uniform").urdf())


def total_mass() -> float:
    """kg, the sum of all link masses (protocol.robot.MASS_TOTAL; a uniform weighs nothing)."""
    return torso().mass + sum(j.child.mass for j in joint_links())


def _load(client: BulletClient, document: str, **options: object) -> int:
    """The body of a URDF `document`, loaded from a temporary file."""
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix="ers7-")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(document)
        return client.loadURDF(path, **options)
    finally:
        os.unlink(path)


# --- the robot in a PyBullet client -----------------------------------------------------


class Robot:
    """One ERS-7-like robot in a PyBullet client, position-controlled joint by joint.

    `uniform` (a key of UNIFORMS, or None for none) dresses it: `uniform_body` is then the uniform's body.
    """

    def __init__(self, client: BulletClient, physics_hz: int, uniform: str | None = None) -> None:
        if uniform is not None and uniform not in UNIFORMS:
            raise ValueError(f"Robot: uniform must be one of {sorted(UNIFORMS)} or None, got {uniform!r}")
        self.client = client
        self.uniform = uniform
        self.body: int = _load(client, urdf(), flags=client.URDF_USE_INERTIA_FROM_FILE)
        self.uniform_body: int | None = (
            None if uniform is None else _load(client, uniform_urdf(uniform), useFixedBase=1)
        )
        # A base's pose in PyBullet is its inertial frame's, which URDF puts on the link's first visual shape (the
        # uniform's top patch, above the torso's centre): dress() composes it onto the torso's frame.
        self._uniform_inertial: tuple[tuple[float, ...], tuple[float, ...]] = (
            ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
            if self.uniform_body is None
            else tuple(client.getDynamicsInfo(self.uniform_body, -1)[3:5])  # type: ignore[assignment]
        )
        names = {client.getJointInfo(self.body, i)[1].decode(): i for i in range(client.getNumJoints(self.body))}
        #: PyBullet joint index of each joint, in protocol.robot.JOINTS order.
        self.joint_ids: tuple[int, ...] = tuple(names[n] for n in spec.JOINT_NAMES)
        self.head_link: int = names["head_nod"]  # a link's index is its parent joint's
        links = joint_links()
        self._torques = tuple(j.torque for j in links)
        self._speeds = tuple(j.max_speed for j in spec.JOINTS)
        self._kp = POSITION_GAIN_RATE / physics_hz
        # Bound PyBullet calls (BulletClient builds a new partial on every attribute access).
        self._control = client.setJointMotorControl2
        self._joint_states = client.getJointStates
        self._base_pose = client.getBasePositionAndOrientation
        self._base_velocity = client.getBaseVelocity
        self._matrix = client.getMatrixFromQuaternion
        for leg in spec.LEGS:
            client.changeDynamics(self.body, names[f"{leg}_knee"], lateralFriction=PAW_FRICTION, frictionAnchor=True)
        self._commanded: tuple[float, ...] | None = None

    def reset(self, x: float, y: float, theta: float, joints: tuple[float, ...], roll: float = 0.0) -> None:
        """Teleport the robot standing at (x, y, theta), field frame, with `joints` (rad) and zero velocity.

        A `roll` (rad, positive: onto the right side) lays it over, high enough to drop onto the carpet."""
        height, pitch = stand_body_pose()
        if roll:
            pitch, height = 0.0, max(height, spec.BODY_WIDTH / 2 + spec.UPPER_LEG + 0.02)  # legs stick out sideways
        quat = self.client.getQuaternionFromEuler([roll, pitch, theta])
        self.client.resetBasePositionAndOrientation(self.body, [x, y, height + 0.001], quat)
        self.client.resetBaseVelocity(self.body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        for jid, angle in zip(self.joint_ids, joints):
            self.client.resetJointState(self.body, jid, angle, 0.0)
        self._commanded = None
        self.command(joints)

    def command(self, targets: tuple[float, ...]) -> None:
        """Servo every joint towards `targets` (rad, JOINTS order), at most at its maximum speed."""
        if targets == self._commanded:
            return  # the motors hold their last target
        self._commanded = targets
        control, mode = self._control, self.client.POSITION_CONTROL
        for jid, target, speed, torque in zip(self.joint_ids, targets, self._speeds, self._torques):
            control(
                self.body,
                jid,
                mode,
                targetPosition=target,
                force=torque,
                positionGain=self._kp,
                velocityGain=VELOCITY_GAIN,
                maxVelocity=speed,
            )

    def dress(self) -> None:
        """Put the uniform on the torso where it is now (before a picture; nothing without a uniform)."""
        if self.uniform_body is not None:
            pos, quat = self._base_pose(self.body)  # the torso's inertial frame is its link frame
            pos, quat = self.client.multiplyTransforms(pos, quat, *self._uniform_inertial)
            self.client.resetBasePositionAndOrientation(self.uniform_body, pos, quat)

    def relax(self) -> None:
        """Unpower every joint: each then resists only with LIMP_FRICTION (a later command() powers it again)."""
        self._commanded = None
        control, mode = self._control, self.client.VELOCITY_CONTROL
        for jid in self.joint_ids:
            control(self.body, jid, mode, targetVelocity=0.0, force=LIMP_FRICTION)

    def joint_angles(self) -> np.ndarray:
        """Measured joint angles (rad, float32, JOINTS order)."""
        return np.array([s[0] for s in self._joint_states(self.body, self.joint_ids)], dtype=np.float32)

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Body-centre position (m) and body-to-world rotation matrix, world (= field) frame."""
        pos, quat = self._base_pose(self.body)
        return np.array(pos), self._rotation(quat)

    def base_velocity(self) -> np.ndarray:
        """Body-centre linear velocity (m/s), world frame."""
        return np.array(self._base_velocity(self.body)[0])

    def head_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Position (m) and rotation matrix of the head link's frame (the nod axis), world frame."""
        state = self.client.getLinkState(self.body, self.head_link, computeForwardKinematics=True)
        return np.array(state[4]), self._rotation(state[5])

    def _rotation(self, quaternion: tuple[float, ...]) -> np.ndarray:
        """3 x 3 rotation matrix (link to world) of a PyBullet quaternion (x, y, z, w)."""
        return np.array(self._matrix(quaternion), dtype=np.float64).reshape(3, 3)


def add_robot(world: World, physics_hz: int, uniform: str | None = None) -> Robot:
    """A robot (in `uniform`, or none) added to `world`'s client, labelled: ROBOT, its uniform its colour's."""
    robot = Robot(world.client, physics_hz, uniform)
    world.labels.add(robot.body, Label.ROBOT)
    if robot.uniform_body is not None:
        world.labels.add(robot.uniform_body, UNIFORM_LABELS[uniform])  # type: ignore[index]  # a uniform: a colour
    return robot


class Accelerometer:
    """Body-frame linear acceleration including gravity (m/s^2, x forward, y left, z up).

    Finite differences of the body-centre velocity between samples, plus the reaction to gravity:
    a robot at rest reads about +9.81 on z.
    """

    def __init__(self) -> None:
        self._velocity: np.ndarray | None = None

    def reset(self, velocity: np.ndarray | None = None) -> None:
        """Start again from `velocity` (m/s, world), e.g. after a teleport; None: the next sample reads gravity only."""
        self._velocity = None if velocity is None else np.array(velocity, dtype=np.float64)

    def sample(self, velocity: np.ndarray, rotation: np.ndarray, dt: float) -> np.ndarray:
        """The reading from the body's world velocity (m/s) and body-to-world rotation, `dt` s after the last."""
        accel = np.array([0.0, 0.0, GRAVITY])
        if self._velocity is not None and dt > 0.0:
            accel += (velocity - self._velocity) / dt
        self._velocity = np.array(velocity, copy=True)
        return rotation.T @ accel
