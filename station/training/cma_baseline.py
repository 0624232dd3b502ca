"""The baseline for the report's ES: CMA-ES (pycma, `cma`) on the same fitness, bounds, start and budget.

CMA-ES runs in gene coordinates normalised to [0, 1] by the init file's bounds. To be a fair
comparison it starts where the ES starts and spends what the ES spends:

- the same start: from a base start (`initial = base`) the distribution is centred on the base
  genes and the base individual itself is its first evaluation (injected as is into the first
  generation), as it is the ES's individual 0; so both runs know the base walk's fitness and
  report their best ever. From a uniform start the mean is the centre of the bounds.
- the same initial step, as a share of each gene's range: the ES draws its generation 0 around
  the base with sigma_max, so CMA-ES's initial standard deviation of gene i is
  sigma_max_i / (max_i - min_i) (`initial_shares`); from a uniform start, the standard deviation
  of a uniform draw over the range, 1 / sqrt(12) of it.
- the same budget: lambda offspring per generation, stopping after lambda x max generations
  evaluations.

It maximises by minimising -fitness. The `cma` package is a test extra.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from station.training.es import ESConfig

UNIFORM_SHARE = 1.0 / math.sqrt(12.0)  # share of a gene's range: the standard deviation of a uniform draw over it
FAILED = 1e9  # what a non-finite fitness (a failed trial) is told as (CMA-ES minimises -fitness)


@dataclass
class CMAResult:
    """The best individual CMA-ES found, its fitness, and the best so far after each generation."""

    genes: tuple[float, ...]
    fitness: float
    evaluations: int
    history: list[float] = field(default_factory=list)


def initial_shares(config: ESConfig) -> np.ndarray:
    """Per gene, the initial step as a share of its range: sigma_max / (max - min), or 1/sqrt(12) uniformly."""
    span = np.array(config.upper) - np.array(config.lower)
    if config.initial == "uniform":
        return np.full(config.n_params, UNIFORM_SHARE)
    return np.array(config.sigma_max) / span


def make_strategy(config: ESConfig, seed: int = 0) -> Any:
    """pycma's CMAEvolutionStrategy in normalised coordinates, with the ES's start and initial steps.

    From a base start the base genes are injected: the first `ask()` returns them as its first solution.
    """
    import cma

    lower, upper = np.array(config.lower), np.array(config.upper)
    base = (np.array(config.base) - lower) / (upper - lower)
    start = np.full(config.n_params, 0.5) if config.initial == "uniform" else base
    shares = initial_shares(config)
    sigma0 = float(shares.max())
    options = {
        "bounds": [0.0, 1.0],
        "popsize": config.lam,
        "seed": seed + 1,
        "maxfevals": config.evaluations,
        "verbose": -9,
        "CMA_stds": (shares / sigma0).tolist(),
    }
    strategy = cma.CMAEvolutionStrategy(start.tolist(), sigma0, options)
    if config.initial == "base":
        strategy.inject([start.tolist()], force=True)
    return strategy


def run_cma(
    evaluate: Callable[[list[tuple[float, ...]]], Sequence[float]],
    config: ESConfig,
    budget: int | None = None,
    seed: int = 0,
) -> CMAResult:
    """CMA-ES with `budget` evaluations (default: the ES's, lambda x max generations); `evaluate` maps a batch."""
    lower, upper = np.array(config.lower), np.array(config.upper)
    span = upper - lower
    budget = budget or config.evaluations
    strategy = make_strategy(config, seed)
    best: tuple[tuple[float, ...], float] = ((), -math.inf)
    used = 0
    history: list[float] = []
    while used < budget:
        xs = strategy.ask(budget - used) if budget - used < config.lam else strategy.ask()
        genes = [to_genes(x, lower, span) for x in xs]
        if used == 0 and config.initial == "base":
            genes[0] = config.base  # the injected base, exactly (the normalisation's round trip may be an ulp off)
        values = [float(f) for f in evaluate(genes)]
        used += len(genes)
        for g, f in zip(genes, values):
            if math.isfinite(f) and f > best[1]:
                best = (g, f)
        if len(xs) == config.lam:
            strategy.tell(xs, [-f if math.isfinite(f) else FAILED for f in values])
        history.append(best[1])
    return CMAResult(best[0], best[1], used, history)


def to_genes(x: Sequence[float], lower: np.ndarray, span: np.ndarray) -> tuple[float, ...]:
    """Genes of a point in normalised coordinates (clipped to the bounds)."""
    return tuple(float(v) for v in lower + np.clip(np.asarray(x, dtype=float), 0.0, 1.0) * span)
