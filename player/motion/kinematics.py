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
it is moved to the nearest reachable point and the solution says so; nothing here returns NaN. That point
is found in two ways: the radial clamp onto the reach shell (|p| depends on the knee alone), exact whenever
the clamped point is reachable (a walk's paw too near or too far), else a compiled (numba) projected
Gauss-Newton search in joint space (a rotator or abductor at its limit). The whole inverse is one compiled call
(`_inverse`): the walk makes a dozen a frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numba
import numpy as np

from player.compiled_angles import wrap
from protocol import robot

#: Joint-space search for the nearest reachable point (`_search`): Gauss-Newton iterations and stop size (m).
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


@dataclass
class ReachCount:
    """Inverse-kinematics calls and how many asked for a paw point out of reach (the player reports both)."""

    calls: int = 0
    out_of_reach: int = 0

    def add(self, solution: LegSolution) -> None:
        """Count one call and its solution."""
        self.calls += 1
        self.out_of_reach += solution.clamped

    @property
    def fraction(self) -> float:
        """The share of the calls out of reach (0 before the first)."""
        return self.out_of_reach / self.calls if self.calls else 0.0


def forward(geometry: LegGeometry, angles: tuple[float, float, float]) -> tuple[float, float, float]:
    """Paw centre (m, from the rotator axis, body frame) for joint angles (rotator, abductor, knee) in rad."""
    g = geometry
    r, b, k = angles
    return _paw(g.upper, g.lower, g.offset, g.bend, g.side, float(r), float(b), float(k))  # type: ignore[no-any-return]


def inverse(
    geometry: LegGeometry, target: tuple[float, float, float], hint: tuple[float, float, float] | None = None
) -> LegSolution:
    """Joint angles putting the paw centre at `target` (m, from the rotator axis, body frame).

    Out of reach (too near, too far, or beyond a joint's range): the nearest reachable point (`_inverse`: the
    shell clamp, else a search from the analytic clamp and the grid points over the joint ranges nearest the
    target, and from `hint` too when given, e.g. the last frame's angles: continuous from frame to frame where
    that is the nearest). A hint adds a start and takes none away, so the point found with one is never farther
    than without. One compiled call: the Python around it is most of its time.
    """
    g = geometry
    tx, ty, tz = float(target[0]), float(target[1]), float(target[2])
    if not (math.isfinite(tx) and math.isfinite(ty) and math.isfinite(tz)):
        raise ValueError(f"leg {g.leg}: paw target {target!r} is not finite")
    shape, lo, hi, grid_angles, grid_points = _search_inputs(g)
    hr, hb, hk = (float(a) for a in hint) if hint is not None else (0.0, 0.0, 0.0)
    if not (math.isfinite(hr) and math.isfinite(hb) and math.isfinite(hk)):
        raise ValueError(f"leg {g.leg}: hint {hint!r} (joint angles) is not finite")
    r, b, k, x, y, z, clamped, error = _inverse(
        shape, lo, hi, tx, ty, tz, hint is not None, hr, hb, hk, grid_angles, grid_points
    )
    return LegSolution((r, b, k), (x, y, z), clamped, error)


def _analytic(g: LegGeometry, tx: float, ty: float, tz: float) -> tuple[float, float, float]:
    """Eqs. 6.1-6.5 for this leg (knee offset, atan2), each angle clamped to its range (`_analytic_angles`)."""
    shape, lo, hi = _search_inputs(g)[:3]
    return _analytic_angles(shape, lo, hi, float(tx), float(ty), float(tz))  # type: ignore[no-any-return]


@numba.njit(cache=True)
def _inverse(
    shape: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    tx: float,
    ty: float,
    tz: float,
    has_hint: bool,
    hr: float,
    hb: float,
    hk: float,
    grid_angles: np.ndarray,
    grid_points: np.ndarray,
) -> tuple[float, float, float, float, float, float, bool, float]:
    """`inverse` compiled: angles, the paw point they reach, whether the target was out of reach, the miss (m).

    Out of reach, the shell clamp first: the workspace lies within the shell between the bent and the straight
    leg's reach (|p| depends on the knee only), so if the target's radial projection onto the shell is
    reachable, it is the nearest point, found exactly by the analytic inverse. Otherwise a joint other than the
    knee is at its limit, and the projected Gauss-Newton search (`_search`) starts from the analytic clamp, the
    hint if any, and the nearest points of a grid. The grid starts stay with a hint: the nearest point may lie
    in another basin than the hint's (e.g. a hint that descends to the leg straight, the knee and the rotator at
    their limits: a local nearest point, where the Jacobian is singular), and only a start there finds it.
    """
    l1, l2, o, bend, side = shape[0], shape[1], shape[2], shape[3], shape[4]
    r, b, k = _analytic_angles(shape, lo, hi, tx, ty, tz)
    x, y, z = _paw(l1, l2, o, bend, side, r, b, k)
    error = _distance(x, y, z, tx, ty, tz)
    if error <= REACH_TOLERANCE:
        return r, b, k, x, y, z, False, error
    distance = math.sqrt(tx * tx + ty * ty + tz * tz)
    found = False
    if distance >= 1e-12:  # (at the rotator axis itself there is no radial direction)
        scale = _clip_compiled(distance, _reach(l1, l2, o, hi[2]), _reach(l1, l2, o, lo[2])) / distance
        sx, sy, sz = tx * scale, ty * scale, tz * scale
        if sx != tx or sy != ty or sz != tz:  # (a target within the shell is out of reach by a joint's limit)
            sr, sb, sk = _analytic_angles(shape, lo, hi, sx, sy, sz)
            px, py, pz = _paw(l1, l2, o, bend, side, sr, sb, sk)
            if _distance(px, py, pz, sx, sy, sz) <= REACH_TOLERANCE:
                r, b, k, found = sr, sb, sk, True
    if not found:
        starts = np.empty((2 if has_hint else 1, 3))
        starts[0, 0], starts[0, 1], starts[0, 2] = r, b, k
        if has_hint:
            starts[1, 0], starts[1, 1], starts[1, 2] = hr, hb, hk
        goal = np.empty(3)
        goal[0], goal[1], goal[2] = tx, ty, tz
        q = _search(shape, lo, hi, goal, starts, grid_angles, grid_points, NEAREST_STARTS)
        r, b, k = q[0], q[1], q[2]
    x, y, z = _paw(l1, l2, o, bend, side, r, b, k)
    return r, b, k, x, y, z, True, _distance(x, y, z, tx, ty, tz)


@numba.njit(cache=True)
def _analytic_angles(
    shape: np.ndarray, lo: np.ndarray, hi: np.ndarray, tx: float, ty: float, tz: float
) -> tuple[float, float, float]:
    """Eqs. 6.1-6.5 (knee offset, atan2), each angle clamped to its range; `shape` and ranges as `_search`'s."""
    l1, l2, o, bend, side = shape[0], shape[1], shape[2], shape[3], shape[4]
    y = side * ty  # leg frame: y outwards
    d2 = tx * tx + y * y + tz * tz  # Eq. 6.1
    cos_k = (d2 - o * o - l1 * l1 - l2 * l2) / (2 * l1 * l2)  # Eqs. 6.2-6.3 with the offset
    k = _clip_compiled(math.acos(_clip_compiled(cos_k, -1.0, 1.0)), lo[2], hi[2])
    a_ = bend * l2 * math.sin(k)
    b_ = l1 + l2 * math.cos(k)
    radius = math.hypot(o, b_)
    phase = math.atan2(o, b_)
    s = math.asin(_clip_compiled(y / radius, -1.0, 1.0))  # Eq. 6.4 with the offset: radius sin(b + phase) = y
    best_r, best_b, best_error = 0.0, 0.0, math.inf
    for b in (s - phase, math.pi - s - phase):  # both abductor angles give p_y; the rotator range decides
        b = _clip_compiled(b, lo[1], hi[1])
        w = o * math.sin(b) - b_ * math.cos(b)
        r = _clip_compiled(
            wrap(math.atan2(tz, tx) - math.atan2(w, a_)), lo[0], hi[0]
        )  # Eq. 6.5 as an atan2 (errata 8, 9)
        x, py, z = _paw(l1, l2, o, bend, side, r, b, k)
        error = _distance(x, py, z, tx, ty, tz)
        if error < best_error:
            best_r, best_b, best_error = r, b, error
    return best_r, best_b, k


@numba.njit(cache=True, inline="always")
def _distance(x: float, y: float, z: float, tx: float, ty: float, tz: float) -> float:
    """m, from (x, y, z) to (tx, ty, tz)."""
    return math.sqrt((x - tx) ** 2 + (y - ty) ** 2 + (z - tz) ** 2)


@cache
def reach_shell(g: LegGeometry) -> tuple[float, float]:
    """m: the nearest and farthest the paw centre gets from the rotator axis (knee fully bent, straight)."""
    return _reach(g.upper, g.lower, g.offset, g.upper_limits[2]), _reach(g.upper, g.lower, g.offset, g.lower_limits[2])


@numba.njit(cache=True)
def _reach(l1: float, l2: float, o: float, knee: float) -> float:
    """m, |paw| at knee angle `knee` (Eqs. 6.1-6.3 with the offset)."""
    return math.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * math.cos(knee) + o**2)


