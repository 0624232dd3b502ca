"""Localization algorithms (report Chapter 4) against geometry: odometry, My Environment, S-Loc, MCL, SRL, lines.

Percepts come from geometry: exact ones computed here from a known pose, or noisy ones from the
simulator's sensor model (sim.percept_model), which stands in for vision. No PyBullet here.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from player.config_file import ConfigError
from player.localization.landmarks import DEFAULT_MAP, LandmarkMap
from player.localization.lines import line_correction, match_line
from player.localization.mcl import MCLParams, MonteCarloLocalization, load_mcl_params
from player.localization.my_environment import MEParams, MyEnvironment, f_wc, f_wd, f_ws
from player.localization.observation_model import ObservationParams, likelihoods
from player.localization.odometry import Motion, motion_between, move_pose, move_records
from player.localization.sloc import Prm, SLoc, SLocParams, perception_update
from player.localization.srl import SensorResettingLocalization, SRLParams, load_srl_params
from player.localization.switch import LocalizerSwitch
from protocol import field
from protocol.messages import LinePercept, LinePercepts, Percept, Percepts, Pose2D, PoseEstimate
from sim.percept_model import SimulatedPercepts

ORIGIN = Pose2D(0.0, 0.0, 0.0)
FPS = 30.0


def angle_error(a: float, b: float) -> float:
    return abs(math.remainder(a - b, math.tau))


def seen_from(pose: Pose2D, x: float, y: float) -> tuple[float, float]:
    """Distance and bearing of field point (x, y) from `pose`: the geometry every test checks against."""
    return math.hypot(x - pose.x, y - pose.y), math.remainder(math.atan2(y - pose.y, x - pose.x) - pose.theta, math.tau)


def exact_percepts(pose: Pose2D, names: tuple[str, ...] | None = None, time: float = 0.0, frame: int = 0) -> Percepts:
    """Noise-free percepts of the landmarks `names` (all by default) from `pose`."""
    objects = []
    for m in DEFAULT_MAP.landmarks:
        if names is None or m.name in names:
            d, b = seen_from(pose, m.x, m.y)
            objects.append(Percept(m.kind, m.name, d, b, 1.0, (m.x, m.y)))
    return Percepts(time, frame, tuple(objects))


def compose(a: Pose2D, m: Motion) -> Pose2D:
    """Pose `a` after motion `m`, by rigid-body composition (independent of the code under test)."""
    c, s = math.cos(a.theta), math.sin(a.theta)
    return Pose2D(a.x + c * m.forward - s * m.left, a.y + s * m.forward + c * m.left, a.theta + m.turn)


def random_pose(rng: np.random.Generator) -> Pose2D:
    return Pose2D(rng.uniform(-2.5, 2.5), rng.uniform(-1.7, 1.7), rng.uniform(-math.pi, math.pi))


# --- odometry against geometry ------------------------------------------------------------------


def test_motion_between_two_odometry_poses_composes_back_to_the_second():
    rng = np.random.default_rng(1)
    for _ in range(200):
        a, b = random_pose(rng), random_pose(rng)
        m = motion_between(a, b)
        x, y, th = move_pose(a.x, a.y, a.theta, m)  # erratum 5
        assert (x, y) == pytest.approx((b.x, b.y), abs=1e-9)
        assert angle_error(th, b.theta) < 1e-9
        c = compose(a, m)
        assert (c.x, c.y) == pytest.approx((x, y), abs=1e-9)


def test_a_forward_step_of_a_robot_facing_left_moves_it_along_plus_y():
    """Erratum 5 in numbers: the print's Eqs. 4.39-4.40 would move it along x."""
    x, y, th = move_pose(1.0, 2.0, math.pi / 2, Motion(forward=0.3, left=0.1, turn=0.2))
    assert (x, y, th) == pytest.approx((0.9, 2.3, math.pi / 2 + 0.2))


def test_an_egocentric_record_after_a_motion_is_the_same_point_seen_from_the_new_pose():
    """Erratum 4: (d, phi) -> (d', phi') must agree with seeing the fixed field point from the moved robot."""
    rng = np.random.default_rng(2)
    for _ in range(200):
        before = random_pose(rng)
        px, py = rng.uniform(-3, 3), rng.uniform(-2, 2)
        m = Motion(rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.1), rng.uniform(-0.5, 0.5))
        d, phi = seen_from(before, px, py)
        d2, phi2 = move_records(np.array([d]), np.array([phi]), m)
        want_d, want_phi = seen_from(compose(before, m), px, py)
        assert d2[0] == pytest.approx(want_d, abs=1e-9)
        assert angle_error(phi2[0], want_phi) < 1e-9


# --- My Environment ---------------------------------------------------------------------------


def test_shipped_me_toml_loads_and_weights_are_monotonic():
    params = MEParams.load()
    assert (params.static_window, params.dynamic_window) == (32, 12)  # the report's window sizes
    ws, wd = f_ws(params), f_wd(params)
    assert len(ws) == 32 and len(wd) == 12
    assert np.all(np.diff(ws) > 0) and np.all(np.diff(wd) > 0)  # record i: more recent, more weight
    # f_wd favours the newest records more than f_ws: the newest record's share of the weight.
    assert wd[-1] / wd.sum() > ws[-1] / ws.sum()
    assert 0 == f_wc(0, 3.0) < f_wc(1, 3.0) < f_wc(5, 3.0) < 1


