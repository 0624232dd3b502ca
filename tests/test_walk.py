"""The walk engine without the simulator: gaits, loci, omnidirectional steps, parameters, actions, limits."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from player.motion.commands import MotionCommands
from player.motion.gaits import gait
from player.motion.kinematics import leg_geometry, reach_shell
from player.motion.limits import MAX_SPEED
from player.motion.loci import TRAPEZOID_TOP, cut_ellipse, ellipse_point, hermite_knots, locus
from player.motion.manager import MotionManager
from player.motion.odometry import OdometryTerms, calibrated, frame_terms
from player.motion.special_actions import DEFAULT_DIR, ActionFileError, load_action, load_actions, parse_action
from player.motion.walk import WalkEngine, WalkVelocity
from player.motion.walk_params import (
    DEFAULT_PATH,
    NUMERIC,
    REPORT_PARAMETERS,
    WalkConfigError,
    load_walk_params,
    save_walk_params,
)
from protocol import robot
from protocol.messages import HeadRequest, MotionRequest, SensorFrame
from protocol.posture import stand_pose

PHASES = np.linspace(0.0, 1.0, 400, endpoint=False)


def swinging(name: str, phase: float) -> set[str]:
    return {leg for leg in robot.LEGS if gait(name).in_swing(leg, phase)}


def test_trot_pace_and_bound_move_their_pairs_together_half_a_cycle_apart():
    pairs = {
        "trot": ({"lf", "rh"}, {"rf", "lh"}),
        "pace": ({"lf", "lh"}, {"rf", "rh"}),
        "bound": ({"lf", "rf"}, {"lh", "rh"}),
    }
    for name, (first, second) in pairs.items():
        seen = {frozenset(swinging(name, p)) for p in PHASES}
        assert seen == {frozenset(first), frozenset(second)}, name
        for leg_a in first:
            for leg_b in second:
                assert gait(name).leg_phase(leg_a, 0.0) == pytest.approx((gait(name).leg_phase(leg_b, 0.0) + 0.5) % 1.0)


def test_crawl_lifts_one_leg_at_a_time_in_diagonal_sequence():
    order = []
    for p in PHASES:
        up = swinging("crawl", p)
        assert len(up) == 1, "three paws always on the ground"
        if not order or order[-1] != next(iter(up)):
            order.append(next(iter(up)))
    start = order.index("lf")
    assert (order[start:] + order[:start])[:4] == ["lf", "rh", "rf", "lh"]


def test_an_unknown_gait_or_locus_names_the_choices():
    with pytest.raises(ValueError, match="crawl, trot, pace, bound"):
        gait("gallop")
    with pytest.raises(ValueError, match="hermite"):
        locus("spline")


S = np.linspace(0.0, 1.0, 201)


def test_each_locus_point_lies_on_its_curve():
    h, dh = 0.02, 0.008
    for s in S:
        u, z = locus("rectangular")(s, h, dh)
        assert (abs(abs(u) - 1) < 1e-12 and -1e-12 <= z <= h + 1e-12) or (abs(z - h) < 1e-12 and abs(u) <= 1 + 1e-12)
        u, z = locus("trapezoidal")(s, h, dh)
        on_top = abs(z - h) < 1e-12 and abs(u) <= TRAPEZOID_TOP + 1e-12
        on_side = abs(abs(u) - (1 - (1 - TRAPEZOID_TOP) * z / h)) < 1e-9
        assert on_top or on_side
        u, z = locus("half_ellipse")(s, h, dh)
        assert u * u + (z / h) ** 2 == pytest.approx(1.0) and z >= -1e-12
    # The Hermite curve passes through its knots on the cut ellipse and stays within 2% of the height of it.
    a, b = cut_ellipse(h, dh)
    knots = hermite_knots(h, dh)
    for theta in knots:
        s = (theta - knots[0]) / (knots[-1] - knots[0])  # the curve runs uniformly in ellipse angle
        assert locus("hermite")(s, h, dh) == pytest.approx(ellipse_point(h, dh, theta), abs=1e-12)
    for s in S:
        u, z = locus("hermite")(s, h, dh)
        radial = math.hypot(u / a, (z - dh) / b)
        assert abs(radial - 1.0) < 0.02
        assert z >= -1e-12, "never below the ground"


def test_the_cut_ellipse_lands_moving_backwards():
    """The report's point (Sec. 6.3.1): the paw reaches beyond the landing point and comes back onto it."""
    h, dh = 0.02, 0.008
    us = [locus("hermite")(s, h, dh)[0] for s in S]
    assert max(us) > 1.0 + 1e-3 and us[-1] == pytest.approx(1.0)
    assert us[-1] < us[-5], "moving backwards when it lands"
    assert locus("hermite")(0.0, h, dh) == pytest.approx((-1.0, 0.0))


