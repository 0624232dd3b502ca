"""The nearest-reachable-point search the leg's inverse kinematics used before its compiled kernel: projected
Gauss-Newton in Python with numpy `lstsq`, from the analytic clamp, the hint or a few grid starts.

With it, the analytic inverse as it was in Python before it was compiled (`analytic_python`).
Kept as the baseline the kernel is tested and benchmarked against (tests/test_kinematics.py,
tests/bench/player_frame.py): the same answers within a tolerance, at a fraction of the time.
"""

from __future__ import annotations

import math

import numpy as np

from player.motion.kinematics import (
    NEAREST_ITERATIONS,
    NEAREST_STARTS,
    NEAREST_TOLERANCE,
    LegGeometry,
    _clip,
    _start_grid,
    forward,
)
from protocol.angles import wrap


def nearest_reachable_descent(
    g: LegGeometry, target: tuple[float, float, float], hint: tuple[float, float, float] | None = None
) -> tuple[float, float, float]:
    """Joint angles within range whose paw point is nearest `target`: projected Gauss-Newton from a few starts."""
    goal = np.array(target, dtype=float)
    start = analytic_python(g, *(float(v) for v in target))
    lo, hi = np.array(g.lower_limits), np.array(g.upper_limits)
    if hint is not None:
        starts = [np.array(start), np.array(hint)]
    else:
        grid_angles, grid_points = _start_grid(g)
        nearest = np.argsort(np.sum((grid_points - goal) ** 2, axis=1))[:NEAREST_STARTS]
        starts = [np.array(start), *grid_angles[nearest]]
    best, best_error = np.array(start), math.inf
    for q in starts:
        q = np.clip(q, lo, hi)
        for _ in range(NEAREST_ITERATIONS):
            p = np.array(forward(g, tuple(q)))
            residual = goal - p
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
            new = _descend(g, goal, q, lo, hi, gauss_newton, error)
            if new is None:  # near a singular pose (a straight leg) Gauss-Newton may not descend: steepest descent
                new = _descend(g, goal, q, lo, hi, cauchy * gradient, error)
            if new is None:
                break
            gain = error - float(np.linalg.norm(np.array(forward(g, tuple(new))) - goal))
            q = new
            if gain < NEAREST_TOLERANCE:
                break
        error = float(np.linalg.norm(np.array(forward(g, tuple(q))) - goal))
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


def _jacobian(g: LegGeometry, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """d paw / d angles (m/rad), 3 x 3, by central differences."""
    cols = []
    for i in range(3):
        dq = np.zeros(3)
        dq[i] = h
        cols.append((np.array(forward(g, tuple(q + dq))) - np.array(forward(g, tuple(q - dq)))) / (2 * h))
    return np.stack(cols, axis=1)


def analytic_python(g: LegGeometry, tx: float, ty: float, tz: float) -> tuple[float, float, float]:
    """Eqs. 6.1-6.5 for this leg (knee offset, atan2), each angle clamped to its range: the Python original of
    kinematics._analytic_angles."""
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
