"""My Environment (report Sec. 4.1): windows of egocentric records per object, filtered into current estimates.

Every object ME knows (the static landmarks: beacons and goals; the dynamic ones: the ball, and
robots once vision perceives them) has a window of its most recent records, one per perception
update: distance, bearing, confidence, and whether it is known at all (K). Per camera frame:

1. odometry update: every record is moved by the robot's motion since the last frame, so the
   whole window is always relative to where the robot is now (Eqs. 4.1-4.4, erratum 4);
2. perception update: the oldest record of every object is dropped and the newest is the
   percept of this frame, or "no information" (K = 0, erratum 2) if the object was not seen;
3. pose estimation: a weighted mean of the known records' Cartesian positions, weights
   K C f(age) (Eqs. 4.5-4.11, erratum 3), its confidence the weighted mean confidence times
   f_wc(n_j); available only above the confidence threshold. Static objects weigh records with
   the sigmoid f_ws, dynamic ones with f_wd, which favours the newest records more;
4. dynamic objects also get a velocity, from the current and the previous estimate, the previous
   one moved by the odometry into the current robot frame (Eqs. 4.12-4.14, erratum 6).

Each window is a ring (slot `head` the newest record); a record's weight is f_ws (or f_wd) of its
age, so record i of the report (0 the oldest) weighs f_ws(i). The per-record loops are numba kernels.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from player.config_file import CONFIG_DIR, check, integer, load, number
from player.localization.landmarks import BALL, DEFAULT_MAP, LandmarkMap
from player.localization.odometry import NO_MOTION, Motion, OdometryTracker
from player.localization.seen_robots import ROBOT, SeenRobots, SeenRobotsParams
from protocol.messages import Environment, EnvironmentObject, Percept, Percepts, Pose2D

CONFIG_PATH = CONFIG_DIR / "me.toml"

#: Dynamic objects ME tracks in windows, as (kind, name) of their percepts; robots, many to a name, are tracked
#: by seen_robots.SeenRobots instead.
DYNAMIC_OBJECTS: tuple[tuple[str, str], ...] = ((BALL, BALL),)


@dataclass(frozen=True)
class MEParams:
    """My Environment's parameters (player/config/me.toml): window sizes and weighting functions."""

    static_window: int = integer(32, 1, 1024, "records")  # n_w of static objects (Sec. 4.1.2)
    dynamic_window: int = integer(12, 1, 1024, "records")  # n_w of dynamic objects
    static_midpoint: float = number(8.0, 0.0, 1024.0, "records")  # f_ws: age at which a record weighs 1/2
    static_slope: float = number(6.0, 0.01, 1024.0, "records")  # f_ws: sigmoid's width
    dynamic_half_life: float = number(2.0, 0.01, 1024.0, "records")  # f_wd: age at which a record weighs 1/2
    static_full_records: float = number(12.0, 0.01, 1024.0, "records")  # f_wc of static objects: 1 - e^(-n/this)
    dynamic_full_records: float = number(1.0, 0.01, 1024.0, "records")  # f_wc of dynamic objects
    confidence_threshold: float = number(0.1, 0.0, 1.0, "1")  # below it an estimate is unavailable

    def __post_init__(self) -> None:
        check(self)

    @classmethod
    def load(cls, path: str | Path = CONFIG_PATH) -> MEParams:
        """The [me] table of a TOML file; ConfigError names the file and key of any problem."""
        return load(cls, path, "me")


def f_ws(params: MEParams) -> np.ndarray:
    """Weights of the static window's records, index 0 the oldest: a sigmoid falling with age (monotonic in i)."""
    age = np.arange(params.static_window - 1, -1, -1, dtype=np.float64)
    return 1.0 / (1.0 + np.exp((age - params.static_midpoint) / params.static_slope))


