"""The motion manager's hand-overs around kicks and get-ups, as pure logic: the MotionManager alone, fed readings.

A kick asked while walking starts once the walk has stopped, so the planner's kick_ball times the kick from when
the motion reports it playing; a stand cut in from a moving walk is that walk; a get-up hands the walk back at
rest; a robot on its back without get_up_back takes a side's get-up; the mirrored retry from the back alternates
until the robot has stood; the test controller's start forgets all of it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from player.motion.manager import FALL_TIME, GET_UP_BACK, GET_UP_LEFT, GET_UP_RIGHT, MotionManager
from player.planner.actions.action import Cause
from player.planner.actions.kick_ball import KickBall
from player.planner.basic_skills import BasicSkills
from player.planner.params import PlannerParams
from player.planner.world_model import Ball, WorldModel
from protocol.messages import GameState, HeadRequest, MotionRequest, SensorFrame
from protocol.posture import stand_pose
from station.player_controllers import MotionController

FRAME = 1 / 30  # s, a camera frame
UPRIGHT = (0.0, 0.0, 9.81)  # m/s^2, the accelerometer standing
ON_BACK = (2.0, 1.0, -9.5)  # m/s^2, lying on the back (a little to the right)
ON_LEFT = (0.0, -9.8, 0.5)  # m/s^2, lying on the left side
WALK = MotionRequest(0.25, 0.0, 0.0, HeadRequest(), special_action="")
KICK = "kick_forward"


def frame(manager: MotionManager, request: MotionRequest, accel: tuple[float, float, float] = UPRIGHT) -> None:
    """One camera frame: observe `accel` (m/s^2), then the motion frames up to the next camera frame."""
    t = manager.time
    manager.observe(SensorFrame(t, 0, None, stand_pose(), np.array(accel, dtype=np.float32)))
    manager.step(request, t + FRAME)


def run(manager: MotionManager, seconds: float, request: MotionRequest, accel=UPRIGHT) -> None:
    """Camera frames for `seconds` s."""
    end = manager.time + seconds
    while manager.time < end - 1e-9:
        frame(manager, request, accel)


def walking(actions=None) -> MotionManager:
    """A manager walking forward at 0.25 m/s for 1 s."""
    manager = MotionManager(actions=actions)
    manager.sync(0.0, stand_pose())
    run(manager, 1.0, WALK)
    assert not manager.walk.standing
    return manager


@pytest.mark.parametrize("duration", [0.3, 1.0])
def test_kick_ball_times_the_kick_from_its_start_after_the_walk_stops(duration: float) -> None:
    """kick_duration below the wait for the walk to stop (~0.48 s) plus the kick: before, the kick was never played
    (0.3 s) or kick_ball halted, missed, while it still ran (1.0 s)."""
    params = replace(PlannerParams(), kick_action=KICK, kick_duration=duration)
    kick, skills = KickBall(params), BasicSkills(params, spots={})  # no spot: kicked from where the ball lies
    ball = Ball(0.2, 0.0, (0.0, 0.0), 0.0)  # seen at the chest: after the kick it counts as missed
    manager = walking()
    played, cause = [], None
    while cause is None and manager.time < 10.0:
        world = WorldModel(manager.time, GameState("PLAYING"), 2, 0, None, ball, ball, None, None, (), manager.action)
        step = kick.step(world, skills)
        if isinstance(step, Cause):
            cause = step
        else:
            frame(manager, step)
            played.append(manager.action)
    assert KICK in played, "the kick was played"
    assert cause is Cause.FAILED and manager.action == "", f"halted ({cause}) once the kick was over, not before"


def test_a_stand_from_a_moving_walk_does_not_let_a_kick_skip_the_stop() -> None:
    manager = walking()
    frame(manager, MotionRequest(head=HeadRequest(), special_action="stand"))
    frame(manager, MotionRequest(head=HeadRequest(), special_action=KICK))
    assert manager.action != KICK, "not from the moving pose the stand began at"
    run(manager, 0.6, MotionRequest(head=HeadRequest(), special_action=KICK))
    assert manager.action == KICK and manager.walk.standing, "once the walk has stopped"


def get_ups(manager: MotionManager, seconds: float, accel, between=None) -> list[str]:
    """The get-ups started over `seconds` s of `accel` readings (walk asked); `between`, if given, is read once at
    the second frame of each get-up (the body passing upright as it rolls)."""
    started: list[str] = []
    last, since = None, 0
    end = manager.time + seconds
    while manager.time < end:
        playing = manager.playing
        if playing is not None and playing.fall and playing is not last:
            started.append(playing.action.name)
            last, since = playing, 0
        since += 1
        frame(manager, WALK, between if between is not None and since == 2 else accel)
    return started


def test_the_walk_starts_from_rest_after_a_get_up() -> None:
    manager = walking()
    run(manager, FALL_TIME + 2 * FRAME, WALK, ON_LEFT)
    get_up = manager.playing
    assert get_up is not None and get_up.fall and get_up.action.name == GET_UP_LEFT
    while manager.playing is get_up:
        frame(manager, WALK)
    assert manager.executed.forward < 0.05, f"the walk went on at {manager.executed.forward:.2f} m/s after the get-up"


@pytest.mark.parametrize("accel, side", [(ON_BACK, GET_UP_RIGHT), ((2.0, -1.0, -9.5), GET_UP_LEFT)])
def test_on_the_back_without_get_up_back_a_side_get_up_is_played(accel, side: str) -> None:
    actions = {n: a for n, a in MotionManager().actions.items() if n != GET_UP_BACK}
    manager = walking(actions)
    assert get_ups(manager, 1.0, accel)[:1] == [side]


def test_the_get_up_from_the_back_alternates_its_mirror_until_the_robot_has_stood() -> None:
    manager = walking()
    tries = 3 * (manager.actions[GET_UP_BACK].duration + FALL_TIME + 0.2)
    mirrored = f"{GET_UP_BACK}_mirrored"
    assert get_ups(manager, tries, ON_BACK, between=UPRIGHT)[:3] == [GET_UP_BACK, mirrored, GET_UP_BACK]
    run(manager, FALL_TIME + FRAME, WALK)  # stood
    assert get_ups(manager, 1.0, ON_BACK)[:1] == [GET_UP_BACK], "afresh after standing"


def test_the_controller_start_forgets_the_get_ups_and_the_walk() -> None:
    controller = MotionController(request=WALK)
    motion = controller.motion
    motion.sync(0.0, stand_pose())
    run(motion, 1.0, WALK)
    assert get_ups(motion, FALL_TIME + 0.2, ON_BACK) == [GET_UP_BACK]
    run(motion, 0.1, WALK, ON_BACK)
    controller.start(SensorFrame(motion.time, 0, None, stand_pose(), np.array(UPRIGHT, dtype=np.float32)))
    assert motion.playing is None and motion.walk.standing and not motion.fallen
    assert get_ups(motion, FALL_TIME + 0.2, ON_BACK) == [GET_UP_BACK], "the first try from the back again"