def test_static_estimate_is_exact_while_the_robot_stands():
    pose = Pose2D(0.7, -0.4, 2.2)
    me = MyEnvironment(MEParams())
    rng = np.random.default_rng(3)
    for k in range(80):  # landmarks seen in some frames only, as a scanning head sees them
        names = tuple(m.name for m in DEFAULT_MAP.landmarks if rng.random() < 0.4)
        env = me.update(exact_percepts(pose, names, k / FPS, k), ORIGIN)
    assert len(env.objects) == len(DEFAULT_MAP)
    for o in env.objects:
        m = DEFAULT_MAP.landmarks[DEFAULT_MAP.index[o.name]]
        d, b = seen_from(pose, m.x, m.y)
        assert o.distance == pytest.approx(d, abs=1e-9)
        assert angle_error(o.bearing, b) < 1e-9


def test_static_estimate_stays_exact_while_the_robot_walks_with_exact_odometry():
    """Every record is moved by the odometry (erratum 4): old records agree with the new pose."""
    me = MyEnvironment(MEParams())
    pose, odometry = Pose2D(-1.0, 0.5, 0.3), Pose2D(5.0, -2.0, 1.0)  # any odometry frame
    step = Motion(0.01, 0.004, 0.02)
    for k in range(30):  # within the window of 32 records
        if k:
            pose, odometry = compose(pose, step), compose(odometry, step)
        names = ("yellow-left",) if k < 5 else ()  # seen early only; then carried by odometry alone
        env = me.update(exact_percepts(pose, names, k / FPS, k), odometry)
    (o,) = env.objects
    m = DEFAULT_MAP.landmarks[DEFAULT_MAP.index["yellow-left"]]
    d, b = seen_from(pose, m.x, m.y)
    assert o.distance == pytest.approx(d, abs=1e-9)
    assert angle_error(o.bearing, b) < 1e-9
    assert o.records == 5
    assert o.age == pytest.approx(25 / FPS)


def test_unseen_frames_carry_no_information_and_the_window_forgets():
    """Erratum 2: a frame without the object adds K = 0, not a record at distance 0; after n_w frames it is gone."""
    params = MEParams(static_window=8, static_full_records=1.0, confidence_threshold=0.0)
    me = MyEnvironment(params)
    pose = Pose2D(0.0, 0.0, 0.0)
    env = me.update(exact_percepts(pose, ("skyblue",)), ORIGIN)
    d, _ = seen_from(pose, *field.GOAL_CENTRES[field.SKYBLUE])
    for k in range(1, 8):
        env = me.update(Percepts(k / FPS, k), ORIGIN)
        (o,) = env.objects
        assert o.distance == pytest.approx(d) and o.records == 1
    env = me.update(Percepts(8 / FPS, 8), ORIGIN)
    assert env.objects == ()


def test_confidence_is_the_weighted_mean_confidence_times_f_wc():
    """Erratum 3: c_j = (sum K C f) / (sum K f) x f_wc(n_j), and the position is normalised by the same weights."""
    params = MEParams(static_window=4, confidence_threshold=0.0)
    me = MyEnvironment(params)
    ws = f_ws(params)  # index 0 the oldest of the window
    records = [(1.0, 0.2, 0.9), (1.2, 0.1, 0.3)]  # (distance, bearing, confidence), older first
    for k, (d, b, c) in enumerate(records):
        env = me.update(Percepts(k / FPS, k, (Percept("beacon", "yellow-left", d, b, c),)), ORIGIN)
    (o,) = env.objects
    f = ws[-2:]  # the two records are the two newest of the window
    conf = np.array([r[2] for r in records])
    u = f * conf
    x = sum(ui * d * math.cos(b) for ui, (d, b, _) in zip(u, records)) / u.sum()
    y = sum(ui * d * math.sin(b) for ui, (d, b, _) in zip(u, records)) / u.sum()
    assert o.confidence == pytest.approx(u.sum() / f.sum() * f_wc(2, params.static_full_records))
    assert o.confidence != pytest.approx(f_wc(2, params.static_full_records))  # what the print would give
    assert (o.distance, o.bearing) == pytest.approx((math.hypot(x, y), math.atan2(y, x)))


def test_estimates_below_the_confidence_threshold_are_unavailable():
    me = MyEnvironment(MEParams(confidence_threshold=0.5, static_full_records=3.0))
    env = me.update(Percepts(0.0, 0, (Percept("beacon", "yellow-left", 1.0, 0.0, 0.4),)), ORIGIN)
    assert env.objects == ()
    for k in range(1, 6):
        env = me.update(Percepts(k / FPS, k, (Percept("beacon", "yellow-left", 1.0, 0.0, 1.0),)), ORIGIN)
    assert [o.name for o in env.objects] == ["yellow-left"]


def test_by_default_a_landmark_seen_once_is_no_estimate_yet():
    """A false percept is most often a single one: ME's defaults need two records before a landmark is available."""
    me = MyEnvironment(MEParams())
    seen = Percepts(0.0, 0, (Percept("beacon", "yellow-left", 1.0, 0.0, 0.9),))
    assert me.update(seen, ORIGIN).objects == ()
    assert me.update(Percepts(1 / FPS, 1, (Percept("goal", "skyblue", 2.0, 0.3, 0.9),)), ORIGIN).objects == ()
    again = me.update(Percepts(2 / FPS, 2, (Percept("beacon", "yellow-left", 1.0, 0.0, 0.9),)), ORIGIN)
    assert [o.name for o in again.objects] == ["yellow-left"]


