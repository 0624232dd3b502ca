"""The report's evolution strategy (Sec. 6.5): a (mu/rho, lambda)-ES, maximising a fitness.

Genes are real numbers; every gene carries its own step size sigma_i, and both are inherited,
recombined and mutated (Schwefel's self-adaptation, Beyer [32]). One generation:

1. Recombination (discrete, as the report chose): offspring k takes its "focal" parent, the parent
   of rank k mod mu, and rho - 1 mates drawn without replacement from the focal parent's
   *neighbourhood*. The report lists "the neighbourhood which is used to find parents for cross
   over" without defining it; we read it as a window over the fitness ranking: the parents whose
   rank differs from the focal parent's by at most `neighbourhood` (the window slides inwards at
   the ends, so it always holds min(mu, 2 * neighbourhood + 1) parents). neighbourhood >= mu - 1
   is panmictic recombination; a small one mates parents of similar fitness and keeps diversity.
   For each gene i one of the rho parents is chosen at random, and the offspring takes that
   parent's gene x_i *and* its step size sigma_i (the report: recombination applies to both).
2. Mutation, log-normal self-adaptation: with one draw N(0, 1) per offspring and one N_i(0, 1)
   per gene,
       sigma_i' = clip(sigma_i * exp(tau_o * N(0, 1) + tau_i * N_i(0, 1)), sigma_min_i, sigma_max_i)
       x_i'     = reflect(x_i + sigma_i' * N_i'(0, 1), min_i, max_i)
   tau_o is the overall (global) learning rate, tau_i the individual (per-gene) one; Beyer's
   recommendations are tau_o = 1 / sqrt(2 n) and tau_i = 1 / sqrt(2 sqrt(n)). A gene that leaves
   its bounds is mirrored back in (clipping would pile offspring up on the bounds).
3. Selection: comma (the report's choice): the mu best of the lambda offspring; plus (an option):
   the mu best of parents and offspring together. Non-finite fitness (a failed trial) ranks last.

Generation 0 is an initial population of lambda individuals, either spread uniformly over the
gene bounds (the report's simulator experiment) or drawn around the base genes with sigma_max
(its robot experiment; the base individual itself is the first one). Every generation therefore
costs lambda evaluations, and the run stops after `max_generations` generations. The `n_best`
best individuals ever evaluated are kept.

The interface is ask/tell, so that a fitness may be computed anywhere (a process pool, a cluster,
a robot over the network): `ask()` gives the generation's individuals, `tell(fitnesses)` selects.
The whole state (including the random generator's) is a JSON-able map: `state()` / `from_state()`
resume a run exactly, and the same seed gives the same run.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

SELECTIONS = ("comma", "plus")
INITIALS = ("uniform", "base")
STATE_VERSION = 1


class ESConfigError(ValueError):
    """An ES setting is invalid; `key` names it."""

    def __init__(self, key: str, text: str) -> None:
        super().__init__(f"{key}: {text}")
        self.key = key


@dataclass(frozen=True)
class ESConfig:
    """The engine's settings: the init file's fields (station.training.init_file) and two options."""

    n_params: int
    mu: int  # parents in one population
    lam: int  # offspring per generation (lambda; not in the printed init file: erratum 11)
    rho: int  # parents used for one offspring's cross-over
    neighbourhood: int  # ranks either side of the focal parent where its mates are drawn
    tau_i: float  # individual (per-gene) learning rate of the step sizes
    tau_o: float  # overall (global) learning rate of the step sizes
    n_best: int  # best individuals ever evaluated that are kept
    max_generations: int
    base: tuple[float, ...]  # base genes
    upper: tuple[float, ...]  # maximum value of each gene
    lower: tuple[float, ...]  # minimum value of each gene
    sigma_min: tuple[float, ...]  # minimum step size of each gene
    sigma_max: tuple[float, ...]  # maximum step size of each gene
    names: tuple[str, ...] = ()  # gene names (empty: x0, x1, ...)
    selection: str = "comma"
    initial: str = "uniform"

    def __post_init__(self) -> None:
        for key in ("n_params", "mu", "lam", "rho", "neighbourhood", "n_best", "max_generations"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ESConfigError(key, f"must be a whole number >= 1, got {value!r}")
        n = self.n_params
        for key in ("base", "upper", "lower", "sigma_min", "sigma_max"):
            values = getattr(self, key)
            if len(values) != n:
                raise ESConfigError(key, f"must have {n} values (one per parameter), got {len(values)}")
            if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
                raise ESConfigError(key, "every value must be a finite number")
            object.__setattr__(self, key, tuple(float(v) for v in values))
        for key in ("tau_i", "tau_o"):
            value = getattr(self, key)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ESConfigError(key, f"must be a number >= 0, got {value!r}")
        if self.names and len(self.names) != n:
            raise ESConfigError("names", f"must have {n} names, got {len(self.names)}")
        if len(set(self.names)) != len(self.names):
            raise ESConfigError("names", "names must be different")
        for i, (lo, hi, b) in enumerate(zip(self.lower, self.upper, self.base)):
            if not lo < hi:
                raise ESConfigError("lower", f"{self.gene_name(i)}: minimum {lo:g} must be below maximum {hi:g}")
            if not lo <= b <= hi:
                raise ESConfigError("base", f"{self.gene_name(i)}: {b:g} is outside {lo:g}..{hi:g}")
        for i, (smin, smax) in enumerate(zip(self.sigma_min, self.sigma_max)):
            if not 0 < smin <= smax:
                raise ESConfigError(
                    "sigma_min", f"{self.gene_name(i)}: need 0 < sigma_min <= sigma_max, got {smin:g}, {smax:g}"
                )
        if self.rho > self.mu:
            raise ESConfigError("rho", f"cannot exceed mu ({self.mu}), got {self.rho}")
        window = min(self.mu, 2 * self.neighbourhood + 1)
        if self.rho > window:
            raise ESConfigError("neighbourhood", f"{self.neighbourhood} gives {window} parents, rho is {self.rho}")
        if self.selection not in SELECTIONS:
            raise ESConfigError("selection", f"must be one of {', '.join(SELECTIONS)}, got {self.selection!r}")
        if self.lam < self.mu:
            raise ESConfigError("lam", f"must be at least mu ({self.mu}: each generation selects mu), got {self.lam}")
        if self.initial not in INITIALS:
            raise ESConfigError("initial", f"must be one of {', '.join(INITIALS)}, got {self.initial!r}")

    def gene_name(self, i: int) -> str:
        """The name of gene `i` (x<i> without names)."""
        return self.names[i] if self.names else f"x{i}"

    @property
    def gene_names(self) -> tuple[str, ...]:
        return tuple(self.gene_name(i) for i in range(self.n_params))

    @property
    def evaluations(self) -> int:
        """Fitness evaluations of a whole run."""
        return self.lam * self.max_generations

    def to_plain(self) -> dict[str, Any]:
        """The settings as a JSON-able map."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_plain(cls, data: dict[str, Any]) -> ESConfig:
        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        return cls(**fields)


