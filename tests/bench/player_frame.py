"""Player-frame benchmark: the attacker in play, its Core time per frame and each module's share (issue 13).

    python tests/bench/player_frame.py [--quick] [--seconds S] [--seeds 1 2] [--profile N]

The attacker (player 2, the multi-layer planner) plays on a SimBody with the camera on and vision on its
images, the simulated referee on (it puts the ball back after a goal or an out), game state PLAYING, for
60 s of simulated time (--quick: 15 s) at each fixed seed, in two setups:
- "alone": a Dock attached, no station connected (the player as it runs by itself);
- "station": a real Dock on 127.0.0.1 and a real TCP client, in a process of its own, subscribed to
  every monitor stream (PLAYER_STREAMS) at a rate no stream reaches, reading everything it is sent.
The Core time of a frame is the time of every stage the Core runs in it (its `_run` is timed stage by stage, from
the commands to the outlets and the truth hook), not the body's read, which is the simulator stepping and
rendering. Wall clock (the goals, as PlayerStatus's core_ms), and beside it the Core thread's CPU time (_cpu_: what
a loaded machine's other processes leave out of it). Stages are grouped into modules: vision (vision, perceive), ME
(environment), localization, planner, motion (observe, motion, write), outlets (report, tell, publish, the truth
hook, send) and other (commands, game, change_ends, mates). Figures per setup: the median and 99th percentile of
the Core time (ms), each module's median ms a frame and share of the mean Core time, the out-of-reach share of the
walk's inverse-kinematics calls (PlayerStatus's ik_out_of_reach / ik_calls). Each module's median CPU ms a frame is
printed beside its wall time (_cpu_ms_median), and at the end the judged wall figures beside the CPU ones, with the
machine's load: on a loaded machine wall time is inflated, judge progress by the CPU time.

Inverse kinematics, in the same run: the nearest reachable point for out-of-reach targets, the shipped
one (kinematics.inverse: shell clamp, then the compiled search) against the Python lstsq descent it
replaced (tests/ik_baseline.py), per call (median over many calls), on two sets of targets: random points
in a 0.4 m cube around each rotator axis (mostly beyond a joint's limit: the compiled search) and the
default walk's locus as drawn before it was clipped to the legs' reach (too near: the shell clamp).

Goals (on the "station" setup, the issue's "all modules, outlets included"): median Core time <= 3 ms,
p99 <= 6 ms, under 1 % of the IK calls out of reach; the nearest reachable point in at most 20 us a call
(random targets, the harder set). --quick judges the medians and the IK time; the p99 of 450 frames at one
seed and the out-of-reach share of 15 s of play are printed but not judged.
--profile N: then a run of N frames of the station setup with the Core's stages under cProfile (the body's
read not), the top functions printed in ms a frame; that run gives no figures.
Results: tests/bench/results/player_frame.json (name -> {value, unit}); exit 1 if a judged goal is NOT met.
"""

from __future__ import annotations

import argparse
import cProfile
import math
import multiprocessing
import os
import pstats
import statistics
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import numpy as np
from harness import Goal, finish, percentile, put, show  # before anything of ours: puts the repository on sys.path

from player.__main__ import truth_monitor
from player.core import Core
from player.dock import Dock
from player.motion.kinematics import body_from_ground, inverse, leg_geometry
from player.motion.walk import WalkEngine, WalkVelocity
from player.motion.walk_params import load_walk_params
from player.planner.planner import MultiLayerPlanner
from protocol import robot
from protocol.framing import Connection, ConnectionClosed
from protocol.messages import PLAYER_STREAMS, Subscribe
from sim.body import SimBody
from sim.config import SimConfig
from sim.referee import Referee
from tests.ik_baseline import nearest_reachable_descent

