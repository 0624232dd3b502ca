"""Cameras rendered in worker processes (sim/render_pool.py): the same images as in process, and a failing
worker is a clear error. Real PyBullet and real processes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocol import robot as spec
from protocol.messages import JointTargets
from protocol.posture import stand_pose
from sim.arena import Arena, ArenaConfig, ArenaConfigError, RobotId
from sim.render_pool import RenderPoolError

RED1, RED2, BLUE1 = RobotId("red", 1), RobotId("red", 2), RobotId("blue", 1)


def frames(workers: int, count: int = 3, named: bool = True) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Images and labels of three robots facing each other, `count` frames, the head panning; `named`: the
    cameras rendered with render(), else by sensing the robots one by one."""
    config = ArenaConfig(red=2, blue=1, seed=5, render_workers=workers)
    out = []
    with Arena(config) as arena:
        arena.place_robot(RED1, -0.4, 0.0, 0.0)
        arena.place_robot(RED2, 0.0, 0.4, -math.pi / 2)
        arena.place_robot(BLUE1, 0.4, 0.0, math.pi)
        arena.place_ball(0.0, 0.0, vx=0.3)
        pose = stand_pose()
        for k in range(count):
            pose[spec.JOINT_INDEX["head_pan"]] = 0.2 * k
            for rid in arena.robots:
                arena.write(rid, JointTargets(positions=np.tile(pose, (5, 1))))
            arena.advance()
            if named:
                arena.render()
            out.append([(arena.sense(rid).image, arena.labels(rid)) for rid in arena.robots])
        if workers:
            assert arena._pool is not None
            in_workers = arena._pool.rendered
            assert in_workers == (count if named else count - 1) * 2, "the worker drew 2 of the 3 cameras a frame"
    return out


@pytest.mark.parametrize("named", [True, False])
def test_cameras_rendered_in_a_worker_give_the_images_rendered_in_process(named: bool) -> None:
    """Byte for byte, whether the cameras are named (render) or the robots sensed one by one (the pool then
    renders, from the second frame, every robot sensed in the frame before)."""
    here, pooled = frames(0), frames(1, named=named)
    for frame_here, frame_pooled in zip(here, pooled):
        for (image, labels), (image_pooled, labels_pooled) in zip(frame_here, frame_pooled):
            assert image is not None and labels is not None and labels_pooled is not None
            assert np.array_equal(image, image_pooled) and np.array_equal(labels, labels_pooled)
    assert any(len(np.unique(labels)) > 3 for labels in (v[1] for v in pooled[-1])), "robots see things"


def test_a_dead_worker_is_a_clear_error() -> None:
    with Arena(ArenaConfig(red=2, blue=1, render_workers=1)) as arena:
        pool = arena._pool
        assert pool is not None
        process = pool._processes[0]
        process.kill()  # the worker we started
        process.join(10.0)
        arena.advance()
        with pytest.raises(RenderPoolError, match="render worker 0"):
            arena.render()
    assert not process.is_alive()


def test_render_workers_are_checked() -> None:
    with pytest.raises(ArenaConfigError, match="render_workers"):
        ArenaConfig(render_workers=-1)
