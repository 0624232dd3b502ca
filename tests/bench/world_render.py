"""The many-robot world's camera frame: physics and rendering, in process and with render workers (issue 14).

    python tests/bench/world_render.py [--quick]

An Arena (sim/arena.py) with 2 and with 8 robots in the kick-off set-up, every robot standing (its stand pose
written each frame) and every camera rendered each frame (Arena.render, then sense): in process, and with 1 and
2 render workers (sim/render_pool.py: worker processes mirroring the world's poses, the cameras shared among
them and this process).

Measured in CPU time, per camera frame: this process's physics (advance); its drawing of its own share of the
clean views (Arena.render in process, or RenderPool's local share: Arena.render_local_cpu); the transfer (the
rest of Arena.render with workers: sending the state, receiving the views); the sensor stage (every robot's
sense(): distortion, noise, accelerometer, which with workers runs only once the views are in); and each worker's
whole CPU (from /proc/PID/stat, 10 ms ticks, summed over the run). Wall time on this shared machine says more
about the other users than about the pool, so the figures that matter are CPU-based: the critical path of a
frame with a core for each process, `path_ms` = physics + max(this process's clean share, the busiest worker)
+ transfer + sensor for all (the sensor stage does not overlap the workers'), and `speedup` = in-process path
/ that path. Wall medians are recorded for reference.

Figures (n robots, w workers): `physics_ms_{n}r`, `render_cpu_ms_{n}r_{w}w` (this process: clean share, transfer
and sensor), `local_clean_ms_{n}r_{w}w`, `transfer_ms_{n}r_{w}w`, `sensor_ms_{n}r_{w}w`, `worker_cpu_ms_{n}r_{w}w`
(the busiest worker), `total_cpu_ms_{n}r_{w}w` (all processes: the pool's overhead shows here),
`path_ms_{n}r_{w}w`, `speedup_{n}r_{w}w`, `rtf_path_{n}r_{w}w` (simulated seconds per second of critical path),
`wall_ms_{n}r_{w}w`, `camera_ms` (one camera in process, CPU, 8 robots: clean view and sensor),
`pool_overhead_ms_8r` (per frame, all processes, 2 workers, over in process), and `projected_rtf_8r_16cores`
(physics serial, each camera on its own core: physics_ms_8r + camera_ms + the overhead).
`pool_images_differing`: last-frame images of a pooled run unlike the in-process run's.
Goals: with 2 workers at 8 robots the critical path at least 1.6x shorter than in process (three processes: at
best about 2.3x, physics staying serial); the pool's images identical to in-process ones.
Results: tests/bench/results/world_render.json.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from dataclasses import dataclass

import numpy as np
from harness import Goal, finish, put, show  # first: puts the repository on sys.path

from protocol import robot as spec
from protocol.messages import JointTargets
from protocol.posture import stand_pose
from sim.arena import Arena, ArenaConfig

ROBOTS = (2, 8)
WORKERS = (0, 1, 2)
WARMUP = 3  # frames before measuring (first renders, kernels loaded)
TICK = 1.0 / os.sysconf("SC_CLK_TCK")  # s, /proc's CPU time unit
GOALS = [
    Goal("speedup_8r_2w", ">=", 1.6, "8 cameras: critical path, 2 render workers over in process"),
    Goal("pool_images_differing", "==", 0, "pooled images equal in-process ones"),
]


def process_cpu(pid: int) -> float:
    """s, user + system CPU time of process `pid` so far (Linux /proc)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) * TICK  # utime, stime: fields 14 and 15 of stat


@dataclass(frozen=True)
class Run:
    """One configuration's CPU ms per frame (this process's physics, clean share, transfer and sensor stage, each
    worker's), wall ms per frame, and the last frame's images."""

    physics: float
    clean: float
    transfer: float
    sensor: float
    workers: tuple[float, ...]
    wall: float
    images: list[np.ndarray]

    @property
    def render(self) -> float:
        """ms, this process's CPU a frame besides the physics."""
        return self.clean + self.transfer + self.sensor

    @property
    def path(self) -> float:
        """ms, a frame's critical path with a core per process: the clean views drawn side by side, then the
        transfer and the sensor stage in this process."""
        return self.physics + max((self.clean, *self.workers)) + self.transfer + self.sensor

    @property
    def total(self) -> float:
        """ms, CPU of all processes a frame."""
        return self.physics + self.render + sum(self.workers)