SETUPS = ("alone", "station")
MODULES: dict[str, tuple[str, ...]] = {
    "vision": ("vision", "perceive"),
    "me": ("environment",),
    "localization": ("localization",),
    "planner": ("planner",),
    "motion": ("observe", "motion", "write"),
    "outlets": ("report", "tell", "publish", "truth", "send"),
    "other": ("commands", "game", "change_ends", "mates"),
}
CPU = "cpu:"  # a frame's key for a stage's CPU time: CPU + stage
WARM_UP = 1.0  # s of play before timing: numba kernels loaded, the station's subscription in place
IK_RANDOM = 2000  # random targets per leg for the shipped IK (the baseline gets IK_BASELINE of them)
IK_BASELINE = 60
GOALS = [
    Goal("station_core_ms_median", "<=", 3.0, "median Core time, attacker playing, station subscribed, ms"),
    Goal(
        "station_core_ms_p99",
        "<=",
        6.0,
        "p99 Core time, attacker playing, station subscribed, ms",
        quick=False,
        why_not_quick="450 frames at one seed: a p99 of 4 frames",
    ),
    Goal(
        "station_out_of_reach_share",
        "<",
        1.0,
        "walk IK calls out of reach while playing, %",
        quick=False,
        why_not_quick="15 s of play is a quarter of the minute the goal is about",
    ),
    Goal("ik_nearest_us_random", "<=", 20.0, "nearest reachable point, out-of-reach random targets, us a call"),
]


class StageTimer:
    """Times every stage a Core runs (its `_run`, replaced on the instance), per frame; nested calls (a
    command answered inside the `commands` stage) count once, in the outer stage."""

    def __init__(self, core: Core, profiler: cProfile.Profile | None = None) -> None:
        self._run: Callable[..., Any] = core._run
        self.profiler = profiler  # enabled in the stages only (not in the simulator's read)
        self._depth = 0
        self.frame: dict[str, float] = defaultdict(float)  # s, this frame's stages
        self.stage_cpu: dict[str, float] = defaultdict(float)  # s, this thread's CPU time in each of them
        self.cpu = 0.0  # s, this thread's CPU time in this frame's stages (what other processes' load leaves out)
        core._run = self._timed  # type: ignore[method-assign]

    def _timed(self, stage: str, fn: Callable[..., Any], *args: Any) -> Any:
        self._depth += 1
        if self.profiler is not None and self._depth == 1:
            self.profiler.enable()
        started, cpu = time.perf_counter(), time.thread_time()
        try:
            return self._run(stage, fn, *args)
        finally:
            self._depth -= 1
            if self._depth == 0:
                self.frame[stage] += time.perf_counter() - started
                used = time.thread_time() - cpu
                self.cpu += used
                self.stage_cpu[stage] += used
                if self.profiler is not None:
                    self.profiler.disable()

    def take(self) -> dict[str, float]:
        """The frame's stage times (s), its CPU time (s, under "cpu") and each stage's (under "cpu:" + stage),
        and a fresh frame."""
        out = {**self.frame, "cpu": self.cpu, **{CPU + stage: v for stage, v in self.stage_cpu.items()}}
        self.frame, self.stage_cpu, self.cpu = defaultdict(float), defaultdict(float), 0.0
        return out


class Station:
    """A station in a process of its own (as a real one is: its decoding takes no time from the player's
    process): a TCP client on the dock subscribed to every monitor stream, reading all it is sent."""

    def __init__(self, port: int) -> None:
        context = multiprocessing.get_context("spawn")
        self._stop = context.Event()
        self._received = context.Value("q", 0)
        self._subscribed = context.Event()
        self._process = context.Process(target=_station, args=(port, self._stop, self._subscribed, self._received))
        self._process.start()
        if not self._subscribed.wait(60):
            raise RuntimeError("the station process did not subscribe within 60 s")

    def close(self) -> int:
        """Stop the station; how many messages it received."""
        self._stop.set()
        self._process.join(10)
        return int(self._received.value)


def _station(port: int, stop: Any, subscribed: Any, received: Any) -> None:
    """The station process: connect, subscribe to every stream, read until `stop`, counting in `received`."""
    conn = Connection.connect("127.0.0.1", port)
    conn.client_handshake("station", "player_frame bench")
    conn.send(Subscribe({stream: 1000.0 for stream in PLAYER_STREAMS}))
    subscribed.set()
    try:
        while not stop.is_set():
            try:
                conn.receive(timeout=0.2)
                received.value += 1
            except TimeoutError:
                continue
    except (ConnectionClosed, OSError):
        pass
    finally:
        conn.close()


