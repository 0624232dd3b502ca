"""The planner's picture of the moment: where the ball and the goals are, from the robot's own estimates.

Built once per frame from PlannerInputs (and the planner's memory of where the ball was last seen),
so that every layer below reads the same geometry: positions in the robot frame (x forward, y left)
and, with a pose estimate, in our field frame (+x towards the goal we attack). When our own ball is lost,
the mates' (the team ball, player/planner/team_view.py) stands in for it, marked `shared`: the robot turns its head and
walks to it, but never takes it for one it sees (it is not `fresh`), and near it leaves the ball to its own eyes.
The robots My Environment remembers are obstacles, told apart by uniform: our mates' colour is ours (the
GameController's colour for our team, OUR_COLOUR before a packet says), the others are opponents.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.localization.seen_robots import ROBOT
from player.planner.inputs import PlannerInputs
from player.planner.team_view import TeamBall
from protocol import field
from protocol.messages import EnvironmentObject, GameState, PoseEstimate

OPPONENT_GOAL = (field.FIELD_LENGTH / 2, 0.0)  # m, field frame: the goal we attack
OWN_GOAL = (-field.FIELD_LENGTH / 2, 0.0)  # m, field frame
FRESH = 0.3  # s: a ball seen this recently is taken as seen now
OUR_COLOUR = "red"  # our uniform when the planner is told none (player.vision.robots' team colours)
NOW = 0.02  # s: less than a camera frame


@dataclass(frozen=True)
class Ball:
    """The ball in the robot frame (m, m/s), how old the estimate is, and where it is on the field if known."""

    x: float
    y: float
    velocity: tuple[float, float]  # m/s, robot frame
    age: float  # s since it was last seen (0: seen this frame)
    field_position: tuple[float, float] | None = None  # m, our field frame (needs a pose)
    shared: bool = False  # the mates' ball (the team ball), not one we see or remember

    @property
    def distance(self) -> float:
        return math.hypot(self.x, self.y)

    @property
    def seen_now(self) -> bool:
        """Seen in this frame (My Environment's newest record is this frame's percept)."""
        return self.age < NOW and not self.shared

    @property
    def fresh(self) -> bool:
        """Seen by us within the last FRESH s (not only remembered, nor only told by the mates)."""
        return self.age <= FRESH and not self.shared

    @property
    def bearing(self) -> float:
        return math.atan2(self.y, self.x)


@dataclass(frozen=True)
class SeenRobot:
    """A robot My Environment remembers, robot frame (m): a mate (our uniform) or an opponent."""

    x: float
    y: float
    colour: str  # its uniform, "red" or "blue"
    mate: bool  # wears our colour
    age: float  # s since it was last seen
    confidence: float  # 0..1

    @property
    def distance(self) -> float:
        return math.hypot(self.x, self.y)


def seen_robots(objects: tuple[EnvironmentObject, ...], colour: str) -> tuple[SeenRobot, ...]:
    """The robots among My Environment's objects, mates being those in `colour`, nearest first."""
    robots = []
    for o in objects:
        if o.kind == ROBOT:
            x, y = o.distance * math.cos(o.bearing), o.distance * math.sin(o.bearing)
            robots.append(SeenRobot(x, y, o.name, o.name == colour, o.age, o.confidence))
    return tuple(sorted(robots, key=lambda r: r.distance))


@dataclass
class BallMemory:
    """Where the ball was last seen (field frame if the pose was known, else robot frame) and when."""

    time: float | None = None
    robot: tuple[float, float] = (0.0, 0.0)  # m, robot frame when seen
    field_position: tuple[float, float] | None = None  # m

    def remember(self, time: float, ball: Ball) -> None:
        self.time, self.robot, self.field_position = time, (ball.x, ball.y), ball.field_position

    def reset(self) -> None:
        self.time, self.field_position = None, None


