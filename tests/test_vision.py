"""Vision against the simulator's truth: camera geometry, lines, ball, beacons and goals; bad input.

Scenes are rendered by a real SimBody (station.vision_eval); frames go through the real Vision
module with the shipped colour table (player/config/colour_table.ctab).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from player.config_file import ConfigError
from player.vision.camera_geometry import CameraPose
from player.vision.colour_table import load_colour_table
from player.vision.vision import CONFIG_PATH, Vision, VisionConfig
from protocol import field
from protocol.messages import SensorFrame
from sim.labels import Label
from station.vision_eval import Rendered, Scene, SceneRenderer, look_at

BEACONS = {b.name: b for b in field.BEACONS}


@pytest.fixture(scope="module")
def renderer():
    with SceneRenderer(seed=4) as r:
        yield r


@pytest.fixture(scope="module")
def vision():
    return Vision(load_colour_table())


def angle_diff(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


def robot_frame_camera(rendered: Rendered) -> tuple[np.ndarray, np.ndarray]:
    """The simulator's camera position and axes in the robot frame (yaw removed, origin below the body)."""
    r = rendered.truth.robot
    c, s = math.cos(r.theta), math.sin(r.theta)
    undo_yaw = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    position = undo_yaw @ (rendered.camera.position - np.array([r.x, r.y, 0.0]))
    return position, undo_yaw @ rendered.camera.rotation


# --- camera geometry --------------------------------------------------------------------------


@pytest.mark.parametrize("head", [(0.0, 0.0, 0.0), (-0.5, 0.8, 0.3), (-1.0, -1.2, 0.6), (-0.2, 1.4, -0.2)])
def test_the_camera_pose_from_the_joints_is_the_simulator_s(renderer, head):
    robot = (-1.0, 0.5, 0.7)
    ball = (-1.0 + 0.8 * math.cos(0.7 + head[1]), 0.5 + 0.8 * math.sin(0.7 + head[1]))
    rendered = renderer.render(Scene(robot, head, ball))
    pose = CameraPose.from_joints(rendered.frame.joints)
    position, rotation = robot_frame_camera(rendered)
    assert np.allclose(pose.position, position, atol=0.01), (pose.position, position)
    assert np.abs(pose.rotation - rotation).max() < 0.02
    assert pose.pitch == pytest.approx(rendered.truth.robot_pitch, abs=0.01)
    assert pose.height == pytest.approx(rendered.truth.robot_height, abs=0.005)
    # A known field point, the ball's centre, projects onto a ball pixel of the rendered image.
    bx, by, bz = rendered.truth.ball
    centre = np.array([*rendered.to_robot(bx, by), bz])
    uv = pose.pixel(centre)
    if rendered.in_image(uv, 4.0):
        assert rendered.label_at(uv) == Label.BALL
        # ... and back: the ray through that pixel meets the ball's height plane at the ball.
        back = pose.ground_point(float(uv[0]), float(uv[1]), bz)
        assert back is not None and np.hypot(*(back - centre[:2])) < 0.02 * np.hypot(*centre[:2]) + 0.01


def test_pixels_and_ground_points_are_inverse_and_the_horizon_is_level(renderer):
    rendered = renderer.render(Scene((0.0, 0.0, 0.0), (-0.3, 0.9, 0.2)))
    pose = CameraPose.from_joints(rendered.frame.joints)
    points = np.array([[0.5, 0.3], [1.2, 1.0], [2.0, -0.4], [0.4, 0.9]])
    uv = pose.pixels(np.column_stack([points, np.zeros(len(points))]))
    assert np.allclose(pose.ground_points(uv), points, atol=1e-9)
    # Rays through the horizon are level; the levelled image has a level horizon.
    for u in (0.0, 100.0, 207.0):
        assert pose.ray(u, pose.horizon_v(u))[2] == pytest.approx(0.0, abs=1e-9)
    levelled = pose.level(np.array([[0.0, pose.horizon_v(0.0)], [207.0, pose.horizon_v(207.0)]]))
    assert levelled[0, 1] == pytest.approx(levelled[1, 1], abs=1e-6)
    assert np.allclose(pose.unlevel(levelled), [[0.0, pose.horizon_v(0.0)], [207.0, pose.horizon_v(207.0)]])
    assert pose.ground_point(100.0, pose.horizon_v(100.0) - 5.0) is None  # above the horizon


