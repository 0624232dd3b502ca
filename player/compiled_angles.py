"""protocol.angles' wraps compiled by numba, for the localization and motion kernels (a kernel calls only
compiled functions).

Python code calls protocol.angles directly: a numba dispatcher costs more per call than the arithmetic.
"""

from __future__ import annotations

import numba

from protocol import angles

wrap_period = numba.njit(cache=True, inline="always")(angles.wrap_period)


@numba.njit(cache=True, inline="always")
def wrap(angle: float) -> float:
    """The angle (rad) in [-pi, pi): protocol.angles.wrap, whose Python body calls the Python wrap_period."""
    return wrap_period(angle, angles.TAU)
