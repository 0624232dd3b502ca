"""RenderPool: robots' cameras rendered in worker processes that mirror the world's poses each frame.

TinyRenderer takes about 9-11 ms a camera with robots in view (issue 14), on one core: eight cameras are most of a
camera frame's CPU. Each worker is a PyBullet DIRECT client holding the same world (field, goals, beacons, ball and
the same robots in the same uniforms, built in the same order, so that body ids and labels agree). Each frame the
world's state (the ball's pose, every robot's base pose and 18 joint angles) goes to every worker, which copies it
in (resetBasePositionAndOrientation, resetJointState) and renders its share of the cameras asked for; the calling
process renders a share of its own meanwhile. A worker returns the clean image and the labels (Camera.clean): the
sensor's distortion and noise are added by each robot's own Camera in the world, from its own stream, so that an
image does not depend on where it was drawn.

Between the processes only bytes cross (multiprocessing pipes, send_bytes): a request is its sequence number, the
state and the camera poses as float64; each reply is the request's sequence number (SEQUENCE_BYTES) and an image
with its labels as uint8, or a worker's traceback. Any failure inside `render` (a worker's error or silence, a
send to a dead worker, a failure drawing this process's share) leaves the pool broken: replies may be left unread
in the pipes, so every later `render` raises RenderPoolError saying why, and a reply of another request than the
one being read is refused too, never taken for this frame's view. A broken pool is of no further use: close it
(sim.arena.Arena then draws its cameras in process).

Workers are started with multiprocessing's "spawn" (the parent holds a PyBullet client, which a fork must not
copy), so a script that starts a pool guards its main code with `if __name__ == "__main__":`, as entry points
and `python -m` modules do.
"""

from __future__ import annotations

import multiprocessing
import time
import traceback
from collections.abc import Sequence
from multiprocessing.connection import Connection
from types import TracebackType

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from protocol import robot as spec
from sim.camera import Camera
from sim.robot import Robot, add_robot
from sim.world import World, build_world, configure_physics

HEIGHT, WIDTH = spec.CAMERA_HEIGHT, spec.CAMERA_WIDTH
VIEW_BYTES = HEIGHT * WIDTH * 4  # a clean YUV image (3 bytes a pixel) and its labels (1 byte a pixel)
ROBOT_STATE = 3 + 4 + spec.NUM_JOINTS  # floats a robot: base position, base quaternion, joint angles
BALL_STATE = 3 + 4  # floats: the ball's position and quaternion
CAMERA_POSE = 3 + 9  # floats: eye and rotation matrix
START_TIMEOUT = 120.0  # s, for a worker to build its world (a cold numba cache compiles the kernels)
FRAME_TIMEOUT = 30.0  # s, for a worker's share of one frame
SEQUENCE_BYTES = 8  # a reply's first bytes: its request's sequence number, unsigned little-endian


class RenderPoolError(RuntimeError):
    """A render worker failed or did not answer; the text says which and why."""


def world_state(world: World, robots: Sequence[Robot]) -> np.ndarray:
    """The poses a picture depends on (float64): the ball's, then each robot's base pose and joint angles."""
    client = world.client
    parts = []
    pos, quat = client.getBasePositionAndOrientation(world.ball)
    parts.extend((pos, quat))
    for robot in robots:
        pos, quat = client.getBasePositionAndOrientation(robot.body)
        parts.extend((pos, quat, [s[0] for s in client.getJointStates(robot.body, robot.joint_ids)]))
    return np.concatenate([np.asarray(p, dtype=np.float64) for p in parts])


def mirror(world: World, robots: Sequence[Robot], state: np.ndarray) -> None:
    """Copy `world_state`'s `state` into this world's ball and robots (zero velocities: a picture has none)."""
    client = world.client
    client.resetBasePositionAndOrientation(world.ball, state[0:3], state[3:7])
    offset = BALL_STATE
    for robot in robots:
        row = state[offset : offset + ROBOT_STATE]
        client.resetBasePositionAndOrientation(robot.body, row[0:3], row[3:7])
        for jid, angle in zip(robot.joint_ids, row[7:]):
            client.resetJointState(robot.body, jid, float(angle))
        robot.dress()
        offset += ROBOT_STATE


