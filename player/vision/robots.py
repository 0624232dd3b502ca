"""Robots from uniform regions (issue 15; the report's vision, Sec. 3.4, applied to the 2006 uniforms).

A team robot wears red or blue patches on its torso's top and sides. Per team colour:

1. the regions of that colour whose levelled boxes (objects.level_regions) lie apart by less than about the
   larger one's size are one robot's patches (the top and a side are seen together, adjacent in the image;
   from behind, slivers of both sides): they are merged;
2. its distance comes from the ground point below it: from the cluster's bottom, down each of its image
   columns (and a few beside them, where the legs stand) through the robot's own pixels (its dark shell and
   legs classify as UNKNOWN, the uniform as its colour) to the first pixel of another class (the field's
   green or white, as a rule), within reach of the cluster's size: the lowest such point is its nearest
   paw on the ground, a point of the plane z = 0 through the camera model, and the robot's centre lies a
   little farther along the ray (`centre_offset`). When no column meets the field in reach (a near robot
   whose legs leave the image), the cluster's top edge, the far edge of the top patch, is met with the plane
   at the top's height instead;
3. sanity checks: the cluster is big enough, its bottom is below the horizon (a uniform is lower than the
   camera), the distance is within range, and its width is at most what a torso seen across its diagonal
   shows at that distance (narrower is no sign against it); the width factor is the confidence;
4. candidates of one colour whose centres lie closer than two robots can stand (`same_robot`) are one
   robot's patches seen apart (a robot from behind shows slivers of its side patches): the likelier stays.

The ground point is taken in the column of the cluster's centroid, so the bearing is the centroid's. The
percept: kind "robot", name the team colour ("red" or "blue"), robot frame; image_box is the cluster's box in
the image.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numba
import numpy as np

from player.config_file import check, integer, number
from player.vision.camera_geometry import FOCAL, CameraPose
from player.vision.colours import UNIFORM_COLOURS, Colour
from player.vision.objects import Levelled, size_factor
from protocol import robot as spec
from protocol.messages import Percept, Regions
from protocol.posture import stand_body_pose

KIND = "robot"  # Percept.kind of a robot
TEAM_OF_COLOUR: dict[int, str] = {int(c): name for name, c in UNIFORM_COLOURS.items()}
#: What a walk down from a uniform passes through besides its colour: the robot's own shell and legs.
UNKNOWN = int(Colour.UNKNOWN)
TOP_HEIGHT = stand_body_pose()[0] + spec.BODY_HEIGHT / 2  # m, the torso's top (the top patch) standing
WIDEST = math.hypot(spec.BODY_LENGTH, spec.BODY_WIDTH)  # m, a torso seen across its diagonal


@dataclass(frozen=True)
class RobotConfig:
    """Parameters of robot detection (player/config/vision.toml, table [robots])."""

    min_area: int = integer(3, 1, 40000, "px")  # a robot's patches together
    merge_gap: float = number(3.0, 0.0, 50.0, "px")  # patches this close (levelled boxes) are one robot's, ...
    merge_scale: float = number(1.5, 0.0, 10.0, "1")  # ... plus this times the larger patch's larger side
    paw_widen: float = number(0.5, 0.0, 5.0, "1")  # paws are looked for this times the box's height either side
    paw_reach: float = number(2.5, 0.1, 20.0, "1")  # ... and at most this times its larger side below it
    centre_offset: float = number(0.06, 0.0, 0.5, "m")  # from the nearest paw's ground point to the centre
    top_offset: float = number(0.04, 0.0, 0.5, "m")  # from the top patch's far edge back to the centre
    min_distance: float = number(0.15, 0.0, 5.0, "m")  # nearer percepts are dropped (our own body)
    max_distance: float = number(6.0, 0.1, 20.0, "m")  # farther percepts are dropped
    size_tolerance: float = number(0.35, 0.01, 10.0, "1")  # relative width error at which the factor is 0.5
    min_probability: float = number(0.3, 0.0, 1.0, "1")
    same_robot: float = number(0.15, 0.0, 2.0, "m")  # one colour's candidates closer than this are one robot

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class RobotCandidate:
    """One team colour's merged patches after the checks: the percept's values and how they were found."""

    team: str  # "red" or "blue"
    regions: tuple[int, ...]
    distance: float  # m, robot frame, to the robot's centre
    bearing: float  # rad
    probability: float
    by_paws: bool  # distance from the ground point below (else from the top edge)
    box: tuple[float, float, float, float]  # image u0, v0, u1, v1

    @property
    def position(self) -> tuple[float, float]:
        """m, robot frame (x, y) of the robot's centre."""
        return self.distance * math.cos(self.bearing), self.distance * math.sin(self.bearing)


