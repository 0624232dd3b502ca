"""Walk-training benchmark (report Sec. 6.5): the ES against CMA-ES from the same base walk, speed, throughput.

    python tests/bench/training.py [--quick] [--workers 2] [--seed 0]

With a fixed budget (lambda x generations evaluations of the simulator fitness, MOTIONTIME s x
NUMOFTRY tries each, walk request 0.5 m/s) it runs, on the same process pool:

1. the report's ES (the shipped walk_init.txt's bounds, step sizes and learning rates, with the
   budget's mu, lambda and generations) from the base walk, the player's walk.toml: its generation 0
   is the base walk (individual 0) and lambda - 1 variations of it drawn with sigma_max;
2. the baseline, CMA-ES (pycma, station.training.cma_baseline), on the same terms: the same fitness,
   bounds and budget, its distribution centred on the base walk with the same initial step as a share
   of each gene's range (sigma_max / (max - min)), and the base walk as its first evaluation.
   Both report the best fitness they ever evaluated, so both know the base walk's: the ratio
   ES / CMA-ES compares what each found beyond it with the same means;
3. the steady walking speed (m/s, from 2 s to the end of an 8 s walk, median of 3 jittered starts)
   of the base walk and of the ES's best, with their falls;
4. evaluations per minute on one batch (the ES's generation 0), the process pool (--workers) against
   serial, back to back, repeated (medians of the repeats, min and max beside); the wall time of one
   generation of each strategy (median over the generations).

Goals (full run): the trained trot walks >= 0.30 m/s, without falls; the ES's best fitness within 10%
of CMA-ES's. Every run also judges the fairness of the comparison: both runs evaluated the same base
walk first, with the same fitness, and both made as many evaluations (the same budget). These are
guards against regressions of the set-up, not findings: as set up they hold by construction (the
Trainer's generation 0 starts with the base walk, station.training.cma_baseline injects it as
CMA-ES's first solution, and both are given config.evaluations), so they fail only if a change breaks
the set-up. --quick: a tiny budget (8 evaluations of 1 s trials, a 3 s walk), which cannot tell a
trained walk nor one strategy from the other: it judges only the fairness checks and skips the other
goals (about half a minute; the full run, 48 evaluations of 3 x 3 s trials for each strategy, about 5
minutes on two idle cores). Prints a table; results:
tests/bench/results/training.json; exit 1 if a judged goal is NOT met.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from typing import Any

from harness import Goal, finish, spread  # before anything of ours: puts the repository on sys.path

from sim.training_supervisor import TrialSettings
from station.training.cma_baseline import initial_shares, run_cma
from station.training.es import EvolutionStrategy, Individual
from station.training.evaluators import Evaluator, PoolEvaluator, SerialEvaluator, TrialFunction
from station.training.init_file import load_init_file
from station.training.session import DEFAULT_INIT
from station.training.sim_fitness import SimWalkFitness
from station.training.trainer import Trainer
from station.training.walk_genes import base_params, gene_names

FORWARD = 0.5  # m/s, the trials' walk request (the walk engine's largest)
SETTLED = 2.0  # s: the steady speed is measured after this
GOAL_SPEED = 0.30  # m/s, the trained walk's steady speed
GOAL_ES_OVER_CMA = 0.9  # the ES's best fitness / CMA-ES's, at least
SAME_BASE = 1e-9  # m: the two runs' fitness of the base walk may differ by this (the fitness is deterministic)
TINY = "the quick budget (8 evaluations of 1 s trials) trains nothing: its best is the base walk or luck"
BUDGETS = {
    "full": {"mu": 2, "lam": 8, "generations": 6, "motion_time": 3.0, "tries": 3, "speed_time": 8.0, "walks": 3,
             "repeats": 3},
    "quick": {"mu": 2, "lam": 4, "generations": 2, "motion_time": 1.0, "tries": 1, "speed_time": 3.0, "walks": 1,
              "repeats": 2},
}
GOALS = (
    Goal("base_fitness_difference", "<=", SAME_BASE,
         "fair baseline (a guard of the set-up): the ES and CMA-ES both evaluated the base walk first, with the "
         "same fitness"),
    Goal("evaluations_difference", "==", 0,
         "fair baseline (a guard of the set-up): the same budget, as many evaluations for the ES as for CMA-ES"),
    Goal("speed_trained", ">=", GOAL_SPEED, "the trained trot's steady speed", quick=False, why_not_quick=TINY),
    Goal("falls_trained", "<=", 0, "the trained trot does not fall", quick=False, why_not_quick=TINY),
    Goal("es_over_cma_es", ">=", GOAL_ES_OVER_CMA, "the ES's best fitness within 10% of CMA-ES's, same budget",
         quick=False, why_not_quick=TINY),
)


@dataclasses.dataclass
class Ledger:
    """One strategy's batches in the order they were evaluated: genes, fitnesses (batch order), wall seconds."""

    evaluator: Evaluator
    trial: TrialFunction
    batches: list[tuple[list[tuple[float, ...]], list[float], float]] = dataclasses.field(default_factory=list)

    def __call__(self, genes: Sequence[Sequence[float]]) -> list[float]:
        """The fitness of each genes (m), evaluated as one batch, recorded."""
        started = time.perf_counter()
        results = sorted(self.evaluator.map(self.trial, genes), key=lambda pair: pair[0])
        values = [float(r.fitness) for _, r in results]
        self.batches.append(([tuple(g) for g in genes], values, time.perf_counter() - started))
        return values

    @property
    def first(self) -> tuple[tuple[float, ...], float]:
        """The first individual evaluated and its fitness."""
        genes, values, _ = self.batches[0]
        return genes[0], values[0]

    @property
    def evaluations(self) -> int:
        """How many individuals were evaluated, over every batch."""
        return sum(len(genes) for genes, _, _ in self.batches)


