"""Dock latency: frames per second a station receives and the latency the dock adds, with every stream on.

    python tests/bench/dock_latency.py [--quick] [--player HOST:PORT]

Starts `python -m player --sim --realtime` (unless --player names a running
one), connects a station PlayerLink subscribed to every stream at full rate,
and measures for a while:

- the rate of each stream at the station;
- latency = station receive wall time (after decoding) minus the wall time the
  dock stamped in the envelope when it encoded the message (player/dock.py:
  envelope t is the player's wall clock);
- a ping command's round trip (the Core serves commands once per camera frame,
  so this is up to a frame longer than the transport).

Baseline, measured in the same run: `loopback_same_bytes`, a plain thread that
re-sends the messages the station received (the same types and sizes, freshly
stamped) over a loopback TCP socket at the same pace, received and decoded the
same way. The ratio dock / baseline is what the dock's queues and threads add
over the bare socket and codec.

The measuring time is cut into WINDOWS equal windows; the camera rate and each
latency median are the median over the windows, their smallest and largest
beside them. Goals: 30 Hz camera (camera_fps >= 29 Hz) and a median latency under
20 ms, both wall-clock promises to the user of a realtime player (no baseline
measures the same thing: the loopback ratio is recorded, not judged); --quick
judges them too (8 s of every stream is thousands of messages). A ping that
gets no answer within 2 s is counted (ping_timeouts), not timed.
Results: tests/bench/results/dock_latency.json (name -> {value, unit}).
"""

from __future__ import annotations

import argparse
import random
import socket
import statistics
import sys
import threading
import time
from collections import defaultdict

from harness import Goal, finish, percentile, ratio, show, spread  # first: puts the repository on sys.path

from protocol.codec import Envelope, encode
from protocol.framing import Connection, frame
from protocol.messages import PLAYER_STREAMS, CameraImage, PlayerStatus
from protocol.schema import Message
from station.address import parse_address
from station.link import CommandTimeout, PlayerLink
from station.player_process import PlayerProcess, free_port
from station.ui import EVERY_MESSAGE

GOAL_FPS = 29.0  # Hz: 30 Hz camera, allowing for the odd late frame
GOAL_MEDIAN_MS = 20.0  # ms, over every stream
WINDOWS = 5  # the measuring time is cut into this many windows, each a repeat
PING_TIMEOUT = 2.0  # s
GOALS = [
    Goal("camera_fps", ">=", GOAL_FPS, "30 Hz camera at the station, Hz"),
    Goal("latency_median_all_streams", "<", GOAL_MEDIAN_MS, "median latency over every stream, ms"),
]


