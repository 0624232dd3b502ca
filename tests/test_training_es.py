"""The report's ES (station.training.es), its init file, the training loop's checkpoint and outputs.

Analytic fitness functions only (fast); the walk's own fitness is in test_training_walk.py.
"""

from __future__ import annotations

import json
import math
import threading
from pathlib import Path

import numpy as np
import pytest

from station.training.es import ESConfig, ESConfigError, EvolutionStrategy, recommended_taus
from station.training.init_file import InitFileError, format_init_file, load_init_file, parse_init_file
from station.training.output import OUTPUT_TXT
from station.training.trainer import CheckpointError, Trainer

WALK_INIT = Path(__file__).resolve().parent.parent / "station" / "training" / "walk_init.txt"


def sphere(x: object) -> float:
    return -float(np.sum(np.square(x)))


def rosenbrock(x: object) -> float:
    v = np.asarray(x)
    return -float(np.sum(100.0 * (v[1:] - v[:-1] ** 2) ** 2 + (1.0 - v[:-1]) ** 2))


def config(n: int = 3, gens: int = 60, **kw: object) -> ESConfig:
    tau_i, tau_o = recommended_taus(n)
    values: dict[str, object] = dict(
        n_params=n, mu=5, lam=35, rho=2, neighbourhood=2, tau_i=tau_i, tau_o=tau_o, n_best=3,
        max_generations=gens, base=(1.0,) * n, upper=(5.0,) * n, lower=(-5.0,) * n,
        sigma_min=(1e-9,) * n, sigma_max=(2.0,) * n,
    )
    values.update(kw)
    return ESConfig(**values)  # type: ignore[arg-type]


class AnalyticFitness:
    """A fitness source for the Trainer: an analytic function, counting calls; can stop the trainer after k."""

    name = "analytic"

    def __init__(self, fn=sphere, stop_after: int | None = None, trainer_box: list | None = None) -> None:
        self.fn, self.calls, self.stop_after, self.box = fn, 0, stop_after, trainer_box

    def evaluate(self, batch, stop: threading.Event):
        for i, ind in enumerate(batch):
            if stop.is_set():
                return
            self.calls += 1
            if self.calls == self.stop_after and self.box:
                self.box[0].stop()  # as a user's Stop during this trial: its result still counts
            yield i, self.fn(ind.genes), {"call": self.calls}


# --- the ES ------------------------------------------------------------------------------------


def test_sphere_converges_from_uniform_start() -> None:
    es = EvolutionStrategy(config(n=5, gens=80), seed=1)
    first = None
    best = es.run(sphere)
    first = es.history[0].best
    assert first < -1.0  # random points in [-5, 5]^5 are far from the optimum
    assert best.fitness > -1e-6
    assert np.allclose(best.genes, 0.0, atol=1e-3)
    assert es.evaluations == 80 * 35


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rosenbrock_walks_down_the_valley(seed: int) -> None:
    """From the classic start (-1.2, 1) the ES follows the curved valley towards (1, 1)."""
    c = config(n=2, gens=150, base=(-1.2, 1.0), upper=(2.0, 2.0), lower=(-2.0, -2.0), sigma_max=(0.5, 0.5),
               initial="base")
    es = EvolutionStrategy(c, seed)
    best = es.run(rosenbrock)
    assert rosenbrock((-1.2, 1.0)) < -24
    assert best.fitness > -0.1
    assert math.dist(best.genes, (1.0, 1.0)) < 0.6  # from 2.2 away, along the valley


