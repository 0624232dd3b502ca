"""Robots from uniform regions (issue 15; the report's vision, Sec. 3.4, applied to the 2006 uniforms).

A team robot wears red or blue patches on its torso's top and sides. Per team colour:

1. the regions of that colour whose levelled boxes (objects.level_regions) lie apart by less than about the
   larger one's size are one robot's patches (the top and a side are seen together, adjacent in the image;
   from behind, slivers of both sides): they are merged;
2. its distance comes from the ground point below it: from the cluster's bottom, down each of its image
   columns through the robot's own pixels (its dark shell and legs classify as UNKNOWN, the uniform as its
   colour) to the first field pixel (green or white): the lowest such point is its nearest paw on the
   ground, a point of the plane z = 0 through the camera model, and the robot's centre lies a little
   farther along the ray (`centre_offset`). When the paws are out of the image (a near robot), the
   cluster's top edge, the far edge of the top patch, is met with the plane at the top's height instead;
3. sanity checks: the cluster is big enough, its bottom is below the horizon (a uniform is lower than the
   camera), the distance is within range, and its width is what a torso shows at that distance (between
   a torso seen across its diagonal, or less); the size factor is the confidence;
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
#: Colour classes a walk down from a uniform passes through: the robot's own shell and legs read UNKNOWN.
_FIELD = (int(Colour.GREEN), int(Colour.WHITE))
TOP_HEIGHT = stand_body_pose()[0] + spec.BODY_HEIGHT / 2  # m, the torso's top (the top patch) standing
WIDEST = math.hypot(spec.BODY_LENGTH, spec.BODY_WIDTH)  # m, a torso seen across its diagonal


@dataclass(frozen=True)
class RobotConfig:
    """Parameters of robot detection (player/config/vision.toml, table [robots])."""

    min_area: int = integer(3, 1, 40000, "px")  # a robot's patches together
    merge_gap: float = number(3.0, 0.0, 50.0, "px")  # patches this close (levelled boxes) are one robot's, ...
    merge_scale: float = number(1.5, 0.0, 10.0, "1")  # ... plus this times the larger patch's larger side
    paw_widen: float = number(0.5, 0.0, 5.0, "1")  # paws are looked for this times the box's height either side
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


def _clusters(ids: list[int], low: np.ndarray, high: np.ndarray, gap: float, scale: float) -> list[list[int]]:
    """Groups of regions `ids` whose levelled boxes are within `gap` px plus `scale` times the larger box's
    larger side of each other (transitively): a robot's patches lie apart by up to about its own size."""
    if len(ids) < 2:
        return [ids] if ids else []
    lo, hi = low[ids], high[ids]  # n x 2 each
    apart = np.maximum(lo[:, None, :], lo[None, :, :]) - np.minimum(hi[:, None, :], hi[None, :, :])  # n x n x 2
    size = (hi - lo).max(axis=1)
    allowed = gap + scale * np.maximum(size[:, None], size[None, :])
    near = (apart <= allowed[..., None]).all(axis=2)
    parent = list(range(len(ids)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in zip(*np.nonzero(np.triu(near, 1))):
        parent[root(int(a))] = root(int(b))
    groups: dict[int, list[int]] = {}
    for k, i in enumerate(ids):
        groups.setdefault(root(k), []).append(i)
    return list(groups.values())


def paw_row(classified: np.ndarray, box: tuple[int, int, int, int], colour: int, widen: float) -> int | None:
    """Image row of the lowest robot pixel below a uniform's box (u0, v0, u1, v1): down each column from the box's
    bottom through UNKNOWN and `colour` pixels to the first field pixel, in the box's columns and `widen` times
    its height more on each side (the legs stand at the torso's corners, beyond a sliver of uniform seen from
    behind); None if a column reaches the image's bottom first (the paws are out of the image)."""
    u0, v0, u1, v1 = box
    more = int(round(widen * (v1 - v0 + 1)))
    below = classified[v1 + 1 :, max(u0 - more, 0) : u1 + more + 1]
    if below.shape[0] == 0:
        return None
    stop = (below != int(Colour.UNKNOWN)) & (below != colour)
    hit = stop.any(axis=0)
    if not hit.all():
        return None
    return v1 + int(stop.argmax(axis=0).max())  # the last robot pixel of the column whose robot reaches lowest


def robot_candidates(
    classified: np.ndarray, regions: Regions, levelled: Levelled, pose: CameraPose, config: RobotConfig
) -> list[RobotCandidate]:
    """Every team colour's merged patches that pass the checks (module docstring)."""
    out = []
    height = classified.shape[0]
    for colour, team in TEAM_OF_COLOUR.items():
        ids = np.flatnonzero(regions.colour == colour).tolist()
        for group in _clusters(ids, levelled.low, levelled.high, config.merge_gap, config.merge_scale):
            area = float(regions.area[group].sum())
            if area < config.min_area:
                continue
            boxes = regions.box[group]
            box = (int(boxes[:, 0].min()), int(boxes[:, 1].min()), int(boxes[:, 2].max()), int(boxes[:, 3].max()))
            low, high = levelled.low[group].min(axis=0), levelled.high[group].max(axis=0)
            centroid = (regions.centroid[group] * regions.area[group, None]).sum(axis=0) / area
            u_mid = float(low[0] + high[0]) / 2
            (bottom_u, bottom_v), (top_u, top_v) = pose.unlevel(np.array([[u_mid, high[1]], [u_mid, low[1]]]))
            if bottom_v < pose.horizon_v(bottom_u):
                continue  # a uniform is lower than the camera: never above the horizon
            row = paw_row(classified, box, colour, config.paw_widen) if box[3] < height - 1 else None
            camera = pose.position[:2]
            centre = None
            if row is not None:
                paw = pose.ground_point(float(centroid[0]), row + 0.5)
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
            width = float(high[0] - low[0]) + 1.0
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
