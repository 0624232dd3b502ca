"""The head camera: TinyRenderer image from the head's pose, YUV, radial colour distortion, noise, labels.

The ERS-7's camera (protocol.robot.CAMERA_*): 208 x 160 pixels, 56.9 x 45.2 degrees, 30 Hz, YUV.
Its images grow darker and bluish towards the corners (report 3.1); `radial_distortion` models
that as a per-pixel gain and offset on Y, U and V that grow with the squared distance from the
centre. Sensor noise is Gaussian, per pixel and channel, from a seeded generator.

TinyRenderer draws every body but the carpet; the camera draws the carpet itself (sim.world.World.floor): a pixel
whose ray meets the floor rectangle before anything drawn there (by the depth buffer) shows the carpet's colour,
the one TinyRenderer gives a surface of that colour facing up (`floor_rgb`, rendered once), and is labelled as
the ground; a pixel where nothing was drawn and the ray misses the carpet shows the hall (BACKGROUND_RGB). The
rays are sampled where TinyRenderer samples its pixels (`pixel_rays`), so the carpet's edges fall where they did.
"""

from __future__ import annotations

import functools
import math

import cv2
import numba
import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from protocol import robot as spec
from sim.world import World, flat_visual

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
def _compose(  # pragma: no cover - compiled
    rgba: np.ndarray,
    depth: np.ndarray,
    seg: np.ndarray,
    rays: np.ndarray,
    rotation: np.ndarray,
    eye: np.ndarray,
    floor: np.ndarray,
    colours: np.ndarray,
    floor_seg: int,
    out: np.ndarray,
) -> None:
    """out (H x W x 3): the floor's colour (colours[0]) where the pixel's ray meets the floor rectangle (floor: half
    length, half width; at z = 0) within the clipping planes and before what was drawn there (depth, TinyRenderer's
    buffer), seg then set to `floor_seg`; else rgba's RGB where a body was drawn (seg >= 0); else the background
    (colours[1]). rays: camera-frame directions (forward, left, up) of forward length 1; rotation: camera to world."""
    height, width = seg.shape
    r = rotation
    for v in range(height):
        for u in range(width):
            fx, fy, fz = rays[v, u, 0], rays[v, u, 1], rays[v, u, 2]
            dz = r[2, 0] * fx + r[2, 1] * fy + r[2, 2] * fz
            on_floor = False
            if dz < 0.0 and eye[2] > 0.0:
                t = -eye[2] / dz  # m along the camera's axis to the floor (the ray's forward component is 1)
                if NEAR <= t <= FAR:
                    x = eye[0] + t * (r[0, 0] * fx + r[0, 1] * fy + r[0, 2] * fz)
                    y = eye[1] + t * (r[1, 0] * fx + r[1, 1] * fy + r[1, 2] * fz)
                    if abs(x) <= floor[0] and abs(y) <= floor[1]:
                        drawn = FAR * NEAR / (FAR - (FAR - NEAR) * depth[v, u])  # m along the axis
                        on_floor = seg[v, u] < 0 or t < drawn
            if on_floor:
                seg[v, u] = floor_seg
                out[v, u, 0], out[v, u, 1], out[v, u, 2] = colours[0, 0], colours[0, 1], colours[0, 2]
            elif seg[v, u] >= 0:
                out[v, u, 0], out[v, u, 1], out[v, u, 2] = rgba[v, u, 0], rgba[v, u, 1], rgba[v, u, 2]
            else:
                out[v, u, 0], out[v, u, 1], out[v, u, 2] = colours[1, 0], colours[1, 1], colours[1, 2]


