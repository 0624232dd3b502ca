"""S-Loc, Simple Localization (report Sec. 4.2): one pose sample per seen landmark plus the previous estimate.

Per camera frame, after the odometry update of the estimate (Eqs. 4.39-4.41, erratum 5):

- sample 0 is the previous estimate, weighted by its confidence times f_wpu2 (Eqs. 4.15-4.20);
- landmark i seen at distance d and bearing b gives the point at distance d from it nearest the
  previous estimate, heading so that the landmark lies at bearing b (Eqs. 4.21-4.26, erratum 8:
  atan2), weighted f_wpu1(percept) x f_wpu2(sample) (Eq. 4.27);
- f_wpu2 is the product over all landmarks seen of f_wpu3 of the x and y error between where the
  landmark is and where the sample would put it (Eqs. 4.28-4.30). Our f_wpu3 is a Gaussian of
  that error (its scale growing with the distance) over a floor, so a false percept lowers
  but never zeroes the weight of a good sample;
- the new position and confidence are the history coefficient f_HP(number seen) times the old
  plus the rest times the samples' weighted mean (Eqs. 4.31-4.34, 4.38; erratum 1);
- the new heading is the weighted circular mean over the landmarks of the heading each implies
  from the new position, heading_i = pi + beta_i - b_i (Eqs. 4.35-4.37, erratum 7);
- without percepts the estimate keeps its pose and its confidence decays.

Seen lines (where vision provides them) join as landmarks do: each adds a factor to f_wpu2 (its
ends' distance to the best-fitting field line, player.localization.lines) and, with
`line_samples`, a sample: the previous estimate turned and shifted to put the line on that field
line; its heading joins the circular mean. A line whose fit would turn the heading more than `line_turn_gate`
gives neither (its best-fitting field line is most likely another one: a short piece near a corner, a robot's
white leg; in a match such fits turned a confident estimate 90 degrees). This is our extension; the report's
S-Loc has no lines.
With `pair_samples` (our option, off by default), every pair of landmarks seen adds a triangulated
sample: where their distance circles cross, of the two crossings the one that better explains the
bearings. The new position is kept on the carpet (our guard: a lone far landmark can pull it off).
Input from My Environment (the estimates of its windows) or straight from vision, by option.
Seeded at a kick-off place (`seed`: the officials put the robot there before a match and at half time),
S-Loc takes it and keeps its own estimate as the alternative until landmarks in view choose (our extension).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import IntEnum
from pathlib import Path

import numba
import numpy as np

from player.compiled_angles import wrap
from player.config_file import CONFIG_DIR, ConfigError, check, choice, flag, load, number, numbers
from player.localization.landmarks import DEFAULT_MAP, LandmarkMap, pose_on
from player.localization.lines import line_correction, match_line
from player.localization.localizer import OnLandmarkMap, Placement, frame_time
from player.localization.odometry import OdometryTracker, move_pose
from protocol import field
from protocol.messages import Environment, LinePercepts, Particles, Percepts, Pose2D, PoseEstimate

CONFIG_PATH = CONFIG_DIR / "sloc.toml"
HALF_LENGTH, HALF_WIDTH = field.CARPET_LENGTH / 2, field.CARPET_WIDTH / 2  # m, where the robot can be


class Prm(IntEnum):
    """The entries of the kernels' parameter vector `prm` (SLocParams.vector; numba kernels take one float array)."""

    ERROR_SIGMA = 0  # m: f_wpu3's error scale for a landmark at 0 m (Eq. 4.30; ours a Gaussian)
    ERROR_SIGMA_PER_METRE = 1  # m/m: its growth with the landmark's distance
    LINE_SIGMA = 2  # m: f_wpu3's scale for a seen line's ends off the field line (our extension)
    ERROR_FLOOR = 3  # 1: the least f_wpu3 returns (a false percept cannot zero a good sample)
    WEIGHT_DISTANCE = 4  # m: f_wpu1 (Eq. 4.27): a percept this far weighs half its confidence
    WEIGHT_SLOPE = 5  # m: f_wpu1: the width of that sigmoid
    LINE_SAMPLES = 6  # 1 or 0: a pose sample per seen line (our extension)
    HALF_LENGTH = 7  # m: the new position's |x| at most (our guard: on the carpet)
    HALF_WIDTH = 8  # m: the new position's |y| at most
    HEADING_HISTORY = 9  # 1 or 0: the heading, too, keeps f_HP of the previous one (not in the report)
    PAIR_SAMPLES = 10  # 1 or 0: a triangulated sample per pair of landmarks seen (not in the report)
    LINE_TURN_GATE = 11  # rad: a seen line whose fit would turn the heading more than this is left out (ours)


