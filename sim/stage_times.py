"""StageTimes: where the world's frame goes, stage by stage (physics, cameras, sensing, encoding, ...).

The world's thread marks the end of each stage (`lap`): the thread's CPU time since the last mark is charged to
that stage. `take()` gives the CPU ms per frame of each stage since the last take, with the wall ms per frame the
world spent waiting (for its players' answers, or the wall clock) and the CPU ms per frame of the process's other
threads (the links' readers and writers, the station link). The world publishes them in its WorldStatus.
"""

from __future__ import annotations

import time
from collections import defaultdict

WAITING = "waiting"  # wall ms per frame spent waiting for answers or for the wall clock
OTHER_THREADS = "other_threads"  # CPU ms per frame of the process's other threads


class StageTimes:
    """CPU time of one thread per stage of a frame, summed until taken (not thread-safe: that thread's own)."""

    def __init__(self) -> None:
        self._cpu: defaultdict[str, float] = defaultdict(float)  # s per stage
        self._waited = 0.0  # s of wall time
        self._frames = 0
        self._mark = time.thread_time()
        self._since = (time.thread_time(), time.process_time())  # (thread, process) CPU s at the last take

    def skip(self) -> None:
        """Charge nothing for the time since the last mark (work that is not a frame's)."""
        self._mark = time.thread_time()

    def lap(self, stage: str) -> None:
        """Charge the thread's CPU time since the last mark to `stage`."""
        now = time.thread_time()
        self._cpu[stage] += now - self._mark
        self._mark = now

    def waited(self, seconds: float) -> None:
        """Count `seconds` of wall time spent waiting."""
        self._waited += seconds

    def frame(self) -> None:
        """Count one frame made."""
        self._frames += 1

    def take(self) -> dict[str, float]:
        """ms per frame since the last take: each stage's CPU, WAITING's wall and OTHER_THREADS' CPU; {} without
        a frame. Starts the next sums."""
        thread, process = time.thread_time(), time.process_time()
        frames = self._frames
        stages = {}
        if frames:
            stages = {stage: cpu * 1000 / frames for stage, cpu in self._cpu.items()}
            stages[WAITING] = self._waited * 1000 / frames
            others = (process - self._since[1]) - (thread - self._since[0])
            stages[OTHER_THREADS] = max(0.0, others) * 1000 / frames
        self._cpu.clear()
        self._waited, self._frames, self._since = 0.0, 0, (thread, process)
        return stages
