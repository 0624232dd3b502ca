"""Localization in the player: the Core on the real simulator with vision's stand-in (sim.percept_model),
the set_localizer command over the dock, crash handling, the GameController return packet, a kidnap on the
walking-capable robot, a team defending the sky-blue goal and changing ends at half time, and the benchmark's
recorded runs replayed through every localizer."""

from __future__ import annotations

import math
import socket
import time

import numpy as np
import pytest
from running_core import RunningCore, collect

from player.communication import Communication
from player.core import Core
from player.planner.inputs import PlannerInputs
from player.planner.stand_and_scan import StandAndScan
from protocol import field
from protocol import gamecontroller as gc
from protocol.framing import Connection
from protocol.messages import (
    Command,
    CommandResult,
    CrashReport,
    Environment,
    GroundTruth,
    MotionRequest,
    Particles,
    Pose2D,
    PoseEstimate,
    Subscribe,
)
from sim.body import SimBody
from sim.config import SimConfig
from sim.percept_model import StandIn
from station.localization.evaluation import contenders, load_run, replay
from station.localization.runs import record
from station.localization.scenarios import Kidnap, Scenario
from station.player_process import free_port
from tests.rigs import RefereedPlayer, refereed_player
from tests.waiting import wait_for

pytestmark = pytest.mark.timeout(180)
FPS = 30


def position_error(estimate: PoseEstimate, truth: Pose2D) -> float:
    return math.hypot(estimate.x - truth.x, estimate.y - truth.y)


def LocalizingCore() -> RunningCore:  # noqa: N802 (reads like the class it makes)
    """A camera-less Core with the percept stand-in instead of vision."""

    def stand_in(core: Core, body: SimBody) -> None:
        core.percept_stand_in = StandIn(body)

    return RunningCore(seed=3, camera=False, setup=stand_in)


def until(conn: Connection, predicate, timeout: float = 30.0) -> list:
    """Messages until one satisfies `predicate` (which is last); fails after `timeout` s."""
    out, end = [], time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            m = conn.receive(timeout=0.5).message
        except TimeoutError:
            continue
        out.append(m)
        if predicate(m):
            return out
    raise AssertionError(f"no matching message within {timeout} s")


def test_the_core_localizes_and_the_localizer_switches_on_command():
    with LocalizingCore() as rc:
        conn = Connection.connect("127.0.0.1", rc.dock.port)
        conn.client_handshake("station", "pytest")
        conn.send(Subscribe({"pose_estimate": 100.0, "ground_truth": 100.0, "environment": 100.0,
                             "particles": 100.0, "crash_report": 100.0}))
        until(conn, lambda m: isinstance(m, PoseEstimate) and m.time > 3.0)
        got = collect(conn, 1.0)
        truth = [m for m in got if isinstance(m, GroundTruth)][-1]
        sloc = [m for m in got if isinstance(m, PoseEstimate)][-1]
        assert sloc.localizer == "sloc" and position_error(sloc, truth.robot) < 0.2 and sloc.confidence > 0.5
        env = [m for m in got if isinstance(m, Environment)][-1]
        assert {o.kind for o in env.objects} >= {"beacon"}
        assert not [m for m in got if isinstance(m, Particles)]  # S-Loc has none

        conn.send(Command(1, "set_localizer", {"name": "mcl"}))
        conn.send(Command(2, "set_localizer", {"name": "kalman"}))
        conn.send(Command(3, "set_localizer", {"name": 5}))
        conn.send(Command(4, "set_localizer", {"localizer": "srl"}))
        got = until(conn, lambda m: isinstance(m, PoseEstimate) and m.localizer == "mcl")
        got += collect(conn, 1.0)
        results = {m.id: m for m in got if isinstance(m, CommandResult)}
        assert results[1].ok and results[1].value["localizer"] == "mcl"
        for bad in (2, 3):
            assert not results[bad].ok and "sloc, sloc_raw, mcl, srl" in results[bad].text
        assert not results[4].ok and "localizer" in results[4].text
        mcl = [m for m in got if isinstance(m, PoseEstimate)][-1]
        truth = [m for m in got if isinstance(m, GroundTruth)][-1]
        assert mcl.localizer == "mcl" and position_error(mcl, truth.robot) < 0.2  # started from S-Loc's estimate
        particles = [m for m in got if isinstance(m, Particles)][-1]
        assert particles.x.shape == (1000,) and particles.weight.sum() == pytest.approx(1.0, abs=1e-3)

        conn.send(Command(5, "fault", {"module": "localization"}))
        got = until(conn, lambda m: isinstance(m, CrashReport))
        assert got[-1].module == "localization"
        frame = rc.core.frame.frame
        got = until(conn, lambda m: isinstance(m, PoseEstimate) and rc.core.frame.frame > frame + 10)
        assert rc.core.localization.estimate is not None and rc.core.crashes == 1
        conn.close()