class LedgerFitness:
    """The Trainer's fitness source on a Ledger (the same pool and trial function as CMA-ES's)."""

    def __init__(self, ledger: Ledger) -> None:
        self.ledger = ledger
        self.name = "simulator (recorded)"

    def evaluate(self, batch: Sequence[Individual], stop: threading.Event) -> Iterator[tuple[int, float, Any]]:
        for index, value in enumerate(self.ledger([ind.genes for ind in batch])):
            yield index, value, None


def steady_speed(genes: Sequence[float], names: tuple[str, ...], walk_time: float, walks: int) -> tuple[float, int]:
    """Median steady speed (m/s) over `walks` jittered starts, and the falls among them."""
    base = base_params()
    speeds, falls = [], 0
    for seed in range(walks):
        long = SimWalkFitness.create(names, base, TrialSettings(motion_time=walk_time, tries=1, seed=seed), FORWARD)
        short = SimWalkFitness.create(names, base, TrialSettings(motion_time=SETTLED, tries=1, seed=seed), FORWARD)
        a, b = long(genes).tries[0], short(genes).tries[0]
        falls += a.fell
        speeds.append((a.distance - b.distance) / (a.duration - b.duration) if not a.fell else 0.0)
    return statistics.median(speeds), falls


def rates(evaluator: Evaluator, trial: TrialFunction, batch: list[list[float]]) -> float:
    """Evaluations per minute of `batch` on `evaluator`."""
    started = time.perf_counter()
    list(evaluator.map(trial, batch))
    return len(batch) / (time.perf_counter() - started) * 60


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a tiny budget (about a minute)")
    p.add_argument("--workers", type=int, default=2, help="pool processes (default 2 cores)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    budget = BUDGETS["quick" if args.quick else "full"]
    base = base_params()
    config = load_init_file(DEFAULT_INIT)
    names = gene_names(config)
    # From the base walk, the player's walk.toml (the report's robot experiment): a small budget fine-tunes it.
    walk = tuple(float(base.values()[n]) for n in names)
    config = dataclasses.replace(config, mu=budget["mu"], lam=budget["lam"], max_generations=budget["generations"],
                                 n_best=3, initial="base", base=walk)
    settings = TrialSettings(motion_time=budget["motion_time"], tries=budget["tries"], seed=args.seed)
    fitness = SimWalkFitness.create(names, base, settings, FORWARD)
    repeats = budget["repeats"]

    pool = PoolEvaluator(args.workers)
    serial = SerialEvaluator()
    try:
        list(pool.map(fitness, [list(config.base)] * args.workers))  # start the workers
        es_ledger, cma_ledger = Ledger(pool, fitness), Ledger(pool, fitness)
        with tempfile.TemporaryDirectory() as folder:
            trainer = Trainer(config, LedgerFitness(es_ledger), folder, seed=args.seed)
            trainer.run()
        es_best = trainer.es.best[0]
        cma = run_cma(cma_ledger, config, config.evaluations, seed=args.seed)

        # Throughput on one batch (generation 0 of the ES: the base walk and variations of it), pool and serial.
        sample = [list(ind.genes) for ind in EvolutionStrategy(config, args.seed).ask()]
        pool_rates, serial_rates = [], []
        for _ in range(repeats):
            pool_rates.append(rates(pool, fitness, sample))
            serial_rates.append(rates(serial, fitness, sample))
    finally:
        pool.close()

    (es_first, es_base_fitness), (cma_first, cma_base_fitness) = es_ledger.first, cma_ledger.first
    before, before_falls = steady_speed(config.base, names, budget["speed_time"], budget["walks"])
    after, after_falls = steady_speed(es_best.genes, names, budget["speed_time"], budget["walks"])
    ratio = es_best.fitness / cma.fitness if cma.fitness > 0 else None
    walks = f"of {budget['walks']} walks"
    shares = initial_shares(config)
    figures: dict[str, dict[str, object]] = {
        "budget_evaluations": {"value": config.evaluations, "unit": "evaluations (each strategy)"},
        "evaluations_es": {"value": es_ledger.evaluations, "unit": "evaluations"},
        "evaluations_cma_es": {"value": cma_ledger.evaluations, "unit": "evaluations"},
        "evaluations_difference": {"value": abs(es_ledger.evaluations - cma_ledger.evaluations),
                                   "unit": "evaluations (ES's - CMA-ES's)"},
        "motion_time": {"value": budget["motion_time"], "unit": "s"},
        "tries": {"value": budget["tries"], "unit": "tries"},
        "walk_request": {"value": FORWARD, "unit": "m/s"},
        "initial_step_share_min": {"value": float(shares.min()), "unit": "of each gene's range (both strategies)"},
        "initial_step_share_max": {"value": float(shares.max()), "unit": "of each gene's range (both strategies)"},
        "first_evaluated_is_base_es": {"value": es_first == config.base, "unit": ""},
        "first_evaluated_is_base_cma_es": {"value": cma_first == config.base, "unit": ""},
        "fitness_base_walk": {"value": es_base_fitness, "unit": "m (the ES's individual 0)"},
        "base_fitness_difference": {"value": abs(es_base_fitness - cma_base_fitness)
                                    if es_first == cma_first == config.base else None,
                                    "unit": "m (ES's - CMA-ES's first evaluation; null: not both the base)"},
        "fitness_es": {"value": es_best.fitness, "unit": "m (best ever)"},
        "fitness_cma_es": {"value": cma.fitness, "unit": "m (best ever)"},
        "es_over_cma_es": {"value": ratio, "unit": "ratio"},
        "es_over_base_walk": {"value": es_best.fitness / es_base_fitness if es_base_fitness > 0 else None,
                              "unit": "ratio"},
        "cma_es_over_base_walk": {"value": cma.fitness / es_base_fitness if es_base_fitness > 0 else None,
                                  "unit": "ratio"},
        "speed_untrained": {"value": before, "unit": "m/s (the base walk)"},
        "speed_trained": {"value": after, "unit": "m/s (the ES's best)"},
        "speed_trained_over_untrained": {"value": after / before if before > 0 else None, "unit": "ratio"},
        "falls_untrained": {"value": before_falls, "unit": walks},
        "falls_trained": {"value": after_falls, "unit": walks},
        **spread("evaluations_per_minute_pool", pool_rates, f"evaluations/min ({args.workers} workers)"),
        **spread("evaluations_per_minute_serial", serial_rates, "evaluations/min"),
        "pool_over_serial": {"value": statistics.median(pool_rates) / statistics.median(serial_rates),
                             "unit": "ratio of the medians"},
        **spread("generation_wall_time_es", [s for _, _, s in es_ledger.batches], f"s ({config.lam} evaluations)"),
        **spread("generation_wall_time_cma_es", [s for _, _, s in cma_ledger.batches], f"s ({config.lam} evaluations)"),
    }
    width = max(map(len, figures))
    print(f"walk training benchmark ({'quick' if args.quick else 'full'} budget: {config.evaluations} evaluations "
          f"each, from the base walk)")
    for name, item in figures.items():
        value = item["value"]
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        print(f"  {name:<{width}}  {text:>10}  {item['unit']}")
    print("  ES best genes:", " ".join(f"{n}={g:.4g}" for n, g in zip(names, es_best.genes)))
    print("  CMA-ES best genes:", " ".join(f"{n}={g:.4g}" for n, g in zip(names, cma.genes)))
    return finish("training", figures, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
