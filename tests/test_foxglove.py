"""Foxglove (issue 18): a real player's recording exported with Foxglove's schemas and read back with the standard
`mcap` reader, every channel decoded against its schema; the camera pixel for pixel; a log cut off and a damaged
chunk; the live server on a real player process, with a WebSocket client (the `websockets` package)."""

from __future__ import annotations

import asyncio
import base64
import json
import logging
import math
import threading
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import websockets
from foxglove.messages import Log, LogLevel, RawImage
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader

from player.__main__ import parse_args
from player.foxglove.conversions import (
    CALIBRATION_TOPIC,
    IMAGE_TOPIC,
    JOINT_NAMES,
    LOG_LEVELS,
    LOG_TOPIC,
    MAX_PARTICLES_DRAWN,
    STATUS_SCHEMA,
    camera_calibration,
    head_transforms,
    robot_conversions,
    text_log,
)
from player.foxglove.converter import Converter
from player.foxglove.live_server import SDK_CLIENT_LOGGER, STOP_WAIT, FoxgloveServer
from player.vision.camera_geometry import FOCAL, CameraPose
from player.vision.display import yuv_to_rgb
from protocol import field, robot
from protocol.angles import wrap
from protocol.foxglove_conversion import Conversion, Json
from protocol.foxglove_scene import FIELD_TOPIC, TRUTH_CONVERSIONS, TRUTH_TOPIC
from protocol.log_format import NS, LogError
from protocol.log_reader import LogReader
from protocol.log_writer import LogWriter
from protocol.messages import (
    CameraImage,
    CrashReport,
    Odometry,
    Particles,
    Percept,
    Percepts,
    PlayerStatus,
    Pose2D,
    PoseEstimate,
    RobotTruth,
    TextLog,
    WorldTruth,
)
from protocol.posture import stand_pose
from station.cli import main as cerberus
from station.foxglove.export import export_foxglove
from station.foxglove.layout import LAYOUT_PATH, layout_json
from station.player_process import PlayerProcess, free_port
from tests.rigs import private_gc
from tests.waiting import wait_for

pytestmark = pytest.mark.timeout(240)

SUBPROTOCOL = "foxglove.sdk.v1"  # the SDK server's WebSocket subprotocol
RECORD_SECONDS = 6.0  # s of wall time the recording player runs (as fast as it can)
#: Topics a recording of the player (every stream, MCL, PLAYING) must export to.
EXPECTED_TOPICS = {
    "/camera/image",
    "/camera/calibration",
    "/camera/classified",
    "/camera/regions",
    "/camera/percepts",
    "/camera/lines",
    "/joints",
    "/joints/targets",
    "/tf",
    "/pose",
    "/scene/estimate",
    "/particles",
    "/odometry",
    "/log",
    "/numbers/status",
    "/numbers/walk",
    "/numbers/localization",
    FIELD_TOPIC,
    TRUTH_TOPIC,
    "/cerberus/game_state",
    "/cerberus/planner_state",
    "/cerberus/environment",
    "/cerberus/ground_truth",
}


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    """A log a real player process recorded (every stream; MCL, so there are particles; playing, so it walks)."""
    folder = tmp_path_factory.mktemp("recording")
    extra = [*private_gc(), "--record", str(folder), "--localizer", "mcl", "--state", "PLAYING"]
    player = PlayerProcess(0, seed=5, extra=extra, realtime=False, quiet=True).start()
    try:
        player.wait_listening(120.0)
        wait_for(lambda: sum(1 for _ in folder.glob("*.mcap")) == 1, 10.0, what="the log file")
        path = next(folder.glob("*.mcap"))
        # PlayerStatus goes out once a second of wall time, and an unloaded machine records 40 frames in less
        wait_for(lambda: _count(path, CameraImage) >= 40 and _count(path, PlayerStatus) >= 2, 120.0,
                 what="40 camera frames and 2 PlayerStatus in the log")  # fmt: skip
    finally:
        player.stop(30.0)
    return path


def _count(path: Path, kind: type) -> int:
    """Messages of one kind in a log (one still being written, too: 0 before its first bytes)."""
    try:
        with LogReader(path) as reader:
            return len(reader.positions(kind.TYPE))
    except LogError:
        return 0


@pytest.fixture(scope="module")
def exported(recording, tmp_path_factory) -> tuple[Path, object]:
    target = tmp_path_factory.mktemp("export") / "foxglove.mcap"
    return target, export_foxglove(recording, target)


