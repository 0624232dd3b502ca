"""Camera image conversions for display: the station's monitors and the Foxglove channels (player.foxglove) alike."""

from __future__ import annotations

import cv2
import numpy as np

from player.vision.colours import DISPLAY_RGB, NUM_COLOURS, Colour

DISPLAY_LUT = np.array([DISPLAY_RGB[Colour(c)] for c in range(NUM_COLOURS)], np.uint8)  # class -> RGB


def yuv_to_rgb(image: np.ndarray) -> np.ndarray:
    """An H x W x 3 uint8 YUV image (Y, U = Cb, V = Cr, BT.601, as the Body delivers it) as RGB."""
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"expected an H x W x 3 uint8 YUV image, got {image.shape} {image.dtype}")
    return cv2.cvtColor(image, cv2.COLOR_YUV2RGB)


def classified_rgb(colours: np.ndarray, scale: int = 1) -> np.ndarray:
    """An H x W Colour image drawn in DISPLAY_RGB (H*scale x W*scale x 3 uint8), pixels kept sharp."""
    rgb = np.take(DISPLAY_LUT, colours, axis=0)  # as DISPLAY_LUT[colours], 5x faster (measured)
    if scale != 1:
        rgb = cv2.resize(rgb, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    return rgb
