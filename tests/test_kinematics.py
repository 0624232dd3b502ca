"""Leg and head kinematics against the simulator's own geometry (PyBullet), and IK/FK round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from player.motion.head_kinematics import aim_error, camera_pose, look_at
from player.motion.kinematics import (
    ReachCount,
    _analytic,
    forward,
    inverse,
    leg_geometry,
    posture_from_legs,
    reach_shell,
)
from protocol import robot
from protocol.posture import stand_body_pose, stand_pose
from sim.body import SimBody
from sim.camera import Camera
from sim.config import SimConfig
from tests.ik_baseline import analytic_python, nearest_reachable_descent

LEGS = st.sampled_from(robot.LEGS)


def angles_within(leg: str) -> st.SearchStrategy[tuple[float, float, float]]:
    g = leg_geometry(leg)
    return st.tuples(*(st.floats(lo, hi) for lo, hi in zip(g.lower_limits, g.upper_limits)))


@pytest.fixture(scope="module")
def sim():
    with SimBody(SimConfig(camera=False)) as body:
        yield body


def test_forward_kinematics_is_the_simulated_leg(sim):
    """FK of random joint angles puts the paw where PyBullet's URDF model has it (knee offset included)."""
    c, rb = sim.client, sim.robot
    names = {c.getJointInfo(rb.body, i)[1].decode(): i for i in range(c.getNumJoints(rb.body))}
    rng = np.random.default_rng(3)
    for _ in range(10):
        wanted = {}
        for leg in robot.LEGS:
            g = leg_geometry(leg)
            wanted[leg] = tuple(rng.uniform(lo, hi) for lo, hi in zip(g.lower_limits, g.upper_limits))
            for joint, angle in zip(robot.LEG_JOINTS, wanted[leg]):
                c.resetJointState(rb.body, names[f"{leg}_{joint}"], angle)
        position, rotation = rb.base_pose()
        for leg in robot.LEGS:
            g = leg_geometry(leg)
            state = c.getLinkState(rb.body, names[f"{leg}_knee"], computeForwardKinematics=True)
            shin = np.array(c.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            paw = np.array(state[4]) + shin @ np.array([0.0, 0.0, -g.lower])
            in_body = rotation.T @ (paw - position) - np.array(g.shoulder)
            assert np.allclose(in_body, forward(g, wanted[leg]), atol=1e-6), leg
    sim.place_robot(-1.0, 0.0, 0.0)


@settings(max_examples=400, deadline=None)
@given(data=st.data(), leg=LEGS)
def test_inverse_then_forward_round_trip_over_the_workspace(data, leg):
    g = leg_geometry(leg)
    angles = data.draw(angles_within(leg))
    point = forward(g, angles)
    solution = inverse(g, point)
    assert not solution.clamped
    assert math.dist(forward(g, solution.angles), point) < 1e-4  # 0.1 mm
    assert all(lo - 1e-9 <= a <= hi + 1e-9 for a, lo, hi in zip(solution.angles, g.lower_limits, g.upper_limits))


@settings(max_examples=150, deadline=None)
@given(leg=LEGS, target=st.tuples(*(st.floats(-0.25, 0.25) for _ in range(3))))
def test_an_unreachable_target_goes_to_the_nearest_reachable_point(leg, target):
    g = leg_geometry(leg)
    solution = inverse(g, target)
    assert all(math.isfinite(a) for a in solution.angles)
    assert all(lo - 1e-9 <= a <= hi + 1e-9 for a, lo, hi in zip(solution.angles, g.lower_limits, g.upper_limits))
    assert math.dist(forward(g, solution.angles), solution.reached) < 1e-9
    assert solution.clamped == (solution.error > 1e-6)
    # No point of a dense sample of the workspace is nearer than the one chosen (1 mm of slack).
    nearest = min(math.dist(p, target) for p in _workspace(leg))
    assert solution.error <= nearest + 1e-3


@settings(max_examples=150, deadline=None)
@given(leg=LEGS, target=st.tuples(*(st.floats(-0.2, 0.2) for _ in range(3))), hinted=st.booleans())
def test_the_nearest_reachable_point_is_no_farther_than_the_old_search_finds(leg, target, hinted):
    """The shell clamp and the compiled search against the Python lstsq descent they replaced (with and
    without a hint, as a walking leg gives one): reachable, and as near as the old one's point within 0.01 mm."""
    g = leg_geometry(leg)
    hint = inverse(g, (0.0, 0.03, -0.11)).angles if hinted else None
    solution = inverse(g, target, hint)
    assert all(lo - 1e-9 <= a <= hi + 1e-9 for a, lo, hi in zip(solution.angles, g.lower_limits, g.upper_limits))
    assert not inverse(g, solution.reached).clamped, "the point given as reached is reachable"
    old = math.dist(forward(g, nearest_reachable_descent(g, target, hint)), target)
    assert solution.error <= old + 1e-5


@settings(max_examples=200, deadline=None)
@given(
    leg=LEGS,
    target=st.tuples(*(st.floats(-0.22, 0.22) for _ in range(3))),
    hint=st.tuples(*(st.floats(-3.5, 3.5) for _ in range(3))),
)
@example(leg="lh", target=(0.0018, 0.0029, 0.1737), hint=(1.271, 1.147, 1.264))  # was 0.118 m farther
@example(leg="lf", target=(-0.006, -0.0114, 0.1487), hint=(0.188, 1.085, 0.456))  # straight knee, 0.111 m
def test_with_any_hint_the_point_is_reachable_and_no_farther_than_without(leg, target, hint):
    """A hint (here any angles, in range or not) adds a start to the search: the point found is reachable, the
    angles within their ranges, and the target no farther than without a hint; in reach, the hint changes nothing."""
    g = leg_geometry(leg)
    free, hinted = inverse(g, target), inverse(g, target, hint)
    assert all(lo - 1e-9 <= a <= hi + 1e-9 for a, lo, hi in zip(hinted.angles, g.lower_limits, g.upper_limits))
    assert math.dist(forward(g, hinted.angles), hinted.reached) < 1e-9
    assert not inverse(g, hinted.reached).clamped, "the point given as reached is reachable"
    assert hinted.error <= free.error + 1e-9
    if not free.clamped:
        assert hinted.angles == free.angles


def test_a_hint_that_is_not_a_number_is_refused():
    with pytest.raises(ValueError, match="hint"):
        inverse(leg_geometry("lf"), (0.0, 0.0, 0.2), (0.0, math.inf, 0.0))


@settings(max_examples=100, deadline=None)
@given(data=st.data(), leg=LEGS, scale=st.floats(0.3, 2.0))
def test_a_target_beyond_the_shell_goes_to_its_radial_projection_when_that_is_reachable(data, leg, scale):
    """Too near or too far, but in a reachable direction: the nearest point is exactly on the shell, radially."""
    g = leg_geometry(leg)
    point = np.array(forward(g, data.draw(angles_within(leg))))
    near, far = reach_shell(g)
    target = tuple(point * scale)
    solution = inverse(g, target)
    radius = min(max(np.linalg.norm(target), near), far)
    on_shell = np.asarray(target) * radius / np.linalg.norm(target)
    if not inverse(g, tuple(on_shell)).clamped:  # the direction is reachable at the shell's radius
        assert math.dist(solution.reached, on_shell) < 1e-5


@pytest.mark.parametrize("leg", robot.LEGS)
def test_the_compiled_analytic_inverse_is_the_python_one(leg):
    g = leg_geometry(leg)
    rng = np.random.default_rng(13)
    for target in rng.uniform(-0.25, 0.25, (4000, 3)):
        compiled, python = _analytic(g, *target), analytic_python(g, *(float(v) for v in target))
        assert np.allclose(compiled, python, rtol=0, atol=1e-12), (target, compiled, python)


def test_the_reach_count_counts_calls_and_misses():
    g, count = leg_geometry("lf"), ReachCount()
    for target in ((0.0, 0.02, -0.12), (0.0, 0.0, -0.5), (0.0, 0.02, -0.03)):
        count.add(inverse(g, target))
    assert (count.calls, count.out_of_reach) == (3, 2)
    assert count.fraction == pytest.approx(2 / 3)
    assert ReachCount().fraction == 0.0


_SAMPLES: dict[str, list[tuple[float, float, float]]] = {}


def _workspace(leg: str) -> list[tuple[float, float, float]]:
    if leg not in _SAMPLES:
        g = leg_geometry(leg)
        grids = [np.linspace(lo, hi, 24) for lo, hi in zip(g.lower_limits, g.upper_limits)]
        _SAMPLES[leg] = [forward(g, (r, b, k)) for r in grids[0] for b in grids[1] for k in grids[2]]
    return _SAMPLES[leg]


def test_inverse_refuses_a_target_that_is_not_a_number():
    with pytest.raises(ValueError, match="not finite"):
        inverse(leg_geometry("lf"), (math.nan, 0.0, -0.1))


@settings(max_examples=60, deadline=None)
@given(x=st.floats(0.15, 2.0), y=st.floats(-1.0, 1.0), z=st.floats(-0.1, 0.4))
@example(x=0.15625, y=0.0, z=0.0625)  # nearer than the lens at full tilt: once reported as reached, aimed backwards
def test_look_at_aims_the_camera_at_points_in_front(x, y, z):
    aim = look_at((x, y, z))
    error = aim_error(np.array([x, y, z]), aim.tilt, aim.pan, aim.nod)
    assert abs(error - aim.error) < 1e-6 if aim.error > 0.0 else error < 1e-6


def test_head_kinematics_is_the_simulated_head(sim):
    """camera_pose() agrees with the simulator's camera for random head angles."""
    c, rb = sim.client, sim.robot
    rng = np.random.default_rng(4)
    for _ in range(10):
        angles = [
            rng.uniform(j.lower, j.upper) for j in (robot.JOINTS[robot.JOINT_INDEX[n]] for n in robot.HEAD_JOINTS)
        ]
        for name, angle in zip(robot.HEAD_JOINTS, angles):
            c.resetJointState(rb.body, rb.joint_ids[robot.JOINT_INDEX[name]], angle)
        position, rotation = rb.base_pose()
        eye, cam_rotation = Camera.pose(*rb.head_pose())
        mine_eye, mine_axis = camera_pose(*angles)
        assert np.allclose(rotation.T @ (eye - position), mine_eye, atol=1e-6)
        assert np.allclose(rotation.T @ cam_rotation[:, 0], mine_axis, atol=1e-6)
    sim.place_robot(-1.0, 0.0, 0.0)


def test_the_posture_from_the_legs_is_the_stand_s_body_pose() -> None:
    """A special action's body (what look_at aims from while one plays): the stand's joints give SPECS.md's
    standing body, pitched more than the walk's stance (look_at from the walk's pitch was 8 deg off)."""
    height, pitch = stand_body_pose()
    assert posture_from_legs(stand_pose()) == pytest.approx((pitch, height), abs=1e-6)