def test_self_adaptation_shrinks_step_sizes_near_the_optimum_and_grows_them_on_a_slope() -> None:
    # Near the optimum of a sphere the selected step sizes fall by orders of magnitude.
    es = EvolutionStrategy(config(n=3, gens=60, sigma_max=(1.0,) * 3), seed=3)
    es.run(sphere)
    assert max(es.history[-1].mean_sigma) < 1e-3 * min(es.history[0].mean_sigma)
    # On a linear slope (no optimum in reach) they grow from a small start towards sigma_max.
    c = config(n=3, gens=40, upper=(1e6,) * 3, lower=(-1e6,) * 3, base=(0.0,) * 3, sigma_max=(100.0,) * 3,
               initial="base")
    es = EvolutionStrategy(c, seed=4)
    pop = es.ask()
    small = [ind.__class__(ind.genes, (0.01,) * 3, 0, ind.index) for ind in pop]
    es._population = small  # start every step size at 0.01
    es.run(lambda x: float(np.sum(x)))
    assert min(es.history[-1].mean_sigma) > 30 * 0.01


def test_bounds_of_genes_and_step_sizes_hold() -> None:
    c = config(n=4, gens=15, upper=(1.0, 2.0, 3.0, 4.0), lower=(0.0, -2.0, 2.5, 3.9), sigma_min=(0.05,) * 4,
               sigma_max=(0.3,) * 4, base=(0.5, 0.0, 2.7, 3.95))
    es = EvolutionStrategy(c, seed=5)
    while not es.done:
        pop = es.ask()
        for ind in pop:
            assert all(lo <= g <= hi for g, lo, hi in zip(ind.genes, c.lower, c.upper))
            assert all(0.05 <= s <= 0.3 for s in ind.sigmas)
        es.tell([float(np.sum(ind.genes)) * 100 for ind in pop])  # pushes against the upper bounds


def test_comma_selection_forgets_parents_plus_keeps_them() -> None:
    """With a fitness that is good only once, comma moves on; plus keeps the lucky parent."""
    for selection in ("comma", "plus"):
        es = EvolutionStrategy(config(n=2, gens=3, selection=selection), seed=6)
        lucky = None
        for g in range(3):
            pop = es.ask()
            fits = [1000.0 if g == 0 and i == 0 else -float(i) for i in range(len(pop))]
            es.tell(fits)
            if g == 0:
                lucky = pop[0].genes
        parents = [p.genes for p in es.parents]
        assert (lucky in parents) == (selection == "plus")
        assert es.best[0].genes == lucky  # the N best overall keep it either way


def test_discrete_crossover_takes_each_gene_and_its_step_size_from_one_parent() -> None:
    c = config(n=6, gens=2, tau_i=0.0, tau_o=0.0, sigma_min=(1e-12,) * 6, sigma_max=(1e-12,) * 6, mu=2, lam=8,
               rho=2, neighbourhood=1)
    es = EvolutionStrategy(c, seed=7)
    es.tell([sphere(i.genes) for i in es.ask()])
    parents = [p.genes for p in es.parents]
    mixed = 0
    for child in es.ask():
        sources = []
        for i, g in enumerate(child.genes):
            match = [k for k, p in enumerate(parents) if abs(p[i] - g) < 1e-9]
            assert match, "each gene comes from one of the parents (mutation is ~0 here)"
            sources.append(match[0])
        mixed += len(set(sources)) > 1
    assert mixed >= 4  # most children mix both parents


def test_neighbourhood_limits_mates_to_nearby_ranks() -> None:
    es = EvolutionStrategy(config(n=2, mu=9, lam=9, rho=3, neighbourhood=1), seed=8)
    for focal in range(9):
        for _ in range(20):
            mates = es._mates(focal)
            assert mates[0] == focal and len(set(mates)) == 3
            assert max(mates) - min(mates) <= 2  # three adjacent ranks (window slides at the ends)


def test_same_seed_same_run_and_other_seed_other_run() -> None:
    runs = [EvolutionStrategy(config(n=3, gens=5), seed=s) for s in (11, 11, 12)]
    for es in runs:
        es.run(sphere)
    assert runs[0].history == runs[1].history
    assert runs[0].history != runs[2].history


