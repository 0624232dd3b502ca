"""The kick model (player/planner/kick_model.py) against the simulator: a kick from a start it was not measured on
stops where the model says, within its spread; a broken model file is refused naming the file and the key."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from player.config_file import ConfigError
from player.planner.kick_model import load_kick_model, model_path
from player.planner.params import PlannerParams
from station.kick_model_tool import KICKS
from station.kick_trial import KickTrial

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
