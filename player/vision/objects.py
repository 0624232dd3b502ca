"""Object detection (report Sec. 3.4): regions rotated by the head pose, the ball, and the sanity checks.

Regions are rotated, not the image (Sec. 3.4.1): each region's bounding octagon is turned about
the image centre by the camera's roll (the pan of a pitched body tilts the horizon), so that in
the "levelled" frame world verticals are vertical. Bottoms, tops, stacking order and widths of
objects are read there.

Every candidate region goes through three phases (Sec. 3.4.3):
  1. preconditions: object-specific tests that reject it outright (e.g. the ball's lowest point
     must not lie above the field region, a merged green region, by more than a threshold);
  2. a probability from the candidate's properties (shape, size against the size expected at
     the distance it implies, ...), the product of factors in [0, 1];
  3. postconditions: the probability must reach a threshold, and of candidates for the same
     object (one ball, one goal of each colour, one of each beacon) only the most probable stays.
The probability is the percept's confidence.

Goals and beacons are in landmarks.py, the ball's circle in ball.py; Vision.objects (vision.py)
runs the whole detection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from player.config_file import check, integer, number
from player.vision.ball import ORANGE, Circle, ball_circle
from player.vision.camera_geometry import FOCAL, CameraPose, _turn
from player.vision.colours import Colour
from player.vision.regions import _octagons
from protocol import field as pitch
from protocol.messages import Percept, Regions

GREEN = int(Colour.GREEN)  # (numpy compares arrays with an int much faster than with an IntEnum)


@dataclass(frozen=True)
class ObjectConfig:
    """Parameters of object detection (player/config/vision.toml, table [objects])."""

    field_min_area: int = integer(60, 1, 40000, "px")  # green regions merged into the field region
    ball_min_area: int = integer(4, 1, 40000, "px")
    ball_field_margin: float = number(4.0, 0.0, 200.0, "px")  # the ball's lowest point may be this far above the field
    ball_min_probability: float = number(0.3, 0.0, 1.0, "1")
    goal_min_area: int = integer(40, 1, 40000, "px")
    goal_field_margin: float = number(6.0, 0.0, 200.0, "px")  # a goal's lower edge may be this far above the field
    goal_min_probability: float = number(0.3, 0.0, 1.0, "1")
    beacon_min_area: int = integer(6, 1, 40000, "px")  # each of a beacon's two coloured bands
    beacon_min_probability: float = number(0.3, 0.0, 1.0, "1")
    size_tolerance: float = number(0.35, 0.01, 10.0, "1")  # relative size error at which a size factor is 0.5
    max_distance: float = number(8.0, 0.1, 20.0, "m")  # percepts farther than this are dropped

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class Levelled:
    """Regions' bounding octagons rotated by the camera roll (Sec. 3.4.1): N x 8 corners and their extents."""

    corners: np.ndarray  # N x 8 x 2, levelled image coordinates
    low: np.ndarray  # N x 2: smallest levelled u and v of each octagon
    high: np.ndarray  # N x 2: largest levelled u and v


def level_regions(regions: Regions, pose: CameraPose) -> Levelled:
    """The regions' octagons rotated so that world up is image up (Sec. 3.4.1)."""
    n = len(regions.area)
    if n == 0:
        empty = np.zeros((0, 2))
        return Levelled(np.zeros((0, 8, 2)), empty, empty)
    return Levelled(*_level(regions.box, regions.diagonals, -pose.image_roll))


