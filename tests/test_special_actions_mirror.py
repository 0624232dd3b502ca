"""special_actions.mirrored: an action's mirror image (left and right swapped)."""

from __future__ import annotations

import numpy as np

from player.motion.special_actions import load_actions, mirrored
from protocol import robot
from protocol.posture import stand_pose


def test_the_mirror_of_the_right_side_get_up_is_the_left_side_get_up():
    """get_up_left.txt was written as get_up_right.txt's mirror image: the same angles at every moment."""
    actions = load_actions()
    left, mirror = actions["get_up_left"], mirrored(actions["get_up_right"])
    assert mirror.name == "get_up_right_mirrored" and mirror.duration == left.duration
    start = stand_pose().astype(np.float64)
    for t in np.linspace(0.0, left.duration, 23):
        ours = dict(zip(left.joints, left.angles(t, start)))
        theirs = dict(zip(mirror.joints, mirror.angles(t, start)))
        assert ours.keys() == theirs.keys()
        assert np.allclose([ours[j] for j in ours], [theirs[j] for j in ours], atol=1e-9), t


def test_mirroring_twice_gives_the_action_back_and_the_ball_spot_changes_side():
    kick = load_actions()["kick_forward"]
    twice = mirrored(mirrored(kick))
    assert twice.joints == kick.joints and twice.keyframes == kick.keyframes
    once = mirrored(kick)
    assert once.ball == (kick.ball[0], -kick.ball[1])
    rf, lf = robot.JOINT_INDEX["rf_rotator"], robot.JOINT_INDEX["lf_rotator"]
    assert once.joints[kick.joints.index(rf)] == lf, "the right front leg's column drives the left front leg"
