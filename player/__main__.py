"""`cerberus-player`: the player daemon, and the composition root.

This is the only place that joins the player to a body: it picks the Body by its
command-line option (`--sim`: the PyBullet robot in process; `--body tcp://HOST:PORT`: a robot of a
shared world, `cerberus-sim`, over the body link), then wires Core, Dock and
Communication together and runs the Core's loop until SIGINT or SIGTERM. `build_core`
is the one way to build a full player's Core (the daemon's, and the tests'): it attaches
the features the Core itself does not wire (the colour-table command, the beacon walk
trials, the truth monitor) and applies the command line's choices (`CoreOptions`). It is also
the only place under player/ that reads the body's ground truth: the truth monitor
(`truth_monitor`), a per-frame hook of the Core that hands the truth to the stations
and never to a module.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from player.body import Body, PerceptSource
from player.communication import Communication
from player.core import Core, FrameHook
from player.dock import DEFAULT_MAX_STATIONS, DEFAULT_PORT, Dock
from player.localization.switch import LOCALIZERS
from player.log_forwarder import text_log_handler
from player.motion.beacon_trials import BeaconWalkTrials
from player.motion.kinematics import inverse, leg_geometry
from player.outlets import Sink
from player.planner.ball_chaser import BallChaser
from player.planner.interface import Planner
from player.planner.new_goal_planner import NewGoalPlanner
from player.planner.passing_planner import PassingPlanner
from player.planner.planner import MultiLayerPlanner
from player.planner.scripted_route import ScriptedRoute
from player.planner.stand_and_scan import StandAndScan
from player.remote_body import BodyStopped, RemoteBody, WorldRestarted, parse_body_address
from player.services import Services, add_options, check_options
from player.team import TeamChannel
from player.vision.colour_table import (
    DEFAULT_TABLE_PATH,
    ColourTable,
    add_colour_table_command,
    load_colour_table,
)
from protocol import field, gamecontroller
from protocol.daemon import start_daemon
from protocol.messages import PLAYER_STREAMS, GroundTruth, SensorFrame

if TYPE_CHECKING:
    from protocol.foxglove_conversion import Conversion

log = logging.getLogger("player")
EXIT_WORLD_RESTARTED = 3  # exit code: the world (--body) restarted under the player; start the player anew
#: soccer: the multi-layer planner; chaser: the baseline team's ball chaser
PLANNERS: dict[str, type[Planner]] = {
    "soccer": MultiLayerPlanner,
    "chaser": BallChaser,
    "stand": StandAndScan,
    "route": ScriptedRoute,
    "passing": PassingPlanner,
    "new-goal": NewGoalPlanner,  # the challenges' (issue 17)
}


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="cerberus-player", description="Run one Cerberus player daemon.")
    body = p.add_mutually_exclusive_group()
    body.add_argument("--sim", action="store_true", help="drive a simulated ERS-7-like robot in PyBullet")
    body.add_argument(
        "--body",
        metavar="tcp://HOST:PORT",
        default=None,
        help="drive robot --team/--number of a shared world (cerberus-sim) over its body link",
    )
    p.add_argument("--realtime", action="store_true", help="pace the loop to the wall clock (else as fast as it can)")
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="the run's seed: the simulator, the sensor model (--sim-percepts) and MCL/SRL each draw "
        "their own stream of it; the same seed gives the same run",
    )
    p.add_argument("--no-camera", action="store_true", help="do not render the camera (faster; no vision)")
    p.add_argument(
        "--sim-referee",
        action="store_true",
        help="a simulated referee puts the ball back in play after a goal or an out (sim/referee.py)",
    )
    p.add_argument(
        "--sim-percepts",
        action="store_true",
        help="percepts from the simulator's ground truth plus noise (sim/percept_model.py) instead of vision's",
    )
    p.add_argument("--localizer", default="sloc", choices=LOCALIZERS, help="localizer to start with (set_localizer)")
    p.add_argument("--colour-table", default=None, metavar="FILE", help=f"colour table (default {DEFAULT_TABLE_PATH})")
    p.add_argument("--host", default="127.0.0.1", help="dock address (beyond loopback needs --token)")
    p.add_argument("--port", type=int, default=DEFAULT_PORT, help="dock TCP port (0: any free port)")
    p.add_argument(
        "--token",
        default=None,
        help="shared token stations must present (and the one presented to a world, with --body)",
    )
    p.add_argument(
        "--max-stations",
        type=int,
        default=DEFAULT_MAX_STATIONS,
        help=f"stations the dock serves at once; the next is refused (default {DEFAULT_MAX_STATIONS})",
    )
    p.add_argument("--team", type=int, default=1, help="team number (GameController)")
    p.add_argument("--number", type=int, default=2, help="player number, 1-20 (1 is the goalie)")
    p.add_argument(
        "--defend",
        default=field.YELLOW,
        choices=field.GOALS,
        help="the goal our team defends in the first half; the other one when the GameController "
        "says it is the second half",
    )
    p.add_argument("--gc-host", default="127.0.0.1", help="address to hear the GameController on (0.0.0.0 in a game)")
    p.add_argument("--gc-port", type=int, default=gamecontroller.CONTROL_PORT, help="GameController control port")
    p.add_argument("--gc-return-port", type=int, default=gamecontroller.RETURN_PORT, help="return packet port")
    p.add_argument(
        "--state",
        default="INITIAL",
        choices=gamecontroller.STATES,
        help="game state to assume until a GameController is heard",
    )
    p.add_argument("--log-level", default="INFO", choices=("DEBUG", "INFO", "WARNING", "ERROR"))
    p.add_argument(
        "--planner",
        default="soccer",
        choices=PLANNERS,
        help="soccer: the multi-layer planner (roles by auction with the mates, else by --number); "
        "chaser: walk to the ball and kick it (the baseline team: no roles, no messages); stand "
        "(and scan); route; passing: the passing challenge's passer role for every robot; "
        "new-goal: the new-goal challenge's attacker",
    )
    p.add_argument(
        "--team-comm",
        default="on",
        choices=("on", "off"),
        help="team messages of the soccer planner (off: roles by number, no messages: the fixed team)",
    )
    p.add_argument(
        "--passing",
        default=None,
        choices=("on", "off"),
        help="passing in games of the soccer planner (default: planner.toml's passing; off: the attacker "
        "never passes, the match's cerberus-nopass team)",
    )
    p.add_argument(
        "--team-port",
        type=int,
        default=None,
        help="UDP port of the team messages (default 10000 + team; another keeps a test's or a "
        "match's team apart from any other on the machine)",
    )
    add_options(p)  # --record, --record-streams, --crash-log, --console-port, --console-host
    args = p.parse_args(argv)
    check_options(args, p)
    if not 1 <= args.number <= gamecontroller.MAX_PLAYERS:
        p.error(f"--number {args.number} is outside 1..{gamecontroller.MAX_PLAYERS}")
    if args.max_stations < 1:
        p.error(f"--max-stations {args.max_stations} must be at least 1")
    if not 0 <= args.team <= 254:
        p.error(f"--team {args.team} is outside 0..254")
    if args.team_port is not None and not 1 <= args.team_port <= 65535:
        p.error(f"--team-port {args.team_port} is outside 1..65535")
    if not 0 <= args.seed < 2**32:
        p.error(f"--seed {args.seed} is outside 0..2^32-1")
    if args.body is not None:
        try:
            args.body = parse_body_address(args.body)
        except ValueError as exc:
            p.error(str(exc))
        for flag, given in (
            ("--sim-percepts", args.sim_percepts),
            ("--sim-referee", args.sim_referee),
            ("--no-camera", args.no_camera),
        ):
            if given:  # the world decides these for all its robots (cerberus-sim --percepts model, its station link)
                p.error(f"{flag} is for --sim; with --body the world decides (cerberus-sim --percepts)")
    return args


def make_body(args: argparse.Namespace, should_stop: Callable[[], bool] = lambda: False) -> Body:
    """The Body chosen on the command line (`should_stop`: a remote body stops waiting for its world once true).

    ConnectionError or ProtocolError (its claim refused) naming why, if a remote body cannot be had."""
    if args.body is not None:
        host, port = args.body
        return RemoteBody(
            host,
            port,
            args.team,
            args.number,
            token=args.token,
            name=f"player {args.team}-{args.number}",
            should_stop=should_stop,
        )
    if not args.sim:
        raise SystemExit(
            "cerberus-player: no robot hardware is supported here; use --sim for the simulated robot, "
            "or --body tcp://HOST:PORT for a robot of a shared world"
        )
    from sim.body import SimBody
    from sim.config import SimConfig

    body = SimBody(SimConfig(seed=args.seed, camera=not args.no_camera))
    if args.sim_referee:
        from sim.referee import Referee

        body.referee = Referee()
    return body


@runtime_checkable
class KnowsTruth(Protocol):
    """A body that knows its world's truth (a simulated one, e.g. sim.body.SimBody): not part of player.body.Body,
    so that nothing but this composition root can reach it."""

    def ground_truth(self) -> GroundTruth | None:
        """The simulator's truth now (robot pose, ball), or None if it has none."""
        ...


