"""Marks drawn on the 3D field from a robot's beliefs: rings on the carpet, and egocentric objects placed on the
field from a pose (the Localization view and the match station's ball beliefs share them)."""

from __future__ import annotations

import math

import numpy as np

RING_SEGMENTS = 48  # straight pieces a ring is drawn with


def ring_segments(radius: float, z: float, segments: int = RING_SEGMENTS) -> np.ndarray:
    """A ring of `radius` m at height `z` m round the origin, as viser line segments (segments x 2 x 3, float32)."""
    a = np.linspace(0.0, 2 * math.pi, segments + 1)
    ring = np.stack([radius * np.cos(a), radius * np.sin(a), np.full_like(a, z)], axis=1)
    return np.stack([ring[:-1], ring[1:]], axis=1).astype(np.float32)


def object_on_field(x: float, y: float, theta: float, distance: float, bearing: float) -> tuple[float, float]:
    """Where an object seen `distance` m away at `bearing` rad (counter-clockwise from forward) by a robot at
    (`x`, `y`) m facing `theta` rad is on the field (m)."""
    heading = theta + bearing
    return x + distance * math.cos(heading), y + distance * math.sin(heading)
