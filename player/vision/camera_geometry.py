"""Camera geometry from the kinematic chain: where the camera is, and pixels to the ground and back.

The chain is the simulated robot's (sim/robot.py builds its URDF from the same protocol.robot
constants): body centre -> shoulder (rotator about -y) -> abductor (about +-x) -> knee (offset
sideways, about -+y) -> paw sphere; body centre -> neck base (head tilt about -y) -> up the neck
-> head pan (about z) -> head nod (about -y) -> camera, CAMERA_FORWARD ahead and HEAD_TO_CAMERA
above the nod axis.

The body's height, pitch and roll come from the measured leg angles: the paw centres are
forward-kinematics points in the body frame, and the ground is the plane PAW_RADIUS below the
plane through them (least squares over the four paws). The body's yaw is not sensed; it
defines the robot frame:

Robot frame: origin on the ground below the body centre, +x the body's forward axis
projected on the ground, +y left, +z up (DESIGN.md). Percepts are expressed in it.

Image coordinates: u along a row (right), v down the rows, pixel (column c, row r) at
(u, v) = (c, r); the principal point is the image centre ((W-1)/2, (H-1)/2). The camera is a
pinhole with square pixels and the vertical field of view of protocol.robot (the simulator's
OpenGL projection), so the focal length is (H/2)/tan(FOV_V/2), about 192.6 px.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np

from protocol import robot
from protocol.posture import SHOULDER_Z

FOCAL = (robot.CAMERA_HEIGHT / 2) / math.tan(robot.CAMERA_FOV_V / 2)  # px, focal length
CX = (robot.CAMERA_WIDTH - 1) / 2  # px, principal point (image centre)
CY = (robot.CAMERA_HEIGHT - 1) / 2  # px


def _leg_table() -> np.ndarray:
    """Per leg (LEGS order): shoulder x, y, z (m), side (+1 left), knee axis sign, lower leg (m), joint indices."""
    rows = []
    for leg in robot.LEGS:
        front, side = leg.endswith("f"), (1.0 if leg.startswith("l") else -1.0)
        rows.append(
            (
                robot.SHOULDER_X if front else -robot.SHOULDER_X,
                side * robot.SHOULDER_Y,
                SHOULDER_Z,
                side,
                -1.0 if front else 1.0,  # knee axis (0, sign, 0): positive bends front paws forward, hind back
                robot.lower_leg_length(leg),
                robot.leg_joint(leg, "rotator"),
                robot.leg_joint(leg, "abductor"),
                robot.leg_joint(leg, "knee"),
            )
        )
    return np.array(rows, dtype=np.float64)


_LEGS = _leg_table()
_HEAD = np.array([robot.JOINT_INDEX[name] for name in robot.HEAD_JOINTS], dtype=np.int64)  # tilt, pan, nod
_NECK = np.array(
    [
        robot.NECK_BASE_X,
        0.0,
        robot.NECK_BASE_Z,
        robot.NECK_LENGTH,
        robot.CAMERA_FORWARD,
        robot.HEAD_TO_CAMERA,
        robot.UPPER_LEG,
        robot.KNEE_OFFSET,
        robot.PAW_RADIUS,
    ]
)  # m


# The chain's rotations are 3 x 3 tuples of row tuples (values on the stack, not arrays: a camera pose took
# some forty small array allocations, each paid with cold caches once a frame); products as np.dot would sum.
Matrix = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


@numba.njit(cache=True, nogil=True, inline="always")
def _ry(a: float) -> Matrix:  # pragma: no cover - compiled
    c, s = math.cos(a), math.sin(a)
    return ((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c))


@numba.njit(cache=True, nogil=True, inline="always")
def _rx(a: float) -> Matrix:  # pragma: no cover - compiled
    c, s = math.cos(a), math.sin(a)
    return ((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c))


@numba.njit(cache=True, nogil=True, inline="always")
def _rz(a: float) -> Matrix:  # pragma: no cover - compiled
    c, s = math.cos(a), math.sin(a)
    return ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))


@numba.njit(cache=True, nogil=True, inline="always")
def _row(a: Matrix, i: int, b: Matrix) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """Row i of the product a b."""
    return (
        a[i][0] * b[0][0] + a[i][1] * b[1][0] + a[i][2] * b[2][0],
        a[i][0] * b[0][1] + a[i][1] * b[1][1] + a[i][2] * b[2][1],
        a[i][0] * b[0][2] + a[i][1] * b[1][2] + a[i][2] * b[2][2],
    )


@numba.njit(cache=True, nogil=True, inline="always")
def _mm(a: Matrix, b: Matrix) -> Matrix:  # pragma: no cover - compiled
    """3 x 3 matrix product (numba's @ needs SciPy's BLAS, which we do not depend on)."""
    return (_row(a, 0, b), _row(a, 1, b), _row(a, 2, b))


@numba.njit(cache=True, nogil=True, inline="always")
def _mv(a: Matrix, x: float, y: float, z: float) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """3 x 3 matrix times the vector (x, y, z)."""
    return (
        a[0][0] * x + a[0][1] * y + a[0][2] * z,
        a[1][0] * x + a[1][1] * y + a[1][2] * z,
        a[2][0] * x + a[2][1] * y + a[2][2] * z,
    )


@numba.njit(cache=True, nogil=True)
def _det3(m: np.ndarray) -> float:  # pragma: no cover - compiled
    return (
        m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
        - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
        + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0])
    )


@numba.njit(cache=True, nogil=True)
def _solve3(m: np.ndarray, r: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """x with m x = r (Cramer's rule; m is the well-conditioned normal matrix of the paw plane fit)."""
    d = _det3(m)
    out = np.empty(3)
    for k in range(3):
        mk = m.copy()
        for i in range(3):
            mk[i, k] = r[i]
        out[k] = _det3(mk) / d
    return out


@numba.njit(cache=True, nogil=True)
def _paws(joints: np.ndarray, legs: np.ndarray, consts: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Paw centres (4 x 3, m) in the body frame from the joint angles (rad)."""
    upper, knee_offset = consts[6], consts[7]
    out = np.empty((4, 3))
    for i in range(4):
        sx, sy, sz, side, knee_sign, lower = legs[i, 0], legs[i, 1], legs[i, 2], legs[i, 3], legs[i, 4], legs[i, 5]
        q1, q2, q3 = joints[int(legs[i, 6])], joints[int(legs[i, 7])], joints[int(legs[i, 8])]
        # A rotation by q about axis (0, -1, 0) is Ry(-q); about (0, k, 0) it is Ry(k q); about (side, 0, 0) Rx(side q).
        shin = _mv(_ry(knee_sign * q3), 0.0, 0.0, -lower)
        p = _mv(_mm(_ry(-q1), _rx(side * q2)), shin[0], side * knee_offset + shin[1], shin[2] - upper)
        out[i, 0], out[i, 1], out[i, 2] = sx + p[0], sy + p[1], sz + p[2]
    return out


@numba.njit(cache=True, nogil=True)
def _chain(
    joints: np.ndarray, legs: np.ndarray, head: np.ndarray, consts: np.ndarray
) -> np.ndarray:  # pragma: no cover
    """[height, pitch, roll, camera position (3), camera rotation (9, row-major)] in the robot frame."""
    paws = _paws(joints, legs, consts)
    # Least-squares plane z = a + b x + c y through the paw centres (body frame).
    normal = np.zeros((3, 3))
    rhs = np.zeros(3)
    for i in range(4):
        row = (1.0, paws[i, 0], paws[i, 1])
        for j in range(3):
            rhs[j] += row[j] * paws[i, 2]
            for k in range(3):
                normal[j, k] += row[j] * row[k]
    coef = _solve3(normal, rhs)
    a, b, c = coef[0], coef[1], coef[2]
    norm = math.sqrt(1.0 + b * b + c * c)
    # The up normal (-b, -c, 1)/norm in the body frame equals (-sin p, sin r cos p, cos r cos p) for
    # body-to-robot rotation Ry(p) Rx(r) (PyBullet's roll-pitch order, yaw 0).
    pitch = math.asin(b / norm)
    roll = math.atan2(-c, 1.0)
    height = -a / norm + consts[8]
    body = _mm(_ry(pitch), _rx(roll))
    tilt, pan, nod = joints[head[0]], joints[head[1]], joints[head[2]]
    r_tilt = _ry(-tilt)
    lift = _mv(r_tilt, 0.0, 0.0, consts[3])
    pivot = (consts[0] + lift[0], consts[1] + lift[1], consts[2] + lift[2])
    r_head = _mm(_mm(r_tilt, _rz(pan)), _ry(-nod))
    reach = _mv(r_head, consts[4], 0.0, consts[5])
    cam = (pivot[0] + reach[0], pivot[1] + reach[1], pivot[2] + reach[2])
    out = np.empty(15)
    out[0], out[1], out[2] = height, pitch, roll
    pos = _mv(body, cam[0], cam[1], cam[2])
    rot = _mm(body, r_head)
    out[3], out[4], out[5] = pos[0], pos[1], pos[2] + height
    for i in range(3):
        for j in range(3):
            out[6 + 3 * i + j] = rot[i][j]
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _direction(rotation: np.ndarray, u: float, v: float) -> tuple[float, float, float]:  # pragma: no cover
    """Direction (robot frame, not unit) of the ray through image point (u, v)."""
    a, b = -(u - CX) / FOCAL, -(v - CY) / FOCAL  # camera axes: (1, a, b) = forward, left, up
    return (
        rotation[0, 0] + rotation[0, 1] * a + rotation[0, 2] * b,
        rotation[1, 0] + rotation[1, 1] * a + rotation[1, 2] * b,
        rotation[2, 0] + rotation[2, 1] * a + rotation[2, 2] * b,
    )


@numba.njit(cache=True, nogil=True)
def _ground(
    position: np.ndarray, rotation: np.ndarray, uv: np.ndarray, z: float, max_distance: float
) -> np.ndarray:  # pragma: no cover - compiled
    """N x 2 robot-frame points where the rays through image points uv (N x 2) meet the plane z (NaN: none)."""
    out = np.empty((uv.shape[0], 2))
    drop = position[2] - z
    for i in range(uv.shape[0]):
        dx, dy, dz = _direction(rotation, uv[i, 0], uv[i, 1])
        out[i, 0] = np.nan
        out[i, 1] = np.nan
        if dz >= -1e-9:
            continue  # at or above the horizon
        t = drop / -dz
        x = position[0] + t * dx
        y = position[1] + t * dy
        if math.hypot(x, y) <= max_distance:
            out[i, 0] = x
            out[i, 1] = y
    return out


@numba.njit(cache=True, nogil=True)
def _pixels(position: np.ndarray, rotation: np.ndarray, points: np.ndarray) -> np.ndarray:  # pragma: no cover
    """N x 2 image points of robot-frame points (N x 3); NaN rows behind the camera."""
    out = np.empty((points.shape[0], 2))
    for i in range(points.shape[0]):
        dx, dy, dz = points[i, 0] - position[0], points[i, 1] - position[1], points[i, 2] - position[2]
        f = rotation[0, 0] * dx + rotation[1, 0] * dy + rotation[2, 0] * dz  # camera axes = rotation's columns
        left = rotation[0, 1] * dx + rotation[1, 1] * dy + rotation[2, 1] * dz
        up = rotation[0, 2] * dx + rotation[1, 2] * dy + rotation[2, 2] * dz
        if f <= 1e-9:
            out[i, 0] = np.nan
            out[i, 1] = np.nan
        else:
            out[i, 0] = CX - FOCAL * left / f
            out[i, 1] = CY - FOCAL * up / f
    return out


@numba.njit(cache=True, nogil=True)
def _rays(rotation: np.ndarray, uv: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Unit directions (N x 3, robot frame) of the rays through image points uv (N x 2)."""
    out = np.empty((uv.shape[0], 3))
    for i in range(uv.shape[0]):
        x, y, z = _direction(rotation, uv[i, 0], uv[i, 1])
        norm = math.sqrt(x * x + y * y + z * z)
        out[i, 0], out[i, 1], out[i, 2] = x / norm, y / norm, z / norm
    return out


@numba.njit(cache=True, nogil=True)
def _turn(uv: np.ndarray, angle: float) -> np.ndarray:  # pragma: no cover - compiled
    """Image points (N x 2) rotated by `angle` about the image centre (in image axes, u right, v down, a turn
    by a > 0 looks clockwise)."""
    c, s = math.cos(angle), math.sin(angle)
    out = np.empty_like(uv)
    for i in range(uv.shape[0]):
        pu, pv = uv[i, 0] - CX, uv[i, 1] - CY
        out[i, 0] = (c * pu - s * pv) + CX
        out[i, 1] = (s * pu + c * pv) + CY
    return out


@dataclass(frozen=True)
class CameraPose:
    """The camera in the robot frame: `position` (m) and `rotation` (columns: camera forward, left, up).

    Also the body's `height` (m), `pitch` (rad, nose down positive) and `roll` (rad) it was derived from.
    """

    position: np.ndarray  # (3,) m
    rotation: np.ndarray  # (3, 3), camera axes in the robot frame
    height: float = 0.0  # m
    pitch: float = 0.0  # rad
    roll: float = 0.0  # rad

    @staticmethod
    def from_joints(joints: np.ndarray) -> CameraPose:
        """The pose from measured joint angles (rad, protocol.robot.JOINTS order), paws on level ground."""
        j = np.asarray(joints, dtype=np.float64)
        if j.shape != (robot.NUM_JOINTS,):
            raise ValueError(f"joint angles: expected shape ({robot.NUM_JOINTS},), got {j.shape}")
        out = _chain(j, _LEGS, _HEAD, _NECK)
        return CameraPose(out[3:6].copy(), out[6:].reshape(3, 3).copy(), float(out[0]), float(out[1]), float(out[2]))

    def ray(self, u: float, v: float) -> np.ndarray:
        """Unit direction (robot frame) of the ray through image point (u, v)."""
        return _rays(self.rotation, np.array([[u, v]], dtype=np.float64))[0]

    def rays(self, uv: np.ndarray) -> np.ndarray:
        """Unit directions (N x 3, robot frame) of the rays through image points `uv` (N x 2)."""
        return _rays(self.rotation, np.asarray(uv, dtype=np.float64).reshape(-1, 2))

    def ground_point(self, u: float, v: float, z: float = 0.0, max_distance: float = math.inf) -> np.ndarray | None:
        """Where the ray through (u, v) meets the plane at height `z` (m): (x, y) robot frame, or None.

        None when the ray does not go down to the plane (at or above the horizon) or meets it
        farther than `max_distance` (m, on the ground from the robot frame's origin).
        """
        points = self.ground_points(np.array([[u, v]]), z, max_distance)
        return None if np.isnan(points[0, 0]) else points[0]

    def ground_points(self, uv: np.ndarray, z: float = 0.0, max_distance: float = math.inf) -> np.ndarray:
        """ground_point for N image points at once: N x 2 (m), NaN rows where there is none."""
        return _ground(self.position, self.rotation, np.asarray(uv, dtype=np.float64).reshape(-1, 2), z, max_distance)

    def pixel(self, point: np.ndarray) -> np.ndarray | None:
        """Image point (u, v) of a robot-frame point (m); None if it is behind the camera."""
        uv = self.pixels(np.asarray(point, dtype=np.float64).reshape(1, 3))
        return None if np.isnan(uv[0, 0]) else uv[0]

    def pixels(self, points: np.ndarray) -> np.ndarray:
        """Image points (N x 2) of robot-frame points (N x 3); NaN rows for points behind the camera."""
        return _pixels(self.position, self.rotation, np.asarray(points, dtype=np.float64).reshape(-1, 3))

    @functools.cached_property
    def image_roll(self) -> float:
        """rad, angle from the image's up (-v) to the world's up as seen in the image, positive towards +u.

        Rotating image points by -image_roll about the image centre (`level`) makes world verticals
        vertical (report Sec. 3.4.1: regions are rotated by the head pose, not the whole image).
        """
        up = self.rotation[2]  # world up in camera axes (forward, left, up): rotation.T @ (0, 0, 1)
        return math.atan2(-up[1], up[2])

    def level(self, uv: np.ndarray) -> np.ndarray:
        """Image points (N x 2) rotated about the image centre so that world up points to -v."""
        return _turn(np.asarray(uv, dtype=np.float64).reshape(-1, 2), -self.image_roll)

    def unlevel(self, uv: np.ndarray) -> np.ndarray:
        """The inverse of `level`: levelled image points back to image points."""
        return _turn(np.asarray(uv, dtype=np.float64).reshape(-1, 2), self.image_roll)

    def horizon_v(self, u: float) -> float:
        """Image row v where the horizon (rays parallel to the ground) crosses column u (inf if it does not)."""
        # Rays with zero robot-frame z: r2 . (1, -(u-CX)/f, -(v-CY)/f) = 0 with r2 the third row of rotation.
        r = self.rotation[2]
        if abs(r[2]) < 1e-12:
            return math.inf
        return CY + FOCAL * (r[0] - r[1] * (u - CX) / FOCAL) / r[2]
