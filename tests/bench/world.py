"""The shared world (cerberus-sim) and its body links: what a player over the link costs, how fast worlds of
2 and 8 robots run, the link's own overhead, and a player killed and restarted.

    python tests/bench/world.py [--quick] [--exact-lockstep] [--rows one,link,eight_model,restart,two,eight_cameras]
    python tests/bench/world.py --quick --rows eight_run     # eight player processes: long

Rows (issue 14):
- `one_*`: one robot, its camera and a full player's Core (vision, localization, planner: the soccer
  planner's attacker), over the body link (the world a `cerberus-sim` process, the Core here, on a
  RemoteBody) against `--sim` in process (SimBody), the same seed, interleaved repeats. Real-time factors
  per wall second and per CPU second (of every process involved: the world's too). The goal is on
  `one_cost_ratio_link_over_sim`: simulated s per CPU s the world and the player take in all, against --sim's
  (the machine is shared: wall time moves with the others' load). The link run does not subscribe to the world's
  truth but for its last TRUTH_FRAMES frames (to compare the poses): a station watching costs the world the
  truth's encoding and a writer's thread every frame (about 0.5 ms of CPU), which is no cost of the link, and
  --sim in process publishes no truth; so both runs pay for the robot, its camera, the Core and (the link) the
  link alone; `one_ratio_link_over_sim_cpu` (the frame
  model below) and `one_ratio_link_over_sim_cpu_overlap` (its best case) are shown beside it. `one_pose_gap`
  is how far the two runs end apart (the world's robot draws its own noise, and pipelined its targets start a
  frame later:
  tests/test_world_server_players shows the link itself changes nothing against the Arena in process).
- `two_*`: two robots with cameras (red 1 and 2: the goalie and the attacker), two `cerberus-player --body`
  processes, lockstep; the world in this process. Real-time factor over a window after both claimed.
- `eight_model_*`: eight robots with `--percepts model` (no images), eight light players (threads here that
  answer each frame with the stand pose at once), the world a `cerberus-sim` process. `*_stage_*`: where the
  world's frame goes (WorldStatus.stage_ms, sim/stage_times.py), in this row, `two` and `eight_run`.
- `link_*`: the body link's overhead per frame (in the exact lockstep, the world idle meanwhile): the world's
  time from sending a frame to the answer back, with a light player that answers at once (its own time,
  decoding aside, is nil), for camera frames and model frames.
- `restart_*`: a `cerberus-player --body` killed (SIGKILL) mid-run: the world's frames during the gap (it
  never stops), and the time until a restarted player has claimed the robot again, from its start.
- `eight_cameras_*` (projection): physics of eight robots per frame, the render of one camera, sensing and
  encoding eight frames, and a render worker's fixed cost per frame (mirroring every robot, the request and
  the reply through a pipe), measured in process; the CPU budget per simulated second and the real-time factor
  they give on 2 and on 16 cores (a camera per render worker, each paying its fixed cost in full; players on
  cores of their own; the world's physics, sensing, encoding and sending serial; bounded by 16 / total CPU).
- `eight_run_*` (long: eight player processes; not in the default rows): eight robots with cameras, eight
  `cerberus-player --body` (full vision, the soccer planner, PLAYING), lockstep, the world a `cerberus-sim`
  process with a render worker per core but its own; CPU s per simulated s of the world, its workers and each
  player, and the real-time factors they give here and on 16 cores.

The world is pipelined (sim/server.py: frame n+1 is made while the players think about frame n), so part of
its work and its players' overlap. A frame then takes max(W_prepare, P + L) + W_serial (`frame_ms`): W_prepare
the world's stages that make the next frame (commands, physics, truth, cameras, sensing, encoding, and its other
threads' CPU: the links' readers and writers share its interpreter), P the slowest player's CPU ms per frame, L
the link's round trip (the `link` row's link_reply), W_serial the stages between the answers and the next
preparation (answers, sending); all the work shares the cores. `*_rtf_cpu` is the
real-time factor that gives on an idle machine of this one's cores, from the world's WorldStatus.stage_ms;
`*_rtf_cpu_overlap` (`rtf_per_cpu`: the slower of the whole world and the slowest player) is the best case,
shown beside it, with the wall-clock figures. `--exact-lockstep` runs the worlds in the exact lockstep instead
(the world and its players take turns: W_prepare + P + L + W_serial), to compare.
Results: tests/bench/results/world.json.
"""

from __future__ import annotations

import argparse
import functools
import math
import multiprocessing
import os
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from harness import Goal, finish, put, show, spread  # first: puts the repository on sys.path

