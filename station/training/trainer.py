"""The training loop (report Figs. 6.11-6.12): ask the ES, evaluate, tell, save; resumable at any point.

After every trial the result is added to the checkpoint, and after every generation the ES state
and the output files are rewritten, all atomically (JSON, no pickle). A Trainer started on a
folder that holds a checkpoint resumes from it: the trials already evaluated in the unfinished
generation are not run again, and, with the same seed, the run continues exactly as an
uninterrupted one would. `stop()` ends the run between trials (a trial under way on a robot is
abandoned and its result, if it ever comes, refused: see robot_fitness).

Fitness sources implement `Fitness.evaluate`: SimFitness runs a trial function on an Evaluator
backend; robot_fitness.RobotFitness sends trials to a player.
"""

from __future__ import annotations

import json
import logging
import math
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from station.training.es import ESConfig, EvolutionStrategy, GenerationRecord, Individual
from station.training.evaluators import Evaluator, TrialFunction
from station.training.output import OutputFiles, write_atomic

log = logging.getLogger(__name__)

CHECKPOINT = "checkpoint.json"
CHECKPOINT_VERSION = 1

IDLE, RUNNING, STOPPING, STOPPED, DONE, FAILED = "idle", "running", "stopping", "stopped", "done", "failed"


class Fitness(Protocol):
    """Evaluates individuals; yields (index in batch, fitness, plain details) as results arrive."""

    name: str

    def evaluate(self, batch: Sequence[Individual], stop: threading.Event) -> Iterator[tuple[int, float, Any]]: ...


class SimFitness:
    """A trial function (returning something with `.fitness` and `.to_plain()`) on an Evaluator backend."""

    def __init__(self, trial: TrialFunction, evaluator: Evaluator) -> None:
        self.trial = trial
        self.evaluator = evaluator
        self.name = f"simulator ({evaluator.name})"

    def evaluate(self, batch: Sequence[Individual], stop: threading.Event) -> Iterator[tuple[int, float, Any]]:
        results = self.evaluator.map(self.trial, [ind.genes for ind in batch])
        try:
            for index, result in results:
                fitness = getattr(result, "fitness", result)
                detail = result.to_plain() if hasattr(result, "to_plain") else None
                yield index, float(fitness), detail
                if stop.is_set():
                    return
        finally:
            close = getattr(results, "close", None)
            if close is not None:
                close()


@dataclass(frozen=True)
class TrainingStatus:
    """A snapshot for progress displays (the panel, the CLI's progress bar)."""

    state: str = IDLE
    generation: int = 0  # the generation under way (or the number done, when done)
    max_generations: int = 0
    evaluated: int = 0  # individuals of this generation evaluated
    lam: int = 0
    best: float | None = None  # overall best fitness so far
    message: str = ""
    history: tuple[tuple[int, float, float, float], ...] = field(default=())  # generation, best, mean, overall best

    @property
    def progress(self) -> float:
        """0..1 of the whole run's evaluations."""
        total = self.max_generations * self.lam
        return min(1.0, (self.generation * self.lam + self.evaluated) / total) if total else 0.0


class CheckpointError(ValueError):
    """A checkpoint cannot be used (unreadable, or from another init file or seed); names the file."""