def _protobuf_class(name: str, data: bytes) -> type:
    """The message class of a protobuf schema (a FileDescriptorSet, as MCAP's protobuf profile has it)."""
    files = descriptor_pb2.FileDescriptorSet.FromString(data).file
    pool = descriptor_pool.DescriptorPool()
    pending, added = list(files), set()
    while pending:  # dependencies first, in whatever order the set lists them
        ready = [f for f in pending if all(dep in added for dep in f.dependency)]
        if not ready:
            missing = {dep for f in pending for dep in f.dependency} - added - {f.name for f in pending}
            raise AssertionError(f"schema {name}: {[f.name for f in pending]} depend on what the set lacks: {missing}")
        for f in ready:
            pool.Add(f)
            added.add(f.name)
            pending.remove(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


def test_a_schema_missing_a_dependency_is_named_not_looped_on():
    schema = RawImage.get_schema()
    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    kept = [f for f in files.file if f.dependency]  # RawImage's own file, without the Timestamp it imports
    assert kept and len(kept) < len(files.file)
    cut = descriptor_pb2.FileDescriptorSet(file=kept).SerializeToString()
    with pytest.raises(AssertionError, match="depend on what the set lacks"):
        _protobuf_class(schema.name, cut)


def read_back(path: Path) -> dict[str, list[tuple[int, object]]]:
    """Every message of an exported file, decoded against its channel's schema: topic -> [(log time ns, message)]
    (protobuf messages, or the JSON values once validated against their JSON schema)."""
    decoders: dict[int, object] = {}
    out: dict[str, list[tuple[int, object]]] = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert schema is not None, f"{channel.topic} has no schema"
            if schema.id not in decoders:
                if schema.encoding == "protobuf":
                    assert channel.message_encoding == "protobuf"
                    decoders[schema.id] = _protobuf_class(schema.name, schema.data)
                else:
                    assert (schema.encoding, channel.message_encoding) == ("jsonschema", "json"), channel.topic
                    decoders[schema.id] = jsonschema.Draft202012Validator(json.loads(schema.data))
            decoder = decoders[schema.id]
            if isinstance(decoder, jsonschema.Draft202012Validator):
                value = json.loads(message.data)
                decoder.validate(value)
            else:
                value = decoder.FromString(message.data)
                assert value.SerializeToString() == message.data, f"{channel.topic}: not all of it decoded"
            out.setdefault(channel.topic, []).append((message.log_time, value))
    return out


def test_the_export_reads_back_with_the_mcap_reader_and_every_channel_decodes(exported):
    path, report = exported
    got = read_back(path)
    assert EXPECTED_TOPICS <= set(got), f"missing: {EXPECTED_TOPICS - set(got)}"
    assert report.warnings == [] and not report.skipped
    assert sum(len(v) for v in got.values()) == report.written
    calibration = got["/camera/calibration"][-1][1]
    assert (calibration.width, calibration.height) == (robot.CAMERA_WIDTH, robot.CAMERA_HEIGHT)
    fx, cx = calibration.K[0], calibration.K[2]
    fov_h = 2 * np.arctan((robot.CAMERA_WIDTH / 2) / fx)
    assert abs(np.degrees(fov_h) - 56.9) < 1.5 and abs(cx - (robot.CAMERA_WIDTH - 1) / 2) < 1e-9
    links = {(t.parent_frame_id, t.child_frame_id) for _, m in got["/tf"] for t in m.transforms}
    assert links == {("field", "robot"), ("robot", "head"), ("head", "camera"), ("field", "odometry")}
    assert {m.frame_id for _, m in got["/odometry"]} == {"odometry"}  # a frame /tf links to the field
    assert len(got["/particles"][-1][1].poses) > 10
    assert any(e.id == "robot truth" for _, m in got[TRUTH_TOPIC] for e in m.entities)
    assert all(0.0 <= v["confidence"] <= 1.0 for _, v in got["/numbers/localization"])


def test_the_image_is_the_recording_camera_frame_pixel_for_pixel(recording, exported):
    path, _ = exported
    images = read_back(path)[IMAGE_TOPIC]
    with LogReader(recording) as reader:
        recorded = [(round(m.time * NS), m.message) for m in reader if m.message.TYPE == CameraImage.TYPE]
    assert len(images) == len(recorded) >= 40
    for (ns, image), (recorded_ns, msg) in zip(images, recorded):
        assert ns == recorded_ns and image.timestamp.seconds * NS + image.timestamp.nanos == ns
        assert (image.width, image.height, image.encoding, image.step) == (208, 160, "rgb8", 208 * 3)
        assert image.data == yuv_to_rgb(msg.image).tobytes()


def _yaw(q: object) -> float:
    """The rotation about z of a quaternion (rad)."""
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def test_the_joints_poses_particles_numbers_and_log_are_what_the_recording_holds(recording, exported):
    path, _ = exported
    got = read_back(path)
    recorded: dict[str, list] = {}
    logged = []  # what /log holds: text lines and crash reports, in their order
    with LogReader(recording) as reader:
        for item in reader:
            recorded.setdefault(item.message.TYPE, []).append(item.message)
            if isinstance(item.message, TextLog):
                logged.append((item.message.source, item.message.text, LOG_LEVELS.get(item.message.level, 0)))
            elif isinstance(item.message, CrashReport):
                logged.append((item.message.module, f"crash in {item.message.module}", LogLevel.Error))
    joints = recorded["joint_states"]
    assert len(got["/joints"]) == len(got["/joints/targets"]) == len(joints) >= 40
    for (_, measured), (_, targets), msg in zip(got["/joints"], got["/joints/targets"], joints):
        assert [j.name for j in measured.joints] == list(JOINT_NAMES)
        assert [j.position for j in measured.joints] == msg.positions.tolist()
        assert [j.position for j in targets.joints] == msg.targets.tolist()
    estimates = recorded["pose_estimate"]
    assert len(got["/pose"]) == len(got["/numbers/localization"]) == len(estimates) >= 10
    for (_, poses), (_, numbers), msg in zip(got["/pose"], got["/numbers/localization"], estimates):
        x, y, theta = field.team_frame(msg.x, msg.y, msg.theta, msg.defending)
        position = poses.poses[0].position
        assert (position.x, position.y) == pytest.approx((x, y), abs=1e-12)
        assert abs(wrap(_yaw(poses.poses[0].orientation) - theta)) < 1e-9
        assert numbers == pytest.approx({"confidence": msg.confidence, "x": x, "y": y, "theta": theta}, abs=1e-12)
    particles = recorded["particles"]
    assert len(got["/particles"]) == len(got["/numbers/particle_weights"]) == len(particles) >= 1
    for (_, poses), (_, weights), msg in zip(got["/particles"], got["/numbers/particle_weights"], particles):
        step = -(-len(msg.x) // MAX_PARTICLES_DRAWN)
        x, y, _ = field.team_frame(msg.x[::step], msg.y[::step], msg.theta[::step], msg.defending)
        drawn = [(p.position.x, p.position.y) for p in poses.poses]
        assert np.array(drawn).shape == (len(x), 2) and np.allclose(drawn, np.column_stack([x, y]), rtol=0, atol=1e-6)
        assert weights == {"localizer": msg.localizer, "weight": pytest.approx(msg.weight[::step].tolist())}
    statuses = recorded["player_status"]
    assert len(got["/numbers/status"]) == len(statuses) >= 1
    for (_, numbers), msg in zip(got["/numbers/status"], statuses):
        assert numbers == {name: float(getattr(msg, name)) for name in STATUS_SCHEMA["properties"]}
    assert len(logged) >= 1
    assert [(m.name, m.message, m.level) for _, m in got["/log"]] == [
        (name, m.message if text.startswith("crash in") and m.message.startswith(text) else text, level)
        for (_, m), (name, text, level) in zip(got["/log"], logged)
    ]


def _converted(*messages: object) -> dict[str, object]:
    """The last message's Foxglove messages by topic, decoded against their schemas (JSON as its values), after
    one Converter converted every message in turn."""
    converter = Converter(robot_conversions())
    for msg in messages:
        pairs = converter.convert(msg, 0)
    return {topic: payload.value if isinstance(payload, Json) else _decoded(payload) for topic, payload in pairs}


def test_the_estimate_of_the_sky_blue_defending_team_is_turned_half_a_turn_onto_the_field():
    for defending, sign in ((field.YELLOW, 1.0), (field.SKYBLUE, -1.0)):
        got = _converted(PoseEstimate(1.0, 1.0, 0.5, 0.25, 0.8, "mcl", defending))
        theta = 0.25 + (math.pi if sign < 0 else 0.0)
        position = got["/pose"].poses[0].position
        assert (position.x, position.y) == pytest.approx((sign * 1.0, sign * 0.5), abs=1e-12)
        assert abs(wrap(_yaw(got["/pose"].poses[0].orientation) - theta)) < 1e-12
        (robot_link,) = got["/tf"].transforms  # no odometry yet: no field -> odometry
        assert (robot_link.translation.x, robot_link.translation.y) == pytest.approx((sign, sign * 0.5), abs=1e-12)
        assert abs(wrap(_yaw(robot_link.rotation) - theta)) < 1e-12
        body = got["/scene/estimate"].entities[0].cubes[0].pose
        assert (body.position.x, body.position.y) == pytest.approx((sign, sign * 0.5), abs=1e-12)
        assert got["/numbers/localization"] == pytest.approx(
            {"confidence": 0.8, "x": sign, "y": sign * 0.5, "theta": theta}
        )


def test_particles_of_the_sky_blue_defending_team_are_turned_and_their_weights_keep_their_order():
    n, step = 900, 5  # every 5th drawn: ceil(900 / MAX_PARTICLES_DRAWN)
    x = np.linspace(-2.0, 2.0, n, dtype=np.float32)
    y = np.linspace(1.0, -1.0, n, dtype=np.float32)
    theta = np.linspace(-3.0, 3.0, n, dtype=np.float32)
    weight = (np.arange(n, dtype=np.float32) + 1) / np.float32(n * (n + 1) / 2)  # all different, increasing
    got = _converted(Particles(1.0, "mcl", x, y, theta, weight, field.SKYBLUE))
    poses, weights = got["/particles"].poses, got["/numbers/particle_weights"]
    assert len(poses) == len(weights["weight"]) == n // step <= MAX_PARTICLES_DRAWN
    for k, (p, w) in enumerate(zip(poses, weights["weight"])):
        i = k * step  # the k-th drawn is the sample set's i-th, weight and all
        assert (p.position.x, p.position.y) == pytest.approx((-float(x[i]), -float(y[i])), abs=1e-6)
        assert abs(wrap(_yaw(p.orientation) - (float(theta[i]) + math.pi))) < 1e-6
        assert w == pytest.approx(float(weight[i]), rel=1e-6)
    assert weights["localizer"] == "mcl"


def test_image_annotations_put_a_pixel_centre_half_a_pixel_from_the_corner():
    ball = Percept(kind="ball", name="ball", distance=1.0, bearing=0.0, confidence=1.0, image_box=(10, 20, 30, 40))
    goal = Percept(kind="goal", name=field.YELLOW, distance=2.0, bearing=0.0, confidence=1.0, image_box=(1, 2, 3, 4))
    got = _converted(Percepts(0.0, 0, (ball, goal), horizon=(50.0, 60.0)))["/camera/percepts"]
    (circle,) = got.circles
    assert (circle.position.x, circle.position.y, circle.diameter) == (20.5, 30.5, 20.0)
    box, horizon = got.points
    assert [(q.x, q.y) for q in box.points] == [(1.5, 2.5), (3.5, 2.5), (3.5, 4.5), (1.5, 4.5)]
    assert [(q.x, q.y) for q in horizon.points] == [(0.5, 50.5), (robot.CAMERA_WIDTH - 0.5, 60.5)]


def test_the_odometry_frame_is_placed_so_that_the_latest_odometry_pose_is_at_the_estimate():
    odometry = Odometry(1.0, Pose2D(0.3, 0.1, 0.5))
    got = _converted(odometry, PoseEstimate(1.0, 1.0, -0.5, 1.2, 0.9, "sloc", field.SKYBLUE))
    links = {(t.parent_frame_id, t.child_frame_id): t for t in got["/tf"].transforms}
    link = links[("field", "odometry")]
    origin = np.array([link.translation.x, link.translation.y, 0.0])
    placed = origin + _matrix(link.rotation) @ np.array([0.3, 0.1, 0.0])  # the odometry pose, in the field
    assert placed[:2] == pytest.approx([-1.0, 0.5], abs=1e-12)  # the sky-blue team's estimate, half a turn
    assert abs(wrap(_yaw(link.rotation) + 0.5 - (1.2 + math.pi))) < 1e-12
    stale = _converted(odometry, PoseEstimate(5.0, 1.0, -0.5, 1.2, 0.9, "sloc"))
    assert [t.child_frame_id for t in stale["/tf"].transforms] == ["robot"]  # 4 s old odometry places nothing


def test_a_critical_log_line_is_fatal_in_foxglove():
    assert _decoded(text_log(TextLog(0.0, "CRITICAL", "player", "down"), 0)[0][1]).level == LogLevel.Fatal


def test_the_calibration_of_another_image_size_scales_x_by_width_and_y_by_height():
    own = _decoded(camera_calibration(0, robot.CAMERA_WIDTH, robot.CAMERA_HEIGHT))
    assert own.K[0] == own.K[4] == pytest.approx(FOCAL)
    wide = _decoded(camera_calibration(0, 2 * robot.CAMERA_WIDTH, robot.CAMERA_HEIGHT))
    assert (wide.K[0], wide.K[4], wide.P[0], wide.P[5]) == pytest.approx((2 * FOCAL, FOCAL, 2 * FOCAL, FOCAL))
    assert (wide.K[2], wide.K[5]) == pytest.approx((2 * own.K[2] + 0.5, own.K[5]))  # centres of the same point


def _example(schema: dict) -> object:
    """A value of a JSON schema's type (the number schemas' fields: numbers, strings, arrays of numbers)."""
    kind = schema.get("type")
    kind = kind[0] if isinstance(kind, list) else kind
    if kind == "object":
        return {name: _example(field_schema) for name, field_schema in schema["properties"].items()}
    return {"string": "mcl", "array": [0.5]}.get(kind, 1.0)


def test_the_number_schemas_take_exactly_their_fields():
    schemas = {t: k for c in robot_conversions() for t, k in c.topics.items() if t.startswith("/numbers/")}
    assert set(schemas) == {"/numbers/status", "/numbers/walk", "/numbers/localization", "/numbers/particle_weights"}
    for topic, schema in schemas.items():
        validator = jsonschema.Draft202012Validator(schema)
        whole = _example(schema)
        validator.validate(whole)
        first = next(iter(whole))
        missing = {k: v for k, v in whole.items() if k != first}
        assert not validator.is_valid(missing), f"{topic}: {first} missing is accepted"
        assert not validator.is_valid({**whole, "renamed": 1.0}), f"{topic}: a field not in the schema is accepted"


def _camera_count(path: Path) -> int:
    return len(read_back(path).get(IMAGE_TOPIC, []))


def test_a_log_cut_off_by_a_kill_exports_up_to_its_last_whole_chunk(recording, tmp_path):
    cut = tmp_path / "cut.mcap"
    data = recording.read_bytes()
    with LogReader(recording) as reader:
        offsets = reader.chunk_offsets
    assert len(offsets) >= 4
    cut.write_bytes(data[: (offsets[-2] + offsets[-1]) // 2])  # into the middle of the last chunk but one
    with LogReader(cut) as reader:
        readable = len(reader.positions(CameraImage.TYPE))
    report = export_foxglove(cut, tmp_path / "out.mcap")
    assert any("partial record" in w and str(cut) in w for w in report.warnings), report.warnings
    assert 0 < _camera_count(tmp_path / "out.mcap") == readable < _count(recording, CameraImage)


def test_a_damaged_chunk_is_skipped_with_a_warning_naming_it(recording, tmp_path):
    damaged = tmp_path / "damaged.mcap"
    data = bytearray(recording.read_bytes())
    with LogReader(recording) as reader:
        offsets = reader.chunk_offsets
    bad = len(offsets) // 2
    middle = (offsets[bad] + offsets[bad + 1]) // 2
    data[middle : middle + 64] = bytes(64)  # zero 64 bytes inside the compressed records
    damaged.write_bytes(bytes(data))
    code = cerberus(["log", "export", "--foxglove", str(damaged), str(tmp_path / "out.mcap")])
    assert code == 1  # exported, with damage to report
    report = export_foxglove(damaged, tmp_path / "again.mcap")
    assert any(f"chunk at byte offset {offsets[bad]}" in w and "damaged" in w for w in report.warnings), report.warnings
    assert 0 < _camera_count(tmp_path / "again.mcap") < _count(recording, CameraImage)


def test_the_export_command_never_overwrites_and_names_a_file_that_is_not_a_log(recording, tmp_path, capsys):
    out = tmp_path / "out.mcap"
    assert cerberus(["log", "export", "--foxglove", str(recording), str(out)]) == 0
    assert "Foxglove messages" in capsys.readouterr().out
    assert cerberus(["log", "export", "--foxglove", str(recording), str(out)]) == 2
    assert f"{out} exists" in capsys.readouterr().err
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not a log")
    assert cerberus(["log", "export", "--foxglove", str(junk), str(tmp_path / "o.mcap")]) == 2
    assert "not an MCAP log" in capsys.readouterr().err


def test_a_match_world_log_draws_every_robot_and_crashes_reach_the_log(tmp_path):
    """A world's log (WorldTruth each frame, as `cerberus match --record` writes it) and a crash report."""
    source = tmp_path / "world.mcap"
    robots = tuple(
        RobotTruth(colour, n, Pose2D(0.3 * n * sign, 0.5, 0.0), 0.12, 0.0, 0.25, False)
        for colour, sign in (("red", -1.0), ("blue", 1.0))
        for n in (1, 2, 3, 4)
    )
    with LogWriter(source) as writer:
        for k in range(30):
            writer.write(WorldTruth(k / 30, k, robots, (0.1 * k, 0.0, 0.042), (3.0, 0.0, 0.0)))
        writer.write(CrashReport(1.0, 30, "vision", "ValueError: bad", "Traceback ..."))
        writer.write(TextLog(1.0, "WARNING", "player", "a line"))
    report = export_foxglove(source, tmp_path / "out.mcap")
    got = read_back(tmp_path / "out.mcap")
    assert not report.warnings and len(got[TRUTH_TOPIC]) == 30
    ids = {e.id for e in got[TRUTH_TOPIC][-1][1].entities}
    assert ids == {f"{c} {n}" for c in ("red", "blue") for n in (1, 2, 3, 4)} | {"ball truth"}
    ball = next(e for e in got[TRUTH_TOPIC][-1][1].entities if e.id == "ball truth").spheres[0].pose.position
    assert abs(ball.x - 2.9) < 1e-9
    logs = [m for _, m in got[LOG_TOPIC]]
    assert [m.name for m in logs] == ["vision", "player"] and "ValueError: bad" in logs[0].message
    assert logs[0].level == 4 and logs[1].level == 3  # foxglove.LogLevel ERROR, WARNING
    assert len(got["/cerberus/world_truth"]) == 30  # what the scene has no place for (fallen, velocity): JSON


def test_a_message_that_cannot_be_converted_is_skipped_and_counted(tmp_path, capsys):
    source = tmp_path / "bad.mcap"
    with LogWriter(source) as writer:
        writer.write(CameraImage(0.0, 0, np.zeros((160, 208, 3), np.uint8)))
        for k in (1, 2):
            writer.write(CameraImage(k / 30, k, np.zeros((160, 208, 2), np.uint8)))  # two channels: not YUV
    assert cerberus(["log", "export", "--foxglove", str(source), str(tmp_path / "out.mcap")]) == 1
    out = capsys.readouterr().out
    assert "a camera_image message at log time 0.033 s cannot be converted" in out and "skipped: 2 camera_image" in out
    assert len(read_back(tmp_path / "out.mcap")[IMAGE_TOPIC]) == 1


def test_a_message_the_sdk_cannot_encode_is_skipped_and_counted_and_the_export_goes_on(tmp_path):
    source = tmp_path / "lines.mcap"
    with LogWriter(source) as writer:
        for k in range(3):
            writer.write(TextLog(k / 30, "INFO", "player", f"line {k}"))
    unencodable = Conversion(
        TextLog.TYPE, {"/test/json": {"type": "object"}}, lambda msg, ns: [("/test/json", Json({"x": object()}))]
    )
    report = export_foxglove(source, tmp_path / "out.mcap", conversions=[unencodable])
    assert report.skipped == {"text_log": 3} and "TypeError" in report.warnings[0]
    assert [m.message for _, m in read_back(tmp_path / "out.mcap")[LOG_TOPIC]] == ["line 0", "line 1", "line 2"]


def test_an_export_that_fails_part_way_removes_its_half_written_file_and_says_so(tmp_path):
    source = tmp_path / "lines.mcap"
    with LogWriter(source) as writer:
        for k in range(2500):
            writer.write(TextLog(k / 30, "INFO", "player", f"line {k}"))
    target = tmp_path / "out.mcap"

    def progress(done: int, total: int) -> None:
        if done >= 2000:
            raise OSError("No space left on device")

    with pytest.raises(LogError, match=f"the half-written {target} is removed") as caught:
        export_foxglove(source, target, progress=progress)
    assert "No space left on device" in str(caught.value) and not target.exists()


def _decoded(message: object) -> object:
    """An SDK message (its fields are not readable in Python) encoded and decoded against its own schema."""
    schema = type(message).get_schema()
    return _protobuf_class(schema.name, schema.data).FromString(message.encode())


def _matrix(q: object) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_the_head_transforms_place_the_camera_where_the_camera_model_has_it():
    rng = np.random.default_rng(3)
    for _ in range(5):
        joints = stand_pose().astype(np.float64)
        for name in robot.HEAD_JOINTS:
            spec = robot.JOINTS[robot.JOINT_INDEX[name]]
            joints[robot.JOINT_INDEX[name]] = rng.uniform(spec.lower, spec.upper)
        tf = _decoded(head_transforms(joints, 0)).transforms
        assert [(t.parent_frame_id, t.child_frame_id) for t in tf] == [("robot", "head"), ("head", "camera")]
        position, rotation = np.zeros(3), np.eye(3)
        for t in tf:  # compose robot -> head -> camera
            position = position + rotation @ np.array([t.translation.x, t.translation.y, t.translation.z])
            rotation = rotation @ _matrix(t.rotation)
        cam = CameraPose.from_joints(joints)
        assert np.allclose(position, cam.position, atol=1e-9)
        assert np.allclose(rotation[:, 2], cam.rotation[:, 0], atol=1e-9)  # optical z: the camera's forward
        assert np.allclose(rotation[:, 0], -cam.rotation[:, 1], atol=1e-9)  # optical x: right


def _strings(value: object) -> list[str]:
    """Every string in a JSON value, keys included."""
    if isinstance(value, dict):
        return [s for k, v in value.items() for s in (k, *_strings(v))]
    if isinstance(value, list):
        return [s for v in value for s in _strings(v)]
    return [value] if isinstance(value, str) else []


def test_the_shipped_layout_is_the_built_one_and_names_only_topics_and_fields_we_write():
    assert LAYOUT_PATH.read_text("utf-8") == layout_json(), "run python -m station.foxglove.layout"
    kinds = {t: k for conv in [*robot_conversions(), *TRUTH_CONVERSIONS] for t, k in conv.topics.items()}
    ours = set(kinds) | {FIELD_TOPIC}
    strings = [s for s in _strings(json.loads(layout_json())) if s.startswith("/")]
    named = {s.split(".")[0] for s in strings}  # plots: topic.field
    assert {IMAGE_TOPIC, LOG_TOPIC, FIELD_TOPIC, "/numbers/status"} <= named <= ours, named - ours
    plotted = [s.split(".", 1) for s in strings if "." in s]
    assert len(plotted) >= 6
    for topic, name in plotted:  # a plot of a field its topic does not have draws nothing, silently
        kind = kinds[topic]
        assert isinstance(kind, dict) and name in kind["properties"], f"{topic}.{name}: no such field"


# --- live -------------------------------------------------------------------------------------------------------


async def _connect(port: int) -> tuple[websockets.ClientConnection, dict[str, dict]]:
    """A Foxglove client: connected, the server's info read, its channels by topic."""
    ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], max_size=2**24)
    channels: dict[str, dict] = {}
    while not channels:
        reply = json.loads(await asyncio.wait_for(ws.recv(), 10.0))
        if reply["op"] == "advertise":
            channels = {c["topic"]: c for c in reply["channels"]}
    return ws, channels


async def _subscribe(ws: websockets.ClientConnection, channels: dict[str, dict], topics: dict[int, str]) -> None:
    subscriptions = [{"id": sid, "channelId": channels[topic]["id"]} for sid, topic in topics.items()]
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))