@dataclass(frozen=True)
class SLocParams:
    """S-Loc's parameters (player/config/sloc.toml)."""

    input: str = choice("me", ("me", "raw"))  # landmarks from My Environment, or vision's percepts as they are
    history: tuple[float, ...] = numbers((1.0, 0.9, 0.85, 0.8), 0.0, 1.0, "1")  # f_HP(n) for n = 0, 1, ... seen
    error_sigma: float = number(0.2, 0.001, 10.0, "m")  # f_wpu3: error scale for a landmark at 0 m
    error_sigma_per_metre: float = number(0.1, 0.0, 10.0, "m/m")  # f_wpu3: its growth with the distance
    line_sigma: float = number(0.05, 0.001, 10.0, "m")  # a seen line's ends off the field line
    error_floor: float = number(0.02, 0.0, 1.0, "1")  # f_wpu3 never falls below this
    weight_distance: float = number(1.4, 0.01, 100.0, "m")  # f_wpu1: a percept this far weighs half its confidence
    weight_slope: float = number(0.8, 0.01, 100.0, "m")  # f_wpu1: width of that sigmoid
    confidence_half_life: float = number(2.0, 0.01, 1e6, "s")  # without percepts the confidence halves this often
    line_samples: bool = flag(True)  # a pose sample per seen line (else lines only weigh samples)
    heading_history: bool = flag(False)  # blend the heading with the previous one by f_HP too (not in the report)
    pair_samples: bool = flag(False)  # a sample per pair of landmarks seen, where their circles cross (not the report)
    line_turn_gate: float = number(0.3, 0.0, 1.6, "rad")  # a line turning the heading more: left out (1.6: none)
    initial_x: float = number(0.0, -HALF_LENGTH, HALF_LENGTH, "m")  # the estimate before anything is seen
    initial_y: float = number(0.0, -HALF_WIDTH, HALF_WIDTH, "m")
    initial_theta: float = number(0.0, -math.pi, math.pi, "rad")

    def __post_init__(self) -> None:
        check(self)
        if self.history[0] != 1.0:
            raise ConfigError(type(self).__name__, "history[0]", "must be 1 (nothing seen: keep the estimate)")

    @classmethod
    def load(cls, path: str | Path = CONFIG_PATH) -> SLocParams:
        """The [sloc] table of a TOML file; ConfigError names the file and key of any problem."""
        return load(cls, path, "sloc")

    def vector(self) -> np.ndarray:
        """The kernel's numeric parameters, indexed by Prm."""
        values = {
            Prm.ERROR_SIGMA: self.error_sigma,
            Prm.ERROR_SIGMA_PER_METRE: self.error_sigma_per_metre,
            Prm.LINE_SIGMA: self.line_sigma,
            Prm.ERROR_FLOOR: self.error_floor,
            Prm.WEIGHT_DISTANCE: self.weight_distance,
            Prm.WEIGHT_SLOPE: self.weight_slope,
            Prm.LINE_SAMPLES: float(self.line_samples),
            Prm.HALF_LENGTH: HALF_LENGTH,
            Prm.HALF_WIDTH: HALF_WIDTH,
            Prm.HEADING_HISTORY: float(self.heading_history),
            Prm.PAIR_SAMPLES: float(self.pair_samples),
            Prm.LINE_TURN_GATE: self.line_turn_gate,
        }
        return np.array([values[name] for name in Prm])


@numba.njit(cache=True, inline="always")
def f_wpu1(confidence: float, distance: float, prm: np.ndarray) -> float:
    """The weight a percept lends its sample: its confidence, less for far percepts (a sigmoid of distance)."""
    return confidence / (1.0 + math.exp((distance - prm[Prm.WEIGHT_DISTANCE]) / prm[Prm.WEIGHT_SLOPE]))