class Recorder:
    """Collects (type, latency, receive time) for every envelope, and the message itself for the baseline."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.latencies: dict[str, list[float]] = defaultdict(list)  # type -> seconds
        self.arrivals: dict[str, list[float]] = defaultdict(list)  # type -> wall times
        self.sample: list[tuple[float, Message]] = []  # (receive time, message) for the replay baseline
        self.recording = False

    def __call__(self, envelope: Envelope, received: float) -> None:
        if not self.recording or envelope.type not in PLAYER_STREAMS:
            return  # command results are measured as round trips instead
        with self._lock:
            self.latencies[envelope.type].append(received - envelope.t)
            self.arrivals[envelope.type].append(received)
            self.sample.append((received, envelope.message))

    def rate(self, message_type: str) -> float:
        times = self.arrivals.get(message_type, [])
        return (len(times) - 1) / (times[-1] - times[0]) if len(times) > 1 else 0.0


def by_window(times: list[float], values: list[float], start: float, end: float) -> list[list[float]]:
    """`values` sorted into WINDOWS equal windows of [start, end] by their `times` (s)."""
    out: list[list[float]] = [[] for _ in range(WINDOWS)]
    width = (end - start) / WINDOWS
    for at, value in zip(times, values):
        out[min(WINDOWS - 1, max(0, int((at - start) / width)))].append(value)
    return out


def measure_dock(host: str, port: int, seconds: float) -> tuple[Recorder, list[float], int, PlayerStatus | None]:
    """Station-side figures over `seconds`: the recorder, ping round trips (s), pings unanswered, the last status."""
    recorder = Recorder()
    statuses: list[PlayerStatus] = []
    link = PlayerLink(host, port, streams={s: EVERY_MESSAGE for s in PLAYER_STREAMS}, name="bench")
    link.add_envelope_handler(recorder)
    link.add_handler(PlayerStatus.TYPE, lambda m: statuses.append(m))  # type: ignore[arg-type]
    with link:
        if not link.wait_connected(30.0):
            raise SystemExit(f"dock_latency: cannot connect to the player: {link.state}")
        time.sleep(min(2.0, seconds / 5))  # warm up: first frames, subscription in effect
        recorder.recording = True
        pings: list[float] = []
        timeouts = 0
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            started = time.perf_counter()
            try:
                link.command("ping", timeout=PING_TIMEOUT)
                pings.append(time.perf_counter() - started)
            except CommandTimeout:
                timeouts += 1
            time.sleep(random.uniform(0.1, 0.3))  # not a multiple of the frame period: no phase locking
        recorder.recording = False
    return recorder, pings, timeouts, statuses[-1] if statuses else None


def measure_baseline(sample: list[tuple[float, Message]]) -> list[float]:
    """Latencies (s) of the same messages re-sent at the same pace over a bare loopback socket."""
    server = socket.create_server(("127.0.0.1", 0))
    latencies: list[float] = []

    def send() -> None:
        sock, _ = server.accept()
        sender = Connection(sock)
        start, first = time.monotonic(), sample[0][0]
        for i, (at, msg) in enumerate(sample):
            delay = (at - first) - (time.monotonic() - start)
            if delay > 0:
                time.sleep(delay)
            sender.send_raw(frame(encode(msg, i, time.time())))  # stamped at encoding, as the dock does
        sender.close()

    thread = threading.Thread(target=send, daemon=True)
    thread.start()
    receiver = Connection.connect("127.0.0.1", server.getsockname()[1])
    for _ in sample:
        envelope = receiver.receive(timeout=5.0)
        latencies.append(time.time() - envelope.t)
    receiver.close()
    thread.join(5.0)
    server.close()
    return latencies


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (well under a minute)")
    parser.add_argument("--player", metavar="HOST:PORT", help="measure a running player instead of starting one")
    parser.add_argument("--seconds", type=float, default=None, help="measuring time (default 8, or 30 without --quick)")
    args = parser.parse_args(argv)
    seconds = args.seconds or (8.0 if args.quick else 30.0)

    player: PlayerProcess | None = None
    if args.player:
        host, port = parse_address(args.player)
    else:
        host, port = "127.0.0.1", free_port()
        player = PlayerProcess(port, seed=1, quiet=True).start()
        player.wait_listening(60.0)
    try:
        recorder, pings, timeouts, status = measure_dock(host, port, seconds)
    finally:
        if player is not None:
            player.stop()
    if not recorder.latencies.get(CameraImage.TYPE):
        print("dock_latency: no camera image arrived", file=sys.stderr)
        return finish("dock_latency", {"camera_fps": {"value": 0.0, "unit": "Hz"}}, GOALS, quick=args.quick)
    baseline = measure_baseline(recorder.sample)

    received = [at for at, _ in recorder.sample]
    start, end = received[0], received[-1]
    everything = [x for values in recorder.latencies.values() for x in values]
    every_time = [t for values in recorder.arrivals.values() for t in values]
    camera_times, camera = recorder.arrivals[CameraImage.TYPE], recorder.latencies[CameraImage.TYPE]
    window_s = (end - start) / WINDOWS
    windows_all = [statistics.median(w) * 1e3 for w in by_window(every_time, everything, start, end) if w]
    windows_camera = [statistics.median(w) * 1e3 for w in by_window(camera_times, camera, start, end) if w]
    windows_base = [statistics.median(w) * 1e3 for w in by_window(received, baseline, start, end) if w]
    windows_fps = [len(w) / window_s for w in by_window(camera_times, camera_times, start, end)]
    results: dict[str, dict[str, object]] = {
        **spread("camera_fps", windows_fps, "Hz"),
        **spread("latency_median_all_streams", windows_all, "ms"),
        "latency_p95_all_streams": {"value": percentile(everything, 0.95) * 1e3, "unit": "ms"},
        **spread("latency_median_camera_image", windows_camera, "ms"),
        "latency_p95_camera_image": {"value": percentile(camera, 0.95) * 1e3, "unit": "ms"},
        **spread("baseline_loopback_same_bytes_latency_median", windows_base, "ms"),
        "baseline_loopback_same_bytes_latency_p95": {"value": percentile(baseline, 0.95) * 1e3, "unit": "ms"},
        "latency_ratio_dock_vs_baseline": {
            "value": ratio(statistics.median(windows_all), statistics.median(windows_base)),
            "unit": "x",
        },
        **(spread("ping_round_trip", [p * 1e3 for p in pings], "ms") if pings else {}),
        "ping_timeouts": {"value": timeouts, "unit": f"pings unanswered within {PING_TIMEOUT:g} s"},
        "messages_per_second": {"value": len(everything) / seconds, "unit": "Hz"},
    }
    for stream in PLAYER_STREAMS:
        if stream != CameraImage.TYPE and recorder.arrivals.get(stream):
            results[f"rate_{stream}"] = {"value": recorder.rate(stream), "unit": "Hz"}
    if status is not None:
        results["player_real_time_factor"] = {"value": status.real_time_factor, "unit": "x"}
        results["player_camera_fps"] = {"value": status.camera_fps, "unit": "Hz"}
        results["player_dropped"] = {"value": float(status.dropped), "unit": "messages"}
    show(f"dock_latency ({seconds:g} s in {WINDOWS} windows, every stream at full rate)", results)
    return finish("dock_latency", results, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