def _decoder(channel: dict) -> type:
    return _protobuf_class(channel["schemaName"], base64.b64decode(channel["schema"]))


def test_the_live_server_wants_a_stream_only_while_a_client_subscribes_and_counts_bad_input():
    server = FoxgloveServer(port=0)
    server.start()
    try:
        assert not server.wants(CameraImage.TYPE)

        async def session() -> None:
            ws, channels = await _connect(server.port)
            async with ws:
                await ws.send("{not json")
                await ws.send(b"\x99junk")
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 9, "channelId": 99999}]}))
                await _subscribe(ws, channels, {1: IMAGE_TOPIC})
                await asyncio.to_thread(wait_for, lambda: server.wants(CameraImage.TYPE), 10.0, what="subscribed")
                assert not server.wants("text_log") and not server.wants("no_such_stream")
                server.publish(CameraImage(1.0, 30, np.full((160, 208, 3), 128, np.uint8)))
                while not isinstance(data := await asyncio.wait_for(ws.recv(), 10.0), bytes):
                    pass
                assert data[0] == 1 and int.from_bytes(data[1:5], "little") == 1  # messageData, subscription 1
                image = _decoder(channels[IMAGE_TOPIC]).FromString(data[13:])
                assert image.data == yuv_to_rgb(np.full((160, 208, 3), 128, np.uint8)).tobytes()

        asyncio.run(session())
        wait_for(lambda: not server.wants(CameraImage.TYPE), 10.0, what="the client gone")
        wait_for(lambda: server.bad_input >= 3, 10.0, what="3 bad inputs counted")
        assert server.bad_input == 3 and server.failed == 0

        async def reset() -> None:  # a client gone without closing: the SDK says so, and it is no bad input
            ws, _ = await _connect(server.port)
            ws.transport.abort()

        with _captured("foxglove") as records:
            asyncio.run(reset())
            wait_for(lambda: any("reset" in r.getMessage() for r in records), 10.0, what="the SDK's report of it")
        assert server.bad_input == 3  # and the report reached the root logger (the player's log)
    finally:
        server.stop()
    assert logging.getLogger(SDK_CLIENT_LOGGER).propagate and not logging.getLogger(SDK_CLIENT_LOGGER).filters