@numba.njit(cache=True)
def f_wpu2(
    x: float, y: float, theta: float, lm: np.ndarray, ln: np.ndarray, segs: np.ndarray, prm: np.ndarray
) -> float:
    """How well pose (x, y, theta) explains every landmark (and line) seen: a product of f_wpu3 (Eqs. 4.28-4.30)."""
    s0, sk = prm[Prm.ERROR_SIGMA], prm[Prm.ERROR_SIGMA_PER_METRE]
    sl, floor = prm[Prm.LINE_SIGMA], prm[Prm.ERROR_FLOOR]
    w = 1.0
    for j in range(lm.shape[0]):
        d, a = lm[j, 2], theta + lm[j, 3]
        par_x = lm[j, 0] - (x + d * math.cos(a))  # Eq. 4.28 (squared below, so no abs needed)
        par_y = lm[j, 1] - (y + d * math.sin(a))  # Eq. 4.29
        sigma = s0 + sk * d
        w *= floor + (1.0 - floor) * math.exp(-0.5 * (par_x * par_x + par_y * par_y) / (sigma * sigma))  # f_wpu3
    for k in range(ln.shape[0]):
        e2 = match_line(x, y, theta, ln[k], segs)[1]
        w *= floor + (1.0 - floor) * math.exp(-0.5 * e2 / (sl * sl))
    return w


@numba.njit(cache=True)
def within_gate(x: float, y: float, theta: float, ln: np.ndarray, segs: np.ndarray, gate: float) -> np.ndarray:
    """Which seen lines (rows of `ln`) fit their best-fitting field line from pose (x, y, theta) with a heading
    turn of at most `gate` rad (line_turn_gate); the others are most likely matched to the wrong field line."""
    keep = np.empty(ln.shape[0], dtype=np.bool_)
    for k in range(ln.shape[0]):
        keep[k] = abs(wrap(line_correction(x, y, theta, ln[k], segs)[2] - theta)) <= gate
    return keep


@numba.njit(cache=True)
def _line_distance(line: np.ndarray) -> float:
    """m from the robot to a seen line's midpoint (f_wpu1's distance for a line)."""
    return math.hypot(0.5 * (line[0] + line[2]), 0.5 * (line[1] + line[3]))


@numba.njit(cache=True)
def _pair_sample(
    lm: np.ndarray, i: int, j: int, ln: np.ndarray, segs: np.ndarray, prm: np.ndarray
) -> tuple[float, float, float, float]:
    """(x, y, heading, f_wpu2) where landmarks i and j are at their seen distances: of the two intersections
    of their circles, the one that better explains the bearings (the circles' nearest points if apart)."""
    xi, yi, di, bi = lm[i, 0], lm[i, 1], lm[i, 2], lm[i, 3]
    xj, yj, dj, bj = lm[j, 0], lm[j, 1], lm[j, 2], lm[j, 3]
    ux, uy = xj - xi, yj - yi
    gap = math.hypot(ux, uy)
    if gap < 1e-6:
        return 0.0, 0.0, 0.0, 0.0  # the same place twice: no fix
    ux, uy = ux / gap, uy / gap
    along = min(max((gap * gap + di * di - dj * dj) / (2.0 * gap), -di), di)  # from i towards j
    off = math.sqrt(max(di * di - along * along, 0.0))
    best_x = best_y = best_th = best_w = 0.0
    for side in (-1.0, 1.0):
        x, y = xi + along * ux - side * off * uy, yi + along * uy + side * off * ux
        si = math.pi + math.atan2(y - yi, x - xi) - bi  # the heading each landmark implies (as Eq. 4.25)
        sj = math.pi + math.atan2(y - yj, x - xj) - bj
        th = math.atan2(math.sin(si) + math.sin(sj), math.cos(si) + math.cos(sj))
        w = f_wpu2(x, y, th, lm, ln, segs, prm)
        if w > best_w:
            best_x, best_y, best_th, best_w = x, y, th, w
    return best_x, best_y, best_th, best_w


