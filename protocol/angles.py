"""Angle wrapping: the one definition of "the same angle, within one turn" that every package uses.

`wrap` and `wrap_period` are plain Python on floats with nothing but `math.floor`, so that numba can compile
them into its kernels as they are (player/localization/angles.py does); `wrap_array` is the same for numpy
arrays. All three are half-open: an angle of exactly +pi comes back as -pi. Within the interval an angle comes
back unchanged; outside it, the shift by whole turns may round the last bit (math.remainder would not, but
numba cannot compile it).
"""

from __future__ import annotations

import math

import numpy as np

TAU = 2.0 * math.pi


def wrap_period(angle: float, period: float) -> float:
    """`angle` shifted by whole periods into [-period/2, period/2)."""
    return angle - period * math.floor(angle / period + 0.5)


def wrap(angle: float) -> float:
    """The angle (rad) in [-pi, pi)."""
    # wrap_period(angle, TAU) written out: a numba kernel can only call what numba compiled, and this is compiled alone
    return angle - TAU * math.floor(angle / TAU + 0.5)


def wrap_array(angles: np.ndarray) -> np.ndarray:
    """Each angle (rad) of `angles` in [-pi, pi), as `wrap` does for one."""
    return angles - TAU * np.floor(angles / TAU + 0.5)
