"""The MotionManager (report Sec. 6.4): coordinates walking, head motion and special actions.

Every 8 ms motion frame it decides who drives each joint (a special action, the walk engine, the head
control), asks the Robot model for a row of targets within every joint's range and speed limit, and
integrates the executed walk into the odometry. Its caller, the Core, asks once per camera frame for
the rows up to the next camera frame (`step`), after telling it what the body sensed (`observe`).

Special actions start when the requested name changes to a non-empty one (a planner that keeps
asking for "stand" stands once and then holds it), or on `play` (a station's command). Two hand-overs
are guarded, since either left the robot off balance and the next walk flipped it over backwards
(tests/test_falls_kick.py): an action asked while walking starts once the walk has stopped (a kick
started from a moving walk threw the body back onto its haunches), and an action under way runs to its
end before the walk or another action takes over (a kick cut at its swing handed the walk a body
pitched back on three legs); the stand (ANYTIME) starts from a moving walk and may be cut by it, and until it
ends it counts as that walk (an action asked meanwhile waits for the walk to stop). A finished
action holds its last keyframe until something else is asked; `action` names the one under way, which is
what the planner times its kick by. A fall, seen by the accelerometer,
interrupts everything for the get-up action of the way the robot lies: on its left or right side, or on
its back (get_up_back rolls it onto a side, whose get-up follows; every second try rolls the other way, its
mirror image, so that a roll that failed is not repeated as it was, until the robot has stood for FALL_TIME;
an action set without get_up_back gets the side's get-up the sideways reading leans to). The walk starts from
rest after a get-up.

The station can take the walk and the special actions over from the planner (`drive`, `play`) and
give them back (`release`); the head stays with the planner (set_head, head_scan drive it there).
"""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from player.motion.head import HeadScan
from player.motion.head_kinematics import look_at
from player.motion.kinematics import ReachCount, body_from_ground, posture_from_legs
from player.motion.odometry import OdometryTerms, calibrated, frame_terms
from player.motion.robot_model import Robot
from player.motion.special_actions import SpecialAction, load_actions, mirrored
from player.motion.walk import WalkEngine, WalkVelocity
from player.motion.walk_params import WalkParams, load_walk_params
from protocol import robot
from protocol.angles import wrap
from protocol.messages import HeadRequest, JointTargets, MotionRequest, Pose2D, SensorFrame
from protocol.posture import stand_pose

log = logging.getLogger("player.motion")

_HEAD = [robot.JOINT_INDEX[name] for name in robot.HEAD_JOINTS]
_TAIL = [robot.JOINT_INDEX["tail_tilt"], robot.JOINT_INDEX["tail_pan"]]
_MOUTH = robot.JOINT_INDEX["mouth"]

#: Fall detection: the accelerometer's up component (m/s^2; 9.81 upright) below this means lying down,
#: if it stays so for FALL_TIME (a kick or a bump is shorter).
FALLEN_ACCEL_Z = 4.0  # m/s^2: more than about 65 deg from upright
FALL_TIME = 0.3  # s
GET_UP_LEFT = "get_up_left"  # the robot lies on its left side
GET_UP_RIGHT = "get_up_right"
GET_UP_BACK = "get_up_back"  # on its back: the accelerometer's up component reads more than its sideways one
ANYTIME = ("stand",)  # actions that start from a moving walk and that it may cut: where every walk starts and stops
UNREACHABLE_LOG_BASE = 10  # out-of-reach paw targets are logged at the 1st, 10th, 100th, ... (a trot has some)


@dataclass(frozen=True)
class Playing:
    """A special action under way: what, since when, from which angles, and why."""

    action: SpecialAction
    start: float  # s
    angles: np.ndarray  # rad, every joint's target when it started
    fall: bool = False  # started by the fall detector
    moving: bool = False  # begun from a moving walk (only an ANYTIME action is)