# --- lines ------------------------------------------------------------------------------------

LINE_SCENES = [  # (robot, a field point to look at)
    ((-1.5, -1.2, 0.0), (-1.2, -1.8, 0.0)),  # a side line to the right
    ((1.5, 0.3, 0.0), (2.05, 0.3, 0.0)),  # the penalty box ahead, and the goal line
    ((-2.0, -0.3, math.pi), (-2.7, -0.3, 0.0)),  # a goal line, the body turned
    # A penalty box corner, the head panned; 0.5 m from the side line's y, not 0.2: from y -0.2 the side line
    # showed only 1.6-2.0 m away at the image's edge, found at the Hough's thresholds (58 votes) or 15-20 deg off,
    # and the camera's 1 mm and 0.3 deg with the servo at 75/s decided which: the edge of the line's visibility.
    ((1.7, -0.5, 0.3), (2.05, -0.65, 0.0)),
]


def line_error(line, start: np.ndarray, end: np.ndarray) -> tuple[float, float, float]:
    """(direction difference rad, offset m of the seen segment's middle, its position along the true one)."""
    a, b = np.array([line.x0, line.y0]), np.array([line.x1, line.y1])
    along = (end - start) / np.hypot(*(end - start))
    normal = np.array([-along[1], along[0]])
    mid = (a + b) / 2
    direction = math.atan2(*(b - a)[::-1])
    diff = abs(math.remainder(direction - math.atan2(along[1], along[0]), math.pi))
    t = float((mid - start) @ along) / float(np.hypot(*(end - start)))
    return diff, abs(float((mid - start) @ normal)), t


def on_centre_circle(line, rendered: Rendered) -> bool:
    cx, cy = rendered.to_robot(0.0, 0.0)
    return all(
        abs(
            math.hypot(line.x0 + t * (line.x1 - line.x0) - cx, line.y0 + t * (line.y1 - line.y0) - cy)
            - field.CENTRE_CIRCLE_RADIUS
        )
        < 0.08
        for t in np.linspace(0, 1, 5)
    )


@pytest.mark.parametrize("robot, target", LINE_SCENES)
def test_lines_in_rendered_frames_are_the_field_lines_in_view(renderer, vision, robot, target):
    rendered = renderer.render(Scene(robot, look_at(robot, target)))
    lines = vision.process(rendered.frame).lines.lines
    truth = rendered.lines_in_robot_frame()
    matched = set()
    for line in lines:
        best = None
        for k, (start, end) in enumerate(truth):
            diff, offset, t = line_error(line, start, end)
            if diff < math.radians(6) and offset < 0.08 and -0.05 <= t <= 1.05:
                best = k
        assert best is not None or on_centre_circle(line, rendered), f"a line where there is none: {line}"
        if best is not None:
            matched.add(best)
    visible = rendered.visible_lines(min_length=0.4, max_distance=2.0)
    assert visible, "the scene shows a line"
    assert set(visible) <= matched, f"lines in view {visible}, found {sorted(matched)}"


def test_both_borders_of_a_thick_near_line_give_one_line_at_its_centre(renderer, vision):
    robot = (0.6, 1.2, math.pi)  # the centre line 0.6 m ahead, seen thick
    rendered = renderer.render(Scene(robot, look_at(robot, (0.0, 1.2, 0.0))))
    lines = vision.process(rendered.frame).lines.lines
    start, end = rendered.lines_in_robot_frame()[4]  # the centre line
    near = [line for line in lines if line_error(line, start, end)[0] < math.radians(6)]
    assert len(near) == 1, near
    assert line_error(near[0], start, end)[1] < 0.02  # on its centre, not on a border (12.5 mm away)


# --- objects ----------------------------------------------------------------------------------