def test_percepts_with_unusable_values_poison_nothing():
    """A NaN (or negative) distance from a faulty vision is dropped by ME and by every localizer."""
    truth = Pose2D(0.3, -0.2, 0.5)
    good = exact_percepts(truth, ("yellow-left", "skyblue-right", "skyblue"))
    bad = (
        Percept("beacon", "yellow-right", math.nan, 0.1, 0.9),
        Percept("goal", "yellow", -1.0, 0.0, 0.9),
        Percept("beacon", "skyblue-left", 2.0, math.inf, 0.9),
        Percept("goal", "skyblue", 2.0, 0.0, 7.0),
    )
    lines = LinePercepts(0.0, 0, (LinePercept(math.nan, 0.0, 1.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0), 0, 1.0),
                                  LinePercept(0.5, 0.1, 0.5, 0.1, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0), 0, 1.0)))
    me = MyEnvironment(MEParams())
    mcl, srl = MonteCarloLocalization(*tiny_params(200)), SensorResettingLocalization(*tiny_params(200), SRLParams())
    localizers = [SLoc(SLocParams(input="me")), SLoc(SLocParams(input="raw")), mcl, srl]
    for loc in localizers:
        loc.reset(PoseEstimate(0.0, truth.x, truth.y, truth.theta, 0.9, loc.name))
    for k in range(10):
        percepts = Percepts(k / FPS, k, good.objects + bad)
        env = me.update(percepts, ORIGIN)
        for loc in localizers:
            est = loc.update(env, percepts, lines, ORIGIN)
            assert all(math.isfinite(v) for v in (est.x, est.y, est.theta, est.confidence)), loc.name
            assert math.hypot(est.x - truth.x, est.y - truth.y) < 0.1, loc.name
    assert me.dropped == 40 and all(math.isfinite(o.distance) for o in env.objects)


def test_unknown_objects_are_dropped_and_counted():
    me = MyEnvironment(MEParams())
    env = me.update(Percepts(0.0, 0, (Percept("beacon", "no-such-beacon", 1.0, 0.0, 1.0),
                                      Percept("goal", "yellow-left", 1.0, 0.0, 1.0))), ORIGIN)
    assert env.objects == () and me.dropped == 2


def test_ball_velocity_is_its_motion_in_the_current_robot_frame_and_its_speed_is_eq_4_12_over_dt():
    """Erratum 6: from the current and the odometry-corrected previous estimate; |v| = sqrt(h_j) / dt (Eq. 4.14)."""
    me = MyEnvironment(MEParams())
    pose, odometry = Pose2D(-1.0, 0.0, 0.0), ORIGIN
    step = Motion(0.005, 0.002, 0.01)  # the robot walks a curve
    ball, ball_v = np.array([0.0, 0.5]), np.array([0.3, -0.2])  # m, m/s, field frame
    previous = None
    for k in range(60):
        if k:
            pose, odometry = compose(pose, step), compose(odometry, step)
        t = k / FPS
        d, b = seen_from(pose, *(ball + ball_v * t))
        env = me.update(Percepts(t, k, (Percept("ball", "ball", d, b, 1.0),)), odometry)
        (o,) = [o for o in env.objects if o.kind == "ball"]
        if previous is not None:
            pd, pb = move_records(np.array([previous.distance]), np.array([previous.bearing]), step)
            h = o.distance**2 + pd[0] ** 2 - 2 * o.distance * pd[0] * math.cos(o.bearing - pb[0])  # Eq. 4.12
            assert math.hypot(*o.velocity) == pytest.approx(math.sqrt(max(h, 0.0)) * FPS, rel=1e-6, abs=1e-9)
        previous = o
    # After the window filled, the velocity is the ball's own, turned into the robot's frame.
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    want = (c * ball_v[0] + s * ball_v[1], -s * ball_v[0] + c * ball_v[1])
    assert o.velocity == pytest.approx(want, abs=0.02)


def test_ball_speed_is_unavailable_until_there_is_a_previous_estimate():
    me = MyEnvironment(MEParams())
    env = me.update(Percepts(0.0, 0, (Percept("ball", "ball", 1.0, 0.0, 1.0),)), ORIGIN)
    assert env.objects[0].velocity is None
    env = me.update(Percepts(1 / FPS, 1, (Percept("ball", "ball", 1.0, 0.0, 1.0),)), ORIGIN)
    assert env.objects[0].velocity == pytest.approx((0.0, 0.0))


def test_known_objects_can_be_given_at_initialization():
    me = MyEnvironment(MEParams())
    me.reset([Percept("goal", "skyblue", 2.0, 0.1, 0.8)])
    env = me.update(Percepts(0.0, 0), ORIGIN)
    (o,) = env.objects
    assert (o.name, o.distance, o.bearing) == ("skyblue", pytest.approx(2.0), pytest.approx(0.1))
    assert o.records == 31  # the window was full; this frame added an unknown record


# --- S-Loc ----------------------------------------------------------------------------------


def sloc_kernel(pe: tuple[float, float, float, float], percepts: Percepts, params: SLocParams) -> tuple:
    lm = np.array([(*DEFAULT_MAP.positions[DEFAULT_MAP.index[p.name]], p.distance, p.bearing, p.confidence)
                   for p in percepts.objects]).reshape(-1, 5)
    return perception_update(*pe, lm, np.zeros((0, 5)), DEFAULT_MAP.segments, params.vector(), np.array(params.history))


