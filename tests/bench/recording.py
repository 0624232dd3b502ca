"""Recording and replay: the player's frame rate while it records every stream, log size, seek time, 10x replay.

    python tests/bench/recording.py [--quick]

1. Recording. `python -m player --sim --realtime --record DIR` (every stream, camera on)
   runs for 30 s (8 s under --quick), then the same player without --record, and so
   on in turn for 3 rounds (2 under --quick; the order swaps each round, so a trend
   in the machine's load cancels); a station link listens to player_status only.
   Figures: the player's camera frame rate and Core time per frame (medians of its
   status reports, with the smallest and largest), and log frames dropped: for each
   per-frame stream, camera frames the player ran minus messages in the logs.
   Baseline: the player without --record; ratio recording / baseline. Goals: 30 Hz while
   recording, judged twice: the recording run's own camera rate at least 29 Hz (as
   dock_latency judges it: a wall-clock promise, which a busy machine may break), and
   the ratio recording / baseline >= 0.96 (recording costs no camera frames; a busy
   machine slows both alike); and no dropped log frames.
2. Size: bytes per minute of log time of those recordings (every stream, raw frames).
3. Seek. A ten-minute log is made from the first recording by repeating its messages with
   shifted times and frame numbers (10 real minutes would take 10 minutes; the
   content, and so the compression, is the real player's). `--quick` makes 2 minutes.
   Seek time = a random time asked of station.replay.Replay until every monitor of a
   real StationUI has been handed the state at that time (the newest message of each
   stream, the last log lines), including opening no file (the log is open) and the
   chunk cache cold for the place (a random place). Median (with min and max) and
   p95 of 60 seeks, by time and by camera frame number. Baseline: the mcap package's
   own reader asked for the messages up to that time (what a reader without our
   index does: read from the start). Goal: at most 100 ms (p95, by time and by
   frame) on the 10-minute log; --quick skips it (a 2-minute log is shorter to
   search). The file was just written: the OS page cache is warm.
4. Replay at 10x. The replay plays that log at 10x into the StationUI, with the render
   loop at 10 Hz, for a while: achieved speed = log seconds shown per wall second.
   Baseline: the reader alone decoding every message in order (the most any replay
   could do). Goal: 10x sustained (achieved / requested >= 0.97).
5. Seek in a match recording (issue 16). A recording laid out as `cerberus match --record DIR`
   writes it, as long as the seek's log (10 minutes; 2 under --quick): DIR/world.mcap is synthetic,
   written with the real log writer (the world's truth of 8 robots and the ball at 30 Hz, the
   officials' MatchState at 2 Hz, a goal and a penalty line each minute), and DIR/players/<c>-<n>/
   holds 8 player logs, each a hard link to that 10-minute log made from the real player's recording
   (10 GB of distinct logs would take this machine minutes to write; a seek reads one robot's log, so
   the only thing the links share that real logs would not is the page cache when the robot picked
   changes). Seek time = the match station (MatchStationApp, replaying, a robot picked) moved to a
   random time as its time slider does, until the world's panels and the picked robot's tabs have been
   handed that moment; and seeks to the events listed (goals, penalties). Median (min, max) and p95 of
   60 seeks (20 under --quick). Also: opening the recording, and picking another robot (its log opened
   and brought to the match's time). Goal: p95 at most 200 ms on the 10-minute match; --quick skips it.

Every goal but the seek's is judged under --quick too (the same measurement, shorter).

Results: tests/bench/results/recording.json (name -> {value, unit}).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import random
import socket
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import viser
from harness import Goal, finish, percentile, put, ratio, show, spread  # first: puts the repository on sys.path
from mcap.reader import make_reader

from protocol.codec import decode
from protocol.log_format import NS
from protocol.log_reader import LogReader
from protocol.log_writer import LogWriter
from protocol.messages import MatchRobot, MatchState, PlayerStatus, Pose2D, RobotTruth, TextLog, WorldTruth
from station.link import PlayerLink
from station.match_replay import SLIDER_SLACK
from station.match_station import MatchStationApp
from station.player_process import PlayerProcess, free_port
from station.ui import StationUI

GOAL_FPS = 29.0  # Hz, the recording run's camera rate: 30 Hz, allowing for the odd late frame (as dock_latency)
GOAL_FPS_RATIO = 0.96  # camera rate recording / not recording: 29 Hz of 30
GOAL_SEEK_MS = 100.0  # ms, p95
GOAL_MATCH_SEEK_MS = 200.0  # ms, p95: a match recording (issue 16)
GOAL_SPEED = 10.0  # x real time, the replay speed asked for
GOAL_SPEED_RATIO = 0.97  # achieved / asked
NOT_QUICK_SEEK = "--quick seeks a 2-minute log, the goal is for 10 minutes"
GOALS = [
    Goal("camera_fps_recording", ">=", GOAL_FPS, "30 Hz camera while recording, Hz"),
    Goal(
        "camera_fps_ratio_recording_vs_baseline",
        ">=",
        GOAL_FPS_RATIO,
        "recording costs no camera frames: its rate over the rate without recording",
    ),
    Goal("log_frames_dropped", "==", 0, "no dropped log frames"),
    Goal("seek_by_time_p95", "<=", GOAL_SEEK_MS, "seek by time, ms", quick=False, why_not_quick=NOT_QUICK_SEEK),
    Goal("seek_by_frame_p95", "<=", GOAL_SEEK_MS, "seek by frame, ms", quick=False, why_not_quick=NOT_QUICK_SEEK),
    Goal("replay_ratio_10x_vs_requested", ">=", GOAL_SPEED_RATIO, "replay at 10x sustained"),
    Goal(
        "match_seek_p95",
        "<=",
        GOAL_MATCH_SEEK_MS,
        "seek in a 10-minute match with 8 player logs, ms",
        quick=False,
        why_not_quick="--quick seeks a 2-minute match, the goal is for 10 minutes",
    ),
]
ROBOTS = [(colour, number) for colour in ("red", "blue") for number in range(1, 5)]  # 8 players
MATCH_EVENT_EVERY = 60.0  # s of game time between the synthetic goals (a penalty half way between)
PER_FRAME = ("camera_image", "joint_states", "odometry", "ground_truth", "game_state")


def run_player(seconds: float, record: Path | None) -> tuple[list[PlayerStatus], Path | None]:
    """Run a realtime player for `seconds` (recording into `record` if given); its status reports and its log."""
    gc = [str(free_port(kind=socket.SOCK_DGRAM)) for _ in range(2)]
    extra = ["--gc-port", gc[0], "--gc-return-port", gc[1]]
    if record is not None:
        extra += ["--record", str(record)]
    player = PlayerProcess(0, seed=7, extra=extra, quiet=True).start()
    statuses: list[PlayerStatus] = []
    try:
        port = player.wait_listening(90.0)
        link = PlayerLink("127.0.0.1", port, streams={"player_status": 10.0}, name="bench")
        link.add_handler("player_status", lambda m: statuses.append(m))  # type: ignore[arg-type]
        with link:
            if not link.wait_connected(30.0):
                raise SystemExit(f"recording bench: cannot connect to the player: {link.state}")
            time.sleep(seconds)
    finally:
        player.stop(30.0)
    log = next(iter(sorted(record.glob("*.mcap"))), None) if record is not None else None
    return statuses[2:] or statuses, log  # the first reports include start-up


def steady(statuses: list[PlayerStatus], field: str) -> list[float]:
    """The player's `field` in each status report (about one a second); [nan] when there were none."""
    return [float(getattr(s, field)) for s in statuses] or [float("nan")]


