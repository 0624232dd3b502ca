"""Swing loci: the path of a paw through the air from lift-off to touch-down (report Sec. 6.3.1).

A locus is given in a normalised plane: `u` runs along the step from -1 (lift-off, rear end of the
stance chord) to +1 (touch-down, front end), `z` is the height above the ground (m). The walk engine
scales `u` by half the step's chord, so the shape follows the step's size and direction.

- rectangular: straight up to `height`, across, straight down;
- trapezoidal: up and forward to the top side (half as long as the chord), across, down and forward;
- half_ellipse: the upper half of the ellipse through both chord ends, `height` high;
- hermite: the report's proposal, an ellipse "cut from below": its centre `dh` above the ground and
  its vertical semi-axis `height`, so the ground cuts it below the middle and the paw swings a little
  beyond the touch-down point and comes back down onto it, moving backwards as it lands (Fig. 6.7).
  It is drawn as cubic Hermite segments through five points of that ellipse with its tangents there.

Every function maps the swing progress s in [0, 1] (at constant rate in time) to (u, z).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache

LOCI = ("rectangular", "trapezoidal", "half_ellipse", "hermite")

#: Fractions of the swing time spent on the rectangle's and trapezoid's rising and falling sides.
SIDE_TIME = 0.25
#: The trapezoid's top side as a fraction of its base (the chord).
TRAPEZOID_TOP = 0.5


def cut_ellipse(height: float, dh: float) -> tuple[float, float]:
    """Semi-axes (a in chord halves, b in m) of the ellipse centred `dh` above the ground, `height` high,
    that crosses the ground at u = -1 and u = +1."""
    ratio = dh / height
    return 1.0 / math.sqrt(1.0 - ratio * ratio), height


def ellipse_point(height: float, dh: float, theta: float) -> tuple[float, float]:
    """The cut ellipse at angle `theta` (rad; lift-off at -asin(dh/height), apex at pi/2)."""
    a, b = cut_ellipse(height, dh)
    return -a * math.cos(theta), dh + b * math.sin(theta)


def _ellipse_tangent(height: float, dh: float, theta: float) -> tuple[float, float]:
    a, b = cut_ellipse(height, dh)
    return a * math.sin(theta), b * math.cos(theta)


def hermite_knots(height: float, dh: float) -> list[float]:
    """Ellipse angles (rad) of the Hermite segments' ends: lift-off, rear, apex, front, touch-down."""
    start = -math.asin(dh / height)
    knots = [start, 0.0, math.pi / 2, math.pi, math.pi - start]
    return [k for i, k in enumerate(knots) if i == 0 or k - knots[i - 1] > 1e-12]  # dh = 0: no end segments


def hermite(s: float, height: float, dh: float) -> tuple[float, float]:
    """The cut-ellipse locus as cubic Hermite segments, at swing progress `s` (uniform in ellipse angle)."""
    knots, ends = _hermite_segments(height, dh)
    theta = knots[0] + _clip01(s) * (knots[-1] - knots[0])
    i = 0  # the segment theta is in: the first whose end lies beyond it, else the last
    while i < len(knots) - 2 and not theta < knots[i + 1]:  # (NaN: the last, as before)
        i += 1
    t0, t1 = knots[i], knots[i + 1]
    span = t1 - t0
    t = (theta - t0) / span
    p0, p1, m0, m1 = ends[i]
    t2, t3 = t**2, t**3  # each power once (the walk calls this ~9 times a camera frame)
    h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + t, -2 * t3 + 3 * t2, t3 - t2
    return (
        h00 * p0[0] + h10 * span * m0[0] + h01 * p1[0] + h11 * span * m1[0],
        h00 * p0[1] + h10 * span * m0[1] + h01 * p1[1] + h11 * span * m1[1],
    )


Point = tuple[float, float]


@lru_cache(maxsize=64)  # a walk has two loci (front, hind) until its parameters change
def _hermite_segments(height: float, dh: float) -> tuple[list[float], list[tuple[Point, Point, Point, Point]]]:
    """The knots and, per segment, its end points and the tangents there (p0, p1, m0, m1)."""
    knots = hermite_knots(height, dh)
    point, tangent = ellipse_point, _ellipse_tangent
    ends = [
        (point(height, dh, t0), point(height, dh, t1), tangent(height, dh, t0), tangent(height, dh, t1))
        for t0, t1 in zip(knots, knots[1:])
    ]
    return knots, ends


def rectangular(s: float, height: float, dh: float = 0.0) -> tuple[float, float]:
    """Up, across, down."""
    s = _clip01(s)
    if s < SIDE_TIME:
        return -1.0, height * s / SIDE_TIME
    if s > 1.0 - SIDE_TIME:
        return 1.0, height * (1.0 - s) / SIDE_TIME
    return -1.0 + 2.0 * (s - SIDE_TIME) / (1.0 - 2 * SIDE_TIME), height


def trapezoidal(s: float, height: float, dh: float = 0.0) -> tuple[float, float]:
    """Up and forward, across, down and forward."""
    s = _clip01(s)
    if s < SIDE_TIME:
        f = s / SIDE_TIME
        return -1.0 + f * (1.0 - TRAPEZOID_TOP), height * f
    if s > 1.0 - SIDE_TIME:
        f = (1.0 - s) / SIDE_TIME
        return 1.0 - f * (1.0 - TRAPEZOID_TOP), height * f
    return TRAPEZOID_TOP * (-1.0 + 2.0 * (s - SIDE_TIME) / (1.0 - 2 * SIDE_TIME)), height


def half_ellipse(s: float, height: float, dh: float = 0.0) -> tuple[float, float]:
    """The upper half of the ellipse with the chord as its major axis."""
    angle = math.pi * _clip01(s)
    return -math.cos(angle), height * math.sin(angle)


_SHAPES: dict[str, Callable[[float, float, float], tuple[float, float]]] = {
    "rectangular": rectangular,
    "trapezoidal": trapezoidal,
    "half_ellipse": half_ellipse,
    "hermite": hermite,
}


def locus(name: str) -> Callable[[float, float, float], tuple[float, float]]:
    """The locus function `f(s, height, dh) -> (u, z)` called `name`; ValueError naming the choices otherwise."""
    try:
        return _SHAPES[name]
    except KeyError:
        raise ValueError(f"no locus named {name!r}; loci: {', '.join(LOCI)}") from None


def _clip01(s: float) -> float:
    return 0.0 if s < 0.0 else 1.0 if s > 1.0 else s
