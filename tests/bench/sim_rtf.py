"""Simulator real-time factor: simulated seconds per wall-clock second, with the 30 Hz camera and without.

    python tests/bench/sim_rtf.py [--quick] [--rates 250,500,1000] [--pin]

The robot stands on the field with position-controlled joints, driven the way a player drives it:
each camera frame, write() the stand posture for the frames it runs (4 or 5 rows: 25 in 6 frames), then read(). One
single-threaded process (PyBullet DIRECT and the numba kernel use one thread); the median over
repeats is reported, per wall-clock second (`rtf_*`) and per CPU second of this process
(`rtf_*_cpu`, which other load on the machine does not change). `--pin` pins the process to one
CPU, which helps on an idle machine and hurts on a busy one.

Baselines, measured in the same run: `bare_physics` is PyBullet's stepSimulation alone at the same
physics rate, with the same world and the same standing robot (no SimBody, no sensors); the ratio
rtf_no_camera / rtf_bare_physics is what SimBody's lockstep and sensors cost on top. `bare_render`
is one getCameraImage call (TinyRenderer, 208 x 160, segmentation) from the robot's head.
Goals: rtf_camera >= 3 and rtf_no_camera >= 20 at the default physics rate, judged on the CPU-time
figures (the wall-clock ones equal them on an idle machine; a warning is printed when they differ);
--quick judges them too (shorter runs of the same measurement, per CPU second). Every time is the
median of the repeats, with the smallest and largest beside it (`_min`, `_max`).
Results: tests/bench/results/sim_rtf.json (name -> {value, unit}).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import dataclass, field

import numpy as np
from harness import Goal, finish, pin_to_one_core, show, spread  # first: puts the repository on sys.path

from protocol.messages import JointTargets
from protocol.posture import stand_pose
from sim.body import SimBody
from sim.camera import Camera, view_matrix
from sim.config import SimConfig

GOAL_CAMERA = 3.0  # x real time
GOAL_NO_CAMERA = 20.0  # x real time
GOALS = [
    Goal("rtf_camera_cpu", ">=", GOAL_CAMERA, "with the 30 Hz camera, at the default physics rate, per CPU second"),
    Goal("rtf_no_camera_cpu", ">=", GOAL_NO_CAMERA, "without the camera, at the default physics rate, per CPU second"),
]


class Clock:
    """Wall-clock and CPU time elapsed since creation, s."""

    def __init__(self) -> None:
        self.wall, self.cpu = time.perf_counter(), time.process_time()

    def elapsed(self) -> tuple[float, float]:
        return time.perf_counter() - self.wall, time.process_time() - self.cpu


@dataclass
class Repeats:
    """One measurement's repeats: real-time factor per wall second and per CPU second (x), CPU ms per frame."""

    wall: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)
    frame_ms: list[float] = field(default_factory=list)


def rtf_simbody(config: SimConfig, sim_seconds: float, repeats: int) -> Repeats:
    """Real-time factors (wall, CPU) and CPU ms per camera frame of a standing SimBody, per repeat."""
    # A camera frame (1/30 s) runs 25/6 motion frames (8 ms): 4 rows five times, then 5, so the queue neither
    # grows (the driver refuses more than 10 s of rows) nor runs dry.
    rows = [JointTargets(positions=np.tile(stand_pose(), (n, 1))) for n in (4, 4, 4, 4, 4, 5)]
    out = Repeats()
    for _ in range(repeats):
        with SimBody(config) as body:
            body.read()  # first frame: numba's cached kernel loads, nothing to time
            start_sim, clock = body.time, Clock()
            frames = 0
            while body.time - start_sim < sim_seconds:
                body.write(rows[frames % len(rows)])
                body.read()
                frames += 1
            wall, cpu = clock.elapsed()
            out.wall.append((body.time - start_sim) / wall)
            out.cpu.append((body.time - start_sim) / cpu)
            out.frame_ms.append(cpu / frames * 1e3)
    return out


