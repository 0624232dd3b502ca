"""Beacon walk trials (report Sec. 6.5): the robot in the loop walks beacon to beacon with a station's parameters.

    walk_trial {trial_id, params, start, end, arrive_radius, timeout}
    walk_trial_status {trial_id}
    walk_trial_abort {trial_id}

`walk_trial` takes one parameter set and answers at once. The robot walks, with its own walk
parameters, to the first beacon, turns towards the second, and walks to it with the parameter
set, counting the planner steps (camera frames) on the way; the trial's fitness is
1000 / steps (the report's formula). On timeout the steps so far count. While a trial runs its
planner takes the Core's planner's place; the old planner and the old walk parameters come back
when it ends.

Every trial carries the station's `trial_id`. A result is published (walk_trial_result, an event
stream) and kept for `walk_trial_status`, always with its id and the digest of the parameters it
walked, so a station can never give it to another parameter set: the report's failure (a lost
connection, two parameter sets received, one of them credited without a try) cannot happen. A new
trial id aborts the trial under way; the same id again is answered with that trial's status (a
station that retries after a lost connection does not start it twice). A restarted player knows no
trial: it answers "unknown" and the station tries again.

Where the robot is: its own estimate, the pose its localizer gives every planner (PlannerInputs.pose:
S-Loc on My Environment unless set_localizer chose another), as on a real robot; never the
simulator's truth, nor dead reckoning from a pose it is told. Localization needs landmarks in view,
so all through a trial the head sweeps the far field for beacons and goals (the motion engine's
scan; a station's set_head holds it instead, at the cost of localization). And it needs time, since
S-Loc's first fixes jump about: the robot walks to the first target only while the running mean
of the estimate's confidence (time constant SETTLE_TIME) is MIN_CONFIDENCE or more, standing and
looking otherwise, and the counted run starts only when, that sure, it faces the second target.
The counted run walks on the estimate whatever its confidence (stopping to look costs steps, as it
would on the field), and `timeout` bounds it: a robot lost on the way is timed out. The approach
(localizing, walking to the first target, turning) has no bound here: a robot that never gets sure
enough, or never reaches the first target, is bounded by the station, whose trial timeout
(station.training.robot_fitness, `trial_timeout`, wall seconds) aborts the trial. The counted run
ends where the estimate is within `arrive_radius` of the target, so the robot is as near as it
knows: the estimate's error comes on top (a few centimetres at the player's own gait, more for a
candidate whose real speed the odometry, calibrated for the player's gait, overrates). A
`start_pose` (which an older station sent for robots without ground truth) is refused.

Targets are beacon names (protocol.field.BEACONS: the point `BEACON_STANDOFF` inside the field from
the beacon) or [x, y] points in protocol.field's frame (the yellow-defending team's, the
simulator's; tests use short courses); a robot defending the sky-blue goal turns them into its own.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from player.motion.walk_params import WalkConfigError, params_from_mapping
from protocol import field
from protocol.angles import wrap
from protocol.messages import HeadRequest, MotionRequest, PlannerState, PoseEstimate, WalkTrialResult
from protocol.robot import CAMERA_FPS
from protocol.schema import to_plain

if TYPE_CHECKING:
    from player.commands import CommandTable
    from player.core import Core
    from player.planner.inputs import PlannerInputs
    from player.planner.interface import Planner

log = logging.getLogger("player.beacon_trials")

BEACON_STANDOFF = 0.35  # m, a beacon target is this far inside the field from the beacon (it stands beyond the line)
DEFAULT_START = "yellow-left"
DEFAULT_END = "skyblue-left"
TURN_GAIN = 2.5  # rad/s per rad of heading error
WALK_CONE = 0.6  # rad: with a larger heading error the robot turns on the spot
READY_HEADING = 0.15  # rad: facing the second target this well (and localized), the counted run starts
#: The running mean of the estimate's confidence the robot needs to set off, and to start the counted run. Standing
#: at the sim's start on the sensor model, S-Loc is at 0.6 with its fix still 0.2 m off, then holds ~0.75 within
#: 0.05 m; on the camera's vision it swings between 0.4 and 0.95, hence a mean, not each frame's value.
MIN_CONFIDENCE = 0.5  # 1
SETTLE_TIME = 1.0  # s, time constant of that running mean (it reaches 0.5 about 1.1 s after a steady 0.75 begins)
LOCALIZE_HEAD = HeadRequest(scan=True)  # the motion engine's sweep of the far field: beacons and goals in view
KEEP_RESULTS = 32  # finished trials remembered for walk_trial_status
MAX_TRIAL_ID = 80  # characters


def params_digest(params: dict[str, Any]) -> str:
    """sha256 (16 hex digits) of a parameter map in canonical JSON: the same numbers give the same digest."""
    text = json.dumps(params, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def target_point(target: Any) -> tuple[float, float]:
    """A trial target as a point of protocol.field's frame: a beacon's name, or [x, y] (m)."""
    if isinstance(target, str):
        for beacon in field.BEACONS:
            if beacon.name == target:
                inward = -math.copysign(BEACON_STANDOFF, beacon.y)
                return beacon.x, beacon.y + inward
        raise ValueError(f"no beacon named {target!r}; beacons: {', '.join(b.name for b in field.BEACONS)}")
    if (
        isinstance(target, (list, tuple))
        and len(target) == 2
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in target)
    ):
        x, y = float(target[0]), float(target[1])
        if abs(x) > field.CARPET_LENGTH / 2 or abs(y) > field.CARPET_WIDTH / 2:
            raise ValueError(f"target {target!r} is off the carpet")
        return x, y
    raise ValueError(f"a target is a beacon name or [x, y] in metres, got {target!r}")


def target_from(pose: PoseEstimate, point: tuple[float, float]) -> tuple[float, float]:
    """(distance m, bearing rad CCW from forward) of `point` (protocol.field's frame) from the estimated pose."""
    x, y, _ = field.team_frame(point[0], point[1], 0.0, pose.defending)  # into the estimate's frame
    dx, dy = x - pose.x, y - pose.y
    return math.hypot(dx, dy), wrap(math.atan2(dy, dx) - pose.theta)


@dataclass
class _Trial:
    """One trial under way."""

    trial_id: str
    digest: str
    params: Any  # WalkParams
    start: tuple[float, float]  # m, protocol.field's frame
    end: tuple[float, float]  # m, protocol.field's frame
    arrive_radius: float  # m
    max_steps: int  # planner steps of the counted run before it times out
    phase: str = "approach"
    steps: int = 0
    confidence: float = 0.0  # running mean of the estimate's confidence (time constant SETTLE_TIME)


class BeaconWalkTrials:
    """The beacon walk trial commands and, while a trial runs, the planner that walks it."""

    def __init__(self, core: Core) -> None:
        self.core = core
        self.trial: _Trial | None = None
        self.results: OrderedDict[str, WalkTrialResult] = OrderedDict()
        self.head = LOCALIZE_HEAD  # the head while a trial runs (a station's set_head during the trial holds it)
        self.state: PlannerState | None = None  # nothing for the planner monitor while a trial runs
        self._planner: Planner | None = None  # the planner a trial replaced
        self._params: Any = None  # the walk parameters before the trial

    def register(self, table: CommandTable) -> None:
        table.add("walk_trial", self.walk_trial)
        table.add("walk_trial_status", self.walk_trial_status)
        table.add("walk_trial_abort", self.walk_trial_abort)

    # --- commands ------------------------------------------------------------------------

    def walk_trial(
        self,
        trial_id: str = "",
        params: dict[str, Any] | None = None,
        start: Any = DEFAULT_START,
        end: Any = DEFAULT_END,
        arrive_radius: float = 0.15,
        timeout: float = 60.0,
        start_pose: Any = None,
    ) -> tuple[str, Any]:
        """Start trial `trial_id` of walk parameters `params` (changes to the player's own); see the module doc."""
        if start_pose is not None:  # an older station's argument: the robot no longer starts from a given pose
            raise ValueError("start_pose is no longer taken: the robot walks the trial on its own localization")
        if not isinstance(trial_id, str) or not 0 < len(trial_id) <= MAX_TRIAL_ID:
            raise ValueError(f"trial_id must be a string of 1..{MAX_TRIAL_ID} characters, got {trial_id!r}")
        known = self._status(trial_id)
        if known.state != "unknown":
            return f"trial {trial_id} is known: {known.state}", to_plain(known)
        if not isinstance(params, dict):
            raise ValueError(f"params must be a map of walk parameters, got {params!r}")
        try:
            walk = params_from_mapping({**self.core.motion.defaults.values(), **params}, f"trial {trial_id}")
        except WalkConfigError as exc:
            raise ValueError(f"params: {exc.key}: {str(exc).split(': ', 2)[-1]}") from None
        for name, value in (("arrive_radius", arrive_radius), ("timeout", timeout)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < 1e4:
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        trial = _Trial(
            trial_id, params_digest(params), walk, target_point(start), target_point(end), float(arrive_radius),
            max(1, round(float(timeout) * CAMERA_FPS)),
        )
        if self.trial is not None:
            self._finish("aborted", f"aborted by trial {trial_id}")
        self._begin(trial)
        return f"trial {trial_id} started", to_plain(self._report(trial))

    def walk_trial_status(self, trial_id: str = "") -> tuple[str, Any]:
        """Where trial `trial_id` is (unknown if this player never heard of it, e.g. after a restart)."""
        status = self._status(trial_id)
        return f"trial {trial_id}: {status.state}", to_plain(status)

    def walk_trial_abort(self, trial_id: str = "") -> tuple[str, Any]:
        """Abort trial `trial_id` if it is the one under way."""
        if self.trial is not None and self.trial.trial_id == trial_id:
            self._finish("aborted", "aborted by the station")
            return f"trial {trial_id} aborted", None
        return f"trial {trial_id} is not under way", None

    # --- the planner while a trial runs ----------------------------------------------------

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        """The Core's planner step while a trial runs: approach, turn, counted run, on the robot's own estimate."""
        trial = self.trial
        if trial is None:  # finished this frame: hand over
            return self._planner.step(inputs) if self._planner is not None else MotionRequest()
        pose = inputs.pose
        if pose is None:  # no estimate yet (a localizer that failed from the first frame): nothing to steer on
            return MotionRequest(head=self.head)
        if trial.phase == "run":
            return self._run(trial, pose)
        trial.confidence += (pose.confidence - trial.confidence) / (SETTLE_TIME * CAMERA_FPS)
        localized = trial.confidence >= MIN_CONFIDENCE
        if trial.phase == "approach":
            if not localized:
                return MotionRequest(head=self.head)  # not sure where it is yet: stand and look for landmarks
            distance, bearing = target_from(pose, trial.start)
            if distance > trial.arrive_radius:
                return self._walk(bearing)
            trial.phase = "turn"
        _, bearing = target_from(pose, trial.end)
        if abs(bearing) > READY_HEADING or not localized:
            return MotionRequest(turn=self._turn(bearing), head=self.head)  # face the second target, still looking
        trial.phase = "run"
        self.core.motion.set_params(trial.params)  # the candidate walks only the counted run
        return self._run(trial, pose)

    def _run(self, trial: _Trial, pose: PoseEstimate) -> MotionRequest:
        """One step of the counted run: towards the second target until the estimate is within the radius."""
        trial.steps += 1  # every camera frame of the counted run counts
        distance, bearing = target_from(pose, trial.end)
        if distance <= trial.arrive_radius:
            self._finish("done", "reached")
        elif trial.steps >= trial.max_steps:
            self._finish("done", "timeout")
        else:
            return self._walk(bearing)
        return MotionRequest(head=self.head)

    def _walk(self, bearing: float) -> MotionRequest:
        """Walk towards `bearing` (rad): turning on the spot first if it is off by more than WALK_CONE."""
        p = self.core.motion.params
        forward = p.max_forward * max(0.0, math.cos(bearing)) if abs(bearing) < WALK_CONE else 0.0
        return MotionRequest(forward=forward, turn=self._turn(bearing), head=self.head)

    def _turn(self, error: float) -> float:
        limit = self.core.motion.params.max_turn
        return max(-limit, min(limit, TURN_GAIN * error))

    # --- bookkeeping -----------------------------------------------------------------------

    def _begin(self, trial: _Trial) -> None:
        core = self.core
        if self._planner is None:
            self._params = core.motion.params
            self._planner = core.swap_planner(self)
            # A trial localizes with the sweep, whatever head a station held before it (the head panel sends
            # set_head whenever a slider moves); a set_head during the trial still holds the head, and the held
            # head comes back with the old planner.
            self.head = LOCALIZE_HEAD
        core.motion.release()  # a station's walk command must not override the trial
        core.motion.set_params(self._params)  # the approach walks with the player's own parameters
        self.trial = trial
        log.info("walk trial %s started (parameters %s)", trial.trial_id, trial.digest)
        self._publish(self._report(trial))

    def _finish(self, state: str, reason: str) -> None:
        trial = self.trial
        assert trial is not None
        fitness = 1000.0 / trial.steps if state == "done" and trial.steps > 0 else None
        result = self._report(trial, state, reason, fitness)
        self.results[trial.trial_id] = result
        while len(self.results) > KEEP_RESULTS:
            self.results.popitem(last=False)
        self.trial = None
        core = self.core
        core.motion.set_params(self._params)
        if core.planner is self and self._planner is not None:
            core.swap_planner(self._planner)  # with the head a station holds, if it holds one
        self._planner = self._params = None
        log.info("walk trial %s %s (%s): %d steps", trial.trial_id, state, reason, trial.steps)
        self._publish(result)

    def _report(self, trial: _Trial, state: str | None = None, reason: str = "", fitness: float | None = None
                ) -> WalkTrialResult:
        time = self.core.frame.time if self.core.frame is not None else 0.0
        return WalkTrialResult(trial.trial_id, state or trial.phase, trial.digest, trial.steps, fitness, reason, time)

    def _status(self, trial_id: Any) -> WalkTrialResult:
        if not isinstance(trial_id, str):
            raise ValueError(f"trial_id must be a string, got {trial_id!r}")
        if self.trial is not None and self.trial.trial_id == trial_id:
            return self._report(self.trial)
        if trial_id in self.results:
            return self.results[trial_id]
        return WalkTrialResult(trial_id, "unknown", reason="this player has no record of the trial")

    def _publish(self, result: WalkTrialResult) -> None:
        if self.core.dock is not None:
            self.core.dock.publish(result)