class _Records(logging.Handler):
    def __init__(self, prefix: str) -> None:
        super().__init__(logging.WARNING)
        self.prefix, self.records = prefix, []

    def emit(self, record: logging.LogRecord) -> None:
        if record.name.startswith(self.prefix):
            self.records.append(record)


class _captured:
    """The root logger's records (warnings and worse) of loggers named `prefix`..., while in the block."""

    def __init__(self, prefix: str) -> None:
        self.handler = _Records(prefix)

    def __enter__(self) -> list[logging.LogRecord]:
        logging.getLogger().addHandler(self.handler)
        return self.handler.records

    def __exit__(self, *exc: object) -> None:
        logging.getLogger().removeHandler(self.handler)


def test_the_live_server_refuses_an_address_beyond_loopback_and_names_its_url():
    with pytest.raises(ValueError, match="cannot carry the shared token"):
        FoxgloveServer("0.0.0.0", 0)
    assert FoxgloveServer("::1", 8765).url == "ws://[::1]:8765"
    assert FoxgloveServer(port=8765).url == "ws://127.0.0.1:8765"
    with pytest.raises(SystemExit):
        parse_args(["--sim", "--foxglove-port", "0", "--foxglove-host", "0.0.0.0"])
    assert parse_args(["--sim", "--foxglove-port", "0"]).foxglove_host == "127.0.0.1"