def truth_monitor(body: KnowsTruth) -> FrameHook:
    """A Core hook publishing the body's ground truth each frame while an outlet wants it (the station's truth
    monitor, a recording); None from the body publishes nothing."""

    def publish(frame: SensorFrame, outlet: Sink) -> None:
        if outlet.wants(GroundTruth.TYPE):
            truth = body.ground_truth()
            if truth is not None:
                outlet.publish(truth)

    return publish


@dataclass(frozen=True)
class CoreOptions:
    """What the command line chooses of a Core (the defaults: a test's Core, the config files' seeds)."""

    realtime: bool = False  # pace the loop to the wall clock
    defend: str = field.YELLOW  # the goal defended in the first half
    seed: int | None = None  # the run's seed for MCL and SRL, and the sensor model's (None: the config files')
    localizer: str = "sloc"  # the localizer to start with (LOCALIZERS)
    sim_percepts: bool = False  # percepts from the simulated body's truth plus noise instead of vision's
    team_comm: bool = True  # team messages (with a Communication object)

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> CoreOptions:
        """The options `cerberus-player`'s command line gave (team messages: the soccer planner's only)."""
        team_comm = args.team_comm == "on" and args.planner in ("soccer", "passing")
        return cls(args.realtime, args.defend, args.seed, args.localizer, args.sim_percepts, team_comm)