#: A cluster's row of _clusters' stats: area (px); image box u0, v0, u1, v1; levelled low u, v and high u, v;
#: centroid u, v (area-weighted over its regions).
STATS = 11


@numba.njit(cache=True, nogil=True)
def _clusters(
    colours: np.ndarray,
    area: np.ndarray,
    box: np.ndarray,
    centroid: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    colour: int,
    gap: float,
    scale: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The regions of `colour` grouped: those whose levelled boxes lie within `gap` px plus `scale` times the
    larger box's larger side of each other, transitively (a robot's patches lie apart by up to about its own
    size). Returns the regions' indices, each one's cluster number and the clusters' STATS rows."""
    ids = np.flatnonzero(colours == colour)
    n = ids.size
    parent = np.arange(n)
    for a in range(n):
        i = ids[a]
        size_i = max(high[i, 0] - low[i, 0], high[i, 1] - low[i, 1])
        for b in range(a + 1, n):
            j = ids[b]
            allowed = gap + scale * max(size_i, high[j, 0] - low[j, 0], high[j, 1] - low[j, 1])
            apart_u = max(low[i, 0], low[j, 0]) - min(high[i, 0], high[j, 0])
            apart_v = max(low[i, 1], low[j, 1]) - min(high[i, 1], high[j, 1])
            if apart_u <= allowed and apart_v <= allowed:
                ra, rb = a, b
                while parent[ra] != ra:
                    ra = parent[ra]
                while parent[rb] != rb:
                    rb = parent[rb]
                parent[ra] = rb
    cluster = np.full(n, -1)
    count = 0
    for a in range(n):
        r = a
        while parent[r] != r:
            r = parent[r]
        if cluster[r] < 0:
            cluster[r] = count
            count += 1
        cluster[a] = cluster[r]
    stats = np.zeros((count, STATS))
    stats[:, 1:3] = np.inf
    stats[:, 5:7] = np.inf
    stats[:, 3:5] = -np.inf
    stats[:, 7:9] = -np.inf
    for a in range(n):
        i, k = ids[a], cluster[a]
        w = float(area[i])
        stats[k, 0] += w
        for c in range(2):
            stats[k, 1 + c] = min(stats[k, 1 + c], box[i, c])
            stats[k, 3 + c] = max(stats[k, 3 + c], box[i, 2 + c])
            stats[k, 5 + c] = min(stats[k, 5 + c], low[i, c])
            stats[k, 7 + c] = max(stats[k, 7 + c], high[i, c])
            stats[k, 9 + c] += w * centroid[i, c]
    for k in range(count):
        stats[k, 9:11] /= stats[k, 0]
    return ids, cluster, stats


@numba.njit(cache=True, nogil=True)
def _paw_row(
    classified: np.ndarray, u0: int, u1: int, v1: int, colour: int, rows: int
) -> int:  # pragma: no cover - compiled
    """paw_row's search in columns u0..u1 from row v1 + 1, at most `rows` rows: the row, or -1."""
    height, width = classified.shape
    lowest = -1
    for u in range(max(u0, 0), min(u1, width - 1) + 1):
        for v in range(v1 + 1, min(v1 + 1 + rows, height)):
            value = classified[v, u]
            if value != UNKNOWN and value != colour:
                lowest = max(lowest, v - 1)  # the column's last robot pixel
                break
    return lowest


def paw_row(
    classified: np.ndarray, box: tuple[int, int, int, int], colour: int, widen: float, reach: float
) -> int | None:
    """Image row of the lowest robot pixel below a uniform's box (u0, v0, u1, v1): down each column from the box's
    bottom through UNKNOWN and `colour` pixels to the first field pixel, in the box's columns and `widen` times
    its height more on each side (the legs stand at the torso's corners, beyond a sliver of uniform seen from
    behind). A column counts only if it meets the field within `reach` times the box's larger side: one that
    goes on leaves the image (a near robot's leg) or runs into another robot in front. None if no column counts.
    """
    u0, v0, u1, v1 = box
    more = int(round(widen * (v1 - v0 + 1)))
    rows = int(math.ceil(reach * max(v1 - v0 + 1, u1 - u0 + 1)))
    row = _paw_row(classified, u0 - more, u1 + more, v1, colour, rows)
    return None if row < 0 else row


