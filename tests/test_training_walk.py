"""Walk training against the real walk engine: simulator fitness, its backends, and robot-in-the-loop trials.

Robot trials walk on the robot's own localization, fed by the simulator's sensor model (the player's
--sim-percepts; sim/percept_model.py): a real Core on a real SimBody, its dock on a real socket and
the station's RobotFitness over a PlayerLink. Beacon to beacon runs in-process (the test reads the
truth where the robot ends); the lost-link tests run a real player process with short courses (a
few tenths of a metre) so that each takes a few seconds, a TCP proxy in between to cut the link.
"""

from __future__ import annotations

import ast
import dataclasses
import math
import re
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from running_core import RunningCore

import player.motion.beacon_trials
from player.core import Core
from player.motion.beacon_trials import target_from, target_point
from player.motion.walk_params import load_walk_params
from protocol import field
from protocol.framing import Connection
from protocol.messages import Command, CommandResult, PoseEstimate, Subscribe, WalkTrialResult
from sim.body import SimBody
from sim.percept_model import StandIn
from sim.training_supervisor import TrialSettings, TrialSupervisor, trimmed_mean
from station.link import PlayerLink
from station.player_controllers import MotionController
from station.player_process import PlayerProcess, free_port
from station.training.es import Individual
from station.training.evaluators import PoolEvaluator, RayEvaluator, SerialEvaluator
from station.training.init_file import parse_init_file
from station.training.robot_fitness import Course, RobotFitness
from station.training.session import TrainingOptions, TrainingSession
from station.training.sim_fitness import SimWalkFitness
from station.training.walk_genes import WALK_GENES, base_params, decode, save_best
from tests.rigs import private_gc

BASE = base_params()
BASE_GENES = [float(BASE.values()[n]) for n in WALK_GENES]
SHORT = TrialSettings(motion_time=1.0, tries=3, settle_time=0.1)
#: A course of 0.3 m counted, near the simulated player's start pose (-1, 0, 0).
COURSE = Course(start=[-0.85, 0.0], end=[-0.55, 0.0], arrive_radius=0.08, timeout=30.0)
#: A counted run long enough (1.2 m, about 5 s of robot time) for another station's trial to land inside it: the
#: short COURSE's run lasts about 0.15 s of wall time here, less than a second station takes to connect.
LONG_COURSE = Course(start=[-0.85, 0.0], end=[0.35, 0.0], arrive_radius=0.08, timeout=30.0)
#: The report's course, from one beacon to the other (2.7 m between the two trial points), and where the robot
#: starts: 0.4 m from the first, facing it, so that the approach is short.
BEACONS = Course(start="yellow-left", end="skyblue-left", arrive_radius=0.15, timeout=40.0)
NEAR_YELLOW_LEFT = (-1.25, 1.2, 1.5)  # m, m, rad: field frame
#: How far beyond the arrive radius the robot may end by truth: it stops where its own estimate is within the
#: radius, and the estimate runs ahead of a walk the odometry overrates (measured: about 0.01 m beyond at the
#: player's gait, up to 0.13 m at pStep 60 or 90, whose real speed is below what the odometry, calibrated for
#: pStep 24, makes of it).
TRACKING_ERROR = 0.2  # m
#: The same for a gait the odometry is not calibrated for (pStep 90): since the faster servo (75/s, walk7r) the
#: estimate runs further ahead of its slow steps, and it stops short: measured 0.04 to 0.41 m beyond the radius in 6
#: runs (0.13 m at 50/s). The player's own gait stays within 0.01 m (TRACKING_ERROR holds it).
UNCALIBRATED_ERROR = 0.5  # m
# The old 0.3 m/s, set for walk.toml's max_forward 0.25, was reached exactly at 0.35 (240 of 240 frames).
TOP_SPEED = 0.4  # m/s: no gait walks faster (walk.toml's max_forward 0.35 m/s times a calibration of ~1.04)


# --- simulator fitness -------------------------------------------------------------------------


def test_trimmed_mean_drops_largest_and_smallest() -> None:
    assert trimmed_mean([5.0, 1.0, 2.0, 3.0, 100.0]) == pytest.approx(10 / 3)
    assert trimmed_mean([1.0, 3.0]) == 2.0  # too few to drop any
    with pytest.raises(ValueError):
        trimmed_mean([])