def test_stance_paws_move_against_the_body_as_a_shopping_cart():
    """Forward, sideways and turn components add as vectors per leg; a turn moves each paw across its diagonal."""
    params = load_walk_params()
    for request in (
        WalkVelocity(0.1),
        WalkVelocity(0.0, 0.08),
        WalkVelocity(0.0, 0.0, 0.8),
        WalkVelocity(0.1, -0.05, 0.5),
    ):
        engine = WalkEngine(params)
        for _ in range(200):
            before = dict(engine.paws)
            after = engine.step(request)
        assert engine.executed == request
        for leg in robot.LEGS:
            if gait(params.gait).in_swing(leg, engine.phase) or gait(params.gait).leg_phase(leg, engine.phase) < 0.02:
                continue
            x, y, _ = before[leg]
            vx = (after[leg][0] - x) / robot.MOTION_FRAME
            vy = (after[leg][1] - y) / robot.MOTION_FRAME
            assert vx == pytest.approx(-(request.forward - request.turn * y), abs=1e-9)
            assert vy == pytest.approx(-(request.left + request.turn * x), abs=1e-9)
            if request == WalkVelocity(0.0, 0.0, 0.8):
                assert vx * x + vy * y == pytest.approx(0.0, abs=1e-9), "perpendicular to the centre-to-paw line"


def test_a_stopped_walk_brings_its_paws_home_and_stands():
    engine = WalkEngine(load_walk_params())
    for _ in range(100):
        engine.step(WalkVelocity(0.2, 0.05, 0.3))
    for _ in range(400):
        engine.step(WalkVelocity())
    assert engine.standing
    for leg in robot.LEGS:
        assert math.dist(engine.paws[leg], engine.neutral[leg]) < 0.003


def frame(time: float, accel: tuple[float, float, float] = (0.0, 0.0, 9.81)) -> SensorFrame:
    return SensorFrame(time, 0, None, stand_pose(), np.array(accel, dtype=np.float32))


def walk_for(manager: MotionManager, request: MotionRequest, seconds: float) -> tuple[float, list[np.ndarray]]:
    """From standing, drive `manager` as the Core does (observe a frame, then the rows up to the next one) for
    `seconds`; the time reached (s) and the rows of every camera frame."""
    manager.sync(0.0, stand_pose())
    t, rows = 0.0, []
    while t < seconds:
        manager.observe(frame(t))
        t += 1 / 30
        rows.append(manager.step(request, t).positions)
    return t, rows


@settings(max_examples=25, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-0.6, 0.6),
            st.floats(-0.5, 0.5),
            st.floats(-5, 5),
            st.sampled_from(["", "", "stand", "sit", "kick_forward"]),
        ),
        min_size=2,
        max_size=12,
    )
)  # noqa: E501
def test_no_request_makes_a_joint_move_faster_than_its_speed_limit(requests):
    manager = MotionManager()
    manager.sync(0.0, stand_pose())
    rows = [manager.current.copy()]
    t = 0.0
    for forward, left, turn, action in requests:
        manager.observe(frame(t))
        request = MotionRequest(forward, left, turn, HeadRequest(tilt=-1.0, pan=1.5, nod=0.7), special_action=action)
        t += 1 / 30
        rows.extend(manager.step(request, t).positions)
    steps = np.abs(np.diff(np.array(rows), axis=0))
    assert np.all(steps <= MAX_SPEED * robot.MOTION_FRAME + 1e-6)
    assert np.all(np.isfinite(rows))


