"""KickTrial: the planner's kick action on a simulated robot, from where the planner starts it (tests, benchmarks).

The planner kicks a ball it holds at the chest (after grab, align to goal or dribble). A trial puts the
robot on the field with the ball against its chest, walks it forward for a moment as a dribble does
(the walk is running and the ball pressed on when the kick begins), then hands over to the kick action
(player/planner/actions/kick_ball.py) with the player's own World Model and Basic Skills, and lets the
ball roll out. The whole player runs (My Environment, S-Loc, motion); its percepts come from the camera
and vision, or with `camera=False` from the simulator's sensor model (sim.percept_model). The truth is
read only to judge: how far the ball went and in which direction.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from player.motion.special_actions import SpecialAction
from player.planner.actions.action import Cause
from player.planner.actions.kick_ball import KickBall
from player.planner.basic_skills import BasicSkills, kick_spots
from player.planner.head_tracking import make_tracker
from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.world_model import BallMemory, WorldModel
from protocol import field
from protocol.angles import wrap
from protocol.messages import GroundTruth, HeadRequest, MotionRequest, PlannerState, SensorFrame
from sim.body import SimBody
from sim.config import SimConfig
from sim.harness import BodyOwner, Harness
from sim.percept_model import SimulatedPercepts, StandIn
from station.player_controllers import CoreController

AT_CHEST = 0.13  # m ahead of the body centre: where a held ball lies (its centre; the chest is 0.09 m ahead)
DRIBBLE_TIME = 1.0  # s of walking the ball forward before the kick action starts
AT_REST = 0.02  # m/s: the ball slower than this has stopped rolling
ROLL_TIME = 8.0  # s after the kick action starts: the ball is judged then at the latest
BALL_JITTER = 0.01  # m, the held ball's offset from the middle of the chest, either way (uniform)


@dataclasses.dataclass(frozen=True)
class KickStart:
    """Where a measured kick starts: the robot (field frame, m, m, rad), the ball's offset from the middle of its
    chest (m, robot frame) and the world's seed."""

    robot: tuple[float, float, float]
    ball_offset: tuple[float, float]
    seed: int


def kick_starts(rng: np.random.Generator, count: int, seed: int) -> list[KickStart]:
    """`count` starts drawn from `rng`: the robot in our half, roughly facing the far goal, the ball up to
    BALL_JITTER off the middle of its chest; start i's world has the seed `seed` * 1000 + i."""
    out = []
    for i in range(count):
        robot = (rng.uniform(-2.0, -0.5), rng.uniform(-0.8, 0.8), rng.uniform(-0.5, 0.5))
        offset = (rng.uniform(-BALL_JITTER, BALL_JITTER) / 2, rng.uniform(-BALL_JITTER, BALL_JITTER))
        out.append(KickStart(tuple(map(float, robot)), tuple(map(float, offset)), seed * 1000 + i))
    return out


@dataclasses.dataclass(frozen=True)
class KickOutcome:
    """One kick: the ball's travel (m) and its direction (rad, robot frame when the kick itself began: 0 ahead,
    CCW), the set-up's duration (s, from the action's start to the special action's), whether the robot stayed
    on its legs, the cause the action halted with, and `start`: the ball's field position and the robot's heading
    (m, m, rad, the truth) when the kick itself began (the set-up's end when no kick was played). Measured from the
    set-up's start instead, the direction would include the set-up's turn to the aim (up to 0.5 rad), and a kick
    model fitted from it (station/kick_model_tool.py) would be off by it. `played`: whether the kick was asked of
    the motion at all; False when the set-up gave up (cause TIMEOUT or HOLD_LIMIT) or had not ended by ROLL_TIME:
    then the ball's travel and direction are the set-up's, not the kick's, and no kick model may count them."""

    travel: float
    direction: float
    setup_time: float
    upright: bool
    cause: str
    start: tuple[float, float, float]
    played: bool