async def _next_data(ws: websockets.ClientConnection) -> tuple[int, bytes]:
    """The next messageData: (subscription id, payload)."""
    while not isinstance(data := await asyncio.wait_for(ws.recv(), 10.0), bytes) or data[0] != 1:
        pass
    return int.from_bytes(data[1:5], "little"), data[13:]


async def _watch(server: FoxgloveServer, topic: str, stream: str) -> tuple[websockets.ClientConnection, dict]:
    """A client of `server` subscribed to `topic` (subscription 1), once the server wants `stream`."""
    ws, channels = await _connect(server.port)
    await _subscribe(ws, channels, {1: topic})
    await asyncio.to_thread(wait_for, lambda: server.wants(stream), 10.0, what=f"{topic} subscribed")
    return ws, channels


def test_a_client_watching_the_calibration_alone_costs_no_image_conversion():
    server = FoxgloveServer(port=0)
    server.start()
    try:

        async def session() -> object:
            ws, channels = await _watch(server, CALIBRATION_TOPIC, CameraImage.TYPE)
            async with ws:
                server.publish(CameraImage(1.0, 30, np.full((160, 208, 3), 128, np.uint8)))
                sid, data = await _next_data(ws)
                assert sid == 1
                return _decoder(channels[CALIBRATION_TOPIC]).FromString(data)

        calibration = asyncio.run(session())
        assert (calibration.width, calibration.height) == (robot.CAMERA_WIDTH, robot.CAMERA_HEIGHT)
        wait_for(lambda: server.sent >= 1, 10.0, what="a message sent")
        assert server.sent == 1 and server.failed == 0  # the calibration, and no image converted beside it
    finally:
        server.stop()


