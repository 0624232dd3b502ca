"""The new-goal challenge's parts: the world's new goal (sim/world.py's frame: the ball goes through), vision's
reading of it (player/vision/landmarks.py: found as a goal from the front, a post alone not taken for one), and
the challenge's referee (station/match/new_goal_referee.py) on staged frames."""

from __future__ import annotations

import math

import pytest

from player.planner.inputs import PlannerInputs
from player.planner.new_goal_planner import NEW_GOAL_ALIGN, NewGoalPlanner
from player.vision.colour_table import load_colour_table
from player.vision.vision import Vision
from protocol import field
from protocol.messages import GameState, Percept, Pose2D, PoseEstimate, RobotTruth, WorldTruth
from sim.arena import Arena, ArenaConfig, ArenaConfigError, RobotId
from station.match.new_goal_referee import NewGoalReferee

pytestmark = pytest.mark.timeout(300)
RED = RobotId("red", 1)
GOAL_X = field.FIELD_LENGTH / 2  # m, the sky-blue goal line


def roll_into_goal(new_goal: str) -> float:
    """The farthest x (m) a ball rolled straight at the sky-blue goal's middle reaches within 3 s."""
    arena = Arena(ArenaConfig(red=1, blue=0, camera=False, new_goal=new_goal))
    try:
        arena.place_robot(RED, -1.0, 0.0, 0.0)
        arena.place_ball(GOAL_X - 0.5, 0.05, 1.5, 0.0)
        farthest = -math.inf
        for _ in range(90):
            arena.advance()
            farthest = max(farthest, arena.truth().ball[0])
        return farthest
    finally:
        arena.close()


def test_the_ball_goes_through_the_new_goal_and_not_through_a_goal() -> None:
    assert roll_into_goal("skyblue") > GOAL_X + field.GOAL_DEPTH + 0.1, "through the frame, nothing behind"
    assert roll_into_goal("") < GOAL_X + field.GOAL_DEPTH, "the normal goal's back wall stops it"


def test_the_new_goal_needs_the_cameras_drawn_in_process() -> None:
    with pytest.raises(ArenaConfigError, match="new_goal"):
        ArenaConfig(new_goal="skyblue", render_workers=1)
    with pytest.raises(ArenaConfigError, match="new_goal"):
        ArenaConfig(new_goal="green")


def goal_seen(new_goal: str, robot: tuple[float, float, float]) -> Percept | None:
    """The sky-blue goal as vision perceives it from `robot` (field frame), after the robot has stood for 0.5 s."""
    arena = Arena(ArenaConfig(red=1, blue=0, new_goal=new_goal))
    try:
        arena.place_robot(RED, *robot)
        arena.place_ball(-1.0, 1.0)
        for _ in range(15):
            arena.advance()
        result = Vision(load_colour_table()).process(arena.sense(RED))
    finally:
        arena.close()
    return next((o for o in result.percepts.objects if o.kind == "goal" and o.name == field.SKYBLUE), None)


def test_vision_finds_the_new_goal_as_it_finds_a_goal_with_less_belief() -> None:
    robot = (1.2, 0.0, 0.0)
    frame, goal = goal_seen("skyblue", robot), goal_seen("", robot)
    assert frame is not None and goal is not None
    assert abs(frame.distance - goal.distance) < 0.1 and abs(frame.bearing - goal.bearing) < math.radians(3)
    assert frame.confidence < goal.confidence, "an empty middle fills less of its box"


def test_a_post_of_the_new_goal_alone_is_not_taken_for_the_goal() -> None:
    """Near the goal and to its right, only the right post (and the bar running off the image) is in view: its
    foot would put the goal's middle 30 degrees off (the normal goal there reads within a few degrees)."""
    robot = (1.9, -0.3, 0.1)
    frame = goal_seen("skyblue", robot)
    truth = math.atan2(-robot[1], GOAL_X - robot[0]) - robot[2]
    assert frame is None or abs(frame.bearing - truth) < math.radians(15), frame
    assert goal_seen("", robot) is not None


def test_the_referee_counts_goals_through_the_frame_and_collisions_once_each() -> None:
    referee = NewGoalReferee(("red", 2), (0.8, 0.3), GOAL_X)
    static = RobotTruth("blue", 1, Pose2D(1.7, 0.45, 1.0), 0.1, 0.0, 0.0, False)

    def frame(t: float, ball: tuple[float, float], me: tuple[float, float]) -> tuple[float, float] | None:
        attacker = RobotTruth("red", 2, Pose2D(*me, 0.0), 0.1, 0.0, 0.0, False)
        return referee.judge(WorldTruth(t, int(t * 30), (attacker, static), (*ball, 0.04), (0.0, 0.0, 0.0)))

    assert frame(1.0, (2.6, 0.1), (0.0, 0.0)) is None
    assert frame(1.1, (2.72, 0.1), (0.0, 0.0)) == (0.8, 0.3), "through the frame: a goal, the ball put back"
    assert frame(1.2, (2.74, 0.1), (0.0, 0.0)) is None, "a frame before the ball is back: not a second goal"
    assert frame(1.9, (2.6, 0.5), (0.0, 0.0)) is None
    assert frame(2.0, (2.8, 0.5), (0.0, 0.0)) == (0.8, 0.3), "beside the post: out, not a goal"
    for t, me in ((3.0, (1.5, 0.45)), (3.1, (1.55, 0.45)), (3.2, (1.5, 0.45)), (4.0, (1.0, 0.45)), (5.0, (1.5, 0.4))):
        frame(t, (0.0, 0.0), me)
    summary = referee.summary()
    assert summary["goals"] == 1 and summary["goal_times"] == [1.1] and summary["balls_out"] == 1
    assert summary["collisions"] == 2, "one contact held over three frames, then a second one"


def test_the_new_goal_planner_plays_the_attacker_with_a_finer_aim_whatever_its_number() -> None:
    planner = NewGoalPlanner()
    pose = PoseEstimate(0.0, 0.3, 0.0, 0.0, 0.9, "sloc")
    planner.step(PlannerInputs(1.0, GameState("PLAYING"), None, pose, number=3))
    assert planner.role is not None and planner.role.name == "attacker"
    assert planner.params.align_tolerance == NEW_GOAL_ALIGN < 0.15
