"""The head camera: TinyRenderer image from the head's pose, YUV, radial colour distortion, noise, labels.

The ERS-7's camera (protocol.robot.CAMERA_*): 208 x 160 pixels, 56.9 x 45.2 degrees, 30 Hz, YUV.
Its images grow darker and bluish towards the corners (report 3.1); `radial_distortion` models
that as a per-pixel gain and offset on Y, U and V that grow with the squared distance from the
centre. Sensor noise is Gaussian, per pixel and channel, from a seeded generator.
"""

from __future__ import annotations

import math

import cv2
import numba
import numpy as np
from pybullet_utils.bullet_client import BulletClient

from protocol import robot as spec
from sim.labels import LabelMap

NEAR = 0.01  # m, near clipping plane
FAR = 12.0  # m, far clipping plane (beyond the field's diagonal)
BACKGROUND_RGB = (96, 92, 88)  # RGB 0..255, the hall beyond the carpet (TinyRenderer clears to white)
LIGHT_DIRECTION = (0.3, 0.2, 1.0)  # towards the light, world frame
LIGHT_AMBIENT = 0.65  # TinyRenderer's lighting coefficients
LIGHT_DIFFUSE = 0.35
LIGHT_SPECULAR = 0.0

# Radial distortion at strength 1, at the image corners (squared normalised radius 1).
VIGNETTE_Y = 0.35  # fraction of Y lost
VIGNETTE_CHROMA = 0.25  # fraction of U and V saturation lost
TINT_U = 10.0  # levels added to U (bluer)
TINT_V = -4.0  # levels added to V (less red)


def radial_distortion(width: int, height: int, strength: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel gain and offset (float32, height x width x 3) with distorted = yuv * gain + offset."""
    ys, xs = np.mgrid[0:height, 0:width].astype(np.float32)
    cx, cy = (width - 1) / 2, (height - 1) / 2
    r2 = ((xs - cx) ** 2 + (ys - cy) ** 2) / (cx * cx + cy * cy)  # 0 at the centre, 1 at the corners
    f = strength * r2
    gain = np.stack([1 - VIGNETTE_Y * f, 1 - VIGNETTE_CHROMA * f, 1 - VIGNETTE_CHROMA * f], axis=-1)
    gain = np.clip(gain, 0.0, None)
    chroma_shift = 128.0 * (1.0 - gain[..., 1])  # keeps a grey pixel grey as saturation drops
    offset = np.stack([np.zeros_like(f), chroma_shift + TINT_U * f, chroma_shift + TINT_V * f], axis=-1)
    return gain.astype(np.float32), offset.astype(np.float32)


def gaussian_table(levels: int = 256) -> np.ndarray:
    """Standard normal quantiles at the centres of `levels` equal-probability bins, rescaled to unit variance.

    Uniform random bytes looked up in this table are a cheap Gaussian noise source (within +-2.9 sigma).
    """
    from statistics import NormalDist

    table = np.array([NormalDist().inv_cdf((i + 0.5) / levels) for i in range(levels)])
    return (table / table.std()).astype(np.float32)


@numba.njit(cache=True, nogil=True)
def _sensor_kernel(  # pragma: no cover - compiled
    yuv: np.ndarray, gain: np.ndarray, offset: np.ndarray, noise: np.ndarray, table: np.ndarray, out: np.ndarray
) -> None:
    """out = clip(round(yuv * gain + offset + table[noise])), element by element (all C-contiguous, same size)."""
    y, g, o, n, r = yuv.ravel(), gain.ravel(), offset.ravel(), noise.ravel(), out.ravel()
    for i in range(y.size):
        v = np.float32(y[i]) * g[i] + o[i] + table[n[i]] + np.float32(0.5)
        r[i] = np.uint8(min(max(v, np.float32(0.0)), np.float32(255.0)))  # (min and max: no branch, faster)


@numba.njit(cache=True, nogil=True)
def _drawn_rgb(rgba: np.ndarray, seg: np.ndarray, background: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """out (H x W x 3) = rgba's RGB where a body was drawn (seg >= 0), else the background colour."""
    height, width = seg.shape
    for v in range(height):
        for u in range(width):
            source = rgba[v, u] if seg[v, u] >= 0 else background
            out[v, u, 0], out[v, u, 1], out[v, u, 2] = source[0], source[1], source[2]


def rgb_to_yuv(rgb: np.ndarray) -> np.ndarray:
    """YUV (uint8, full range, U and V centred on 128) of an RGB uint8 image, with OpenCV."""
    return cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2YUV)