from player.__main__ import build_core
from player.remote_body import RemoteBody
from protocol.body_link import MAX_FRAME, BodyFrame, BodyTargets, WorldStatus, claim_robot
from protocol.framing import Connection, ConnectionClosed, Outgoing
from protocol.messages import Subscribe, WorldTruth
from sim.arena import Arena, ArenaConfig
from sim.body import SimBody
from sim.config import SimConfig
from sim.render_pool import CAMERA_POSE, SEQUENCE_BYTES, VIEW_BYTES, build_mirror, mirror, world_state
from sim.server import WorldOptions
from sim.stage_times import OTHER_THREADS, WAITING
from tests.world_rig import STAND, Daemon, RunningWorld, latest, station_link

SEED = 5
#: The `one` row's link run subscribes to the world's truth (its robot's pose at the end) for its last frames only:
#: a station watching (encoding the truth and sending it every frame, about 0.5 ms of the world's CPU a frame) is
#: no cost of the link, and --sim in process publishes none.
TRUTH_FRAMES = 3
START = (-1.0, 0.0, 0.0)  # m, m, rad: SimBody's start pose, given to the world's robot too
ROWS = ("link", "one", "eight_model", "restart", "two", "eight_cameras", "eight_run")
DEFAULT_ROWS = ROWS[:-1]  # eight_run (eight player processes) is run when asked for
CORES = len(os.sched_getaffinity(0))  # cores this process may run on: what the real-time factors per CPU s assume
EXACT: list[str] = []  # cerberus-sim's options for the lockstep asked (main: --exact-lockstep)
FRAME_MS = 1000.0 / 30  # ms of a camera frame, simulated
PLAYER_MS = 3.0  # CPU ms a full player takes per frame (the figure), when the `one` row is not run
WARM_FRAMES = 30  # frames every player of `two` and `eight_run` answers before it is timed
CLOCK_TICK = 1.0 / os.sysconf("SC_CLK_TCK")  # s per tick of /proc's CPU times
#: Stages of the world's frame (sim/stage_times.py) that make the next frame, pipelined while the players think
#: about the last one (with the world's other threads: the links' readers and writers share its interpreter and
#: run meanwhile); and those between the answers and the next preparation (the world's alone).
PREPARE_STAGES = ("commands", "physics", "truth", "cameras", "sensing", "encoding", OTHER_THREADS)
SERIAL_STAGES = ("answers", "sending")
#: The real-time goals are judged per CPU second of the processes of ours involved (the world's, the players'),
#: with the frame model above (`frame_ms`): what an idle machine gives, whatever the others' load here does to the
#: wall-clock figures (shown beside them).
GOALS = [
    Goal(
        "one_cost_ratio_link_over_sim",
        ">=",
        0.8,
        "one robot over the body link: at least 0.8x of --sim's simulated s per CPU s (all the CPU both take)",
    ),
    Goal(
        "two_rtf_cpu",
        ">=",
        1.5,
        "two robots with cameras, two players, lockstep: at least 1.5x real time (per CPU second)",
    ),
    Goal(
        "eight_model_rtf_cpu",
        ">=",
        2.0,
        "eight robots with --percepts model: at least 2x real time (per CPU second, light players)",
    ),
    Goal("link_reply_camera_ms", "<", 1.0, "the body link's overhead per camera frame: median under 1 ms"),
    Goal("restart_claim_s", "<", 5.0, "a restarted player claims its robot again within 5 s of its start"),
    # Judged on the wall clock, as the issue asks: honest on an idle machine only (the others' load slows it).
    Goal(
        "eight_run_rtf",
        ">=",
        0.4,
        "eight robots with cameras, eight players (full vision and planner), lockstep: at least 0.4x real time "
        "(wall clock, an idle machine)",
    ),
]


def goals_of(rows: list[str]) -> list[Goal]:
    """The goals of the rows run (a goal's figure starts with its row's name); those of the others are skipped."""
    return [goal for goal in GOALS if any(goal.figure.startswith(f"{row}_") for row in rows)]


def rtf_per_cpu(world: float, players: float, slowest: float) -> float:
    """The real-time factor an idle machine of CORES cores gives, from CPU s per simulated s of the world, of all
    its players and of the slowest player (or of one process of light players): pipelined, the world's work and
    its players' overlap and the slower of the two sets the pace; in the exact lockstep they take turns. Either
    way all the work shares the cores."""
    turn = world + slowest if EXACT else max(world, slowest)
    return min(1 / turn, CORES / (world + players))


def frame_ms(prepare: float, player: float, link: float, serial: float) -> float:
    """ms of a frame, pipelined: the world prepares the next frame (`prepare` ms) while the slowest player thinks
    (`player` ms) and the link carries the frame and the answer (`link` ms), then takes the answers and sends
    (`serial` ms). In the exact lockstep they take turns."""
    if EXACT:
        return prepare + player + link + serial
    return max(prepare, player + link) + serial


