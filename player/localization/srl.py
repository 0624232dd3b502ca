"""Sensor Resetting Localization (Lenser & Veloso, ICRA 2000): MCL that re-seeds from the sensors when lost.

After MCL's observation update, the mean likelihood of the particles tells how well the set
explains what is seen, per observation (the mean likelihood's n-th root for n observations, so
the threshold does not depend on how many landmarks are in view). Our version keeps a running
mean of it (`smoothing`), so that one false percept does not throw half the set away; below
`reset_threshold` a fraction 1 - mean / threshold of the particles (at most `max_reset_fraction`) is replaced by
poses drawn from the sensor readings: a landmark seen at distance d and bearing b puts the robot
on the circle of radius d (plus noise) around it, heading so that the landmark is at bearing b.
Of `candidates` such poses per replaced particle, the likeliest under all of this frame's
observations are kept (importance resampling), so two landmarks in view pick the circles' crossing.
This is what lets SRL recover from a kidnap, which plain MCL does not. Seen lines weigh the
candidates but do not seed them (a line alone fits too many places).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from player.config_file import check, from_table, integer, number, read_toml
from player.localization.landmarks import DEFAULT_MAP, LandmarkMap
from player.localization.mcl import CONFIG_PATH, HALF_LENGTH, HALF_WIDTH, MCLParams, MonteCarloLocalization
from player.localization.observation_model import ObservationParams, likelihoods
from protocol import random_streams
from protocol.messages import PoseEstimate


@dataclass(frozen=True)
class SRLParams:
    """The [srl] table of player/config/mcl.toml."""

    reset_threshold: float = number(0.3, 0.0, 1.0, "1")  # per observation, mean likelihood below which to reset
    max_reset_fraction: float = number(0.5, 0.0, 1.0, "1")  # the most particles replaced in one frame
    candidates: int = integer(4, 1, 64, "1")  # sensor-based candidates drawn per particle replaced
    smoothing: float = number(0.3, 0.01, 1.0, "1")  # weight of this frame in the running mean likelihood (1: none)

    def __post_init__(self) -> None:
        check(self)


def load_srl_params(path: str | Path = CONFIG_PATH) -> SRLParams:
    """The [srl] table of mcl.toml; ConfigError names the file and key of any problem."""
    return from_table(SRLParams, read_toml(path), str(path), "srl")


class SensorResettingLocalization(MonteCarloLocalization):
    """SRL (see the module docstring); `name` is "srl"."""

    name = "srl"
    stream_key = random_streams.SRL

    def __init__(
        self,
        params: MCLParams | None = None,
        observation: ObservationParams | None = None,
        srl: SRLParams | None = None,
        landmarks: LandmarkMap = DEFAULT_MAP,
    ) -> None:
        self.srl = srl if srl is not None else load_srl_params()
        self.resets = 0  # particles replaced from the sensors so far
        super().__init__(params, observation, landmarks)

    def reset(self, pose: PoseEstimate | None = None) -> None:
        super().reset(pose)
        self._average: float | None = None  # running mean of the per-observation likelihood

    def _correct(self, lm: np.ndarray, ln: np.ndarray) -> float:
        mean_like = super()._correct(lm, ln)
        n_obs = lm.shape[0] + ln.shape[0]
        if lm.shape[0] == 0:
            return mean_like
        per_observation = mean_like ** (1.0 / n_obs)
        if self._average is None:
            self._average = per_observation
        else:
            self._average += self.srl.smoothing * (per_observation - self._average)
        threshold = self.srl.reset_threshold
        if self._average >= threshold:
            return mean_like
        n = self.x.shape[0]
        k = int(min(self.srl.max_reset_fraction, 1.0 - self._average / threshold) * n)
        if k < 1:
            return mean_like
        self._resample()  # equal weights, so replacing particles keeps the set a fair sample
        x, y, theta = self._from_sensors(lm, ln, k)
        which = self.rng.choice(n, k, replace=False)
        self.x[which], self.y[which], self.theta[which] = x, y, theta
        self.resets += k
        return mean_like

    def _from_sensors(self, lm: np.ndarray, ln: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """k poses drawn from the landmark readings, the likeliest of k x candidates (see the module docstring)."""
        rng, o = self.rng, self.observation
        m = k * self.srl.candidates
        p = lm[:, 4] / lm[:, 4].sum() if lm[:, 4].sum() > 0 else None
        j = rng.choice(lm.shape[0], m, p=p)
        d = lm[j, 2] + rng.standard_normal(m) * (o.distance_sigma + o.distance_sigma_per_metre * lm[j, 2])
        b = lm[j, 3] + rng.standard_normal(m) * o.bearing_sigma
        phi = rng.uniform(-math.pi, math.pi, m)  # where on the circle around the landmark
        x = np.clip(lm[j, 0] + np.abs(d) * np.cos(phi), -HALF_LENGTH, HALF_LENGTH)
        y = np.clip(lm[j, 1] + np.abs(d) * np.sin(phi), -HALF_WIDTH, HALF_WIDTH)
        theta = phi + math.pi - b  # the landmark, seen from (x, y), lies at bearing b (as S-Loc's Eq. 4.25)
        like = np.empty(m)
        likelihoods(x, y, theta, lm, ln, self._segments, self._obs, like)
        total = like.sum()
        if not total > 0.0:
            pick = rng.choice(m, k, replace=False)
        else:
            cumulative = np.cumsum(like / total)
            cumulative[-1] = 1.0
            pick = np.searchsorted(cumulative, (rng.random() + np.arange(k)) / k)
        return x[pick], y[pick], theta[pick]