def test_sloc_kernel_parameters_sit_where_their_names_say():
    params = SLocParams(weight_distance=2.5, weight_slope=0.7, pair_samples=True, line_samples=False)
    prm = params.vector()
    assert prm.shape == (len(Prm),) and [int(name) for name in Prm] == list(range(len(Prm)))  # one entry per name
    assert (prm[Prm.WEIGHT_DISTANCE], prm[Prm.WEIGHT_SLOPE]) == (2.5, 0.7)
    assert (prm[Prm.PAIR_SAMPLES], prm[Prm.LINE_SAMPLES], prm[Prm.HEADING_HISTORY]) == (1.0, 0.0, 0.0)
    assert (prm[Prm.HALF_LENGTH], prm[Prm.HALF_WIDTH]) == (field.CARPET_LENGTH / 2, field.CARPET_WIDTH / 2)
    assert prm[Prm.ERROR_SIGMA] == params.error_sigma and prm[Prm.ERROR_FLOOR] == params.error_floor


def test_sloc_sample_of_one_landmark_lies_on_its_circle_nearest_the_estimate():
    """Eqs. 4.21-4.25 and 4.33-4.34 with one landmark and no trust in the previous estimate (PE_c = 0)."""
    params = SLocParams(history=(1.0, 0.25))
    truth = Pose2D(0.5, -1.0, 0.4)
    percepts = exact_percepts(truth, ("skyblue-left",))
    pe = (-0.3, 0.2, 0.0, 0.0)  # x != y, so a y-for-x mix-up (erratum 1) shows
    x, y, th, c = sloc_kernel(pe, percepts, params)
    bx, by = DEFAULT_MAP.positions[DEFAULT_MAP.index["skyblue-left"]]
    d = percepts.objects[0].distance
    toward = math.atan2(pe[1] - by, pe[0] - bx)
    sample = (bx + d * math.cos(toward), by + d * math.sin(toward))
    assert (x, y) == pytest.approx((0.25 * pe[0] + 0.75 * sample[0], 0.25 * pe[1] + 0.75 * sample[1]))
    # Erratum 7: from the new position, the heading puts the landmark at its seen bearing.
    assert angle_error(th, math.atan2(by - y, bx - x) - percepts.objects[0].bearing) < 1e-9
    assert c == pytest.approx(0.75)  # Eq. 4.38: hp x 0 + (1 - hp) x the percept's confidence


def test_sloc_pair_samples_triangulate_from_two_landmarks_on_the_side_the_bearings_say():
    """Our option: two landmarks' distance circles cross twice; the sample is the crossing the bearings explain,
    even when the previous estimate lies nearer the other one (its mirror image across the landmarks' line)."""
    truth = Pose2D(0.8, -0.9, 2.2)
    names = ("yellow", "skyblue-left")
    percepts = exact_percepts(truth, names)
    (ax, ay), (bx, by) = (DEFAULT_MAP.positions[DEFAULT_MAP.index[n]] for n in names)
    ux, uy = (bx - ax) / math.hypot(bx - ax, by - ay), (by - ay) / math.hypot(bx - ax, by - ay)
    along = (truth.x - ax) * ux + (truth.y - ay) * uy
    mirror = (2 * (ax + along * ux) - truth.x, 2 * (ay + along * uy) - truth.y)
    pe = (mirror[0], mirror[1], 0.0, 0.0)  # no trust in it (PE_c = 0), and nearer the wrong crossing
    sharp = dict(error_sigma=0.02, error_sigma_per_metre=0.0, error_floor=0.0, history=(1.0, 0.0, 0.0))
    x, y, th, _ = sloc_kernel(pe, percepts, SLocParams(pair_samples=True, **sharp))
    assert math.dist((x, y), (truth.x, truth.y)) < 1e-3 and angle_error(th, truth.theta) < 1e-3
    x, y, _, _ = sloc_kernel(pe, percepts, SLocParams(pair_samples=False, **sharp))
    assert math.dist((x, y), (truth.x, truth.y)) > 0.3  # the report's samples alone: projections of the estimate


def test_sloc_with_exact_percepts_keeps_the_true_pose():
    params = SLocParams()
    truth = Pose2D(1.1, 0.6, -2.0)
    x, y, th, _ = sloc_kernel((truth.x, truth.y, truth.theta, 0.9), exact_percepts(truth), params)
    assert (x, y) == pytest.approx((truth.x, truth.y), abs=1e-9)
    assert angle_error(th, truth.theta) < 1e-9


def test_sloc_heading_history_keeps_f_hp_of_the_previous_heading():
    """Our option (not in the report): the new heading is blended with the old one by f_HP, on the circle."""
    truth = Pose2D(0.2, 0.1, 3.0)
    percepts = exact_percepts(truth, ("yellow", "skyblue"))
    pe = (truth.x, truth.y, -3.0, 0.9)  # heading off by 2 pi - 6 = 0.28 rad, across the +-pi seam
    plain = sloc_kernel(pe, percepts, SLocParams(history=(1.0, 0.8, 0.75)))
    kept = sloc_kernel(pe, percepts, SLocParams(history=(1.0, 0.8, 0.75), heading_history=True))
    assert angle_error(plain[2], truth.theta) < 1e-9  # the report: from the percepts alone
    assert kept[2] == pytest.approx(math.remainder(-3.0 - 0.25 * (2 * math.pi - 6.0), math.tau))