def build_core(
    body: Body,
    options: CoreOptions = CoreOptions(),
    *,
    communication: Communication | None = None,
    colour_table: ColourTable | None = None,
    planner: Planner | None = None,
    percepts: PerceptSource | None = None,
) -> Core:
    """A full player's Core on `body`: the Core, the set_colour_table command, the beacon walk trials (Sec. 6.5),
    the truth monitor of a body that knows its truth, and `options` (localizer, the sensor model's percepts, team
    messages).

    `percepts`: where percepts come from instead of vision (a remote world's sensor model); with
    `options.sim_percepts`, the in-process sensor model on `body` (a SimBody)."""
    core = Core(
        body,
        communication=communication,
        realtime=options.realtime,
        colour_table=colour_table,
        planner=planner,
        defend=options.defend,
        seed=options.seed,
    )

    def install(table: ColourTable) -> None:
        core.colour_table = table

    add_colour_table_command(core.commands, install)
    BeaconWalkTrials(core).register(core.commands)
    core.localization.select(options.localizer)
    if communication is not None and options.team_comm:
        core.team = TeamChannel(communication, planner.params if isinstance(planner, MultiLayerPlanner) else None)
    if options.sim_percepts:
        from sim.percept_model import StandIn

        percepts = StandIn(body)  # type: ignore[arg-type]  # seeded with the body's seed
    core.percept_stand_in = percepts
    if isinstance(body, KnowsTruth):  # a real robot has no truth to monitor
        core.add_hook("truth", truth_monitor(body))
    return core


def truth_to_foxglove(args: argparse.Namespace) -> list[Conversion]:
    """The truth's Foxglove conversion (the robot and ball at truth) for the player's Foxglove server, if it runs:
    like the truth monitor, only the composition root hands the truth on."""
    if args.foxglove_port < 0:
        return []
    from protocol.foxglove_scene import TRUTH_CONVERSIONS  # the SDK is loaded only when asked for

    return [c for c in TRUTH_CONVERSIONS if c.message_type == GroundTruth.TYPE]


def make_planner(args: argparse.Namespace) -> Planner:
    """The planner `--planner` names, `--passing` overriding planner.toml's passing (the soccer planner's only)."""
    planner = PLANNERS[args.planner]()
    if args.passing is not None and isinstance(planner, MultiLayerPlanner):
        planner.passing.enabled = args.passing == "on"
    return planner


class StoppedEarly(BaseException):
    """SIGINT or SIGTERM while the player gets ready (a BaseException: numba's compiler must not catch it)."""