def test_odometry_integrates_the_executed_walk_on_an_arc():
    # The executed walk itself: every factor 1, every coupling (speed, creep, turn while walking) 0.
    uncalibrated = {k: 1.0 for k in ("odometry_forward", "odometry_backward", "odometry_left", "odometry_turn")}
    uncalibrated |= {k: 0.0 for k in NUMERIC if k.startswith("odometry_") and k not in uncalibrated}
    manager = MotionManager(params=load_walk_params().replace(**uncalibrated))
    v, w = 0.1, 0.5
    t, _ = walk_for(manager, MotionRequest(v, 0.0, w, special_action=""), 3.0)
    manager.observe(frame(t))
    # Replay the executed speeds exactly: the pose must be the arc they describe.
    pose = manager.odometry
    assert math.hypot(pose.x, pose.y) > 0.15
    radius = v / w
    # With the ramp-up the arc starts slower, but every point of it stays on the circle of radius v / w.
    assert math.hypot(pose.x, pose.y - radius) == pytest.approx(radius, rel=0.05)


def test_the_odometry_creeps_forward_while_stepping_on_the_spot():
    """A trot drifts forward while it steps (odometry_creep), also when asked only to turn on the spot."""
    params = load_walk_params().replace(odometry_creep=0.03, odometry_turn=0.2, odometry_turn_forward=0.0)
    params = params.replace(odometry_turn_left=0.0, odometry_left_turn=0.0)
    manager = MotionManager(params=params)
    t, _ = walk_for(manager, MotionRequest(0.0, 0.0, 1.0, special_action=""), 2.0)
    manager.observe(frame(t + 1.0))  # every frame integrated so far
    totals, pose = manager.totals, manager.odometry
    assert totals.forward == totals.backward == totals.left == 0.0
    assert 1.5 < totals.stepping <= 2.0  # s: stepping the whole time but the lift's fade-in
    assert math.hypot(pose.x, pose.y) > 0.9 * 0.03 * totals.stepping  # along an arc: the chord is a little shorter
    assert pose.theta == pytest.approx(0.2 * totals.turn, abs=1e-9)


def test_the_odometry_model_is_linear_in_its_terms():
    """What the calibration fits to summed terms is what the manager integrates frame by frame."""
    params = load_walk_params().replace(odometry_creep=0.02, odometry_forward_speed=-0.4, odometry_turn_left=-1.0)
    frames = [
        frame_terms(f, lt, w, lift, robot.MOTION_FRAME)
        for f, lt, w, lift in (
            (0.3, 0.0, 0.5, 1.0),
            (-0.2, 0.1, -1.0, 0.5),
            (0.1, -0.1, 0.0, 0.0),
            (0.0, 0.05, 0.8, 1.0),
        )
    ]
    summed = sum(frames, OdometryTerms())
    each = np.sum([calibrated(t, params) for t in frames], axis=0)
    assert calibrated(summed, params) == pytest.approx(tuple(each), abs=1e-12)
    assert summed.forward_speed == pytest.approx((0.3 * 0.3 + 0.1 * 0.1) * robot.MOTION_FRAME)
    assert summed.stepping == pytest.approx(2.5 * robot.MOTION_FRAME)


def test_a_fall_seen_by_the_accelerometer_starts_the_get_up_of_that_side():
    for accel, action in (((0.0, -9.8, 0.5), "get_up_left"), ((0.0, 9.8, 0.5), "get_up_right")):
        manager = MotionManager()
        manager.sync(0.0, stand_pose())
        t = 0.0
        while t < 1.0:
            manager.observe(frame(t, accel))
            t += 1 / 30
            manager.step(MotionRequest(0.1), t)
        assert manager.fallen
        assert manager.playing is not None and manager.playing.action.name == action


# --- parameter files ---------------------------------------------------------------------------


def test_the_default_walk_file_loads_and_saves_back_the_same(tmp_path):
    params = load_walk_params()
    assert set(REPORT_PARAMETERS) <= set(params.values())
    path = save_walk_params(params, tmp_path / "walk.toml")
    assert load_walk_params(path).values() == params.values()