@numba.njit(cache=True)
def perception_update(
    pe_x: float,
    pe_y: float,
    pe_th: float,
    pe_c: float,
    lm: np.ndarray,
    ln: np.ndarray,
    segs: np.ndarray,
    prm: np.ndarray,
    history: np.ndarray,
) -> tuple[float, float, float, float]:
    """One S-Loc perception update (Eqs. 4.15-4.38, errata 1, 7, 8): the new (x, y, theta, confidence)."""
    n, m = lm.shape[0], ln.shape[0]
    line_samples = prm[Prm.LINE_SAMPLES] > 0.5
    # Sample 0: the previous estimate (Eqs. 4.15-4.20).
    w = pe_c * f_wpu2(pe_x, pe_y, pe_th, lm, ln, segs, prm)  # Eq. 4.19
    tw, sx, sy, sc = w, pe_x * w, pe_y * w, pe_c * w
    # One sample per landmark seen (Eqs. 4.21-4.27).
    for i in range(n):
        lx, ly, d, b, c = lm[i, 0], lm[i, 1], lm[i, 2], lm[i, 3], lm[i, 4]
        alpha = math.atan2(pe_y - ly, pe_x - lx)  # Eq. 4.21 (erratum 8)
        qx = lx + d * math.cos(alpha)  # Eq. 4.22
        qy = ly + d * math.sin(alpha)  # Eq. 4.23
        beta = math.atan2(qy - ly, qx - lx)  # Eq. 4.24 (erratum 8)
        qth = math.pi + beta - b  # Eq. 4.25
        w = f_wpu1(c, d, prm) * f_wpu2(qx, qy, qth, lm, ln, segs, prm)  # Eq. 4.27; PSA_c = PA_c (Eq. 4.26)
        tw += w
        sx += qx * w
        sy += qy * w
        sc += c * w
    if prm[Prm.PAIR_SAMPLES] > 0.5:  # our option: a triangulated sample per pair of landmarks
        for i in range(n):
            for j in range(i + 1, n):
                qx, qy, _, fit = _pair_sample(lm, i, j, ln, segs, prm)
                c = math.sqrt(lm[i, 4] * lm[j, 4])
                w = math.sqrt(f_wpu1(lm[i, 4], lm[i, 2], prm) * f_wpu1(lm[j, 4], lm[j, 2], prm)) * fit
                tw += w
                sx += qx * w
                sy += qy * w
                sc += c * w
    if line_samples:
        for k in range(m):
            qx, qy, qth, _ = line_correction(pe_x, pe_y, pe_th, ln[k], segs)
            c = ln[k, 4]
            w = f_wpu1(c, _line_distance(ln[k]), prm) * f_wpu2(qx, qy, qth, lm, ln, segs, prm)
            tw += w
            sx += qx * w
            sy += qy * w
            sc += c * w
    if not tw > 1e-300:  # nothing explains what was seen at all: keep the estimate
        return pe_x, pe_y, pe_th, pe_c
    hp = history[min(n + m, history.shape[0] - 1)]  # Eq. 4.31
    x = hp * pe_x + (1.0 - hp) * sx / tw  # Eq. 4.33 (erratum 1: PE_x, not PE_y)
    y = hp * pe_y + (1.0 - hp) * sy / tw  # Eq. 4.34
    x = min(prm[Prm.HALF_LENGTH], max(-prm[Prm.HALF_LENGTH], x))  # our guard: on the carpet
    y = min(prm[Prm.HALF_WIDTH], max(-prm[Prm.HALF_WIDTH], y))
    conf = hp * pe_c + (1.0 - hp) * sc / tw  # Eq. 4.38
    # Heading from the new position and the percepts (Eqs. 4.35-4.37, erratum 7).
    ss, cs = 0.0, 0.0
    for i in range(n):
        beta = math.atan2(y - lm[i, 1], x - lm[i, 0])  # Eq. 4.35 (erratum 8)
        heading = math.pi + beta - lm[i, 3]  # erratum 7: as Eq. 4.25
        wa = f_wpu1(lm[i, 4], lm[i, 2], prm) * f_wpu2(x, y, heading, lm, ln, segs, prm)  # Eq. 4.36
        ss += math.sin(heading) * wa
        cs += math.cos(heading) * wa
    gate = prm[Prm.LINE_TURN_GATE]
    for k in range(m):
        heading = line_correction(x, y, pe_th, ln[k], segs)[2]
        if abs(wrap(heading - pe_th)) > gate:  # from the new position, too, only a small turn fits (`within_gate`)
            continue
        wa = f_wpu1(ln[k, 4], _line_distance(ln[k]), prm) * f_wpu2(x, y, heading, lm, ln, segs, prm)
        ss += math.sin(heading) * wa
        cs += math.cos(heading) * wa
    if ss == 0.0 and cs == 0.0:
        return x, y, pe_th, conf
    th = math.atan2(ss, cs)  # Eq. 4.37 (erratum 8)
    if prm[Prm.HEADING_HISTORY] > 0.5:  # our option: the heading, too, keeps hp of the previous one (on the circle)
        th = pe_th + (1.0 - hp) * wrap(th - pe_th)
    return x, y, th, conf