def test_sloc_without_percepts_follows_the_odometry_and_its_confidence_decays():
    params = SLocParams(confidence_half_life=1.0)
    sloc = SLoc(params)
    sloc.reset(PoseEstimate(0.0, 0.5, 0.5, 1.0, 0.8, "sloc"))
    start = Pose2D(2.0, 1.0, -0.5)  # any odometry frame
    sloc.update(None, Percepts(0.0, 0), None, start)
    m = Motion(0.2, -0.1, 0.3)
    est = sloc.update(None, Percepts(1.0, 30), None, compose(start, m))
    want = compose(Pose2D(0.5, 0.5, 1.0), m)
    assert (est.x, est.y) == pytest.approx((want.x, want.y))
    assert angle_error(est.theta, want.theta) < 1e-9
    assert est.confidence == pytest.approx(0.4)


@pytest.mark.parametrize("source", ["me", "raw"])
def test_sloc_converges_from_a_wrong_initial_pose(source: str):
    truth = Pose2D(-1.2, 0.7, -0.6)
    sloc = SLoc(SLocParams(input=source, initial_x=1.5, initial_y=-1.0, initial_theta=2.5))
    me, model = MyEnvironment(MEParams()), SimulatedPercepts(seed=4)
    errors = []
    for k in range(int(10 * FPS)):
        pan = math.radians(80) * math.sin(2 * math.pi * k / FPS / 4)  # the head scans
        percepts, lines = model.sense(k / FPS, k, truth, pan)
        est = sloc.update(me.update(percepts, ORIGIN), percepts, lines, ORIGIN)
        errors.append((math.hypot(est.x - truth.x, est.y - truth.y), angle_error(est.theta, truth.theta)))
    final = np.array(errors[-30:])  # the last second
    assert final[:, 0].max() < 0.2 and final[:, 1].max() < 0.15
    assert est.confidence > 0.5


def test_kidnapped_sloc_recovers_within_three_seconds():
    truth = Pose2D(-1.0, 0.0, 0.0)
    sloc = SLoc(SLocParams(input="raw"))
    sloc.reset(PoseEstimate(0.0, truth.x, truth.y, truth.theta, 1.0, "sloc_raw"))
    model = SimulatedPercepts(seed=5)
    kidnap = int(3 * FPS)
    recovered = None
    for k in range(int(8 * FPS)):
        if k == kidnap:
            truth = Pose2D(1.2, 0.8, 2.0)  # carried away: the odometry sees nothing
        pan = math.radians(80) * math.sin(2 * math.pi * k / FPS / 4)
        percepts, lines = model.sense(k / FPS, k, truth, pan)
        est = sloc.update(None, percepts, lines, ORIGIN)
        err = math.hypot(est.x - truth.x, est.y - truth.y)
        if k > kidnap and recovered is None and err < 0.3:
            recovered = (k - kidnap) / FPS
        elif err >= 0.3:
            recovered = None
    assert recovered is not None and recovered < 3.0


# --- lines -----------------------------------------------------------------------------


