"""Seeding the localization at the kick-off place (issue 15): before a match (INITIAL) and at half time the
officials put every robot at its kick-off place (rules, not ground truth), so the localizer takes that place
as a hypothesis beside its own estimate, and the observations decide.

Per localizer: a robot that was carried there is localized there at once; one that was not (its estimate was
right) keeps its estimate. In the player (a Core on the real simulator, vision's stand-in): a goalie in its
goal at INITIAL knows where it is from the first frames; one carried to its new goal at half time, too."""

from __future__ import annotations

import math
import socket

import numpy as np
import pytest

from player.communication import Communication
from player.core import Core
from player.localization.localizer import Localizer, Placement
from player.localization.mcl import MonteCarloLocalization
from player.localization.sloc import SLoc, SLocParams
from player.localization.srl import SensorResettingLocalization, SRLParams
from protocol import field
from protocol import gamecontroller as gc
from protocol.messages import Percepts, Pose2D, PoseEstimate
from sim.body import SimBody
from sim.config import SimConfig
from sim.percept_model import StandIn
from station.player_process import free_port
from tests.test_localization import ORIGIN, angle_error, exact_percepts, tiny_params
from tests.test_localization_player import FPS, Recording, own_frame, position_error
from tests.waiting import wait_for

pytestmark = pytest.mark.timeout(180)

GOALIE = Pose2D(*field.kickoff_position(1, kicking=False))  # in its goal, facing the field (our frame)
STAYED = Pose2D(-GOALIE.x, -GOALIE.y, math.pi)  # the goalie's estimate after a change of ends had it not moved
SEEN_FROM_GOAL = ("skyblue", "skyblue-left", "skyblue-right")  # what a goalie in the yellow goal sees ahead
SEEN_FROM_OTHER_GOAL = ("yellow", "yellow-left", "yellow-right")


def sloc() -> SLoc:
    return SLoc(SLocParams(input="raw"))


def mcl() -> MonteCarloLocalization:
    return MonteCarloLocalization(*tiny_params(1000))


def srl() -> SensorResettingLocalization:
    params, observation = tiny_params(1000)
    return SensorResettingLocalization(params, observation, SRLParams())


LOCALIZERS = {"sloc": sloc, "mcl": mcl, "srl": srl}


def seeded(make) -> Localizer:
    """A localizer sure the goalie stayed put at the change of ends (STAYED), then seeded at its kick-off place."""
    localizer = make()
    localizer.reset(PoseEstimate(0.0, STAYED.x, STAYED.y, STAYED.theta, 1.0, localizer.name))
    localizer.seed(Placement(GOALIE.x, GOALIE.y, GOALIE.theta))
    return localizer


def watch(localizer: Localizer, truth: Pose2D, names: tuple[str, ...], frames: int) -> PoseEstimate:
    """`frames` frames of noise-free percepts of `names` from `truth`, the robot standing; the last estimate."""
    for k in range(frames):
        estimate = localizer.update(None, exact_percepts(truth, names, k / FPS, k), None, ORIGIN)
    return estimate


@pytest.mark.parametrize("name", LOCALIZERS)
def test_a_robot_carried_to_its_kick_off_place_is_localized_there_at_once(name: str):
    """Its estimate said the other goal (where it stood before the ends changed); it sees what the kick-off place
    shows: within a third of a second it is there (without the seed MCL never is: no particle was near)."""
    estimate = watch(seeded(LOCALIZERS[name]), GOALIE, SEEN_FROM_GOAL, 10)
    assert position_error(estimate, GOALIE) < 0.15 and angle_error(estimate.theta, GOALIE.theta) < 0.15, estimate


@pytest.mark.parametrize("name", LOCALIZERS)
def test_a_robot_nobody_carried_keeps_its_estimate(name: str):
    """The seed is a hypothesis, not a reset: what the robot sees from where it stayed wins over it."""
    estimate = watch(seeded(LOCALIZERS[name]), STAYED, SEEN_FROM_OTHER_GOAL, 10)
    assert position_error(estimate, STAYED) < 0.15 and angle_error(estimate.theta, STAYED.theta) < 0.15, estimate


@pytest.mark.parametrize("name", ["mcl", "srl"])
def test_a_particle_filter_draws_half_its_particles_around_the_place_and_keeps_the_rest(name: str):
    localizer = seeded(LOCALIZERS[name])
    p = localizer.particles(0.0)
    near = np.hypot(p.x - GOALIE.x, p.y - GOALIE.y) < 1.0
    stayed = np.hypot(p.x - STAYED.x, p.y - STAYED.y) < 1.0
    assert near.mean() == pytest.approx(0.5, abs=0.02) and stayed.mean() == pytest.approx(0.5, abs=0.02)
    assert np.hypot(p.x[near] - GOALIE.x, p.y[near] - GOALIE.y).mean() == pytest.approx(
        0.3 * math.sqrt(math.pi / 2), rel=0.15
    )
    assert p.weight.sum() == pytest.approx(1.0, abs=1e-4)


