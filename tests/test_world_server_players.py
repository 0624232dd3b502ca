"""Players on the world: a full player's Core over RemoteBody walks as over SimBody; a lost world link is claimed
again; and, with real processes (cerberus-sim, cerberus-player), a player killed mid-run is replaced while the
world goes on."""

from __future__ import annotations

import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from player.__main__ import EXIT_WORLD_RESTARTED, build_core
from player.body import Body
from player.dock import Dock
from player.outlets import Outlets
from player.planner.scripted_route import SQUARE, ScriptedRoute
from player.remote_body import RemoteBody, WorldRestarted
from protocol.body_link import WorldStatus
from protocol.framing import Connection
from protocol.messages import PLAYER_STREAMS, Environment, JointTargets, Pose2D, SensorFrame, WorldTruth
from sim.arena import Arena, ArenaConfig
from sim.body import SimBody
from sim.config import SimConfig
from sim.server import WorldOptions
from tests.rigs import Collector
from tests.waiting import wait_for
from tests.world_rig import STAND, Daemon, M, RunningWorld, latest, station_link

SEED = 3
START = (-1.0, 0.0, 0.0)  # m, m, rad: SimBody's default start pose
SQUARE_FRAMES = round(sum(leg.duration for leg in SQUARE) * 30)  # camera frames of one lap of the square
#: How far a lap over the world's robot may end from one over SimBody: the world's robot draws its own
#: accelerometer noise (and, pipelined, its targets start a frame later), and the walk is open loop, so the lap's
#: end drifts with any difference (measured with the uniforms' mass on the torso, before they were a body of
#: their own: 9 cm and 0.14 rad after the 29 s lap, at seed 3; m, rad).
POSITION_TOLERANCE = 0.2
HEADING_TOLERANCE = 0.3


class ArenaBody:
    """The world's robot driven in process (the reference the body link must not change): a Body on an Arena.

    `pipeline`: as a pipelined world serves it, the targets answering a frame are written after the next advance
    (they start a frame later); else (exact lockstep) at once."""

    def __init__(self, arena: Arena, pipeline: bool) -> None:
        self.arena, self.robot, self.pipeline = arena, arena.robots[0], pipeline
        self._answer: JointTargets | None = None

    def read(self) -> SensorFrame:
        self.arena.advance()
        if self._answer is not None:
            self.arena.write(self.robot, self._answer)
            self._answer = None
        return self.arena.sense(self.robot)

    def write(self, targets: JointTargets) -> None:
        if self.pipeline:
            self._answer = targets
        else:
            self.arena.write(self.robot, targets)

    def close(self) -> None:
        pass


def walk_square(body: Body) -> SensorFrame:
    """Walk one lap of the square with a full player's Core; the frame after the lap (its targets executed)."""
    core = build_core(body, planner=ScriptedRoute())
    for _ in range(SQUARE_FRAMES):
        core.step()
    return body.read()


def near(a: Pose2D, b: Pose2D, position: float, heading: float) -> bool:
    return math.hypot(a.x - b.x, a.y - b.y) < position and abs(math.remainder(a.theta - b.theta, math.tau)) < heading


