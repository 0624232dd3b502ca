"""Getting up on the simulated robot: from its back and from either side, within the 10 s the rules allow (issue 15).

The robot is dropped lying (the simulator's placement with a roll), and the player's MotionManager alone drives
it: its fall detector reads the accelerometer, picks the get-up of the way it lies (get_up_back rolls it onto a
side, whose get-up follows), and the truth (sim.falls) says when it stands again.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from player.motion.manager import GET_UP_BACK, GET_UP_LEFT, GET_UP_RIGHT, MotionManager
from protocol.messages import MotionRequest, SensorFrame
from protocol.posture import stand_pose
from sim.falls import fallen
from station.motion_run import MotionRun

pytestmark = pytest.mark.timeout(300)

RULES_TIME = 10.0  # s: a fallen robot not up within this is picked up (RULES-2006.md)
STEP = 0.25  # s between looks at the truth
UP_FOR = 1.0  # s: standing this long counts as up
SEEDS = (0, 1)
BACK = math.pi  # rad of roll: lying on the back
LYING = {"back": BACK, "left side": -math.pi / 2, "right side": math.pi / 2}


def time_to_stand(r: MotionRun, roll: float, yaw: float, limit: float = RULES_TIME) -> tuple[float | None, list[str]]:
    """Drop the robot lying with `roll` (rad) at heading `yaw` (rad); the time (s) from the drop until it stood for
    good (UP_FOR s), or None if not within `limit`; and the get-ups played, in order."""
    r.place(0.0, 0.0, yaw, roll=roll)
    played: list[str] = []

    def note(frame, truth) -> None:
        playing = r.motion.playing
        if playing is not None and playing.fall and (not played or played[-1] != playing.action.name):
            played.append(playing.action.name)

    r.harness.on_frame = note
    t, up_since = 0.0, None
    try:
        while t < limit + UP_FOR:
            r.run(STEP)
            t += STEP
            if fallen(r.truth()):
                up_since = None
            elif up_since is None:
                up_since = t
            if up_since is not None and t - up_since >= UP_FOR:
                return (up_since if up_since <= limit else None), played
    finally:
        r.harness.on_frame = None
    return None, played


@pytest.fixture(scope="module", params=SEEDS, ids=[f"seed {s}" for s in SEEDS])
def run(request):
    with MotionRun(seed=request.param) as r:
        yield r


@pytest.mark.parametrize("yaw", [0.0, 1.3, 2.5])
def test_the_robot_gets_up_from_its_back_within_the_rules_time(run: MotionRun, yaw: float) -> None:
    took, played = time_to_stand(run, BACK, yaw)
    assert played and played[0] == GET_UP_BACK, f"the accelerometer saw the back: {played}"
    assert took is not None, f"still down after {RULES_TIME} s; get-ups played: {played}"


@pytest.mark.parametrize("side", ["left side", "right side"])
def test_the_robot_gets_up_from_either_side_within_the_rules_time(run: MotionRun, side: str) -> None:
    took, played = time_to_stand(run, LYING[side], 0.7)
    assert played and played[0] in (GET_UP_LEFT, GET_UP_RIGHT), played  # dropped, it may roll over
    assert took is not None, f"still down after {RULES_TIME} s; get-ups played: {played}"


@pytest.mark.parametrize(
    "accel, action",
    [((0.0, -9.8, 0.5), GET_UP_LEFT), ((0.0, 9.8, 0.5), GET_UP_RIGHT), ((2.0, 1.0, -9.5), GET_UP_BACK)],
    ids=["left side", "right side", "back"],
)
def test_the_accelerometer_picks_the_get_up_of_the_way_the_robot_lies(accel, action) -> None:
    manager = MotionManager()
    manager.sync(0.0, stand_pose())
    t = 0.0
    while t < 1.0:
        manager.observe(SensorFrame(t, 0, None, stand_pose(), np.array(accel, dtype=np.float32)))
        t += 1 / 30
        manager.step(MotionRequest(0.1), t)
    assert manager.playing is not None and manager.playing.fall and manager.playing.action.name == action
