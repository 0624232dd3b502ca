"""Monte Carlo localization (a baseline for S-Loc): N weighted pose samples, low-variance resampling.

Per camera frame: every particle makes the odometry's motion with its own noise (a relative error
on each component, a heading drift per metre, and a small jitter that keeps the set diverse while
the robot stands); the observation model (player.localization.observation_model, shared with
SRL) multiplies each weight by the likelihood of this frame's landmarks and lines; when the
effective sample size falls below a fraction of N, the set is resampled with the low-variance
sampler (Thrun, Burgard & Fox, Probabilistic Robotics, Table 4.4). The estimate is the weighted
mean position and circular mean heading; its confidence falls with the set's spread.

Plain MCL, as the report says, does not recover from a kidnap: once every particle is in the wrong
place, none is left near the right one (`random_fraction` > 0 would scatter a few anew each frame;
0 by default). SRL (srl.py) adds the sensor resetting that does recover. What a kidnap by the rules does
not need: before a match and at half time, when the officials carry the robot to its kick-off place, `seed`
draws half the particles around that place and keeps the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from player.config_file import CONFIG_DIR, check, from_table, integer, number, read_toml
from player.localization.landmarks import DEFAULT_MAP, LandmarkMap, pose_on
from player.localization.localizer import OnLandmarkMap, Placement, frame_time
from player.localization.observation_model import ObservationParams, likelihoods
from player.localization.odometry import Motion, OdometryTracker
from protocol import field, random_streams
from protocol.messages import Environment, LinePercepts, Particles, Percepts, Pose2D, PoseEstimate

CONFIG_PATH = CONFIG_DIR / "mcl.toml"
HALF_LENGTH, HALF_WIDTH = field.CARPET_LENGTH / 2, field.CARPET_WIDTH / 2  # m


@dataclass(frozen=True)
class MCLParams:
    """The [mcl] table of player/config/mcl.toml: the sample set and the motion model."""

    particles: int = integer(1000, 1, 1_000_000, "particles")
    forward_noise: float = number(0.2, 0.0, 2.0, "1")  # relative error of each step's forward motion
    left_noise: float = number(0.3, 0.0, 2.0, "1")  # relative error of the sideways motion
    turn_noise: float = number(0.3, 0.0, 2.0, "1")  # relative error of the turn
    turn_per_metre: float = number(0.2, 0.0, 10.0, "rad/m")  # heading error per metre travelled
    jitter_position: float = number(0.01, 0.0, 1.0, "m")  # per frame, even standing still
    jitter_heading: float = number(0.02, 0.0, 1.0, "rad")  # per frame
    resample_fraction: float = number(0.5, 0.0, 1.0, "1")  # resample when N_eff < this x N
    random_fraction: float = number(0.0, 0.0, 1.0, "1")  # particles scattered anew per resampling (0: plain MCL)
    initial_spread: float = number(0.3, 0.0, 10.0, "m")  # reset around a pose of confidence 0.5: this spread
    confidence_spread: float = number(0.5, 0.01, 10.0, "m")  # the estimate's confidence is exp(-spread / this)
    seed: int = integer(0, 0, 2**32 - 1, "1")  # the run's seed: the filter's stream is its own key of it

    def __post_init__(self) -> None:
        check(self)


def load_mcl_params(path: str | Path = CONFIG_PATH) -> tuple[ObservationParams, MCLParams]:
    """The [observation] and [mcl] tables of mcl.toml; ConfigError names the file and key of any problem."""
    data = read_toml(path)
    return from_table(ObservationParams, data, str(path), "observation"), from_table(MCLParams, data, str(path), "mcl")


class MonteCarloLocalization(OnLandmarkMap):
    """MCL (see the module docstring); `name` is "mcl"."""

    name = "mcl"
    stream_key = random_streams.MCL  # its random stream of the run's seed, independent of the sensor model's

    def __init__(
        self,
        params: MCLParams | None = None,
        observation: ObservationParams | None = None,
        landmarks: LandmarkMap = DEFAULT_MAP,
    ) -> None:
        if params is None or observation is None:
            loaded_obs, loaded = load_mcl_params()
            params = params if params is not None else loaded
            observation = observation if observation is not None else loaded_obs
        self._set_map(landmarks)
        self.observation = observation
        self.params = params
        self.rng = random_streams.stream(params.seed, self.stream_key)
        self.reset()

    @property
    def observation(self) -> ObservationParams:
        return self._observation

    @observation.setter
    def observation(self, observation: ObservationParams) -> None:
        self._observation = observation
        self._obs = observation.vector()

    # --- the localizer ------------------------------------------------------------

    def _map_changed(self) -> None:
        self.estimate = self._estimate(self.estimate.time)  # from the turned particles

    def reset(self, pose: PoseEstimate | None = None) -> None:
        """Particles spread over the carpet (None), or around `pose` (in our frame), the less sure the wider."""
        n = self.params.particles
        if pose is None:
            self.x, self.y, self.theta = self._scatter(n)
        else:
            pose = pose_on(pose, self.landmarks)
            spread = self.params.initial_spread * (1.0 - pose.confidence) * 2.0 + 0.02  # m
            self.x = pose.x + self.rng.normal(0.0, spread, n)
            self.y = pose.y + self.rng.normal(0.0, spread, n)
            self.theta = pose.theta + self.rng.normal(0.0, spread, n)  # rad: as many radians as metres
        self.weight = np.full(n, 1.0 / n)
        self._likelihood = np.empty(n)
        self._odometry = OdometryTracker()
        self.time: float | None = None
        self.estimate = self._estimate(0.0)

    def seed(self, place: Placement) -> None:
        """`place.share` of the particles drawn anew around `place`, the rest kept as they are: if the robot is not
        there, the observations weigh the drawn ones down. Resampled first, so that every particle weighs the same
        and the share is one of the belief, not just of the count."""
        n = self.x.shape[0]
        k = int(round(place.share * n))
        if k < 1:
            return
        self._resample()
        rng, which = self.rng, self.rng.choice(n, k, replace=False)
        self.x[which] = np.clip(place.x + rng.normal(0.0, place.spread, k), -HALF_LENGTH, HALF_LENGTH)
        self.y[which] = np.clip(place.y + rng.normal(0.0, place.spread, k), -HALF_WIDTH, HALF_WIDTH)
        self.theta[which] = place.theta + rng.normal(0.0, place.heading_spread, k)
        self.estimate = self._estimate(self.estimate.time)

    def update(
        self, environment: Environment | None, percepts: Percepts | None, lines: LinePercepts | None, odometry: Pose2D
    ) -> PoseEstimate:
        """Motion update, observation update and (when needed) resampling; the weighted mean pose."""
        now = frame_time(environment, percepts, self.time)
        self._predict(self._odometry.motion(odometry))
        lm = self._builder.from_percepts(percepts)
        ln = self._builder.lines(lines)
        if lm.shape[0] or ln.shape[0]:
            self._correct(lm, ln)
        self.time = now
        self.estimate = self._estimate(now)
        return self.estimate

    def particles(self, time: float) -> Particles:
        """The sample set as a message."""
        f32 = np.float32
        return Particles(time, self.name, self.x.astype(f32), self.y.astype(f32), self.theta.astype(f32),
                         self.weight.astype(f32), self.landmarks.defending)

    # --- steps ------------------------------------------------------------------------

    def _predict(self, m: Motion) -> None:
        """Every particle makes the motion `m` with its own noise."""
        p, n = self.params, self.x.shape[0]
        noise = self.rng.standard_normal((7, n))
        f = m.forward * (1.0 + p.forward_noise * noise[0])
        s = m.left * (1.0 + p.left_noise * noise[1])
        t = m.turn * (1.0 + p.turn_noise * noise[2]) + p.turn_per_metre * math.hypot(m.forward, m.left) * noise[3]
        c, si = np.cos(self.theta), np.sin(self.theta)
        self.x = self.x + f * c - s * si + p.jitter_position * noise[4]
        self.y = self.y + f * si + s * c + p.jitter_position * noise[5]
        self.theta = self.theta + t + p.jitter_heading * noise[6]
        np.clip(self.x, -HALF_LENGTH, HALF_LENGTH, out=self.x)
        np.clip(self.y, -HALF_WIDTH, HALF_WIDTH, out=self.y)

    def _correct(self, lm: np.ndarray, ln: np.ndarray) -> float:
        """Weigh the particles by this frame's observations; resample if needed. Returns the mean likelihood."""
        like = self._likelihood
        likelihoods(self.x, self.y, self.theta, lm, ln, self._segments, self._obs, like)
        mean_like = float(like.mean())
        w = self.weight * like
        total = w.sum()
        if not total > 0.0:  # every particle ruled out (outlier = 0): start over from the observations' side
            w = np.full_like(w, 1.0 / w.shape[0])
        else:
            w /= total
        self.weight = w
        if 1.0 / float(np.dot(w, w)) < self.params.resample_fraction * w.shape[0]:
            self._resample()
        return mean_like

    def _resample(self) -> None:
        """Low-variance resampling, then `random_fraction` of the particles scattered anew."""
        n = self.weight.shape[0]
        cumulative = np.cumsum(self.weight)
        cumulative[-1] = 1.0
        picks = (self.rng.random() + np.arange(n)) / n
        index = np.searchsorted(cumulative, picks)
        self.x, self.y, self.theta = self.x[index], self.y[index], self.theta[index]
        self.weight = np.full(n, 1.0 / n)
        k = int(round(self.params.random_fraction * n))
        if k:
            which = self.rng.choice(n, k, replace=False)
            self.x[which], self.y[which], self.theta[which] = self._scatter(k)

    def _scatter(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """k poses uniformly over the carpet, any heading."""
        rng = self.rng
        return (rng.uniform(-HALF_LENGTH, HALF_LENGTH, k), rng.uniform(-HALF_WIDTH, HALF_WIDTH, k),
                rng.uniform(-math.pi, math.pi, k))

    def _estimate(self, now: float) -> PoseEstimate:
        w = self.weight
        x, y = float(np.dot(w, self.x)), float(np.dot(w, self.y))
        theta = math.atan2(float(np.dot(w, np.sin(self.theta))), float(np.dot(w, np.cos(self.theta))))
        spread = math.sqrt(max(0.0, float(np.dot(w, (self.x - x) ** 2 + (self.y - y) ** 2))))
        confidence = math.exp(-spread / self.params.confidence_spread)
        return PoseEstimate(now, x, y, theta, confidence, self.name, self.landmarks.defending)