def camera_pose(robot: Robot) -> np.ndarray:
    """The robot's camera pose as CAMERA_POSE floats: eye (m), then the rotation matrix row by row."""
    eye, rotation = Camera.pose(*robot.head_pose())
    return np.concatenate([eye, rotation.reshape(-1)])


def build_mirror(uniforms: Sequence[str | None], physics_hz: int) -> tuple[World, list[Robot]]:
    """A world like the arena's: the field and robots in `uniforms`, built in the same order (the same body ids)."""
    client = BulletClient(pybullet.DIRECT)
    configure_physics(client, physics_hz, 1)  # never stepped: only the poses matter
    world = build_world(client)
    return world, [add_robot(world, physics_hz, uniform) for uniform in uniforms]


def _worker(conn: Connection, uniforms: tuple[str | None, ...], physics_hz: int) -> None:  # pragma: no cover
    """A worker's life (in its own process): build the mirror world, then render what each request asks."""
    try:
        world, robots = build_mirror(uniforms, physics_hz)
        camera = Camera(world, 0.0, 0.0, np.random.default_rng(0))
        conn.send_bytes(b"ready")
    except Exception:
        conn.send_bytes(traceback.format_exc().encode())
        return
    state_size = BALL_STATE + len(robots) * ROBOT_STATE
    while True:
        try:
            request = conn.recv_bytes()
        except EOFError:
            return
        if not request:
            return
        sequence = b"\0" * SEQUENCE_BYTES
        try:
            values = np.frombuffer(request, dtype=np.float64)
            sequence = int(values[0]).to_bytes(SEQUENCE_BYTES, "little")
            mirror(world, robots, values[1 : 1 + state_size])
            poses = values[1 + state_size :].reshape(-1, CAMERA_POSE)
            for pose in poses:
                yuv, labels = camera.clean(pose[:3], pose[3:].reshape(3, 3))
                conn.send_bytes(sequence + yuv.tobytes() + labels.tobytes())
        except Exception:
            conn.send_bytes(sequence + traceback.format_exc().encode())