class Trainer:
    """Runs one training in `folder` (its checkpoint and outputs), from scratch or from the checkpoint."""

    def __init__(
        self,
        config: ESConfig,
        fitness: Fitness,
        folder: str | Path,
        seed: int = 0,
        save_walk: Callable[[Sequence[float], Path], Path] | None = None,
        on_status: Callable[[TrainingStatus], None] | None = None,
    ) -> None:
        self.config = config
        self.fitness = fitness
        self.folder = Path(folder)
        self.seed = seed
        self.outputs = OutputFiles(self.folder, save_walk)
        self.on_status = on_status
        self._stop = threading.Event()
        self._partial: dict[int, tuple[float, Any]] = {}
        self.es = self._load_or_new()
        resumed = bool(self.es.history or self._partial)
        self._status = TrainingStatus(
            IDLE,
            self.es.generation,
            config.max_generations,
            len(self._partial),
            config.lam,
            self._best(),
            f"resumed at generation {self.es.generation}" if resumed else "new training",
            tuple((r.generation, r.best, r.mean, r.overall_best) for r in self.es.history),
        )

    @property
    def checkpoint_path(self) -> Path:
        return self.folder / CHECKPOINT

    @property
    def status(self) -> TrainingStatus:
        return self._status

    # --- checkpoint -------------------------------------------------------------------

    def _load_or_new(self) -> EvolutionStrategy:
        path = self.checkpoint_path
        if not path.exists():
            return EvolutionStrategy(self.config, self.seed)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            if data.get("version") != CHECKPOINT_VERSION:
                raise ValueError(f"version {data.get('version')!r}, expected {CHECKPOINT_VERSION}")
            es = EvolutionStrategy.from_state(data["es"])
            partial = {int(k): (float(v[0]), v[1]) for k, v in data.get("partial", {}).items()}
        except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:
            raise CheckpointError(f"{path}: cannot resume: {exc}") from None
        if es.config != self.config:
            diff = [k for k, v in self.config.to_plain().items() if es.config.to_plain().get(k) != v]
            raise CheckpointError(
                f"{path}: made with another init file ({', '.join(diff)} differ); "
                "use another output folder, or delete the checkpoint to start afresh"
            )
        if es.seed != self.seed:
            raise CheckpointError(f"{path}: made with seed {es.seed}, not {self.seed}")
        self._partial = partial
        log.info("resuming %s at generation %d (%d trials of it done)", path, es.generation, len(partial))
        return es

    def _save(self) -> None:
        data = {
            "version": CHECKPOINT_VERSION,
            "saved": time.time(),
            "es": self.es.state(),
            "partial": {str(k): [v[0] if math.isfinite(v[0]) else str(v[0]), v[1]] for k, v in self._partial.items()},
        }
        write_atomic(self.checkpoint_path, json.dumps(data) + "\n")

    # --- running ----------------------------------------------------------------------

    def stop(self) -> None:
        """Ask the run to end after the trial under way (from any thread)."""
        self._stop.set()
        if self._status.state == RUNNING:
            self._set_status(state=STOPPING, message="stopping after the trial under way")

    def run(self) -> TrainingStatus:
        """Train until the maximum generation or `stop()`; the final status. Raises what the fitness raises."""
        self._stop.clear()
        self.folder.mkdir(parents=True, exist_ok=True)
        self._set_status(state=RUNNING, message=f"training with the {self.fitness.name} fitness")
        try:
            while not self.es.done and not self._stop.is_set():
                self._generation()
        except Exception as exc:
            self._set_status(state=FAILED, message=f"{type(exc).__name__}: {exc}")
            raise
        if self.es.done:
            self._set_status(
                state=DONE, generation=self.es.generation, message=f"all {self.es.generation} generations evaluated"
            )
        else:
            self._set_status(
                state=STOPPED, message=f"stopped in generation {self.es.generation}; start again to resume"
            )
        return self._status

    def _generation(self) -> GenerationRecord | None:
        population = self.es.ask()
        self._save()  # the population drawn is part of the state
        todo = [i for i in range(len(population)) if i not in self._partial]
        batch = [population[i] for i in todo]
        for j, fitness, detail in self.fitness.evaluate(batch, self._stop):
            self._partial[todo[j]] = (fitness, detail)
            self._save()
            done = f"{len(self._partial)}/{len(population)}"
            text = f"generation {self.es.generation}: {done} evaluated, last fitness {fitness:.4g}"
            self._set_status(evaluated=len(self._partial), message=text)
            if self._stop.is_set():
                break
        if len(self._partial) < len(population):
            return None  # stopped (or the source gave up) mid-generation: the checkpoint holds what was done
        record = self.es.tell([self._partial[i][0] for i in range(len(population))])
        self._partial = {}
        self._save()
        self.outputs.write(self.es)
        history = (*self._status.history, (record.generation, record.best, record.mean, record.overall_best))
        self._set_status(
            generation=self.es.generation,
            evaluated=0,
            best=record.overall_best,
            history=history,
            message=f"generation {record.generation}: best {record.best:.4g}, overall {record.overall_best:.4g}",
        )
        return record

    def _best(self) -> float | None:
        return self.es.best[0].fitness if self.es.best else None

    def _set_status(self, **changes: Any) -> None:
        s = self._status
        self._status = TrainingStatus(**{**s.__dict__, **changes})
        if self.on_status is not None:
            try:
                self.on_status(self._status)
            except Exception:
                log.exception("training status callback failed")