@pytest.mark.parametrize(
    "change, key, words",
    [
        (("pStep = ", "pStep = 3 #"), "pStep", "16..120"),
        (("pStep = ", "pStep = 30.5 #"), "pStep", "integer"),
        (('gait = "trot"', 'gait = "gallop"'), "gait", "crawl, trot"),
        (("hF = ", "hFF = "), "hFF", "unknown parameter"),
        (("fLocH = ", "#fLocH = "), "fLocH", "missing"),
        (("bs0 = ", 'bs0 = "wide" #'), "bs0", "must be a number"),
        ((("fLocH = ", "fLocH = 0.02 #"), ("fLocDH = ", "fLocDH = 0.019 #")), "fLocDH", "0.9 x fLocH"),
        (("ff0 = ", "ff0 = = "), "(syntax)", ""),
    ],
)
def test_a_broken_walk_file_names_the_file_and_key(tmp_path, change, key, words):
    text = DEFAULT_PATH.read_text()
    for old, new in change if isinstance(change[0], tuple) else (change,):  # one (old, new) or several
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp_path / "walk.toml"
    path.write_text(text)
    with pytest.raises(WalkConfigError) as err:
        load_walk_params(path)
    assert str(path) in str(err.value) and key in str(err.value) and words in str(err.value)


# --- special actions ----------------------------------------------------------------------------


def test_every_shipped_action_loads_and_the_required_ones_are_there():
    actions = load_actions()
    required = {"stand", "sit", "kick_forward", "kick_left", "kick_right", "head_kick", "grab_ball"}
    assert required | {"get_up_left", "get_up_right"} <= set(actions)
    for action in actions.values():
        assert action.duration > 0
    stand = actions["stand"]
    end = stand.angles(stand.duration, np.zeros(robot.NUM_JOINTS))
    assert np.allclose(end, stand_pose()[list(stand.joints)], atol=1e-6)


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("0.5 linear 10\n", 1, "'joints"),
        ("joints lf_knee\n0.5 linear 10 20\n", 2, "1 values"),
        ("joints lf_knee\n\n# c\n0.5 wobbly 10\n", 4, "interpolation"),
        ("joints lf_knee\n0.5 linear 500\n", 2, "outside its range"),
        ("joints lf_knee\n-1 linear 10\n", 2, "duration"),
        ("joints lf_kneee\n", 1, "no joint named 'lf_kneee'"),
        ("joints lf_knee\n0.5 linear *\n", 2, "previous keyframe"),
        ("joints lf_knee\n0.5 linear ten\n", 2, "not a number"),
        ("joints lf_knee\n", 0, "no keyframes"),
        ("joints lf_knee\nball 0.2\n0.5 linear 10\n", 2, "'ball' takes x and y"),
        ("joints lf_knee\nball 0.2 left\n0.5 linear 10\n", 2, "numbers of metres"),
        ("ball 0.9 0\njoints lf_knee\n0.5 linear 10\n", 1, "within"),
        ("joints lf_knee\nball 0.2 0\nball 0.2 0\n0.5 linear 10\n", 3, "a second 'ball'"),
    ],
)
def test_a_broken_action_file_names_the_file_and_line(tmp_path, text, line, words):
    path = tmp_path / "broken.txt"
    path.write_text(text)
    with pytest.raises(ActionFileError) as err:
        load_action(path)
    assert err.value.line == line and words in str(err.value)
    assert str(err.value).startswith(f"{path}:{line}: " if line else f"{path}: ")


def test_a_kick_says_where_it_wants_the_ball():
    action = parse_action("joints rf_knee\nball 0.19 -0.08  # ahead of the right paw\n0.5 linear 10\n", "k", "k.txt")
    assert action.ball == (0.19, -0.08)
    assert parse_action("joints rf_knee\n0.5 linear 10\n", "k", "k.txt").ball is None
    spot = load_actions()["kick_forward"].ball
    assert spot is not None and spot[0] > 0.13 and spot[1] < -0.05, "the forward kick: ahead of the right front paw"


