"""The odometry calibration's fit: walk.toml's odometry_* factors, by least squares, from a random walk.

A random walk holds random requests (uniform within the walk's max_forward, max_left and max_turn) for
SEGMENT s each and records, every STEP s, the executed walk's odometry terms (MotionManager.totals before
calibration; player/motion/odometry.py) and the true motion in the robot frame. The fit weighs the terms
into the true motion:
forward = k_f * executed forward + k_fv * forward x speed + k_b * executed backward + k_bv * backward x |speed|
  + creep * time stepping,
left = k_l * executed left,
turn = k_t * executed turn + k_tf * turn x |forward speed| + k_tl * turn x |left speed| + k_lt * executed left.

tests/bench/calibrate_odometry.py writes the factors into a walk file; the walk training's odometry check
(station/training/odometry_trial.py) fits them to each candidate, so that a walk is judged by the odometry
error left after its own calibration, not by factors fitted to another walk.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from player.motion.odometry import OdometryTerms, calibrated
from player.motion.walk_params import NUMERIC, WalkParams
from station.motion_run import MotionRun, displacement

SEGMENT = 2.0  # s, one random request
STEP = 0.1  # s, the truth is summed in the robot frame over steps this short
#: What each true component is fitted to: the odometry terms (OdometryTerms fields) and the walk.toml factor
#: each one's weight is stored in, in the same order (player/motion/odometry.py's calibrated() uses them so).
FORWARD_TERMS, FORWARD_FACTORS = (
    ("forward", "forward_speed", "backward", "backward_speed", "stepping"),
    ("odometry_forward", "odometry_forward_speed", "odometry_backward", "odometry_backward_speed", "odometry_creep"),
)
LEFT_TERMS, LEFT_FACTORS = ("left",), ("odometry_left",)
TURN_TERMS, TURN_FACTORS = (
    ("turn", "turn_forward", "turn_left", "left"),
    ("odometry_turn", "odometry_turn_forward", "odometry_turn_left", "odometry_left_turn"),
)
FIELD_HALF = (2.3, 1.6)  # m, |x| and |y| beyond which the robot is put back on the middle of the carpet


@dataclass(frozen=True)
class RandomWalk:
    """A random walk's record: per segment, its steps' odometry terms and true (forward, left, turn) motions."""

    segments: tuple[tuple[tuple[OdometryTerms, tuple[float, float, float]], ...], ...]
    falls: int  # segments that ended with the robot down (each cut short, the robot put back)

    @property
    def rows(self) -> list[OdometryTerms]:
        return [terms for segment in self.segments for terms, _ in segment]

    @property
    def truths(self) -> np.ndarray:
        """(steps, 3): the true forward (m), left (m) and turn (rad) of every step."""
        return np.array([truth for segment in self.segments for _, truth in segment]).reshape(-1, 3)


def random_walk(params: WalkParams, seconds: float, seed: int) -> RandomWalk:
    """`seconds` of random requests at `seed` on a fresh simulator, recorded every STEP s."""
    rng = np.random.default_rng(seed)
    segments = []
    falls = 0
    with MotionRun(params, seed=seed) as trial:
        t = 0.0
        while t < seconds:
            request = [float(rng.uniform(-1, 1) * m) for m in (params.max_forward, params.max_left, params.max_turn)]
            steps = []
            for _ in range(round(SEGMENT / STEP)):
                g, before = trial.truth().robot, trial.motion.totals
                upright = trial.walk(STEP, *request)
                g1, after = trial.truth().robot, trial.motion.totals
                if not upright:
                    falls += 1
                    trial.place(0.0, 0.0, 0.0)
                    break
                d = displacement(g.x, g.y, g.theta, g1.x, g1.y, g1.theta)
                steps.append((after - before, (d.forward, d.left, d.turn)))
            segments.append(tuple(steps))
            g1 = trial.truth().robot
            if abs(g1.x) > FIELD_HALF[0] or abs(g1.y) > FIELD_HALF[1]:
                trial.place(0.0, 0.0, float(rng.uniform(-math.pi, math.pi)))
            t += SEGMENT
    return RandomWalk(tuple(segments), falls)


def fit_factors(rows: Sequence[OdometryTerms], truths: np.ndarray) -> dict[str, float]:
    """The odometry_* factors that best give `truths` (steps x 3) from `rows`, clipped to walk.toml's ranges."""
    x = {name: np.array([getattr(r, name) for r in rows]) for name in OdometryTerms.__slots__}
    factors = dict(zip(FORWARD_FACTORS, _fit([x[n] for n in FORWARD_TERMS], truths[:, 0])))
    factors |= dict(zip(LEFT_FACTORS, _fit([x[n] for n in LEFT_TERMS], truths[:, 1])))
    factors |= dict(zip(TURN_FACTORS, _fit([x[n] for n in TURN_TERMS], truths[:, 2])))
    for key, spec in NUMERIC.items():
        if key in factors:
            factors[key] = round(float(np.clip(factors[key], spec.lower, spec.upper)), 3)
    return factors


def segment_error(walk: RandomWalk, params: WalkParams) -> tuple[float, float]:
    """The odometry error of `params`' factors as tests/bench/locomotion.py counts it: (m/m, metres walked).

    Per segment (one request), |modelled - true| (forward, left) displacement in the segment's start frame,
    the steps composed; summed over the segments and divided by the metres truly walked.
    """
    error = walked = 0.0
    for segment in walk.segments:
        if len(segment) < round(SEGMENT / STEP):
            continue  # cut short by a fall: the bench counts no error for it either
        model = _compose(calibrated(terms, params) for terms, _ in segment)
        truth = _compose(t for _, t in segment)
        error += math.hypot(model[0] - truth[0], model[1] - truth[1])
        walked += math.hypot(truth[0], truth[1])
    return (error / walked if walked > 0 else math.nan), walked


def _compose(steps: Iterable[tuple[float, float, float]]) -> tuple[float, float]:
    """Where steps of (forward, left, turn) in each step's own start frame end, in the first one's frame."""
    x = y = th = 0.0
    for f, lt, t in steps:
        c, s = math.cos(th), math.sin(th)
        x, y, th = x + c * f - s * lt, y + s * f + c * lt, th + t
    return x, y


def _fit(columns: list[np.ndarray], truth: np.ndarray) -> list[float]:
    """Least-squares weights of `columns` (one per term) that best give `truth`."""
    return [float(w) for w in np.linalg.lstsq(np.stack(columns, 1), truth, rcond=None)[0]]