def test_a_kidnapped_robot_is_found_again_within_three_seconds():
    with SimBody(SimConfig(seed=4, camera=False)) as body:
        core = Core(body)
        core.percept_stand_in = StandIn(body)
        for _ in range(2 * FPS):
            core.step()
        assert position_error(core.localization.estimate, body.ground_truth().robot) < 0.2
        body.place_robot(1.3, -0.6, 2.6)  # carried away: the odometry sees nothing
        kidnapped, below_since = body.time, None
        while body.time < kidnapped + 6.0:
            core.step()
            if position_error(core.localization.estimate, body.ground_truth().robot) < 0.3:
                below_since = body.time if below_since is None else below_since
                if body.time - below_since >= 1.0:
                    break
            else:
                below_since = None
        assert below_since is not None and below_since - kidnapped < 3.0


def own_frame(truth: Pose2D, defending: str) -> Pose2D:
    """The simulator's (yellow-defending) pose `truth` in the frame of the team defending `defending`."""
    x, y, theta = field.team_frame(truth.x, truth.y, truth.theta, defending)
    return Pose2D(x, y, math.remainder(theta, math.tau))


def angle_error(a: float, b: float) -> float:
    return abs(math.remainder(a - b, math.tau))


class Recording(StandAndScan):
    """The stand-and-scan planner, keeping what the Core gave it last."""

    inputs: PlannerInputs | None = None

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        self.inputs = inputs
        return super().step(inputs)


def test_a_player_defending_the_sky_blue_goal_localizes_in_its_own_frame():
    """The robot in the simulator's +x half facing -x is, for the sky-blue team, in its own half facing the goal it
    attacks: the estimate and the planner's inputs are in that frame."""
    planner = Recording()
    with SimBody(SimConfig(seed=5, camera=False, start_pose=(1.0, 0.4, 0.3 - math.pi))) as body:
        core = Core(body, planner=planner, defend=field.SKYBLUE)
        core.percept_stand_in = StandIn(body)
        for _ in range(3 * FPS):
            core.step()
        truth = own_frame(body.ground_truth().robot, field.SKYBLUE)
        estimate = core.localization.estimate
    assert truth.x == pytest.approx(-1.0, abs=0.1) and angle_error(truth.theta, 0.3) < 0.1  # its start, sky-blue frame
    assert estimate.defending == field.SKYBLUE and estimate.confidence > 0.5
    assert position_error(estimate, truth) < 0.2 and angle_error(estimate.theta, truth.theta) < 0.15
    assert planner.inputs is not None and planner.inputs.defending == field.SKYBLUE
    assert planner.inputs.pose == estimate


def control(first_half: bool, team: int = 5, colour: int = 0) -> bytes:
    """A PLAYING control packet of the first or the second half naming team `team` (and team 99), whose field
    players wear `colour` (0 blue: it defends the sky-blue goal in the first half, 1 red: the yellow one)."""
    players = tuple(gc.RobotInfo() for _ in range(gc.MAX_PLAYERS))
    teams = (gc.TeamInfo(team_number=team, field_player_colour=colour, players=players), gc.TeamInfo(team_number=99))
    return gc.pack_control(gc.ControlPacket(state=3, first_half=int(first_half), teams=teams))