def test_s_loc_holds_the_place_until_it_sees_a_landmark_and_not_on_lines_alone():
    """S-Loc keeps one estimate: the seed's, at the seed's confidence; its own stays the alternative until a
    landmark is in view (nothing seen, or only lines, which look the same from both ends, do not choose)."""
    localizer = seeded(sloc)
    blind = localizer.update(None, Percepts(0.0, 0), None, ORIGIN)
    assert (blind.x, blind.y, blind.theta) == pytest.approx((GOALIE.x, GOALIE.y, GOALIE.theta))
    assert blind.confidence == pytest.approx(0.5)
    estimate = watch(localizer, STAYED, SEEN_FROM_OTHER_GOAL, 1)  # the first landmarks: it stayed, after all
    assert position_error(estimate, STAYED) < 0.15 and estimate.confidence > 0.5


# --- in the player: a Core on the real simulator, the GameController's packets over UDP -----------------------------


def control(state: int, first_half: bool) -> bytes:
    """A control packet naming team 5 red (it defends the yellow goal in the first half) and team 99."""
    players = tuple(gc.RobotInfo() for _ in range(gc.MAX_PLAYERS))
    teams = (gc.TeamInfo(team_number=5, field_player_colour=1, players=players), gc.TeamInfo(team_number=99))
    return gc.pack_control(gc.ControlPacket(state=state, first_half=int(first_half), teams=teams))


class RefereedCore:
    """Red's goalie (team 5, number 1) on a SimBody at `start` (world frame), its Core hearing our packets."""

    def __init__(self, start: Pose2D, localizer: str) -> None:
        self.comm = Communication(
            5,
            1,
            gc_port=0,
            gc_return_port=free_port(kind=socket.SOCK_DGRAM),
            team_port=free_port(kind=socket.SOCK_DGRAM),
        )
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.body = SimBody(SimConfig(seed=8, camera=False, start_pose=(start.x, start.y, start.theta)))
        self.core = Core(self.body, communication=self.comm, planner=Recording())
        self.core.percept_stand_in = StandIn(self.body)
        self.core.localization.select(localizer)

    def __enter__(self) -> RefereedCore:
        self.comm.start()
        return self

    def __exit__(self, *_: object) -> None:
        self.comm.stop()
        self.udp.close()
        self.body.close()

    def hear(self, state: int, first_half: bool) -> None:
        """The GameController's packet, heard before the next frame."""
        self.udp.sendto(control(state, first_half), ("127.0.0.1", self.comm.gc_port))
        wait_for(
            lambda: (
                self.comm.game_state().first_half == first_half and self.comm.game_state().state == gc.STATES[state]
            ),
            5.0,
            "the packet heard",
        )

    def run(self, seconds: float) -> tuple[PoseEstimate, Pose2D]:
        """Step for `seconds`; the estimate and the truth in the frame of the goal defended now."""
        for _ in range(int(seconds * FPS)):
            self.core.step()
        estimate = self.core.localization.estimate
        return estimate, own_frame(self.body.ground_truth().robot, estimate.defending)


@pytest.mark.parametrize("localizer", ["sloc", "mcl"])
def test_a_goalie_in_its_goal_at_initial_knows_where_it_is_within_a_few_frames(localizer: str):
    """Put at its kick-off place before the match (the red goalie, in the yellow goal), the player starts in
    INITIAL: a third of a second later its estimate is there (from (0, 0), knowing nothing, it was not)."""
    with RefereedCore(GOALIE, localizer) as rc:
        rc.hear(0, first_half=True)
        estimate, truth = rc.run(1 / 3)
    assert estimate.defending == field.YELLOW
    assert position_error(estimate, truth) < 0.25 and angle_error(estimate.theta, truth.theta) < 0.25, estimate


@pytest.mark.parametrize("localizer", ["sloc", "mcl"])
def test_a_goalie_carried_to_its_new_goal_at_half_time_knows_where_it_is(localizer: str):
    """Localized in the yellow goal in the first half (seeded at INITIAL), carried to the sky-blue goal (its
    kick-off place in the second half) as the second half's READY begins: a second later its estimate is there, in
    the new frame."""
    with RefereedCore(GOALIE, localizer) as rc:
        rc.hear(0, first_half=True)  # INITIAL: the goalie is put in its goal (and localizes there)
        rc.run(0.5)
        rc.hear(3, first_half=True)
        estimate, truth = rc.run(1.5)
        assert position_error(estimate, truth) < 0.2, "localized in the first half"
        carried = field.team_frame(GOALIE.x, GOALIE.y, GOALIE.theta, field.SKYBLUE)  # world frame
        rc.body.place_robot(*carried)
        rc.hear(1, first_half=False)
        estimate, truth = rc.run(1.0)
    assert estimate.defending == field.SKYBLUE
    assert position_error(truth, GOALIE) < 0.1, "the robot stands at its new kick-off place"
    assert position_error(estimate, truth) < 0.25 and angle_error(estimate.theta, truth.theta) < 0.25, estimate
