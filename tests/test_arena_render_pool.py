"""Cameras rendered in worker processes (sim/render_pool.py): the same images, labels and sensor readings as in
process, whoever is sensed and whatever is placed; a failing worker is a clear error that breaks the pool, and the
arena survives it. Real PyBullet and real processes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocol import robot as spec
from protocol.messages import JointTargets
from protocol.posture import stand_pose
from sim.arena import Arena, ArenaConfig, ArenaConfigError, RobotId
from sim.camera import Camera
from sim.labels import Label
from sim.render_pool import RenderPool, RenderPoolError, build_mirror, camera_pose, world_state
from sim.robot import Robot
from sim.world import World

RED1, RED2, BLUE1 = RobotId("red", 1), RobotId("red", 2), RobotId("blue", 1)


def facing(arena: Arena) -> None:
    """Three robots facing each other around the centre spot, the ball rolling between them."""
    arena.place_robot(RED1, -0.4, 0.0, 0.0)
    arena.place_robot(RED2, 0.0, 0.4, -math.pi / 2)
    arena.place_robot(BLUE1, 0.4, 0.0, math.pi)
    arena.place_ball(0.0, 0.0, vx=0.3)


def pan_all(arena: Arena, k: int) -> None:
    """Every robot stands, its head panned 0.2 k rad, for the next frame (5 motion frames)."""
    pose = stand_pose()
    pose[spec.JOINT_INDEX["head_pan"]] = 0.2 * k
    for rid in arena.robots:
        arena.write(rid, JointTargets(positions=np.tile(pose, (5, 1))))


def frames(workers: int, count: int = 3, named: bool = True) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Images and labels of three robots facing each other, `count` frames, the head panning; `named`: the
    cameras rendered with render(), else by sensing the robots one by one."""
    config = ArenaConfig(red=2, blue=1, seed=5, render_workers=workers)
    out = []
    with Arena(config) as arena:
        facing(arena)
        for k in range(count):
            pan_all(arena, k)
            arena.advance()
            if named:
                arena.render()
            out.append([(arena.sense(rid).image, arena.labels(rid)) for rid in arena.robots])
        if workers:
            assert arena._pool is not None and arena._pool.workers == workers
            in_workers = arena._pool.rendered
            # 3 cameras a frame in 1 + workers shares: this process draws the last one, the workers the others
            assert in_workers == (count if named else count - 1) * 2, "the workers drew 2 of the 3 cameras a frame"
    return out


def assert_same_views(here: list[list[tuple]], pooled: list[list[tuple]]) -> None:
    """Frame by frame, robot by robot: every array equal byte for byte."""
    assert len(here) == len(pooled)
    for frame_here, frame_pooled in zip(here, pooled):
        assert len(frame_here) == len(frame_pooled)
        for one, other in zip(frame_here, frame_pooled):
            for a, b in zip(one, other):
                assert a is not None and b is not None
                assert a.dtype == b.dtype and np.array_equal(a, b)


@pytest.mark.parametrize(("workers", "named"), [(1, True), (1, False), (2, True)])
def test_cameras_rendered_in_workers_give_the_images_rendered_in_process(workers: int, named: bool) -> None:
    """Byte for byte, whether the cameras are named (render) or the robots sensed one by one (the pool then
    renders, from the second frame, every robot sensed in the frame before); with 2 workers each draws one."""
    pooled = frames(workers, named=named)
    assert_same_views(frames(0), pooled)
    assert any(len(np.unique(labels)) > 3 for labels in (v[1] for v in pooled[-1])), "robots see things"


def sensed(workers: int, plan: list[tuple[RobotId, ...]]) -> list[list[tuple[np.ndarray, ...]]]:
    """Frame k senses the robots plan[k] only (one by one, as a server does): image, labels, accelerometer,
    joints of each."""
    out = []
    with Arena(ArenaConfig(red=2, blue=1, seed=9, render_workers=workers)) as arena:
        facing(arena)
        for k, robots in enumerate(plan):
            pan_all(arena, k)
            arena.advance()
            out.append([senses(arena, rid) for rid in robots])
    return out


def senses(arena: Arena, rid: RobotId) -> tuple[np.ndarray, ...]:
    frame = arena.sense(rid)
    return frame.image, arena.labels(rid), frame.accel, frame.joints  # type: ignore[return-value]


def test_a_robot_nobody_senses_draws_no_noise_with_or_without_workers() -> None:
    """Sense all, then one robot only, then all: the others were drawn ahead by the pool (they were sensed in the
    frame before) but drew no noise and read no accelerometer, so the pooled run is the in-process one."""
    everyone = (RED1, RED2, BLUE1)
    plan = [everyone, (RED1,), everyone, everyone]
    assert_same_views(sensed(0, plan), sensed(1, plan))


