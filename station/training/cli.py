"""`cerberus train`: the walk training, headless, with a progress bar on stderr.

    cerberus train [INIT] [--genes NAME,NAME] [--out DIR] [--seed N] [--backend pool|serial|ray|robot] [--workers N]
                   [--ray-address ADDR] [--motion-time S] [--tries N] [--forward M/S]
                   [--fall-penalty M] [--drift-penalty M] [--odometry-penalty M] [--odometry-goal E]
                   [--odometry-time S] [--odometry-walks N] [--player HOST:PORT] [--token T]

Run again with the same --out and --seed to resume from the checkpoint. Ctrl-C stops after the
trial under way (the checkpoint keeps it). The outputs: DIR/output.txt, history.csv,
history.json, best.json and walk.toml (copy it to player/config/walk.toml to walk with it).
"""

from __future__ import annotations

import argparse
import sys
import threading
from typing import Any, TextIO

from station.address import parse_address
from station.link import PlayerLink
from station.signals import StopSignals
from station.training.init_file import InitFileError
from station.training.odometry_trial import DEFAULT_GOAL, DEFAULT_SECONDS, OdometryCheck
from station.training.robot_fitness import Course
from station.training.session import BACKENDS, DEFAULT_INIT, TrainingOptions, TrainingSession
from station.training.trainer import DONE, CheckpointError, TrainingStatus

BAR = 30  # characters of the progress bar
ROBOT_CONNECT_TIMEOUT = 60.0  # s


def progress_line(status: TrainingStatus) -> str:
    """One line of plain-text progress: bar, generation, evaluations, best fitness, message."""
    filled = round(BAR * status.progress)
    best = "-" if status.best is None else f"{status.best:.4g}"
    gen = min(status.generation + (status.state != DONE), status.max_generations)
    return (
        f"[{'#' * filled}{'.' * (BAR - filled)}] {100 * status.progress:5.1f}%  generation {gen}/"
        f"{status.max_generations}  {status.evaluated}/{status.lam}  best {best}  {status.message}"
    )


class ProgressPrinter:
    """Prints a progress line on every status change (a carriage return keeps it on one line on a terminal)."""

    def __init__(self, stream: TextIO = sys.stderr) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self._lock = threading.Lock()

    def __call__(self, status: TrainingStatus) -> None:
        with self._lock:
            line = progress_line(status)
            self.stream.write(("\r" + line[:150] + "\x1b[K") if self.tty else line + "\n")
            self.stream.flush()

    def end(self) -> None:
        if self.tty:
            self.stream.write("\n")


def train(args: argparse.Namespace) -> int:
    """Run (or resume) a training; 0 when done, 1 when stopped or failed, 2 for bad options."""
    course = Course(start=args.start, end=args.end, arrive_radius=args.arrive_radius, timeout=args.course_timeout)
    try:
        odometry = None
        if args.odometry_penalty > 0:
            odometry = OdometryCheck(
                seconds=args.odometry_time,
                goal=args.odometry_goal,
                penalty=args.odometry_penalty,
                walks=args.odometry_walks,
            )
        options = TrainingOptions(
            init_file=args.init,
            folder=args.out,
            seed=args.seed,
            backend=args.backend,
            workers=args.workers,
            ray_address=args.ray_address,
            walk_file=args.walk,
            motion_time=args.motion_time,
            tries=args.tries,
            forward=args.forward,
            fall_penalty=args.fall_penalty,
            drift_penalty=args.drift_penalty,
            course=course,
            genes=tuple(name for name in (args.genes or "").split(",") if name),
            odometry=odometry,
        )
    except ValueError as exc:
        print(f"cerberus train: {exc}", file=sys.stderr)
        return 2
    link = None
    if args.backend == "robot":
        if not args.player:
            print("cerberus train: the robot backend needs --player HOST:PORT", file=sys.stderr)
            return 2
        try:
            host, port = parse_address(args.player)
        except ValueError as exc:
            print(f"cerberus train: --player: {exc}", file=sys.stderr)
            return 2
        link = PlayerLink(host, port, token=args.token, name="trainer").start()
        if not link.wait_connected(ROBOT_CONNECT_TIMEOUT):
            print(f"cerberus train: no player at {args.player}: {link.state}", file=sys.stderr)
            link.stop()
            return 1
    printer = ProgressPrinter()
    try:
        session = TrainingSession(options, link=link, on_status=printer)
    except (InitFileError, CheckpointError, ValueError) as exc:
        print(f"cerberus train: {exc}", file=sys.stderr)
        if link is not None:
            link.stop()
        return 2
    status: TrainingStatus | Any = None
    try:
        with StopSignals() as signals:
            watcher = threading.Thread(target=lambda: signals.wait(None) and session.stop(), daemon=True)
            watcher.start()
            status = session.run()
    except Exception as exc:
        printer.end()
        print(f"cerberus train: {type(exc).__name__}: {exc} (the checkpoint keeps the progress)", file=sys.stderr)
        return 1
    finally:
        session.close()
        if link is not None:
            link.stop()
    printer.end()
    best = session.trainer.es.best
    summary = f"best fitness {best[0].fitness:.4g}" if best else "nothing evaluated"
    print(f"cerberus train: {status.state}: {summary}; outputs in {args.out}", file=sys.stderr)
    return 0 if status.state == DONE else 1


