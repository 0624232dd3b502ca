"""Robot-in-the-loop fitness (report Sec. 6.5): each individual is walked by a running player.

The station sends the parameter set (`walk_trial`, player/motion/beacon_trials.py), the robot walks on its
own localization to one beacon, then to the other, and the fitness is 1000 / planner steps. The
report lost good parameter sets when the connection dropped: the robot, waiting again, could
receive two sets and one got a fitness "without try". Here every attempt has its own trial id (the run's random id,
the individual's generation and index, the attempt number) and carries the digest of its
parameters; a result, pushed (walk_trial_result) or polled (walk_trial_status), is accepted only
for the id and digest it waits for, and refused (counted in `refused`) otherwise.

A lost connection: the trial goes on on the robot; after the reconnect the station asks for its
status (and re-sends `walk_trial` with the same id if it never got the answer: the player does
not start a known id twice). A restarted player knows no trial ("unknown"), a trial aborted by
someone else's is "aborted", and one with no answer within `trial_timeout` is given up: in each
case the attempt is lost and the individual is tried again under a new id, up to `max_attempts`.
A restarted station resumes its training from the checkpoint with a new run id, so nothing
the robot still reports about the old run can be taken for the new one.
"""

from __future__ import annotations

import logging
import secrets
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from player.motion.beacon_trials import DEFAULT_END, DEFAULT_START, params_digest
from player.motion.walk_params import WalkParams
from protocol.errors import ProtocolError
from protocol.messages import CommandResult, WalkTrialResult
from protocol.schema import Message, from_plain
from sim.training_supervisor import trimmed_mean
from station.link import LinkError
from station.training.es import Individual
from station.training.walk_genes import decode

log = logging.getLogger(__name__)

EVERY_MESSAGE = 1e6  # Hz: an event stream is never thinned anyway


class TrialLost(RuntimeError):
    """An individual could not be tried in `max_attempts` attempts (the training stops; resume later)."""


class TrialRefused(RuntimeError):
    """The player refused a trial's parameters (a bug or a mismatch of walk engines, not a lost connection)."""


class Link(Protocol):
    """What robot trials need of station.link.PlayerLink."""

    def command(self, name: str, args: dict[str, Any] | None = None, timeout: float = 2.0) -> CommandResult: ...
    def add_handler(self, message_type: str, handler: Any) -> None: ...
    def subscribe(self, streams: dict[str, float]) -> None: ...
    def wait_connected(self, timeout: float) -> bool: ...


@dataclass(frozen=True)
class Course:
    """Where the robot walks: first target, second target (beacon names or [x, y] m), arrival radius, timeout.

    The robot finds its way on its own localization (player/motion/beacon_trials.py): no start pose is sent.
    """

    start: Any = DEFAULT_START
    end: Any = DEFAULT_END
    arrive_radius: float = 0.15  # m
    timeout: float = 60.0  # s of robot time for the counted run

    def args(self) -> dict[str, Any]:
        """The course's arguments of the walk_trial command."""
        return {"start": self.start, "end": self.end, "arrive_radius": self.arrive_radius, "timeout": self.timeout}