@dataclass(frozen=True)
class Individual:
    """Genes, their step sizes, and (once evaluated) the fitness; where it was born."""

    genes: tuple[float, ...]
    sigmas: tuple[float, ...]
    generation: int
    index: int  # place in its generation
    fitness: float | None = None

    def with_fitness(self, fitness: float) -> Individual:
        return Individual(self.genes, self.sigmas, self.generation, self.index, fitness)

    def to_plain(self) -> dict[str, Any]:
        f = self.fitness
        return {
            "genes": list(self.genes),
            "sigmas": list(self.sigmas),
            "generation": self.generation,
            "index": self.index,
            "fitness": None if f is None else (f if math.isfinite(f) else str(f)),  # JSON has no inf/nan
        }

    @classmethod
    def from_plain(cls, data: dict[str, Any]) -> Individual:
        f = data["fitness"]
        return cls(
            tuple(data["genes"]),
            tuple(data["sigmas"]),
            data["generation"],
            data["index"],
            None if f is None else float(f),
        )


@dataclass(frozen=True)
class GenerationRecord:
    """What one generation gave: its fitness statistics, its best, the best so far, the mean step size."""

    generation: int
    evaluations: int  # evaluations so far, this generation included
    best: float
    mean: float
    median: float
    worst: float
    best_genes: tuple[float, ...]
    overall_best: float
    overall_genes: tuple[float, ...]
    mean_sigma: tuple[float, ...] = field(default=())  # per gene, over the selected parents

    def to_plain(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else _json_float(v)) for k, v in asdict(self).items()}

    @classmethod
    def from_plain(cls, data: dict[str, Any]) -> GenerationRecord:
        return cls(
            **{k: tuple(v) if isinstance(v, list) else (float(v) if isinstance(v, str) else v) for k, v in data.items()}
        )