class RenderPool:
    """`workers` processes that render cameras of a world's robots; `render` shares a frame's cameras among them
    and the calling process (which renders with `local`, the world's own clean renderer)."""

    def __init__(self, uniforms: Sequence[str | None], physics_hz: int, workers: int) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 64:
            raise ValueError(f"RenderPool: workers must be an int in 1..64, got {workers!r}")
        context = multiprocessing.get_context("spawn")  # not fork: the parent holds a PyBullet client
        self._connections: list[Connection] = []
        self._processes: list[multiprocessing.process.BaseProcess] = []
        self.rendered = 0  # cameras the workers have rendered
        self.local_cpu = 0.0  # s, this thread's CPU time drawing the calling process's shares (for benches)
        self.broken: str | None = None  # why a render() failed: the pool is then of no further use
        self._sequence = 0  # the last request's number
        try:
            for k in range(workers):
                ours, theirs = context.Pipe()
                process = context.Process(
                    target=_worker, args=(theirs, tuple(uniforms), physics_hz), name=f"render-{k}", daemon=True
                )
                process.start()
                theirs.close()
                self._connections.append(ours)
                self._processes.append(process)
            for k in range(workers):
                reply = self._receive(k, START_TIMEOUT)
                if reply != b"ready":
                    raise RenderPoolError(f"render worker {k} did not start: {reply.decode(errors='replace')}")
        except BaseException:
            self.close()
            raise

    @property
    def workers(self) -> int:
        """Worker processes in the pool."""
        return len(self._processes)

    @property
    def pids(self) -> tuple[int, ...]:
        """The workers' process ids (for benches that read their CPU time)."""
        return tuple(p.pid for p in self._processes if p.pid is not None)

    def render(
        self,
        state: np.ndarray,
        poses: Sequence[np.ndarray],
        local: Camera,
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """Clean images and labels (Camera.clean) of cameras at `poses` (camera_pose) in the world at `state`
        (world_state), in that order: one share a worker, the last share drawn here with `local` meanwhile.

        A RenderPoolError if the pool is broken; any failure here breaks it (and is raised as a RenderPoolError
        unless it is one already, or not an Exception: an interrupt goes through as it is)."""
        if self.broken is not None:
            raise RenderPoolError(f"render pool broken by an earlier failure ({self.broken}): close it")
        try:
            return self._render(state, poses, local)
        except RenderPoolError as error:
            self.broken = str(error)
            raise
        except Exception as error:
            self.broken = f"{type(error).__name__}: {error}"
            raise RenderPoolError(f"render failed partway: {self.broken}") from error
        except BaseException as error:
            self.broken = f"interrupted ({type(error).__name__})"
            raise

    def _render(
        self, state: np.ndarray, poses: Sequence[np.ndarray], local: Camera
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        self._sequence += 1
        head = np.array([self._sequence], dtype=np.float64)  # exact up to 2**53 requests
        shares = self.workers + 1
        mine = list(range(self.workers, len(poses), shares))  # the last share, the smallest if they differ: this
        asked: list[tuple[int, list[int]]] = []  # process has the physics and the sensors to do too
        for k, conn in enumerate(self._connections):
            ones = list(range(k, len(poses), shares))
            if ones:
                try:
                    conn.send_bytes(np.concatenate([head, state, *(poses[i] for i in ones)]).tobytes())
                except OSError as error:
                    code = self._processes[k].exitcode
                    raise RenderPoolError(f"render worker {k} is gone (exit code {code}): {error}") from None
                asked.append((k, ones))
        views: list[tuple[np.ndarray, np.ndarray] | None] = [None] * len(poses)
        started = time.thread_time()
        for i in mine:
            pose = poses[i]
            views[i] = local.clean(pose[:3], pose[3:].reshape(3, 3))
        self.local_cpu += time.thread_time() - started
        for k, ones in asked:
            for i in ones:
                views[i] = _view(self._receive(k, FRAME_TIMEOUT), k, self._sequence)
                self.rendered += 1
        return views  # type: ignore[return-value]  # every slot was filled

    def _receive(self, k: int, timeout: float) -> bytes:
        conn = self._connections[k]
        if not conn.poll(timeout):
            alive = self._processes[k].is_alive()
            raise RenderPoolError(f"render worker {k} did not answer in {timeout:g} s (alive: {alive})")
        try:
            return conn.recv_bytes()
        except EOFError:
            raise RenderPoolError(f"render worker {k} died (exit code {self._processes[k].exitcode})") from None

    def close(self) -> None:
        """Stop the workers (asked first, then terminated if they do not go)."""
        for conn in self._connections:
            try:
                conn.send_bytes(b"")
            except OSError:
                pass
        for process in self._processes:
            process.join(timeout=5.0)
            if process.is_alive():
                process.terminate()
                process.join(timeout=5.0)
        for conn in self._connections:
            conn.close()
        self._connections, self._processes = [], []

    def __enter__(self) -> RenderPool:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def _view(reply: bytes, k: int, sequence: int) -> tuple[np.ndarray, np.ndarray]:
    """Worker `k`'s reply to request `sequence` as (clean YUV image, labels); a RenderPoolError with the worker's
    traceback if it is not one, or naming both numbers if it answers another request."""
    answered = int.from_bytes(reply[:SEQUENCE_BYTES], "little")
    body = reply[SEQUENCE_BYTES:]
    if len(reply) < SEQUENCE_BYTES or (answered != sequence and len(body) == VIEW_BYTES):
        raise RenderPoolError(f"render worker {k} answered request {answered}, not request {sequence}")
    if len(body) != VIEW_BYTES:
        raise RenderPoolError(f"render worker {k} failed: {body.decode(errors='replace')}")
    data = np.frombuffer(body, dtype=np.uint8)
    split = HEIGHT * WIDTH * 3
    return data[:split].reshape(HEIGHT, WIDTH, 3), data[split:].reshape(HEIGHT, WIDTH).copy()