def dropped_frames(log: Path) -> tuple[int, int, dict[str, int]]:
    """(camera frames the player ran while recording, messages missing over the per-frame streams, counts)."""
    with LogReader(log) as reader:
        frames = [reader.frame_number(int(i)) for i in reader.positions("camera_image")]
        counts = {c.type: c.count for c in reader.channels()}
    ran = frames[-1] - frames[0] + 1
    missing = sum(max(0, ran - counts.get(name, 0)) for name in PER_FRAME)
    return ran, missing, counts


def make_long_log(source: Path, target: Path, minutes: float) -> float:
    """Repeat `source`'s messages with shifted time and frame into a log of `minutes`; seconds it took."""
    with LogReader(source) as reader:
        items = list(reader)
    span = items[-1].time - items[0].time + 1 / 30
    frames = max(m.frame for m in items) - min(m.frame for m in items) + 1
    started = time.perf_counter()
    with LogWriter(target) as writer:
        lap = 0
        while lap * span < minutes * 60:
            dt, df = lap * span, lap * frames
            for item in items:
                msg = item.message
                changes = {}
                if hasattr(msg, "time") and isinstance(msg.time, float):
                    changes["time"] = msg.time + dt
                if hasattr(msg, "frame") and isinstance(msg.frame, int):
                    changes["frame"] = msg.frame + df
                writer.write(dataclasses.replace(msg, **changes) if changes else msg, item.wall + dt)
            lap += 1
    return time.perf_counter() - started