def test_sim_fitness_walks_forward_from_the_yellow_goal_and_is_repeatable() -> None:
    fitness = SimWalkFitness.create(WALK_GENES, BASE, SHORT)
    result = fitness(BASE_GENES)
    assert len(result.tries) == 3 and result.falls == 0
    assert all(0.02 < t.distance < 0.6 for t in result.tries)  # forward, along +x from the goal
    assert all(abs(t.duration - 1.0) < 0.04 for t in result.tries)
    assert result.fitness == pytest.approx(trimmed_mean([t.fitness for t in result.tries]))
    assert len({round(t.distance, 6) for t in result.tries}) == 3  # the start jitter makes the tries differ
    assert fitness(BASE_GENES) == result  # a fresh world per trial: the same numbers again


def test_a_fall_ends_the_try_and_costs_the_penalty() -> None:
    class Collapse(MotionController):
        """Plays the get-up-left action from standing: the robot ends on its side (or at least not upright)."""

        def start(self, frame):  # type: ignore[no-untyped-def]
            super().start(frame)
            self.motion.observe(frame)

        def step(self, frame):  # type: ignore[no-untyped-def]
            import numpy as np

            from protocol.messages import JointTargets
            from protocol.robot import JOINT_INDEX, NUM_JOINTS

            row = np.zeros(NUM_JOINTS, dtype=np.float32)
            for leg in ("lf", "lh"):  # left legs straight out sideways, right legs folded: it tips over
                row[JOINT_INDEX[f"{leg}_abductor"]] = 1.5
            for leg in ("rf", "rh"):
                row[JOINT_INDEX[f"{leg}_knee"]] = 2.0
            return JointTargets(np.repeat(row[None, :], 4, axis=0))

    settings = TrialSettings(motion_time=3.0, tries=1, fall_penalty=1.5)
    result = TrialSupervisor(settings).run(lambda: Collapse(BASE))
    (one,) = result.tries
    assert one.fell and one.duration < 3.0
    assert result.fitness == pytest.approx(one.distance - 1.5)


def test_best_walk_toml_loads_in_the_player(tmp_path: Path) -> None:
    genes = [30.4, 0.03, 0.029, 0.012, 0.0, 0.11, 0.13, 0.0, 0.01, 0.02, -0.02]  # fLocDH above 0.9 fLocH: repaired
    path = save_best(genes, WALK_GENES, BASE, tmp_path / "walk.toml", max_forward=0.45)
    loaded = load_walk_params(path)
    expected = decode(genes, WALK_GENES, BASE, max_forward=0.45)
    assert loaded.pStep == 30 and loaded.max_forward == 0.45
    assert loaded.fLocDH <= 0.9 * loaded.fLocH
    for name in WALK_GENES:
        assert getattr(loaded, name) == pytest.approx(getattr(expected, name), abs=1e-6)


def test_pool_and_ray_backends_give_the_serial_fitness() -> None:
    fitness = SimWalkFitness.create(WALK_GENES, BASE, TrialSettings(motion_time=0.6, tries=1, settle_time=0.1))
    batch = [BASE_GENES, [24.0, *BASE_GENES[1:]]]
    serial = dict(SerialEvaluator().map(fitness, batch))
    pool = PoolEvaluator(2)
    try:
        pooled = dict(pool.map(fitness, batch))
    finally:
        pool.close()
    assert pooled == serial
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    ray_backend = RayEvaluator()
    try:
        assert dict(ray_backend.map(fitness, batch)) == serial
    finally:
        ray.shutdown()


def test_the_pool_carries_the_match_bench_s_specs_as_they_are() -> None:
    """The match bench maps (red, blue, seed, half, players, percepts, port) over the pool: names stay names, seeds and
    ports ints, numpy numbers become plain ones (repr is the trial: it shows each value's type)."""
    pool = PoolEvaluator(1)
    try:
        (index, text), *_ = list(pool.map(repr, [("cerberus", np.int64(3), np.float64(120.0), 101)]))
    finally:
        pool.close()
    assert index == 0 and text == "['cerberus', 3, 120.0, 101]"