class RobotFitness:
    """Fitness from a player over a PlayerLink; one individual at a time (there is one robot)."""

    name = "robot"

    def __init__(
        self,
        link: Link,
        names: Sequence[str],
        base: WalkParams,
        course: Course = Course(),
        tries: int = 1,
        run_id: str | None = None,
        poll: float = 0.25,
        trial_timeout: float = 300.0,
        reconnect_timeout: float = 120.0,
        max_attempts: int = 10,
    ) -> None:
        """`trial_timeout` (s, wall) bounds one attempt; `reconnect_timeout` (s) how long a lost link is awaited."""
        self.link = link
        self.names = tuple(names)
        self.base = base
        self.course = course
        self.tries = tries
        self.run_id = run_id or secrets.token_hex(4)
        self.poll = poll
        self.trial_timeout = trial_timeout
        self.reconnect_timeout = reconnect_timeout
        self.max_attempts = max_attempts
        self.refused: list[WalkTrialResult] = []  # results for ids (or digests) nobody waited for
        self.lost = 0  # attempts lost
        self._lock = threading.Lock()
        self._waiting: tuple[str, str] | None = None  # (trial id, digest) of the attempt under way
        self._pushed: WalkTrialResult | None = None
        link.add_handler(WalkTrialResult.TYPE, self._on_result)
        link.subscribe({WalkTrialResult.TYPE: EVERY_MESSAGE})

    # --- Fitness ----------------------------------------------------------------------------

    def evaluate(self, batch: Sequence[Individual], stop: threading.Event) -> Iterator[tuple[int, float, Any]]:
        for j, ind in enumerate(batch):
            results = []
            for t in range(self.tries):
                label = f"g{ind.generation}-i{ind.index}" + (f"-t{t}" if self.tries > 1 else "")
                result = self.trial(ind.genes, label, stop)
                if result is None:
                    return  # stopped
                results.append(result)
            fitness = trimmed_mean([r.fitness or 0.0 for r in results])
            yield (
                j,
                fitness,
                {
                    "trials": [
                        {"trial_id": r.trial_id, "steps": r.steps, "fitness": r.fitness, "reason": r.reason}
                        for r in results
                    ]
                },
            )

    def params(self, genes: Sequence[float]) -> dict[str, Any]:
        """The parameters sent for `genes`: the genes' walk parameters, decoded (rounded, clipped, repaired)."""
        values = decode(genes, self.names, self.base).values()
        return {name: values[name] for name in self.names}

    # --- one trial ------------------------------------------------------------------------------

    def trial(self, genes: Sequence[float], label: str, stop: threading.Event) -> WalkTrialResult | None:
        """Walk `genes` once, retrying lost attempts; the finished result (None if stopped)."""
        params = self.params(genes)
        digest = params_digest(params)
        for attempt in range(1, self.max_attempts + 1):
            trial_id = f"{self.run_id}-{label}-a{attempt}"
            result, why = self._attempt(trial_id, params, digest, stop)
            if result is not None or stop.is_set():
                return result
            self.lost += 1
            log.warning("walk trial %s lost (%s); trying again", trial_id, why)
        raise TrialLost(f"trial {label} lost {self.max_attempts} times; the checkpoint keeps the training's progress")

    def _attempt(
        self, trial_id: str, params: dict[str, Any], digest: str, stop: threading.Event
    ) -> tuple[WalkTrialResult | None, str]:
        with self._lock:
            self._waiting, self._pushed = (trial_id, digest), None
        try:
            return self._follow(trial_id, params, digest, stop)
        finally:
            with self._lock:
                self._waiting = None

    def _follow(
        self, trial_id: str, params: dict[str, Any], digest: str, stop: threading.Event
    ) -> tuple[WalkTrialResult | None, str]:
        deadline = time.monotonic() + self.trial_timeout
        started = False  # the player has answered our walk_trial
        while not stop.is_set():
            if time.monotonic() > deadline:
                self._abort(trial_id)
                return None, f"no result within {self.trial_timeout:g} s"
            try:
                if not started:
                    reply = self.link.command(
                        "walk_trial", {"trial_id": trial_id, "params": params, **self.course.args()}
                    )
                    if not reply.ok:
                        raise TrialRefused(f"the player refused trial {trial_id}: {reply.text}")
                    started = True
                    status = self._accept(reply.value, trial_id, digest)
                else:
                    with self._lock:
                        status, self._pushed = self._pushed, None
                    if status is None:
                        status = self._accept(
                            self.link.command("walk_trial_status", {"trial_id": trial_id}).value, trial_id, digest
                        )
            except LinkError as exc:
                log.info("walk trial %s: %s; waiting for the player", trial_id, exc)
                if not self.link.wait_connected(self.reconnect_timeout):
                    return None, "the player did not come back"
                continue
            if status is not None:
                if status.state == "done":
                    return status, "done"
                if status.state in ("unknown", "aborted"):
                    return None, f"{status.state}: {status.reason}"
            stop.wait(self.poll)
        self._abort(trial_id)
        return None, "stopped"

    def _accept(self, value: Any, trial_id: str, digest: str) -> WalkTrialResult | None:
        """The status in a command's value if it is for this trial and these parameters; refused otherwise."""
        try:
            status = from_plain(WalkTrialResult, value, "walk trial status")
        except ProtocolError as exc:
            log.warning("walk trial %s: malformed status: %s", trial_id, exc)
            return None
        return status if self._matches(status, trial_id, digest) else None

    def _matches(self, status: WalkTrialResult, trial_id: str, digest: str) -> bool:
        if status.trial_id == trial_id and (status.state == "unknown" or status.params_digest == digest):
            return True
        self.refused.append(status)
        log.warning(
            "refused a walk trial result for %s (%s) while waiting for %s",
            status.trial_id,
            status.params_digest,
            trial_id,
        )
        return False

    def _on_result(self, message: Message) -> None:
        """A pushed result (link thread): kept only if it is the attempt under way's."""
        assert isinstance(message, WalkTrialResult)
        with self._lock:
            waiting = self._waiting
            if waiting is not None and self._matches(message, *waiting):
                if message.state in ("done", "aborted") or self._pushed is None:
                    self._pushed = message
            elif waiting is None:
                self.refused.append(message)

    def _abort(self, trial_id: str) -> None:
        try:
            self.link.command("walk_trial_abort", {"trial_id": trial_id})
        except LinkError:
            pass  # a player that is gone runs no trial
