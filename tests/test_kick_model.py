"""The kick model (player/planner/kick_model.py) against the simulator: a kick from a start it was not measured on
stops where the model says, within its spread; a broken model file is refused naming the file and the key; the fit
(station/kick_model_tool.py) leaves out the runs in which no kick was played."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from player.config_file import ConfigError
from player.planner.kick_model import load_kick_model, model_path
from player.planner.params import PlannerParams
from station.kick_model_tool import KICKS, fit
from station.kick_trial import KickOutcome, KickTrial

pytestmark = pytest.mark.timeout(300)


def test_every_shipped_kick_has_a_model_beside_its_action_file() -> None:
    for kick in KICKS:
        assert model_path(kick).exists(), f"run `cerberus kick-model --kick {kick}`"
        assert load_kick_model(kick).runs >= 3


def test_the_forward_kick_stops_where_its_model_says() -> None:
    """A start and seed the model was not measured on (cerberus kick-model draws from seed 0 in x < -0.5)."""
    model = load_kick_model("kick_forward")
    params = dataclasses.replace(PlannerParams.load(), kick_action="kick_forward")
    with KickTrial((-0.3, -0.4, 0.3), seed=77, camera=False, params=params) as trial:
        outcome = trial.run()
    got = (outcome.travel * math.cos(outcome.direction), outcome.travel * math.sin(outcome.direction))
    predicted = model.landing((0.0, 0.0), 0.0)
    miss = math.dist(got, predicted)
    assert outcome.upright
    assert outcome.played
    assert miss <= model.miss_radius(3.0), f"stopped {miss:.2f} m from the prediction {predicted}"
    far_off = model.landing((0.0, 0.0), math.pi / 2)  # the same kick predicted for a robot facing left
    assert math.dist(got, far_off) > model.miss_radius(3.0), "the test can fail: a wrong heading is far off"


def test_a_broken_kick_model_is_refused_naming_file_and_key(tmp_path: Path) -> None:
    model_path("kick_forward", tmp_path).write_text("[kick]\ntravel = -2.0\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"kick_forward\.kick\.toml: kick\.travel: must be in 0\.\.10"):
        load_kick_model("kick_forward", tmp_path)
    with pytest.raises(ConfigError, match="kick_left.kick.toml"):
        load_kick_model("kick_left", tmp_path)  # missing


def test_the_model_tells_kicks_that_stay_in_play_from_kicks_out() -> None:
    model = load_kick_model("kick_forward")
    assert model.stays_in_play((0.0, 0.0), 0.0), "up the middle"
    assert model.stays_in_play((1.8, 0.1), 0.0), "into the goal"
    assert not model.stays_in_play((0.0, 1.5), 0.6), "over the side line"
    assert not model.stays_in_play((1.5, 1.2), -0.2), "over the goal line beside the goal"
    assert not model.stays_in_play((-1.0, 0.0), math.pi), "over our own goal line"


def outcome(direction: float, travel: float, cause: str = "success", played: bool = True) -> KickOutcome:
    """A kick's outcome as KickTrial reports it (rad, m), the robot upright."""
    return KickOutcome(travel, direction, 2.0, True, cause, (0.0, 0.0, 0.0), played)


def test_the_fit_leaves_out_the_runs_in_which_no_kick_was_played() -> None:
    """A set-up that gave up moved the ball only by its walk (0.48 rad off, 0.1 m): counted, it would pull the mean
    direction and the median travel its way."""
    kicks = [outcome(0.05, 2.0), outcome(-0.05, 1.8), outcome(0.0, 1.9)]
    no_kick = outcome(0.48, 0.1, cause="timeout", played=False)
    model = fit([*kicks, no_kick, no_kick])
    assert model.runs == 3
    assert model.direction == pytest.approx(0.0, abs=1e-9)
    assert model.travel == pytest.approx(1.9)
    assert fit([*kicks, no_kick, no_kick]) == fit(kicks)
    with pytest.raises(ValueError, match="no kick played in 2 runs"):
        fit([no_kick, no_kick])


def test_a_set_up_that_gives_up_reports_no_kick_played() -> None:
    """Far too short a set-up (0.2 s: the ball is still at the chin) ends without a kick; the trial says so."""
    params = dataclasses.replace(PlannerParams.load(), kick_action="kick_forward", kick_setup_time=0.2)
    with KickTrial((-1.0, 0.0, 0.0), seed=3, camera=False, params=params) as trial:
        outcome = trial.run()
    assert outcome.cause in ("timeout", "hold limit")
    assert not outcome.played
    assert outcome.travel < 0.2, "the ball was not kicked"