def test_keyframes_interpolate_from_where_the_joints_were():
    action = parse_action("joints lf_knee head_pan\n1.0 linear 60 =\n1.0 step * 30\n", "t", "t.txt")
    start = np.zeros(robot.NUM_JOINTS)
    start[robot.JOINT_INDEX["head_pan"]] = 0.2
    assert action.angles(0.5, start) == pytest.approx([math.radians(30), 0.2])
    assert action.angles(1.5, start) == pytest.approx([math.radians(60), 0.2])
    assert action.angles(2.5, start) == pytest.approx([math.radians(60), math.radians(30)])


def test_the_actions_folder_is_where_the_docs_say():
    assert DEFAULT_DIR == Path(__file__).resolve().parent.parent / "player" / "config" / "actions"


def test_a_walk_beyond_the_legs_reach_is_clamped_and_counted_never_nan():
    params = load_walk_params().replace(ff0=0.06, bf0=-0.06, hF=0.13, hB=0.14, max_forward=0.5, pStep=120)
    manager = MotionManager(params=params)
    _, rows = walk_for(manager, MotionRequest(0.5, special_action=""), 2.0)
    assert all(np.all(np.isfinite(r)) for r in rows)
    assert manager.unreachable > 0


def test_the_default_walk_clips_its_locus_to_the_legs_reach_and_says_so():
    engine = WalkEngine(load_walk_params())
    assert engine.reach.swing_clipped["lf"] > 0.005 and not any(engine.reach.stance_beyond.values())
    assert "clipped to the legs' reach" in engine.reach.text() and "stance" not in engine.reach.text()
    for leg in robot.LEGS:
        near = reach_shell(leg_geometry(leg))[0]
        for velocity in (WalkVelocity(0.25, 0.0, 0.0), WalkVelocity(-0.25, 0.12, 1.2)):
            drawn, flown = engine.locus_points(leg, velocity, clip=False), engine.locus_points(leg, velocity)
            assert min(math.dist(p, engine.shoulders[leg]) for p in flown) >= near
            assert max(math.dist(a, b) for a, b in zip(drawn, flown)) > 0.005, "the apex is out of reach"
            for a, b in zip(drawn, flown):  # clipped radially, as the nearest reachable point lies
                out, moved = np.subtract(a, engine.shoulders[leg]), np.subtract(b, engine.shoulders[leg])
                assert np.allclose(np.cross(out, moved), 0.0, atol=1e-9) and np.dot(out, moved) > 0


def test_a_low_locus_is_not_clipped():
    engine = WalkEngine(load_walk_params().replace(fLocH=0.006, fLocDH=0.0, bLocH=0.006, bLocDH=0.0))
    assert engine.reach.in_reach and engine.reach.text() == ""


def test_the_default_walk_stays_in_reach_at_every_request_limit():
    """4 s of walking at corners of the request limits: the paw targets stay in reach, but for a few (< 1 %)
    that a sideways turn pushes past the abductor's inward limit (walk_reach.py checks the reach shell only)."""
    params = load_walk_params()
    for request in ((1, 0, 0), (-1, 1, 0), (1, -1, 1), (0, 0, -1)):
        manager = MotionManager(params=params)
        manager.sync(0.0, stand_pose())
        f, s, t = (a * b for a, b in zip(request, (params.max_forward, params.max_left, params.max_turn)))
        manager.step(MotionRequest(f, s, t, special_action=""), 4.0)
        assert manager.reach.calls > 1500 and manager.reach.fraction < 0.01, request
        assert manager.reach.out_of_reach == 0 or request == (1, -1, 1), request


def test_setting_a_walk_beyond_reach_answers_what_is_clipped_and_what_is_out_of_reach():
    manager = MotionManager()
    commands = MotionCommands(manager)
    text, _ = commands.set_walk_params(hF=0.13, hB=0.14, ff0=0.06, bf0=-0.06, max_forward=0.5, pStep=120)
    assert "stance out of reach" in text and manager.walk.reach.stance_beyond["lf"] > 0.01
    low = {"fLocH": 0.006, "fLocDH": 0.0, "bLocH": 0.006, "bLocDH": 0.0}
    text, _ = commands.set_walk_params(**low, hF=0.095, hB=0.11, ff0=0.03, bf0=0.01, max_forward=0.25, pStep=24)
    assert "reach" not in text