@pytest.mark.parametrize("fault", [None, "localization"])
def test_at_half_time_the_player_changes_ends_and_its_estimate_turns_with_the_frame(fault: str | None):
    """The GameController says firstHalf = 0: the team defends the other goal, and the estimate (the robot has not
    moved) is at once the same place in the other team's frame, without having to localize again. With a fault in
    localization in that very frame, the planner is given the localizer's own estimate, turned into the new frame
    (not the last frame's output, in the old one)."""
    comm = Communication(5, 2, gc_port=0, gc_return_port=free_port(kind=socket.SOCK_DGRAM),
                         team_port=free_port(kind=socket.SOCK_DGRAM))
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    planner = Recording()
    with SimBody(SimConfig(seed=6, camera=False)) as body:
        core = Core(body, communication=comm, defend=field.SKYBLUE, planner=planner)
        core.percept_stand_in = StandIn(body)
        comm.start()
        try:
            udp.sendto(control(first_half=True), ("127.0.0.1", comm.gc_port))
            wait_for(lambda: comm.game_state().packets_received == 1, 5.0, "the first half's packet heard")
            for _ in range(2 * FPS):
                core.step()
            before = core.localization.estimate
            assert before.defending == field.SKYBLUE
            assert position_error(before, own_frame(body.ground_truth().robot, field.SKYBLUE)) < 0.2
            udp.sendto(control(first_half=False), ("127.0.0.1", comm.gc_port))
            wait_for(lambda: not comm.game_state().first_half, 5.0, "the second half's packet heard")
            if fault is not None:
                core.inject_fault(fault)
            core.step()
            after = core.localization.estimate
            truth = body.ground_truth().robot  # the yellow-defending frame is the simulator's
        finally:
            comm.stop()
            udp.close()
    assert core.landmarks.defending == after.defending == field.YELLOW
    assert planner.inputs is not None and planner.inputs.pose == after and core.crashes == (fault is not None)
    assert (after.x, after.y) == pytest.approx((-before.x, -before.y), abs=0.05)  # one frame's update on top
    assert angle_error(after.theta, before.theta + math.pi) < 0.1
    assert position_error(after, truth) < 0.2 and angle_error(after.theta, truth.theta) < 0.15


def referee(player: RefereedPlayer, packet: bytes, until, timeout: float = 30.0) -> gc.ReturnPacket:
    """Send `packet` as the GameController does until a return packet satisfies `until`; the last one."""
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    end, ret = time.monotonic() + timeout, None
    try:
        while time.monotonic() < end:
            udp.sendto(packet, ("127.0.0.1", player.gc_port))
            ret = gc.unpack_return(player.returns.recvfrom(1024)[0])
            if until(ret):
                break
    finally:
        udp.close()
    assert ret is not None
    return ret


@pytest.fixture
def daemon():
    with refereed_player("--sim-percepts", "--planner", "stand") as player:  # it stays where it was put
        yield player


def test_the_return_packet_carries_the_estimated_pose_and_the_ball(daemon):
    packet = referee(daemon, control(first_half=True, colour=1),  # red: the yellow goal, as --defend's default
                     lambda p: p.ball_age >= 0 and abs(p.x + 1.0) < 0.2 and abs(p.y) < 0.2 and abs(p.theta) < 0.2)
    # The simulator's robot starts at (-1, 0) facing +x, the ball at the centre spot: 1 m ahead. (Not at its
    # kick-off place, (-1.2, 0.8), where the player seeds its estimate in INITIAL: it converges from there in about
    # 2 s, the heading last, so the packet awaited is one with all three, and the robot stands: the soccer planner
    # would walk it away from (-1, 0) meanwhile.)
    assert daemon.process.returncode is None
    assert packet.x == pytest.approx(-1.0, abs=0.2) and packet.y == pytest.approx(0.0, abs=0.2)
    assert abs(packet.theta) < 0.2
    assert 0.0 <= packet.ball_age < 2.0
    assert packet.ball_x == pytest.approx(1.0, abs=0.25) and packet.ball_y == pytest.approx(0.0, abs=0.25)