def line_seen_from(pose: Pose2D, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    ends = [
        (c * (x - pose.x) + s * (y - pose.y), -s * (x - pose.x) + c * (y - pose.y)) for x, y in ((x0, y0), (x1, y1))
    ]
    return np.array([*ends[0], *ends[1], 1.0])


def test_a_seen_line_fits_its_field_line_from_the_true_pose_and_corrects_a_perpendicular_offset():
    truth = Pose2D(1.5, 0.3, 0.2)
    line = line_seen_from(truth, 0.0, -0.5, 0.0, 0.6)  # a piece of the centre line
    k, e2, *_ = match_line(truth.x, truth.y, truth.theta, line, DEFAULT_MAP.segments)
    seg = DEFAULT_MAP.segments[k]
    assert e2 == pytest.approx(0.0, abs=1e-12) and seg[0] == seg[2] == 0.0
    # Off by 0.1 m across the line and 0.05 rad: corrected across the line, along it nothing changes.
    x, y, th, e2 = line_correction(truth.x + 0.1, truth.y + 0.2, truth.theta + 0.05, line, DEFAULT_MAP.segments)
    assert e2 > 0.005
    assert angle_error(th, truth.theta) < 1e-9
    k, e2_after, *_ = match_line(x, y, th, line, DEFAULT_MAP.segments)
    assert e2_after == pytest.approx(0.0, abs=1e-12)


def test_simulated_lines_lie_on_field_lines_and_in_view():
    model = SimulatedPercepts(dataclasses.replace(SimulatedPercepts().config, line_noise=0.0), seed=6)
    rng = np.random.default_rng(6)
    seen = 0
    for _ in range(200):
        pose = random_pose(rng)
        _, lines = model.sense(0.0, 0, pose, 0.3)
        for ln in lines.lines:
            row = np.array([ln.x0, ln.y0, ln.x1, ln.y1, 1.0])
            assert match_line(pose.x, pose.y, pose.theta, row, DEFAULT_MAP.segments)[1] < 1e-12
            for u, v in ((ln.x0, ln.y0), (ln.x1, ln.y1)):
                assert abs(math.remainder(math.atan2(v, u) - 0.3, math.tau)) <= model.config.field_of_view / 2 + 1e-9
            assert math.hypot(ln.x0, ln.y0) <= math.hypot(ln.x1, ln.y1)
            length = math.hypot(ln.x1 - ln.x0, ln.y1 - ln.y0)
            assert ln.distance == pytest.approx(abs(ln.x0 * ln.y1 - ln.y0 * ln.x1) / length)  # origin to the line
            seen += 1
    assert seen > 50


def test_sloc_uses_lines_when_no_landmark_is_seen():
    truth = Pose2D(1.0, 0.15, 0.05)
    sloc = SLoc(SLocParams(input="raw"))
    sloc.reset(PoseEstimate(0.0, truth.x + 0.15, truth.y, truth.theta + 0.1, 0.8, "sloc_raw"))
    line = line_seen_from(
        truth,
        field.FIELD_LENGTH / 2 - field.PENALTY_BOX_DEPTH,
        -0.6,
        field.FIELD_LENGTH / 2 - field.PENALTY_BOX_DEPTH,
        0.6,
    )  # the penalty box's front line
    lp = LinePercept(*line[:4], 0.0, 0.0, (0.0, 0.0, 0.0, 0.0), 0, 1.0)
    for k in range(200):
        est = sloc.update(None, Percepts(k / FPS, k), LinePercepts(k / FPS, k, (lp,)), ORIGIN)
    assert est.x == pytest.approx(truth.x, abs=1e-3)  # across the line: corrected
    assert est.y == pytest.approx(truth.y, abs=1e-9)  # along it: nothing known, nothing changed
    assert angle_error(est.theta, truth.theta) < 1e-3


def test_sloc_leaves_out_a_seen_line_that_only_a_far_turn_would_fit():
    """A false line (a robot's white leg) across the centre line: its best-fitting field line is the centre line,
    which it fits only turned 80 degrees. In a match such a fit turned a confident estimate by 90 degrees and the
    robot walked into its own penalty area (an illegal-defender call). The gate keeps the heading; without it
    (line_turn_gate at its upper bound) the same frames turn it."""
    truth = Pose2D(-1.0, 0.15, 0.05)
    line = line_seen_from(truth, -0.12, 0.28, 0.12, 0.32)  # crosses the centre line, about 10 degrees off x
    lp = LinePercept(*line[:4], 0.0, 0.0, (0.0, 0.0, 0.0, 0.0), 0, 1.0)
    FRAMES = 60  # 2 s

    def after(params: SLocParams) -> PoseEstimate:
        sloc = SLoc(params)
        sloc.reset(PoseEstimate(0.0, truth.x, truth.y, truth.theta, 0.9, "sloc_raw"))
        for k in range(FRAMES):
            est = sloc.update(None, Percepts(k / FPS, k), LinePercepts(k / FPS, k, (lp,)), ORIGIN)
        return est

    gated = SLocParams(input="raw")
    assert gated.line_turn_gate < math.radians(30)
    est = after(gated)
    assert angle_error(est.theta, truth.theta) < 1e-9
    # A frame whose only line is left out saw nothing: the confidence decays as with nothing in view (it stayed
    # at 0.9 while a wrong heading gated every true line).
    assert est.confidence == pytest.approx(0.9 * 0.5 ** ((FRAMES - 1) / FPS / gated.confidence_half_life), rel=1e-6)
    ungated = dataclasses.replace(gated, line_turn_gate=1.6)
    assert angle_error(after(ungated).theta, truth.theta) > math.radians(60)


# --- MCL and SRL on a tiny hand-made scenario ----------------------------------------------------


def tiny_params(n: int = 300, **changes: float) -> tuple[MCLParams, ObservationParams]:
    return dataclasses.replace(MCLParams(particles=n, seed=7), **changes), ObservationParams()


def test_observation_likelihood_peaks_at_the_true_pose():
    truth = Pose2D(0.4, -0.8, 1.0)
    lm = np.array([(*DEFAULT_MAP.positions[DEFAULT_MAP.index[p.name]], p.distance, p.bearing, 1.0)
                   for p in exact_percepts(truth, ("yellow-left", "skyblue")).objects])
    xs = truth.x + np.array([0.0, 0.2, 0.0, 0.0, -0.3])
    ys = truth.y + np.array([0.0, 0.0, -0.2, 0.0, 0.3])
    ths = truth.theta + np.array([0.0, 0.0, 0.0, 0.2, 0.0])
    out = np.empty(5)
    likelihoods(xs, ys, ths, lm, np.zeros((0, 5)), DEFAULT_MAP.segments, ObservationParams().vector(), out)
    assert out[0] == pytest.approx(1.0) and np.all(out[1:] < out[0])


def test_mcl_finds_a_robot_that_sees_two_beacons_and_a_goal_from_nothing():
    truth = Pose2D(-0.5, 0.4, 0.8)
    percepts = exact_percepts(truth, ("yellow-left", "skyblue-left", "skyblue"))
    mcl = MonteCarloLocalization(*tiny_params(2000))  # spread over the whole carpet at first
    for k in range(30):
        est = mcl.update(None, Percepts(k / FPS, k, percepts.objects), None, ORIGIN)
    assert math.hypot(est.x - truth.x, est.y - truth.y) < 0.1
    assert angle_error(est.theta, truth.theta) < 0.1
    assert est.confidence > 0.7
    p = mcl.particles(est.time)
    assert p.x.shape == (2000,) and p.weight.sum() == pytest.approx(1.0, abs=1e-4)


def test_mcl_follows_the_odometry_and_plain_mcl_does_not_recover_from_a_kidnap():
    truth = Pose2D(-1.0, 0.0, 0.0)
    mcl = MonteCarloLocalization(*tiny_params(300))
    mcl.reset(PoseEstimate(0.0, truth.x, truth.y, truth.theta, 1.0, "mcl"))
    odometry = Pose2D(0.0, 0.0, 0.0)
    step = Motion(0.01, 0.0, 0.01)
    for k in range(30):  # walking blind: the estimate moves with the odometry
        if k:
            odometry, truth = compose(odometry, step), compose(truth, step)
        est = mcl.update(None, Percepts(k / FPS, k), None, odometry)
    assert math.hypot(est.x - truth.x, est.y - truth.y) < 0.05
    kidnapped = Pose2D(1.5, -1.0, 2.5)
    for k in range(30, 120):
        est = mcl.update(None, exact_percepts(kidnapped, ("yellow-right", "skyblue-right"), k / FPS, k), None, odometry)
    assert math.hypot(est.x - kidnapped.x, est.y - kidnapped.y) > 0.5  # no particle was near: it stays lost


def test_srl_recovers_from_the_same_kidnap_by_sensor_resetting():
    truth = Pose2D(-1.0, 0.0, 0.0)
    params, observation = tiny_params(300)
    srl = SensorResettingLocalization(params, observation, SRLParams())
    srl.reset(PoseEstimate(0.0, truth.x, truth.y, truth.theta, 1.0, "srl"))
    kidnapped = Pose2D(1.5, -1.0, 2.5)
    for k in range(90):
        est = srl.update(None, exact_percepts(kidnapped, ("yellow-right", "skyblue-right"), k / FPS, k), None, ORIGIN)
    assert srl.resets > 0
    assert math.hypot(est.x - kidnapped.x, est.y - kidnapped.y) < 0.1
    assert angle_error(est.theta, kidnapped.theta) < 0.1


def test_srl_does_not_reset_while_the_particles_explain_what_is_seen():
    truth = Pose2D(0.3, 0.3, -0.4)
    srl = SensorResettingLocalization(*tiny_params(300), SRLParams())
    srl.reset(PoseEstimate(0.0, truth.x, truth.y, truth.theta, 1.0, "srl"))
    for k in range(30):
        srl.update(None, exact_percepts(truth, ("yellow", "skyblue"), k / FPS, k), None, ORIGIN)
    assert srl.resets == 0


# --- parameters and their files --------------------------------------------------------


def test_shipped_config_files_load_with_the_documented_defaults():
    assert MEParams.load() == MEParams()
    assert SLocParams.load() == SLocParams()
    assert load_mcl_params() == (ObservationParams(), MCLParams())
    assert load_srl_params() == SRLParams()


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ("[me]\nstatic_window = 0\n", "me.static_window", "must be in 1..1024"),
        ("[me]\nstatic_window = 3.5\n", "me.static_window", "must be an integer"),
        ("[me]\nwindow = 3\n", "me.window", "unknown parameter"),
        ("[me]\nconfidence_threshold = 'high'\n", "me.confidence_threshold", "must be a finite number"),
        ("[mine]\n", "[me]", "missing table"),
        ("[me\n", "(syntax)", ""),
    ],
)
def test_a_broken_me_toml_names_the_file_and_the_key(tmp_path, text: str, key: str, words: str):
    path = tmp_path / "me.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        MEParams.load(path)
    assert str(path) in str(info.value) and key in str(info.value) and words in str(info.value)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[sloc]\ninput = 'camera'\n", "sloc.input"),
        ("[sloc]\nhistory = [0.5, 0.4]\n", "sloc.history[0]"),
        ("[sloc]\nhistory = [1.0, 1.5]\n", "sloc.history[1]"),
        ("[sloc]\nline_samples = 1\n", "sloc.line_samples"),
    ],
)
def test_a_broken_sloc_toml_names_the_file_and_the_key(tmp_path, text: str, key: str):
    path = tmp_path / "sloc.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=re.escape(f"{path}: {key}")):
        SLocParams.load(path)


