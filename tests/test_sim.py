"""The simulator (sim/) against real PyBullet: geometry, conventions, standing, camera, labels, ball, lockstep."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocol import field
from protocol import robot as spec
from protocol.messages import GroundTruth, JointTargets, SensorFrame
from protocol.posture import STAND_PAW_AHEAD, stand_body_pose, stand_pose
from sim.body import SimBody
from sim.camera import radial_distortion
from sim.config import SimConfig, SimConfigError
from sim.labels import BEACON_BAND_LABELS, Label, LabelMap
from sim.robot import total_mass

J = spec.JOINT_INDEX


def held(pose: np.ndarray, frames: int = 5) -> JointTargets:
    """`frames` motion frames of the same joint targets."""
    return JointTargets(positions=np.tile(np.asarray(pose, dtype=np.float32), (frames, 1)))


def with_joint(**angles: float) -> np.ndarray:
    """The stand pose with some joints changed (rad)."""
    pose = stand_pose()
    for name, angle in angles.items():
        pose[J[name]] = angle
    return pose


def link_point(body: SimBody, joint: str, offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """World position of a point (in the link frame) of the link that `joint` moves."""
    state = body.client.getLinkState(body.robot.body, body.robot.joint_ids[J[joint]], computeForwardKinematics=True)
    rot = np.array(body.client.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    return np.array(state[4]) + rot @ np.array(offset)


def paw(body: SimBody, leg: str) -> np.ndarray:
    return link_point(body, f"{leg}_knee", (0.0, 0.0, -spec.lower_leg_length(leg)))


def set_joints(body: SimBody, pose: np.ndarray) -> None:
    for jid, angle in zip(body.robot.joint_ids, pose):
        body.client.resetJointState(body.robot.body, jid, float(angle))


@pytest.fixture(scope="module")
def still() -> SimBody:
    """A body that is never stepped, for kinematic checks (robot at the origin, facing +x)."""
    body = SimBody(SimConfig(camera=False, start_pose=(0.0, 0.0, 0.0), ball=(2.0, 1.0)))
    yield body
    body.close()


# --- config -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"physics_hz": 300}, "physics_hz"),
        ({"physics_hz": 0}, "physics_hz"),
        ({"noise_sigma": -1.0}, "noise_sigma"),
        ({"distortion": float("nan")}, "distortion"),
        ({"camera": 1}, "camera"),
        ({"seed": -3}, "seed"),
        ({"start_pose": (0.0, 0.0)}, "start_pose"),
        ({"start_pose": (9.0, 0.0, 0.0)}, "start_pose[0]"),
        ({"ball": (0.0, "a")}, "ball[1]"),
    ],
)
def test_config_errors_name_the_field(changes: dict, name: str) -> None:
    with pytest.raises(SimConfigError) as err:
        SimConfig(**changes)
    assert err.value.field == name
    assert f"SimConfig.{name}" in str(err.value)


def test_config_defaults_are_valid() -> None:
    cfg = SimConfig()
    assert cfg.physics_hz % 125 == 0
    assert cfg.replace(seed=3).seed == 3


# --- the robot ----------------------------------------------------------------------------


def test_joints_mass_and_limits_come_from_protocol(still: SimBody) -> None:
    c, robot = still.client, still.robot
    assert len(robot.joint_ids) == spec.NUM_JOINTS
    for jid, joint in zip(robot.joint_ids, spec.JOINTS):
        info = c.getJointInfo(robot.body, jid)
        assert info[1].decode() == joint.name
        assert info[2] == c.JOINT_REVOLUTE
        assert info[8] == pytest.approx(joint.lower) and info[9] == pytest.approx(joint.upper)
        assert info[11] == pytest.approx(joint.max_speed)
    mass = sum(c.getDynamicsInfo(robot.body, link)[0] for link in range(-1, c.getNumJoints(robot.body)))
    assert mass == pytest.approx(spec.MASS_TOTAL) == pytest.approx(total_mass())


def test_stand_pose_puts_the_paws_on_the_carpet_ahead_of_the_shoulders(still: SimBody) -> None:
    still.place_robot(0.0, 0.0, 0.0)
    pose = stand_pose()
    assert pose.dtype == np.float32 and pose.shape == (spec.NUM_JOINTS,)
    assert all(j.lower <= a <= j.upper for j, a in zip(spec.JOINTS, pose))
    height, pitch = stand_body_pose()
    assert pitch == pytest.approx(0.2487, abs=1e-3)  # rUNSWift's body tilt
    for leg in spec.LEGS:
        shoulder = link_point(still, f"{leg}_rotator")
        expected = spec.STAND_FRONT_SHOULDER_HEIGHT if leg.endswith("f") else spec.STAND_HIND_SHOULDER_HEIGHT
        assert shoulder[2] == pytest.approx(expected + 0.001, abs=1e-4)
        p = paw(still, leg)
        assert p[2] == pytest.approx(spec.PAW_RADIUS + 0.001, abs=1e-4)
        assert p[0] - shoulder[0] == pytest.approx(STAND_PAW_AHEAD, abs=1e-4)


@pytest.mark.parametrize(
    ("joint", "angle", "point", "axis", "sign"),
    [
        ("lf_rotator", 0.4, "paw", 0, +1),  # positive swings the paw forward
        ("rh_rotator", 0.4, "paw", 0, +1),
        ("lf_abductor", 0.4, "paw", 1, +1),  # outwards: +y on the left
        ("rf_abductor", 0.4, "paw", 1, -1),  # outwards: -y on the right
        ("lf_knee", 0.6, "paw", 0, +1),  # front elbow points back: the paw comes forward
        ("lh_knee", 0.6, "paw", 0, -1),  # hind knee points forward: the paw goes back
        ("head_tilt", -0.6, "camera", 2, -1),  # tilt only lowers
        ("head_pan", 0.6, "camera", 1, +1),  # pan positive turns left
        ("head_nod", 0.4, "camera", 2, +1),  # nod positive lifts the head
        ("tail_tilt", 1.0, "tail", 2, +1),  # positive lifts
        ("tail_pan", 0.6, "tail", 1, +1),  # positive to the left
        ("mouth", -0.9, "jaw", 2, -1),  # negative opens
    ],
)
def test_joint_sign_conventions(still: SimBody, joint: str, angle: float, point: str, axis: int, sign: int) -> None:
    """Each joint moves its end the way protocol/robot.py documents (robot facing +x, left is +y)."""
    leg = joint[:2]

    def where() -> np.ndarray:
        if point == "paw":
            return paw(still, leg)
        if point == "camera":
            pos, rot = still.robot.head_pose()
            return pos + rot @ np.array([spec.CAMERA_FORWARD + 1.0, 0.0, 0.0])  # a point 1 m ahead of the camera
        if point == "tail":
            return link_point(still, "tail_pan", (-0.08, 0.0, 0.0))
        return link_point(still, "mouth", (0.035, 0.0, 0.0))

    base = np.array([j.clamp(0.0) for j in spec.JOINTS])  # straight legs, head ahead, tail back, mouth shut
    still.client.resetBasePositionAndOrientation(still.robot.body, [0, 0, 0.5], [0, 0, 0, 1])
    set_joints(still, base)
    before = where()
    moved = base.copy()
    moved[J[joint]] = base[J[joint]] + angle
    set_joints(still, moved)
    after = where()
    assert sign * (after[axis] - before[axis]) > 0.005, (before, after)


# --- standing, accelerometer, lockstep ---------------------------------------------------------


@pytest.mark.parametrize("hz", [250, 500, 1000])
def test_robot_stands_ten_seconds_and_feels_gravity(hz: int) -> None:
    with SimBody(SimConfig(camera=False, physics_hz=hz, start_pose=(-1.0, 0.5, 0.3))) as body:
        pose = stand_pose()
        heights, tilts, accels = [], [], []
        while body.time < 10.0:
            body.write(held(pose))
            frame = body.read()
            truth = body.ground_truth()
            heights.append(truth.robot_height)
            tilts.append((truth.robot_roll, truth.robot_pitch))
            accels.append(frame.accel)
        height, pitch = stand_body_pose()
        assert 0.09 < min(heights) and max(heights) < 0.13, (min(heights), max(heights))
        rolls, pitches = np.array(tilts).T
        assert np.abs(rolls).max() < 0.05
        assert np.abs(pitches - pitch).max() < 0.05
        end = body.ground_truth().robot
        assert math.hypot(end.x + 1.0, end.y - 0.5) < 0.01 and abs(end.theta - 0.3) < 0.02  # no creeping away
        a = np.array(accels[len(accels) // 2 :])
        assert a.dtype == np.float32
        mean = a.mean(axis=0)
        assert np.linalg.norm(mean) == pytest.approx(9.81, abs=0.1)
        assert mean[2] == pytest.approx(9.81 * math.cos(truth.robot_pitch), abs=0.15)  # ~ +9.81 on z, body tilted
        assert mean[0] == pytest.approx(-9.81 * math.sin(truth.robot_pitch), abs=0.15)
        assert abs(mean[1]) < 0.1


def test_lockstep_timing_and_target_queue() -> None:
    with SimBody(SimConfig(camera=False)) as body:
        first = body.read()
        assert (first.frame, first.time) == (0, 0.0)
        assert isinstance(first, SensorFrame) and first.image is None and body.labels is None
        assert first.joints.shape == (spec.NUM_JOINTS,) and first.joints.dtype == np.float32
        pan = with_joint(head_pan=1.0)
        body.write(held(pan, 3))
        assert body.pending == 3
        frames = [body.read() for _ in range(30)]
        assert [f.frame for f in frames] == list(range(1, 31))
        hz = body.config.physics_hz
        assert [f.time for f in frames] == [math.ceil(k * hz / 30) / hz for k in range(1, 31)]
        assert body.pending == 0
        # The pan target is held after the queue ran out; the joint moved at its maximum speed.
        speed = spec.JOINTS[J["head_pan"]].max_speed
        assert frames[0].joints[J["head_pan"]] == pytest.approx(speed * frames[0].time, rel=0.05)
        assert frames[-1].joints[J["head_pan"]] == pytest.approx(1.0, abs=0.01)


def test_write_checks_shape_and_clamps_to_the_joint_ranges() -> None:
    with SimBody(SimConfig(camera=False)) as body:
        with pytest.raises(ValueError, match="shape"):
            body.write(JointTargets(positions=np.zeros((2, 17), dtype=np.float32)))
        with pytest.raises(ValueError, match="finite"):
            body.write(JointTargets(positions=np.full((1, 18), np.nan, dtype=np.float32)))
        body.write(held(with_joint(head_pan=5.0, head_tilt=1.0), 40))
        for _ in range(12):
            frame = body.read()
        assert frame.joints[J["head_pan"]] == pytest.approx(spec.JOINTS[J["head_pan"]].upper, abs=0.02)
        assert frame.joints[J["head_tilt"]] == pytest.approx(0.0, abs=0.02)
    with pytest.raises(RuntimeError):
        body.read()


def test_simbody_is_a_player_body() -> None:
    from player.body import Body

    with SimBody(SimConfig(camera=False)) as body:
        assert isinstance(body, Body)
        assert isinstance(body.ground_truth(), GroundTruth)


# --- determinism ---------------------------------------------------------------------------------


def _run(bodies: list[SimBody], frames: int) -> list[list[tuple[SensorFrame, GroundTruth]]]:
    """Step the bodies interleaved with the same changing targets (head sweep, legs shifting)."""
    out: list[list[tuple[SensorFrame, GroundTruth]]] = [[] for _ in bodies]
    for k in range(frames):
        pose = with_joint(head_pan=0.8 * math.sin(k / 5), lf_rotator=stand_pose()[J["lf_rotator"]] + 0.1 * math.sin(k))
        for body, record in zip(bodies, out):
            body.write(held(pose))
            record.append((body.read(), body.ground_truth()))
    return out


def test_same_seed_same_run_other_seed_other_noise() -> None:
    cfg = SimConfig(seed=7, start_pose=(-0.6, 0.1, 0.1))
    bodies = [SimBody(cfg), SimBody(cfg), SimBody(cfg.replace(seed=8))]
    try:
        a, b, c = _run(bodies, 20)
    finally:
        for body in bodies:
            body.close()
    assert all(fa == fb and ta == tb for (fa, ta), (fb, tb) in zip(a, b))  # bit-identical (arrays by content)
    assert all(ta == tc for (_, ta), (_, tc) in zip(a, c))  # the physics does not depend on the seed
    assert any(not np.array_equal(fa.image, fc.image) for (fa, _), (fc, _) in zip(a, c))
    assert any(not np.array_equal(fa.accel, fc.accel) for (fa, _), (fc, _) in zip(a, c))
    assert a[-1][1].robot != a[0][1].robot  # something moved


# --- camera and labels -------------------------------------------------------------------------


def look(pose: tuple[float, float, float], nod: float = 0.0, **cfg: object) -> tuple[SensorFrame, np.ndarray]:
    """The image and labels of a robot standing at `pose` (ball at the centre spot) after a few frames."""
    with SimBody(SimConfig(start_pose=pose, **cfg)) as body:  # type: ignore[arg-type]
        body.write(held(with_joint(head_nod=nod), 20))
        for _ in range(4):
            frame = body.read()
        assert body.labels is not None
        return frame, body.labels


def test_camera_image_is_plausible_yuv() -> None:
    frame, labels = look((-1.0, 0.0, 0.0))
    img = frame.image
    assert img is not None and img.shape == (spec.CAMERA_HEIGHT, spec.CAMERA_WIDTH, 3) and img.dtype == np.uint8
    assert labels.shape == img.shape[:2] and labels.dtype == np.uint8
    y, u, v = (img[..., i].astype(float) for i in range(3))
    assert y.std() > 10 and 30 < y.mean() < 200
    assert 16 <= np.percentile(u, 1) and np.percentile(u, 99) <= 240
    assert 16 <= np.percentile(v, 1) and np.percentile(v, 99) <= 240
    carpet = labels == Label.FIELD
    assert carpet.mean() > 0.3
    assert np.median(v[carpet]) < 110 and np.median(u[carpet]) < 125  # green: low chroma on both
    lines = labels == Label.LINE
    assert lines.sum() > 50 and np.median(y[lines]) > np.median(y[carpet]) + 80


@pytest.mark.parametrize(
    ("pose", "nod", "expected"),
    [
        ((-1.9, 0.0, math.pi), 0.0, {Label.GOAL_YELLOW: "yellow"}),  # facing the yellow goal at -x
        ((1.9, 0.0, 0.0), 0.0, {Label.GOAL_SKYBLUE: "skyblue"}),
        ((-1.35, 0.6, math.pi / 2), 0.35, {Label.BEACON_PINK: "pink", Label.BEACON_YELLOW: "yellow"}),
        ((1.35, -0.6, -math.pi / 2), 0.35, {Label.BEACON_PINK: "pink", Label.BEACON_SKYBLUE: "skyblue"}),
        ((-0.5, 0.0, 0.0), 0.0, {Label.BALL: "orange"}),
    ],
)
def test_labels_show_the_objects_in_their_colours(pose: tuple, nod: float, expected: dict) -> None:
    frame, labels = look(pose, nod)
    img = frame.image.astype(float)
    for label, colour in expected.items():
        mask = labels == label
        assert mask.sum() > 100, f"{label.name}: {mask.sum()} pixels"
        y, u, v = np.median(img[mask], axis=0)
        if colour == "yellow":
            assert u < 100 and v > 135 and y > 100
        elif colour == "skyblue":
            assert u > 145 and v < 110
        elif colour == "pink":
            assert v > 165 and u > 115
        elif colour == "orange":
            assert v > 175 and u < 110
    if Label.BEACON_PINK in expected:
        white = labels == Label.BEACON_WHITE
        assert white.sum() > 100 and np.median(img[white][:, 0]) > 140
        # Bands stacked as protocol.field says: white at the bottom, the top band's colour on top.
        beacon = min(field.BEACONS, key=lambda b: math.hypot(b.x - pose[0], b.y - pose[1]))
        rows = {lab: np.nonzero(labels == lab)[0].mean() for lab in expected if lab != Label.BALL}
        assert rows[BEACON_BAND_LABELS[beacon.bands[2]]] == min(rows.values())  # image rows grow downwards


def test_clean_image_and_radial_distortion() -> None:
    clean, _ = look((-1.0, 0.0, 0.0), distortion=0.0, noise_sigma=0.0)
    noisy, _ = look((-1.0, 0.0, 0.0), distortion=0.0, noise_sigma=4.0)
    diff = noisy.image.astype(float) - clean.image.astype(float)
    assert 2.5 < diff.std() < 5.0 and abs(diff.mean()) < 0.5
    gain, offset = radial_distortion(spec.CAMERA_WIDTH, spec.CAMERA_HEIGHT, 1.0)
    centre, corner = (spec.CAMERA_HEIGHT // 2, spec.CAMERA_WIDTH // 2), (0, 0)
    assert gain[centre][0] == pytest.approx(1.0, abs=1e-3) and gain[corner][0] < 0.8  # darker towards the corners
    grey = 128 * gain[corner] + offset[corner]
    assert grey[1] > 133 and grey[2] < 128  # and tinted blue
    none_gain, none_offset = radial_distortion(spec.CAMERA_WIDTH, spec.CAMERA_HEIGHT, 0.0)
    assert np.all(none_gain == 1.0) and np.all(none_offset == 0.0)


def test_label_map_bodies_links_and_background() -> None:
    labels = LabelMap()
    labels.add(3, Label.BALL)
    labels.add(5, Label.BEACON_WHITE)
    labels.add(5, Label.BEACON_PINK, link=1)
    seg = np.array([[-1, 3, 5], [5 + (2 << 24), 9, 3 + (4 << 24)]], dtype=np.int32)
    expected = [[Label.UNKNOWN, Label.BALL, Label.BEACON_WHITE], [Label.BEACON_PINK, Label.UNKNOWN, Label.BALL]]
    assert labels.convert(seg).tolist() == expected
    assert labels.label_of(5, 1) == Label.BEACON_PINK and labels.label_of(5) == Label.BEACON_WHITE


# --- ball and odometry ------------------------------------------------------------------------------


def test_ball_rolls_and_stops_on_the_carpet() -> None:
    with SimBody(SimConfig(camera=False, start_pose=(-2.0, -1.5, 0.0), ball=(-1.0, 0.5))) as body:
        body.place_ball(-1.0, 0.5, vx=1.0)
        body.read()
        assert body.ground_truth().ball_velocity[0] == pytest.approx(1.0, abs=0.02)
        while body.time < 6.0:
            body.read()
        truth = body.ground_truth()
        assert 1.0 < truth.ball[0] + 1.0 < 2.0, truth.ball
        assert truth.ball[1] == pytest.approx(0.5, abs=0.02)
        assert truth.ball[2] == pytest.approx(field.BALL_RADIUS, abs=1e-3)
        assert np.linalg.norm(truth.ball_velocity) < 0.005


def test_ball_rolled_at_the_robot_is_stopped_by_it() -> None:
    with SimBody(SimConfig(camera=False, start_pose=(0.0, 0.0, 0.0), ball=(0.6, 0.0))) as body:
        body.place_ball(0.6, 0.0, vx=-1.0)
        while body.time < 1.5:
            body.read()
        truth = body.ground_truth()
        assert 0.05 < truth.ball[0] < 0.3 and abs(truth.ball_velocity[0]) < 0.05, truth.ball
        assert truth.robot_height > 0.09  # still standing


def test_place_robot_teleports_it() -> None:
    with SimBody(SimConfig(camera=False)) as body:
        body.read()
        body.place_robot(1.0, 1.0, 1.0)
        body.read()
        assert body.ground_truth().robot.x == pytest.approx(1.0, abs=0.01)
