"""The trial supervisor for gait training (report Sec. 6.5, the Webots supervisor's part).

The robot starts standing at the middle of the yellow goal, facing the sky-blue goal (+x), walks
with one candidate parameter set for MOTIONTIME seconds, and is put back; this is done NUMOFTRY
times. Each try's result is the forward distance along the start heading (the report's fitness),
optionally less a penalty for falling and for sideways drift. The overall fitness is the mean of
the tries without the largest and the smallest (with fewer than three tries, the plain mean).

The supervisor knows nothing of the player: what walks is a sim.harness Controller (started on the
settled robot's frame, then joint targets for every camera frame), which the station builds from the
player's motion engine (station.training.sim_fitness); sim.harness steps it and judges falls (sim.falls).
Every trial builds its own SimBody from the settings' seed, so the same parameters give the same fitness
in any process, in any order. The tries differ by a small seeded jitter of the start pose (a simulator is
otherwise exactly repeatable, and dropping the extremes of identical runs would mean nothing).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from protocol import field
from sim.body import SimBody
from sim.config import SimConfig
from sim.harness import Controller, Harness

#: The middle of the yellow goal (on its goal line), facing the sky-blue goal: m, m, rad.
YELLOW_GOAL_START = (-field.FIELD_LENGTH / 2, 0.0, 0.0)


class TrialSettingsError(ValueError):
    """A trial setting is out of range; the message names it."""


@dataclass(frozen=True)
class TrialSettings:
    """How each candidate is tried. Time in s, distances in m, angles in rad."""

    motion_time: float = 6.0  # MOTIONTIME: walking time of one try
    tries: int = 3  # NUMOFTRY
    settle_time: float = 0.2  # standing after the placement, before the walk starts (not measured)
    start: tuple[float, float, float] = YELLOW_GOAL_START
    jitter: tuple[float, float] = (0.01, 0.02)  # standard deviation of the start's y (m) and heading (rad)
    fall_penalty: float = 1.0  # m subtracted from a try that falls (0: the report's plain distance)
    drift_penalty: float = 0.0  # m subtracted per m of sideways drift
    seed: int = 0
    physics_hz: int = 250

    def __post_init__(self) -> None:
        def check(name: str, value: float, lo: float, hi: float) -> None:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                raise TrialSettingsError(f"TrialSettings.{name}: must be a number in {lo:g}..{hi:g}, got {value!r}")

        check("motion_time", self.motion_time, 0.1, 600.0)
        check("settle_time", self.settle_time, 0.0, 10.0)
        check("fall_penalty", self.fall_penalty, 0.0, 100.0)
        check("drift_penalty", self.drift_penalty, 0.0, 100.0)
        check("jitter[0]", self.jitter[0], 0.0, 0.5)
        check("jitter[1]", self.jitter[1], 0.0, 1.0)
        if isinstance(self.tries, bool) or not isinstance(self.tries, int) or not 1 <= self.tries <= 100:
            raise TrialSettingsError(f"TrialSettings.tries: must be a whole number in 1..100, got {self.tries!r}")
        SimConfig(seed=self.seed, physics_hz=self.physics_hz, camera=False, start_pose=self.start)  # checks them

    def to_plain(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_plain(cls, data: dict[str, Any]) -> TrialSettings:
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in data.items()})


@dataclass(frozen=True)
class TryResult:
    """One try: how far it went forward and sideways (m), whether it fell, when (s), and its fitness."""

    distance: float
    drift: float
    fell: bool
    duration: float  # s walked (less than MOTIONTIME after a fall)
    fitness: float


@dataclass(frozen=True)
class TrialResult:
    """All tries of one candidate and the overall fitness (trimmed mean of the tries' fitness)."""

    fitness: float
    tries: tuple[TryResult, ...]

    @property
    def falls(self) -> int:
        return sum(t.fell for t in self.tries)

    @property
    def speed(self) -> float:
        """m/s, mean forward distance per walked second over the tries."""
        walked = sum(t.duration for t in self.tries)
        return sum(t.distance for t in self.tries) / walked if walked > 0 else 0.0

    def to_plain(self) -> dict[str, Any]:
        return {"fitness": self.fitness, "tries": [dataclasses.asdict(t) for t in self.tries]}

    @classmethod
    def from_plain(cls, data: dict[str, Any]) -> TrialResult:
        return cls(float(data["fitness"]), tuple(TryResult(**t) for t in data["tries"]))


def trimmed_mean(values: Sequence[float]) -> float:
    """The mean without the largest and the smallest value (Sec. 6.5); the plain mean of fewer than three."""
    ordered = sorted(values)
    if not ordered:
        raise ValueError("trimmed_mean of no values")
    kept = ordered[1:-1] if len(ordered) >= 3 else ordered
    return sum(kept) / len(kept)


class TrialSupervisor:
    """Runs the tries of one candidate on a fresh simulated robot and computes its fitness."""

    def __init__(self, settings: TrialSettings) -> None:
        self.settings = settings

    def run(self, make_walker: Callable[[], Controller]) -> TrialResult:
        """Try a new walker from `make_walker()` NUMOFTRY times; the trimmed-mean fitness."""
        s = self.settings
        rng = np.random.default_rng(s.seed)
        config = SimConfig(seed=s.seed, physics_hz=s.physics_hz, camera=False, start_pose=s.start)
        tries = []
        with SimBody(config) as body:
            for _ in range(s.tries):
                dy, dth = rng.normal(0.0, 1.0, 2) * np.array(s.jitter)
                tries.append(self._try(Harness(body, make_walker()), float(dy), float(dth)))
        return TrialResult(trimmed_mean([t.fitness for t in tries]), tuple(tries))

    def _try(self, harness: Harness, dy: float, dth: float) -> TryResult:
        """One try: placed, settled, MOTIONTIME of walking (a fall ends it), measured along the start heading."""
        s = self.settings
        x0, y0, th0 = s.start
        x0, y0 = x0 - math.sin(th0) * dy, y0 + math.cos(th0) * dy  # sideways of the start heading
        harness.place(x0, y0, th0 + dth)
        harness.body.place_ball(0.0, field.FIELD_WIDTH / 2 + field.BORDER_SIDE / 2)  # out of the way, beside the field
        t0 = harness.settle(s.settle_time).time
        start = harness.truth()
        walked = harness.run(s.motion_time, stop_on_fall=True)
        truth = harness.truth()
        dx, dyw = truth.robot.x - start.robot.x, truth.robot.y - start.robot.y
        c, sn = math.cos(th0), math.sin(th0)  # measured along the nominal start heading
        distance, drift = c * dx + sn * dyw, -sn * dx + c * dyw
        fitness = distance - s.drift_penalty * abs(drift) - (s.fall_penalty if walked.fell else 0.0)
        return TryResult(distance, drift, walked.fell, walked.end - t0, fitness)