@pytest.mark.parametrize("distance", [0.35, 0.7, 1.2, 1.8])
@pytest.mark.parametrize("bearing", [0.0, 0.45])
def test_ball_distance_and_bearing(renderer, vision, distance, bearing):
    robot = (-1.0, -0.3, 0.2)
    ball = (robot[0] + distance * math.cos(robot[2] + bearing), robot[1] + distance * math.sin(robot[2] + bearing))
    rendered = renderer.render(Scene(robot, look_at(robot, (*ball, field.BALL_RADIUS)), ball))
    balls = [p for p in vision.process(rendered.frame).percepts.objects if p.kind == "ball"]
    assert len(balls) == 1
    true_distance, true_bearing = rendered.egocentric(*rendered.truth.ball[:2])
    assert balls[0].distance == pytest.approx(true_distance, rel=0.1)
    assert angle_diff(balls[0].bearing, true_bearing) < math.radians(3)
    assert 0.0 < balls[0].confidence <= 1.0 and balls[0].field_position is None


def test_a_ball_cut_by_the_image_border_is_still_placed(renderer, vision):
    robot = (0.0, 0.0, 0.0)
    ball = (0.45, 0.0)
    tilt, pan, nod = look_at(robot, (*ball, field.BALL_RADIUS))
    rendered = renderer.render(
        Scene(robot, (tilt, pan + 0.47, nod), ball)
    )  # looking left of it: the right border cuts it
    assert (rendered.labels[:, -1] == Label.BALL).any(), "the ball touches the image border"
    balls = [p for p in vision.process(rendered.frame).percepts.objects if p.kind == "ball"]
    assert len(balls) == 1
    true_distance, true_bearing = rendered.egocentric(ball[0], ball[1])
    assert balls[0].distance == pytest.approx(true_distance, rel=0.1)
    assert angle_diff(balls[0].bearing, true_bearing) < math.radians(4)


@pytest.mark.parametrize("name", sorted(BEACONS))
@pytest.mark.parametrize("pan_offset", [0.0, 0.5])
def test_beacons_are_identified_by_band_order_with_bearing_and_distance(renderer, vision, name, pan_offset):
    beacon = BEACONS[name]
    # 1.6 m from the beacon, towards the field's centre; with pan_offset the body turns away and the
    # head pans back, which rolls the image (the body is pitched) and needs the levelled octagons.
    away = math.atan2(-beacon.y, -beacon.x)
    x, y = beacon.x + 1.6 * math.cos(away), beacon.y + 1.6 * math.sin(away)
    facing = math.atan2(beacon.y - y, beacon.x - x) - pan_offset
    robot = (x, y, facing)
    rendered = renderer.render(Scene(robot, look_at(robot, (beacon.x, beacon.y, 0.3))))
    assert rendered.beacons_in_view() == [name]
    beacons = [p for p in vision.process(rendered.frame).percepts.objects if p.kind == "beacon"]
    assert [p.name for p in beacons] == [name]
    true_distance, true_bearing = rendered.egocentric(beacon.x, beacon.y)
    assert beacons[0].distance == pytest.approx(true_distance, rel=0.15)
    assert angle_diff(beacons[0].bearing, true_bearing) < math.radians(3)
    assert beacons[0].field_position == pytest.approx((beacon.x, beacon.y))


@pytest.mark.parametrize("colour", [field.YELLOW, field.SKYBLUE])
def test_goals_are_identified_by_colour(renderer, vision, colour):
    gx, gy = field.GOAL_CENTRES[colour]
    robot = (gx - math.copysign(1.8, gx), 0.3, math.atan2(gy - 0.3, math.copysign(1.8, gx)))
    rendered = renderer.render(Scene(robot, look_at(robot, (gx, gy, 0.15))))
    assert rendered.goals_in_view() == [colour]
    goals = [p for p in vision.process(rendered.frame).percepts.objects if p.kind == "goal"]
    assert [p.name for p in goals] == [colour]
    assert goals[0].field_position == pytest.approx(field.GOAL_CENTRES[colour])
    true_distance, true_bearing = rendered.egocentric(gx, gy)
    assert angle_diff(goals[0].bearing, true_bearing) < math.radians(8)
    assert goals[0].distance == pytest.approx(true_distance, abs=0.35)
    assert not [p for p in vision.process(rendered.frame).percepts.objects if p.kind == "beacon"]


