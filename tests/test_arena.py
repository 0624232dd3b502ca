"""The many-robot world (sim/arena.py): placement, collisions, uniforms, determinism, hold modes, bad input.

Real PyBullet throughout; robots walk with the player's own motion engine (station.player_controllers).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from protocol import codec, field
from protocol import robot as spec
from protocol.messages import HeadRequest, JointTargets, MotionRequest, WorldTruth
from protocol.posture import stand_body_pose, stand_pose
from sim.arena import Arena, ArenaConfig, ArenaConfigError, PlacementError, RobotId
from sim.labels import Label
from sim.render_pool import build_mirror
from sim.robot_driver import MAX_QUEUED, stand_row
from station.player_controllers import STAND, MotionController

RED1, RED2, BLUE1, BLUE2 = RobotId("red", 1), RobotId("red", 2), RobotId("blue", 1), RobotId("blue", 2)


def walk(forward: float, turn: float = 0.0) -> MotionRequest:
    return MotionRequest(forward, 0.0, turn, HeadRequest(), special_action="")


def drive(arena: Arena, requests: dict[RobotId, MotionRequest], seconds: float) -> list[WorldTruth]:
    """Each robot in `requests` driven by its own MotionManager for `seconds` s; the truth of every frame."""
    controllers = {rid: MotionController(request=request) for rid, request in requests.items()}
    arena.advance()
    for rid, controller in controllers.items():
        controller.start(arena.sense(rid))
    truths = []
    for _ in range(round(seconds * spec.CAMERA_FPS)):
        for rid, controller in controllers.items():
            arena.write(rid, controller.step(arena.sense(rid)))
        arena.advance()
        truths.append(arena.truth())
    return truths


def robot(truth: WorldTruth, rid: RobotId):  # noqa: ANN201 - a RobotTruth
    return next(r for r in truth.robots if (r.colour, r.number) == (rid.colour, rid.number))


@pytest.fixture(scope="module")
def kickoff() -> WorldTruth:
    with Arena(ArenaConfig(camera=False)) as arena:
        arena.advance()
        for _ in range(30):  # 1 s standing: nobody falls, nobody drifts
            arena.advance()
        return arena.truth()


# --- placement ---------------------------------------------------------------------------------------------


def test_kickoff_setup_puts_each_team_in_its_half_and_the_goalies_in_their_goal_areas(kickoff: WorldTruth) -> None:
    assert [(r.colour, r.number) for r in kickoff.robots] == [(c, n) for c in ("red", "blue") for n in range(1, 5)]
    hx = field.FIELD_LENGTH / 2
    for r in kickoff.robots:
        assert not r.fallen, r
        own_half = -1.0 if r.colour == "red" else 1.0  # red defends the yellow goal at -x
        assert own_half * r.pose.x > 0.1, r
        facing = 0.0 if r.colour == "red" else math.pi
        assert abs(math.remainder(r.pose.theta - facing, 2 * math.pi)) < 0.1, r
        if r.number == 1:
            assert hx - field.PENALTY_BOX_DEPTH < abs(r.pose.x) < hx and abs(r.pose.y) < field.PENALTY_BOX_WIDTH / 2
    nearest = min(kickoff.robots, key=lambda r: math.hypot(r.pose.x, r.pose.y))
    assert (nearest.colour, nearest.number) == ("red", 2), "red kicks off by default"
    assert kickoff.ball[:2] == pytest.approx((0.0, 0.0), abs=1e-3)


def test_blue_kicks_off_when_told() -> None:
    with Arena(ArenaConfig(red=2, blue=2, camera=False, kick_off="blue")) as arena:
        arena.advance()
        nearest = min(arena.truth().robots, key=lambda r: math.hypot(r.pose.x, r.pose.y))
        assert (nearest.colour, nearest.number) == ("blue", 2)


def test_a_placement_file_places_the_robots_it_names_and_the_ball(tmp_path: Path) -> None:
    path = tmp_path / "placement.toml"
    path.write_text("[red.2]\nx = 1.0\ny = -0.5\ntheta = 1.5\n[ball]\nx = 0.5\ny = 0.25\n")
    with Arena(ArenaConfig(red=2, blue=1, camera=False, placement=path)) as arena:
        arena.advance()
        truth = arena.truth()
        moved = robot(truth, RED2)
        assert (moved.pose.x, moved.pose.y, moved.pose.theta) == pytest.approx((1.0, -0.5, 1.5), abs=2e-3)
        assert robot(truth, RED1).pose.x == pytest.approx(field.kickoff_position(1, True)[0], abs=2e-3)
        assert truth.ball[:2] == pytest.approx((0.5, 0.25), abs=1e-3)


@pytest.mark.parametrize(
    ("text", "names"),
    [
        ("[red.2\nx = 1", "not TOML"),
        ("[red.5]\nx = 0.0\ny = 0.0\n", "[red.5]"),
        ("[blue.2]\nx = 0.0\ny = 0.0\n", "[blue.2]"),  # blue has one robot here
        ("[red.1]\nx = 9.0\ny = 0.0\n", "[red.1]: x"),
        ("[red.1]\nx = nan\ny = 0.0\n", "[red.1]: x"),
        ("[red.1]\nx = 0.0\n", "[red.1]: y is missing"),
        ("[red.1]\nx = 0.0\ny = 0.0\nz = 1.0\n", "[red.1]: unknown key 'z'"),
        ("[ball]\nx = 'middle'\ny = 0.0\n", "[ball]: x"),
        ("[green.1]\nx = 0.0\ny = 0.0\n", "[green]"),
        ("kick_off = 'yellow'\n", "kick_off"),
    ],
)
def test_a_bad_placement_file_is_refused_naming_the_file_and_the_entry(tmp_path: Path, text: str, names: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(PlacementError) as error:
        Arena(ArenaConfig(red=2, blue=1, camera=False, placement=path))
    assert str(path) in str(error.value) and names in str(error.value)


def test_bad_configs_name_the_field() -> None:
    for changes, name in (
        ({"red": 5}, "red"),
        ({"blue": -1}, "blue"),
        ({"physics_hz": 300}, "physics_hz"),
        ({"kick_off": "green"}, "kick_off"),
        ({"noise_sigma": float("nan")}, "noise_sigma"),
    ):
        with pytest.raises(ArenaConfigError, match=rf"ArenaConfig\.{name}"):
            ArenaConfig(**changes)  # type: ignore[arg-type]


# --- physics between robots --------------------------------------------------------------------------------


def test_two_robots_walked_into_each_other_stay_apart() -> None:
    """Head on, they meet, push and slide off each other; their bodies never sink into each other."""
    with Arena(ArenaConfig(red=2, blue=2, camera=False)) as arena:
        arena.place_ball(0.0, 1.5)
        arena.place_robot(RED2, -0.35, 0.0, 0.0)
        arena.place_robot(BLUE2, 0.35, 0.0, math.pi)
        red, blue = arena.body_id(RED2), arena.body_id(BLUE2)
        closest: list[float] = []
        controllers = {rid: MotionController(request=walk(0.2)) for rid in (RED2, BLUE2)}
        arena.advance()
        for rid, controller in controllers.items():
            controller.start(arena.sense(rid))
        for _ in range(4 * 30):
            for rid, controller in controllers.items():
                arena.write(rid, controller.step(arena.sense(rid)))
            arena.advance()
            points = arena.client.getClosestPoints(red, blue, 0.05)
            closest.append(min((p[8] for p in points), default=0.05))  # m, negative: penetration
        truth = arena.truth()
    assert min(closest) < 0.002, "they met"
    assert min(closest) > -0.01, f"their bodies sank {-min(closest) * 1000:.1f} mm into each other"
    assert not robot(truth, RED2).fallen and not robot(truth, BLUE2).fallen


def test_a_robot_pushes_the_ball() -> None:
    with Arena(ArenaConfig(red=1, blue=1, camera=False)) as arena:
        arena.place_robot(RED1, -0.6, 0.0, 0.0)
        arena.place_ball(-0.35, 0.0)
        truths = drive(arena, {RED1: walk(0.2)}, 4.0)
    assert truths[-1].ball[0] > -0.15, f"the ball went from -0.35 to {truths[-1].ball[0]:.3f} m"


# --- uniforms ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("colour", "label"), [("red", Label.ROBOT_RED), ("blue", Label.ROBOT_BLUE)])
def test_a_robot_in_front_of_a_camera_shows_its_uniform(colour: str, label: Label) -> None:
    """Red pixels (high V) or blue ones (high U) where the labels say the uniform is, darker than the ball."""
    watcher, shown = (BLUE1, RED1) if colour == "red" else (RED1, BLUE1)
    with Arena(ArenaConfig(red=1, blue=1, seed=1)) as arena:
        arena.place_ball(0.7, -0.25)
        arena.place_robot(watcher, 0.0, 0.0, 0.0)
        arena.place_robot(shown, 0.55, 0.05, math.pi / 2)  # side on, 0.55 m ahead
        arena.advance()
        image, labels = arena.sense(watcher).image, arena.labels(watcher)
    assert image is not None and labels is not None
    patch, ball = labels == label, labels == Label.BALL
    assert patch.sum() > 200 and ball.sum() > 200, (patch.sum(), ball.sum())
    other = Label.ROBOT_BLUE if label == Label.ROBOT_RED else Label.ROBOT_RED
    assert not (labels == other).any()
    y, u, v = (np.median(image[..., c][patch]) for c in range(3))
    if colour == "red":
        assert v > 170 and u < 128, (y, u, v)
    else:
        assert u > 155 and v < 128, (y, u, v)
    assert y < np.median(image[..., 0][ball]) - 25, "the uniform is darker than the ball"


def test_a_uniform_sits_on_its_torso_however_the_robot_stands() -> None:
    """The uniform's link frame is the torso's (a base's PyBullet pose is its inertial frame's, which the uniform
    has on its top patch, 42 mm above the torso's centre: copying poses alone put the uniform that much too low)."""
    world, (robot,) = build_mirror(["red"], 250)
    client, uniform = world.client, robot.uniform_body
    assert uniform is not None
    try:
        robot.reset(0.3, -0.2, 0.7, stand_row(), roll=0.4)
        robot.dress()
        inertial_pos, inertial_quat = client.getDynamicsInfo(uniform, -1)[3:5]
        pos, quat = client.multiplyTransforms(
            *client.getBasePositionAndOrientation(uniform), *client.invertTransform(inertial_pos, inertial_quat)
        )
        torso_pos, torso_quat = client.getBasePositionAndOrientation(robot.body)
    finally:
        client.disconnect()
    assert np.allclose(pos, torso_pos, atol=1e-6), (pos, torso_pos)
    assert np.allclose(np.abs(np.dot(quat, torso_quat)), 1.0, atol=1e-9), (quat, torso_quat)


def test_a_robot_side_on_shows_its_whole_uniform_where_it_stood_before_the_uniform_became_a_body() -> None:
    """The staged scene's picture as before the uniform was its own body (issue 14's merge): 4164 uniform pixels,
    rows 34-114 (42 mm too low it showed 1675, rows 94-142)."""
    with Arena(ArenaConfig(red=1, blue=1, seed=1)) as arena:
        arena.place_ball(-2.0, 1.5)
        arena.place_robot(BLUE1, 0.0, 0.0, 0.0)
        arena.place_robot(RED1, 0.45, 0.0, math.pi / 2)
        for _ in range(8):
            arena.advance()
        arena.sense(BLUE1)
        labels = arena.labels(BLUE1)
    assert labels is not None
    patch = labels == Label.ROBOT_RED
    rows = np.nonzero(patch.any(axis=1))[0]
    assert abs(int(patch.sum()) - 4164) < 0.05 * 4164, patch.sum()
    assert abs(rows.min() - 34) <= 3 and abs(rows.max() - 114) <= 3, (rows.min(), rows.max())


# --- time, determinism, holds ------------------------------------------------------------------------------


def scripted_run(seed: int, camera: bool = False, workers: int = 0, seconds: float = 1.0) -> tuple[list, list]:
    """A scripted run: the truth (encoded) of every frame, and the last frame's senses (encoded, with the images
    if `camera`) and label images."""
    requests = {RED2: walk(0.15, 0.3), BLUE2: walk(0.1, -0.2)}
    config = ArenaConfig(red=2, blue=2, seed=seed, camera=camera, render_workers=workers)
    with Arena(config) as arena:
        truths = [codec.encode(t) for t in drive(arena, requests, seconds)]
        senses = [codec.encode(arena.sense(rid)) for rid in arena.robots]
        labels = [arena.labels(rid) for rid in arena.robots]
    return truths, senses + [b"" if a is None else a.tobytes() for a in labels]


def test_one_seed_gives_the_same_truth_byte_for_byte_and_another_seed_other_sensor_noise() -> None:
    truths, senses = scripted_run(7)
    again_truths, again_senses = scripted_run(7)
    assert truths == again_truths and senses == again_senses
    other_truths, other_senses = scripted_run(8)
    # The arena's physics draws no noise: the same targets give the same truth whatever the seed, so "two seeds
    # give different truth" is for the match level (players' noise changes their targets); here only the
    # accelerometer's noise differs.
    assert other_truths == truths
    assert all(a != b for a, b in zip(senses[:4], other_senses[:4]))


def test_with_cameras_one_seed_gives_the_same_images_in_process_and_with_a_render_worker() -> None:
    """The same seed and calls: the same truth, images, labels and accelerometer, byte for byte, twice in
    process and once with a render worker drawing the cameras."""
    here = scripted_run(7, camera=True, seconds=0.5)
    assert len(here[1][0]) > spec.CAMERA_WIDTH * spec.CAMERA_HEIGHT * 3, "the senses carry images"
    assert scripted_run(7, camera=True, seconds=0.5) == here
    assert scripted_run(7, camera=True, workers=1, seconds=0.5) == here


@pytest.mark.parametrize("physics_hz", [250, 500])
def test_each_robot_runs_its_own_queue_one_row_per_8_ms_motion_frame(physics_hz: int) -> None:
    """Camera frame 1 is at step ceil(hz / 30): 9 steps at 250 Hz, 17 at 500 Hz, 5 motion frames either way
    (steps 0, 2, .. 8 or 0, 4, .. 16); each robot's queue loses 5 rows, whatever the others hold."""
    with Arena(ArenaConfig(red=2, blue=1, camera=False, physics_hz=physics_hz)) as arena:
        arena.advance()  # frame 0, at step 0: no motion frame yet
        queued = {RED1: 12, RED2: 7, BLUE1: 30}
        for rid, rows in queued.items():
            arena.write(rid, JointTargets(positions=np.tile(stand_pose(), (rows, 1))))
        arena.advance()
        assert {rid: arena.pending(rid) for rid in queued} == {rid: rows - 5 for rid, rows in queued.items()}


def test_a_robot_held_limp_stays_limp_when_placed() -> None:
    """A referee moving a robot without a player: held limp, it is placed and sinks again; held standing, it
    stands where it was put."""
    with Arena(ArenaConfig(red=2, blue=0, camera=False)) as arena:
        arena.hold(RED1, "limp")
        arena.hold(RED2, "stand")
        for _ in range(10):
            arena.advance()
        arena.place_robot(RED1, -1.0, 0.5, 0.0)
        arena.place_robot(RED2, -1.0, -0.5, 0.0)
        for _ in range(60):
            arena.advance()
        truth = arena.truth()
    height, _ = stand_body_pose()
    assert robot(truth, RED1).height < height - 0.03, "still limp after the placement"
    assert robot(truth, RED2).height == pytest.approx(height, abs=0.01), "still standing"
    assert robot(truth, RED1).pose.x == pytest.approx(-1.0, abs=0.05)


def test_each_robot_draws_its_own_noise() -> None:
    with Arena(ArenaConfig(red=2, blue=0, seed=3, camera=False)) as arena:
        arena.advance()
        one, two = arena.sense(RED1).accel, arena.sense(RED2).accel
        assert arena.sense(RED1) is arena.sense(RED1), "sensing twice in a frame draws no second noise"
        assert not np.array_equal(one, two)
        percepts = [arena.percepts(rid)[0] for rid in arena.robots]
        assert percepts[0].frame == 0 and percepts[0].objects, "robot 1 looks at the sky-blue goal"


def test_frames_and_time_follow_the_camera_schedule() -> None:
    with Arena(ArenaConfig(red=1, blue=0, camera=False)) as arena:
        with pytest.raises(RuntimeError, match="advance"):
            arena.sense(RED1)
        assert arena.frame == 0 and arena.truth().frame == -1
        for k in range(4):
            arena.advance()
            assert arena.frame == k + 1 and arena.truth().frame == k == arena.sense(RED1).frame
            assert arena.time == pytest.approx(math.ceil(k * 250 / 30) / 250)


def test_a_limp_robot_sinks_a_standing_one_holds_and_a_write_takes_it_back() -> None:
    with Arena(ArenaConfig(red=2, blue=0, camera=False)) as arena:
        arena.place_robot(RED1, -1.0, 0.5, 0.0)
        arena.place_robot(RED2, -1.0, -0.5, 0.0)
        arena.write(RED1, JointTargets(positions=np.tile(stand_pose(), (100, 1))))
        arena.hold(RED1, "limp")
        arena.hold(RED2, "stand")
        assert arena.pending(RED1) == 0
        for _ in range(60):
            arena.advance()
        truth = arena.truth()
        height, _ = stand_body_pose()
        assert robot(truth, RED1).height < height - 0.03, "limp: the legs fold"
        assert robot(truth, RED2).height == pytest.approx(height, abs=0.01), "stand: holds"
        bent = stand_pose().copy()
        bent[spec.JOINT_INDEX["head_pan"]] = 0.8
        arena.write(RED1, JointTargets(positions=np.tile(bent, (60, 1))))
        for _ in range(15):
            arena.advance()
        assert arena.sense(RED1).joints[spec.JOINT_INDEX["head_pan"]] == pytest.approx(0.8, abs=0.05)


@pytest.mark.parametrize(
    "positions",
    [np.zeros((4, 17), np.float32), np.zeros(18, np.float32), np.full((2, 18), np.nan, np.float32)],
)
def test_bad_writes_are_refused_naming_the_field(positions: np.ndarray) -> None:
    with Arena(ArenaConfig(red=1, blue=0, camera=False)) as arena:
        with pytest.raises(ValueError, match=r"JointTargets\.positions"):
            arena.write(RED1, JointTargets(positions=positions))
        assert arena.pending(RED1) == 0 and arena.refused(RED1) == 1


def test_a_queue_is_bounded() -> None:
    with Arena(ArenaConfig(red=1, blue=0, camera=False)) as arena:
        rows = JointTargets(positions=np.tile(stand_pose(), (MAX_QUEUED // 2, 1)))
        arena.write(RED1, rows)
        arena.write(RED1, rows)
        with pytest.raises(ValueError, match=rf"JointTargets\.positions: .*more than {MAX_QUEUED} motion frames"):
            arena.write(RED1, JointTargets(positions=np.tile(stand_pose(), (1, 1))))
        assert arena.pending(RED1) == 2 * (MAX_QUEUED // 2) and arena.refused(RED1) == 1


def test_bad_robots_and_placements_are_refused() -> None:
    with Arena(ArenaConfig(red=1, blue=0, camera=False)) as arena:
        with pytest.raises(ValueError, match="no robot"):
            arena.write(BLUE1, JointTargets(positions=np.zeros((1, 18), np.float32)))
        with pytest.raises(ValueError, match="x must be a finite number"):
            arena.place_robot(RED1, float("nan"), 0.0, 0.0)
        with pytest.raises(ValueError, match="vx"):
            arena.place_ball(0.0, 0.0, vx=float("inf"))
        with pytest.raises(ValueError, match="mode"):
            arena.hold(RED1, "sleep")
    with pytest.raises(ValueError, match="RobotId.number"):
        RobotId("red", 5)
    with pytest.raises(RuntimeError, match="closed"):
        arena.truth()


def test_a_robot_laid_over_is_fallen_in_the_truth() -> None:
    with Arena(ArenaConfig(red=2, blue=0, camera=False)) as arena:
        arena.place_robot(RED2, 0.5, 0.5, 0.3, roll=math.pi / 2)
        for _ in range(30):
            arena.advance()
        truth = arena.truth()
    assert robot(truth, RED2).fallen and not robot(truth, RED1).fallen


def test_stand_requests_keep_a_full_arena_up() -> None:
    with Arena(ArenaConfig(camera=False)) as arena:
        truths = drive(arena, {rid: STAND for rid in arena.robots}, 1.0)
    assert not any(r.fallen for r in truths[-1].robots)
