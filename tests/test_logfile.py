"""The log format: MCAP files written and read back, a killed writer's file, damaged files, bad input."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from player.recorder import LogRecorder
from protocol.codec import decode
from protocol.log_format import LogError
from protocol.log_reader import LogReader
from protocol.log_writer import LogWriter, create_log_file, log_file_name
from protocol.messages import (
    CameraImage,
    CrashReport,
    GameState,
    JointStates,
    Odometry,
    PlayerStatus,
    Pose2D,
    TextLog,
)
from protocol.robot import CAMERA_HEIGHT, CAMERA_WIDTH, NUM_JOINTS
from tests.scheduling import policies, require_batch_scheduling
from tests.waiting import wait_for

FPS = 30


def frame_messages(k: int, rng: np.random.Generator) -> list:
    """What a player publishes at camera frame k: a noisy image (as compressible as the simulator's), and more."""
    t = k / FPS
    image = rng.integers(0, 256, (CAMERA_HEIGHT, CAMERA_WIDTH, 3), dtype=np.uint8)
    out = [
        CameraImage(t, k, image),
        JointStates(t, rng.normal(size=NUM_JOINTS).astype(np.float32), np.zeros(NUM_JOINTS, np.float32)),
        Odometry(t, Pose2D(0.01 * k, -0.002 * k, 0.001 * k)),
        GameState("PLAYING", secs_remaining=600 - k // FPS),  # no time field: takes the frame's
    ]
    if k % 10 == 0:
        out.append(TextLog(t, "INFO", "test", f"line at frame {k}"))
    if k % FPS == 0:
        out.append(PlayerStatus(t, k, 30.0, 1.0, 2.0, 0, 0, 0))
    return out


def write_log(path: Path, frames: int, seed: int = 0, **kwargs) -> list:
    rng = np.random.default_rng(seed)
    sent = []
    with LogWriter(path, **kwargs) as writer:
        for k in range(frames):
            for msg in frame_messages(k, rng):
                writer.write(msg, wall_time=1e9 + k)
                sent.append(msg)
    return sent


def same(a: list, b: list) -> bool:
    return len(a) == len(b) and all(type(x) is type(y) and x == y for x, y in zip(a, b))


def test_written_messages_read_back_identical_in_order_with_log_time_frame_and_wall(tmp_path):
    path = tmp_path / "a.mcap"
    sent = write_log(path, 90)
    with LogReader(path) as reader:
        assert reader.complete and reader.warnings == []
        got = list(reader)
        assert same([m.message for m in got], sent)
        assert reader.types == ("camera_image", "game_state", "joint_states", "odometry", "player_status", "text_log")
        # Log time is the message's own time; GameState (no time) takes its frame's; frame numbers ride along.
        game = [m for m in got if isinstance(m.message, GameState)]
        assert [g.time for g in game] == pytest.approx([k / FPS for k in range(90)])
        assert [g.frame for g in game] == list(range(90))
        assert got[0].wall == pytest.approx(1e9)
        assert len(reader.frames) == 90 and reader.frame_type == "camera_image"
        assert reader.duration == pytest.approx(89 / FPS)


def test_the_file_is_standard_mcap_that_the_mcap_package_reads_with_the_wire_encoding(tmp_path):
    path = tmp_path / "a.mcap"
    sent = write_log(path, 10)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == len(sent)
        topics = {c.topic: c.message_encoding for c in summary.channels.values()}
        assert topics["camera_image"] == "msgpack" and set(topics) >= {"odometry", "game_state"}
        first = next(reader.iter_messages())
        envelope = decode(first[2].data)  # the wire's {type, seq, t, body}
        assert envelope.message == sent[0] and first[2].sequence == 0
        compressions = {c.compression for c in summary.chunk_indexes}
        assert compressions == {"zstd"}


def test_files_are_named_by_time_and_never_overwritten(tmp_path):
    when = __import__("datetime").datetime(2026, 12, 12, 10, 0, 0)
    assert log_file_name(when) == "2026-12-12T10-00-00.mcap"
    paths = []
    for _ in range(3):
        path, f = create_log_file(tmp_path / "logs", when)
        f.write(b"x")
        f.close()
        paths.append(path.name)
    assert paths == ["2026-12-12T10-00-00.mcap", "2026-12-12T10-00-00-1.mcap", "2026-12-12T10-00-00-2.mcap"]
    with pytest.raises(LogError, match="never overwritten"):
        LogWriter(tmp_path / "logs" / paths[0])
    assert (tmp_path / "logs" / paths[0]).read_bytes() == b"x"


def test_seeking_by_time_and_by_frame_number(tmp_path):
    path = tmp_path / "a.mcap"
    write_log(path, 200, chunk_bytes=200_000)  # several chunks
    with LogReader(path) as reader:
        assert len(reader.chunk_offsets) > 10
        k = reader.find_frame(137)
        assert k == 137 and reader.frame_number(int(reader.frames[k])) == 137
        shown = [reader[i].message for i in reader.state_at(reader.index_after(137 / FPS))]
        camera = [m for m in shown if isinstance(m, CameraImage)]
        assert len(camera) == 1 and camera[0].frame == 137  # the newest image at that time, nothing after it
        assert {type(m) for m in shown} >= {CameraImage, JointStates, Odometry, GameState}
        assert all(m.time <= 137 / FPS + 1e-9 for m in shown if hasattr(m, "time"))
        assert reader.find_frame(10_000) is None


def test_finding_a_frame_number_among_uneven_ones(tmp_path):
    path = tmp_path / "a.mcap"
    numbers = [k for k in range(400) if k % 7 and not 100 <= k < 180] + list(range(1000, 1010))  # drops, a jump
    image = np.zeros((CAMERA_HEIGHT, CAMERA_WIDTH, 3), np.uint8)
    with LogWriter(path, chunk_bytes=300_000) as w:
        for k, number in enumerate(numbers):
            w.write(CameraImage(k / FPS, number, image))
    with LogReader(path) as reader:
        for wanted in range(-3, 1015):
            expected = next((i for i, n in enumerate(numbers) if n >= wanted), None)
            assert reader.find_frame(wanted) == expected, wanted


def test_a_restarted_clock_continues_the_log_instead_of_going_back(tmp_path):
    path = tmp_path / "a.mcap"
    with LogWriter(path) as w:
        for t in (10.0, 10.5, 0.0, 0.5):  # a player restarted between 10.5 and 0.0
            w.write(Odometry(t, Pose2D(0, 0, 0)))
    with LogReader(path) as reader:
        assert list(reader.times) == pytest.approx([10.0, 10.5, 10.5, 11.0])
        assert [m.message.time for m in reader] == [10.0, 10.5, 0.0, 0.5]  # the messages themselves unchanged


def test_the_recorder_queues_in_order_counts_and_finishes_the_file(tmp_path):
    rec = LogRecorder(tmp_path, streams={"odometry", "text_log"})
    assert rec.wants("odometry") and not rec.wants("camera_image")
    for k in range(500):
        rec.record(Odometry(k / FPS, Pose2D(k, 0, 0)))
        rec.record(GameState("PLAYING"))  # not a recorded stream
    rec.record(TextLog(1.0, "INFO", "x", "y"))
    path = rec.stop()
    assert rec.dropped == 0 and rec.written == 501 and rec.counts == {"odometry": 500, "text_log": 1}
    assert path.parent == tmp_path and path.name.endswith(".mcap")
    with LogReader(path) as reader:
        assert reader.complete and [m.message.pose.x for m in reader if isinstance(m.message, Odometry)] == list(
            range(500)
        )


def test_the_recorders_writer_is_scheduled_as_a_batch_thread(tmp_path):
    """Woken about 13 times a frame while a match records, the writer waits for a free core instead of
    preempting the Core's frame, as the dock's writers do."""
    require_batch_scheduling()
    rec = LogRecorder(tmp_path)
    try:
        wait_for(lambda: os.SCHED_BATCH in policies("log-writer-"), what="the recorder's writer, batch scheduled")
    finally:
        rec.stop()


def test_a_full_queue_drops_and_counts_instead_of_blocking(tmp_path):
    # A disk ten times slower than the loop: every message closes (compresses, writes) a chunk of its own.
    rec = LogRecorder(tmp_path, queue_length=2, chunk_bytes=1)
    rng = np.random.default_rng(0)
    images = [rng.integers(0, 256, (CAMERA_HEIGHT, CAMERA_WIDTH, 3), dtype=np.uint8) for _ in range(4)]
    for k in range(2000):
        rec.record(CameraImage(k / FPS, k, images[k % 4]))
    rec.stop()
    assert rec.dropped > 0 and rec.written + rec.dropped == 2000
    with LogReader(rec.path) as reader:
        frames = [m.message.frame for m in reader]
    assert len(frames) == rec.written and frames == sorted(frames)  # what was kept is in order


WRITER_SCRIPT = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    from player.recorder import LogRecorder
    from protocol.messages import CameraImage, Odometry, Pose2D
    rec = LogRecorder(sys.argv[1])
    print(rec.path, flush=True)
    rng = np.random.default_rng(1)
    start = time.monotonic()
    k = 0
    while True:
        t = k / 30
        while time.monotonic() - start < t:
            time.sleep(0.002)
        image = np.full((160, 208, 3), k % 256, np.uint8)
        image[::7] = rng.integers(0, 256, (len(image[::7]), 208, 3), dtype=np.uint8)
        rec.record(CameraImage(t, k, image))
        rec.record(Odometry(t, Pose2D(k, 0, 0)))
        print(f"sent {t:.4f}", flush=True)
        k += 1
    """
)


def test_a_writer_killed_with_sigkill_leaves_a_file_readable_up_to_its_last_second(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-c", WRITER_SCRIPT, str(tmp_path)],
        stdout=subprocess.PIPE,
        text=True,
        cwd=Path(__file__).resolve().parents[1],
    )
    try:
        path = Path(proc.stdout.readline().strip())
        last = 0.0
        while last < 3.0:
            line = proc.stdout.readline()
            assert line, "the writer died"
            last = float(line.split()[1])
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        for line in proc.stdout:  # messages queued before the kill
            last = max(last, float(line.split()[1]))
    finally:
        if proc.poll() is None:
            proc.kill()
    with LogReader(path) as reader:
        assert not reader.complete
        odometry = [m.message for m in reader if isinstance(m.message, Odometry)]
        images = [m.message for m in reader if isinstance(m.message, CameraImage)]
        # Chunks close at least every second (plus a quarter second of idle tick and some scheduling slack).
        assert odometry[-1].time >= last - 1.6, f"recovered up to {odometry[-1].time:.2f} s of {last:.2f} s sent"
        assert [o.pose.x for o in odometry] == list(range(len(odometry)))  # nothing missing before the end
        assert all(int(img.image[1, 0, 0]) == img.frame % 256 for img in images)  # images intact


def test_a_damaged_chunk_is_skipped_with_a_warning_naming_the_file_and_offset(tmp_path):
    path = tmp_path / "a.mcap"
    sent = write_log(path, 120, chunk_bytes=150_000)
    with LogReader(path) as reader:
        offsets = reader.chunk_offsets
        per_chunk = [int((reader._chunk == n).sum()) for n in range(len(offsets))]
    assert len(offsets) >= 6
    bad = 3
    data = bytearray(path.read_bytes())
    middle = (offsets[bad] + offsets[bad + 1]) // 2
    data[middle : middle + 64] = bytes(64)  # zero 64 bytes inside the compressed records
    path.write_bytes(bytes(data))
    with LogReader(path) as reader:
        got = [m.message for m in reader]
        warnings = list(reader.warnings)
    before = sum(per_chunk[:bad])
    assert same(got[:before], sent[:before]), "everything before the damage is read"
    assert len(got) == len(sent) - per_chunk[bad]  # only the damaged chunk's messages are missing
    assert any(str(path) in w and f"byte offset {offsets[bad]}" in w and "damaged" in w for w in warnings), warnings


def test_damaged_framing_is_read_up_to_the_damage(tmp_path):
    path = tmp_path / "a.mcap"
    sent = write_log(path, 60, chunk_bytes=150_000)
    with LogReader(path) as reader:
        offsets = reader.chunk_offsets
        before = int((reader._chunk < 2).sum())
    data = bytearray(path.read_bytes())
    data[offsets[2] + 1 : offsets[2] + 9] = (2**62).to_bytes(8, "little")  # the third chunk's length: absurd
    path.write_bytes(bytes(data))
    with LogReader(path) as reader:
        got = [m.message for m in reader]
        assert same(got, sent[:before])
        assert any(f"byte offset {offsets[2]}" in w for w in reader.warnings), reader.warnings


def test_a_file_cut_anywhere_reads_whole_chunks_before_the_cut(tmp_path):
    path = tmp_path / "a.mcap"
    sent = write_log(path, 60, chunk_bytes=150_000)
    data = path.read_bytes()
    with LogReader(path) as reader:
        offsets = reader.chunk_offsets
        upto = [int((reader._chunk <= n).sum()) for n in range(len(offsets))]  # messages in chunks 0..n
    for cut in (offsets[3] - 1, offsets[3] + 5, offsets[3] + 5000, len(data) - 3):
        path.write_bytes(data[:cut])
        with LogReader(path) as reader:
            got = [m.message for m in reader]
        whole = max(upto[n] for n in range(len(offsets) - 1) if offsets[n + 1] <= cut)  # chunk n ended before it
        assert len(got) >= whole and same(got, sent[: len(got)]), cut


@pytest.mark.parametrize(
    "content, problem",
    [(None, "cannot open"), (b"", "not an MCAP log"), (b"hello world, not a log", "not an MCAP log")],
)
def test_what_is_not_a_log_is_refused_naming_the_file(tmp_path, content, problem):
    path = tmp_path / "x.mcap"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(LogError, match=problem) as info:
        LogReader(path)
    assert str(path) in str(info.value)


def test_a_message_that_cannot_be_decoded_is_skipped_with_one_warning(tmp_path):
    path = tmp_path / "a.mcap"
    with LogWriter(path) as w:
        w.write(Odometry(0.0, Pose2D(0, 0, 0)))
        bogus = w.encode(CrashReport(0.1, 3, "planner", "E", "tb"))
        for k in range(3):  # the same bytes under a type this code does not know (a newer player's)
            w.write_encoded(type(bogus)("from_the_future", bogus.data.replace(b"crash_report", b"future_type_"),
                                        bogus.log_time + k, 3, bogus.wall_time))
        w.write(Odometry(0.2, Pose2D(1, 0, 0)))
    with LogReader(path) as reader:
        got = list(reader)
        assert [m.message.pose.x for m in got] == [0, 1]
        assert len([w for w in reader.warnings if "cannot be decoded" in w]) == 1