def tiny_init(tmp_path: Path, name: str, generations: int) -> Path:
    """The ES init file station/training/NAME with mu 1, lambda 2, rho 1 and `generations`, written in tmp_path."""
    text = (Path(__file__).resolve().parent.parent / "station" / "training" / name).read_text()
    text = text.replace("mu:            4", "mu: 1").replace("lambda:        16", "lambda: 2")
    text = re.sub(r"generations: +\d+", f"generations: {generations}", text.replace("rho:           2", "rho: 1"))
    assert parse_init_file(text).lam == 2
    init = tmp_path / "tiny.init"
    init.write_text(text)
    return init


def test_headless_session_trains_and_resumes(tmp_path: Path) -> None:
    init = tiny_init(tmp_path, "walk_init.txt", generations=2)
    options = TrainingOptions(init_file=init, folder=tmp_path / "out", backend="serial", motion_time=0.5, tries=1)
    with TrainingSession(options) as session:
        session.trainer.es.config  # noqa: B018
        seen = []
        session.trainer.on_status = lambda s: (seen.append(s), s.evaluated == 1 and session.stop())
        assert session.run().state == "stopped"
    with TrainingSession(options) as again:
        assert again.trainer.status.evaluated == 1
        assert again.run().state == "done"
    walk = load_walk_params(tmp_path / "out" / "walk.toml")
    assert walk.max_forward == options.forward
    lines = (tmp_path / "out" / "output.txt").read_text().splitlines()
    assert [ln.split()[0] for ln in lines if not ln.startswith("#")] == ["0", "1"]


def test_genes_option_trains_only_the_named_genes_and_keeps_the_rest_of_the_walk(tmp_path: Path) -> None:
    init = tiny_init(tmp_path, "walk_init_shipped.txt", generations=1)
    options = TrainingOptions(
        init_file=init, folder=tmp_path / "out", backend="serial", motion_time=0.5, tries=1, genes=("bf0", "fLocH")
    )
    with TrainingSession(options) as session:
        config = session.trainer.es.config
        assert session.names == config.names == ("fLocH", "bf0")  # the init file's order
        assert config.n_params == 2 and config.tau_o == pytest.approx(0.5)  # 1 / sqrt(2 n)
        assert session.run().state == "done"
    trained = load_walk_params(tmp_path / "out" / "walk.toml").values()
    kept = {k: v for k, v in BASE.values().items() if k not in ("fLocH", "fLocDH", "bf0", "max_forward")}
    assert {k: trained[k] for k in kept} == kept  # fLocDH may be lowered to fit under fLocH (walk_genes.decode)
    with pytest.raises(ValueError, match="hips: not genes of the init file; its genes: pStep fLocH"):
        TrainingSession(dataclasses.replace(options, genes=("fLocH", "hips")))


# --- robot in the loop ---------------------------------------------------------------------------


class Proxy:
    """A TCP relay on 127.0.0.1 to a player's dock; `cut()` drops every relayed connection (a lost link)."""

    def __init__(self, target_port: int) -> None:
        self.target_port = target_port
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self._lock = threading.Lock()
        self._sockets: list[socket.socket] = []
        self._open = True
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while self._open:
            try:
                client, _ = self.server.accept()
            except OSError:
                return
            try:
                upstream = socket.create_connection(("127.0.0.1", self.target_port), timeout=2.0)
            except OSError:
                client.close()
                continue
            upstream.settimeout(None)
            with self._lock:
                self._sockets += [client, upstream]
            for a, b in ((client, upstream), (upstream, client)):
                threading.Thread(target=self._pipe, args=(a, b), daemon=True).start()

    @staticmethod
    def _pipe(src: socket.socket, dst: socket.socket) -> None:
        try:
            while data := src.recv(65536):
                dst.sendall(data)
        except OSError:
            pass
        for s in (src, dst):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def cut(self) -> None:
        with self._lock:
            sockets, self._sockets = self._sockets, []
        for s in sockets:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()

    def close(self) -> None:
        self._open = False
        self.server.close()
        self.cut()


def start_player(port: int) -> PlayerProcess:
    """A player on its own simulated robot, localizing on the sensor model's percepts (no camera: faster)."""
    player = PlayerProcess(port, seed=3, realtime=False, quiet=True,
                           extra=["--no-camera", "--sim-percepts", *private_gc()]).start()
    player.wait_listening(90.0)
    return player