def play(seed: int, seconds: float, setup: str, profiler: cProfile.Profile | None = None) -> dict[str, Any]:
    """The attacker in play for `seconds` of simulated time: per-frame stage times and the IK counts (with
    `profiler`, the stages profiled: their times then are cProfile's, not for the figures)."""
    body = SimBody(SimConfig(seed=seed, camera=True))
    body.referee = Referee()
    core = Core(body, planner=MultiLayerPlanner(), seed=seed)  # no Communication: PLAYING, player 2 (the attacker)
    core.add_hook("truth", truth_monitor(body))
    dock = Dock(name="bench", team=1, number=2, streams=PLAYER_STREAMS, commands=core.commands.names, port=0)
    dock.start()
    core.dock = dock
    station = Station(dock.port) if setup == "station" else None
    timer = StageTimer(core)
    frames: list[dict[str, float]] = []
    try:
        while core.frame is None or core.frame.time < WARM_UP:
            core.step()
        timer.take()
        timer.profiler = profiler  # after the warm-up
        calls0, out0 = core.motion.reach.calls, core.motion.reach.out_of_reach
        end = core.frame.time + seconds
        while core.frame.time < end:
            core.step()
            frames.append(timer.take())
        status = core.status()
    finally:
        received = station.close() if station is not None else 0
        dock.stop()
        body.close()
    return {
        "frames": frames,
        "ik_calls": status.ik_calls - calls0,
        "ik_out_of_reach": status.ik_out_of_reach - out0,
        "received": received,
        "dropped": status.dropped,
    }


def show_profile(profiler: cProfile.Profile, frames: int) -> None:
    """The functions that take most of the profiled frames' time, in ms a frame (own time, then with callees)."""
    stats = pstats.Stats(profiler)
    rows = sorted(stats.stats.items(), key=lambda kv: -kv[1][2])[:30]  # type: ignore[attr-defined]
    print(f"\nprofile over {frames} frames: ms a frame, own and with callees (cProfile inflates both)")
    for (path, line, name), (_, calls, own, cumulative, _) in rows:
        short = path.split("/work/")[-1] if "/work/" in path else path
        times = f"{own * 1000 / frames:7.3f} {cumulative * 1000 / frames:7.3f}  {calls / frames:8.1f}/frame"
        print(f"  {times}  {name} ({short}:{line})")


def summarise(figures: dict[str, dict[str, object]], setup: str, runs: list[dict[str, Any]]) -> None:
    """The Core time and module figures of one setup over its runs (every frame of every seed together)."""
    frames = [f for run in runs for f in run["frames"]]
    core_ms = [sum(v for k, v in f.items() if not k.startswith("cpu")) * 1000 for f in frames]
    cpu_ms = [f["cpu"] * 1000 for f in frames]
    put(figures, f"{setup}_core_cpu_ms_median", statistics.median(cpu_ms), "ms")
    put(figures, f"{setup}_core_cpu_ms_p99", percentile(cpu_ms, 0.99), "ms")
    put(figures, f"{setup}_core_ms_median", statistics.median(core_ms), "ms")
    put(figures, f"{setup}_core_ms_p99", percentile(core_ms, 0.99), "ms")
    put(figures, f"{setup}_core_ms_mean", statistics.fmean(core_ms), "ms")
    put(figures, f"{setup}_frames", len(frames), "frames")
    mean_total = statistics.fmean(core_ms)
    for module, stages in MODULES.items():
        ms = [sum(f.get(s, 0.0) for s in stages) * 1000 for f in frames]
        cpu = [sum(f.get(CPU + s, 0.0) for s in stages) * 1000 for f in frames]
        put(figures, f"{setup}_{module}_ms_median", statistics.median(ms), "ms")
        put(figures, f"{setup}_{module}_cpu_ms_median", statistics.median(cpu), "ms")
        put(figures, f"{setup}_{module}_share", 100 * statistics.fmean(ms) / mean_total, "%")
    calls = sum(run["ik_calls"] for run in runs)
    out = sum(run["ik_out_of_reach"] for run in runs)
    put(figures, f"{setup}_ik_calls", calls, "calls")
    put(figures, f"{setup}_out_of_reach_share", 100 * out / calls if calls else math.nan, "%")
    if setup == "station":
        put(figures, "station_messages_received", sum(run["received"] for run in runs), "messages")
        put(figures, "station_messages_dropped", sum(run["dropped"] for run in runs), "messages")