class MotionManager:
    """Per 8 ms frame: special action, walk or stand, and the head; limited in range and speed."""

    def __init__(
        self,
        params: WalkParams | None = None,
        actions: dict[str, SpecialAction] | None = None,
        head: HeadScan | None = None,
        initial: np.ndarray | None = None,
    ) -> None:
        self.defaults = params if params is not None else load_walk_params()
        self.actions = actions if actions is not None else load_actions()
        self.head = head or HeadScan()
        self.walk = WalkEngine(self.defaults)
        self._state_reach(logging.DEBUG)  # each training try builds one: stated where parameters are set
        self._stand = stand_pose()  # rad: the tail and mouth while walking
        self._resting = [(i, float(self._stand[i])) for i in [*_TAIL, _MOUTH]]  # (joint, rad) held while walking
        self.robot = Robot(initial if initial is not None else self._stand)
        self.time = 0.0  # s, time of the next motion frame
        self._remote: MotionRequest | None = None  # the station's walk / action, overriding the planner's
        self._remote_play: str | None = None  # an action the station asked to play (started at the next frame)
        self._accel_up = 9.81  # m/s^2, the last reading's up component
        self._accel_left = 0.0  # m/s^2, the last reading's sideways component (+y, left)
        self.reset()
        self._pose = (0.0, 0.0, 0.0)  # odometry at the next frame: m, m, rad
        self._history: deque[tuple[float, tuple[float, float, float]]] = deque(maxlen=64)
        self._observed_time = 0.0
        self._scan_shift = 0.0  # s the clock moved on at syncs: the head scan's phase goes on where it was
        self.executed = WalkVelocity()  # the walk executed in the last frame
        self.stepping = 0.0  # the walk's lift in the last frame (0..1; 0 while a special action plays)
        #: The executed walk's odometry terms summed since start, before calibration: what
        #: tests/bench/calibrate_odometry.py fits the calibration to.
        self.totals = OdometryTerms()
        #: The walk's inverse-kinematics calls, and those out of the legs' reach (moved to the nearest reachable point).
        self.reach = ReachCount()

    def reset(self) -> None:
        """Forget what was under way: the walk standing on its neutral points, no action playing, waiting or asked,
        no fall seen (a test's robot placed afresh)."""
        self.walk.reset()
        self.playing: Playing | None = None
        self.fallen = False  # lying down, as the accelerometer says
        self._requested_action = ""  # the special action last asked for (to start one on a change)
        self._waiting: SpecialAction | None = None  # an action asked while walking: it starts once the walk stops
        self._low_since: float | None = None  # s, since when the accelerometer says lying
        self._up_since: float | None = None  # s, since when the accelerometer says not lying
        self._back_tries = 0  # get-ups from the back since the robot last stood (odd tries roll the other way)

    # --- the Core's interface --------------------------------------------------------

    @property
    def current(self) -> np.ndarray:
        """The last row of targets sent (rad, JOINTS order)."""
        return self.robot.current

    @property
    def action(self) -> str:
        """The special action under way ("" if none, or if only its last keyframe is held): what a planner times
        its kick by, as an action asked while walking starts once the walk has stopped."""
        playing = self.playing
        if playing is None or self.time - playing.start >= playing.action.duration:
            return ""
        return playing.action.name

    @property
    def action_names(self) -> tuple[str, ...]:
        """The special actions this manager can play."""
        return tuple(self.actions)

    @property
    def unreachable(self) -> int:
        """Walk paw targets out of the legs' reach so far."""
        return self.reach.out_of_reach

    @property
    def params(self) -> WalkParams:
        """The walk parameters in use."""
        return self.walk.params

    def sync(self, time: float, measured: np.ndarray | None = None) -> None:
        """Move the clock to `time` (s), a special action under way and the head scan shifted with it (they go on
        where they were, not skipped forward by the gap); with `measured`, start from those joints too (the first
        frame, after a fault or a long gap)."""
        if self.playing is not None:
            self.playing = replace(self.playing, start=self.playing.start + time - self.time)
        self._scan_shift += time - self.time
        self.time = time
        if measured is not None:
            self.robot.reset(measured)
            self._history.clear()

    def observe(self, frame: SensorFrame) -> None:
        """What the body sensed at this camera frame: the accelerometer (falls) and the time (odometry)."""
        self._observed_time = frame.time
        accel = np.asarray(frame.accel, dtype=np.float64)
        if accel.shape == (3,) and np.all(np.isfinite(accel)):
            self._accel_up = float(accel[2])
            self._accel_left = float(accel[1])
        if self._accel_up < FALLEN_ACCEL_Z:
            if self._low_since is None:
                self._low_since = frame.time
            self._up_since = None
        else:
            self._low_since = None
            if self._up_since is None:
                self._up_since = frame.time
            if frame.time - self._up_since >= FALL_TIME:
                self._back_tries = 0  # stood: a reading passing upright as the body rolls over is no stand
        self.fallen = self._low_since is not None and frame.time - self._low_since >= FALL_TIME

    @property
    def odometry(self) -> Pose2D:
        """Dead reckoning from the executed motion up to the last observed frame (odometry frame)."""
        pose = self._pose
        for t, p in reversed(self._history):
            if t <= self._observed_time + 1e-9:
                pose = p
                break
        else:
            if self._history:
                pose = self._history[0][1]
        return Pose2D(*pose)

    def step(self, request: MotionRequest, until: float) -> JointTargets:
        """Targets for every 8 ms frame from the manager's time up to (not including) `until` (s)."""
        rows = []
        start = self.time
        while self.time < until - 1e-9 or not rows:
            rows.append(self._frame(request))
            self.time += robot.MOTION_FRAME
        return JointTargets(positions=np.asarray(rows, dtype=np.float32), time=start)

    # --- station control ---------------------------------------------------------------

    def drive(self, forward: float, left: float, turn: float) -> None:
        """Walk at (m/s, m/s, rad/s CCW) regardless of the planner, until `release`."""
        self._remote = MotionRequest(forward=forward, left=left, turn=turn, special_action="")
        self._remote_play = None

    def play(self, name: str) -> None:
        """Play special action `name` now, regardless of the planner (then hold its end), until `release`."""
        if name not in self.actions:
            raise ValueError(f"no special action named {name!r}; actions: {', '.join(self.actions)}")
        self._remote = MotionRequest(special_action=name)
        self._remote_play = name

    def release(self) -> None:
        """Give walking and special actions back to the planner."""
        self._remote = None
        self._remote_play = None

    @property
    def remote(self) -> bool:
        """Whether the station drives the walk and special actions now."""
        return self._remote is not None

    def set_params(self, params: WalkParams) -> str:
        """Walk with `params` from the next frame on; what of their paw paths is clipped to or beyond the
        legs' reach ("" if nothing: walk_reach.py), also logged."""
        self.walk.set_params(params)
        return self._state_reach()

    def _state_reach(self, level: int = logging.INFO) -> str:
        text = self.walk.reach.text()
        if text:
            log.log(level, "walk parameters from %s: %s", self.walk.params.source, text)
        return text

    # --- one frame ------------------------------------------------------------------------

    @property
    def lying(self) -> str:
        """How the accelerometer says the body lies: "back", "left" or "right" (a side), whether fallen or not."""
        if self._accel_up < -abs(self._accel_left):
            return "back"
        return "left" if self._accel_left < 0.0 else "right"  # gravity's reaction points up: out of the right side

    def _frame(self, request: MotionRequest) -> np.ndarray:
        wanted = self._remote if self._remote is not None else request
        self._choose_action(wanted)
        if self.playing is not None:
            self._act()
            self.executed = WalkVelocity()
            self.stepping = 0.0
        elif self._waiting is not None:
            self._walk(WalkVelocity())  # stopping for the waiting action
        else:
            self._walk(WalkVelocity(wanted.forward, wanted.left, wanted.turn))
        self._point_head(request.head)
        self._integrate_odometry()
        return self.robot.frame()

    def _choose_action(self, wanted: MotionRequest) -> None:
        playing = self.playing
        if self.fallen and not (playing is not None and playing.fall):
            lying = self.lying
            name = {"back": GET_UP_BACK, "left": GET_UP_LEFT, "right": GET_UP_RIGHT}[lying]
            if name not in self.actions and lying == "back":  # an action set without it: a side's get-up may roll
                lying = "left" if self._accel_left < 0.0 else "right"  # the body over, as a fall onto it does
                name = {"left": GET_UP_LEFT, "right": GET_UP_RIGHT}[lying]
            if name in self.actions:
                action = self.actions[name]
                if lying == "back":
                    action = mirrored(action) if self._back_tries % 2 else action
                    self._back_tries += 1
                log.info("fallen, lying on the %s: %s", lying if lying == "back" else f"{lying} side", action.name)
                self._waiting = None
                self._start(action, fall=True)
                self._low_since = None  # judge again after getting up
                self.fallen = False
            return
        if playing is not None and self.time - playing.start < playing.action.duration:
            if playing.fall or playing.action.name not in ANYTIME:
                if wanted.special_action != self._requested_action:
                    self._requested_action = _CHANGED  # asked meanwhile: started (or walked) at the end
                return  # runs to its end whatever is asked
        if playing is not None and playing.fall:
            self.playing = None
            self._requested_action = ""  # after a get-up, start what is asked afresh
            self.walk.reset()  # from the get-up's stand, not the walk the fall cut
        if self._remote_play is not None:
            name, self._remote_play = self._remote_play, None
            self._begin(self.actions[name])
            self._requested_action = name
            return
        name = wanted.special_action
        if name != self._requested_action:
            self._requested_action = name
            self._waiting = None
            if name:
                if name in self.actions:
                    self._begin(self.actions[name])
                else:
                    log.warning("no special action named %r; ignored", name)
            elif self.playing is not None:
                self.playing = None  # back to walking (the action's end pose blends into the walk)
                self.walk.reset()
        elif not name:
            self.playing = None
        if self._waiting is not None and self.walk.standing:
            self._start(self._waiting)
            self._waiting = None

    def _begin(self, action: SpecialAction) -> None:
        """Start `action` now from another action's pose, a stopped walk or if ANYTIME; else once the walk stops (an
        ANYTIME action begun from a moving walk and not yet finished counts as that walk: it is cut for the stop)."""
        playing = self.playing
        if playing is not None and playing.moving and self.time - playing.start < playing.action.duration:
            self.playing = None
        if self.playing is not None or self.walk.standing or action.name in ANYTIME:
            self._start(action)
        else:
            self._waiting = action

    def _start(self, action: SpecialAction, fall: bool = False) -> None:
        moving = not fall and self.playing is None and not self.walk.standing
        self.playing = Playing(action, self.time, self.robot.current.astype(np.float64), fall, moving)

    def _act(self) -> None:
        assert self.playing is not None
        playing = self.playing
        angles = playing.action.angles(self.time - playing.start, playing.angles)
        for joint, angle in zip(playing.action.joints, angles):
            self.robot.joints[joint].set(float(angle))

    def _walk(self, request: WalkVelocity) -> None:
        paws = self.walk.step(request)
        self.executed = self.walk.executed
        self.stepping = self.walk.lift
        walk = self.walk
        for name, leg in self.robot.legs.items():
            sx, sy, sz = walk.shoulders[name]
            px, py, pz = paws[name]
            solution = leg.move_to(body_from_ground(walk.pitch, (px - sx, py - sy, pz - sz)))
            self.reach.add(solution)
            if solution.clamped:
                if _is_power(self.unreachable, UNREACHABLE_LOG_BASE):
                    log.warning(
                        "paw target of %s out of reach by %.1f mm (%d so far): moved to the nearest point",
                        name,
                        solution.error * 1000,
                        self.unreachable,
                    )
        for i, angle in self._resting:
            self.robot.joints[i].set(angle)

    def _point_head(self, head: HeadRequest) -> None:
        if self.playing is not None and any(self.playing.action.drives(i) for i in _HEAD):
            return
        if head.look_at is not None and not head.scan:
            # the body as the walk stands it, or as a special action's legs do (the stand's pose is pitched more)
            walk = self.walk
            pitch, height = (walk.pitch, walk.height) if self.playing is None else posture_from_legs(self.current)
            x, y, z = head.look_at
            aim = look_at(body_from_ground(pitch, (x, y, z - height)))
            self.robot.head.point(aim.tilt, aim.pan, aim.nod)
        else:
            self.robot.head.point(*self.head.angles(head, self.time - self._scan_shift))

    def _integrate_odometry(self) -> None:
        """Odometry from the executed walk through the calibration of walk.toml (odometry.py), then erratum 5's
        formula."""
        v = self.executed
        terms = frame_terms(v.forward, v.left, v.turn, self.stepping, robot.MOTION_FRAME)
        self.totals = self.totals + terms
        df, ds, dth = calibrated(terms, self.walk.params)
        x, y, th = self._pose
        mid = th + dth / 2  # the heading halfway through the frame
        x += df * math.cos(mid) - ds * math.sin(mid)
        y += df * math.sin(mid) + ds * math.cos(mid)
        th = wrap(th + dth)
        self._pose = (x, y, th)
        self._history.append((self.time + robot.MOTION_FRAME, self._pose))


_CHANGED = "\n"  # no action's name: the request changed while an action ran to its end


def _is_power(n: int, base: int) -> bool:
    """Whether n is 1, base, base^2, ... (logging that thins out as a count grows)."""
    if n < 1:
        return False
    while n % base == 0:
        n //= base
    return n == 1