def test_a_placement_is_seen_by_every_robot_sensed_after_it_with_or_without_workers() -> None:
    """A robot sensed (the pool drawing the others ahead), the ball put in front of another robot, then that
    robot and the first one again: both see the ball where it is now, and the pooled run is the in-process one."""
    runs = []
    for workers in (0, 1):
        with Arena(ArenaConfig(red=2, blue=1, seed=4, render_workers=workers)) as arena:
            arena.place_robot(RED1, -0.4, 0.0, 0.0)
            arena.place_robot(RED2, -1.5, 1.0, math.pi / 2)  # looking away from the ball's new place
            arena.place_robot(BLUE1, 0.4, 0.0, math.pi)
            arena.place_ball(-1.5, -1.0)  # in nobody's view
            arena.advance()
            [senses(arena, rid) for rid in arena.robots]
            arena.advance()
            before = [senses(arena, RED1)]  # the pool draws all three cameras here
            assert not (arena.labels(RED1) == Label.BALL).any()
            arena.place_ball(0.0, 0.0)  # between red 1 and blue 1
            assert arena.truth().ball[:2] == pytest.approx((0.0, 0.0), abs=1e-6)
            after = [senses(arena, BLUE1), senses(arena, RED1), senses(arena, RED2)]
            assert (after[0][1] == Label.BALL).sum() > 100, "blue 1 sees the ball placed"
            assert (after[1][1] == Label.BALL).sum() > 100, "red 1, sensed again, sees it too"
            assert not (after[2][1] == Label.BALL).any()
            assert np.array_equal(before[0][2], after[1][2]), "the frame's accelerometer reading is kept"
            runs.append([before, after])
    assert_same_views(*runs)


# --- failures --------------------------------------------------------------------------------------------------


def test_a_dead_worker_is_survived_the_cameras_drawn_in_process_from_then_on(caplog: pytest.LogCaptureFixture) -> None:
    """A worker killed between frames: the arena logs it, closes the pool, and the images from that frame on are
    the in-process ones, byte for byte."""
    plan = 4
    runs = []
    for workers in (0, 1):
        with Arena(ArenaConfig(red=2, blue=1, seed=6, render_workers=workers)) as arena:
            facing(arena)
            views = []
            for k in range(plan):
                if workers and k == 2:
                    assert arena._pool is not None
                    process = arena._pool._processes[0]
                    process.kill()  # the worker we started
                    process.join(10.0)
                pan_all(arena, k)
                arena.advance()
                arena.render()
                views.append([senses(arena, rid) for rid in arena.robots])
            if workers:
                assert arena.render_failure is not None and "render worker 0" in arena.render_failure
                assert arena._pool is None and arena.render_pids == ()
                assert "render pool failed" in caplog.text
            runs.append(views)
    assert_same_views(*runs)


def mirror_inputs(world: World, robots: list[Robot]) -> tuple[np.ndarray, list[np.ndarray], Camera]:
    """A world's state, its robots' camera poses and a clean camera of its own: what RenderPool.render takes."""
    camera = Camera(world, 0.0, 0.0, np.random.default_rng(0))
    return world_state(world, robots), [camera_pose(r) for r in robots], camera


UNIFORMS = ["red", "blue"]


def test_a_failing_worker_or_local_share_breaks_the_pool_and_no_stale_view_is_handed_out() -> None:
    """A worker's error (a state it cannot read) names the worker with its traceback; a failure drawing this
    process's share leaves a worker's reply unread: every later render is refused, and a reply to an older
    request is never taken for the current one."""
    world, robots = build_mirror(UNIFORMS, 250)
    state, poses, local = mirror_inputs(world, robots)
    dead_world, _ = build_mirror(UNIFORMS, 250)
    dead_local = Camera(dead_world, 0.0, 0.0, np.random.default_rng(0))
    dead_world.client.disconnect()  # drawing with it fails (pybullet.error), a real failure of this process
    try:
        with RenderPool(UNIFORMS, 250, 1) as pool:
            drawn, here = pool.render(state, poses, local)[0], local.clean(poses[0][:3], poses[0][3:].reshape(3, 3))
            assert all(np.array_equal(a, b) for a, b in zip(drawn, here)), "the worker drew camera 0 as we do"
            with pytest.raises(RenderPoolError, match=r"render worker 0 failed: .*Traceback"):
                pool.render(state[:-1], poses, local)  # a robot's state cut short
            with pytest.raises(RenderPoolError, match="broken by an earlier failure"):
                pool.render(state, poses, local)
        with RenderPool(UNIFORMS, 250, 1) as pool:
            with pytest.raises(RenderPoolError, match="render failed partway"):
                pool.render(state, poses, dead_local)  # the worker's reply to request 1 stays in the pipe
            assert pool.broken is not None
            pool.broken = None  # pretend it was not marked: the sequence numbers still refuse the stale reply
            with pytest.raises(RenderPoolError, match="answered request 1, not request 2"):
                pool.render(state, poses, local)
    finally:
        world.client.disconnect()


def test_render_workers_are_checked() -> None:
    with pytest.raises(ArenaConfigError, match="render_workers"):
        ArenaConfig(render_workers=-1)