@cache
def _start_grid(g: LegGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles on a coarse grid over the ranges and their paw points: starts for the nearest-point search."""
    axes = [np.linspace(lo, hi, n) for lo, hi, n in zip(g.lower_limits, g.upper_limits, START_GRID)]
    angles = np.array([(r, b, k) for r in axes[0] for b in axes[1] for k in axes[2]])
    return angles, np.array([forward(g, tuple(q)) for q in angles])


KernelInputs = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
_KERNEL_INPUTS: dict[int, tuple[LegGeometry, KernelInputs]] = {}  # id -> (geometry, inputs): no hashing per call


def _search_inputs(g: LegGeometry) -> KernelInputs:
    """The leg as the compiled search takes it: (l1, l2, o, bend, side), joint ranges, and the start grid (made
    once per geometry: looked up by identity, a geometry's hash costs more than the kernel call's arguments)."""
    entry = _KERNEL_INPUTS.get(id(g))
    if entry is None or entry[0] is not g:
        entry = _KERNEL_INPUTS[id(g)] = (g, _make_search_inputs(g))
    return entry[1]


def _make_search_inputs(g: LegGeometry) -> KernelInputs:
    shape = np.array((g.upper, g.lower, g.offset, g.bend, g.side), dtype=np.float64)
    lo, hi = np.array(g.lower_limits, dtype=np.float64), np.array(g.upper_limits, dtype=np.float64)
    return (shape, lo, hi, *_start_grid(g))


@numba.njit(cache=True)
def _paw(
    l1: float, l2: float, o: float, bend: float, side: float, r: float, b: float, k: float
) -> tuple[float, float, float]:
    """The forward kinematics (see `forward`), compiled: one definition for Python and the search kernel."""
    a_ = bend * l2 * math.sin(k)
    b_ = l1 + l2 * math.cos(k)
    w = o * math.sin(b) - b_ * math.cos(b)
    cr, sr = math.cos(r), math.sin(r)
    return (a_ * cr - w * sr, side * (o * math.cos(b) + b_ * math.sin(b)), a_ * sr + w * cr)


@numba.njit(cache=True)
def _miss(shape: np.ndarray, q: np.ndarray, target: np.ndarray) -> float:
    """m, distance from the paw at angles `q` to `target`."""
    x, y, z = _paw(shape[0], shape[1], shape[2], shape[3], shape[4], q[0], q[1], q[2])
    return math.sqrt((target[0] - x) ** 2 + (target[1] - y) ** 2 + (target[2] - z) ** 2)


@numba.njit(cache=True)
def _jacobian(shape: np.ndarray, q: np.ndarray, jac: np.ndarray) -> None:
    """d paw / d angles (m/rad) into `jac` (3 x 3), analytic: the derivatives of `_paw`."""
    l2, o, bend, side = shape[1], shape[2], shape[3], shape[4]
    r, b, k = q[0], q[1], q[2]
    a_, b_ = bend * l2 * math.sin(k), shape[0] + l2 * math.cos(k)
    da, db = bend * l2 * math.cos(k), -l2 * math.sin(k)  # dA/dk, dB/dk
    cr, sr, cb, sb = math.cos(r), math.sin(r), math.cos(b), math.sin(b)
    w, y = o * sb - b_ * cb, o * cb + b_ * sb
    dw = -db * cb  # dw/dk
    jac[0, 0], jac[1, 0], jac[2, 0] = -(a_ * sr + w * cr), 0.0, a_ * cr - w * sr  # rotator: about -y
    jac[0, 1], jac[1, 1], jac[2, 1] = -y * sr, -side * w, y * cr  # abductor: dy/db = -w, dw/db = y
    jac[0, 2], jac[1, 2], jac[2, 2] = da * cr - dw * sr, side * db * sb, da * sr + dw * cr  # knee


@numba.njit(cache=True)
def _gauss_newton(
    jac: np.ndarray, residual: np.ndarray, free: np.ndarray, out: np.ndarray, m: np.ndarray, rhs: np.ndarray
) -> None:
    """The Gauss-Newton step on the free joints into `out`: (Jf^T Jf + mu) d = Jf^T r by Cramer's rule, the
    pinned joints not moving; the small damping mu keeps it finite at a singular pose (a straight leg).
    `m` (3 x 3) and `rhs` (3) are work space."""
    for i in range(3):
        rhs[i] = jac[0, i] * residual[0] + jac[1, i] * residual[1] + jac[2, i] * residual[2]
        for j in range(3):
            m[i, j] = jac[0, i] * jac[0, j] + jac[1, i] * jac[1, j] + jac[2, i] * jac[2, j]
    mu = 1e-12 * (m[0, 0] + m[1, 1] + m[2, 2]) + 1e-18
    for i in range(3):
        m[i, i] += mu
        if not free[i]:
            for j in range(3):
                m[i, j] = 0.0
                m[j, i] = 0.0
            m[i, i] = 1.0
            rhs[i] = 0.0
    det = _det3(m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2])
    # Cramer's rule: column c of m replaced by rhs
    out[0] = _det3(rhs[0], m[0, 1], m[0, 2], rhs[1], m[1, 1], m[1, 2], rhs[2], m[2, 1], m[2, 2]) / det
    out[1] = _det3(m[0, 0], rhs[0], m[0, 2], m[1, 0], rhs[1], m[1, 2], m[2, 0], rhs[2], m[2, 2]) / det
    out[2] = _det3(m[0, 0], m[0, 1], rhs[0], m[1, 0], m[1, 1], rhs[1], m[2, 0], m[2, 1], rhs[2]) / det


@numba.njit(cache=True, inline="always")
def _det3(a: float, b: float, c: float, d: float, e: float, f: float, g: float, h: float, i: float) -> float:
    """The determinant of the 3 x 3 matrix with rows (a, b, c), (d, e, f), (g, h, i)."""
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


@numba.njit(cache=True)
def _try_step(
    shape: np.ndarray,
    target: np.ndarray,
    q: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    step: np.ndarray,
    error: float,
    new: np.ndarray,
) -> float:
    """Into `new`: q + step, halved up to 12 times and kept in range, until the paw is nearer than `error`;
    its miss (m), or `error` if no such step was found."""
    scale = 1.0
    for _ in range(12):
        for j in range(3):
            new[j] = min(max(q[j] + scale * step[j], lo[j]), hi[j])
        miss = _miss(shape, new, target)
        if miss < error:
            return miss
        scale /= 2
    return error


@numba.njit(cache=True)
def _search(
    shape: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    target: np.ndarray,
    starts: np.ndarray,
    grid_angles: np.ndarray,
    grid_points: np.ndarray,
    grid_starts: int,
) -> np.ndarray:
    """Projected Gauss-Newton (steepest descent where it does not descend) from each of `starts` and the
    `grid_starts` grid points nearest `target`; the angles of the nearest paw point found."""
    chosen = np.full(grid_starts, -1)
    chosen_d = np.full(grid_starts, np.inf)
    for i in range(grid_points.shape[0] if grid_starts > 0 else 0):  # the nearest grid points, by insertion
        d = (grid_points[i, 0] - target[0]) ** 2 + (grid_points[i, 1] - target[1]) ** 2
        d += (grid_points[i, 2] - target[2]) ** 2
        j = grid_starts - 1
        if d >= chosen_d[j]:
            continue
        while j > 0 and chosen_d[j - 1] > d:
            chosen_d[j], chosen[j] = chosen_d[j - 1], chosen[j - 1]
            j -= 1
        chosen_d[j], chosen[j] = d, i
    q, new, step, residual, descent = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    free = np.empty(3, dtype=np.bool_)
    jac, m, rhs = np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    best, best_error = starts[0].copy(), np.inf
    for s in range(starts.shape[0] + grid_starts):
        origin = starts[s] if s < starts.shape[0] else grid_angles[chosen[s - starts.shape[0]]]
        for j in range(3):
            q[j] = min(max(origin[j], lo[j]), hi[j])
        error = _miss(shape, q, target)
        for _ in range(NEAREST_ITERATIONS):
            x, y, z = _paw(shape[0], shape[1], shape[2], shape[3], shape[4], q[0], q[1], q[2])
            residual[0], residual[1], residual[2] = target[0] - x, target[1] - y, target[2] - z
            _jacobian(shape, q, jac)
            for j in range(3):  # -gradient of |p - target|^2 / 2, and the joints not pinned at a limit by it
                descent[j] = jac[0, j] * residual[0] + jac[1, j] * residual[1] + jac[2, j] * residual[2]
                free[j] = not ((q[j] <= lo[j] + 1e-12 and descent[j] < 0) or (q[j] >= hi[j] - 1e-12 and descent[j] > 0))
            if not (free[0] or free[1] or free[2]):
                break
            _gauss_newton(jac, residual, free, step, m, rhs)
            miss = _try_step(shape, target, q, lo, hi, step, error, new)
            if miss >= error:  # near a singular pose Gauss-Newton may not descend: steepest descent
                moved = 0.0  # |J g|^2, for the Cauchy step length |g|^2 / |J g|^2 along the gradient g
                for i in range(3):
                    step[i] = descent[i] if free[i] else 0.0
                for i in range(3):
                    moved += (jac[i, 0] * step[0] + jac[i, 1] * step[1] + jac[i, 2] * step[2]) ** 2
                cauchy = (step[0] ** 2 + step[1] ** 2 + step[2] ** 2) / max(moved, 1e-12)
                for i in range(3):
                    step[i] *= cauchy
                miss = _try_step(shape, target, q, lo, hi, step, error, new)
            if miss >= error:
                break
            gain = error - miss
            q[:] = new
            error = miss
            if gain < NEAREST_TOLERANCE:
                break
        if error < best_error:
            best[:] = q
            best_error = error
    return best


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


_clip_compiled = numba.njit(cache=True, inline="always")(_clip)  # for the kernels


def posture_from_legs(angles: np.ndarray) -> tuple[float, float]:
    """(pitch rad, positive nose down; height m of the body centre) of a body standing on its four paws at these
    joint angles (protocol.robot.JOINTS order), the paws on level ground: a special action's pose, whose body the
    walk's own pitch and height do not describe."""
    front: list[tuple[float, float]] = []
    hind: list[tuple[float, float]] = []
    for leg in robot.LEGS:
        g = leg_geometry(leg)
        r, b, k = (float(angles[robot.leg_joint(leg, j)]) for j in robot.LEG_JOINTS)
        px, _, pz = forward(g, (r, b, k))
        (front if leg.endswith("f") else hind).append((g.shoulder[0] + px, g.shoulder[2] + pz))
    (xf, zf), (xh, zh) = ((sum(x for x, _ in paws) / 2, sum(z for _, z in paws) / 2) for paws in (front, hind))
    pitch = math.atan2(zf - zh, xf - xh)  # both pairs of paws at one ground height
    s, c = math.sin(pitch), math.cos(pitch)
    return pitch, robot.PAW_RADIUS - (-s * xf + c * zf)  # ground_from_body's z of the front paws: PAW_RADIUS up
