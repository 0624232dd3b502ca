"""PlannerTrial: a whole player (the Core with the multi-layer planner) on a simulated robot, for tests and benchmarks.

Everything the player runs in a game runs here: the camera, vision, My Environment, localization, the
planner and the motion engine, in lockstep simulated time, without a dock. The game state and the
player number come from a real (unstarted) Communication object, as with no GameController heard.
The simulator's truth is read only to judge the outcome (a goal, a save); the player never sees it.
"""

from __future__ import annotations

from player.communication import Communication
from player.planner.interface import Planner
from player.planner.params import PlannerParams
from player.planner.planner import MultiLayerPlanner
from protocol import field
from protocol.messages import GroundTruth, PlannerState
from sim.body import SimBody
from sim.config import SimConfig
from sim.harness import BodyOwner, Harness, Until
from station.player_controllers import CoreController

GOAL_LINE = field.FIELD_LENGTH / 2  # m
IN_GOAL = GOAL_LINE + field.BALL_RADIUS  # m: the whole ball past the goal line


def in_goal(truth: GroundTruth, side: float = 1.0) -> bool:
    """Whether the ball is wholly inside the goal at +x (side 1: the goal we attack) or -x (side -1: ours)."""
    x, y, _ = truth.ball
    return side * x > IN_GOAL and abs(y) < field.GOAL_WIDTH / 2 and side * x < GOAL_LINE + field.GOAL_DEPTH


def out_of_play(truth: GroundTruth) -> bool:
    """Whether the ball has left the field anywhere but through a goal mouth."""
    x, y, _ = truth.ball
    return abs(y) > field.FIELD_WIDTH / 2 + field.BALL_RADIUS or (abs(x) > IN_GOAL and abs(y) >= field.GOAL_WIDTH / 2)


class PlannerTrial(BodyOwner):
    """One simulated robot and its player; `run()` advances simulated time until a condition on the truth."""

    def __init__(
        self,
        robot: tuple[float, float, float],
        ball: tuple[float, float],
        *,
        ball_velocity: tuple[float, float] = (0.0, 0.0),
        seed: int = 0,
        camera: bool = True,
        number: int = 2,
        state: str = "PLAYING",
        params: PlannerParams | None = None,
        defend: str = field.YELLOW,
        planner: Planner | None = None,
    ) -> None:
        """Robot at `robot` (the simulator's field frame, m, m, rad), ball at `ball` rolling at `ball_velocity`
        (m/s); player `number` (1 goalie, 2 attacker, ... by planner.toml) in game state `state`, its team
        defending the goal `defend`; `planner` instead of MultiLayerPlanner(params) (a baseline: any
        player.planner.interface.Planner, with step, head and state)."""
        self.body = SimBody(SimConfig(seed=seed, camera=camera, start_pose=robot, ball=ball))
        if ball_velocity != (0.0, 0.0):
            self.body.place_ball(*ball, *ball_velocity)
        self.communication = Communication(1, number, default_state=state)  # never started: no sockets
        self.planner = planner if planner is not None else MultiLayerPlanner(params)
        player = CoreController(self.body, communication=self.communication, planner=self.planner, defend=defend)
        self.core = player.core
        self.harness = Harness(self.body, player, answer_last=True)

    @property
    def state(self) -> PlannerState | None:
        """The planner's state after the last frame (None before it, or for a planner that keeps none)."""
        return self.planner.state

    def run(self, seconds: float, until: Until | None = None) -> float | None:
        """Step the player for up to `seconds` s; the simulated time at which `until(truth)` first held, or None."""
        return self.harness.run(seconds, until=until).stopped
