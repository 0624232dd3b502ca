"""The observation model of the particle filters (MCL and SRL): how likely a pose makes what was seen.

One place, used by both. For every landmark seen at (distance d, bearing b) and every pose, the
expected distance and bearing from that pose give a Gaussian likelihood g, with a distance error
that grows with the distance; a percept of confidence c counts as c g + (1 - c) (it may be false),
scaled so that no observation can rule a pose out entirely (`outlier`): the same floor S-Loc has.
A seen line contributes the Gaussian of its ends' mean squared distance to the best-fitting field
segment (player.localization.lines). The likelihood of a pose is the product over observations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from player.compiled_angles import wrap
from player.config_file import check, number
from player.localization.lines import match_line


@dataclass(frozen=True)
class ObservationParams:
    """The [observation] table of player/config/mcl.toml."""

    distance_sigma: float = number(0.10, 0.001, 10.0, "m")  # distance error at 0 m
    distance_sigma_per_metre: float = number(0.10, 0.0, 10.0, "m/m")  # its growth with the distance
    bearing_sigma: float = number(0.08, 0.001, math.pi, "rad")
    line_sigma: float = number(0.10, 0.001, 10.0, "m")  # a seen line's ends off the field line
    outlier: float = number(0.05, 0.0, 1.0, "1")  # the least a single observation multiplies a likelihood by

    def __post_init__(self) -> None:
        check(self)

    def vector(self) -> np.ndarray:
        """The parameters as the kernel takes them."""
        return np.array([self.distance_sigma, self.distance_sigma_per_metre, self.bearing_sigma,
                         self.line_sigma, self.outlier])


@numba.njit(cache=True, nogil=True)
def likelihoods(
    px: np.ndarray,
    py: np.ndarray,
    pth: np.ndarray,
    landmarks: np.ndarray,
    lines: np.ndarray,
    segments: np.ndarray,
    params: np.ndarray,
    out: np.ndarray,
) -> None:
    """out[i] = likelihood of pose i (px, py, pth) given the landmark rows and line rows (see module docstring)."""
    sd0, sdk, sb, sl, floor = params[0], params[1], params[2], params[3], params[4]
    keep = 1.0 - floor
    for i in range(px.shape[0]):
        x, y, th = px[i], py[i], pth[i]
        w = 1.0
        for j in range(landmarks.shape[0]):
            dx, dy = landmarks[j, 0] - x, landmarks[j, 1] - y
            d_seen = landmarks[j, 2]
            ed = (math.sqrt(dx * dx + dy * dy) - d_seen) / (sd0 + sdk * d_seen)
            eb = wrap(math.atan2(dy, dx) - th - landmarks[j, 3]) / sb
            c = keep * landmarks[j, 4]
            w *= (1.0 - c) + c * math.exp(-0.5 * (ed * ed + eb * eb))
        for k in range(lines.shape[0]):
            e2 = match_line(x, y, th, lines[k], segments)[1]
            c = keep * lines[k, 4]
            w *= (1.0 - c) + c * math.exp(-0.5 * e2 / (sl * sl))
        out[i] = w