def f_wd(params: MEParams) -> np.ndarray:
    """Weights of the dynamic window's records, index 0 the oldest: halving every `dynamic_half_life` records."""
    age = np.arange(params.dynamic_window - 1, -1, -1, dtype=np.float64)
    return np.power(0.5, age / params.dynamic_half_life)


@numba.njit(cache=True)
def f_wc(known: float, full_records: float) -> float:
    """Weight of an estimate's confidence for `known` records (monotonic: 0 for none, towards 1 for many)."""
    return 1.0 - math.exp(-known / full_records)


class _Windows:
    """The record windows of every object ME knows, a row each, as rings sharing one `head` (the newest slot).

    Rows may have windows of different lengths (static and dynamic objects): the arrays are as wide as
    the longest, and a row's records older than its own window count for nothing, as if dropped.
    """

    def __init__(self, windows: np.ndarray, weights: np.ndarray, full_records: np.ndarray) -> None:
        count, size = weights.shape
        self.known = np.zeros((count, size), dtype=np.bool_)  # K
        self.distance = np.zeros((count, size))  # D, m
        self.bearing = np.zeros((count, size))  # A, rad
        self.confidence = np.zeros((count, size))  # C
        self.time = np.zeros((count, size))  # s, when the record was perceived
        self.head = size - 1
        self.windows = windows  # n_w per row, records
        self.by_age = weights  # f_ws or f_wd per row by age: column 0 is the newest record
        self.full_records = full_records  # f_wc's scale per row, records
        self.out = np.zeros((count, ESTIMATE_COLUMNS))

    def advance(self, m: Motion) -> None:
        """Odometry update of every known record (erratum 4), then a new newest slot, "no information" (erratum 2)
        until a percept fills it; the oldest record is dropped for it."""
        self.head = (self.head + 1) % self.known.shape[1]
        _advance(self.known, self.distance, self.bearing, self.head, m.forward, m.left, m.turn)

    def put(self, row: int, p: Percept, time: float) -> None:
        """The newest record of object `row` is percept `p` (the more confident one if seen twice this frame)."""
        h = self.head
        if self.known[row, h] and self.confidence[row, h] >= p.confidence:
            return
        self.known[row, h] = True
        self.distance[row, h] = p.distance
        self.bearing[row, h] = p.bearing
        self.confidence[row, h] = p.confidence
        self.time[row, h] = time

    def fill(self, row: int, p: Percept) -> None:
        """Every record of object `row` is `p` (an object known a priori)."""
        self.known[row] = True
        self.distance[row], self.bearing[row], self.confidence[row] = p.distance, p.bearing, p.confidence

    def estimate(self, threshold: float) -> list[list[float]]:
        """The available estimates (Eqs. 4.5-4.11), rows of ESTIMATE_COLUMNS in object order: those with n_j > 0
        and c_j >= threshold."""
        available = _estimate(self.known, self.distance, self.bearing, self.confidence, self.time, self.windows,
                              self.by_age, self.full_records, self.head, threshold, self.out)
        return self.out[:available].tolist()


#: An estimate row: object index, x and y (m, robot frame), distance (m), bearing (rad), c_j, n_j, newest time (s).
ESTIMATE_COLUMNS = 8


@numba.njit(cache=True)
def _advance(
    known: np.ndarray, distance: np.ndarray, bearing: np.ndarray, head: int, forward: float, left: float, turn: float
) -> None:
    """In place: erratum 4 (Eqs. 4.1-4.4) for every known record, as odometry.move_records; slot `head` unknown."""
    moved = forward != 0.0 or left != 0.0 or turn != 0.0
    for j in range(known.shape[0]):
        known[j, head] = False  # erratum 2: K = 0, no information
        if not moved:
            continue
        for i in range(known.shape[1]):
            if known[j, i]:
                c = distance[j, i] * math.cos(bearing[j, i]) - forward  # Eq. 4.1 (erratum 4)
                s = distance[j, i] * math.sin(bearing[j, i]) - left  # Eq. 4.2
                distance[j, i] = math.sqrt(c * c + s * s)  # Eq. 4.3
                bearing[j, i] = math.atan2(s, c) - turn  # Eq. 4.4 (errata 4, 8)


