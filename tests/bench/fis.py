"""Fuzzy inference speed: evaluations per second of the shipped head-tracking FIS, ours against scikit-fuzzy.

    python tests/bench/fis.py [--quick]

Ours (player.planner.fis.FisEngine, MATLAB's 101 output samples): one row at a time (`single`, what
the planner does each camera frame) and many rows in one call (`vectorised`, what the station's
surface picture does). Baseline, measured in the same run: scikit-fuzzy's ControlSystemSimulation
with the same system (its consequent universes have the same 101 points, its antecedent universes
about 1000; no result cache, the inputs never repeat), one compute() per row. Random balls at 0.1..5 m
and -pi..pi rad. Figures are medians over repeats, per CPU second of this process (other load on
the shared machine does not change them; numpy's BLAS is held to one thread); the ratios are
ours / scikit-fuzzy's. Each rate is the median of the repeats, the smallest and largest beside it.
Goal: a single evaluation well inside a camera frame: at least 1,000 a second (1 ms of the 33 ms), per
CPU second; --quick judges it too (fewer rows, the same measurement).
Results: tests/bench/results/fis.json (name -> {value, unit}).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable

for _threads in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_threads, "1")  # one thread: CPU time is then the time of one core (read at numpy's import)

import numpy as np  # noqa: E402
from harness import Goal, finish, show, spread  # noqa: E402  first: puts the repository on sys.path

from player.planner.fis import FisEngine, load_fis  # noqa: E402
from player.planner.head_tracking import DEFAULT_FIS  # noqa: E402

GOAL_SINGLE = 1000.0  # evaluations/s
GOALS = [Goal("single", ">=", GOAL_SINGLE, "one row at a time, well inside a camera frame, per CPU second")]


def random_rows(count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0.1, 5.0, count), rng.uniform(-np.pi, np.pi, count)])


def rates(run: Callable[[int], None], count: int, repeats: int) -> list[float]:
    """Evaluations per CPU second of each of `repeats` runs of run(seed), each doing `count` evaluations."""
    out = []
    for r in range(repeats):
        start = time.process_time()
        run(r)
        out.append(count / (time.process_time() - start))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer evaluations and repeats (under a minute)")
    args = parser.parse_args(argv)
    from tests.skfuzzy_reference import SkSystem  # scikit-fuzzy, the test-only dependency

    repeats = 3 if args.quick else 5
    n_single, n_vector, n_sk = (300, 20_000, 4) if args.quick else (2000, 100_000, 20)  # skfuzzy: ~0.5 s each
    system = load_fis(DEFAULT_FIS)
    engine = FisEngine(system)
    engine.evaluate(random_rows(10, 99))  # first call: nothing to time

    def ours_single(seed: int) -> None:
        for row in random_rows(n_single, seed):
            engine.evaluate(row)

    def ours_vectorised(seed: int) -> None:
        engine.evaluate(random_rows(n_vector, seed))

    step = min(v.range[1] - v.range[0] for v in system.inputs) / 1000  # about 1000 points on each input
    sk = SkSystem(system, step=step, output_points=101, cache=False)

    def skfuzzy_single(seed: int) -> None:
        for row in random_rows(n_sk, 1000 + seed):
            sk.run(row)

    single = rates(ours_single, n_single, repeats)
    vectorised = rates(ours_vectorised, n_vector, repeats)
    baseline = rates(skfuzzy_single, n_sk, repeats)
    single_median, baseline_median = statistics.median(single), statistics.median(baseline)
    results: dict[str, dict[str, object]] = {
        "rules": {"value": float(len(system.rules)), "unit": "rules"},
        **spread("single", single, "evaluations/s"),
        **spread("vectorised", vectorised, "evaluations/s"),
        **spread("baseline_skfuzzy_single", baseline, "evaluations/s"),
        "ratio_single_vs_skfuzzy": {"value": single_median / baseline_median, "unit": "ratio"},
        "ratio_vectorised_vs_skfuzzy": {"value": statistics.median(vectorised) / baseline_median, "unit": "ratio"},
        "single_cpu_time": {"value": 1e6 / single_median, "unit": "us"},
    }
    title = f"fis: {DEFAULT_FIS.name}, {len(system.rules)} rules ({'quick, ' if args.quick else ''}{repeats} repeats)"
    show(title, results)
    return finish("fis", results, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
