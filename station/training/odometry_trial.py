"""The walk training's fitness with the odometry in it (issue 13): forward distance less an odometry penalty.

A fast walk is worth little if the player cannot tell where it went: with the stiffer servo the trained
walks made 0.35 m/s but their odometry erred 12-16 % (tests/bench/locomotion.py's goal: under 10 %). So each
candidate, after the simulator trial's tries (sim.training_supervisor, the forward distance), walks
`seconds` of random requests (station/training/odometry_fit.py's random walk, as the locomotion bench's), its
odometry factors are fitted to that walk, and the error left after the fit (per metre, counted per 2 s
request as the bench counts it) costs `penalty` m of fitness per m/m beyond `goal`; each fall in the random
walk costs the trial's fall penalty. The factors are fitted per candidate because a walk's calibration is
re-done when it is shipped (tests/bench/calibrate_odometry.py --write): what matters is the error that no
calibration removes. The fit is in-sample, so it errs low: train with a goal below the bench's.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sim.training_supervisor import TrialResult
from station.training.odometry_fit import RandomWalk, fit_factors, random_walk, segment_error
from station.training.sim_fitness import SimWalkFitness

DEFAULT_SECONDS = 24.0  # s of random requests per candidate (12 requests of 2 s)
DEFAULT_GOAL = 0.10  # m/m, the locomotion bench's goal
DEFAULT_PENALTY = 20.0  # m of fitness per m/m of odometry error beyond the goal: 0.05 past it costs 1 m


class OdometryCheckError(ValueError):
    """An odometry check setting is out of range; the message names it."""


@dataclass(frozen=True)
class OdometryCheck:
    """How a candidate's odometry is judged: `walks` random walks of `seconds`, `penalty` m per m/m past `goal`.

    The walks run at the trial's seed, seed + 1, ...: one walk at one seed is overfitted (walk_issue13_odometry.md).
    """

    seconds: float = DEFAULT_SECONDS
    goal: float = DEFAULT_GOAL
    penalty: float = DEFAULT_PENALTY
    walks: int = 1

    def __post_init__(self) -> None:
        for name, lo, hi in (("seconds", 2.0, 600.0), ("goal", 0.0, 1.0), ("penalty", 0.0, 1000.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                raise OdometryCheckError(f"OdometryCheck.{name}: must be a number in {lo:g}..{hi:g}, got {value!r}")
        if isinstance(self.walks, bool) or not isinstance(self.walks, int) or not 1 <= self.walks <= 10:
            raise OdometryCheckError(f"OdometryCheck.walks: must be a whole number in 1..10, got {self.walks!r}")


@dataclass(frozen=True)
class OdometryTrialResult:
    """A candidate's fitness: the simulator trial's, less the odometry's and the random walk's falls' penalties."""

    fitness: float
    walk: TrialResult  # the forward tries
    odometry_error: float  # m/m, after the candidate's own fitted factors
    metres: float  # m truly walked in the random walk's whole segments
    falls: int  # in the random walk
    factors: dict[str, float]  # the fitted odometry_* factors

    def to_plain(self) -> dict[str, Any]:
        return {
            "fitness": self.fitness,
            "walk": self.walk.to_plain(),
            "odometry_error": self.odometry_error,
            "metres": self.metres,
            "falls": self.falls,
            "factors": dict(self.factors),
        }


@dataclass(frozen=True)
class OdometryWalkFitness:
    """SimWalkFitness's trial, then the odometry check; plain data only, so a worker process can run it."""

    walk: SimWalkFitness
    check: dict[str, Any] = dataclasses.field(default_factory=lambda: dataclasses.asdict(OdometryCheck()))

    @classmethod
    def create(cls, walk: SimWalkFitness, check: OdometryCheck) -> OdometryWalkFitness:
        return cls(walk, dataclasses.asdict(check))

    def __call__(self, genes: Sequence[float]) -> OdometryTrialResult:
        check = OdometryCheck(**self.check)
        settings = self.walk.trial_settings
        trial = self.walk(genes)
        params = self.walk.params(genes)
        each = [random_walk(params, check.seconds, settings.seed + k) for k in range(check.walks)]
        walked = RandomWalk(tuple(s for w in each for s in w.segments), sum(w.falls for w in each))
        factors = fit_factors(walked.rows, walked.truths) if walked.rows else {}
        error, metres = segment_error(walked, params.replace(**factors))
        if error != error:  # NaN: not one whole segment walked (it fell in each): the worst error counted
            error = 1.0
        fitness = trial.fitness - check.penalty * max(0.0, error - check.goal) - settings.fall_penalty * walked.falls
        return OdometryTrialResult(fitness, trial, error, metres, walked.falls, factors)