def test_a_broken_mcl_toml_names_the_file_and_the_key(tmp_path):
    path = tmp_path / "mcl.toml"
    path.write_text("[observation]\n[mcl]\nparticles = -5\n[srl]\n")
    with pytest.raises(ConfigError, match="mcl.particles: must be in 1..1000000"):
        load_mcl_params(path)
    path.write_text("[observation]\noutlier = 2\n[mcl]\n")
    with pytest.raises(ConfigError, match="observation.outlier"):
        load_mcl_params(path)


def test_a_sky_blue_team_sees_the_field_turned_by_half_a_turn():
    ours = LandmarkMap(field.SKYBLUE)
    assert tuple(ours.positions[ours.index[field.YELLOW]]) == (field.FIELD_LENGTH / 2, 0.0)
    with pytest.raises(ValueError, match="defending"):
        LandmarkMap("green")


# --- the goal we defend: our team's frame ------------------------------------------------------


def on_skyblue(truth: Pose2D) -> Pose2D:
    """A pose of the simulator's (yellow-defending) frame in the frame of the team defending the sky-blue goal."""
    return Pose2D(-truth.x, -truth.y, math.remainder(truth.theta + math.pi, math.tau))


def test_the_defended_goal_changes_at_half_time_and_the_frames_turn_into_each_other():
    assert field.defended_goal(field.SKYBLUE, first_half=True) == field.SKYBLUE
    assert field.defended_goal(field.SKYBLUE, first_half=False) == field.YELLOW
    assert field.defended_goal(field.YELLOW, first_half=False) == field.SKYBLUE
    assert field.team_frame(1.0, -0.5, 0.25, field.YELLOW) == (1.0, -0.5, 0.25)
    x, y, theta = field.team_frame(1.0, -0.5, 0.25, field.SKYBLUE)
    assert (x, y, math.cos(theta), math.sin(theta)) == pytest.approx((-1.0, 0.5, -math.cos(0.25), -math.sin(0.25)))
    assert field.team_frame(*field.team_frame(1.0, -0.5, 0.25, field.SKYBLUE), field.SKYBLUE) == pytest.approx(
        (1.0, -0.5, 0.25 + 2 * math.pi)
    )
    with pytest.raises(ValueError, match="goal colour must be 'yellow' or 'skyblue', got 'blue'"):
        field.defended_goal("blue", first_half=False)