def test_the_live_server_survives_what_it_cannot_convert_and_stop_returns_with_a_conversion_hung():
    release = threading.Event()

    def troublesome(msg: TextLog, ns: int) -> list:
        if msg.text == "bad":
            raise ValueError("bad on purpose")
        if msg.text == "hang":
            release.wait(60.0)
        return []

    server = FoxgloveServer(
        port=0, conversions=[Conversion(TextLog.TYPE, {LOG_TOPIC: Log}, troublesome)], queue_length=4
    )
    server.start()
    stopper = threading.Thread(target=server.stop)
    try:

        async def session() -> str:
            ws, channels = await _watch(server, LOG_TOPIC, TextLog.TYPE)
            async with ws:
                server.publish(TextLog(1.0, "INFO", "test", "bad"))
                server.publish(object())  # not a message at all (a bug of the caller's)
                await asyncio.to_thread(wait_for, lambda: server.failed == 2, 10.0, what="2 failures counted")
                server.publish(TextLog(2.0, "INFO", "test", "good"))
                _, data = await _next_data(ws)
                return _decoder(channels[LOG_TOPIC]).FromString(data).message

        assert asyncio.run(session()) == "good"  # the thread lives on
        for k in range(10):  # one hangs in its conversion; the queue fills behind it
            server.publish(TextLog(3.0 + k, "INFO", "test", "hang"))
        assert server.dropped > 0
        stopper.start()
        stopper.join(STOP_WAIT + 10.0)
        assert not stopper.is_alive(), "stop() blocked"
    finally:
        release.set()
        if not stopper.is_alive():
            server.stop()


