"""Angle wrapping: the one definition of "the same angle, within one turn" that every package uses.

`wrap` and `wrap_period` are plain Python on floats, with nothing numba cannot compile, so that the localization
kernels compile them as they are (player/compiled_angles.py); `wrap_array` does the same for numpy arrays.
The interval is half-open: exactly +pi comes back as -pi. An angle already in it comes back unchanged, bit for
bit; one outside it is shifted by whole turns (which may round its last bit: math.remainder would not, but numba
cannot compile it). An infinite or NaN angle has no direction: NaN. Compiled by numba, whose floor is a 64-bit
integer, an angle beyond about 5.8e19 rad is not wrapped (no sensor or sum of steps comes near it).

The old copies differed at the ends: those built on math.remainder kept +pi as +pi, so a target exactly behind
(atan2(+0.0, -x) is exactly pi) is now turned to clockwise rather than counter-clockwise: a tie either way.

Editing this file: numba's cache keys a compiled kernel by its own file only, so the localization kernels that
inline these functions keep their old machine code until `.cache/numba` is removed (`rm -rf .cache/numba`).
"""

from __future__ import annotations

import math

import numpy as np

TAU = 2.0 * math.pi


def wrap_period(angle: float, period: float) -> float:
    """`angle` shifted by whole periods into [-period/2, period/2) (see the module docstring)."""
    half = 0.5 * period
    if -half <= angle < half:
        return angle
    if not math.isfinite(angle):
        return math.nan
    wrapped = angle - period * math.floor(angle / period + 0.5)
    if wrapped >= half:  # the shift rounds, and next to an end of the interval that may leave it one period out
        return wrapped - period
    if wrapped < -half:
        return wrapped + period
    return wrapped


def wrap(angle: float) -> float:
    """The angle (rad) in [-pi, pi)."""
    return wrap_period(angle, TAU)


def wrap_array(angles: np.ndarray) -> np.ndarray:
    """Each angle (rad) of `angles` in [-pi, pi), as `wrap` gives it."""
    with np.errstate(invalid="ignore"):  # an infinite angle gives NaN, as wrap's does, without a warning
        shifted = angles - TAU * np.floor(angles / TAU + 0.5)
    shifted = np.where(shifted >= math.pi, shifted - TAU, np.where(shifted < -math.pi, shifted + TAU, shifted))
    return np.where((-math.pi <= angles) & (angles < math.pi), angles, shifted)
