"""Foxglove (issue 18): a real player's recording exported with Foxglove's schemas and read back with the standard
`mcap` reader, every channel decoded against its schema; the camera pixel for pixel; a log cut off and a damaged
chunk; the live server on a real player process, with a WebSocket client (the `websockets` package)."""

from __future__ import annotations

import asyncio
import base64
import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader

from player.__main__ import parse_args
from player.foxglove.conversions import IMAGE_TOPIC, LOG_TOPIC, head_transforms, robot_conversions
from player.foxglove.live_server import FoxgloveServer
from player.vision.camera_geometry import CameraPose
from player.vision.display import yuv_to_rgb
from protocol import robot
from protocol.foxglove_scene import FIELD_TOPIC, TRUTH_CONVERSIONS, TRUTH_TOPIC
from protocol.log_format import NS, LogError
from protocol.log_reader import LogReader
from protocol.log_writer import LogWriter
from protocol.messages import CameraImage, CrashReport, Pose2D, RobotTruth, TextLog, WorldTruth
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
        wait_for(lambda: _frames(path) >= 40, 120.0, what="40 camera frames in the log")
    finally:
        player.stop(30.0)
    return path


def _frames(path: Path) -> int:
    """Camera frames in a log (one still being written, too: 0 before its first bytes)."""
    try:
        with LogReader(path) as reader:
            return len(reader.positions(CameraImage.TYPE))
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
    pending = list(files)
    while pending:  # dependencies first, in whatever order the set lists them
        for f in list(pending):
            if all(dep in {g.name for g in files if g not in pending} for dep in f.dependency):
                pool.Add(f)
                pending.remove(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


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
                assert value.SerializeToString() == message.data or len(value.ListFields()) > 0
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
    frames = {t.child_frame_id for _, m in got["/tf"] for t in m.transforms}
    assert frames == {"robot", "head", "camera"}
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
    assert 0 < _camera_count(tmp_path / "out.mcap") == readable < _frames(recording)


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
    assert 0 < _camera_count(tmp_path / "again.mcap") < _frames(recording)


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


def test_the_shipped_layout_is_the_built_one_and_names_only_topics_we_write():
    assert LAYOUT_PATH.read_text("utf-8") == layout_json(), "run python -m station.foxglove.layout"
    ours = {t for conv in [*robot_conversions(), *TRUTH_CONVERSIONS] for t in conv.topics} | {FIELD_TOPIC}
    named = {s.split(".")[0] for s in _strings(json.loads(layout_json())) if s.startswith("/")}  # plots: topic.field
    assert {IMAGE_TOPIC, LOG_TOPIC, FIELD_TOPIC, "/numbers/status"} <= named <= ours, named - ours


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
    finally:
        server.stop()


def test_the_live_server_refuses_an_address_beyond_loopback():
    with pytest.raises(ValueError, match="cannot carry the shared token"):
        FoxgloveServer("0.0.0.0", 0)
    with pytest.raises(SystemExit):
        parse_args(["--sim", "--foxglove-port", "0", "--foxglove-host", "0.0.0.0"])
    assert parse_args(["--sim", "--foxglove-port", "0"]).foxglove_host == "127.0.0.1"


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
