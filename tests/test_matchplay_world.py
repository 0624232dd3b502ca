"""Match play in the shared world: a full player's Core (camera, vision, My Environment, S-Loc, the multi-layer
planner) drives a robot of a real Arena to the ball while another robot stands in its way; it goes round, reaching
the ball without touching the other: their true outlines (the referee's, nose to rump and paw to paw) never meet,
the one in the way is never moved, and it is never in front of the walker within the referee's contact distance.
Once with the camera and vision, once with the sensor model's percepts (`--percepts model`: sim.percept_model sees
the other robot too). And the demo's attacker alone (sensor model percepts) scores, letting go of the ball before
the referee's holding call (judged on the truth as station/match/referee.py does) and never falling."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from player.__main__ import build_core
from player.planner.planner import MultiLayerPlanner
from protocol.messages import GroundTruth, Pose2D, WorldTruth
from sim.arena import Arena, ArenaConfig
from sim.config import SimConfig
from sim.falls import fallen
from sim.percept_model import StandIn
from station.match.referee import HOLD_RADIUS, chin
from station.match.rules import BALL_HOLDING_TIME, HOLDING_DISTANCE
from station.planner_trial import PlannerTrial, in_goal
from tests.test_world_server_players import ArenaBody

SEED = 5
WALKER = (-1.6, 0.0, 0.0)  # m, m, rad: red 1, driven by the Core (it plays player 2, the attacker, unconnected)
STANDER = (-0.55, 0.03, math.pi)  # blue 1, standing on the way, facing the walker
BALL = (0.2, 0.12)  # m, beyond it
REACHED = 0.3  # m, the walker's centre this near the ball's: reached
CONTACT = 0.25  # m, centre to centre: the referee's PUSH_DISTANCE (station/match/referee.py) ...
CONE = math.radians(45.0)  # rad: ... within its PUSH_CONE ahead
OUTLINE_X = (-0.10, 0.16)  # m, a robot's outline from rump to nose (the referee's OUTLINE_X) ...
OUTLINE_Y = 0.08  # m, ... and half its width, paws included
GAP = 0.02  # m the outlines must stay apart
TIME_LIMIT = 30.0  # s of simulated time
DEMO_TIME = 40.0  # s of simulated time for the demo's attacker to score (it takes about 22)


@pytest.mark.parametrize("percepts", ["camera", "model"])
def test_a_player_walks_round_a_robot_in_its_way_to_the_ball(tmp_path: Path, percepts: str):
    placement = tmp_path / "in_the_way.toml"
    rows = [f"[red.1]\nx = {WALKER[0]}\ny = {WALKER[1]}\ntheta = {WALKER[2]}"]
    rows += [f"[blue.1]\nx = {STANDER[0]}\ny = {STANDER[1]}\ntheta = {STANDER[2]}"]
    rows += [f"[ball]\nx = {BALL[0]}\ny = {BALL[1]}"]
    placement.write_text("\n".join(rows) + "\n")
    camera = percepts == "camera"
    with Arena(ArenaConfig(red=1, blue=1, seed=SEED, camera=camera, placement=placement)) as arena:
        model = None if camera else lambda frame: arena.percepts(arena.robots[0])
        core = build_core(ArenaBody(arena, pipeline=True), planner=MultiLayerPlanner(), percepts=model)
        touched, pushing, nearest, truth = [], [], math.inf, arena.truth()
        while truth.time < TIME_LIMIT and distance_to_ball(truth) > REACHED:
            core.step()
            truth = arena.truth()
            walker, stander = (r.pose for r in truth.robots)
            nearest = min(nearest, math.hypot(walker.x - stander.x, walker.y - stander.y))
            if outlines_meet(walker, stander):
                touched.append(round(truth.time, 2))
            if ahead_in_contact(walker, stander):
                pushing.append(round(truth.time, 2))
        stander = truth.robots[1].pose
    assert distance_to_ball(truth) <= REACHED, f"did not reach the ball in {TIME_LIMIT:g} s: {truth.robots[0].pose}"
    assert not touched, f"touched the robot in the way at {touched[:5]} s (centres {nearest:.2f} m apart at least)"
    assert not pushing, f"had it ahead in contact at {pushing[:5]} s"
    assert math.hypot(stander.x - STANDER[0], stander.y - STANDER[1]) < 0.03, "the robot in the way was moved"


def distance_to_ball(truth: WorldTruth) -> float:
    walker = truth.robots[0].pose
    return math.hypot(truth.ball[0] - walker.x, truth.ball[1] - walker.y)


def corners(pose: Pose2D) -> list[tuple[float, float]]:
    """The corners of a robot's outline, grown by half of GAP, field frame."""
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    grow = GAP / 2
    xs, ys = (OUTLINE_X[0] - grow, OUTLINE_X[1] + grow), (-OUTLINE_Y - grow, OUTLINE_Y + grow)
    return [(pose.x + c * x - s * y, pose.y + s * x + c * y) for x in xs for y in ys]


def outlines_meet(a: Pose2D, b: Pose2D) -> bool:
    """Whether two robots' outlines (rectangles) overlap: no axis of either separates them."""
    ca, cb = corners(a), corners(b)
    for theta in (a.theta, a.theta + math.pi / 2, b.theta, b.theta + math.pi / 2):
        ux, uy = math.cos(theta), math.sin(theta)
        pa, pb = [x * ux + y * uy for x, y in ca], [x * ux + y * uy for x, y in cb]
        if max(pa) < min(pb) or max(pb) < min(pa):
            return False
    return True


def ahead_in_contact(a: Pose2D, b: Pose2D) -> bool:
    """Whether `b` is in contact ahead of `a` as the referee's pushing call judges it."""
    dx, dy = b.x - a.x, b.y - a.y
    return math.hypot(dx, dy) <= CONTACT and abs(math.remainder(math.atan2(dy, dx) - a.theta, math.tau)) <= CONE


@pytest.mark.parametrize("seed", [0, 1])
def test_the_demo_attacker_scores_letting_go_of_the_ball_in_time_and_never_falls(seed: int):
    # The demo's start (cerberus-player --sim --sim-percepts: robot at (-1, 0) facing the ball on the centre spot).
    # The hold's limit ends each dribble; the kick's set-up lets go first. It once kicked from the chin instead, the
    # robot stepped onto the ball and lay on its back, searching, for the rest of the run.
    config = SimConfig()
    holds: list[tuple[float, float]] = []  # the truth's holds under the chin: (s, m carried)
    since: list[tuple[float, tuple[float, float]]] = []  # the hold under way: since when, from where
    fell: list[float] = []

    def judge(truth: GroundTruth) -> bool:
        cx, cy = chin(truth.robot)
        ball = truth.ball[:2]
        if math.hypot(ball[0] - cx, ball[1] - cy) <= HOLD_RADIUS:
            if not since:
                since.append((truth.time, ball))
            holds.append((truth.time - since[0][0], math.dist(ball, since[0][1])))
        else:
            since.clear()
        if fallen(truth):
            fell.append(truth.time)
        return in_goal(truth)

    with PlannerTrial(config.start_pose, config.ball, seed=seed, camera=False) as trial:
        trial.core.percept_stand_in = StandIn(trial.body)
        scored = trial.run(DEMO_TIME, judge)
    assert not fell, f"fell at {fell[0]:.1f} s"
    assert scored is not None, f"no goal in {DEMO_TIME:g} s"
    longest, farthest = max(h for h, _ in holds), max(c for _, c in holds)
    assert longest < BALL_HOLDING_TIME - 0.3 and farthest < HOLDING_DISTANCE, (longest, farthest)
