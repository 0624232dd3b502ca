"""What the planner is given each camera frame: the game, the robot's own estimates, and who it is.

Only the robot's own estimates come in (the pose from localization, the ball and the goals from My
Environment) and its mates' words (their latest team messages, player/team.py); never the simulator's truth.
"""

from __future__ import annotations

from dataclasses import dataclass

from player.planner.team_view import MateState
from protocol import field
from protocol.messages import Environment, GameState, PoseEstimate


@dataclass(frozen=True)
class PlannerInputs:
    """The planner's input for one camera frame."""

    time: float  # s, the frame's time
    game: GameState  # from the GameController (or the player's default state)
    environment: Environment | None = None  # My Environment's objects, robot frame (ball with velocity)
    pose: PoseEstimate | None = None  # field frame of our team (+x towards the goal we attack)
    number: int = 2  # our player number (1 is the goalie)
    team: int = 0  # our team number
    defending: str = field.YELLOW  # the colour of the goal we defend (the other one is the target)
    mates: tuple[MateState, ...] = ()  # the team mates heard lately, by number (none: roles by number)
    #: Our last team message as the mates hold it, with its age (s since sent); None when they hold none: none
    #: sent yet, stale, or from before the change of ends or the kick-off (player/team.py's TeamChannel.own)
    told: MateState | None = None
    fallen: bool = False  # whether we lie on the ground (the motion engine's accelerometer)
    motion_action: str = ""  # the special action the motion engine plays now ("" if none: MotionManager.action)