def ik_timing(figures: dict[str, dict[str, object]], quick: bool) -> None:
    """The nearest reachable point per call, shipped against the old descent, on out-of-reach targets."""
    rng = np.random.default_rng(13)
    engine = WalkEngine(load_walk_params())
    sets: dict[str, dict[str, list[tuple[float, float, float]]]] = {"random": {}, "locus": {}}
    for leg in robot.LEGS:
        g = leg_geometry(leg)
        cube = [tuple(map(float, p)) for p in rng.uniform(-0.2, 0.2, (IK_RANDOM // (4 if quick else 1), 3))]
        sets["random"][leg] = [t for t in cube if inverse(g, t).clamped]
        velocities = (WalkVelocity(0.25, 0, 0), WalkVelocity(0, 0.12, 1.2))
        drawn = [p for v in velocities for p in engine.locus_points(leg, v, clip=False)]
        sets["locus"][leg] = [t for t in (_body_target(engine, leg, p) for p in drawn) if inverse(g, t).clamped]
    for name, targets in sets.items():
        shipped: list[float] = []
        old: list[float] = []
        for leg, points in targets.items():
            g = leg_geometry(leg)
            for t in points:
                started = time.perf_counter()
                inverse(g, t)
                shipped.append(time.perf_counter() - started)
            for t in points[: IK_BASELINE // (4 if quick else 1)]:
                started = time.perf_counter()
                nearest_reachable_descent(g, t)
                old.append(time.perf_counter() - started)
        put(figures, f"ik_nearest_us_{name}", statistics.median(shipped) * 1e6, "us")
        put(figures, f"ik_nearest_us_{name}_baseline", statistics.median(old) * 1e6, "us")
        put(figures, f"ik_nearest_speedup_{name}", statistics.median(old) / statistics.median(shipped), "x")
        put(figures, f"ik_nearest_calls_{name}", len(shipped), "calls")


def _body_target(engine: WalkEngine, leg: str, point: tuple[float, float, float]) -> tuple[float, float, float]:
    """A walk-frame paw point as the leg's IK target (from the rotator axis, body frame), as the manager makes it."""
    sx, sy, sz = engine.shoulders[leg]
    return body_from_ground(engine.pitch, (point[0] - sx, point[1] - sy, point[2] - sz))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="15 s of play at one seed, fewer IK targets")
    parser.add_argument("--seconds", type=float, default=None, help="simulated seconds of play per run")
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help="seeds (default 1 2; quick: 1)")
    parser.add_argument("--profile", type=int, default=0, metavar="N", help="then cProfile N frames (station setup)")
    args = parser.parse_args()
    seconds = args.seconds if args.seconds is not None else (15.0 if args.quick else 60.0)
    seeds = args.seeds if args.seeds is not None else ([1] if args.quick else [1, 2])
    figures: dict[str, dict[str, object]] = {}
    ik_timing(figures, args.quick)
    show("inverse kinematics, out-of-reach targets (median per call):", figures)
    for setup in SETUPS:
        runs = [play(seed, seconds, setup) for seed in seeds]
        summarise(figures, setup, runs)
        title = f"\n{setup}: {seconds:g} s of play at seeds {', '.join(map(str, seeds))}"
        show(title, figures, [n for n in figures if n.startswith(setup + "_")])
    put(figures, "seconds_per_run", seconds, "s")
    if args.profile:  # its own run: cProfile slows what it watches
        profiler = cProfile.Profile()
        profiled = play(seeds[0], args.profile / robot.CAMERA_FPS, "station", profiler)
        show_profile(profiler, len(profiled["frames"]))
    wall_and_cpu(figures)
    return finish("player_frame", figures, GOALS, quick=args.quick)


def wall_and_cpu(figures: dict[str, dict[str, object]]) -> None:
    """The judged wall-clock figures with the Core thread's CPU time beside them: on a loaded machine the wall
    clock also holds the time other processes took the core from the player, the CPU time does not."""
    print(f"\nstation setup, wall clock (the goals) and CPU time beside it (load average {os.getloadavg()[0]:.1f}):")
    for figure in ("median", "p99"):
        wall, cpu = figures[f"station_core_ms_{figure}"]["value"], figures[f"station_core_cpu_ms_{figure}"]["value"]
        print(f"  Core time {figure:<6}  wall {wall:7.3f} ms   CPU {cpu:7.3f} ms")


if __name__ == "__main__":
    sys.exit(main())
