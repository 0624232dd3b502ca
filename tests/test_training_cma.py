"""The CMA-ES baseline is fair to the ES: the same start (the base walk evaluated first), initial steps and budget.

On the simulator's walk fitness (real PyBullet trials, short ones) from the player's walk.toml, as
tests/bench/training.py runs them.
"""

from __future__ import annotations

import dataclasses
import tempfile
import threading
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import pytest

from sim.training_supervisor import TrialSettings
from station.training.cma_baseline import UNIFORM_SHARE, initial_shares, make_strategy, run_cma
from station.training.es import ESConfig, EvolutionStrategy, Individual
from station.training.init_file import load_init_file
from station.training.session import DEFAULT_INIT
from station.training.sim_fitness import SimWalkFitness
from station.training.trainer import Trainer
from station.training.walk_genes import base_params, gene_names

SHORT = TrialSettings(motion_time=0.5, tries=1, seed=0)  # s of walking per trial: enough to differ, quick


def walk_config(lam: int = 2, generations: int = 1) -> ESConfig:
    """The shipped init file, from the base walk (walk.toml) with a tiny budget."""
    config = load_init_file(DEFAULT_INIT)
    base = base_params().values()
    walk = tuple(float(base[n]) for n in gene_names(config))
    return dataclasses.replace(config, mu=1, rho=1, lam=lam, max_generations=generations, initial="base", base=walk)


class Recorded:
    """The Trainer's fitness source on a trial function, recording every (genes, fitness) in order."""

    name = "recorded"

    def __init__(self, trial: SimWalkFitness) -> None:
        self.trial = trial
        self.evaluated: list[tuple[tuple[float, ...], float]] = []

    def batch(self, genes: Sequence[Sequence[float]]) -> list[float]:
        values = [self.trial(g).fitness for g in genes]
        self.evaluated += [(tuple(g), f) for g, f in zip(genes, values)]
        return values

    def evaluate(self, batch: Sequence[Individual], stop: threading.Event) -> Iterator[tuple[int, float, Any]]:
        for index, value in enumerate(self.batch([ind.genes for ind in batch])):
            yield index, value, None


def test_es_and_cma_es_both_evaluate_the_base_walk_first_and_spend_the_same_budget() -> None:
    config = walk_config()
    trial = SimWalkFitness.create(gene_names(config), base_params(), SHORT)
    es_source, cma_source = Recorded(trial), Recorded(trial)
    with tempfile.TemporaryDirectory() as folder:
        trainer = Trainer(config, es_source, folder)
        trainer.run()
    cma = run_cma(cma_source.batch, config)
    (es_genes, es_fitness), (cma_genes, cma_fitness) = es_source.evaluated[0], cma_source.evaluated[0]
    assert es_genes == cma_genes == config.base
    assert es_fitness == cma_fitness > 0.0  # the same base walk, the same (deterministic) trial
    assert len(es_source.evaluated) == len(cma_source.evaluated) == cma.evaluations == config.evaluations
    assert trainer.es.best[0].fitness >= es_fitness and cma.fitness >= cma_fitness  # best ever: the base included
    assert len({g for g, _ in cma_source.evaluated}) == config.lam  # the other offspring are drawn, not the base


def test_es_and_cma_es_start_with_the_same_step_as_a_share_of_each_range() -> None:
    config = walk_config(lam=6)
    span = np.array(config.upper) - np.array(config.lower)
    es_shares = [np.array(ind.sigmas) / span for ind in EvolutionStrategy(config).ask()]
    strategy = make_strategy(config)
    assert all(np.allclose(s, initial_shares(config)) for s in es_shares)  # the ES draws generation 0 with sigma_max
    assert np.allclose(strategy.stds, initial_shares(config), rtol=1e-4)  # CMA-ES's initial standard deviations
    first = strategy.ask()
    assert np.allclose(first[0], (np.array(config.base) - config.lower) / span)  # the base, injected
    assert len(first) == config.lam


def test_a_uniform_start_is_centred_with_the_spread_of_a_uniform_draw() -> None:
    config = dataclasses.replace(walk_config(lam=4), initial="uniform")
    strategy = make_strategy(config)
    assert np.allclose(strategy.mean, 0.5)
    assert np.allclose(strategy.stds, UNIFORM_SHARE, rtol=1e-4)
    assert UNIFORM_SHARE == pytest.approx(np.std(np.random.default_rng(0).uniform(size=200_000)), rel=1e-2)
