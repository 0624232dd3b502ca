"""Leg kinematics of the simulated ERS-7-like robot (report Sec. 6.1, Eqs. 6.1-6.5, erratum 9).

The leg is the one sim/robot.py builds from protocol.robot (body frame: x forward, y left, z up,
origin at the leg's rotator axis):

- rotator: about -y, positive swings the paw forward;
- abductor: about +x (left legs) or -x (right legs), positive swings the paw outwards;
- knee: UPPER_LEG below the abductor axis and KNEE_OFFSET outwards of it (the offset erratum 9 says
  the report's simple model ignores); about -y (front) or +y (hind), positive bends the shin
  forward (front, elbow back) or backward (hind, knee forward); the paw centre is the lower leg's
  length below the knee.

A right leg is the mirror image (y -> -y) of a left leg, so the equations below are written for a
"leg frame" whose y axis points outwards (y_leg = y for left legs, -y for right legs).

With A = s l2 sin k (s = +1 front, -1 hind), B = l1 + l2 cos k and the offset o, the paw is
    p = R_rot(r) R_abd(b) (A, o, -B)
and so
    |p|^2 = l1^2 + l2^2 + 2 l1 l2 cos k + o^2        # Eqs. 6.1-6.3, with the knee offset
    p_y   = o cos b + B sin b                           # Eq. 6.4, with the knee offset
    r     = atan2(p_z, p_x) - atan2(w, A),  w = o sin b - B cos b   # Eq. 6.5 as an atan2 (errata 8, 9)

The reachable workspace is what the joints reach within their ranges with the knee bent the
natural way (k >= 0; the knee's small negative range is left to special actions). A target outside
it is moved to the nearest reachable point (a bounded least-squares search in joint space) and the
solution says so; nothing here returns NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from protocol import robot
from protocol.angles import wrap

#: Joint-space search for the nearest reachable point: Gauss-Newton iterations and stop size (m).
NEAREST_ITERATIONS = 40
NEAREST_TOLERANCE = 1e-7  # m, the search stops when a step brings the paw less nearer than this
REACH_TOLERANCE = 1e-6  # m, an analytic solution this close to the target counts as exact
START_GRID = (16, 12, 10)  # grid points over the rotator, abductor and knee ranges (starts of the search)
NEAREST_STARTS = 3  # the search starts from the analytic clamp and this many nearest grid points


@dataclass(frozen=True)
class LegGeometry:
    """One leg's dimensions (m), joint ranges (rad) and where its rotator axis sits on the body."""

    leg: str  # "lf", "rf", "lh", "rh"
    upper: float  # m, l1: abductor axis to knee
    lower: float  # m, l2: knee to paw centre
    offset: float  # m, o: knee outwards of the upper-leg axis
    bend: float  # +1: front leg (shin swings forward), -1: hind leg
    side: float  # +1: left leg, -1: right leg
    shoulder: tuple[float, float, float]  # m, rotator axis in the body frame
    lower_limits: tuple[float, float, float]  # rad, rotator, abductor, knee (knee >= 0, see module doc)
    upper_limits: tuple[float, float, float]  # rad


@cache
def leg_geometry(leg: str) -> LegGeometry:
    """The geometry of `leg` ("lf", "rf", "lh", "rh") from protocol.robot (the simulator's model)."""
    if leg not in robot.LEGS:
        raise ValueError(f"no leg named {leg!r}; legs: {', '.join(robot.LEGS)}")
    front, left = leg.endswith("f"), leg.startswith("l")
    specs = [robot.JOINTS[robot.leg_joint(leg, j)] for j in robot.LEG_JOINTS]
    lower = (specs[0].lower, specs[1].lower, max(0.0, specs[2].lower))
    upper = (specs[0].upper, specs[1].upper, specs[2].upper)
    shoulder = (
        robot.SHOULDER_X if front else -robot.SHOULDER_X,
        robot.SHOULDER_Y if left else -robot.SHOULDER_Y,
        0.0,  # protocol.posture.SHOULDER_Z: the rotator axes pass through the body centre's height
    )
    return LegGeometry(
        leg=leg,
        upper=robot.UPPER_LEG,
        lower=robot.lower_leg_length(leg),
        offset=robot.KNEE_OFFSET,
        bend=1.0 if front else -1.0,
        side=1.0 if left else -1.0,
        shoulder=shoulder,
        lower_limits=lower,
        upper_limits=upper,
    )