@pytest.mark.parametrize("pipeline", [True, False], ids=["pipelined", "exact"])
def test_a_player_over_remote_body_walks_the_square_as_over_sim_body(tmp_path: Path, pipeline: bool):
    with SimBody(SimConfig(seed=SEED, camera=False, start_pose=START)) as sim_body:
        walk_square(sim_body)
        local = sim_body.ground_truth().robot
    placement = tmp_path / "square.toml"
    placement.write_text(f"[red.1]\nx = {START[0]}\ny = {START[1]}\ntheta = {START[2]}\n[ball]\nx = 0.0\ny = 0.0\n")
    config = ArenaConfig(red=1, blue=0, seed=SEED, camera=False, placement=placement)
    with Arena(config) as arena:
        walk_square(ArenaBody(arena, pipeline))
        if pipeline:
            arena.advance()  # a pipelined world makes the next frame before it waits for the last answer
        in_process = arena.truth()
    with RunningWorld(config, WorldOptions(percepts="model", step_timeout=30.0, pipeline=pipeline)) as world:
        body = RemoteBody("127.0.0.1", world.server.port, 1, 1)
        last = walk_square(body)  # the world then waits for the answer to the frame after the lap
        if pipeline:  # having made the next frame first: stopped sooner, it would be a frame behind in_process
            deadline = time.monotonic() + 30.0
            while world.server.status().time <= last.time and time.monotonic() < deadline:
                time.sleep(0.001)
        world.stop.set()
        body.close()
        world.thread.join(30)
        remote = world.arena.truth()
        assert sum(r.late for r in world.server.status().robots) == 0
    assert math.hypot(local.x - START[0], local.y - START[1]) > 0.1, f"the square was not walked: {local}"
    assert remote == in_process  # the body link changes nothing: the same frames, the same targets
    assert near(remote.robots[0].pose, local, POSITION_TOLERANCE, HEADING_TOLERANCE), (remote.robots[0].pose, local)


def test_a_lost_world_link_is_claimed_again_and_the_motion_resynced():
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), WorldOptions(percepts="model")) as world:
        body = RemoteBody("127.0.0.1", world.server.port, 1, 1)
        resynced = threading.Event()
        body.on_reconnect = resynced.set
        last = body.read()
        body.write(JointTargets(np.zeros((4, 5), np.float32)))  # the world closes the link for these
        frame = body.read()  # waits, reconnecting with backoff, until the world sends the robot's next frame
        assert frame.frame > last.frame and body.reconnects == 1 and resynced.is_set()
        assert body.model_percepts and body.percepts(frame)[0].frame == frame.frame
        body.close()


def test_a_world_that_restarted_is_not_driven_on():
    """The new world's time starts at 0 again: the player's time-keyed state would be wrong, so read() says so."""
    config = ArenaConfig(red=1, blue=0, camera=False)
    with RunningWorld(config, WorldOptions(percepts="model")) as first:
        port = first.server.port
        body = RemoteBody("127.0.0.1", port, 1, 1)
        resynced = threading.Event()
        body.on_reconnect = resynced.set
        for _ in range(3):
            body.read()
            body.write(STAND)
    # The world is gone; a new one comes up on the same port a moment later.
    with RunningWorld(config, WorldOptions(port=port, percepts="model")):
        # A pipelined world sends frame 3 once frame 2 is answered: it may have reached the socket before the
        # first world closed, and is read first (an old world's frame, not the new one's).
        with pytest.raises(
            WorldRestarted, match=r"world restarted .* frame 0, 0.00 s; this player last read frame [23]"
        ):
            for _ in range(2):
                assert body.read().frame == 3, "only the first world's frame sent ahead comes before the raise"
        assert not resynced.is_set() and body.reconnects == 0
        body.close()