def _json_float(v: Any) -> Any:
    return str(v) if isinstance(v, float) and not math.isfinite(v) else v


def _rank_key(ind: Individual) -> tuple[float, int, int]:
    """Best first; a missing or non-finite fitness last; ties by birth (stable, deterministic)."""
    f = ind.fitness
    return (-(f if f is not None and math.isfinite(f) else -math.inf), ind.generation, ind.index)


class EvolutionStrategy:
    """A (mu/rho, lambda)- or (mu/rho + lambda)-ES with ask/tell, maximising."""

    def __init__(self, config: ESConfig, seed: int = 0) -> None:
        self.config = config
        self.seed = seed
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self.generation = 0
        self.evaluations = 0
        self.parents: list[Individual] = []
        self.best: list[Individual] = []  # the n_best best ever, best first
        self.history: list[GenerationRecord] = []
        self._population: list[Individual] | None = None  # the generation asked for, not yet told
        c = config
        self._lower = np.array(c.lower)
        self._upper = np.array(c.upper)
        self._smin = np.array(c.sigma_min)
        self._smax = np.array(c.sigma_max)

    # --- ask / tell -------------------------------------------------------------------

    @property
    def done(self) -> bool:
        """True once `max_generations` generations have been told."""
        return self.generation >= self.config.max_generations

    def ask(self) -> list[Individual]:
        """The individuals of the current generation to evaluate (the same ones until `tell`)."""
        if self.done:
            raise RuntimeError(f"the run is over: {self.config.max_generations} generations done")
        if self._population is None:
            self._population = self._initial() if self.generation == 0 else self._offspring()
        return list(self._population)

    def tell(self, fitnesses: Sequence[float]) -> GenerationRecord:
        """Give the fitness of each individual `ask()` returned, in the same order; select the parents."""
        population = self.ask()
        if len(fitnesses) != len(population):
            raise ValueError(f"tell: expected {len(population)} fitness values, got {len(fitnesses)}")
        evaluated = [ind.with_fitness(float(f)) for ind, f in zip(population, fitnesses)]
        pool = evaluated + (self.parents if self.config.selection == "plus" else [])
        self.parents = sorted(pool, key=_rank_key)[: self.config.mu]
        self._keep_best(evaluated)
        self.evaluations += len(evaluated)
        record = self._record(evaluated)
        self.history.append(record)
        self.generation += 1
        self._population = None
        return record

    def run(self, fitness: Callable[[Sequence[float]], float]) -> Individual:
        """Evaluate serially until done; the best individual ever (for analytic functions and tests)."""
        while not self.done:
            self.tell([fitness(ind.genes) for ind in self.ask()])
        return self.best[0]

    # --- generation of new individuals ------------------------------------------------

    def _initial(self) -> list[Individual]:
        c, rng = self.config, self.rng
        sigmas = tuple(c.sigma_max)
        out = []
        for k in range(c.lam):
            if c.initial == "uniform":
                genes = rng.uniform(self._lower, self._upper)
            elif k == 0:
                genes = np.array(c.base)
            else:
                genes = self._reflect(np.array(c.base) + self._smax * rng.standard_normal(c.n_params))
            out.append(Individual(tuple(float(g) for g in genes), sigmas, 0, k))
        return out

    def _mates(self, focal: int) -> list[int]:
        """The focal parent and rho - 1 mates from its neighbourhood (ranks within `neighbourhood`)."""
        c = self.config
        size = min(c.mu, 2 * c.neighbourhood + 1)
        lo = min(max(0, focal - c.neighbourhood), c.mu - size)  # slide the window inwards at the ends
        others = [r for r in range(lo, lo + size) if r != focal]
        chosen = self.rng.choice(len(others), size=c.rho - 1, replace=False) if c.rho > 1 else []
        return [focal, *(others[int(i)] for i in chosen)]

    def _offspring(self) -> list[Individual]:
        c, rng = self.config, self.rng
        n = c.n_params
        genes = np.array([p.genes for p in self.parents])
        sigmas = np.array([p.sigmas for p in self.parents])
        out = []
        for k in range(c.lam):
            mates = self._mates(k % len(self.parents))
            pick = np.array(mates)[rng.integers(0, len(mates), n)]  # discrete cross-over, gene by gene
            x = genes[pick, np.arange(n)]
            s = sigmas[pick, np.arange(n)]  # the step size travels with its gene
            s = np.clip(
                s * np.exp(c.tau_o * rng.standard_normal() + c.tau_i * rng.standard_normal(n)), self._smin, self._smax
            )
            x = self._reflect(x + s * rng.standard_normal(n))
            out.append(Individual(tuple(float(v) for v in x), tuple(float(v) for v in s), self.generation, k))
        return out

    def _reflect(self, x: np.ndarray) -> np.ndarray:
        """Mirror genes that left [lower, upper] back inside (repeatedly, for far excursions)."""
        lo, hi = self._lower, self._upper
        span = hi - lo
        y = np.mod(x - lo, 2 * span)
        y = np.where(y > span, 2 * span - y, y)
        return np.clip(lo + y, lo, hi)

    # --- bookkeeping ------------------------------------------------------------------

    def _keep_best(self, evaluated: list[Individual]) -> None:
        known = {ind.genes for ind in self.best}
        fresh = [ind for ind in evaluated if ind.genes not in known]
        self.best = sorted(self.best + fresh, key=_rank_key)[: self.config.n_best]

    def _record(self, evaluated: list[Individual]) -> GenerationRecord:
        values = np.array([ind.fitness for ind in evaluated], dtype=float)
        finite = values[np.isfinite(values)]
        stats = finite if finite.size else np.array([-math.inf])
        top = sorted(evaluated, key=_rank_key)[0]
        overall = self.best[0]
        return GenerationRecord(
            generation=self.generation,
            evaluations=self.evaluations,
            best=float(stats.max()),
            mean=float(stats.mean()),
            median=float(np.median(stats)),
            worst=float(stats.min()),
            best_genes=top.genes,
            overall_best=float(overall.fitness if overall.fitness is not None else -math.inf),
            overall_genes=overall.genes,
            mean_sigma=tuple(float(v) for v in np.mean([p.sigmas for p in self.parents], axis=0)),
        )

    # --- state ------------------------------------------------------------------------

    def state(self) -> dict[str, Any]:
        """Everything needed to continue exactly where this run is, as a JSON-able map."""
        return {
            "version": STATE_VERSION,
            "config": self.config.to_plain(),
            "seed": self.seed,
            "generation": self.generation,
            "evaluations": self.evaluations,
            "rng": _plain_rng(self.rng.bit_generator.state),
            "parents": [p.to_plain() for p in self.parents],
            "best": [p.to_plain() for p in self.best],
            "history": [r.to_plain() for r in self.history],
            "population": None if self._population is None else [p.to_plain() for p in self._population],
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> EvolutionStrategy:
        """The run `state()` described; ValueError if the map is not such a state."""
        try:
            if state.get("version") != STATE_VERSION:
                raise ValueError(f"state version {state.get('version')!r}, expected {STATE_VERSION}")
            es = cls(ESConfig.from_plain(state["config"]), int(state["seed"]))
            es.generation = int(state["generation"])
            es.evaluations = int(state["evaluations"])
            es.rng.bit_generator.state = state["rng"]
            es.parents = [Individual.from_plain(p) for p in state["parents"]]
            es.best = [Individual.from_plain(p) for p in state["best"]]
            es.history = [GenerationRecord.from_plain(r) for r in state["history"]]
            population = state["population"]
            es._population = None if population is None else [Individual.from_plain(p) for p in population]
        except (KeyError, TypeError, ESConfigError) as exc:
            raise ValueError(f"not an ES state: {type(exc).__name__}: {exc}") from None
        return es


def _plain_rng(state: dict[str, Any]) -> dict[str, Any]:
    """A bit generator's state with numpy scalars as plain ints (JSON-able; Python ints are exact)."""
    return {
        k: _plain_rng(v) if isinstance(v, dict) else (int(v) if isinstance(v, np.integer) else v)
        for k, v in state.items()
    }


def recommended_taus(n: int) -> tuple[float, float]:
    """Beyer's learning rates for n genes: (tau_i, tau_o) = (1 / sqrt(2 sqrt(n)), 1 / sqrt(2 n))."""
    return 1.0 / math.sqrt(2.0 * math.sqrt(n)), 1.0 / math.sqrt(2.0 * n)
