"""Goals and beacons (report Sec. 3.4): identified by colour and band order, checked in three phases.

Beacons: a pink region and a goal-coloured region stacked one on the other in the levelled
frame (objects.level_regions) are a beacon's two coloured bands; which is on top names the beacon
(protocol.field.BEACONS lists each beacon's bands bottom to top). Its distance comes from the
bands' known height (protocol.field.BEACON_BAND_HEIGHT each): the horizontal distance D to a
vertical segment of height L seen between elevation angles e_bottom and e_top is
L / (tan e_top - tan e_bottom), which holds for any camera pitch.

Goals: the remaining yellow and sky-blue regions. A goal's reference point is the middle between
the ground points of the lower left and lower right ends of its (levelled) region: its posts when
seen from the front, a post and a back corner when seen from the side, so within about half the
goal's depth (0.15 m) of the goal-line centre its field position names.

The new goal (the new-goal challenge, issue 17; sim/world.py's frame): the same colours, but a frame with an
empty middle, two thin posts and a crossbar, no back wall and no side walls. Seen whole, its region is the frame's
outline (an upside-down U): the same bounding octagon, lower ends and height as a goal's mouth, so it is found,
placed and measured as a goal is, only its fill is lower (about 0.25 of its box against 0.35 and more for a
goal), which lowers its probability (the report's new-goal perceptor weighed the same ratio). Seen in part, a
post alone is a tall thin region whose lower ends are one post's, not the goal's middle: such a region (narrower
than POST_ASPECT of its height, not cut by the image's side) is not taken for a goal, nor one a lower end of which
is up in the air (END_RISE: a post with the crossbar running off the image's edge); a normal goal's region is
never that narrow (its back wall or the bar spans it), and its lower ends stand on the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from player.vision.camera_geometry import FOCAL, CameraPose
from player.vision.colours import Colour
from player.vision.objects import FieldRegion, Levelled, ObjectConfig, egocentric, on_field, size_factor
from protocol import field as pitch
from protocol.messages import Percept, Regions

YELLOW, SKYBLUE, PINK = int(Colour.YELLOW), int(Colour.SKYBLUE), int(Colour.PINK)
GOAL_COLOURS: dict[int, str] = {YELLOW: pitch.YELLOW, SKYBLUE: pitch.SKYBLUE}
#: Beacon name by (lower band colour, upper band colour), from protocol.field.BEACONS (bands bottom to top).
BEACON_BY_BANDS: dict[tuple[str, str], pitch.Beacon] = {(b.bands[1], b.bands[2]): b for b in pitch.BEACONS}
COLOUR_NAMES: dict[int, str] = {**GOAL_COLOURS, PINK: pitch.PINK}
GOAL_TOP = pitch.GOAL_HEIGHT + pitch.GOAL_WALL  # m, top of the bar over the mouth
#: width / height: a goal-coloured region narrower than this is a post alone (the new goal's: 0.05 m by 0.35 m, and
#: up to about 0.4 cut by the image's top); a goal's region is never as narrow (0.84 m by 0.32 m, 1 from the side)
POST_ASPECT = 0.5
#: of the region's height: a lower end this far above its lowest row is in the air (the new goal's crossbar cut by
#: the image's edge, one post seen); a goal's lower ends stand on the ground (the farther one higher, but less)
END_RISE = 0.6


@dataclass(frozen=True)
class LandmarkCandidate:
    """A goal or beacon candidate after phases 1 and 2."""

    kind: str  # "goal" or "beacon"
    name: str
    regions: tuple[int, ...]
    point: np.ndarray  # m, robot frame (x, y) of the landmark's reference point
    probability: float
    box: tuple[float, float, float, float]  # image u0, v0, u1, v1
    factors: dict[str, float] = field(default_factory=dict)


def goal_coloured(colour: np.ndarray) -> np.ndarray:
    """Which of the regions' colours are a goal's (yellow or sky-blue), as a mask."""
    return (colour == YELLOW) | (colour == SKYBLUE)


def _box(boxes: list[list[int]], ids: tuple[int, ...]) -> tuple[float, float, float, float]:
    """The box (u0, v0, u1, v1) around the boxes (regions' box rows, as lists) of regions `ids`."""
    b = [boxes[i] for i in ids]
    return (
        float(min(r[0] for r in b)),
        float(min(r[1] for r in b)),
        float(max(r[2] for r in b)),
        float(max(r[3] for r in b)),
    )


def _cut(box: list[int], shape: tuple[int, int]) -> tuple[bool, bool]:
    """Whether a region's box touches the image's top or bottom border, and its left or right border."""
    u0, v0, u1, v1 = box
    return v0 == 0 or v1 == shape[0] - 1, u0 == 0 or u1 == shape[1] - 1


def _vertical_distance(pose: CameraPose, ends: np.ndarray, height: float) -> tuple[float, float]:
    """Horizontal distance (m) from the camera, and direction (rad, robot frame), of a vertical segment
    of `height` m seen from image point ends[1] (bottom) to ends[0] (top)."""
    (x0, y0, z0), (x1, y1, z1) = pose.rays(ends).tolist()
    spread = z0 / math.hypot(x0, y0) - z1 / math.hypot(x1, y1)  # tan of the top's elevation - the bottom's
    bearing = math.atan2(y0 + y1, x0 + x1)
    return (height / spread if spread > 1e-6 else math.inf), bearing


def beacon_candidates(
    regions: Regions, levelled: Levelled, pose: CameraPose, shape: tuple[int, int], config: ObjectConfig
) -> list[LandmarkCandidate]:
    """Phases 1 and 2 for every pink region paired with a goal-coloured one."""
    big = regions.area >= config.beacon_min_area
    pinks = np.flatnonzero((regions.colour == PINK) & big).tolist()
    others = np.flatnonzero(goal_coloured(regions.colour) & big).tolist()
    if not pinks or not others:
        return []
    # Python numbers: the pairs read them one at a time, which is slow on numpy arrays.
    low, high, boxes, colours = (a.tolist() for a in (levelled.low, levelled.high, regions.box, regions.colour))
    out = []
    for p in pinks:
        for c in others:
            lo_u = max(low[p][0], low[c][0])
            hi_u = min(high[p][0], high[c][0])
            width_p = high[p][0] - low[p][0]
            width_c = high[c][0] - low[c][0]
            # Phase 1: one above the other, overlapping in u, touching (small gap) in v.
            if hi_u - lo_u < 0.5 * min(width_p, width_c):
                continue
            upper, lower = (p, c) if low[p][1] < low[c][1] else (c, p)
            gap = low[lower][1] - high[upper][1]
            h_up = high[upper][1] - low[upper][1]
            h_low = high[lower][1] - low[lower][1]
            if gap > 0.5 * max(h_up, h_low) + 2.0 or gap < -0.5 * min(h_up, h_low) - 2.0:
                continue
            beacon = BEACON_BY_BANDS.get((COLOUR_NAMES[colours[lower]], COLOUR_NAMES[colours[upper]]))
            if beacon is None:
                continue
            # Distance from the bands' height, using the bands the image border does not cut.
            cut_up, cut_low = _cut(boxes[upper], shape)[0], _cut(boxes[lower], shape)[0]
            centre_u = (lo_u + hi_u) / 2
            if not cut_up and not cut_low:
                top_v, bottom_v, height = low[upper][1], high[lower][1], 2 * pitch.BEACON_BAND_HEIGHT
            elif not cut_low:
                top_v, bottom_v, height = low[lower][1], high[lower][1], pitch.BEACON_BAND_HEIGHT
            elif not cut_up:
                top_v, bottom_v, height = low[upper][1], high[upper][1], pitch.BEACON_BAND_HEIGHT
            else:
                continue
            ends = pose.unlevel(np.array([[centre_u, top_v - 0.5], [centre_u, bottom_v + 0.5]]))
            distance, bearing = _vertical_distance(pose, ends, height)
            distance += pitch.BEACON_RADIUS  # the segment is on the cylinder's near side; the beacon is its axis
            if not distance < config.max_distance:
                continue
            # Phase 2: alignment, equal widths and heights, and the width expected at that distance.
            factors = {
                "aligned": max(
                    0.0,
                    1.0
                    - abs((low[p][0] + high[p][0]) / 2 - (low[c][0] + high[c][0]) / 2)
                    / max(1.0, min(width_p, width_c)),
                ),
                "widths": min(width_p, width_c) / max(width_p, width_c, 1e-9),
                "gap": max(0.0, 1.0 - abs(gap) / max(2.0, 0.5 * max(h_up, h_low))),
            }
            if not (cut_up or cut_low):
                factors["heights"] = min(h_up, h_low) / max(h_up, h_low, 1e-9)
            if not _cut(boxes[p], shape)[1] and not _cut(boxes[c], shape)[1]:
                expected_width = 2 * pitch.BEACON_RADIUS * FOCAL / max(distance - pitch.BEACON_RADIUS, 1e-3)
                factors["size"] = size_factor(max(width_p, width_c) + 1.0, expected_width, config.size_tolerance)
            point = pose.position[:2] + distance * np.array([math.cos(bearing), math.sin(bearing)])  # from the camera
            out.append(
                LandmarkCandidate(
                    "beacon",
                    beacon.name,
                    (upper, lower),
                    point,
                    math.prod(factors.values()),
                    _box(boxes, (upper, lower)),
                    factors,
                )
            )
    return out


def goal_candidates(
    regions: Regions,
    levelled: Levelled,
    region: FieldRegion | None,
    pose: CameraPose,
    shape: tuple[int, int],
    used: set[int],
    config: ObjectConfig,
) -> list[LandmarkCandidate]:
    """Phases 1 and 2 for every yellow or sky-blue region not taken by a beacon."""
    wanted = np.flatnonzero(goal_coloured(regions.colour) & (regions.area >= config.goal_min_area)).tolist()
    wanted = [i for i in wanted if i not in used]
    if not wanted:
        return []
    low, high, boxes = levelled.low.tolist(), levelled.high.tolist(), regions.box.tolist()  # Python numbers
    out = []
    for i in wanted:
        colour = GOAL_COLOURS[int(regions.colour[i])]
        bottom, top = high[i][1], low[i][1]
        mid_u = (low[i][0] + high[i][0]) / 2
        cut_v, cut_u = _cut(boxes[i], shape)
        # Phase 1: the lower edge is on the field, and its ends project onto the ground.
        if not on_field(bottom, mid_u, region, config.goal_field_margin):
            continue
        # Python numbers from here (a few values each: numpy calls on them cost more than their work).
        corners = levelled.corners[i].tolist()
        left = min(corners, key=lambda c: c[0] - c[1])  # the first of equals, as numpy's argmin
        right = max(corners, key=lambda c: c[0] + c[1])
        # The lower left and right ends and the middle column's foot (the pixels' lower edges), its top.
        points = pose.unlevel(
            np.array([[left[0], left[1] + 0.5], [right[0], right[1] + 0.5], [mid_u, bottom + 0.5], [mid_u, top - 0.5]])
        )
        (x0, y0), (x1, y1), (foot_x, foot_y) = pose.ground_points(points[:3], 0.0, config.max_distance).tolist()
        if math.isnan(x0) or math.isnan(y0) or math.isnan(x1) or math.isnan(y1):
            continue
        ground = np.array([(x0 + x1) / 2, (y0 + y1) / 2])  # between the lower ends: about the goal's middle
        # Phase 2: the height expected at that distance (unless cut), the fill of the octagon, the aspect.
        factors: dict[str, float] = {}
        if not cut_v and not math.isnan(foot_x):
            # The height seen in the middle column against the distance of its foot, both from the camera.
            seen, _ = _vertical_distance(pose, points[[3, 2]], GOAL_TOP)
            far = math.hypot(foot_x - pose.position[0], foot_y - pose.position[1])
            factors["size"] = size_factor(seen, far, config.size_tolerance)
        width = high[i][0] - low[i][0] + 1.0
        height = bottom - top + 1.0
        post = width < POST_ASPECT * height and not cut_u  # a sliver at the image's side edge: as before
        if post or max(bottom - left[1], bottom - right[1]) > END_RISE * height:
            continue  # a post alone, or a post and the bar's end in the air: its feet are not the goal's middle
        u0, v0, u1, v1 = boxes[i]
        box_area = float((u1 - u0 + 1) * (v1 - v0 + 1))
        factors["fill"] = min(1.0, float(regions.area[i]) / box_area / 0.35)
        if cut_u:
            factors["cut"] = 0.7  # part of the goal is outside the image: its middle is a guess
        else:
            factors["aspect"] = min(1.0, width / height / 0.8)  # 0.84 m wide by 0.32 m high; less when oblique
        out.append(
            LandmarkCandidate("goal", colour, (i,), ground, math.prod(factors.values()), _box(boxes, (i,)), factors)
        )
    return out


def landmark_percepts(candidates: list[LandmarkCandidate], min_probability: float) -> list[Percept]:
    """Phase 3: the most probable candidate of each landmark reaching the threshold, as Percepts."""
    best: dict[str, LandmarkCandidate] = {}
    for c in candidates:
        if c.probability >= min_probability and (c.name not in best or c.probability > best[c.name].probability):
            best[c.name] = c
    percepts = []
    for c in best.values():
        distance, bearing = egocentric(c.point)
        position = pitch.GOAL_CENTRES[c.name] if c.kind == "goal" else _beacon_position(c.name)
        percepts.append(Percept(c.kind, c.name, distance, bearing, c.probability, position, c.box))
    return percepts


def _beacon_position(name: str) -> tuple[float, float]:
    beacon = next(b for b in pitch.BEACONS if b.name == name)
    return (beacon.x, beacon.y)