@numba.njit(cache=True, nogil=True)
def _level(
    box: np.ndarray, diagonals: np.ndarray, angle: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The regions' octagons turned by `angle` about the image centre (CameraPose.level's turn), and their
    extents: one compiled call for what took three (a frame's calls are paid with cold caches)."""
    n = box.shape[0]
    corners = _octagons(box.astype(np.float64), diagonals.astype(np.float64)).reshape(n * 8, 2)
    corners = _turn(corners, angle).reshape(n, 8, 2)
    low, high = _extents(corners)
    return corners, low, high


@numba.njit(cache=True, nogil=True)
def _extents(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The smallest and the largest u and v (N x 2 each) of N polygons' corners (N x K x 2)."""
    low, high = np.empty((corners.shape[0], 2)), np.empty((corners.shape[0], 2))
    for i in range(corners.shape[0]):
        for j in range(2):
            low[i, j] = high[i, j] = corners[i, 0, j]
            for k in range(1, corners.shape[1]):
                low[i, j] = min(low[i, j], corners[i, k, j])
                high[i, j] = max(high[i, j], corners[i, k, j])
    return low, high


@dataclass(frozen=True)
class FieldRegion:
    """The merged green region (Sec. 3.4.3), levelled: its top (smallest v) and horizontal extent; None if none."""

    top: float  # px, levelled v of the field's highest point
    left: float
    right: float


def field_region(regions: Regions, levelled: Levelled, config: ObjectConfig) -> FieldRegion | None:
    """Merge the green regions of at least field_min_area into one field region."""
    top, left, right = _green_extent(regions.colour, regions.area, levelled.low, levelled.high, config.field_min_area)
    return None if math.isnan(top) else FieldRegion(top, left, right)


@numba.njit(cache=True, nogil=True)
def _green_extent(
    colour: np.ndarray, area: np.ndarray, low: np.ndarray, high: np.ndarray, min_area: int
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """The levelled top, left and right of the green regions of at least `min_area` px together (NaN: none);
    one compiled loop for what took eight numpy calls."""
    top, left, right = math.nan, math.nan, math.nan
    for i in range(colour.shape[0]):
        if colour[i] != GREEN or area[i] < min_area:
            continue
        if math.isnan(top):
            top, left, right = low[i, 1], low[i, 0], high[i, 0]
        else:
            top, left, right = min(top, low[i, 1]), min(left, low[i, 0]), max(right, high[i, 0])
    return top, left, right


def on_field(bottom: float, u: float, region: FieldRegion | None, margin: float) -> bool:
    """Phase 1 test: a point (levelled v `bottom`, u) is not above the field region by more than `margin` px."""
    if region is None:
        return False
    return bottom >= region.top - margin and region.left - margin <= u <= region.right + margin


def size_factor(seen: float, expected: float, tolerance: float) -> float:
    """In (0, 1]: 1 when `seen` equals `expected`, 0.5 at a relative error of `tolerance`."""
    if not (seen > 0 and expected > 0):
        return 0.0
    error = abs(math.log(seen / expected)) / math.log1p(tolerance)
    return 1.0 / (1.0 + error * error)


def egocentric(point: np.ndarray) -> tuple[float, float]:
    """(distance m, bearing rad) of a robot-frame point on the ground plane."""
    return float(math.hypot(point[0], point[1])), float(math.atan2(point[1], point[0]))


@dataclass(frozen=True)
class BallCandidate:
    """A ball candidate after phase 1 and 2: its circle, robot-frame centre and probability."""

    region: int
    circle: Circle
    centre: np.ndarray  # m, robot frame (x, y, z)
    probability: float
    factors: dict[str, float] = field(default_factory=dict)


def ball_position(circle: Circle, pose: CameraPose) -> tuple[np.ndarray, float, float]:
    """Robot-frame ball centre from its circle: (point, distance along the ray from size, from the ground).

    Two estimates of the distance along the ray through the centre: from the apparent radius
    (R / sin of the angular radius), and from where the ray meets the plane at the ball's height.
    The first is good far away, the second near (the ray steep); they are averaged with weights
    from their expected errors (half a pixel of radius; a hundredth of a radian of camera pitch).
    """
    ray = pose.ray(circle.u, circle.v)
    angular = math.atan(max(circle.radius, 0.25) / FOCAL)
    by_size = pitch.BALL_RADIUS / math.sin(angular)
    drop = pose.position[2] - pitch.BALL_RADIUS
    by_ground = drop / -ray[2] if ray[2] < -1e-3 else math.inf
    sigma_size = by_size * 0.5 / max(circle.radius, 0.5)  # m: d / r per pixel of radius
    if math.isfinite(by_ground):
        # d(t)/d(angle) = t / tan(depression): the ground estimate's error per radian of pitch error.
        depression = math.asin(min(1.0, -ray[2]))
        sigma_ground = by_ground / max(math.tan(depression), 1e-3) * 0.01
        w_s, w_g = 1.0 / sigma_size**2, 1.0 / sigma_ground**2
        distance = (w_s * by_size + w_g * by_ground) / (w_s + w_g)
    else:
        distance = by_size
    return pose.position + ray * distance, by_size, by_ground


def ball_candidates(
    classified: np.ndarray,
    regions: Regions,
    levelled: Levelled,
    region: FieldRegion | None,
    pose: CameraPose,
    config: ObjectConfig,
) -> list[BallCandidate]:
    """Phases 1 and 2 for every orange region."""
    out = []
    for i in np.flatnonzero((regions.colour == ORANGE) & (regions.area >= config.ball_min_area)).tolist():
        box = regions.box[i]
        circle = ball_circle(classified, box, int(regions.area[i]), regions.centroid[i])
        if circle is None or circle.radius <= 0:
            continue
        # Phase 1: the lowest point is on the field (or at the image's bottom border), below the horizon.
        bottom_u = float(levelled.low[i, 0] + levelled.high[i, 0]) / 2
        at_border = "bottom" in circle.cut
        if not (at_border or on_field(float(levelled.high[i, 1]), bottom_u, region, config.ball_field_margin)):
            continue
        if circle.v + circle.radius < pose.horizon_v(circle.u):
            continue  # the whole ball above the horizon: not on the ground
        centre, by_size, by_ground = ball_position(circle, pose)
        if math.hypot(centre[0], centre[1]) > config.max_distance:
            continue
        # Phase 2: shape and size.
        factors: dict[str, float] = {}
        w, h = int(box[2] - box[0] + 1), int(box[3] - box[1] + 1)
        if not circle.cut:
            factors["round"] = min(w, h) / max(w, h)
            factors["fill"] = min(1.0, float(regions.area[i]) / (math.pi * ((w + h) / 4) ** 2) / 0.7)
        if math.isfinite(by_ground):
            factors["size"] = size_factor(by_size, by_ground, config.size_tolerance)
        probability = math.prod(factors.values()) if factors else 0.5
        out.append(BallCandidate(i, circle, centre, probability, factors))
    return out


def ball_percept(candidates: list[BallCandidate], config: ObjectConfig) -> Percept | None:
    """Phase 3: the most probable candidate reaching the threshold, as a Percept."""
    passing = [c for c in candidates if c.probability >= config.ball_min_probability]
    if not passing:
        return None
    best = max(passing, key=lambda c: (c.probability, c.circle.radius))
    distance, bearing = egocentric(best.centre)
    c = best.circle
    return Percept(
        kind="ball",
        name="ball",
        distance=distance,
        bearing=bearing,
        confidence=best.probability,
        image_box=(c.u - c.radius, c.v - c.radius, c.u + c.radius, c.v + c.radius),
    )
