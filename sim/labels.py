"""Ground-truth pixel classes of the simulated camera, and the map from PyBullet's segmentation to them.

PyBullet's segmentation mask (flag ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX) holds, per pixel,
`body + ((link + 1) << 24)`, or -1 where no body was drawn. `LabelMap` turns it into a uint8
image of `Label` values, the same size, for judging vision against the truth.
"""

from __future__ import annotations

from enum import IntEnum

import numba
import numpy as np

from protocol import field


class Label(IntEnum):
    """One class of object a camera pixel can show (uint8 values of the label image)."""

    UNKNOWN = 0  # background: nothing of the field was drawn there
    FIELD = 1  # green carpet
    LINE = 2  # white field lines
    BALL = 3
    GOAL_YELLOW = 4
    GOAL_SKYBLUE = 5
    BEACON_PINK = 6
    BEACON_YELLOW = 7
    BEACON_SKYBLUE = 8
    BEACON_WHITE = 9  # the beacons' white bottom band (and the pole below it)
    ROBOT = 10  # any robot, including the camera's own body (its shell, legs, head)
    ROBOT_RED = 11  # a red uniform's patches (sim.robot.UNIFORMS)
    ROBOT_BLUE = 12  # a blue uniform's patches


#: The label of each uniform colour (sim.robot.UNIFORMS' keys).
UNIFORM_LABELS: dict[str, Label] = {"red": Label.ROBOT_RED, "blue": Label.ROBOT_BLUE}


#: The beacon band label of each colour name of protocol.field.
BEACON_BAND_LABELS: dict[str, Label] = {
    field.PINK: Label.BEACON_PINK,
    field.YELLOW: Label.BEACON_YELLOW,
    field.SKYBLUE: Label.BEACON_SKYBLUE,
    field.WHITE: Label.BEACON_WHITE,
}

#: The goal label of each goal colour name of protocol.field.
GOAL_LABELS: dict[str, Label] = {field.YELLOW: Label.GOAL_YELLOW, field.SKYBLUE: Label.GOAL_SKYBLUE}

_OBJECT_MASK = (1 << 24) - 1  # low 24 bits of a segmentation value: the body id
_UNKNOWN = np.uint8(Label.UNKNOWN)  # (compiled code cannot mix an IntEnum and uint8)


@numba.njit(cache=True, nogil=True)
def _body_labels(seg: np.ndarray, lut: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """out = the label of each segmentation value's body (lut[body]); UNKNOWN where none was drawn or unknown."""
    for i in range(seg.size):
        body = seg[i] & _OBJECT_MASK
        out[i] = lut[body] if seg[i] >= 0 and body < lut.size else _UNKNOWN


@numba.njit(cache=True, nogil=True)
def _link_labels(seg: np.ndarray, lut: np.ndarray, links: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """_body_labels, then links[body, link + 1] where that link has a label of its own (non-zero)."""
    for i in range(seg.size):
        value = seg[i]
        if value < 0:
            out[i] = _UNKNOWN
            continue
        body, column = value & _OBJECT_MASK, value >> 24
        own = links[body, column] if body < links.shape[0] and column < links.shape[1] else _UNKNOWN
        if own != _UNKNOWN:
            out[i] = own
        else:
            out[i] = lut[body] if body < lut.size else _UNKNOWN


class LabelMap:
    """Which label each PyBullet body (or one link of it) shows; converts segmentation masks.

    A whole body gets a label with `add(body, label)`; one link of it, overriding the body's
    label, with `add(body, label, link)`. Bodies never added read as UNKNOWN.
    """

    def __init__(self) -> None:
        self._bodies: dict[int, Label] = {}
        self._links: dict[tuple[int, int], Label] = {}
        self._lut = np.zeros(1, dtype=np.uint8)
        self._link_lut = np.zeros((0, 0), dtype=np.uint8)  # [body, link + 1]: a link's own label, 0: the body's

    def add(self, body: int, label: Label, link: int | None = None) -> None:
        """Label body `body` (all its links), or only its link `link` (-1 is the base)."""
        if body < 0:
            raise ValueError(f"LabelMap.add: body id must be >= 0, got {body}")
        if link is None:
            self._bodies[body] = label
            size = max(len(self._lut), body + 1)
            lut = np.zeros(size, dtype=np.uint8)
            lut[: len(self._lut)] = self._lut
            lut[body] = label
            self._lut = lut
        else:
            if link < -1 or label == Label.UNKNOWN:
                raise ValueError(
                    f"LabelMap.add: a link's own label must not be UNKNOWN, link >= -1 (body {body}, link {link})"
                )
            self._links[(body, link)] = label
            rows = max(self._link_lut.shape[0], body + 1)
            columns = max(self._link_lut.shape[1], link + 2)
            lut = np.zeros((rows, columns), dtype=np.uint8)
            lut[: self._link_lut.shape[0], : self._link_lut.shape[1]] = self._link_lut
            lut[body, link + 1] = label
            self._link_lut = lut

    def label_of(self, body: int, link: int = -1) -> Label:
        """The label of one link of one body."""
        return self._links.get((body, link), self._bodies.get(body, Label.UNKNOWN))

    def convert(self, segmentation: np.ndarray) -> np.ndarray:
        """A uint8 label image (same shape) from a PyBullet segmentation mask (int32)."""
        seg = np.ascontiguousarray(segmentation, dtype=np.int32)
        labels = np.empty(seg.shape, np.uint8)
        if self._links:
            _link_labels(seg.reshape(-1), self._lut, self._link_lut, labels.reshape(-1))
        else:
            _body_labels(seg.reshape(-1), self._lut, labels.reshape(-1))
        return labels