@dataclass(frozen=True)
class LegSolution:
    """Joint angles (rad) for a paw target, the paw point they reach (m, from the rotator axis, body
    frame) and whether the target was out of reach (then `reached` is the nearest reachable point)."""

    angles: tuple[float, float, float]  # rad: rotator, abductor, knee
    reached: tuple[float, float, float]  # m
    clamped: bool
    error: float  # m, distance from the target to `reached`


def forward(geometry: LegGeometry, angles: tuple[float, float, float]) -> tuple[float, float, float]:
    """Paw centre (m, from the rotator axis, body frame) for joint angles (rotator, abductor, knee) in rad."""
    r, b, k = angles
    g = geometry
    a_ = g.bend * g.lower * math.sin(k)
    b_ = g.upper + g.lower * math.cos(k)
    w = g.offset * math.sin(b) - b_ * math.cos(b)
    cr, sr = math.cos(r), math.sin(r)
    x = a_ * cr - w * sr
    y = g.offset * math.cos(b) + b_ * math.sin(b)
    z = a_ * sr + w * cr
    return (x, g.side * y, z)


def inverse(
    geometry: LegGeometry, target: tuple[float, float, float], hint: tuple[float, float, float] | None = None
) -> LegSolution:
    """Joint angles putting the paw centre at `target` (m, from the rotator axis, body frame).

    Out of reach (too near, too far, or beyond a joint's range): the nearest reachable point, searched
    from a grid over the joint ranges, or only from `hint` (e.g. the last frame's angles: fast, continuous).
    """
    g = geometry
    tx, ty, tz = (float(v) for v in target)
    if not all(math.isfinite(v) for v in (tx, ty, tz)):
        raise ValueError(f"leg {g.leg}: paw target {target!r} is not finite")
    angles = _analytic(g, tx, ty, tz)
    reached = forward(g, angles)
    error = math.dist(reached, (tx, ty, tz))
    if error <= REACH_TOLERANCE:
        return LegSolution(angles, reached, False, error)
    angles = _nearest(g, np.array((tx, ty, tz)), angles, hint)
    reached = forward(g, angles)
    return LegSolution(angles, reached, True, math.dist(reached, (tx, ty, tz)))


def _analytic(g: LegGeometry, tx: float, ty: float, tz: float) -> tuple[float, float, float]:
    """Eqs. 6.1-6.5 for this leg (knee offset, atan2), each angle clamped to its range."""
    (r_lo, b_lo, k_lo), (r_hi, b_hi, k_hi) = g.lower_limits, g.upper_limits
    y = g.side * ty  # leg frame: y outwards
    d2 = tx * tx + y * y + tz * tz  # Eq. 6.1
    l1, l2, o = g.upper, g.lower, g.offset
    cos_k = (d2 - o * o - l1 * l1 - l2 * l2) / (2 * l1 * l2)  # Eqs. 6.2-6.3 with the offset
    k = _clip(math.acos(_clip(cos_k, -1.0, 1.0)), k_lo, k_hi)
    a_ = g.bend * l2 * math.sin(k)
    b_ = l1 + l2 * math.cos(k)
    radius = math.hypot(o, b_)
    phase = math.atan2(o, b_)
    s = math.asin(_clip(y / radius, -1.0, 1.0))  # Eq. 6.4 with the offset: radius sin(b + phase) = y
    best: tuple[float, float, float] = (0.0, 0.0, k)
    best_error = math.inf
    for b in (s - phase, math.pi - s - phase):  # both abductor angles give p_y; the rotator range decides
        b = _clip(b, b_lo, b_hi)
        w = o * math.sin(b) - b_ * math.cos(b)
        r = _clip(wrap(math.atan2(tz, tx) - math.atan2(w, a_)), r_lo, r_hi)  # Eq. 6.5 as an atan2 (errata 8, 9)
        error = math.dist(forward(g, (r, b, k)), (tx, ty, tz))
        if error < best_error:
            best, best_error = (r, b, k), error
    return best


