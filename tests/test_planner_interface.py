"""The Planner interface (player/planner/interface.py): every planner has it, the Core takes nothing else, and
Core.swap_planner, the one way to change the planner, keeps a head a station holds.

A real Core on a real SimBody (no camera), built as the player daemon builds it; the head commands go through
its real command table.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from player.__main__ import PLANNERS, build_core
from player.core import Core
from player.motion.beacon_trials import BeaconWalkTrials
from player.planner.inputs import PlannerInputs
from player.planner.interface import Planner, check_planner
from player.planner.stand_and_scan import StandAndScan
from protocol.messages import Command, HeadRequest, MotionRequest
from sim.body import SimBody
from sim.config import SimConfig
from station.baseline_goalie import SimpleGoalie

HELD = HeadRequest(-0.3, 0.4, 0.0, scan=False)


@pytest.fixture
def core() -> Iterator[Core]:
    body = SimBody(SimConfig(seed=2, camera=False))
    try:
        yield build_core(body)
    finally:
        body.close()


def command(core: Core, name: str, **args: object) -> None:
    result = core.commands.execute(Command(1, name, dict(args)))
    assert result.ok, result.text


def test_every_planner_is_a_planner(core: Core) -> None:
    planners = [make() for make in PLANNERS.values()] + [BeaconWalkTrials(core), SimpleGoalie()]
    assert all(isinstance(p, Planner) for p in planners)
    assert isinstance(core.planner, Planner)


def test_the_core_refuses_what_is_not_a_planner_naming_what_it_lacks() -> None:
    class NoState:
        head = HeadRequest()

        def step(self, inputs: PlannerInputs) -> MotionRequest:
            return MotionRequest()

    with pytest.raises(TypeError, match="NoState is not a Planner: it has no state"):
        check_planner(NoState())
    body = SimBody(SimConfig(seed=2, camera=False))
    try:
        with pytest.raises(TypeError, match="no state"):
            Core(body, planner=NoState())  # type: ignore[arg-type]
        core = Core(body)
        with pytest.raises(TypeError, match="no state"):
            core.swap_planner(NoState())  # type: ignore[arg-type]
        assert isinstance(core.planner, StandAndScan), "a refused planner takes no one's place"
    finally:
        body.close()


def test_a_swap_returns_the_planner_it_replaced_and_the_held_head_goes_with_the_place(core: Core) -> None:
    first = core.planner
    command(core, "set_head", tilt=HELD.tilt, pan=HELD.pan)
    assert first.head == HELD
    second = StandAndScan()
    assert core.swap_planner(second) is first and core.planner is second
    assert second.head == HELD, "the station still holds the head"
    core.step()  # the new planner plays, the head where the station holds it
    command(core, "head_scan", on=True)  # the station gives the head back: to the planner in place now
    assert second.head.scan
    assert core.swap_planner(first) is second
    assert first.head.scan, "the head given back while the other planner played is the first's again"


def test_a_head_held_before_a_beacon_trial_does_not_stop_the_trial_s_sweep(core: Core) -> None:
    before = core.planner
    command(core, "set_head", tilt=HELD.tilt, pan=HELD.pan)
    command(core, "walk_trial", trial_id="t1", params={})
    trials = core.planner
    assert isinstance(trials, BeaconWalkTrials)
    assert trials.head.scan, "the trial sweeps for landmarks, whatever head was held before it"
    command(core, "set_head", tilt=HELD.tilt, pan=HELD.pan)
    assert trials.head == HELD, "a set_head during the trial holds the head"
    command(core, "walk_trial_abort", trial_id="t1")
    assert core.planner is before and before.head == HELD, "the old planner comes back with the held head"