def robot_candidates(
    classified: np.ndarray, regions: Regions, levelled: Levelled, pose: CameraPose, config: RobotConfig
) -> list[RobotCandidate]:
    """Every team colour's merged patches that pass the checks (module docstring)."""
    out = []
    height = classified.shape[0]
    for colour, team in TEAM_OF_COLOUR.items():
        ids, cluster, stats = _clusters(
            regions.colour,
            regions.area,
            regions.box,
            regions.centroid,
            levelled.low,
            levelled.high,
            colour,
            config.merge_gap,
            config.merge_scale,
        )
        for k, (area, *rest) in enumerate(stats.tolist()):
            if area < config.min_area:
                continue
            box = tuple(int(b) for b in rest[0:4])
            low, high, centroid = rest[4:6], rest[6:8], rest[8:10]
            group = ids[cluster == k].tolist()
            u_mid = (low[0] + high[0]) / 2
            (bottom_u, bottom_v), (top_u, top_v) = pose.unlevel(np.array([[u_mid, high[1]], [u_mid, low[1]]]))
            if bottom_v < pose.horizon_v(bottom_u):
                continue  # a uniform is lower than the camera: never above the horizon
            row = paw_row(classified, box, colour, config.paw_widen, config.paw_reach) if box[3] < height - 1 else None
            camera = pose.position[:2]
            centre = None
            if row is not None:
                paw = pose.ground_point(centroid[0], row + 0.5)
                if paw is not None:
                    centre = _along(camera, paw, config.centre_offset)
            if centre is None:
                edge = pose.ground_point(float(top_u), float(top_v) - 0.5, TOP_HEIGHT)
                if edge is None:
                    continue
                centre = _along(camera, edge, -config.top_offset)
            distance = float(math.hypot(centre[0], centre[1]))
            if not config.min_distance <= distance <= config.max_distance:
                continue
            width = high[0] - low[0] + 1.0
            cut = box[0] == 0 or box[2] == classified.shape[1] - 1
            probability = 1.0 if cut else _width_factor(width, distance, config.size_tolerance)
            if probability < config.min_probability:
                continue
            out.append(
                RobotCandidate(
                    team,
                    tuple(group),
                    distance,
                    math.atan2(centre[1], centre[0]),
                    probability,
                    row is not None,
                    tuple(float(b) for b in box),  # type: ignore[arg-type]
                )
            )
    return _one_per_robot(out, config.same_robot)


def _along(camera: np.ndarray, point: np.ndarray, offset: float) -> np.ndarray:
    """`point` (x, y, robot frame) moved `offset` m farther from the camera's ground position (nearer if < 0)."""
    away = point - camera
    return point + away * (offset / max(float(np.hypot(*away)), 1e-6))


def _width_factor(width: float, distance: float, tolerance: float) -> float:
    """1 when `width` (px) is at most a torso's widest view at `distance` (m), less beyond. A narrower one is no
    sign against it: a robot seen from behind, or half hidden, shows a sliver of its uniform."""
    return size_factor(width, min(width, FOCAL * WIDEST / distance), tolerance)


def _one_per_robot(candidates: list[RobotCandidate], apart: float) -> list[RobotCandidate]:
    """Of candidates of one team closer than `apart` m (patches of one robot the gap left apart), the most
    probable (then the widest) stays, its box the union of theirs."""
    kept: list[RobotCandidate] = []
    for c in sorted(candidates, key=lambda c: (-c.probability, c.box[0] - c.box[2])):
        x, y = c.distance * math.cos(c.bearing), c.distance * math.sin(c.bearing)
        same = next((k for k in kept if k.team == c.team and math.dist((x, y), k.position) < apart), None)
        if same is None:
            kept.append(c)
            continue
        box = (
            min(same.box[0], c.box[0]),
            min(same.box[1], c.box[1]),
            max(same.box[2], c.box[2]),
            max(same.box[3], c.box[3]),
        )
        kept[kept.index(same)] = dataclasses.replace(same, regions=same.regions + c.regions, box=box)
    return kept


def robot_percepts(candidates: list[RobotCandidate]) -> list[Percept]:
    """The candidates as Percepts (kind "robot", name the team colour), nearest first."""
    return [
        Percept(
            kind=KIND, name=c.team, distance=c.distance, bearing=c.bearing, confidence=c.probability, image_box=c.box
        )
        for c in sorted(candidates, key=lambda c: c.distance)
    ]