@numba.njit(cache=True)
def _estimate(
    known: np.ndarray,
    distance: np.ndarray,
    bearing: np.ndarray,
    confidence: np.ndarray,
    time: np.ndarray,
    windows: np.ndarray,
    by_age: np.ndarray,
    full_records: np.ndarray,
    head: int,
    threshold: float,
    out: np.ndarray,
) -> int:
    """The available objects' estimates (Eqs. 4.5-4.11, erratum 3) in the first rows of `out`; returns how many."""
    size = known.shape[1]
    available = 0
    for j in range(known.shape[0]):
        w = kw = sx = sy = 0.0
        n = 0
        newest = -np.inf
        for age in range(windows[j]):
            i = (head - age) % size
            if not known[j, i]:
                continue
            f = by_age[j, age]  # f_ws (or f_wd) of the record's age
            u = f * confidence[j, i]  # K C f: numerator and denominator alike (erratum 3)
            w += u  # Eq. 4.5
            kw += f
            sx += u * distance[j, i] * math.cos(bearing[j, i])  # Eq. 4.6
            sy += u * distance[j, i] * math.sin(bearing[j, i])  # Eq. 4.7
            n += 1  # Eq. 4.8
            newest = max(newest, time[j, i])
        if n == 0 or w <= 0.0:
            continue
        c = (w / kw) * f_wc(n, full_records[j])  # Eq. 4.9 (erratum 3)
        if c < threshold:
            continue
        x, y = sx / w, sy / w
        k = available
        available += 1
        out[k, 0], out[k, 1], out[k, 2] = j, x, y
        out[k, 3], out[k, 4] = math.sqrt(x * x + y * y), math.atan2(y, x)  # Eqs. 4.10, 4.11 (erratum 8: atan2)
        out[k, 5], out[k, 6], out[k, 7] = c, n, newest
    return available


@dataclass
class _Track:
    """A dynamic object's previous estimate, robot frame, kept for its velocity (erratum 6)."""

    x: float
    y: float
    time: float