class _KickOnly:
    """A planner that dribbles for `dribble` s, then runs the kick action alone until it halts, then stands."""

    def __init__(self, params: PlannerParams, spots: Mapping[str, tuple[float, float]], dribble: float) -> None:
        self.params = params
        self.skills = BasicSkills(params, make_tracker(params.head_tracker), spots)
        self.action = KickBall(params)
        self.memory = BallMemory()
        self.dribble = dribble
        self.head = HeadRequest()
        self.state: PlannerState | None = None  # nothing for the planner monitor
        self.started: float | None = None  # s, when the kick action began
        self.cause: Cause | None = None

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        world = WorldModel.build(inputs, self.memory, self.params.ball_lost_time)
        if inputs.time < self.dribble:
            request = self.skills.walk(self.params.dribble_speed, 0.0, 0.0, self.skills.look(1.0, 0.0))
        elif self.cause is not None:
            request = self.skills.stand()
        else:
            if self.started is None:
                self.started = inputs.time
            step = self.action.step(world, self.skills)
            if isinstance(step, Cause):
                self.cause = step
                request = self.skills.stand()
            else:
                request = step
        self.head = request.head
        return request


class KickTrial(BodyOwner):
    """One robot with the ball at its chest; `run()` dribbles, kicks with the planner's action and judges."""

    def __init__(
        self,
        robot: tuple[float, float, float] = (-1.0, 0.0, 0.0),
        *,
        ball_offset: tuple[float, float] = (0.0, 0.0),
        seed: int = 0,
        camera: bool = False,
        params: PlannerParams | None = None,
        actions: Mapping[str, SpecialAction] | None = None,
        dribble: float = DRIBBLE_TIME,
    ) -> None:
        """Robot at `robot` (field frame, m, m, rad), the ball against its chest, moved by `ball_offset` (m, robot
        frame); `params` default to planner.toml; `actions` replace the shipped special actions of those names
        (their `ball` lines the kick spots); `camera`: vision on the camera image, else the sensor model."""
        x, y, th = robot
        bx, by = AT_CHEST + ball_offset[0], ball_offset[1]
        ball = (x + bx * math.cos(th) - by * math.sin(th), y + bx * math.sin(th) + by * math.cos(th))
        self.body = SimBody(SimConfig(seed=seed, camera=camera, start_pose=robot, ball=ball))
        self.params = params if params is not None else PlannerParams.load()
        spots = kick_spots()
        for name, action in (actions or {}).items():
            spots.pop(name, None)
            if action.ball is not None:
                spots[name] = action.ball
        self.planner = _KickOnly(self.params, spots, self.body.time + dribble)
        player = CoreController(self.body, planner=self.planner)
        self.core = player.core
        self.core.motion.actions.update(actions or {})
        if not camera:
            self.core.percept_stand_in = StandIn(self.body, SimulatedPercepts(seed=seed))
        self.harness = Harness(self.body, player, on_frame=self._note_start, answer_last=True)
        self._start: tuple[float, float, float] | None = None  # (ball x, y, robot heading) when the kick began

    def _note_start(self, frame: SensorFrame, truth: GroundTruth) -> None:
        """Note the truth when the kick itself begins (the motion reports it playing, or the kick action gave up on
        it: KickBall.kicked), or when the action halts without a kick (the set-up's TIMEOUT or HOLD_LIMIT)."""
        planner = self.planner
        if self._start is None and (planner.action.kicked is not None or planner.cause is not None):
            self._start = (truth.ball[0], truth.ball[1], truth.robot.theta)

    def _over(self, truth: GroundTruth) -> bool:
        """The kick is judged: the ball at rest after the action halted, ROLL_TIME up, or the ball gone."""
        planner = self.planner
        if planner.started is not None and truth.time >= planner.started + ROLL_TIME:
            return True
        if self._start is not None and planner.cause is not None and math.hypot(*truth.ball_velocity[:2]) < AT_REST:
            return True
        return abs(truth.ball[0]) > field.FIELD_LENGTH / 2 + field.GOAL_DEPTH  # into a goal or off the field's end

    def run(self) -> KickOutcome:
        """Dribble, kick, and wait for the ball to stop (or ROLL_TIME); the outcome by the simulator's truth."""
        planner = self.planner
        stayed = not self.harness.run(until=self._over).fell
        start = self._start
        assert start is not None and planner.started is not None
        truth = self.harness.truth()
        dx, dy = truth.ball[0] - start[0], truth.ball[1] - start[1]
        kicked = planner.action.kicked
        setup = (kicked if kicked is not None else truth.time) - planner.started
        cause = planner.cause.value if planner.cause is not None else ""
        direction = wrap(math.atan2(dy, dx) - start[2])
        return KickOutcome(math.hypot(dx, dy), direction, setup, stayed, cause, start, played=kicked is not None)
