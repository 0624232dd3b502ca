"""The illegal-defender area (RULES-2006.md): a field player never walks with both front legs into its own penalty
area, so its walk targets are kept a margin outside it, judged from its own pose estimate.

Our field frame: our goal line at x = -FIELD_LENGTH / 2, the area PENALTY_BOX_DEPTH deep and PENALTY_BOX_WIDTH
wide (protocol.field). The margin covers the front shoulders' reach ahead of the body centre and the estimate's
error.
"""

from __future__ import annotations

from protocol import field

AREA_FRONT = -field.FIELD_LENGTH / 2 + field.PENALTY_BOX_DEPTH  # m, field x of the area's front line
AREA_HALF_WIDTH = field.PENALTY_BOX_WIDTH / 2  # m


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