class MyEnvironment:
    """The ME module: `update(percepts, odometry)` once per camera frame -> Environment."""

    def __init__(
        self,
        params: MEParams | None = None,
        landmarks: LandmarkMap = DEFAULT_MAP,
        robots: SeenRobotsParams | None = None,
    ) -> None:
        self.landmarks = landmarks
        self.robot_params = robots if robots is not None else SeenRobotsParams.load()
        self.params = params if params is not None else MEParams.load()

    def use_map(self, landmarks: LandmarkMap) -> None:
        """Use `landmarks` from now on (the teams changed ends). ME's estimates are egocentric and its rows follow
        the landmarks' names, which both teams' maps list in the same order: the windows stay as they are."""
        if [m.name for m in landmarks.landmarks] != [m.name for m in self.landmarks.landmarks]:
            raise ValueError("a map with other landmarks needs a new My Environment (its windows are by landmark)")
        self.landmarks = landmarks

    @property
    def params(self) -> MEParams:
        """The parameters in use; setting new ones starts ME afresh (window sizes may change)."""
        return self._params

    @params.setter
    def params(self, params: MEParams) -> None:
        self._params = params
        self.reset()

    def reset(self, known: Iterable[Percept] = ()) -> None:
        """Initialization: every record unknown, except objects known a priori, whose windows are filled."""
        self.windows = _windows(self._params, len(self.landmarks), len(DYNAMIC_OBJECTS))
        self._tracks: list[_Track | None] = [None] * len(DYNAMIC_OBJECTS)
        self._odometry = OdometryTracker()
        self.robots = SeenRobots(self.robot_params)  # the robots seen, many to a colour (their own tracks)
        self.dropped = 0  # percepts of objects ME does not know, or with values it cannot use (NaN, d < 0)
        self.environment: Environment | None = None  # the last update's output
        for p in known:
            row = self._row(p)
            if row >= 0:
                self.windows.fill(row, p)

    def update(self, percepts: Percepts, odometry: Pose2D) -> Environment:
        """Odometry update, perception update and estimation for one camera frame (see the module docstring)."""
        motion = self._odometry.motion(odometry)
        self.windows.advance(motion)
        if motion != NO_MOTION:
            for track in self._tracks:
                if track is not None:  # the same transform as a record's (erratum 4), in Cartesian form
                    c, s = track.x - motion.forward, track.y - motion.left
                    ct, st = math.cos(motion.turn), math.sin(motion.turn)
                    track.x, track.y = ct * c + st * s, -st * c + ct * s
        for p in percepts.objects:
            if p.kind == ROBOT:
                continue  # SeenRobots takes them (and counts what it refuses)
            row = self._row(p)
            if row < 0 or not _usable(p):
                self.dropped += 1
            else:
                self.windows.put(row, p, percepts.time)
        robots = self.robots.update(percepts.objects, motion, percepts.time)
        self.environment = Environment(percepts.time, percepts.frame, self._estimates(percepts.time) + robots)
        return self.environment

    def _row(self, p: Percept) -> int:
        """The window row of the object `p` names: the static ones first, then the dynamic ones (-1: unknown)."""
        row = self.landmarks.find(p.kind, p.name)
        if row >= 0:
            return row
        for i, (kind, name) in enumerate(DYNAMIC_OBJECTS):
            if p.kind == kind and p.name == name:
                return len(self.landmarks) + i
        return -1

    def _estimates(self, now: float) -> tuple[EnvironmentObject, ...]:
        marks, first_dynamic = self.landmarks.landmarks, len(self.landmarks)
        out: list[EnvironmentObject] = []
        tracked = [False] * len(DYNAMIC_OBJECTS)
        for j, x, y, d, b, c, n, newest in self.windows.estimate(self._params.confidence_threshold):
            row = int(j)
            if row < first_dynamic:
                out.append(EnvironmentObject(marks[row].kind, marks[row].name, d, b, c, int(n), now - newest))
                continue
            i = row - first_dynamic
            tracked[i] = True
            track = self._tracks[i]
            velocity = None
            if track is not None and now > track.time:
                dt = now - track.time  # erratum 6: both positions in the current robot frame
                velocity = ((x - track.x) / dt, (y - track.y) / dt)
            self._tracks[i] = _Track(x, y, now)
            kind, name = DYNAMIC_OBJECTS[i]
            out.append(EnvironmentObject(kind, name, d, b, c, int(n), now - newest, velocity))
        for i, seen in enumerate(tracked):
            if not seen:
                self._tracks[i] = None  # speed unavailable next time (Sec. 4.1.3)
        return tuple(out)


def _windows(params: MEParams, static: int, dynamic: int) -> _Windows:
    """Windows for `static` objects (n_w, f_ws, f_wc of static objects) then `dynamic` ones (theirs)."""
    size = max(params.static_window, params.dynamic_window)
    weights = np.zeros((static + dynamic, size))
    weights[:static, : params.static_window] = f_ws(params)[::-1]  # by age: column 0 the newest record
    weights[static:, : params.dynamic_window] = f_wd(params)[::-1]
    windows = np.array([params.static_window] * static + [params.dynamic_window] * dynamic, dtype=np.int64)
    full = np.array([params.static_full_records] * static + [params.dynamic_full_records] * dynamic)
    return _Windows(windows, weights, full)


def _usable(p: Percept) -> bool:
    """A percept with finite values, a distance >= 0 and a confidence in 0..1 (anything else would poison a window)."""
    return (math.isfinite(p.distance) and math.isfinite(p.bearing) and p.distance >= 0.0
            and 0.0 <= p.confidence <= 1.0)
