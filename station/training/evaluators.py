"""Where trials run: serially, in a process pool on this machine, or through Ray on a cluster (DESIGN.md).

Each backend maps a trial function (a picklable callable holding plain data, such as
SimWalkFitness) over a batch of gene vectors and yields (index, result) as the results arrive.
The results are the same whichever backend ran them: every trial builds its own simulated world
from its seed. Only the trial function (by reference) and plain numbers travel to the workers.

- SerialEvaluator: in this process, in order (tests, debugging);
- PoolEvaluator: concurrent.futures.ProcessPoolExecutor with the "spawn" start method (no forked
  PyBullet or viser state; each worker imports the player's motion engine once);
- RayEvaluator: `ray.remote` tasks; Ray is the optional extra 'cluster' (pip install cerberus[cluster]).
  `address=None` starts a local Ray (num_cpus workers); "auto" or "ray://host:port" joins a cluster.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import numbers
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol

Genes = Sequence[float]
TrialFunction = Callable[[Genes], Any]


class Evaluator(Protocol):
    """Runs a trial function over gene vectors."""

    name: str

    def map(self, fn: TrialFunction, batch: Sequence[Genes]) -> Iterator[tuple[int, Any]]:
        """(index in `batch`, fn(genes)) for every item, in the order they finish."""
        ...

    def close(self) -> None:
        """Release workers."""
        ...


class SerialEvaluator:
    """Every trial in this process, one after the other."""

    name = "serial"

    def map(self, fn: TrialFunction, batch: Sequence[Genes]) -> Iterator[tuple[int, Any]]:
        for i, genes in enumerate(batch):
            yield i, fn(genes)

    def close(self) -> None:
        pass


def _call(fn: TrialFunction, genes: list[float]) -> Any:
    return fn(genes)


def _plain(genes: Sequence[Any]) -> list[Any]:
    """`genes` as plain Python values for the trip to a worker: numpy numbers as int or float, anything else (the
    match bench's team names, seeds and ports) as it is."""
    return [
        int(g) if isinstance(g, numbers.Integral) else float(g) if isinstance(g, numbers.Real) else g for g in genes
    ]


class PoolEvaluator:
    """Trials in `workers` spawned processes on this machine (default: one per CPU)."""

    name = "pool"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or os.cpu_count() or 1
        self._pool = cf.ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"))

    def map(self, fn: TrialFunction, batch: Sequence[Genes]) -> Iterator[tuple[int, Any]]:
        futures = {self._pool.submit(_call, fn, _plain(genes)): i for i, genes in enumerate(batch)}
        try:
            for future in cf.as_completed(futures):
                yield futures[future], future.result()
        finally:
            for future in futures:
                future.cancel()  # a stopped training leaves no queued trials behind

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class RayEvaluator:
    """Trials as Ray tasks: a local Ray (address None, `num_cpus` workers) or a cluster's ("auto", "ray://...")."""

    name = "ray"

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise RuntimeError("the Ray backend needs Ray: pip install 'cerberus[cluster]'") from None
        self._ray = ray
        self._started = not ray.is_initialized()
        if self._started:
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if address is None:
                kwargs["num_cpus"] = num_cpus or os.cpu_count() or 1
            else:
                kwargs["address"] = address
            ray.init(**kwargs)
        self._remote = ray.remote(_call)

    def map(self, fn: TrialFunction, batch: Sequence[Genes]) -> Iterator[tuple[int, Any]]:
        ray = self._ray
        fn_ref = ray.put(fn)
        refs = {self._remote.remote(fn_ref, _plain(genes)): i for i, genes in enumerate(batch)}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                yield refs[done[0]], ray.get(done[0])
        finally:
            for ref in pending:
                ray.cancel(ref)

    def close(self) -> None:
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()


def make_evaluator(backend: str, workers: int | None = None, address: str | None = None) -> Evaluator:
    """The backend called `backend` (serial, pool, ray)."""
    if backend == "serial":
        return SerialEvaluator()
    if backend == "pool":
        return PoolEvaluator(workers)
    if backend == "ray":
        return RayEvaluator(address, workers)
    raise ValueError(f"no backend named {backend!r}; backends: serial, pool, ray")