@pytest.fixture
def robot():  # type: ignore[no-untyped-def]
    """A player process (restartable on the same port), a proxy to it, and a station link through the proxy."""
    port = free_port()
    holder = {"player": start_player(port)}
    proxy = Proxy(port)
    link = PlayerLink("127.0.0.1", proxy.port, name="trainer").start()
    assert link.wait_connected(30.0)
    yield holder, proxy, link, port
    link.stop()
    proxy.close()
    holder["player"].stop()


def individual(genes: list[float], index: int = 0) -> Individual:
    return Individual(tuple(genes), (0.0,) * len(genes), 0, index)


def wait_state(link: PlayerLink, trial_id: str, states: tuple[str, ...], timeout: float = 60.0) -> WalkTrialResult:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            value = link.command("walk_trial_status", {"trial_id": trial_id}).value
        except Exception:
            time.sleep(0.1)
            continue
        if value["state"] in states:
            return WalkTrialResult(**value)
        time.sleep(0.1)
    raise AssertionError(f"trial {trial_id} did not reach {states}")


def run_in_thread(fitness: RobotFitness, ind: Individual) -> tuple[threading.Thread, list]:
    out: list = []
    stop = threading.Event()
    thread = threading.Thread(target=lambda: out.extend(fitness.evaluate([ind], stop)), daemon=True)
    thread.start()
    return thread, out


def test_robot_trial_survives_a_cut_station_link(robot) -> None:  # type: ignore[no-untyped-def]
    _, proxy, link, _ = robot
    # the long course: the short one's counted run is over (at the faster walk) before a 0.1 s poll sees it
    fitness = RobotFitness(link, WALK_GENES, BASE, LONG_COURSE, run_id="cut", poll=0.1)
    thread, out = run_in_thread(fitness, individual(BASE_GENES))
    wait_state(link, "cut-g0-i0-a1", ("run",))
    proxy.cut()  # mid-trial: the robot walks on; the station reconnects and asks again
    thread.join(120.0)
    ((index, value, detail),) = out
    (trial,) = detail["trials"]
    assert trial["trial_id"] == "cut-g0-i0-a1" and trial["reason"] == "reached"
    assert value == pytest.approx(1000.0 / trial["steps"]) and 10 < trial["steps"] < 900
    assert fitness.lost == 0 and fitness.refused == []


def test_robot_trial_retried_after_the_player_restarts(robot) -> None:  # type: ignore[no-untyped-def]
    holder, _, link, port = robot
    fitness = RobotFitness(link, WALK_GENES, BASE, COURSE, run_id="restart", poll=0.1)
    thread, out = run_in_thread(fitness, individual(BASE_GENES))
    wait_state(link, "restart-g0-i0-a1", ("approach", "turn", "run"))
    holder["player"].kill()
    holder["player"] = start_player(port)  # knows no trial: the station must try again, under a new id
    thread.join(180.0)
    ((_, value, detail),) = out
    (trial,) = detail["trials"]
    assert trial["trial_id"] == "restart-g0-i0-a2" and trial["reason"] == "reached"
    assert fitness.lost == 1 and value > 0


def test_foreign_result_is_refused_and_the_trial_tried_again(robot) -> None:  # type: ignore[no-untyped-def]
    """The report's failure: a second parameter set reaches the robot mid-trial. Its result must not be ours."""
    holder, _, link, _ = robot
    fitness = RobotFitness(link, WALK_GENES, BASE, LONG_COURSE, run_id="mine", poll=0.1)
    thread, out = run_in_thread(fitness, individual(BASE_GENES))
    wait_state(link, "mine-g0-i0-a1", ("run",))
    other = Connection.connect("127.0.0.1", holder["player"].port)  # another station, straight to the dock
    other.client_handshake("station", "intruder", None)
    other.send(Subscribe({}))
    other.send(Command(1, "walk_trial", {"trial_id": "theirs", "params": {"pStep": 30}, **LONG_COURSE.args()}))
    reply = other.receive(timeout=10.0).message
    while not isinstance(reply, CommandResult):
        reply = other.receive(timeout=10.0).message
    assert reply.ok, reply.text
    thread.join(120.0)
    other.close()
    ((_, value, detail),) = out
    (trial,) = detail["trials"]
    assert trial["trial_id"] == "mine-g0-i0-a2"  # ours was aborted by theirs, then walked again
    assert any(r.trial_id == "theirs" for r in fitness.refused)  # their pushed reports were not taken
    assert math.isclose(value, 1000.0 / trial["steps"])
    assert wait_state(link, "theirs", ("aborted",)).reason == "aborted by trial mine-g0-i0-a2"


