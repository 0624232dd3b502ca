"""What a localizer sees in one frame, as arrays: landmark observations and seen lines.

Landmarks come from vision's Percepts (raw) or from My Environment's estimates; either way each
row is (X, Y, distance, bearing, confidence): where the landmark stands in the field frame, and
how it was seen from the robot (m, m, m, rad, 0..1). Objects that are no landmark (the ball) or
that the map does not know are left out. Lines are rows of (x0, y0, x1, y1, confidence), robot frame.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from player.localization.landmarks import LandmarkMap
from protocol.messages import Environment, EnvironmentObject, LinePercepts, Percept, Percepts

LANDMARK_COLUMNS = 5  # X, Y, distance, bearing, confidence
LINE_COLUMNS = 5  # x0, y0, x1, y1, confidence
NO_LINES = np.zeros((0, LINE_COLUMNS))


class ObservationBuilder:
    """Fills reusable arrays from percepts (few objects a frame: a Python loop into a buffer is cheapest)."""

    def __init__(self, landmarks: LandmarkMap, capacity: int = 32) -> None:
        self.landmarks = landmarks
        self._buffer = np.zeros((capacity, LANDMARK_COLUMNS))
        self._lines = np.zeros((capacity, LINE_COLUMNS))
        self._positions = [(m.x, m.y) for m in landmarks.landmarks]

    def landmark_rows(self, objects: Iterable[Percept | EnvironmentObject]) -> np.ndarray:
        """An N x 5 view of this builder's buffer (valid until the next call) with the landmarks among `objects`."""
        buf, n = self._buffer, 0
        find, positions = self.landmarks.find, self._positions
        for o in objects:
            i = find(o.kind, o.name)
            if i < 0 or not (o.distance >= 0.0 and math.isfinite(o.distance) and math.isfinite(o.bearing)
                             and 0.0 <= o.confidence <= 1.0):
                continue  # no landmark, or values no localizer can use (NaN would poison the estimate)
            if n == buf.shape[0]:
                buf = self._buffer = np.concatenate([buf, np.zeros_like(buf)])
            x, y = positions[i]
            row = buf[n]
            row[0], row[1], row[2], row[3], row[4] = x, y, o.distance, o.bearing, o.confidence
            n += 1
        return buf[:n]

    def from_percepts(self, percepts: Percepts | None) -> np.ndarray:
        """Landmark rows from vision's percepts (None: none seen)."""
        return self.landmark_rows(percepts.objects if percepts is not None else ())

    def from_environment(self, environment: Environment | None) -> np.ndarray:
        """Landmark rows from My Environment's available estimates (None: none)."""
        return self.landmark_rows(environment.objects if environment is not None else ())

    def lines(self, lines: LinePercepts | None) -> np.ndarray:
        """line_rows into this builder's line buffer (valid until the next call)."""
        return line_rows(lines, self._lines)


def line_rows(lines: LinePercepts | None, out: np.ndarray | None = None) -> np.ndarray:
    """An M x 5 array of the seen lines (robot frame; those with non-finite values, no length or a confidence
    outside 0..1 left out), in `out` if it is large enough (a view of it, valid until its next use)."""
    if lines is None or not lines.lines:
        return NO_LINES
    n = len(lines.lines)
    buf = out if out is not None and out.shape[0] >= n else np.empty((n, LINE_COLUMNS))
    m = 0
    isfinite = math.isfinite
    for s in lines.lines:
        x0, y0, x1, y1, c = s.x0, s.y0, s.x1, s.y1, s.confidence
        if not (isfinite(x0) and isfinite(y0) and isfinite(x1) and isfinite(y1) and 0.0 <= c <= 1.0):
            continue
        if x0 == x1 and y0 == y1:
            continue
        row = buf[m]
        row[0], row[1], row[2], row[3], row[4] = x0, y0, x1, y1, c
        m += 1
    return buf[:m]
