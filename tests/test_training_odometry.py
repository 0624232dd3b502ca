"""The walk training's odometry check (issue 13): the calibration fit, the error per request, the fitness."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from player.motion.odometry import calibrated, frame_terms
from sim.training_supervisor import TrialSettings
from station.training.odometry_fit import SEGMENT, STEP, RandomWalk, fit_factors, segment_error
from station.training.odometry_trial import OdometryCheck, OdometryCheckError, OdometryWalkFitness
from station.training.session import TrainingOptions, TrainingSession
from station.training.sim_fitness import SimWalkFitness
from station.training.walk_genes import WALK_GENES, base_params
from tests.test_training_walk import tiny_init

BASE = base_params()
BASE_GENES = [float(BASE.values()[n]) for n in WALK_GENES]
#: Factors unlike walk.toml's, each inside its range, so a fit that returned the file's would fail.
MADE_UP = {
    "odometry_forward": 1.21,
    "odometry_forward_speed": -0.4,
    "odometry_backward": 0.83,
    "odometry_backward_speed": 0.25,
    "odometry_creep": 0.012,
    "odometry_left": 1.1,
    "odometry_turn": 0.92,
    "odometry_turn_forward": -0.6,
    "odometry_turn_left": 0.3,
    "odometry_left_turn": -0.5,
}
STEPS = round(SEGMENT / STEP)  # steps of a whole segment


def synthetic_walk(segments: int, seed: int = 3) -> RandomWalk:
    """Random requests whose true motion is exactly MADE_UP's calibration of the executed terms."""
    rng = np.random.default_rng(seed)
    params = BASE.replace(**MADE_UP)
    out = []
    for _ in range(segments):
        forward, left, turn = rng.uniform(-1, 1) * 0.3, rng.uniform(-1, 1) * 0.1, rng.uniform(-1, 1) * 1.0
        steps = []
        for _ in range(STEPS):
            terms = frame_terms(forward, left, turn, float(rng.uniform(0.5, 1.0)), STEP)
            steps.append((terms, calibrated(terms, params)))
        out.append(tuple(steps))
    return RandomWalk(tuple(out), falls=0)


def test_the_fit_finds_the_factors_that_made_the_motion() -> None:
    walk = synthetic_walk(12)
    assert fit_factors(walk.rows, walk.truths) == pytest.approx(MADE_UP, abs=1e-3)


def test_the_error_per_request_is_nil_for_the_true_factors_and_counts_a_wrong_one() -> None:
    walk = synthetic_walk(6)
    error, metres = segment_error(walk, BASE.replace(**MADE_UP))
    assert error == pytest.approx(0.0, abs=1e-9) and metres > 0.5
    off, _ = segment_error(walk, BASE.replace(**(MADE_UP | {"odometry_forward": 1.21 * 1.1})))
    assert 0.01 < off < 0.2  # 10 % more forward on the forward part only
    cut = RandomWalk((walk.segments[0][: STEPS // 2], *walk.segments[1:]), falls=1)
    assert segment_error(cut, BASE.replace(**MADE_UP))[1] < metres  # a segment cut short by a fall is not counted


def test_odometry_check_settings_out_of_range_are_named() -> None:
    with pytest.raises(OdometryCheckError, match=r"OdometryCheck.seconds: must be a number in 2..600, got 0.5"):
        OdometryCheck(seconds=0.5)
    with pytest.raises(OdometryCheckError, match="OdometryCheck.goal"):
        OdometryCheck(goal=float("nan"))
    with pytest.raises(OdometryCheckError, match="OdometryCheck.penalty"):
        OdometryCheck(penalty=-1.0)
    with pytest.raises(OdometryCheckError, match=r"OdometryCheck.walks: must be a whole number in 1..10, got 1.5"):
        OdometryCheck(walks=1.5)  # type: ignore[arg-type]


def test_the_fitness_loses_the_penalty_for_odometry_error_past_the_goal() -> None:
    """A real simulated random walk: the candidate's own fit leaves some error, which costs `penalty` m per m/m."""
    walk = SimWalkFitness.create(WALK_GENES, BASE, TrialSettings(motion_time=0.5, tries=1, settle_time=0.1))
    strict = OdometryWalkFitness.create(walk, OdometryCheck(seconds=6.0, goal=0.0, penalty=10.0))
    result = strict(BASE_GENES)
    assert result.walk == walk(BASE_GENES)  # the same tries as the plain fitness
    assert result.falls == 0 and result.metres > 0.3
    assert 0.005 < result.odometry_error < 0.5
    assert result.fitness == pytest.approx(result.walk.fitness - 10.0 * result.odometry_error)
    assert set(result.factors) == set(MADE_UP)
    lenient = OdometryWalkFitness.create(walk, OdometryCheck(seconds=6.0, goal=0.9, penalty=10.0))
    again = lenient(BASE_GENES)
    assert again.odometry_error == result.odometry_error  # the same seed: the same random walk
    assert again.fitness == result.walk.fitness  # within the goal: no penalty
    assert again.to_plain()["odometry_error"] == result.odometry_error
    two = OdometryWalkFitness.create(walk, OdometryCheck(seconds=6.0, goal=0.0, penalty=10.0, walks=2))(BASE_GENES)
    assert two.metres > 1.5 * result.metres  # a second walk, at the next seed
    assert two.odometry_error != result.odometry_error


def test_a_training_session_with_the_odometry_check_trains_on_it(tmp_path: Path) -> None:
    init = tiny_init(tmp_path, "walk_init.txt", generations=1)
    options = TrainingOptions(init_file=init, folder=tmp_path / "out", backend="serial", motion_time=0.5, tries=1)
    check = OdometryCheck(seconds=4.0, goal=0.0, penalty=50.0)
    plain = TrainingSession(options)
    with_odometry = TrainingSession(dataclasses.replace(options, folder=tmp_path / "odo", odometry=check))
    with plain, with_odometry:
        assert isinstance(with_odometry.trainer.fitness.trial, OdometryWalkFitness)  # type: ignore[attr-defined]
        assert plain.run().state == with_odometry.run().state == "done"
        best, best_odometry = plain.trainer.es.best[0], with_odometry.trainer.es.best[0]
    assert best_odometry.fitness < best.fitness - 0.05  # the same individuals, less the penalty
    assert math.isfinite(best_odometry.fitness)


def test_a_walk_with_no_whole_segment_has_no_error_to_count() -> None:
    """A walk that fell in every segment leaves no rows and no metres: NaN, which the fitness counts as the worst."""
    empty = RandomWalk((), falls=3)
    assert empty.rows == [] and empty.truths.shape == (0, 3)
    assert segment_error(empty, BASE) == (pytest.approx(math.nan, nan_ok=True), 0.0)
