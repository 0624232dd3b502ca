"""Foxglove (issue 18): how fast a log exports, and what the live server costs the player.

    python tests/bench/foxglove_export.py [--quick]

1. Export. A real player (`python -m player --sim --record DIR --localizer mcl --state PLAYING`, every stream,
   camera on, as fast as it can) records for 20 s of wall time (6 s under --quick); its log is made a 1-minute
   log by repeating its messages with shifted times and frames (recording.py's make_long_log: the content,
   so the compression, is the real player's). `cerberus log export --foxglove` (station.foxglove.export) then
   writes it for Foxglove, twice (the first warms the SDK and numba's cached kernels up; the second is
   measured). Figures: log seconds, the export's wall and CPU seconds (this process, every thread), speed =
   log seconds per second of each, sizes. Goal: at least 5x real time for the 1-minute log, judged on CPU time
   (the machine is shared with others' load: wall time is reported beside it, not judged).
2. Live, unwatched. A FoxgloveServer (player.foxglove.live_server) started with no client is added to the
   Core's outlets (player.outlets.Outlets, on a real Dock): the Core's per-frame question (which of the frame's
   monitor streams, the truth and the status any outlet wants) is timed with and without it (thread CPU time,
   the same loop, alternated in rounds). Figure: the server's added cost per frame, us; goal: at most 30 us
   (1 % of the player's median Core time, 3.18 ms in RESULTS.md): an unwatched server costs the player nothing
   it could measure, and no message is made or converted for it (checked: the server logs none).
3. Live, watched. A WebSocket client subscribes to every channel, and each frame's messages of the recording are
   published through the outlets: the Core thread's cost per frame (the question plus one queue put a
   message), and the server thread's conversion per frame as the export measures it (CPU per camera frame).

Results: tests/bench/results/foxglove_export.json.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import websockets
from harness import Goal, finish, put, ratio, show  # first: puts the repository on sys.path
from recording import make_long_log

from player.dock import Dock
from player.foxglove.live_server import FoxgloveServer
from player.monitors import MONITOR_STREAMS
from player.outlets import Outlets
from protocol.log_reader import LogReader
from protocol.messages import PLAYER_STREAMS, CameraImage, PlayerStatus
from station.foxglove.export import export_foxglove
from station.player_process import PlayerProcess
from tests.rigs import private_gc
from tests.waiting import wait_for

LOG_MINUTES = 1.0  # min, the exported log's length (the issue's)
GOAL_SPEED = 5.0  # x real time
GOAL_UNWATCHED_US = 30.0  # us per frame
QUESTIONS = 20_000  # per-frame questions timed per round
ROUNDS = 5
GOALS = [
    Goal("export_speed_cpu", ">=", GOAL_SPEED, "a 1-minute log exports at 5x real time or faster (CPU time), x"),
    Goal(
        "live_unwatched_cost_per_frame",
        "<=",
        GOAL_UNWATCHED_US,
        "an unwatched Foxglove server adds at most 30 us to a player's frame",
    ),
    Goal("live_unwatched_messages", "==", 0, "an unwatched Foxglove server converts no message"),
]
#: What the Core asks its outlets once a frame: the monitors, the truth hook's stream and (about 1 Hz) the status.
FRAME_STREAMS = (*MONITOR_STREAMS, "ground_truth")


def record(seconds: float, folder: Path) -> Path:
    """A log a real player recorded for `seconds` of wall time (MCL for particles, playing so that it walks)."""
    extra = [*private_gc(), "--record", str(folder), "--localizer", "mcl", "--state", "PLAYING"]
    player = PlayerProcess(0, seed=11, extra=extra, realtime=False, quiet=True).start()
    try:
        player.wait_listening(180.0)
        time.sleep(seconds)
    finally:
        player.stop(30.0)
    return next(folder.glob("*.mcap"))


def measure_export(source: Path, folder: Path, figures: dict) -> None:
    """Export `source` twice (the first warms up); the second's figures."""
    export_foxglove(source, folder / "warm-up.mcap")
    target = folder / "foxglove.mcap"
    report = export_foxglove(source, target)
    if report.warnings or report.skipped:
        raise SystemExit(f"foxglove bench: the export warned: {report.warnings} {dict(report.skipped)}")
    with LogReader(source) as reader:
        frames = len(reader.positions(CameraImage.TYPE))
    put(figures, "log_seconds", report.duration, "s of log time")
    put(figures, "log_camera_frames", frames, "frames")
    put(figures, "export_wall", report.wall, "s")
    put(figures, "export_cpu", report.cpu, "s (this process, all threads)")
    put(figures, "export_speed_wall", ratio(report.duration, report.wall), "x real time")
    put(figures, "export_speed_cpu", ratio(report.duration, report.cpu), "x real time")
    put(figures, "export_cpu_per_frame", 1e3 * report.cpu / frames, "ms per camera frame")
    put(figures, "source_mb_per_minute", os.path.getsize(source) / 1e6 / (report.duration / 60), "MB per log minute")
    put(figures, "export_mb_per_minute", os.path.getsize(target) / 1e6 / (report.duration / 60), "MB per log minute")
    put(figures, "export_messages", report.written, "Foxglove messages")