def test_a_finished_result_for_another_trial_or_other_parameters_is_refused() -> None:
    class Quiet:
        def add_handler(self, *_: object) -> None: ...
        def subscribe(self, *_: object) -> None: ...

    fitness = RobotFitness(Quiet(), WALK_GENES, BASE)  # type: ignore[arg-type]
    digest = "0123456789abcdef"
    fitness._waiting = ("run-g0-i0-a1", digest)
    stale = WalkTrialResult("run-g0-i0-a0", "done", digest, 40, 25.0, "reached")
    wrong_params = WalkTrialResult("run-g0-i0-a1", "done", "fedcba9876543210", 40, 25.0, "reached")
    for result in (stale, wrong_params):
        fitness._on_result(result)
        assert fitness._pushed is None and fitness.refused[-1] is result
    good = WalkTrialResult("run-g0-i0-a1", "done", digest, 40, 25.0, "reached")
    fitness._on_result(good)
    assert fitness._pushed is good


def test_bad_trial_commands_get_clear_errors(robot) -> None:  # type: ignore[no-untyped-def]
    _, _, link, _ = robot
    for args, words in (
        ({"trial_id": "", "params": {}}, "trial_id"),
        ({"trial_id": "x", "params": {"pStep": 5}}, "pStep"),
        ({"trial_id": "x", "params": {"nope": 1}}, "nope"),
        ({"trial_id": "x", "params": {}, "start": "no-such-beacon"}, "no beacon"),
        ({"trial_id": "x", "params": {}, "end": [99, 0]}, "off the carpet"),
        ({"trial_id": "x", "params": "fast"}, "params"),
        ({"trial_id": "x", "params": {}, "start_pose": [-1, 0, 0]}, "own localization"),  # an older station's
    ):
        result = link.command("walk_trial", args)
        assert not result.ok and words in result.text, result.text
    assert link.command("walk_trial_status", {"trial_id": "x"}).value["state"] == "unknown"
    assert link.command("ping").ok  # the daemon is fine