@contextmanager
def stop_cuts_short(stop: threading.Event) -> Iterator[None]:
    """Inside, SIGINT or SIGTERM (or `stop` set before) raises StoppedEarly as soon as Python code runs again,
    rather than only setting `stop` for a loop that has not begun: for the steps before the robot is claimed,
    which hold nothing to release and compile numba code (the planner's fuzzy head tracking, the walk's
    kinematics): on a cold cache and two busy cores that took minutes, and the match's Ctrl-C waited for it
    (issue 15). Outside, start_daemon's handlers again."""

    def cut_short(signum: int, _frame: object) -> None:
        stop.set()
        raise StoppedEarly(signal.Signals(signum).name)

    previous = {sig: signal.signal(sig, cut_short) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        if stop.is_set():
            raise StoppedEarly("stopped before")
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def warm_up() -> None:
    """Compile (or load from numba's cache) the walk's inverse kinematics, before our robot is claimed.

    It is first used at PLAYING (READY's robots stand on their places); compiled there on a cold numba cache it
    held every player 36 s of game time (the world does not wait for a silent player), and the referee called
    game_stuck (issue 15)."""
    inverse(leg_geometry("lf"), (0.0, 0.0, -0.1))


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    stop = start_daemon(args.log_level)

    name = f"player {args.team}-{args.number}"
    try:
        with stop_cuts_short(stop):
            colour_table = load_colour_table(args.colour_table)
            planner = make_planner(args)
            log.info("%s warming up (numba: the walk's kinematics)", name)
            warm_up()
    except StoppedEarly as exc:
        log.info("%s stopped while getting ready (%s)", name, exc)
        return 0
    except ValueError as exc:  # ColourTableError; a broken planner.toml or .fis: ConfigError, FisError name file, key
        print(f"cerberus-player: {exc}", file=sys.stderr)
        return 2
    try:
        body = make_body(args, stop.is_set)
    except (ConnectionError, ValueError) as exc:  # a ProtocolError is a ValueError: the claim was refused
        print(f"cerberus-player: {exc}", file=sys.stderr)
        return 2
    remote = body if isinstance(body, RemoteBody) else None
    comm = Communication(
        args.team,
        args.number,
        gc_host=args.gc_host,
        gc_port=args.gc_port,
        gc_return_port=args.gc_return_port,
        default_state=args.state,
        team_port=args.team_port,
        # Packets are aged in simulated time, as the game runs (the Core exists by the time comm starts).
        clock=lambda: core.frame.time if core.frame is not None else 0.0,
    )
    percepts = remote.percepts if remote is not None and remote.model_percepts else None  # the world's sensor model
    core = build_core(
        body,
        CoreOptions.from_args(args),
        communication=comm,
        colour_table=colour_table,
        planner=planner,
        percepts=percepts,
    )
    if remote is not None:
        remote.on_reconnect = core.resync_motion  # the robot stood or lay limp meanwhile: start from its joints
    services = None
    try:
        services = Services(args, core, name, truth_to_foxglove(args))  # before the dock: commands in its Welcome
        dock = Dock(
            name=name,
            team=args.team,
            number=args.number,
            streams=PLAYER_STREAMS,
            commands=core.commands.names,
            special_actions=core.motion.action_names,
            host=args.host,
            port=args.port,
            token=args.token,
            max_stations=args.max_stations,
        )
        dock.start()
        comm.start()
        services.start()
    except (OSError, ValueError) as exc:
        if services is not None:
            services.close()
        body.close()
        print(f"cerberus-player: {exc}", file=sys.stderr)
        return 2
    core.dock = services.attach(dock)  # the dock, plus the recorder, crash log and console
    handler = text_log_handler(core, lambda: core.frame.time if core.frame else 0.0)  # in the frame's batch
    logging.getLogger().addHandler(handler)
    # One line a supervisor (the demo, tests) can wait for: where the dock listens.
    print(f"cerberus-player: {name} dock on {args.host}:{dock.port}", flush=True)
    if remote is not None:
        c = remote.claimed
        print(
            f"cerberus-player: {name} drives {c.colour} {c.number} of the world on {remote.host}:{remote.port}"
            f" (percepts: {c.percepts})",
            flush=True,
        )
    services.announce("cerberus-player")
    log.info("%s running (%s)", name, "real time" if args.realtime else "as fast as possible")
    code = 0
    try:
        core.run(stop.is_set)
    except BodyStopped:  # stopped while waiting for the world
        pass
    except WorldRestarted as exc:  # simulated time went back: the player's clock-keyed state would be wrong
        log.error("%s: %s; exiting", name, exc)
        print(
            f"cerberus-player: {exc}; exiting (code {EXIT_WORLD_RESTARTED}): start the player anew",
            file=sys.stderr,
            flush=True,
        )
        code = EXIT_WORLD_RESTARTED
    finally:
        logging.getLogger().removeHandler(handler)
        comm.stop()
        services.close()
        dock.stop()
        body.close()
        log.info("%s stopped", name)
    return code


if __name__ == "__main__":
    sys.exit(main())