def view_matrix(eye: np.ndarray, rotation: np.ndarray) -> tuple[float, ...]:
    """OpenGL view matrix (column-major, 16 values) of a camera at `eye` looking along rotation's x axis, z up."""
    forward, left, up = rotation[:, 0], rotation[:, 1], rotation[:, 2]
    right = -left
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, up, -forward
    m[:3, 3] = -m[:3, :3] @ eye
    return tuple(m.T.reshape(-1))


class Camera:
    """Renders the robot's view: `render(eye, rotation)` -> (YUV image, label image), uint8, 160 x 208 (x 3)."""

    def __init__(
        self,
        client: BulletClient,
        labels: LabelMap,
        distortion: float,
        noise_sigma: float,
        rng: np.random.Generator,
    ) -> None:
        self.client = client
        self.width, self.height = spec.CAMERA_WIDTH, spec.CAMERA_HEIGHT
        self._labels = labels
        self._noise_sigma = noise_sigma
        self._rng = rng
        aspect = self.width / self.height
        self.projection = client.computeProjectionMatrixFOV(math.degrees(spec.CAMERA_FOV_V), aspect, NEAR, FAR)
        self._gain, self._offset = radial_distortion(self.width, self.height, distortion)
        self._background = np.array(BACKGROUND_RGB, np.uint8)
        self._rgb = np.empty((self.height, self.width, 3), np.uint8)  # reused: cvtColor copies it
        self._noise_table = gaussian_table() * np.float32(noise_sigma)

    @staticmethod
    def pose(head_position: np.ndarray, head_rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera position and rotation (x forward, z up) from the head link's frame (world)."""
        offset = np.array([spec.CAMERA_FORWARD, 0.0, spec.HEAD_TO_CAMERA])
        return head_position + head_rotation @ offset, head_rotation

    def render(self, eye: np.ndarray, rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """YUV image (uint8, H x W x 3) and labels (uint8, H x W) of the camera at `eye`, `rotation` (world)."""
        yuv, labels = self.clean(eye, rotation)
        return self.sensor(yuv), labels

    def clean(self, eye: np.ndarray, rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The clean YUV image (before `sensor`: no distortion, no noise) and the labels, as `render`'s.

        A render worker (sim.render_pool) draws this; the camera of the robot in the world adds its sensor."""
        _, _, rgba, _, seg = self.client.getCameraImage(
            self.width,
            self.height,
            view_matrix(eye, rotation),
            self.projection,
            lightDirection=LIGHT_DIRECTION,
            lightAmbientCoeff=LIGHT_AMBIENT,
            lightDiffuseCoeff=LIGHT_DIFFUSE,
            lightSpecularCoeff=LIGHT_SPECULAR,
            shadow=0,
            renderer=self.client.ER_TINY_RENDERER,
            flags=self.client.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
        )
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)
        seg = np.asarray(seg, dtype=np.int32).reshape(self.height, self.width)
        _drawn_rgb(rgba, seg, self._background, self._rgb)
        return rgb_to_yuv(self._rgb), self._labels.convert(seg)

    def sensor(self, yuv: np.ndarray) -> np.ndarray:
        """The clean YUV image as the sensor delivers it: radial distortion, then noise, rounded to uint8."""
        if self._noise_sigma > 0.0:
            noise = np.frombuffer(self._rng.bytes(yuv.size), dtype=np.uint8)
        else:
            noise = np.zeros(yuv.size, dtype=np.uint8)  # the table is all zeros
        out = np.empty_like(yuv)
        _sensor_kernel(np.ascontiguousarray(yuv), self._gain, self._offset, noise, self._noise_table, out)
        return out