def test_a_player_whose_world_restarted_exits_with_its_own_code():
    config = ArenaConfig(red=1, blue=0, camera=False)
    player = None
    try:
        with RunningWorld(config, WorldOptions(percepts="model")) as first:
            port = first.server.port
            player = subprocess.Popen(
                [sys.executable, *player_argv(port)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
            )
            wait_for(lambda: first.arena.frame > 10, 180, "the player driving its robot")
        with RunningWorld(config, WorldOptions(port=port, percepts="model")):
            _, err = player.communicate(timeout=60)
    finally:
        if player is not None and player.poll() is None:
            player.kill()
            player.wait()
    assert player.returncode == EXIT_WORLD_RESTARTED, err[-500:]
    assert "world restarted" in err, err[-500:]


# --- real processes -----------------------------------------------------------------------------------


def latest_of(conn: Connection, kind: type[M], within: float = 1.0) -> M:
    """The last message of `kind` received within `within` s (AssertionError if none came)."""
    found = latest(conn, kind, within)
    assert found is not None, f"no {kind.__name__} within {within:g} s"
    return found


def player_argv(port: int) -> list[str]:
    return [
        "-m",
        "player",
        "--body",
        f"tcp://127.0.0.1:{port}",
        "--team",
        "1",
        "--number",
        "1",
        "--planner",
        "stand",
        "--port",
        "0",
        "--console-port",
        "-1",
    ]


@pytest.mark.timeout(400)
def test_killing_a_player_the_world_goes_on_and_a_restarted_player_claims_its_robot_again():
    sim = Daemon(
        "-m",
        "sim",
        "--port",
        "0",
        "--red",
        "1",
        "--blue",
        "1",
        "--percepts",
        "model",
        "--step-timeout",
        "0.5",
        "--wait-players",
        "1",
    )
    players: list[Daemon] = []
    try:
        port = int(sim.wait_line(r"world on [\d.]+:(\d+)").group(1))
        station_port = int(sim.wait_line(r"station link on [\d.]+:(\d+)").group(1))
        players.append(Daemon(*player_argv(port)))
        players[0].wait_line("drives red 1 of the world", timeout=120)
        station = station_link(station_port, {WorldTruth.TYPE: 1000.0, WorldStatus.TYPE: 10.0})
        before = latest_of(station, WorldTruth).frame

        players[0].kill()
        during = [latest_of(station, WorldTruth, 0.5).frame for _ in range(4)]  # two seconds without the player
        assert before < during[0] < during[1] < during[2] < during[3], (before, during)  # the world never stopped
        status = latest_of(station, WorldStatus, 1.5)
        red = next(r for r in status.robots if r.colour == "red")
        assert not red.claimed and red.held == "stand"

        players.append(Daemon(*player_argv(port)))
        players[1].wait_line("drives red 1 of the world", timeout=120)
        red = next(r for r in latest_of(station, WorldStatus, 1.5).robots if r.colour == "red")
        assert red.claimed and red.claims == 2
        station.close()
    finally:
        for p in players:
            p.stop()
        code = sim.stop()
    assert code == 0
    assert any("red 1: 2 claims" in line for line in sim.lines), sim.lines[-4:]


def test_a_player_whose_claim_is_refused_exits_naming_why():
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), WorldOptions(percepts="model")) as world:
        argv = player_argv(world.server.port)
        argv[argv.index("--team") + 1] = "9"
        done = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=180)
    assert done.returncode == 2
    assert "no_robot" in done.stderr and "team 9" in done.stderr, done.stderr[-500:]


def test_a_body_address_that_is_not_one_is_refused_by_name():
    done = subprocess.run(
        [sys.executable, "-m", "player", "--body", "127.0.0.1:55000"], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 2 and "tcp://HOST:PORT" in done.stderr


def test_with_the_worlds_sensor_model_the_core_perceives_what_the_world_sends():
    """`--percepts model`: the frames carry percepts, and the Core takes them where --sim-percepts' go (its
    percept source): My Environment fills with the landmarks the world's sensor model saw."""
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), WorldOptions(percepts="model")) as world:
        body = RemoteBody("127.0.0.1", world.server.port, 1, 1)
        core = build_core(body, percepts=body.percepts)
        dock = Dock(name="p", team=1, number=1, streams=PLAYER_STREAMS, commands=core.commands.names, port=0)
        collector = Collector()
        core.dock = Outlets(dock, [collector])
        seen = 0
        for _ in range(90):
            frame = core.step()
            seen += len(body.percepts(frame)[0].objects)
        body.close()
    assert seen > 0, "the world's sensor model saw nothing in 3 s of head scanning"
    environments = [m for m in collector.messages if isinstance(m, Environment)]
    assert any(env.objects for env in environments), "My Environment never had an object"
