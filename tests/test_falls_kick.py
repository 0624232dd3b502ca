"""The walk after kick_forward on the simulated robot: the robot never ends up on its back (issue 15).

Two hand-overs flipped it over backwards (player/motion/manager.py): a kick asked while the robot walked
started mid-step and threw the body back onto its haunches (a hind knee folded under it, pitch -0.45 rad), and
the next walk tipped it over its tail; a walk asked in the middle of the kick cut the swing and started from
a body pitched back on three legs. The truth's body up vector (its vertical component: 1 upright, 0 on a side,
-1 on the back) is watched at every camera frame.
"""

from __future__ import annotations

import math

import pytest

from protocol.messages import GroundTruth, HeadRequest, MotionRequest
from sim.falls import fallen
from station.motion_run import MotionRun

pytestmark = pytest.mark.timeout(300)

KICK = MotionRequest(head=HeadRequest(), special_action="kick_forward")
KICK_ASKED = 2.0  # s: how long the planner asks for the kick (planner.toml's kick_duration)
WALK_AFTER = 3.0  # s of walking after the kick
UPRIGHT = 0.5  # the body's up vector's vertical component stays above this (60 deg from upright; 0.64 seen at worst)
SEEDS = (0, 1)
AFTER = {
    "forward": (0.25, 0.0, 0.0),
    "backward": (-0.2, 0.0, 0.0),
    "sideways": (0.0, 0.12, 0.0),
    "turning": (0.0, 0.0, 1.2),
}


def up(truth: GroundTruth) -> float:
    """The vertical component of the body's up axis (1 upright, -1 on its back)."""
    return math.cos(truth.robot_roll) * math.cos(truth.robot_pitch)


@pytest.fixture(scope="module", params=SEEDS, ids=[f"seed {s}" for s in SEEDS])
def run(request):
    with MotionRun(seed=request.param) as r:
        yield r


def lowest_up(r: MotionRun, steps: list[tuple[float, MotionRequest]]) -> tuple[float, bool]:
    """From standing, drive `steps` ((seconds, request) each): the lowest up component seen, and fallen at the end."""
    r.place(-1.0, 0.0, 0.0)
    r.body.place_ball(1.5, 1.5)  # out of the way: the kicks swing at nothing
    assert r.run(0.5)
    seen: list[float] = []
    r.harness.on_frame = lambda frame, truth: seen.append(up(truth))
    try:
        for seconds, request in steps:
            r.run(seconds, request)
    finally:
        r.harness.on_frame = None
    return min(seen), fallen(r.truth())


def walking(forward: float, left: float, turn: float) -> MotionRequest:
    return MotionRequest(forward, left, turn, HeadRequest(), special_action="")


@pytest.mark.parametrize("after", list(AFTER))
def test_a_kick_asked_while_walking_then_a_walk_never_tips_the_robot_over(run: MotionRun, after: str) -> None:
    steps = [(1.0, walking(0.25, 0.0, 0.0)), (KICK_ASKED, KICK), (WALK_AFTER, walking(*AFTER[after]))]
    lowest, down = lowest_up(run, steps)
    assert lowest > UPRIGHT and not down, f"up component fell to {lowest:+.2f}, fallen at the end: {down}"


@pytest.mark.parametrize("cut", [0.38, 0.40])
def test_a_walk_asked_during_the_kick_waits_for_its_end_and_never_tips_the_robot_over(
    run: MotionRun, cut: float
) -> None:
    """Cut just after the swing (0.34 s in), the paw held forward: before the fix a walk backward from there once
    rolled the robot over (2 of 48 cut trials at seed 0, depending on the simulator's history)."""
    for after in ("backward", "forward"):
        lowest, down = lowest_up(run, [(cut, KICK), (WALK_AFTER, walking(*AFTER[after]))])
        assert lowest > UPRIGHT and not down, f"{after}: up component fell to {lowest:+.2f}, fallen: {down}"
    run.place(-1.0, 0.0, 0.0)
    assert run.run(0.5)
    motion = run.motion
    assert run.run(cut, KICK) and motion.playing is not None and motion.playing.action.name == "kick_forward"
    kick = motion.playing
    assert run.walk(kick.action.duration - cut - 0.1, *AFTER["forward"])
    assert motion.playing is kick, "the kick runs to its end"
    assert run.walk(0.2, *AFTER["forward"])
    assert motion.playing is None and not motion.walk.standing, "then the walk takes over"


def test_the_kick_asked_while_walking_starts_once_the_walk_has_stopped(run: MotionRun) -> None:
    run.place(-1.0, 0.0, 0.0)
    assert run.walk(1.0, 0.25)
    run.run(1 / 30, KICK)
    motion = run.motion
    assert motion.playing is None or motion.playing.action.name != "kick_forward", "not from a moving walk"
    assert run.run(0.6, KICK)
    assert motion.playing is not None and motion.playing.action.name == "kick_forward"
    assert motion.walk.standing