def _nearest(
    g: LegGeometry, target: np.ndarray, start: tuple[float, float, float], hint: tuple[float, float, float] | None
) -> tuple[float, float, float]:
    """Joint angles within range whose paw point is nearest `target`: projected Gauss-Newton from a few starts."""
    lo, hi = np.array(g.lower_limits), np.array(g.upper_limits)
    if hint is not None:
        starts = [np.array(start), np.array(hint)]
    else:
        grid_angles, grid_points = _start_grid(g)
        nearest = np.argsort(np.sum((grid_points - target) ** 2, axis=1))[:NEAREST_STARTS]
        starts = [np.array(start), *grid_angles[nearest]]
    best, best_error = np.array(start), math.inf
    for q in starts:
        q = np.clip(q, lo, hi)
        for _ in range(NEAREST_ITERATIONS):
            p = np.array(forward(g, tuple(q)))
            residual = target - p
            jac = _jacobian(g, q)
            descent = jac.T @ residual  # -gradient of |p - target|^2 / 2
            pinned = ((q <= lo + 1e-12) & (descent < 0)) | ((q >= hi - 1e-12) & (descent > 0))
            free = ~pinned
            if not free.any():
                break
            gauss_newton = np.zeros(3)
            gauss_newton[free] = np.linalg.lstsq(jac[:, free], residual, rcond=None)[0]  # on the free joints
            gradient = np.where(free, descent, 0.0)
            cauchy = float(gradient @ gradient) / max(float(np.sum((jac @ gradient) ** 2)), 1e-12)
            error = float(np.linalg.norm(residual))
            new = _descend(g, target, q, lo, hi, gauss_newton, error)
            if new is None:  # near a singular pose (a straight leg) Gauss-Newton may not descend: steepest descent
                new = _descend(g, target, q, lo, hi, cauchy * gradient, error)
            if new is None:
                break
            gain = error - float(np.linalg.norm(np.array(forward(g, tuple(new))) - target))
            q = new
            if gain < NEAREST_TOLERANCE:
                break
        error = float(np.linalg.norm(np.array(forward(g, tuple(q))) - target))
        if error < best_error:
            best, best_error = q, error
    return (float(best[0]), float(best[1]), float(best[2]))


def _descend(
    g: LegGeometry, target: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, step: np.ndarray, error: float
) -> np.ndarray | None:
    """q + step (halved up to 12 times, kept in range) if that brings the paw nearer than `error`, else None."""
    for _ in range(12):
        new = np.clip(q + step, lo, hi)
        if float(np.linalg.norm(np.array(forward(g, tuple(new))) - target)) < error:
            return new
        step = step / 2
    return None


@cache
def _start_grid(g: LegGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles on a coarse grid over the ranges and their paw points: starts for the nearest-point search."""
    axes = [np.linspace(lo, hi, n) for lo, hi, n in zip(g.lower_limits, g.upper_limits, START_GRID)]
    angles = np.array([(r, b, k) for r in axes[0] for b in axes[1] for k in axes[2]])
    return angles, np.array([forward(g, tuple(q)) for q in angles])


def _jacobian(g: LegGeometry, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """d paw / d angles (m/rad), 3 x 3, by central differences."""
    cols = []
    for i in range(3):
        dq = np.zeros(3)
        dq[i] = h
        cols.append((np.array(forward(g, tuple(q + dq))) - np.array(forward(g, tuple(q - dq)))) / (2 * h))
    return np.stack(cols, axis=1)


def body_from_ground(pitch: float, vector: tuple[float, float, float]) -> tuple[float, float, float]:
    """A vector given in the ground-aligned frame (x forward level, z up) expressed in the body frame of a
    body pitched by `pitch` (rad, positive nose down, as protocol.posture.stand_body_pose)."""
    c, s = math.cos(pitch), math.sin(pitch)
    x, y, z = vector
    return (c * x - s * z, y, s * x + c * z)


def ground_from_body(pitch: float, vector: tuple[float, float, float]) -> tuple[float, float, float]:
    """The inverse of body_from_ground."""
    c, s = math.cos(pitch), math.sin(pitch)
    x, y, z = vector
    return (c * x + s * z, y, -s * x + c * z)


def body_pitch(front_height: float, hind_height: float) -> float:
    """Pitch (rad, positive nose down) of a body whose front and hind rotator axes are at these heights (m)."""
    return math.asin(_clip((hind_height - front_height) / (2 * robot.SHOULDER_X), -1.0, 1.0))


def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v