@dataclass(frozen=True)
class WorldModel:
    """One frame's view for roles, actions and skills."""

    time: float  # s
    game: GameState
    number: int
    team: int
    pose: PoseEstimate | None  # field frame
    ball: Ball | None  # seen recently enough to act on, else None
    last_ball: Ball | None  # the last sighting, however old (for searching where it went)
    target_goal: tuple[float, float] | None  # m, robot frame: the goal we attack (centre of its mouth)
    own_goal: tuple[float, float] | None  # m, robot frame
    robots: tuple[SeenRobot, ...] = ()  # obstacles: mates and opponents remembered, nearest first
    motion_action: str = ""  # the special action the motion engine plays now (PlannerInputs.motion_action)

    @property
    def kicking(self) -> bool:
        """Whether our team has the kick-off."""
        return self.game.kicking_team == self.game.team

    def to_robot(self, x: float, y: float) -> tuple[float, float] | None:
        """A field point in the robot frame (None without a pose)."""
        pose = self.pose
        if pose is None:
            return None
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        dx, dy = x - pose.x, y - pose.y
        return c * dx + s * dy, -s * dx + c * dy

    def to_field(self, x: float, y: float) -> tuple[float, float] | None:
        """A robot-frame point in the field frame (None without a pose)."""
        pose = self.pose
        if pose is None:
            return None
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        return pose.x + c * x - s * y, pose.y + s * x + c * y

    def goal_bearing(self) -> float | None:
        """rad, CCW from forward: the direction of the goal we attack, if known."""
        goal = self.target_goal
        return None if goal is None else math.atan2(goal[1], goal[0])

    @staticmethod
    def build(
        inputs: PlannerInputs,
        memory: BallMemory,
        lost_after: float,
        team_ball: TeamBall | None = None,
        team_ball_near: float = 0.0,
        colour: str | None = None,
    ) -> WorldModel:
        """The view of `inputs`; updates `memory` with this frame's ball (a ball older than `lost_after` s is lost,
        and then `team_ball` stands in for it, unless it lies within `team_ball_near` m of us: see _shared).
        `colour` is our uniform (robots in it are mates): the GameController's for our team unless given."""
        colour = colour or inputs.game.colour or OUR_COLOUR
        pose = inputs.pose
        objects = inputs.environment.objects if inputs.environment is not None else ()
        base = WorldModel(inputs.time, inputs.game, inputs.number, inputs.team, pose, None, None, None, None)
        seen = _find(objects, "ball", "ball")
        ball = None
        if seen is not None:
            x, y = seen.distance * math.cos(seen.bearing), seen.distance * math.sin(seen.bearing)
            ball = Ball(x, y, seen.velocity or (0.0, 0.0), seen.age, base.to_field(x, y))
            memory.remember(inputs.time - seen.age, ball)
        last = ball if ball is not None else _recall(base, memory)
        if ball is None and last is not None and last.age <= lost_after:
            ball = last
        if ball is None:
            ball = _shared(base, team_ball, team_ball_near)
            if ball is not None and (last is None or last.age > ball.age):
                last = ball  # a search turns towards where the mates saw it
        return WorldModel(
            inputs.time,
            inputs.game,
            inputs.number,
            inputs.team,
            pose,
            ball,
            last,
            _goal(base, objects, field.other_goal(inputs.defending), OPPONENT_GOAL),
            _goal(base, objects, inputs.defending, OWN_GOAL),
            seen_robots(objects, colour),
            inputs.motion_action,
        )


def _find(objects: tuple[EnvironmentObject, ...], kind: str, name: str) -> EnvironmentObject | None:
    return next((o for o in objects if o.kind == kind and o.name == name), None)


def _recall(base: WorldModel, memory: BallMemory) -> Ball | None:
    """The remembered ball, in today's robot frame if the pose allows, else where it was in the robot frame."""
    if memory.time is None:
        return None
    age = base.time - memory.time
    if memory.field_position is not None and base.pose is not None:
        here = base.to_robot(*memory.field_position)
        assert here is not None
        return Ball(here[0], here[1], (0.0, 0.0), age, memory.field_position)
    return Ball(memory.robot[0], memory.robot[1], (0.0, 0.0), age, None)


def _shared(base: WorldModel, team_ball: TeamBall | None, near: float) -> Ball | None:
    """The team ball in the robot frame (needs our pose), None within `near` m of us: there our own eyes must find
    it, or it has gone (a grab on a ball nobody sees would close on nothing)."""
    if team_ball is None:
        return None
    here = base.to_robot(team_ball.x, team_ball.y)
    if here is None or math.hypot(*here) < near:
        return None
    return Ball(here[0], here[1], (0.0, 0.0), team_ball.age, (team_ball.x, team_ball.y), shared=True)


def _goal(
    base: WorldModel, objects: tuple[EnvironmentObject, ...], colour: str, where: tuple[float, float]
) -> tuple[float, float] | None:
    """A goal in the robot frame: as My Environment sees it if it does, else from the pose estimate."""
    seen = _find(objects, "goal", colour)
    if seen is not None:
        return seen.distance * math.cos(seen.bearing), seen.distance * math.sin(seen.bearing)
    return base.to_robot(*where)