def test_a_client_subscribes_to_a_real_player_camera_and_receives_an_image():
    port = free_port()
    player = PlayerProcess(0, seed=2, extra=[*private_gc(), "--foxglove-port", str(port)], quiet=True).start()
    try:
        player.wait_listening(120.0)

        async def session() -> tuple[object, list[str]]:
            ws, channels = await _connect(port)
            async with ws:
                assert TRUTH_TOPIC in channels and "/cerberus/ground_truth" in channels  # the root handed them on
                await _subscribe(ws, channels, {1: IMAGE_TOPIC, 2: LOG_TOPIC})
                image, logs = None, []
                image_class, log_class = _decoder(channels[IMAGE_TOPIC]), _decoder(channels[LOG_TOPIC])
                loop = asyncio.get_running_loop()
                deadline = loop.time() + 60.0
                while image is None or not any("bad input" in text for text in logs):
                    assert loop.time() < deadline, f"image {image is not None}, log lines {logs}"
                    data = await asyncio.wait_for(ws.recv(), 60.0)
                    if isinstance(data, bytes) and data[0] == 1:
                        sid = int.from_bytes(data[1:5], "little")
                        if sid == 1 and image is None:
                            image = image_class.FromString(data[13:])
                            await ws.send(b"\x99junk")  # counted, and said in the player's log (now watched)
                        else:
                            logs.append(log_class.FromString(data[13:]).message)
                return image, logs

        image, _ = asyncio.run(session())
        assert (image.width, image.height, image.encoding) == (208, 160, "rgb8")
        assert len(image.data) == 208 * 160 * 3 and len(set(image.data[::97])) > 10  # a picture, not a blank
    finally:
        assert player.stop(30.0) == 0