def sky_blue_localizers() -> list:
    ours = LandmarkMap(field.SKYBLUE)
    mcl = MonteCarloLocalization(*tiny_params(2000), landmarks=ours)  # spread over the whole carpet at first
    srl = SensorResettingLocalization(*tiny_params(2000), SRLParams(), landmarks=ours)
    return [SLoc(SLocParams(input="me"), ours), SLoc(SLocParams(input="raw"), ours), mcl, srl]


def test_a_sky_blue_team_localizes_in_its_own_frame():
    """The simulator's percepts of a robot at `truth` (yellow frame): every localizer on the sky-blue map finds
    the robot at the same place in the sky-blue team's frame, and says which frame it is in."""
    truth = Pose2D(1.2, -0.7, 2.6)  # in the sky-blue team's half, facing its goal (the simulator's +x)
    me, model = MyEnvironment(MEParams(), LandmarkMap(field.SKYBLUE)), SimulatedPercepts(seed=5)
    localizers = sky_blue_localizers()
    for k in range(int(6 * FPS)):
        pan = math.radians(80) * math.sin(2 * math.pi * k / FPS / 4)  # the head scans
        percepts, lines = model.sense(k / FPS, k, truth, pan)
        env = me.update(percepts, ORIGIN)
        estimates = [loc.update(env, percepts, lines, ORIGIN) for loc in localizers]
    ours = on_skyblue(truth)
    for est in estimates:
        assert est.defending == field.SKYBLUE, est.localizer
        assert math.hypot(est.x - ours.x, est.y - ours.y) < 0.2, est.localizer
        assert angle_error(est.theta, ours.theta) < 0.15, est.localizer
    particles = localizers[2].particles(1.0)
    assert particles.defending == field.SKYBLUE
    assert abs(float(np.average(particles.x, weights=particles.weight)) - ours.x) < 0.2


def test_changing_ends_turns_every_localizers_estimate_with_the_frame():
    """At half time the robot stays where it is; the map and its frame turn half a turn, and so does the estimate:
    the first update on the new map already agrees with what is seen (MCL could not find itself otherwise)."""
    truth = Pose2D(-0.8, 0.5, 0.4)
    localizers = [SLoc(SLocParams(input="raw")), MonteCarloLocalization(*tiny_params(300)),
                  SensorResettingLocalization(*tiny_params(300), SRLParams())]
    for loc in localizers:
        loc.reset(PoseEstimate(0.0, truth.x, truth.y, truth.theta, 0.9, loc.name))
        loc.update(None, exact_percepts(truth, None, 0.0, 0), None, ORIGIN)
        loc.use_map(LandmarkMap(field.SKYBLUE))
        est = loc.update(None, exact_percepts(truth, None, 1 / FPS, 1), None, ORIGIN)
        ours = on_skyblue(truth)
        assert est.defending == field.SKYBLUE, loc.name
        assert math.hypot(est.x - ours.x, est.y - ours.y) < 0.1, loc.name
        assert angle_error(est.theta, ours.theta) < 0.1, loc.name
        loc.use_map(DEFAULT_MAP)  # and back for the second half of the next game
        est = loc.update(None, exact_percepts(truth, None, 2 / FPS, 2), None, ORIGIN)
        assert est.defending == field.YELLOW and math.hypot(est.x - truth.x, est.y - truth.y) < 0.1, loc.name


def test_a_reset_from_an_estimate_of_the_other_frame_turns_it_and_the_switch_passes_the_map_on():
    truth = Pose2D(-0.8, 0.5, 0.4)
    yellow = PoseEstimate(0.0, truth.x, truth.y, truth.theta, 1.0, "sloc")
    sloc = SLoc(SLocParams(), LandmarkMap(field.SKYBLUE))
    sloc.reset(yellow)
    ours = on_skyblue(truth)
    assert (sloc.x, sloc.y, sloc.theta) == pytest.approx((ours.x, ours.y, ours.theta))
    switch = LocalizerSwitch()
    switch.update(None, exact_percepts(truth), None, ORIGIN)
    switch.use_map(LandmarkMap(field.SKYBLUE))
    assert switch.estimate.defending == field.SKYBLUE and switch.estimate.x == pytest.approx(-switch.active.x)
    mcl = switch.select("mcl")  # made after the change of ends: on the sky-blue map, from the turned estimate
    assert mcl.landmarks.defending == field.SKYBLUE
    est = switch.update(None, exact_percepts(truth, None, 1 / FPS, 1), None, ORIGIN)
    assert est.defending == field.SKYBLUE and math.hypot(est.x - ours.x, est.y - ours.y) < 0.3


def test_my_environment_keeps_its_windows_when_the_ends_change():
    truth = Pose2D(0.3, 0.2, -1.0)
    me = MyEnvironment(MEParams())
    for k in range(5):
        before = me.update(exact_percepts(truth, None, k / FPS, k), ORIGIN)
    me.use_map(LandmarkMap(field.SKYBLUE))
    after = me.update(Percepts(5 / FPS, 5), ORIGIN)  # nothing seen this frame: the windows answer
    assert [(o.name, round(o.distance, 9)) for o in after.objects] == [(o.name, round(o.distance, 9))
                                                                         for o in before.objects]
