"""Replaying recorded runs through every localizer, and measuring them against ground truth.

Each localizer gets the same frames of a log (station.localization.runs) in order: the percepts,
the seen lines and the odometry, and it starts from the true pose of the first frame (a robot
placed for kick-off knows where it is). Per frame the position and heading errors against the
ground truth are kept, and the wall time of the update (the localizer's alone; My Environment's
separately, for the localizers that read it). A kidnap's recovery time is the time from the
kidnap until the position error first stays below `RECOVERED` for `HOLD` seconds.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from player.localization.localizer import Localizer
from player.localization.mcl import MonteCarloLocalization, load_mcl_params
from player.localization.my_environment import MEParams, MyEnvironment
from player.localization.sloc import SLoc, SLocParams
from player.localization.srl import SensorResettingLocalization, load_srl_params
from protocol.angles import wrap
from protocol.log_reader import LogReader
from protocol.messages import GroundTruth, LinePercepts, Odometry, Percepts, Pose2D, PoseEstimate, TextLog
from station.localization.runs import KIDNAP_SOURCE, SCENARIO_SOURCE

RECOVERED = 0.3  # m: a kidnapped localizer has recovered when its error stays below this...
HOLD = 1.0  # s: ...for this long


@dataclass(frozen=True)
class Frame:
    """One camera frame of a recorded run: the localizers' inputs and the truth."""

    time: float
    percepts: Percepts
    lines: LinePercepts | None
    odometry: Pose2D
    truth: Pose2D


@dataclass(frozen=True)
class Run:
    """A recorded run: its scenario's name, frames, and kidnap times (s)."""

    name: str
    frames: tuple[Frame, ...]
    kidnaps: tuple[float, ...]
    path: Path


def load_run(path: str | Path) -> Run:
    """Read a log written by station.localization.runs.record (frames grouped by camera frame number)."""
    name, kidnaps = Path(path).stem, []
    parts: dict[int, dict[str, object]] = {}
    with LogReader(path) as reader:
        for item in reader:
            msg = item.message
            if isinstance(msg, TextLog):
                if msg.source == SCENARIO_SOURCE:
                    name = json.loads(msg.text)["name"]
                elif msg.source == KIDNAP_SOURCE:
                    kidnaps.append(msg.time)
                continue
            parts.setdefault(item.frame, {})[msg.TYPE] = msg
    frames = []
    for number in sorted(parts):
        p = parts[number]
        percepts, odometry, truth = p.get(Percepts.TYPE), p.get(Odometry.TYPE), p.get(GroundTruth.TYPE)
        if not (isinstance(percepts, Percepts) and isinstance(odometry, Odometry) and isinstance(truth, GroundTruth)):
            continue  # an incomplete frame (a log cut short)
        lines = p.get(LinePercepts.TYPE)
        frames.append(
            Frame(
                percepts.time, percepts, lines if isinstance(lines, LinePercepts) else None, odometry.pose, truth.robot
            )
        )
    return Run(name, tuple(frames), tuple(kidnaps), Path(path))


@dataclass(frozen=True)
class Contender:
    """A localizer to measure: a label, how to make one, and whether it reads My Environment."""

    label: str
    make: Callable[[], Localizer]
    uses_me: bool = False


def contenders() -> tuple[Contender, ...]:
    """The benchmark's five: S-Loc on ME, S-Loc on raw percepts, SRL, MCL with 100 and with 1,000 particles."""
    sloc = SLocParams.load()
    observation, mcl = load_mcl_params()
    srl = load_srl_params()
    return (
        Contender("sloc_me", lambda: SLoc(dataclasses.replace(sloc, input="me")), uses_me=True),
        Contender("sloc_raw", lambda: SLoc(dataclasses.replace(sloc, input="raw"))),
        Contender(
            "srl", lambda: SensorResettingLocalization(dataclasses.replace(mcl, particles=1000), observation, srl)
        ),
        Contender("mcl_100", lambda: MonteCarloLocalization(dataclasses.replace(mcl, particles=100), observation)),
        Contender("mcl_1000", lambda: MonteCarloLocalization(dataclasses.replace(mcl, particles=1000), observation)),
    )


@dataclass(frozen=True)
class Result:
    """One localizer on one run: per-frame errors (m, rad), update times (us), recovery time per kidnap (s)."""

    label: str
    run: str
    times: np.ndarray
    position_error: np.ndarray
    heading_error: np.ndarray
    update_us: np.ndarray
    me_us: np.ndarray  # My Environment's update, for localizers that read it (else empty)
    recoveries: tuple[float | None, ...]

    @property
    def position_rmse(self) -> float:
        return float(np.sqrt(np.mean(self.position_error**2)))

    @property
    def heading_rmse(self) -> float:
        return float(np.sqrt(np.mean(self.heading_error**2)))


def replay(run: Run, contender: Contender, me_params: MEParams | None = None) -> Result:
    """Run one localizer over every frame of `run` (see the module docstring)."""
    localizer = contender.make()
    first = run.frames[0]
    localizer.reset(PoseEstimate(first.time, first.truth.x, first.truth.y, first.truth.theta, 1.0, localizer.name))
    me = MyEnvironment(me_params if me_params is not None else MEParams.load())
    n = len(run.frames)
    position, heading = np.empty(n), np.empty(n)
    update_us, me_us = np.empty(n), np.empty(n)
    clock = time.perf_counter_ns
    for i, f in enumerate(run.frames):
        environment = None
        if contender.uses_me:
            t0 = clock()
            environment = me.update(f.percepts, f.odometry)
            me_us[i] = (clock() - t0) / 1000
        t0 = clock()
        est = localizer.update(environment, f.percepts, f.lines, f.odometry)
        update_us[i] = (clock() - t0) / 1000
        position[i] = math.hypot(est.x - f.truth.x, est.y - f.truth.y)
        heading[i] = abs(wrap(est.theta - f.truth.theta))
    times = np.array([f.time for f in run.frames])
    recoveries = tuple(recovery_time(times, position, k) for k in run.kidnaps)
    return Result(
        contender.label,
        run.name,
        times,
        position,
        heading,
        update_us,
        me_us if contender.uses_me else np.empty(0),
        recoveries,
    )


def recovery_time(times: np.ndarray, errors: np.ndarray, kidnap: float) -> float | None:
    """s from `kidnap` until the error first stays below RECOVERED for HOLD s (None: never within the run)."""
    after = times >= kidnap
    below = after & (errors < RECOVERED)
    start = None
    for t, ok in zip(times[after], below[after]):
        if ok:
            if start is None:
                start = t
            if t - start >= HOLD:
                return float(start - kidnap)
        else:
            start = None
    return None
