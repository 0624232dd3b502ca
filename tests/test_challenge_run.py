"""`cerberus challenge` end to end, briefly: the world, three real player processes and the referee start, run a few
seconds of the passing challenge with the sensor model's percepts, stop, and write the summary."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from station.match.challenge import Challenge, ChallengeConfig
from station.match.challenge_cli import SETUPS

pytestmark = pytest.mark.timeout(400)


def test_a_short_passing_challenge_runs_real_players_and_writes_its_summary(tmp_path: Path) -> None:
    summary = tmp_path / "passing.json"
    config = ChallengeConfig("passing", seed=2, duration=4.0, percepts="model", summary=summary)
    result = Challenge(config, SETUPS["passing"](2)).run(progress=lambda line: None)
    assert result.duration >= 4.0, "the world ran to the end"
    assert result.team_messages > 0 and result.largest_message <= 128, "the players spoke, within 128 bytes"
    written = json.loads(summary.read_text())
    assert written["referee"]["line"].endswith("tried") and written["challenge"] == "passing"
    assert set(written["track"][0]["robots"]) == {"red 1", "red 2", "red 3"}
    moved = written["track"][-1]["robots"]["red 1"] != written["track"][0]["robots"]["red 1"]
    assert moved, "player 1 went for the ball before it"
