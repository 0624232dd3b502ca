"""Point-to-line matching of seen field lines against the field's straight lines (protocol.field.line_segments).

A seen line is a segment on the ground in the robot frame (LinePercept x0, y0, x1, y1). Put on the
field from a candidate pose, its two ends should lie on one of the field's segments; the mean of
their squared distances to the best-fitting segment is the line's error for that pose. These
numba kernels are the one place the three localizers (S-Loc, MCL, SRL) match lines.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from player.compiled_angles import wrap, wrap_period


@numba.njit(cache=True, inline="always")
def point_segment_d2(px: float, py: float, x0: float, y0: float, x1: float, y1: float) -> float:
    """Squared distance (m^2) from point (px, py) to the segment (x0, y0)-(x1, y1)."""
    dx, dy = x1 - x0, y1 - y0
    length2 = dx * dx + dy * dy
    t = ((px - x0) * dx + (py - y0) * dy) / length2 if length2 > 0.0 else 0.0
    t = min(1.0, max(0.0, t))
    ex, ey = px - (x0 + t * dx), py - (y0 + t * dy)
    return ex * ex + ey * ey


@numba.njit(cache=True)
def match_line(
    x: float, y: float, theta: float, line: np.ndarray, segments: np.ndarray
) -> tuple[int, float, float, float, float, float]:
    """Put the seen `line` (x0, y0, x1, y1 in the robot frame, ...) on the field from pose (x, y, theta).

    Returns the index of the best-fitting field segment, the mean squared distance (m^2) of the two
    ends to it, and the ends in the field frame (ax, ay, bx, by).
    """
    c, s = math.cos(theta), math.sin(theta)
    ax = x + c * line[0] - s * line[1]
    ay = y + s * line[0] + c * line[1]
    bx = x + c * line[2] - s * line[3]
    by = y + s * line[2] + c * line[3]
    best, best_e = -1, np.inf
    for k in range(segments.shape[0]):
        x0, y0, x1, y1 = segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]
        e = 0.5 * (point_segment_d2(ax, ay, x0, y0, x1, y1) + point_segment_d2(bx, by, x0, y0, x1, y1))
        if e < best_e:
            best, best_e = k, e
    return best, best_e, ax, ay, bx, by


@numba.njit(cache=True)
def line_correction(
    x: float, y: float, theta: float, line: np.ndarray, segments: np.ndarray
) -> tuple[float, float, float, float]:
    """The pose nearest (x, y, theta) that puts the seen `line` exactly on its best-fitting field segment.

    The heading turns the seen line parallel to the segment (the smaller of the two ways), then the
    position moves along the segment's normal only (a line says nothing about the position along it).
    Returns (x', y', theta', squared error before the correction in m^2).
    """
    k, e, ax, ay, bx, by = match_line(x, y, theta, line, segments)
    x0, y0, x1, y1 = segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]
    seen = math.atan2(by - ay, bx - ax)
    want = math.atan2(y1 - y0, x1 - x0)
    turn = wrap_period(want - seen, math.pi)  # lines have no direction: within +/- pi/2
    th = theta + turn
    c, s = math.cos(th), math.sin(th)
    mx, my = 0.5 * (line[0] + line[2]), 0.5 * (line[1] + line[3])  # the seen midpoint, robot frame
    fx, fy = x + c * mx - s * my, y + s * mx + c * my
    length = math.hypot(x1 - x0, y1 - y0)
    nx, ny = -(y1 - y0) / length, (x1 - x0) / length
    offset = (fx - x0) * nx + (fy - y0) * ny
    return x - offset * nx, y - offset * ny, wrap(th), e