def add_commands(commands: Any) -> None:
    """Add `train` to cerberus' sub-commands."""
    p = commands.add_parser("train", help="train the walk's parameters with the report's ES (Sec. 6.5)")
    p.add_argument("init", nargs="?", default=str(DEFAULT_INIT), help="ES init file (default: walk_init.txt)")
    p.add_argument("--out", default="training", help="output folder: checkpoint and results (default ./training)")
    p.add_argument("--seed", type=int, default=0, help="seed of the ES and the simulated trials")
    p.add_argument("--backend", default="pool", choices=BACKENDS, help="where trials run (default: a process pool)")
    p.add_argument("--workers", type=int, default=None, help="pool or local Ray processes (default: one per CPU)")
    p.add_argument("--ray-address", default=None, help="Ray cluster address ('auto', 'ray://host:port'); default local")
    p.add_argument(
        "--genes",
        default=None,
        metavar="NAME,NAME",
        help="train only these of the init file's genes; the others stay as in the walk file (default: all)",
    )
    p.add_argument("--walk", default=None, help="walk.toml the genes are decoded onto (default: the player's)")
    p.add_argument("--motion-time", type=float, default=6.0, help="MOTIONTIME: s walked per try (simulator)")
    p.add_argument("--tries", type=int, default=3, help="NUMOFTRY: tries per individual (simulator)")
    p.add_argument("--forward", type=float, default=0.45, help="m/s, the simulator trial's walk request")
    p.add_argument("--fall-penalty", type=float, default=1.0, help="m subtracted from a try that falls")
    p.add_argument("--drift-penalty", type=float, default=0.0, help="m subtracted per m of sideways drift")
    p.add_argument(
        "--odometry-penalty",
        type=float,
        default=0.0,
        help="simulator: m subtracted per m/m of odometry error (after the candidate's own calibration) past "
        "--odometry-goal, from a random walk after the tries (default 0: the odometry is not judged)",
    )
    p.add_argument("--odometry-goal", type=float, default=DEFAULT_GOAL, help="m/m, odometry error not penalised")
    p.add_argument("--odometry-time", type=float, default=DEFAULT_SECONDS, help="s of each random walk")
    p.add_argument("--odometry-walks", type=int, default=1, help="random walks per candidate (seeds seed, seed+1, ...)")
    p.add_argument("--player", default=None, metavar="HOST:PORT", help="the player's dock (robot backend)")
    p.add_argument("--token", default=None, help="the player's token (beyond loopback)")
    p.add_argument("--start", default="yellow-left", help="robot backend: first beacon")
    p.add_argument("--end", default="skyblue-left", help="robot backend: second beacon")
    p.add_argument("--arrive-radius", type=float, default=0.15, help="m: a beacon is reached this close")
    p.add_argument("--course-timeout", type=float, default=60.0, help="s of robot time for the counted run")
    p.set_defaults(run=train)