class SLoc(OnLandmarkMap):
    """The S-Loc localizer (see the module docstring); `name` is "sloc" (ME input) or "sloc_raw"."""

    def __init__(self, params: SLocParams | None = None, landmarks: LandmarkMap = DEFAULT_MAP) -> None:
        self._set_map(landmarks)
        self.params = params if params is not None else SLocParams.load()
        self.reset()

    def _map_changed(self) -> None:
        self.theta = wrap(self.theta)

    @property
    def params(self) -> SLocParams:
        return self._params

    @params.setter
    def params(self, params: SLocParams) -> None:
        self._params = params
        self._prm = params.vector()
        self._history = np.array(params.history)
        self.name = "sloc" if params.input == "me" else "sloc_raw"

    def reset(self, pose: PoseEstimate | None = None) -> None:
        """Initialization: the estimate is `pose` (in our frame), or the configured initial pose with confidence 0."""
        p = self._params
        if pose is None:
            self.x, self.y, self.theta, self.confidence = p.initial_x, p.initial_y, p.initial_theta, 0.0
        else:
            pose = pose_on(pose, self.landmarks)
            self.x, self.y, self.theta, self.confidence = pose.x, pose.y, pose.theta, pose.confidence
        self.time: float | None = None
        self._odometry = OdometryTracker()
        #: The estimate a seed displaced (`seed`), until a frame with landmarks in view chooses between the two.
        self._alternative: PoseEstimate | None = None

    def seed(self, place: Placement) -> None:
        """S-Loc holds one estimate, so it takes `place` (its confidence `place.share`) and keeps the one it had as
        the alternative, until the first frame with landmarks in view: then the one that better explains them (by
        f_wpu2; vision's percepts of that frame, whatever the input) goes on. Not on lines alone: the field's lines
        look the same from both ends, and the carried robot's place and the one it had are often mirror images (a
        goalie's, from goal to goal)."""
        self._alternative = PoseEstimate(
            self.time or 0.0, self.x, self.y, self.theta, self.confidence, self.name, self.landmarks.defending
        )
        self.x, self.y, self.theta, self.confidence = place.x, place.y, place.theta, place.share

    def _choose(self, lm: np.ndarray, ln: np.ndarray) -> None:
        """Of the estimate and the alternative a seed left, go on with the one that better explains what is seen."""
        other = pose_on(self._alternative, self.landmarks)
        self._alternative = None
        mine = f_wpu2(self.x, self.y, self.theta, lm, ln, self._segments, self._prm)
        if f_wpu2(other.x, other.y, other.theta, lm, ln, self._segments, self._prm) > mine:
            self.x, self.y, self.theta, self.confidence = other.x, other.y, other.theta, other.confidence

    def update(
        self, environment: Environment | None, percepts: Percepts | None, lines: LinePercepts | None, odometry: Pose2D
    ) -> PoseEstimate:
        """Odometry update, then perception update (see the module docstring)."""
        m = self._odometry.motion(odometry)
        self.x, self.y, self.theta = move_pose(self.x, self.y, self.theta, m)  # Eqs. 4.39-4.41 (erratum 5)
        if self._alternative is not None:  # the robot may be there instead: it moves alike
            a = self._alternative
            x, y, th = move_pose(a.x, a.y, a.theta, m)
            self._alternative = replace(a, x=x, y=y, theta=th)
        if self._params.input == "me":
            lm = self._builder.from_environment(environment)
        else:
            lm = self._builder.from_percepts(percepts)
        ln = self._builder.lines(lines)
        now = frame_time(environment, percepts, self.time)
        if self._alternative is not None:  # on this frame's percepts: ME's windows remember what was seen before
            seen = lm if self._params.input == "raw" else self._builder.from_percepts(percepts)  # a carry, elsewhere
            if seen.shape[0]:
                self._choose(seen, ln)
        if ln.shape[0]:  # left out before the update: a frame whose every line is left out saw nothing
            ln = ln[within_gate(self.x, self.y, self.theta, ln, self._segments, self._params.line_turn_gate)]
        if lm.shape[0] or ln.shape[0]:
            x, y, th, c = perception_update(
                self.x, self.y, self.theta, self.confidence, lm, ln, self._segments, self._prm, self._history
            )
            self.x, self.y, self.theta, self.confidence = x, y, wrap(th), c
        elif self.time is not None and now > self.time:
            self.confidence *= 0.5 ** ((now - self.time) / self._params.confidence_half_life)
        self.time = now
        return PoseEstimate(now, self.x, self.y, self.theta, self.confidence, self.name, self.landmarks.defending)

    def particles(self, time: float) -> Particles | None:
        """S-Loc keeps no sample set."""
        return None
