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
3. Live, watched. The server's thread converts in the player's process, holding the GIL while it does, so what
   a watching client costs is not the Core thread's CPU time (one queue put a message) but the whole frame's
   wall time. A real player (`python -m player --sim --foxglove-port N`, MCL, playing, as fast as it can) is
   watched by a WebSocket client (this process) in alternating phases, the same run: subscribed to
   /numbers/status only, then to every channel (and reading all it is sent), ROUNDS_WATCHED times each. The
   player's own status (on /numbers/status, once a wall second) gives the figures, its first WATCH_SETTLE s
   of each phase left out (its Core-time median spans 64 frames): whole-frame wall time (1 / camera frames per
   wall second: physics, rendering, the Core, the server's thread between), the Core's median time per frame
   (wall clock: every stage, the outlets too), their medians per phase kind, and the ratios watched /
   unwatched. The machine's load average is stated beside them (others' load moves wall times; the ratio of
   phases alternated in one run is what to read).

Results: tests/bench/results/foxglove_export.json.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import websockets
from harness import Goal, finish, put, ratio, show, spread  # first: puts the repository on sys.path
from recording import make_long_log

from player.dock import Dock
from player.foxglove.conversions import STATUS_TOPIC
from player.foxglove.live_server import FoxgloveServer
from player.monitors import MONITOR_STREAMS
from player.outlets import Outlets
from protocol.log_reader import LogReader
from protocol.messages import PLAYER_STREAMS, CameraImage, PlayerStatus
from station.foxglove.export import export_foxglove
from station.player_process import PlayerProcess, free_port
from tests.rigs import private_gc

LOG_MINUTES = 1.0  # min, the exported log's length (the issue's)
GOAL_SPEED = 5.0  # x real time
GOAL_UNWATCHED_US = 30.0  # us per frame
QUESTIONS = 20_000  # per-frame questions timed per round
ROUNDS = 5
ROUNDS_WATCHED = 5  # phases of each kind (watched, unwatched), alternated; 3 under --quick
WATCH_PHASE = 14.0  # s of wall time per phase; 9 under --quick
WATCH_SETTLE = 4.0  # s at the start of a phase whose status is left out (the Core-time median's 64 frames)
SUBPROTOCOL = "foxglove.sdk.v1"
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


async def _watch_phases(port: int, rounds: int, phase: float) -> tuple[dict[bool, list[dict]], int]:
    """The player's status messages per phase kind (True: every channel watched), and the messages received."""
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], max_size=2**24) as ws:
        channels: dict[str, dict] = {}
        while not channels:
            reply = json.loads(await ws.recv())
            channels = {c["topic"]: c for c in reply["channels"]} if reply["op"] == "advertise" else {}
        others = [c["id"] for topic, c in channels.items() if topic != STATUS_TOPIC]
        await ws.send(
            json.dumps({"op": "subscribe", "subscriptions": [{"id": 0, "channelId": channels[STATUS_TOPIC]["id"]}]})
        )
        statuses: dict[bool, list[dict]] = {False: [], True: []}
        received = 0
        loop = asyncio.get_running_loop()
        for _ in range(rounds):
            for watched in (False, True):
                if watched:
                    subs = [{"id": k + 1, "channelId": cid} for k, cid in enumerate(others)]
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                else:
                    await ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": list(range(1, len(others) + 1))}))
                switched = loop.time()
                while (left := switched + phase - loop.time()) > 0:
                    try:
                        data = await asyncio.wait_for(ws.recv(), left)
                    except asyncio.TimeoutError:
                        break
                    if not isinstance(data, bytes) or data[0] != 1:
                        continue
                    received += 1
                    if int.from_bytes(data[1:5], "little") == 0 and loop.time() - switched >= WATCH_SETTLE:
                        statuses[watched].append(json.loads(data[13:]))
        return statuses, received


def measure_watched(figures: dict, quick: bool) -> None:
    """A real player watched by a client in alternating phases: whole frames and the Core's time, by wall clock."""
    port = free_port()
    extra = [*private_gc(), "--foxglove-port", str(port), "--localizer", "mcl", "--state", "PLAYING"]
    player = PlayerProcess(0, seed=11, extra=extra, realtime=False, quiet=True).start()
    try:
        player.wait_listening(180.0)
        load_before = os.getloadavg()[0]
        rounds, phase = (3, 9.0) if quick else (ROUNDS_WATCHED, WATCH_PHASE)
        statuses, received = asyncio.run(_watch_phases(port, rounds, phase))
        load_after = os.getloadavg()[0]
    finally:
        player.stop(30.0)
    for watched, name in ((False, "unwatched"), (True, "watched")):
        if not statuses[watched]:
            raise SystemExit(f"foxglove bench: no player status while {name}")
    frame_ms = {w: [1e3 / s["camera_fps"] for s in statuses[w] if s["camera_fps"]] for w in statuses}
    core_ms = {w: [s["core_ms"] for s in statuses[w]] for w in statuses}
    for watched, name in ((False, "unwatched"), (True, "watched")):
        figures.update(
            spread(f"live_{name}_frame_ms", frame_ms[watched], "ms per camera frame, wall clock (whole frame)")
        )
        figures.update(spread(f"live_{name}_core_ms", core_ms[watched], "ms per frame, wall clock (the Core's median)"))
    median = statistics.median
    put(
        figures,
        "live_watched_frame_ratio",
        ratio(median(frame_ms[True]), median(frame_ms[False])),
        "watched / unwatched",
    )
    put(figures, "live_watched_core_ratio", ratio(median(core_ms[True]), median(core_ms[False])), "watched / unwatched")
    put(figures, "live_watched_messages_received", received, "messages (the client's, all phases)")
    put(figures, "live_watched_load_before", load_before, "1-min load average, runnable tasks (2 cores)")
    put(figures, "live_watched_load_after", load_after, "1-min load average, runnable tasks (2 cores)")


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
        measure_watched(figures, args.quick)
    show("foxglove export and live server", figures)
    return finish("foxglove_export", figures, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
