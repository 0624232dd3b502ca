"""Training samples from label images a user paints in any editor (PNG masks).

Convention: for a camera image `frame.png` (the camera frame as RGB, as the station shows it), a
mask `frame.mask.png` of the same size is painted with the monitor colours of
player.vision.colours.DISPLAY_RGB, exactly (no anti-aliasing):

    green (30, 140, 40)    white (245, 245, 245)   orange (255, 130, 0)
    yellow (240, 220, 0)   sky-blue (60, 170, 240)  pink (255, 90, 200)
    red (200, 0, 20)       blue (20, 40, 200)       (the uniforms)

Every pixel painted in one of these colours is a sample of that class; any other colour, the
UNKNOWN monitor colour (40, 40, 40) included, and any pixel with alpha 0, is ignored, so a user
paints only what they are sure of over a transparent or black layer. The image is turned into
YUV by OpenCV's RGB -> YUV (BT.601, full range), as the simulated camera does.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from player.vision.colours import DISPLAY_RGB, Colour
from player.vision.grnn import ColourSamples

MASK_SUFFIX = ".mask.png"  # frame.png -> frame.mask.png


class MaskError(ValueError):
    """A mask or its image cannot be used; the message names the file."""


def _read_png(path: Path, what: str) -> np.ndarray:
    """An image file as RGB or RGBA uint8 (OpenCV reads BGR)."""
    if not path.is_file():
        raise MaskError(f"{what} {path}: no such file")
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise MaskError(f"{what} {path}: not an image OpenCV can read")
    if image.dtype != np.uint8:
        raise MaskError(f"{what} {path}: expected 8 bits per channel, got {image.dtype}")
    if image.ndim == 2:
        image = cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)
    elif image.shape[2] == 4:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2RGBA)
    else:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    return image


def mask_colours(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Colour image uint8, painted bool) of an RGB or RGBA mask: where a pixel is exactly a class's DISPLAY_RGB."""
    rgb = mask[..., :3]
    opaque = mask[..., 3] > 0 if mask.shape[-1] == 4 else np.ones(mask.shape[:2], bool)
    colours = np.zeros(mask.shape[:2], np.uint8)
    painted = np.zeros(mask.shape[:2], bool)
    for colour, display in DISPLAY_RGB.items():
        if colour == Colour.UNKNOWN:
            continue
        hit = np.all(rgb == np.array(display, np.uint8), axis=-1) & opaque
        colours[hit] = int(colour)
        painted |= hit
    return colours, painted


def samples_from_mask(image_rgb: np.ndarray, mask: np.ndarray, source: str = "mask") -> ColourSamples:
    """The samples of one RGB camera image (H x W x 3) and its painted mask (H x W x 3 or 4)."""
    if image_rgb.shape[:2] != mask.shape[:2]:
        (h, w), (mh, mw) = image_rgb.shape[:2], mask.shape[:2]
        raise MaskError(f"{source}: mask is {mw} x {mh} pixels but its image is {w} x {h}: they must be the same size")
    colours, painted = mask_colours(mask)
    yuv = cv2.cvtColor(np.ascontiguousarray(image_rgb[..., :3]), cv2.COLOR_RGB2YUV)
    return ColourSamples.from_image(yuv, colours, painted)


def mask_path(image: str | Path) -> Path:
    """The mask file of a camera image file: frame.png -> frame.mask.png."""
    image = Path(image)
    return image.with_name(image.stem + MASK_SUFFIX)


def samples_from_files(image: str | Path, mask: str | Path | None = None) -> ColourSamples:
    """The samples of an image PNG and its mask PNG (default: the image's name with .mask.png)."""
    image = Path(image)
    mask = mask_path(image) if mask is None else Path(mask)
    rgb = _read_png(image, "image")
    painted = _read_png(mask, "mask")
    return samples_from_mask(rgb[..., :3], painted, source=f"mask {mask} for image {image}")