def staged_rtf(stages: dict[str, float], player: float, link: float, cpu_per_sim_s: float, cores: int = CORES) -> float:
    """The real-time factor on an idle machine of `cores` cores, from the world's `stages` (CPU ms per frame, as
    WorldStatus.stage_ms), the slowest player's and the link's ms per frame and all the CPU s per simulated s the
    run takes."""
    prepare = sum(stages.get(stage, 0.0) for stage in PREPARE_STAGES)
    serial = sum(stages.get(stage, 0.0) for stage in SERIAL_STAGES)
    return min(FRAME_MS / frame_ms(prepare, player, link, serial), cores / cpu_per_sim_s)


def scaled(stages: dict[str, float], world_ms: float) -> dict[str, float]:
    """`stages` (WorldStatus.stage_ms) with their CPU ms scaled to add up to `world_ms` per frame (the waiting
    dropped)."""
    cpu = {stage: ms for stage, ms in stages.items() if stage != WAITING}
    total = sum(cpu.values())
    return {stage: ms * world_ms / total for stage, ms in cpu.items()} if total > 0 else {}


def cpu_of(pid: int) -> float:
    """CPU s (user + system) a process has used so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) * CLOCK_TICK


def sim_process(*options: str) -> tuple[Daemon, int, int]:
    """A cerberus-sim process on free ports: it, its body link port and its station link port."""
    exact = EXACT if "--exact-lockstep" not in options else []
    world = Daemon("-m", "sim", "--port", "0", "--seed", str(SEED), "--log-level", "WARNING", *exact, *options)
    port = int(world.wait_line(r"world on [\d.]+:(\d+)").group(1))
    station = int(world.wait_line(r"station link on [\d.]+:(\d+)").group(1))
    return world, port, station


# --- one robot: over the link against --sim ------------------------------------------------------------


def run_core(
    body, frames: int, world_pid: int | None = None, before_last: Callable[[], None] = lambda: None
) -> tuple[float, float, float, float]:
    """A full player's Core on `body` for `frames` camera frames: (simulated s, wall s, CPU s of this process,
    CPU s of the world's process `world_pid` meanwhile, 0 without one). `before_last` is called before the last
    TRUTH_FRAMES frames."""
    core = build_core(body)
    core.step()  # the first frame: kernels load, nothing to time
    first = core.frame.time
    world = 0.0 if world_pid is None else cpu_of(world_pid)
    wall, cpu = time.perf_counter(), time.process_time()
    for i in range(frames):
        if i == frames - TRUTH_FRAMES:
            before_last()
        core.step()
    world = 0.0 if world_pid is None else cpu_of(world_pid) - world
    return core.frame.time - first, time.perf_counter() - wall, time.process_time() - cpu, world


def truth_and_status(watch: Connection, within: float) -> tuple[WorldTruth | None, WorldStatus | None]:
    """The last WorldTruth and the last WorldStatus received on `watch` within `within` s (None: none came)."""
    truth, status, deadline = None, None, time.monotonic() + within
    while (remaining := deadline - time.monotonic()) > 0:
        try:
            msg = watch.receive(remaining).message
        except TimeoutError:
            break
        truth = msg if isinstance(msg, WorldTruth) else truth
        status = msg if isinstance(msg, WorldStatus) else status
    return truth, status


def one_robot(frames: int, repeats: int, placement: Path, link_ms: float) -> dict[str, dict[str, object]]:
    sim_wall, sim_cpu, link_wall, link_cpu, link_cost, player_ms, gaps = [], [], [], [], [], [], []
    link_overlap: list[float] = []
    for _ in range(repeats):
        with SimBody(SimConfig(seed=SEED, start_pose=START)) as body:
            simulated, wall, cpu, _ = run_core(body, frames)
            sim_pose = body.ground_truth().robot
        sim_wall.append(simulated / wall)
        sim_cpu.append(simulated / cpu)
        # A long step timeout: the world waits while the Core is built, as SimBody does.
        world, port, station_port = sim_process(
            "--red", "1", "--blue", "0", "--placement", str(placement), "--step-timeout", "30"
        )
        try:
            # The truth only for the last frames (for the pose gap): --sim publishes none (see the docstring).
            watch = station_link(station_port, {WorldStatus.TYPE: 10.0})
            body = RemoteBody("127.0.0.1", port, 1, 1)
            subscribe = functools.partial(watch.send, Subscribe({WorldTruth.TYPE: 1000.0}))
            simulated, wall, cpu, world_cpu = run_core(body, frames, world.process.pid, subscribe)
            truth, status = truth_and_status(watch, 0.5)
            body.close()
            watch.close()
        finally:
            world.stop()
        link_wall.append(simulated / wall)
        # The last WorldStatus's stages cover its last second of wall time, which a quick run's first frames (the
        # first renders) may weigh on: their shares are kept, scaled to the world's CPU over the timed frames.
        stages = (status.stage_ms if status is not None else None) or {}
        stages = scaled(stages, world_cpu / frames * 1e3)
        link_cpu.append(staged_rtf(stages, cpu / frames * 1e3, link_ms, (world_cpu + cpu) / simulated))
        link_overlap.append(rtf_per_cpu(world_cpu / simulated, cpu / simulated, cpu / simulated))
        link_cost.append(simulated / (cpu + world_cpu))  # all the CPU it takes, overlapped or not
        player_ms.append(cpu / frames * 1e3)
        if truth is not None:
            pose = truth.robots[0].pose
            gaps.append(math.hypot(pose.x - sim_pose.x, pose.y - sim_pose.y))
    out = spread("one_rtf_sim", sim_wall, "x") | spread("one_rtf_link", link_wall, "x")
    out |= spread("one_rtf_sim_cpu", sim_cpu, "x") | spread("one_rtf_link_cpu", link_cpu, "x")
    put(out, "one_ratio_link_over_sim", statistics.median(link_wall) / statistics.median(sim_wall), "ratio")
    out |= spread("one_rtf_link_cpu_overlap", link_overlap, "x (best case)")
    put(out, "one_ratio_link_over_sim_cpu", statistics.median(link_cpu) / statistics.median(sim_cpu), "ratio")
    ratio = statistics.median(link_overlap) / statistics.median(sim_cpu)
    put(out, "one_ratio_link_over_sim_cpu_overlap", ratio, "ratio (best case)")
    # What the link costs: simulated s per CPU s of the world and the player together, against --sim's.
    put(out, "one_cost_ratio_link_over_sim", statistics.median(link_cost) / statistics.median(sim_cpu), "ratio")
    out |= spread("one_player_cpu_ms", player_ms, "CPU ms per frame")
    put(out, "one_pose_gap", statistics.median(gaps) if gaps else None, "m")
    put(out, "one_frames", frames, "frames")
    return out


# --- two robots, two player processes --------------------------------------------------------------------


def player_process(port: int, team: int, number: int, *options: str) -> Daemon:
    """A cerberus-player driving robot `team`-`number` of the world on `port` (its dock on a free port)."""
    return Daemon(
        "-m",
        "player",
        "--body",
        f"tcp://127.0.0.1:{port}",
        "--team",
        str(team),
        "--number",
        str(number),
        "--port",
        "0",
        "--console-port",
        "-1",
        "--log-level",
        "WARNING",
        *options,
    )


def two_players(window: float, link_ms: float) -> dict[str, dict[str, object]]:
    out: dict[str, dict[str, object]] = {}
    config = ArenaConfig(red=2, blue=0, seed=SEED)  # the goalie and the attacker of one team
    # A long step timeout, as eight_run's: on a loaded machine a player late past the default second would have its
    # frames dropped, and a world that draws no camera for it measures nothing of what a frame costs.
    options = WorldOptions(percepts="camera", wait_players=2, pipeline=not EXACT, step_timeout=30.0)
    with RunningWorld(config, options) as world:
        players = [player_process(world.server.port, 1, number, "--state", "PLAYING") for number in (1, 2)]
        try:
            for p in players:
                p.wait_line("drives", timeout=180)
            # Both past their first frames (kernels load; a player late past the step timeout has its frames
            # dropped, and a world that draws no camera for it runs fast): not timed.
            deadline = time.monotonic() + 600  # a loaded machine and a cold numba cache: minutes
            while min(r.answered for r in world.server.status().robots) < WARM_FRAMES:
                if time.monotonic() > deadline:  # timing players that do not answer measures nothing
                    raise RuntimeError(f"two: the players did not answer {WARM_FRAMES} frames within 600 s")
                time.sleep(0.2)
            before = world.server.status()
            frame0, wall0 = world.arena.frame, time.perf_counter()
            cpu0 = [cpu_of(p.process.pid) for p in players] + [time.process_time()]
            time.sleep(window)
            frames, wall = world.arena.frame - frame0, time.perf_counter() - wall0
            cpu = [cpu_of(p.process.pid) for p in players] + [time.process_time()]
            status = world.server.status()
        finally:
            for p in players:
                p.stop()
    simulated = frames / 30
    world_cpu = (cpu[2] - cpu0[2]) / simulated
    each = [(cpu[i] - cpu0[i]) / simulated for i in range(2)]
    players_cpu = sum(each)
    put(out, "two_rtf", simulated / wall, "x")
    stages, cores = status.stage_ms or {}, f"on {CORES} cores"
    put(out, "two_rtf_cpu", staged_rtf(stages, max(each) * FRAME_MS, link_ms, world_cpu + players_cpu), f"x ({cores})")
    put(out, "two_rtf_cpu_overlap", rtf_per_cpu(world_cpu, players_cpu, max(each)), f"x (best case, {cores})")
    put(out, "two_cpu_per_sim_s_world", world_cpu, "CPU s")
    put(out, "two_cpu_per_sim_s_players", players_cpu, "CPU s")
    put(out, "two_late", sum(r.late for r in status.robots) - sum(r.late for r in before.robots), "frames")
    put(out, "two_dropped", sum(r.dropped for r in status.robots) - sum(r.dropped for r in before.robots), "frames")
    put(out, "two_world_step_ms", status.step_ms, "ms")
    put_stages(out, "two", status)
    return out


# --- light players: eight robots on the sensor model, and the link's overhead -----------------------------------


def light_player(port: int, team: int, number: int, stop: threading.Event) -> None:
    """Claim a robot and answer every frame with the stand pose at once, until `stop`."""
    conn = Connection.connect("127.0.0.1", port)
    try:
        claim_robot(conn, team, number, name="light")
        while not stop.is_set():
            try:
                msg = conn.receive(0.5).message
            except TimeoutError:
                continue
            if isinstance(msg, BodyFrame):
                conn.send(BodyTargets(msg.sensor.frame, STAND))
    except (ConnectionClosed, OSError):
        pass
    finally:
        conn.close()


def watch_window(
    watch: Connection, window: float, pids: list[int], simulated: float = 0.0
) -> tuple[float, float, list[float], WorldStatus]:
    """Over `window` s of wall time (and at least `simulated` s of the world's) from the next WorldTruth on
    `watch`: the simulated s and the wall s that passed, the CPU s each process of `pids` took meanwhile (0: this
    one), and the world's last WorldStatus."""

    def cpu() -> list[float]:
        return [cpu_of(pid) if pid else time.process_time() for pid in pids]

    first = None
    while first is None:
        first = latest(watch, WorldTruth, 1.0)
    cpu0, wall0 = cpu(), time.perf_counter()
    last, status = first, None
    while time.perf_counter() < wall0 + window or last.time - first.time < simulated or status is None:
        msg = watch.receive(30.0).message
        if isinstance(msg, WorldTruth):
            last = msg
        elif isinstance(msg, WorldStatus):
            status = msg
    wall, used = time.perf_counter() - wall0, [b - a for a, b in zip(cpu0, cpu())]
    return last.time - first.time, wall, used, status


def light_world(robots: list[tuple[int, int]], window: float, *options: str) -> tuple[float, WorldStatus, float, float]:
    """A cerberus-sim process with light players on `robots` (team, number): its real-time factor over `window`
    s of wall time, its last WorldStatus, and the CPU s per simulated s of the world and of the light players
    (this process: the station's reading too)."""
    world, port, station_port = sim_process("--wait-players", str(len(robots)), *options)
    stop = threading.Event()
    threads = [threading.Thread(target=light_player, args=(port, t, n, stop), daemon=True) for t, n in robots]
    try:
        watch = station_link(station_port, {WorldTruth.TYPE: 1000.0, WorldStatus.TYPE: 10.0})
        for t in threads:
            t.start()
        simulated, wall, (cpu, players), status = watch_window(watch, window, [world.process.pid, 0])
        watch.close()
    finally:
        stop.set()
        for t in threads:
            t.join(5)
        world.stop()
    return simulated / wall, status, cpu / simulated, players / simulated


def eight_model(window: float, link_ms: float) -> dict[str, dict[str, object]]:
    robots = [(team, n) for team in (1, 2) for n in range(1, 5)]
    rtf, status, cpu, players = light_world(robots, window, "--percepts", "model")
    out: dict[str, dict[str, object]] = {}
    put(out, "eight_model_rtf", rtf, "x")
    # The light players are threads of one process: the slowest "player" is all of them.
    stages, cores = status.stage_ms or {}, f"on {CORES} cores"
    put(out, "eight_model_rtf_cpu", staged_rtf(stages, players * FRAME_MS, link_ms, cpu + players), f"x ({cores})")
    put(out, "eight_model_rtf_cpu_overlap", rtf_per_cpu(cpu, players, players), f"x (best case, {cores})")
    put(out, "eight_model_world_cpu_per_sim_s", cpu, "CPU s")
    put(out, "eight_model_players_cpu_per_sim_s", players, "CPU s")
    put(out, "eight_model_world_step_ms", status.step_ms, "ms")
    put(out, "eight_model_late", sum(r.late for r in status.robots), "frames")
    put_stages(out, "eight_model", status)
    return out


def link_overhead(window: float) -> dict[str, dict[str, object]]:
    out: dict[str, dict[str, object]] = {}
    for mode in ("camera", "model"):
        # In the exact lockstep: pipelined, the world makes its next frame meanwhile, and the answer waits for
        # the link's reader to get a turn of the interpreter (what is measured is then the world's work, not the link).
        options = ("--red", "1", "--blue", "0", "--percepts", mode, "--exact-lockstep")
        _, status, _, _ = light_world([(1, 1)], window, *options)
        put(out, f"link_reply_{mode}_ms", status.robots[0].reply_ms, "ms")
    return out


# --- a player killed and restarted --------------------------------------------------------------------------------


def restart(repeats: int) -> dict[str, dict[str, object]]:
    claims, gaps = [], []
    world, port, station_port = sim_process("--red", "1", "--blue", "0", "--percepts", "model", "--step-timeout", "0.5")
    try:
        watch = station_link(station_port, {WorldTruth.TYPE: 1000.0})
        player = player_process(port, 1, 1, "--planner", "stand")
        player.wait_line("drives", timeout=180)
        for _ in range(repeats):
            player.kill()
            before = latest(watch, WorldTruth, 0.5)
            started = time.perf_counter()
            player = player_process(port, 1, 1, "--planner", "stand")
            player.wait_line("drives", timeout=180)
            claims.append(time.perf_counter() - started)
            after = latest(watch, WorldTruth, 0.5)
            gaps.append((after.frame - before.frame) / 30 / (time.perf_counter() - started))
        player.stop()
        watch.close()
    finally:
        world.stop()
    out = spread("restart_claim_s", claims, "s")
    put(out, "restart_world_rtf_during_gap", min(gaps), "x")  # > 0: the world went on without its player
    return out


# --- eight robots with cameras: where the time would go ------------------------------------------------------


def worker_fixed_ms(frames: int, uniforms: list[str]) -> float:
    """CPU ms a render worker pays per frame whatever it draws: the request and a reply (one view) through a pipe
    (both ends, this process), and mirroring every robot's pose into its world (sim/render_pool.py)."""
    world, robots = build_mirror(uniforms, 250)
    ours, theirs = multiprocessing.Pipe()
    try:
        state = world_state(world, robots)
        request = np.concatenate([[0.0], state, np.zeros(CAMERA_POSE)]).tobytes()
        reply = bytes(SEQUENCE_BYTES + VIEW_BYTES)
        costs = []
        for _ in range(frames):
            t = time.process_time()
            echo = threading.Thread(target=lambda: (theirs.recv_bytes(), theirs.send_bytes(reply)))
            echo.start()
            ours.send_bytes(request)
            ours.recv_bytes()
            echo.join()
            mirror(world, robots, np.frombuffer(request, dtype=np.float64)[1 : 1 + state.size])
            costs.append(time.process_time() - t)
    finally:
        ours.close()
        theirs.close()
        world.client.disconnect()
    return statistics.median(costs) * 1e3


def eight_cameras_projection(frames: int, player_ms: float, link_ms: float) -> dict[str, dict[str, object]]:
    """Physics of eight robots, one camera's render, sensing, encoding, framing and answering eight frames, CPU ms
    per frame in process, and a render worker's fixed cost; the budget they give on 2 and 16 cores."""
    with Arena(ArenaConfig(seed=SEED)) as arena:
        arena.advance()
        for robot in arena.robots:
            arena.sense(robot)  # first renders: textures load
        laps: dict[str, list[float]] = {
            k: [] for k in ("physics", "render", "sensing", "encoding", "sending", "answers")
        }

        def lap(stage: str, since: float) -> float:
            now = time.process_time()
            laps[stage].append(now - since)
            return now

        for _ in range(frames):
            t = time.process_time()
            arena.advance()
            t = lap("physics", t)
            arena.render()
            t = lap("render", t)
            sensors = [arena.sense(robot) for robot in arena.robots]
            t = lap("sensing", t)
            outgoing = [Outgoing.of(BodyFrame(sensor, None, None), 0.0, MAX_FRAME) for sensor in sensors]
            t = lap("encoding", t)
            for out in outgoing:
                out.framed(0, MAX_FRAME)  # what each link's writer does with it, in the world's process
            t = lap("sending", t)
            for robot in arena.robots:
                arena.write(robot, STAND)
            lap("answers", t)
        uniforms = [robot.colour for robot in arena.robots]
    ms = {stage: statistics.median(v) * 1e3 for stage, v in laps.items()}
    render_ms = ms["render"] / len(uniforms)
    fixed_ms = worker_fixed_ms(frames, uniforms)
    world_ms = ms["physics"] + ms["sensing"] + ms["encoding"] + ms["sending"] + ms["answers"]
    out: dict[str, dict[str, object]] = {}
    put(out, "eight_cameras_physics_ms", ms["physics"], "CPU ms per frame")
    put(out, "eight_cameras_render_ms", render_ms, "CPU ms per camera")
    for stage in ("sensing", "encoding", "sending", "answers"):
        put(out, f"eight_cameras_{stage}_ms", ms[stage], "CPU ms per frame (eight robots, the world's thread)")
    put(out, "eight_cameras_worker_fixed_ms", fixed_ms, "CPU ms per frame and render worker (mirror, pipe)")
    put(out, "eight_cameras_worker_ms", fixed_ms + render_ms, "CPU ms per frame (a worker drawing one camera)")
    put(out, "eight_cameras_player_ms", player_ms, "CPU ms per frame (one player, measured in one_*)")
    per_s = 30 / 1000  # s of CPU per simulated s, per ms of a frame's work
    put(out, "eight_cameras_budget_physics", ms["physics"] * per_s, "CPU s per sim s")
    put(out, "eight_cameras_budget_render", 8 * render_ms * per_s, "CPU s per sim s")
    put(out, "eight_cameras_budget_world_rest", (world_ms - ms["physics"]) * per_s, "CPU s per sim s")
    put(out, "eight_cameras_budget_players", 8 * player_ms * per_s, "CPU s per sim s")
    total = (world_ms + 8 * render_ms + 8 * player_ms) * per_s
    put(out, "eight_cameras_rtf_2_cores", 2 / total, "x (projected: all work in process, spread evenly on 2 cores)")
    # 16 cores: physics, sensing, encoding, sending and answers serial in the world's process; eight render
    # workers, a camera each, each paying its fixed cost in full; eight players on cores of their own.
    stages = {"physics": ms["physics"], "cameras": fixed_ms + render_ms, "sensing": ms["sensing"]}
    stages |= {"encoding": ms["encoding"], "sending": ms["sending"], "answers": ms["answers"]}
    total16 = (world_ms + 8 * (fixed_ms + render_ms) + 8 * player_ms) * per_s
    rtf16 = staged_rtf(stages, player_ms, link_ms, total16, 16)
    put(out, "eight_cameras_rtf_16_cores", rtf16, "x (projected: frame model, 8 workers, 16 / total CPU bound)")
    return out


def put_stages(out: dict[str, dict[str, object]], row: str, status: WorldStatus) -> None:
    """The world's stages of a frame (WorldStatus.stage_ms, sim/stage_times.py) as figures of `row`."""
    for stage, ms in sorted((status.stage_ms or {}).items()):
        unit = "wall ms per frame" if stage == WAITING else "CPU ms per frame"
        put(out, f"{row}_stage_{stage}_ms", ms, unit)


def render_workers(pid: int) -> list[int]:
    """The process ids of the render workers of the world `pid` (Linux /proc: its children that multiprocessing
    spawned, not its resource tracker)."""
    kids = [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    return [kid for kid in kids if b"spawn_main" in Path(f"/proc/{kid}/cmdline").read_bytes()]


def eight_players(
    window: float, simulated: float, workers: int, link_ms: float, worker_ms: float | None
) -> dict[str, dict[str, object]]:
    """Eight robots with cameras, eight full players (processes), the world with `workers` render workers: CPU s per
    simulated s of the world, its workers and each player, the real-time factor they give, where the world's time
    goes (its stages) and what 16 cores would give (a render worker a camera, each `worker_ms` per frame: its fixed
    cost and one camera, from the eight_cameras row; None: this run's workers' ms per camera); over `window` s of
    wall time and at least `simulated` s of the world's."""
    options = ("--percepts", "camera", "--step-timeout", "30", "--render-workers", str(workers))
    world, port, station_port = sim_process(*options)
    players: list[Daemon] = []
    try:
        watch = station_link(station_port, {WorldTruth.TYPE: 30.0, WorldStatus.TYPE: 10.0})
        players = [player_process(port, team, n, "--state", "PLAYING") for team in (1, 2) for n in range(1, 5)]
        for p in players:
            p.wait_line("drives", timeout=600)
        warmed = None  # past every player's first frames (its kernels load, its planner starts): not timed
        while warmed is None or min(r.answered for r in warmed.robots) < WARM_FRAMES:
            msg = watch.receive(60.0).message
            warmed = msg if isinstance(msg, WorldStatus) else warmed
        pool = render_workers(world.process.pid)
        pids = [world.process.pid, *pool, *(p.process.pid for p in players)]
        simulated, wall, used, status = watch_window(watch, window, pids, simulated)
        watch.close()
    finally:
        for p in players:
            p.stop()
        world.stop()
    per_s = [u / simulated for u in used]  # CPU s per simulated s
    world_cpu, pool_cpu, each = per_s[0], per_s[1 : 1 + len(pool)], per_s[1 + len(pool) :]
    ms = 1000 / 30  # ms of a frame per CPU s per simulated s
    out: dict[str, dict[str, object]] = {}
    put(out, "eight_run_rtf", simulated / wall, "x (wall clock, this loaded machine)")
    put(out, "eight_run_render_workers", len(pool), "processes")
    put(out, "eight_run_simulated", simulated, "s")
    put(out, "eight_run_world_cpu_per_sim_s", world_cpu, "CPU s")
    put(out, "eight_run_render_workers_cpu_per_sim_s", sum(pool_cpu), "CPU s")
    put(out, "eight_run_players_cpu_per_sim_s", sum(each), "CPU s (all eight)")
    put(out, "eight_run_player_ms", statistics.median(each) * ms, "CPU ms per frame (median player)")
    put(out, "eight_run_player_ms_max", max(each) * ms, "CPU ms per frame (the slowest player)")
    put(out, "eight_run_late", sum(r.late for r in status.robots), "frames")
    put(out, "eight_run_dropped", sum(r.dropped for r in status.robots), "frames")
    put_stages(out, "eight_run", status)
    stages = status.stage_ms or {}
    if "physics" in stages:
        # The cameras take the longer of the world's share and each worker's (drawn side by side).
        local = stages.get("cameras", 0.0)
        cameras = max([local, *(c * ms for c in pool_cpu)])
        slowest = max(each) * ms
        total = world_cpu + sum(pool_cpu) + sum(each)
        own = sum(t for stage, t in stages.items() if stage not in (WAITING, OTHER_THREADS, "cameras"))
        put(
            out,
            "eight_run_world_turn_ms",
            own + cameras,
            "CPU ms per frame (the world's own work, its cameras in parallel)",
        )
        put(
            out,
            "eight_run_rtf_cpu",
            staged_rtf(stages | {"cameras": cameras}, slowest, link_ms, total),
            f"x ({CORES} cores)",
        )
        best = min(ms / max(own + cameras, slowest), CORES / total)
        put(out, "eight_run_rtf_cpu_overlap", best, f"x (best case, {CORES} cores)")
        # 16 cores: every camera on a worker of its own, each paying its fixed cost in full; the world's own share
        # moves to the workers, the rest of its work stays serial in its process; bounded by 16 / all the CPU.
        rendered = len(pool) * math.ceil(8 / (len(pool) + 1)) or 8  # cameras this run's workers drew a frame, at most
        drawn = sum(pool_cpu) * ms / rendered if pool else local / 8
        one = worker_ms if worker_ms is not None else drawn
        total16 = world_cpu - local / ms + 8 * one / ms + sum(each)
        rtf16 = staged_rtf(stages | {"cameras": one}, slowest, link_ms, total16, 16)
        put(out, "eight_run_rtf_16_cores", rtf16, "x (projected: 8 render workers, each its fixed cost in full)")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (a few minutes)")
    parser.add_argument("--rows", default=",".join(DEFAULT_ROWS), help=f"the rows to run, of {','.join(ROWS)}")
    parser.add_argument("--exact-lockstep", action="store_true", help="the worlds in the exact lockstep (to compare)")
    args = parser.parse_args(argv)
    if args.exact_lockstep:
        EXACT.append("--exact-lockstep")
    quick, rows = args.quick, args.rows.split(",")
    unknown = sorted(set(rows) - set(ROWS))
    if unknown:
        parser.error(f"--rows: unknown row(s) {', '.join(unknown)}; rows: {', '.join(ROWS)}")
    results: dict[str, dict[str, object]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        placement = Path(tmp) / "one.toml"
        placement.write_text(f"[red.1]\nx = {START[0]}\ny = {START[1]}\ntheta = {START[2]}\n")

        def link(mode: str) -> float:
            """The link row's round trip for `mode` frames (ms); 0 if that row was not run."""
            return results.get(f"link_reply_{mode}_ms", {}).get("value") or 0.0  # type: ignore

        runs = {
            "one": lambda: one_robot(150 if quick else 600, 2 if quick else 3, placement, link("camera")),
            "link": lambda: link_overhead(5.0 if quick else 15.0),
            "eight_model": lambda: eight_model(8.0 if quick else 30.0, link("model")),
            "restart": lambda: restart(1 if quick else 3),
            "two": lambda: two_players(8.0 if quick else 30.0, link("camera")),
            "eight_cameras": lambda: eight_cameras_projection(
                5 if quick else 30,
                results.get("one_player_cpu_ms", {}).get("value", PLAYER_MS),  # type: ignore
                link("camera"),
            ),
            "eight_run": lambda: eight_players(
                10.0 if quick else 30.0,
                3.0 if quick else 10.0,
                CORES - 1,
                link("camera"),
                results.get("eight_cameras_worker_ms", {}).get("value"),  # type: ignore
            ),
        }
        for row in ROWS:
            if row in rows:
                part = runs[row]()
                show(row, part)  # as it comes: a later row that fails loses nothing printed
                results |= part
    show(f"world ({'quick' if quick else 'full'})", results)
    judged = goals_of(rows)
    for goal in GOALS:
        if goal not in judged:
            print(f"  skipped (row not run) {goal.label()}")
    return finish("world", results, judged, quick=quick)


if __name__ == "__main__":
    sys.exit(main())
