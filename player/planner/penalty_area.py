"""The illegal-defender area (RULES-2006.md): a field player never walks with both front legs into its own penalty
area, so its walk targets are kept a margin outside it, judged from its own pose estimate.

Our field frame: our goal line at x = -FIELD_LENGTH / 2, the area PENALTY_BOX_DEPTH deep and PENALTY_BOX_WIDTH
wide (protocol.field). The margin covers the front shoulders' reach ahead of the body centre and the estimate's
error. A target kept out is not enough from beside the area (between its side and the goal line): the straight way
to a place in front of it runs through it, so the walk goes by the area's corner first (`way_round`).
"""

from __future__ import annotations

import math

from protocol import field

AREA_FRONT = -field.FIELD_LENGTH / 2 + field.PENALTY_BOX_DEPTH  # m, field x of the area's front line
AREA_HALF_WIDTH = field.PENALTY_BOX_WIDTH / 2  # m
CLEAR = 0.1  # m: a way round aims this far beyond the grown area's corner (or edge): passed, not crept up to


def in_own_area(x: float, y: float, margin: float) -> bool:
    """Whether the field point (x, y) lies in our penalty area grown by `margin` m."""
    return x < AREA_FRONT + margin and abs(y) < AREA_HALF_WIDTH + margin


def keep_out(x: float, y: float, margin: float) -> tuple[float, float]:
    """The field point (x, y), or if it lies in our area grown by `margin` m the point level with it on that grown
    area's front line: the straight way there from the field never crosses the area (a point beside it, at the
    goal line, could be reached only across a corner)."""
    if not in_own_area(x, y, margin):
        return x, y
    return AREA_FRONT + margin, y


def crosses(start: tuple[float, float], end: tuple[float, float], margin: float) -> bool:
    """Whether the straight way from field point `start` to `end` passes through our area grown by `margin` m
    (a clip of the segment against the area's front line and sides, the goal line side being open)."""
    front, half = AREA_FRONT + margin, AREA_HALF_WIDTH + margin
    dx, dy = end[0] - start[0], end[1] - start[1]
    lo, hi = 0.0, 1.0  # the part of the segment inside: each side of the area as p t < q
    for p, q in ((dx, front - start[0]), (dy, half - start[1]), (-dy, half + start[1])):
        if p == 0.0:
            if q <= 0.0:
                return False  # parallel to that side and outside it
        elif p > 0.0:
            hi = min(hi, q / p)
        else:
            lo = max(lo, q / p)
    return lo < hi


def way_round(here: tuple[float, float], target: tuple[float, float], margin: float) -> tuple[float, float]:
    """The field point to walk to now from `here` on the way to `target` (kept out already, `keep_out`): the target,
    unless the straight way crosses our area grown by `margin` m. Then from inside the grown area the nearest way
    out of it (its front line or its side, level with us); from beside the area (nearer our goal line than its front)
    the grown area's front corner on our side; from in front of it the corner on the target's side (each CLEAR
    beyond). A robot beside
    the area walked straight across its side to a place in front of it: an illegal-defender call in a match."""
    if not crosses(here, target, margin):
        return target
    x, y = here
    front, half = AREA_FRONT + margin, AREA_HALF_WIDTH + margin
    if in_own_area(x, y, margin):
        if target[0] >= front:  # kept out onto the front line (keep_out): the straight way leaves by it, no jitter
            return target
        return (front + CLEAR, y) if front - x <= half - abs(y) else (x, math.copysign(half + CLEAR, y))
    side = y if x < front else target[1]
    return front + CLEAR, math.copysign(half + CLEAR, side)