def test_the_return_packet_of_a_sky_blue_defender_is_in_its_frame_until_half_time():
    """`--defend skyblue`: the robot at the simulator's (-1, 0) facing +x is at (1, 0) facing -x in the sky-blue
    team's frame (the GameController's pose is in the frame of the goal attacked); in the second half, the
    yellow team's frame. (It stands: the soccer planner would walk it to its place.)"""
    with refereed_player("--sim-percepts", "--defend", "skyblue", "--planner", "stand") as player:
        first = referee(player, control(first_half=True),
                        lambda p: p.ball_age >= 0 and abs(p.x - 1.0) < 0.2 and abs(p.y) < 0.2)
        second = referee(player, control(first_half=False), lambda p: abs(p.x + 1.0) < 0.2 and abs(p.y) < 0.2)
        assert player.process.returncode is None
    assert first.x == pytest.approx(1.0, abs=0.2) and angle_error(first.theta, math.pi) < 0.2
    assert first.ball_x == pytest.approx(1.0, abs=0.25)  # the ball is 1 m ahead whatever the frame
    assert second.x == pytest.approx(-1.0, abs=0.2) and abs(second.theta) < 0.2


def test_a_recorded_run_gives_every_localizer_the_same_input(tmp_path):
    kidnap = Kidnap(2.5, Pose2D(1.0, 0.5, 2.0))
    scenario = Scenario("kidnap", 5.0, Pose2D(-1.9, 0.0, -math.pi / 2), seed=9, kidnaps=(kidnap,))
    path = record(scenario, tmp_path / "kidnap.mcap")
    run = load_run(path)
    assert run.name == "kidnap" and len(run.frames) == 5 * FPS
    assert run.kidnaps == (pytest.approx(2.5, abs=1.5 / FPS),)
    before = [f for f in run.frames if f.time <= run.kidnaps[0]]
    assert math.hypot(before[-1].truth.x - 1.0, before[-1].truth.y - 0.5) > 1.0
    after = [f for f in run.frames if f.time > run.kidnaps[0]][0]
    assert (after.truth.x, after.truth.y) == pytest.approx((1.0, 0.5), abs=0.05)
    walked = math.hypot(before[-1].odometry.x - before[0].odometry.x, before[-1].odometry.y - before[0].odometry.y)
    assert walked > 0.2  # the robot walked, and its odometry says so
    assert sum(len(f.percepts.objects) for f in run.frames) > 100
    results = {}
    for c in contenders():
        results[c.label] = replay(run, c)
        r = results[c.label]
        assert r.position_error.shape == (len(run.frames),) and np.all(np.isfinite(r.position_error))
        assert r.position_error[: len(before)].max() < 0.3, c.label  # all track the walk before the kidnap
        assert np.all(r.update_us > 0)
    again = replay(run, contenders()[0])
    assert np.array_equal(again.position_error, results["sloc_me"].position_error)  # the same input, the same output


def test_a_run_records_the_players_own_vision_when_asked(tmp_path):
    scenario = Scenario("route", 2.0, Pose2D(-1.0, 0.0, 0.0), seed=3)
    run = load_run(record(scenario, tmp_path / "route.mcap", source="vision"))
    assert len(run.frames) == 2 * FPS
    seen = {p.name for f in run.frames for p in f.percepts.objects}
    assert "skyblue" in seen  # the sky-blue goal, 3.7 m straight ahead, seen by vision in the camera image
    with pytest.raises(ValueError, match="vision, model"):
        record(scenario, tmp_path / "other.mcap", source="camera")
