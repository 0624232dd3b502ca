"""The camera's own carpet (sim/camera.py): the pixels and labels TinyRenderer gave when it drew the carpet itself,
from above and from outside the field, rolled, looking down at a robot's legs and at a ball sunk half into the
floor (which the carpet hides). Real PyBullet."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocol import field
from sim.body import SimBody
from sim.camera import BACKGROUND_RGB, Camera, draw, floor_rgb, rgb_to_yuv, view_matrix
from sim.config import SimConfig
from sim.labels import Label
from sim.world import COLOURS, flat_visual

OLD_TILE = 0.5  # m, the cells of the carpet mesh TinyRenderer drew before the camera drew the carpet


def look_at(eye: tuple[float, float, float], target: tuple[float, float, float], roll: float = 0.0) -> np.ndarray:
    """The rotation (camera to world: forward, left, up columns) of a camera at `eye` looking at `target`, z up,
    rolled by `roll` rad about its axis."""
    forward = np.subtract(target, eye) / np.linalg.norm(np.subtract(target, eye))
    left = np.cross([0.0, 0.0, 1.0], forward)
    left /= np.linalg.norm(left)
    up = np.cross(forward, left)
    c, s = math.cos(roll), math.sin(roll)
    return np.stack([forward, c * left + s * up, c * up - s * left], axis=1)


def tiled_carpet() -> list[np.ndarray]:
    """The carpet as the world's mesh was: cells of at most OLD_TILE x OLD_TILE."""
    nx, ny = math.ceil(field.CARPET_LENGTH / OLD_TILE), math.ceil(field.CARPET_WIDTH / OLD_TILE)
    xs = np.linspace(-field.CARPET_LENGTH / 2, field.CARPET_LENGTH / 2, nx + 1)
    ys = np.linspace(-field.CARPET_WIDTH / 2, field.CARPET_WIDTH / 2, ny + 1)
    return [
        np.array([[xs[i], ys[j]], [xs[i + 1], ys[j]], [xs[i + 1], ys[j + 1]], [xs[i], ys[j + 1]]])
        for j in range(ny)
        for i in range(nx)
    ]


@pytest.fixture(scope="module")
def body() -> SimBody:
    """A robot at (-1, 0) facing +x, head down towards the ball sunk half into the floor ahead of it."""
    with SimBody(SimConfig(start_pose=(-1.0, 0.0, 0.0), ball=(-0.75, 0.05))) as sim:
        sim.read()
        sim.client.resetBasePositionAndOrientation(sim.world.ball, [-0.75, 0.05, 0.0], [0.0, 0.0, 0.0, 1.0])
        yield sim


def views(sim: SimBody) -> list[tuple[np.ndarray, np.ndarray]]:
    """(eye, rotation) of the views compared: the robot's own camera and others around the field."""
    head = Camera.pose(*sim.robot.head_pose())
    return [
        head,
        (np.array([-0.7, 0.35, 0.3]), look_at((-0.7, 0.35, 0.3), (-0.8, 0.0, 0.0))),  # the sunk ball, the legs
        (np.array([-4.0, -3.0, 0.6]), look_at((-4.0, -3.0, 0.6), (0.0, 0.0, 0.0))),  # from outside the carpet
        (np.array([0.0, 0.0, 0.25]), look_at((0.0, 0.0, 0.25), (2.0, 1.0, 0.0), roll=0.5)),  # rolled, the far edge
        (np.array([2.9, 1.9, 0.2]), look_at((2.9, 1.9, 0.2), (2.9, -1.9, 0.0))),  # along the carpet's edge
        (np.array([-1.0, 0.0, 0.3]), look_at((-1.0, 0.0, 0.3), (-0.9, 0.0, 1.0))),  # the hall above
    ]


def test_the_camera_draws_the_carpet_tinyrenderer_drew(body: SimBody) -> None:
    camera = body.camera
    assert camera is not None
    chosen = views(body)
    ours = [camera.clean(eye, rotation) for eye, rotation in chosen]
    # Then TinyRenderer draws the carpet, as it did: the world's old mesh, labelled as the ground.
    carpet = flat_visual(body.client, tiled_carpet(), 0.0, COLOURS["carpet"])
    drawn = body.client.createMultiBody(baseMass=0.0, baseVisualShapeIndex=carpet)
    body.world.labels.add(drawn, Label.FIELD)
    try:
        flags = body.client.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX
        for k, ((eye, rotation), (yuv, labels)) in enumerate(zip(chosen, ours)):
            rgba, _, seg = draw(
                body.client, camera.width, camera.height, view_matrix(eye, rotation), camera.projection, flags
            )
            rgb = np.where((seg >= 0)[..., None], rgba[..., :3], np.array(BACKGROUND_RGB, np.uint8))
            theirs = body.world.labels.convert(seg)
            assert (labels == Label.FIELD).sum() == (theirs == Label.FIELD).sum(), f"view {k}: carpet pixels"
            assert np.array_equal(labels, theirs), f"view {k}: {np.sum(labels != theirs)} labels differ"
            assert np.array_equal(yuv, rgb_to_yuv(rgb)), f"view {k}: {np.sum(np.any(yuv != rgb_to_yuv(rgb), -1))} px"
    finally:
        body.client.removeBody(drawn)
    field_pixels = [np.sum(labels == Label.FIELD) for _, labels in ours]
    assert field_pixels[1] > 0.3 * labels.size and field_pixels[-1] == 0  # looking down: carpet; up: none
    assert np.sum(ours[1][1] == Label.BALL) > 100  # the ball's upper half, in view


def test_the_carpet_is_one_colour_the_ground_transparent(body: SimBody) -> None:
    """Every carpet pixel has floor_rgb's colour, which is no other object's; TinyRenderer draws no ground."""
    camera = body.camera
    assert camera is not None
    yuv, labels = camera.clean(*views(body)[1])
    carpet = yuv[labels == Label.FIELD]
    expected = rgb_to_yuv(np.array([[floor_rgb(COLOURS["carpet"])]], np.uint8))[0, 0]
    assert np.all(carpet == expected)
    _, _, seg = draw(body.client, 8, 6, view_matrix(*views(body)[1]), camera.projection, 0)
    assert body.world.ground not in seg
