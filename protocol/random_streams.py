"""The run's random streams: one seed (`cerberus-player --seed`), an independent stream for each consumer.

Two consumers seeded alike with numpy's `default_rng(seed)` draw the very same numbers: the sensor
model's noise (sim) and the particle filter's motion noise (player) would be one stream, their errors
correlated. Each consumer takes instead the stream of its own key, numpy's SeedSequence spawn key
(as `SeedSequence(seed).spawn(n)` gives its children), so that the same seed still gives the same
run. The keys are listed here, in one place, since player and sim must agree that none is taken twice.
"""

from __future__ import annotations

import numpy as np

#: Spawn keys of the consumers of the run's seed. SimBody's own three, 0 to 2, are what it has always drawn
#: (SeedSequence(seed).spawn(3), the same streams): the camera's noise, the retired odometry's, the accelerometer's.
CAMERA = 0
RETIRED_ODOMETRY = 1
ACCELEROMETER = 2
PERCEPT_MODEL = 3  # sim.percept_model.SimulatedPercepts (--sim-percepts)
MCL = 4  # player.localization.mcl.MonteCarloLocalization
SRL = 5  # player.localization.srl.SensorResettingLocalization


def stream(seed: int, key: int) -> np.random.Generator:
    """The random stream of consumer `key` for the run's `seed`, independent of every other key's."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(key,)))


def robot_stream(seed: int, key: int, robot: int) -> np.random.Generator:
    """Consumer `key`'s stream for robot `robot` (>= 0) of a many-robot world: one child of the key's stream each
    (spawn key (key, robot)), independent of each other and of `stream(seed, key)`."""
    if robot < 0:
        raise ValueError(f"robot_stream: robot must be >= 0, got {robot}")
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(key, robot)))
