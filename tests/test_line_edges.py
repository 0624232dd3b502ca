"""The line detector's edge points (player/vision/lines.py): the word-at-a-time skip gives what the pixel scan gives."""

from __future__ import annotations

import numpy as np
import pytest

from player.vision.colours import Colour
from player.vision.lines import edge_points

HEIGHT, WIDTH = 4, 16  # pixels; a multiple of 8 columns, so the 8-pixel word path is open to one-byte images
LINE_COLUMN = 10  # the white line's column
THRESHOLD = 10  # Roberts cross on Y, as LineConfig's


def scene(dtype: type) -> tuple[np.ndarray, np.ndarray]:
    """Carpet with a one pixel wide white line at LINE_COLUMN, unknown in columns 0-1; its YUV (Y bright on
    the line) and its classified image of `dtype`."""
    classified = np.full((HEIGHT, WIDTH), int(Colour.GREEN), dtype)
    classified[:, :2] = int(Colour.UNKNOWN)
    classified[:, LINE_COLUMN] = int(Colour.WHITE)
    yuv = np.full((HEIGHT, WIDTH, 3), 60, np.uint8)
    yuv[:, LINE_COLUMN, 0] = 220
    return yuv, classified


def points(yuv: np.ndarray, classified: np.ndarray) -> np.ndarray:
    out = np.zeros((64, 3))
    return out[: edge_points(yuv, classified, THRESHOLD, out)]


@pytest.mark.parametrize("dtype", [np.uint8, np.int8, np.int16, np.int32, np.int64, np.uint64])
def test_any_integer_classified_image_gives_the_pixel_scans_points(dtype):
    """A wider integer type holds one pixel a word: read as 8 pixels, the line's points were skipped (none)."""
    yuv, classified = scene(dtype)
    found = points(yuv, classified)
    assert len(found) > 0, "the white line's edges"
    assert set(found[:, 0]) == {LINE_COLUMN - 0.5, LINE_COLUMN + 0.5}, "the blocks either side of the line"
    by_pixel = points(yuv, np.asfortranarray(classified))  # not C-contiguous: pixel by pixel, whatever the type
    np.testing.assert_array_equal(found, by_pixel)