def test_state_round_trips_through_json_and_continues_identically() -> None:
    straight = EvolutionStrategy(config(n=3, gens=8), seed=13)
    straight.run(sphere)
    es = EvolutionStrategy(config(n=3, gens=8), seed=13)
    for _ in range(3):
        es.tell([sphere(i.genes) for i in es.ask()])
    es.ask()  # the population of generation 3 is drawn: it must come back as it was
    resumed = EvolutionStrategy.from_state(json.loads(json.dumps(es.state())))
    resumed.run(sphere)
    assert resumed.history == straight.history
    assert [b.genes for b in resumed.best] == [b.genes for b in straight.best]


def test_failed_trials_rank_last() -> None:
    es = EvolutionStrategy(config(n=2, gens=1, mu=2, lam=4), seed=14)
    pop = es.ask()
    es.tell([math.nan, 1.0, -math.inf, 0.5])
    assert [p.genes for p in es.parents] == [pop[1].genes, pop[3].genes]
    assert es.history[0].best == 1.0 and es.history[0].worst == 0.5


@pytest.mark.parametrize(
    "changes, key",
    [({"rho": 6}, "rho"), ({"lam": 3}, "lam"), ({"neighbourhood": 0}, "neighbourhood"), ({"base": (9.0,) * 3}, "base"),
     ({"sigma_min": (3.0,) * 3}, "sigma_min"), ({"upper": (1.0,) * 2}, "upper"), ({"selection": "best"}, "selection")],
)
def test_bad_settings_name_the_setting(changes: dict, key: str) -> None:
    with pytest.raises(ESConfigError) as err:
        config(**changes)
    assert err.value.key == key


# --- the init file ------------------------------------------------------------------------------

GOOD = """\
# a comment
parameters: 2
mu: 3
lambda: 12
rho: 2
neighbourhood: 1
tau_i: 0.6
tau_o: 0.5
best: 2
generations: 10
base: 0.5 0.5
max: 1 1
min: 0 0     # trailing comment
sigma_min: 0.001
sigma_max: 0.2 0.3
"""


def test_init_file_fields_in_the_reports_order_plus_lambda() -> None:
    c = parse_init_file(GOOD)
    assert (c.n_params, c.mu, c.lam, c.rho, c.neighbourhood, c.n_best, c.max_generations) == (2, 3, 12, 2, 1, 2, 10)
    assert (c.tau_i, c.tau_o) == (0.6, 0.5)
    assert c.sigma_min == (0.001, 0.001) and c.sigma_max == (0.2, 0.3)
    assert c.selection == "comma" and c.initial == "uniform"
    # Names are optional: the same values by position only.
    bare = "\n".join(line.split(":", 1)[1] if ":" in line else line for line in GOOD.splitlines())
    assert parse_init_file(bare) == c
    # format_init_file writes what parse_init_file reads.
    assert parse_init_file(format_init_file(c, "round trip")) == c


def test_shipped_walk_init_file_loads() -> None:
    c = load_init_file(WALK_INIT)
    assert c.n_params == 11 and c.names[0] == "pStep" and c.names[-1] == "bf0"


def _bad(text: str, tmp_path: Path) -> InitFileError:
    path = tmp_path / "bad.init"
    path.write_text(text)
    with pytest.raises(InitFileError) as err:
        load_init_file(path)
    assert str(path) in str(err.value)
    return err.value


def _replace_line(key: str, new: str) -> str:
    return "\n".join(new if line.startswith(key + ":") else line for line in GOOD.splitlines()) + "\n"