def measure_seeks(path: Path, count: int) -> tuple[float, dict[str, list[float]]]:
    """Ms to open `path` in a StationUI, and per seek (ms): `by_time`, `by_frame` and the baseline `naive`."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    ui = StationUI(server, "bench", command=None)
    replay = ui.tools.replay
    try:
        started = time.perf_counter()
        ui.tools.open(path)
        open_ms = (time.perf_counter() - started) * 1000
        reader = replay.reader
        assert reader is not None
        rng = random.Random(1)
        by_time, by_frame, naive = [], [], []
        first = reader.frame_number(int(reader.frames[0]))
        last = reader.frame_number(int(reader.frames[-1]))
        for k in range(count):
            t = rng.uniform(reader.start, reader.end)
            began = time.perf_counter()
            replay.seek_time(t)
            by_time.append((time.perf_counter() - began) * 1000)
            number = rng.randint(first, last)
            began = time.perf_counter()
            assert replay.seek_frame_number(number), number
            by_frame.append((time.perf_counter() - began) * 1000)
            assert ui.camera._frame == number
            if k < max(6, count // 10):  # the baseline is slow: fewer samples
                began = time.perf_counter()
                with open(path, "rb") as f:
                    newest = {}
                    for _, channel, message in make_reader(f).iter_messages(ending_at=round(t * NS)):
                        newest[channel.topic] = decode(message.data).message
                naive.append((time.perf_counter() - began) * 1000)
    finally:
        ui.tools.stop()
        server.stop()
    return open_ms, {"by_time": by_time, "by_frame": by_frame, "naive": naive}


def measure_replay(path: Path, seconds: float) -> dict[str, float]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    ui = StationUI(server, "bench", command=None)
    replay = ui.tools.replay
    stop = threading.Event()

    def render() -> None:
        while not stop.wait(0.1):
            ui.render()

    renderer = threading.Thread(target=render, daemon=True)
    try:
        ui.tools.open(path)
        renderer.start()
        replay.speed = GOAL_SPEED
        t0, shown0 = replay.state.time, ui.camera.shown
        began = time.monotonic()
        replay.play()
        time.sleep(seconds)
        t1, elapsed, shown1 = replay.state.time, time.monotonic() - began, ui.camera.shown
        replay.pause()
        speed = (t1 - t0) / elapsed
        images = (shown1 - shown0) / elapsed
        reader = replay.reader
        assert reader is not None
        began = time.perf_counter()
        n = min(len(reader), 30_000)
        for i in range(n):
            reader.get(i)
        decode_speed = (reader.times[n - 1] - reader.times[0]) / (time.perf_counter() - began)
    finally:
        stop.set()
        renderer.join(2.0)
        ui.tools.stop()
        server.stop()
    return {"speed": speed, "images_per_s": images, "decode_only_speed": float(decode_speed)}


def make_match_recording(player_log: Path, directory: Path) -> float:
    """A match recording in `directory` over `player_log`'s span: a synthetic world log and 8 player logs (hard
    links to `player_log`); seconds it took."""
    started = time.perf_counter()
    with LogReader(player_log) as reader:
        start, end = reader.start, reader.end
    robots = [MatchRobot(colour, number, f"127.0.0.1:{54000 + k}") for k, (colour, number) in enumerate(ROBOTS)]
    directory.mkdir(parents=True, exist_ok=True)
    with LogWriter(directory / "world.mcap", metadata={"match": "{}"}) as world:
        frames = int((end - start) * 30)
        for frame in range(frames + 1):
            t = start + frame / 30.0
            truths = tuple(
                RobotTruth(c, n, Pose2D(math.sin(t / 7 + k), math.cos(t / 5 + k), t % 6.28), 0.12, 0.0, 0.2, False)
                for k, (c, n) in enumerate(ROBOTS)
            )
            world.write(WorldTruth(t, frame, truths, (math.sin(t / 3), math.cos(t / 4), 0.042), (0.1, 0.0, 0.0)))
            if frame % 15 == 0:  # the officials: 2 Hz
                goals = int((t - start) // MATCH_EVENT_EVERY)
                world.write(MatchState(t, "PLAYING", True, 600.0 - (t - start), "red", (goals, 0), (1000, 1000),
                                       robots=tuple(robots)))  # fmt: skip
            if frame and frame % int(MATCH_EVENT_EVERY * 30) == 0:
                world.write(TextLog(t, "INFO", "match.gamecontroller", "goal: red scores: ball over the line"))
            if frame % int(MATCH_EVENT_EVERY * 30) == int(MATCH_EVENT_EVERY * 15):
                world.write(TextLog(t, "INFO", "match.gamecontroller", "penalty: blue 2: player pushing (pushed)"))
    for colour, number in ROBOTS:
        folder = directory / "players" / f"{colour}-{number}"
        folder.mkdir(parents=True)
        os.link(player_log, folder / player_log.name)
    return time.perf_counter() - started


def measure_match_seeks(directory: Path, count: int) -> dict[str, list[float]]:
    """Ms per seek of the match station replaying `directory` (a robot picked): `slider`, `event`; and `open`,
    `pick` (another robot's log opened at the match's time)."""
    began = time.perf_counter()
    app = MatchStationApp(None, port=0, replay=directory)
    times: dict[str, list[float]] = {"open": [(time.perf_counter() - began) * 1000], "slider": [], "event": [],
                                     "pick": []}  # fmt: skip
    try:
        assert app.match_replay is not None
        match, controls, player = app.match_replay, app.replay_controls, app.ui.tools.replay
        rng = random.Random(2)
        state = match.replay.state
        for colour, number in ROBOTS[: max(3, count // 10)]:
            began = time.perf_counter()
            app.pick.value = f"{colour} {number}"  # its log opened and brought to the match's time
            times["pick"].append((time.perf_counter() - began) * 1000)
            assert player.reader is not None and abs(player.state.time - match.time) < 0.1, (colour, number)
        for _ in range(count):
            t = rng.uniform(state.start, state.end)
            if abs(t - match.time) <= SLIDER_SLACK:
                continue  # the slider's own update, not a seek
            began = time.perf_counter()
            controls.time.value = t  # as the slider does: the world's log and the picked robot's, to t
            times["slider"].append((time.perf_counter() - began) * 1000)
            assert abs(match.time - t) < 0.1 and abs(player.state.time - t) < 0.1, (t, match.time, player.state.time)
        for _ in range(min(count, len(match.events))):
            index = rng.randrange(len(match.events))
            if match.events[index].label == controls.events.value:
                continue  # picking the event shown is no seek
            began = time.perf_counter()
            controls.seek_event(index)
            times["event"].append((time.perf_counter() - began) * 1000)
            assert abs(match.time - match.events[index].time) < 0.1
    finally:
        app.stop()
    return times


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (under a minute or so)")
    args = parser.parse_args(argv)
    seconds = 8.0 if args.quick else 30.0  # s, each of the `rounds` runs with and without recording
    rounds = 2 if args.quick else 3
    minutes = 2.0 if args.quick else 10.0
    results: dict[str, dict[str, object]] = {}  # name -> {value: float, unit: str}

    with tempfile.TemporaryDirectory(prefix="bench-recording-") as tmp:
        folder = Path(tmp)
        print(
            f"recording: {rounds} rounds of a realtime player for {seconds:g} s with --record and {seconds:g} s "
            "without, in turn ..."
        )
        rec_status, base_status, logs = [], [], []
        for r in range(rounds):
            for record in (True, False) if r % 2 == 0 else (False, True):  # in turn: a trend in the load cancels
                statuses, log = run_player(seconds, folder / f"player{r}" if record else None)
                (rec_status if record else base_status).extend(statuses)
                if log is not None:
                    logs.append(log)
        assert len(logs) == rounds, f"{len(logs)} logs of {rounds} recordings"
        log = logs[0]
        ran = missing = size = 0
        duration = 0.0
        for each in logs:
            ran_each, missing_each, counts = dropped_frames(each)
            ran, missing = ran + ran_each, missing + missing_each
            with LogReader(each) as reader:
                size, duration = size + each.stat().st_size, duration + reader.duration
        for field, unit in (("camera_fps", "Hz"), ("core_ms", "ms")):
            recording, baseline = steady(rec_status, field), steady(base_status, field)
            results |= spread(f"{field}_recording", recording, unit)
            results |= spread(f"{field}_baseline_no_recording", baseline, unit)
            put(
                results,
                f"{field}_ratio_recording_vs_baseline",
                ratio(statistics.median(recording), statistics.median(baseline)),
                "x",
            )
        put(results, "log_frames_run", ran, "frames")
        put(results, "log_frames_dropped", missing, "messages")
        put(results, "log_streams", len(counts), "streams")
        put(results, "log_size_per_minute", size / duration * 60 / 1e6, "MB/min")
        put(results, "log_bytes_per_camera_frame", size / max(ran, 1) / 1e3, "kB")

        long_log = folder / "long.mcap"
        print(f"seek: making a {minutes:g}-minute log from the recording ...")
        put(results, "long_log_write_s", make_long_log(log, long_log, minutes), "s")
        with LogReader(long_log) as reader:
            put(results, "long_log_minutes", reader.duration / 60, "min")
            put(results, "long_log_size", long_log.stat().st_size / 1e6, "MB")
            put(results, "long_log_messages", len(reader), "messages")
        open_ms, seeks = measure_seeks(long_log, 20 if args.quick else 60)
        put(results, "log_open", open_ms, "ms")
        for way in ("by_time", "by_frame"):
            results |= spread(f"seek_{way}", seeks[way], "ms")
            put(results, f"seek_{way}_p95", percentile(seeks[way], 0.95), "ms")
        results |= spread("seek_baseline_mcap_read_to_time", seeks["naive"], "ms")
        put(
            results,
            "seek_ratio_baseline_vs_ours",
            ratio(statistics.median(seeks["naive"]), statistics.median(seeks["by_time"])),
            "x",
        )

        print("replay: 10x into the monitors ...")
        replay = measure_replay(long_log, 8.0 if args.quick else 30.0)
        put(results, "replay_10x_achieved_speed", replay["speed"], "x")
        put(results, "replay_10x_camera_images_shown", replay["images_per_s"], "Hz")
        put(results, "replay_baseline_decode_only_speed", replay["decode_only_speed"], "x")
        put(results, "replay_ratio_10x_vs_requested", replay["speed"] / GOAL_SPEED, "x")

        print(f"match seek: a {minutes:g}-minute match recording, 8 player logs ...")
        match_dir = folder / "match"
        put(results, "match_recording_write_s", make_match_recording(long_log, match_dir), "s")
        put(results, "match_world_log_size", (match_dir / "world.mcap").stat().st_size / 1e6, "MB")
        match_seeks = measure_match_seeks(match_dir, 20 if args.quick else 60)
        put(results, "match_open", match_seeks["open"][0], "ms")
        for way in ("slider", "event", "pick"):
            results |= spread(f"match_seek_{way}", match_seeks[way], "ms")
        seeks_all = match_seeks["slider"] + match_seeks["event"]
        put(results, "match_seek_p95", percentile(seeks_all, 0.95), "ms")
        put(results, "match_seek_max", max(seeks_all), "ms")

    show(f"recording ({'quick' if args.quick else 'full'} run)", results)
    return finish("recording", results, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