def run(robots: int, workers: int, frames: int) -> Run:
    """Stand, render every camera every frame; CPU per frame over `frames` after the warm-up."""
    config = ArenaConfig(red=robots // 2, blue=robots - robots // 2, seed=1, render_workers=workers)
    rows = np.tile(stand_pose(), (5, 1))
    physics = drawing = local = sensor = 0.0
    walls = []
    with Arena(config) as arena:
        for k in range(WARMUP + frames):
            if k == WARMUP:
                start = [process_cpu(pid) for pid in arena.render_pids]
            for rid in arena.robots:
                arena.write(rid, JointTargets(positions=rows))
            c0, t0 = time.process_time(), time.perf_counter()
            arena.advance()
            c1, l1 = time.process_time(), arena.render_local_cpu
            arena.render()
            c2, l2 = time.process_time(), arena.render_local_cpu
            images = [arena.sense(rid).image for rid in arena.robots]
            c3, t3 = time.process_time(), time.perf_counter()
            if k >= WARMUP:
                physics += c1 - c0
                drawing += c2 - c1
                local += l2 - l1 if workers else c2 - c1  # in process, render() is all clean drawing
                sensor += c3 - c2
                walls.append(t3 - t0)
        spent = [process_cpu(pid) - s for pid, s in zip(arena.render_pids, start)]
    per_frame = 1000.0 / frames
    return Run(
        physics * per_frame,
        local * per_frame,
        max(0.0, drawing - local) * per_frame,
        sensor * per_frame,
        tuple(s * per_frame for s in spent),
        1000.0 * statistics.median(walls),
        images,  # type: ignore[arg-type]  # with cameras, every image is there
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (about a minute)")
    args = parser.parse_args()
    frames = 15 if args.quick else 90
    figures: dict[str, dict[str, object]] = {}
    period = 1000.0 / spec.CAMERA_FPS  # ms of simulated time per camera frame
    runs: dict[tuple[int, int], Run] = {}
    for robots in ROBOTS:
        for workers in WORKERS:
            r = runs[robots, workers] = run(robots, workers, frames)
            key = f"{robots}r_{workers}w"
            print(
                f"{robots} robots, {workers} workers: physics {r.physics:.1f} ms, clean here {r.clean:.1f} ms, "
                f"transfer {r.transfer:.1f} ms, sensor {r.sensor:.1f} ms, workers {[round(w, 1) for w in r.workers]}"
                f" ms CPU; path {r.path:.1f} ms; wall {r.wall:.1f} ms",
                flush=True,
            )
            if workers == 0:
                put(figures, f"physics_ms_{robots}r", r.physics, "ms")
            put(figures, f"render_cpu_ms_{key}", r.render, "ms")
            put(figures, f"local_clean_ms_{key}", r.clean, "ms")
            put(figures, f"transfer_ms_{key}", r.transfer, "ms")
            put(figures, f"sensor_ms_{key}", r.sensor, "ms")
            put(figures, f"worker_cpu_ms_{key}", max(r.workers, default=0.0), "ms")
            put(figures, f"total_cpu_ms_{key}", r.total, "ms")
            put(figures, f"path_ms_{key}", r.path, "ms")
            put(figures, f"speedup_{key}", runs[robots, 0].path / r.path, "x")
            put(figures, f"rtf_path_{key}", period / r.path, "x")
            put(figures, f"wall_ms_{key}", r.wall, "ms")
    camera = runs[8, 0].render / 8
    put(figures, "camera_ms", camera, "ms")
    overhead = max(0.0, runs[8, 2].total - runs[8, 0].total)
    put(figures, "pool_overhead_ms_8r", overhead, "ms")
    put(figures, "projected_rtf_8r_16cores", period / (runs[8, 0].physics + camera + overhead), "x")
    differing = sum(
        not np.array_equal(a, b)
        for n in ROBOTS
        for w in WORKERS[1:]
        for a, b in zip(runs[n, 0].images, runs[n, w].images)
    )
    put(figures, "pool_images_differing", differing, "images")
    show("world render", figures)
    return finish("world_render", figures, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