@pytest.mark.parametrize(
    "text, line, key, words",
    [
        (_replace_line("mu", "mu: three"), 3, "mu", "not a number"),
        (_replace_line("mu", "mu: 2.5"), 3, "mu", "whole number"),
        (_replace_line("lambda", "rho: 2"), 4, "rho", "expected field 'lambda'"),
        (_replace_line("base", "base: 0.5"), 11, "base", "expected 2 numbers"),
        (_replace_line("base", "base: 0.5 7"), 11, "base", "outside"),
        (_replace_line("rho", "rho: 5"), 5, "rho", "cannot exceed mu"),
        (_replace_line("lambda", "lambda: 2"), 4, "lambda", "at least mu"),
        (_replace_line("sigma_min", "sigma_min: 0.5"), 14, "sigma_min", "sigma_min <= sigma_max"),
        (_replace_line("min", "min: 0 nan"), 13, "min", "finite"),
        (GOOD.replace("sigma_max: 0.2 0.3\n", ""), 14, "sigma_max", "missing"),
        (GOOD + "selection: best\n", 16, "selection", "comma, plus"),
        (GOOD + "colour: red\n", 16, "colour", "unknown field"),
        (GOOD + "names: a\n", 16, "names", "expected 2 names"),
        (GOOD + "42\n", 16, "(extra)", "unexpected line"),
        (GOOD + "initial: base\ninitial: uniform\n", 17, "initial", "given twice"),
    ],
)
def test_bad_init_file_error_names_the_line(text: str, line: int, key: str, words: str, tmp_path: Path) -> None:
    err = _bad(text, tmp_path)
    assert (err.line, err.key) == (line, key), str(err)
    assert f":{line}: {key}: " in str(err) and words in str(err)


def test_unreadable_init_file(tmp_path: Path) -> None:
    err = _bad("", tmp_path)  # empty: the first field is missing
    assert err.key == "parameters"
    with pytest.raises(InitFileError, match="cannot be read"):
        load_init_file(tmp_path / "nowhere.init")


# --- the training loop: checkpoint, resume, outputs -------------------------------------------------


def test_trainer_writes_outputs_and_resume_continues_exactly(tmp_path: Path) -> None:
    c = config(n=3, gens=6, lam=10, mu=3)
    straight = Trainer(c, AnalyticFitness(), tmp_path / "straight", seed=21)
    assert straight.run().state == "done"

    box: list = []
    fitness = AnalyticFitness(stop_after=25, trainer_box=box)  # stops mid-generation 2
    first = Trainer(c, fitness, tmp_path / "resumed", seed=21)
    box.append(first)
    status = first.run()
    assert status.state == "stopped" and status.generation == 2 and status.evaluated == 5
    checkpoint = json.loads((tmp_path / "resumed" / "checkpoint.json").read_text())
    assert len(checkpoint["partial"]) == 5

    again = AnalyticFitness()
    second = Trainer(c, again, tmp_path / "resumed", seed=21)  # a new process would do the same
    assert second.status.generation == 2 and second.status.evaluated == 5
    assert second.run().state == "done"
    assert again.calls == 6 * 10 - 25  # nothing evaluated twice
    assert second.es.history == straight.es.history
    for name in ("output.txt", "history.csv", "history.json", "best.json"):
        assert (tmp_path / "resumed" / name).read_text() == (tmp_path / "straight" / name).read_text(), name

    lines = [ln for ln in (tmp_path / "straight" / OUTPUT_TXT).read_text().splitlines() if not ln.startswith("#")]
    assert len(lines) == 6
    gen, evals, best, overall, *genes = lines[-1].split()
    assert (int(gen), int(evals), len(genes)) == (5, 60, 3)
    assert float(overall) == pytest.approx(straight.es.best[0].fitness, rel=1e-5)


def test_checkpoint_of_another_init_file_is_refused(tmp_path: Path) -> None:
    Trainer(config(n=3, gens=1, lam=10, mu=3), AnalyticFitness(), tmp_path, seed=1).run()
    with pytest.raises(CheckpointError, match="lam differ"):
        Trainer(config(n=3, gens=1, lam=12, mu=3), AnalyticFitness(), tmp_path, seed=1)
    with pytest.raises(CheckpointError, match="seed 1"):
        Trainer(config(n=3, gens=1, lam=10, mu=3), AnalyticFitness(), tmp_path, seed=2)
    (tmp_path / "checkpoint.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="cannot resume"):
        Trainer(config(n=3, gens=1, lam=10, mu=3), AnalyticFitness(), tmp_path, seed=1)