def test_a_goal_filling_the_whole_image_is_still_the_goal(renderer, vision):
    """The robot 0.25 m before the goal mouth, looking into the goal: its region's box is nearly the whole 208 x 160
    image (over 32,767 pixels, where an int16 product once overflowed: a negative fill and the goal vanished)."""
    gx, gy = field.GOAL_CENTRES[field.SKYBLUE]
    # The body turned 0.3 rad and the head panned back: the pitched body rolls the image, so the carpet shows as a
    # wedge in a lower corner (the goal's lower edge on the field, phase 1) while the goal's box spans the image.
    # Facing it square, the box spans the image only if the carpet shows in no row or one: the camera 1 mm higher
    # and 0.3 deg less pitched (the servo at 75/s) hid that row, and vision rightly did not place the goal.
    robot = (gx - 0.25, gy, 0.3)
    rendered = renderer.render(Scene(robot, look_at(robot, (gx + 0.2, gy, 0.15))))
    assert (rendered.labels == Label.GOAL_SKYBLUE).mean() > 0.9, "the goal fills the image"
    assert (rendered.labels == Label.FIELD).sum() >= vision.config.objects.field_min_area, "the carpet shows below it"
    result = vision.process(rendered.frame)
    box = result.regions.box.astype(np.int64)
    assert ((box[:, 2] - box[:, 0] + 1) * (box[:, 3] - box[:, 1] + 1)).max() > 2**15
    goals = [p for p in result.percepts.objects if p.kind == "goal"]
    assert [p.name for p in goals] == [field.SKYBLUE]


def test_nothing_is_seen_looking_at_an_empty_carpet(renderer, vision):
    robot = (0.9, 0.5, 0.0)
    rendered = renderer.render(Scene(robot, look_at(robot, (1.15, 0.5, 0.0))))
    assert set(np.unique(rendered.labels)) <= {Label.FIELD, Label.ROBOT}
    result = vision.process(rendered.frame)
    assert result.percepts.objects == ()
    assert result.lines.lines == ()


# --- the module and its input -------------------------------------------------------------------


def frame(image: np.ndarray | None) -> SensorFrame:
    from protocol.posture import stand_pose

    return SensorFrame(1.0, 30, image, stand_pose(), np.zeros(3, np.float32))


def test_a_frame_without_an_image_gives_empty_results_and_bad_input_a_clear_error(vision):
    result = vision.process(frame(None))
    assert result.classified is None and result.percepts.objects == () and result.lines.lines == ()
    assert result.percepts.frame == 30 and len(result.regions.area) == 0
    with pytest.raises(ValueError, match="160 x 208 x 3"):
        vision.process(frame(np.zeros((100, 208, 3), np.uint8)))
    with pytest.raises(ValueError, match="no colour table"):
        Vision(None).process(frame(np.zeros((160, 208, 3), np.uint8)))
    with pytest.raises(ValueError, match="joint angles"):
        vision.process(dataclasses.replace(frame(None), joints=np.zeros(5, np.float32)))


def test_the_shipped_vision_toml_holds_the_defaults_and_bad_files_are_named(tmp_path):
    assert VisionConfig.load() == VisionConfig()
    text = CONFIG_PATH.read_text()
    bad = tmp_path / "vision.toml"
    bad.write_text(text.replace("min_votes = 25", "min_votes = -3"))
    with pytest.raises(ConfigError, match=r"vision.toml: lines.min_votes: must be in 1..10000"):
        VisionConfig.load(bad)
    bad.write_text(text + "\n[objects.extra]\n")
    with pytest.raises(ConfigError, match=r"objects.extra: unknown parameter"):
        VisionConfig.load(bad)
    bad.write_text(text.replace("[regions]", "[regionz]"))
    with pytest.raises(ConfigError, match=r"\[regions\]: missing table"):
        VisionConfig.load(bad)
    bad.write_text("[lines\n")
    with pytest.raises(ConfigError, match="vision.toml"):
        VisionConfig.load(bad)