def test_robot_training_resumes_from_its_checkpoint_after_the_station_restarts(robot, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    holder, proxy, link, _ = robot
    init = tmp_path / "robot.init"
    text = (Path(__file__).resolve().parent.parent / "station" / "training" / "walk_init.txt").read_text()
    for old, new in (("mu:            4", "mu: 1"), ("lambda:        16", "lambda: 2"), ("rho:           2", "rho: 1"),
                     ("generations:   15", "generations: 1"), ("initial:       uniform", "initial: base")):
        text = text.replace(old, new)
    init.write_text(text)
    options = TrainingOptions(init_file=init, folder=tmp_path / "out", backend="robot", course=COURSE)
    first = TrainingSession(options, link=link)
    first.trainer.on_status = lambda s: s.evaluated == 1 and first.stop()
    assert first.run().state == "stopped"
    old_run = first.trainer.fitness.run_id  # type: ignore[attr-defined]
    link.stop()  # the station goes away; a new one (new link, new run id) resumes
    second_link = PlayerLink("127.0.0.1", proxy.port, name="trainer").start()
    try:
        assert second_link.wait_connected(30.0)
        second = TrainingSession(options, link=second_link)
        assert second.trainer.status.evaluated == 1
        assert second.run().state == "done"
        new_run = second.trainer.fitness.run_id  # type: ignore[attr-defined]
    finally:
        second_link.stop()
    assert new_run != old_run
    assert len(second.trainer.es.history) == 1 and second.trainer.es.evaluations == 2
    assert load_walk_params(tmp_path / "out" / "walk.toml").pStep >= 16


# --- robot in the loop, on the robot's own localization ------------------------------------------


def walk_in_core(
    genes: list[float],
    course: Course,
    run_id: str,
    vision: bool = False,
    start: tuple[float, float, float] | None = None,
) -> tuple[dict, float]:
    """One robot trial of `genes` on `course`; its record and how far from the second target the robot ended, by truth.

    A real Core on a SimBody (placed at `start`, else the sim's start pose), percepts from its camera's vision or
    the sensor model's, its dock on a real socket, the station's RobotFitness over a PlayerLink. The truth is read
    once the Core has stopped (the robot stands where the trial left it).
    """

    def setup(core: Core, body: SimBody) -> None:
        if not vision:
            core.percept_stand_in = StandIn(body)
        if start is not None:
            body.place_robot(*start)

    with RunningCore(seed=3, camera=vision, setup=setup) as rc:
        link = PlayerLink("127.0.0.1", rc.dock.port, name="trainer").start()
        try:
            assert link.wait_connected(30.0)
            fitness = RobotFitness(link, WALK_GENES, BASE, course, run_id=run_id, poll=0.1, trial_timeout=240.0)
            ((_, value, detail),) = fitness.evaluate([individual(genes)], threading.Event())
        finally:
            link.stop()
        rc.stop.set()
        rc.thread.join(30.0)
        robot = rc.body.ground_truth().robot
    (trial,) = detail["trials"]
    assert value == pytest.approx(trial["fitness"]) and fitness.lost == 0
    return trial, math.dist((robot.x, robot.y), target_point(course.end))


def least_steps(course: Course) -> float:
    """The camera frames (30 Hz) a counted run takes at least: from the first target's radius to the second's."""
    between = math.dist(target_point(course.start), target_point(course.end))
    return (between - 2 * course.arrive_radius) / TOP_SPEED * 30


def test_a_robot_trial_walks_beacon_to_beacon_on_its_own_localization_and_a_faster_gait_scores_higher() -> None:
    assert WALK_GENES[0] == "pStep"
    slow_genes = [90.0, *BASE_GENES[1:]]  # pStep 90 (the player's 24): slow steps, which lose ground
    fast, fast_miss = walk_in_core(BASE_GENES, BEACONS, "fast", start=NEAR_YELLOW_LEFT)  # the player's walk.toml
    slow, slow_miss = walk_in_core(slow_genes, BEACONS, "slow", start=NEAR_YELLOW_LEFT)
    for trial, miss, error in ((fast, fast_miss, TRACKING_ERROR), (slow, slow_miss, UNCALIBRATED_ERROR)):
        assert trial["reason"] == "reached", trial
        assert miss <= BEACONS.arrive_radius + error, (trial, miss)  # at the second beacon, by truth
        assert least_steps(BEACONS) <= trial["steps"] < BEACONS.timeout * 30, trial
        assert trial["fitness"] == pytest.approx(1000.0 / trial["steps"])
    assert fast["fitness"] > slow["fitness"], (fast, slow)


def test_a_robot_trial_on_its_camera_s_vision_ends_at_the_target() -> None:
    """The same on vision's percepts of the rendered camera image (a short course: the sensor model stands in above)."""
    trial, miss = walk_in_core(BASE_GENES, COURSE, "vision", vision=True)
    assert trial["reason"] == "reached" and miss <= COURSE.arrive_radius + TRACKING_ERROR, (trial, miss)
    assert least_steps(COURSE) <= trial["steps"], trial


def test_a_target_is_turned_into_the_frame_of_a_team_defending_the_skyblue_goal() -> None:
    # The same robot, (-1, 0) facing +x in protocol.field's frame, as each team's localizer has it.
    for defending, pose in ((field.YELLOW, (-1.0, 0.0, 0.0)), (field.SKYBLUE, (1.0, 0.0, math.pi))):
        estimate = PoseEstimate(0.0, *pose, confidence=0.8, localizer="sloc", defending=defending)
        distance, bearing = target_from(estimate, (-0.5, 0.5))
        assert distance == pytest.approx(math.hypot(0.5, 0.5)) and bearing == pytest.approx(math.pi / 4)


def test_the_trial_reads_no_ground_truth_and_no_body() -> None:
    """The trial is a player module: it steers on the robot's own estimate, never the simulator's truth."""
    tree = ast.parse(Path(player.motion.beacon_trials.__file__).read_text())
    names = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    names |= {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    assert "ground_truth" not in names and "body" not in names