def pixel_rays(width: int, height: int) -> np.ndarray:
    """Camera-frame directions (forward, left, up; forward 1) of each pixel (height x width x 3, float64), where
    TinyRenderer samples it: at its viewport's integer coordinates (a pixel's corner), whose rows count up from the
    bottom (image row v is its row height - 1 - v). The carpet's edges then fall on the pixels they did when
    TinyRenderer drew the carpet (tests/test_camera.py)."""
    tan_v = math.tan(spec.CAMERA_FOV_V / 2)
    tan_h = tan_v * width / height  # computeProjectionMatrixFOV: the horizontal field from the aspect
    us, vs = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    right = (2 * us / width - 1) * tan_h
    up = (2 * (height - 1 - vs) / height - 1) * tan_v
    return np.ascontiguousarray(np.stack([np.ones_like(right), -right, up], axis=-1))


def draw(
    client: BulletClient, width: int, height: int, view: tuple[float, ...], projection: tuple[float, ...], flags: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """TinyRenderer's RGBA (uint8, H x W x 4), depth buffer (float32, 0..1) and segmentation (int32, H x W) of a
    view, lit as every camera is."""
    _, _, rgba, depth, seg = client.getCameraImage(
        width,
        height,
        view,
        projection,
        lightDirection=LIGHT_DIRECTION,
        lightAmbientCoeff=LIGHT_AMBIENT,
        lightDiffuseCoeff=LIGHT_DIFFUSE,
        lightSpecularCoeff=LIGHT_SPECULAR,
        shadow=0,
        renderer=client.ER_TINY_RENDERER,
        flags=flags,
    )
    return (
        np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4),
        np.asarray(depth, dtype=np.float32).reshape(height, width),
        np.asarray(seg, dtype=np.int32).reshape(height, width),
    )


@functools.cache
def floor_rgb(rgba: tuple[float, float, float, float]) -> tuple[int, int, int]:
    """The RGB TinyRenderer draws a horizontal surface of colour `rgba` facing up in, lit as every camera is (the
    same in every pixel: a flat surface under a directional light, no specular): drawn once, in a client of its own."""
    client = BulletClient(pybullet.DIRECT)
    try:
        quad = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])  # m
        client.createMultiBody(baseMass=0.0, baseVisualShapeIndex=flat_visual(client, [quad], 0.0, rgba))
        down = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # camera to world: looking down
        projection = client.computeProjectionMatrixFOV(45.0, 1.0, NEAR, FAR)
        image, _, _ = draw(client, 4, 4, view_matrix(np.array([0.0, 0.0, 1.0]), down), projection, 0)
        return tuple(int(c) for c in image[2, 2, :3])  # type: ignore[return-value]
    finally:
        client.disconnect()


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
    """Renders the robot's view in `world`: `render(eye, rotation)` -> (YUV image, label image), uint8, 160 x 208
    (x 3)."""

    def __init__(
        self,
        world: World,
        distortion: float,
        noise_sigma: float,
        rng: np.random.Generator,
    ) -> None:
        self.client = client = world.client
        self.width, self.height = spec.CAMERA_WIDTH, spec.CAMERA_HEIGHT
        self._labels = world.labels
        self._noise_sigma = noise_sigma
        self._rng = rng
        aspect = self.width / self.height
        self.projection = client.computeProjectionMatrixFOV(math.degrees(spec.CAMERA_FOV_V), aspect, NEAR, FAR)
        self._gain, self._offset = radial_distortion(self.width, self.height, distortion)
        floor = world.floor
        self._floor = np.array([floor.half_length, floor.half_width])
        self._floor_seg = floor.body  # the segmentation value of the ground's base: labelled as the ground
        self._colours = np.array([floor_rgb(floor.rgba), BACKGROUND_RGB], np.uint8)  # the carpet's, the hall's
        self._rays = pixel_rays(self.width, self.height)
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
        flags = self.client.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX
        rgba, depth, seg = draw(
            self.client, self.width, self.height, view_matrix(eye, rotation), self.projection, flags
        )
        rotation = np.ascontiguousarray(rotation, dtype=np.float64)
        eye = np.ascontiguousarray(eye, dtype=np.float64)
        _compose(rgba, depth, seg, self._rays, rotation, eye, self._floor, self._colours, self._floor_seg, self._rgb)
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
