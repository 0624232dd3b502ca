"""The pushing guard in the shared world with a real player process (issue 15): the match referee's pushing rule,
judged on the world's truth, is never broken by our attacker at a ball an opponent sits on.

The staging is the scrum that drew most pushing calls in matches: the ball under an opponent's chin, between its
front paws, where our attacker grabs at it with the opponent right ahead. The opponent has no player (it stands
where it is put); our attacker's player runs the soccer planner with the sensor model's percepts (`--percepts
model`, to keep it short). Contact is the referee's own test (station/match/referee.py's `_pushes`: centre to
centre within PUSH_DISTANCE, within PUSH_CONE of our heading); the rule calls a contact that lasts more than
PUSHING_TIME; the test leaves half a second of it for an opponent that presses on. In matches the guard backed off
for a fixed second at 0.15 m/s, which the walk's acceleration left at a few centimetres, and a robot that had walked
nose past nose into the other was locked to it: a back-off dragged the other robot along, the contact never broke,
and the attacker was called."""

from __future__ import annotations

import math

import pytest

from protocol.messages import WorldTruth
from station.match.challenge import Challenge, ChallengeConfig, Setup
from station.match.referee import _pushes
from station.match.rules import PUSHING_TIME

pytestmark = pytest.mark.timeout(600)

SITTER = ("blue", 1, 0.8, 0.0, math.pi)  # no player: faces our attacker, the ball under its chin
BALL = (SITTER[2] - 0.09, 0.0)  # m, world frame: between the sitter's front paws (its chin is 0.14 m ahead)
ATTACKER = ("red", 2, -0.2, 0.05, 0.0)  # behind the ball, facing it and the goal beyond (red attacks +x)
PARKED = ("red", 1, -0.5, -1.9, math.pi / 2)  # red 1 has no player: out of play on the carpet's border
TIME = 40.0  # s of simulated time
NEAR = 0.4  # m, centre to centre: the attacker came to the sitter's ball (the ball between keeps them 0.38 m apart)


class ContactWatch:
    """Times the attacker's contacts with the sitter as the referee would: the longest, and how many began; and how
    near the attacker came to the sitter's ball."""

    def __init__(self) -> None:
        self.since: float | None = None  # s: the contact under way began
        self.longest = 0.0  # s
        self.contacts = 0
        self.nearest = math.inf  # m, the attacker's centre from the sitter's
        self.now = 0.0

    def judge(self, truth: WorldTruth) -> None:
        self.now = truth.time
        robots = {(r.colour, r.number): r for r in truth.robots}
        ours, theirs = robots[ATTACKER[:2]], robots[SITTER[:2]]
        self.nearest = min(self.nearest, math.dist((ours.pose.x, ours.pose.y), (theirs.pose.x, theirs.pose.y)))
        if not _pushes(ours.pose, theirs.pose):
            self.since = None
            return
        if self.since is None:
            self.since, self.contacts = truth.time, self.contacts + 1
        self.longest = max(self.longest, truth.time - self.since)

    def summary(self) -> dict[str, object]:
        return {"longest": self.longest, "contacts": self.contacts, "line": f"longest contact {self.longest:.1f} s"}


@pytest.mark.parametrize("seed", [1, 4])  # with a 1 s back-off at 0.15 m/s and no brake: 2.7 s and 5.0 s of contact
def test_an_attacker_at_a_ball_an_opponent_sits_on_never_pushes_it_for_the_referees_3_s(seed: int) -> None:
    watch = ContactWatch()
    setup = Setup(
        robots=(PARKED, ATTACKER, SITTER),
        ball=BALL,
        players=(2,),
        player_options=("--planner", "soccer"),
        world_options=(),
        duration=TIME,
        referee=lambda: watch,
    )
    result = Challenge(ChallengeConfig("pushing", seed=seed, percepts="model"), setup).run(progress=lambda _: None)
    assert watch.now >= TIME - 1.0, f"the run ended at {watch.now:.1f} s: {result.track[-1:]}"
    assert watch.nearest <= NEAR, f"the staging failed: the attacker came no nearer than {watch.nearest:.2f} m"
    assert watch.longest <= PUSHING_TIME - 0.5, f"in contact {watch.longest:.1f} s at a stretch ({watch.contacts})"