def rtf_bare_physics(physics_hz: int, sim_seconds: float, repeats: int) -> Repeats:
    """Real-time factors (wall, CPU) of stepSimulation alone, same world and standing robot, per repeat."""
    out = Repeats()
    for _ in range(repeats):
        with SimBody(SimConfig(camera=False, physics_hz=physics_hz)) as body:
            step, steps = body.client.stepSimulation, round(sim_seconds * physics_hz)
            clock = Clock()
            for _ in range(steps):
                step()
            wall, cpu = clock.elapsed()
            out.wall.append(sim_seconds / wall)
            out.cpu.append(sim_seconds / cpu)
    return out


def bare_render_ms(renders: int) -> list[float]:
    """CPU ms of each of `renders` TinyRenderer calls from the standing robot's head (no image processing)."""
    with SimBody(SimConfig()) as body:
        body.read()
        camera = body.camera
        assert camera is not None
        eye, rotation = Camera.pose(*body.robot.head_pose())
        times = []
        for _ in range(renders):
            start = time.process_time()
            camera.client.getCameraImage(
                camera.width,
                camera.height,
                view_matrix(eye, rotation),
                camera.projection,
                shadow=0,
                renderer=body.client.ER_TINY_RENDERER,
                flags=body.client.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
            )
            times.append((time.process_time() - start) * 1e3)
    return times


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (under a minute)")
    parser.add_argument("--rates", default="250,500,1000", help="physics rates to measure, Hz, the default first")
    parser.add_argument("--pin", action="store_true", help="pin the process to one CPU")
    args = parser.parse_args(argv)
    rates = [int(r) for r in args.rates.split(",")]
    repeats = 3 if args.quick else 5
    cam_seconds, nocam_seconds = (4.0, 15.0) if args.quick else (15.0, 60.0)
    where = pin_to_one_core() if args.pin else "one thread, not pinned"

    results: dict[str, dict[str, object]] = {}
    for i, hz in enumerate(rates):
        suffix = "" if i == 0 else f"_{hz}hz"
        cam = rtf_simbody(SimConfig(physics_hz=hz), cam_seconds, repeats)
        nocam = rtf_simbody(SimConfig(physics_hz=hz, camera=False), nocam_seconds, repeats)
        bare = rtf_bare_physics(hz, nocam_seconds / 2, repeats)
        results[f"physics_hz{suffix}"] = {"value": float(hz), "unit": "Hz"}
        results |= spread(f"rtf_camera{suffix}", cam.wall, "x")
        results |= spread(f"rtf_camera_cpu{suffix}", cam.cpu, "x")
        results |= spread(f"rtf_no_camera{suffix}", nocam.wall, "x")
        results |= spread(f"rtf_no_camera_cpu{suffix}", nocam.cpu, "x")
        results |= spread(f"baseline_rtf_bare_physics{suffix}", bare.wall, "x")
        results |= spread(f"baseline_rtf_bare_physics_cpu{suffix}", bare.cpu, "x")
        ratio = statistics.median(nocam.cpu) / statistics.median(bare.cpu)
        results[f"ratio_no_camera_vs_bare_physics_cpu{suffix}"] = {"value": ratio, "unit": "ratio"}
        results |= spread(f"frame_cpu_camera{suffix}", cam.frame_ms, "ms")
        results |= spread(f"frame_cpu_no_camera{suffix}", nocam.frame_ms, "ms")
    results |= spread("baseline_bare_render_cpu", bare_render_ms(30 if args.quick else 200), "ms")

    show(f"sim_rtf ({'quick, ' if args.quick else ''}{repeats} repeats, median; {where})", results)
    if results["rtf_no_camera"]["value"] < 0.9 * results["rtf_no_camera_cpu"]["value"]:  # type: ignore[operator]
        print("  warning: wall-clock figures are well below the CPU-time ones: the machine is busy")
    goals = GOALS if rates[0] == SimConfig().physics_hz else []  # the goals are for the default rate
    return finish("sim_rtf", results, goals, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