def _ask(outlets: Outlets, n: int) -> float:
    """Thread CPU seconds for `n` frames' questions (the Core's per-frame `wanted` and `wants`)."""
    started = time.thread_time()
    for _ in range(n):
        outlets.wanted(FRAME_STREAMS)
        outlets.wants(PlayerStatus.TYPE)
    return time.thread_time() - started


def measure_unwatched(figures: dict) -> None:
    """The per-frame question with and without an unwatched server, alternated in rounds."""
    dock = Dock(name="bench", team=1, number=2, streams=PLAYER_STREAMS, commands=(), port=0)
    dock.start()
    server = FoxgloveServer(port=0)
    server.start()
    try:
        plain, with_server = Outlets(dock), Outlets(dock, sinks=[server])
        without, withs = [], []
        for _ in range(ROUNDS):
            without.append(_ask(plain, QUESTIONS))
            withs.append(_ask(with_server, QUESTIONS))
        base, added = min(without) / QUESTIONS * 1e6, min(withs) / QUESTIONS * 1e6
        put(figures, "live_question_without_server", base, "us per frame (best of rounds)")
        put(figures, "live_question_unwatched_server", added, "us per frame (best of rounds)")
        put(figures, "live_unwatched_cost_per_frame", added - base, "us per frame")
        put(figures, "live_unwatched_messages", server.sent + server.dropped, "messages")
    finally:
        server.stop()
        dock.stop()


def measure_watched(source: Path, figures: dict) -> None:
    """A client subscribed to everything; the recording's frames published through the outlets."""
    dock = Dock(name="bench", team=1, number=2, streams=PLAYER_STREAMS, commands=(), port=0)
    dock.start()
    server = FoxgloveServer(port=0, queue_length=100_000)  # the bench measures the work, not the dropping
    server.start()
    with LogReader(source) as reader:
        frames: list[list] = []
        for item in reader:
            if item.message.TYPE == CameraImage.TYPE or not frames:
                frames.append([])
            frames[-1].append(item.message)
    stop = threading.Event()
    subscribed = threading.Event()
    received = [0]

    async def client() -> None:
        async with websockets.connect(
            f"ws://127.0.0.1:{server.port}", subprotocols=["foxglove.sdk.v1"], max_size=2**24
        ) as ws:
            channels = []
            while not channels:
                reply = json.loads(await ws.recv())
                channels = reply["channels"] if reply["op"] == "advertise" else []
            subs = [{"id": i, "channelId": c["id"]} for i, c in enumerate(channels)]
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            subscribed.set()
            while not stop.is_set():
                try:
                    data = await asyncio.wait_for(ws.recv(), 0.5)
                except asyncio.TimeoutError:
                    continue
                received[0] += isinstance(data, bytes)

    thread = threading.Thread(target=lambda: asyncio.run(client()), daemon=True)
    thread.start()
    try:
        subscribed.wait(30.0)
        outlets = Outlets(dock, sinks=[server])
        wait_for(lambda: server.wants(CameraImage.TYPE), 30.0, what="the client's subscriptions")
        started = time.thread_time()
        for messages in frames:
            outlets.wanted(FRAME_STREAMS)
            outlets.publish_all(messages)
        core = time.thread_time() - started
        wait_for(lambda: server._queue.empty(), 120.0, what="the server's queue emptied")
        put(figures, "live_watched_core_thread_per_frame", 1e6 * core / len(frames), "us per frame (Core thread)")
        put(figures, "live_watched_messages_sent", server.sent, "Foxglove messages")
        put(figures, "live_watched_failed", server.failed, "messages")
    finally:
        stop.set()
        thread.join(5.0)
        server.stop()
        dock.stop()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a shorter recording to make the 1-minute log from")
    args = p.parse_args(argv)
    figures: dict = {}
    with tempfile.TemporaryDirectory(prefix="foxglove-bench-") as tmp:
        folder = Path(tmp)
        short = record(6.0 if args.quick else 20.0, folder / "recording")
        long = folder / "one-minute.mcap"
        make_long_log(short, long, LOG_MINUTES)
        measure_export(long, folder, figures)
        measure_unwatched(figures)
        measure_watched(short, figures)
    show("foxglove export and live server", figures)
    return finish("foxglove_export", figures, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
