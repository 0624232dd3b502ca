"""The planner on the field: an attacker alone scoring, and a goalie against shots (report Chapter 5).

    python tests/bench/planner.py [--quick] [--starts 20] [--shots 30] [--workers 2] [--seed 0]
                                  [--only attacker|goalie] [--keepers goalie simple statue]

Full perception and localization: the camera, vision, My Environment and S-Loc run as in a game;
the simulator's truth only judges. Each start is its own process (a pool of `--workers`).

- Attacker: robot and ball at random places on the field (the robot anywhere, any heading; the ball
  at least 0.5 m from it and from the goal lines), PLAYING, player 2. A start succeeds if the ball is
  wholly inside the goal we attack within 60 s; it ends early if the ball leaves the field elsewhere.
  Figures: success rate, median time to score (over the successes), and where the failures stood; printed
  beside them, the time a start spends in each action, and each miss's actions in turn (when each began, the
  truth there, and the pose estimate's heading error), to tell why it missed.
  Goal: at least 80% of the starts within 60 s.
  Baseline (the same starts, in the same run, --quick included): the attacker with the crisp head
  tracker instead of the fuzzy one (planner.toml's head_tracker), i.e. what Sec. 5.2's FIS changes.
- Goalie: the goalie in the middle of our goal line's guard place, the ball lying at a random place
  in our half; after 5 s (the goalie localizes and moves between ball and goal) the ball is shot
  towards a random point of the goal mouth at 1.2-2.0 m/s (SimBody.place_ball with a velocity). A
  save: the ball not in our goal 8 s after the shot. Two baselines face the same shots in the same run:
  the simple goalie (station.baseline_goalie: it holds the point of its line between the ball and the
  goal centre, from ME's ball and its own pose estimate like our goalie, through the same motion
  engine; no shot prediction, no clearing), and a statue (game state SET: it stands in the middle of
  the goal watching the ball, never moves). Goals: our goalie saves at least 70% of the shots (issue
  15), and at least as many as the simple goalie (percentage points ahead >= 0); the statue is printed
  beside them.
  Paired: every keeper faces the same shots (ball, velocity and the world's seed), so the shots one
  saved and the other conceded are counted both ways beside the rates, with the two-sided sign test's
  p-value on them (how likely so uneven a split is if neither keeper is better: one shot is 1/30 of a
  rate, and 30 shots tell only large differences apart). A table gives each shot's outcome per keeper
  and where the keeper stood at the end (the truth, for judging).

Goals need many runs: a quick run cannot judge them (2 starts give 0, 50 or 100%) and skips them.
--quick: 2 starts for each head tracker and 2 shots for each keeper (about a minute on two idle
cores; the full run, 20 starts and 30 shots, about 10 minutes; both several times longer on a loaded
machine, as every start renders the camera). --only and --keepers (e.g. only ours, to look at a change;
the others' outcomes do not change with our goalie) run a part and write no results file.
Results: tests/bench/results/planner.json (name -> {value, unit}); exit 1 if a judged goal is NOT met.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import multiprocessing
import statistics
import sys
import time

from harness import Goal, finish, results_path  # before anything of ours: puts the repository on sys.path

from player.planner.inputs import PlannerInputs
from player.planner.interface import Planner
from player.planner.params import PlannerParams
from player.planner.planner import MultiLayerPlanner
from protocol import field
from protocol.messages import GroundTruth, HeadRequest, MotionRequest, PlannerState
from station.baseline_goalie import SimpleGoalie
from station.planner_trial import PlannerTrial, in_goal, out_of_play

ATTACK_TIME = 60.0  # s per start
SHOT_TIME = 8.0  # s after the shot
SETTLE = 5.0  # s the goalie plays before the shot (it localizes and takes its place)
GOAL_RATE = 80.0  # %: starts scored within ATTACK_TIME
SAVE_RATE = 70.0  # %: shots our goalie saves (issue 15: at least 70 % of 20 shots)
QUICK_RUNS = 2  # starts per head tracker and shots per keeper under --quick
HALF_X, HALF_Y = field.FIELD_LENGTH / 2, field.FIELD_WIDTH / 2  # m
KEEPERS = {  # who faces the shots: name -> what it is
    "goalie": "our goalie (the planner's goalie role)",
    "simple": "the simple goalie (baseline: holds its line between ball and goal centre)",
    "statue": "a statue (baseline: stands in the middle of the goal, watching)",
}
TRACE_EVERY = 3  # frames (0.1 s at 30 Hz): a conceded shot's trace prints one frame in this many
FEW = f"{QUICK_RUNS} runs give rates in steps of {100 // QUICK_RUNS} points"
GOALS = (
    Goal(
        "attacker_success_rate",
        ">=",
        GOAL_RATE,
        f"the attacker scores within {ATTACK_TIME:.0f} s, % of starts",
        quick=False,
        why_not_quick=FEW,
    ),
    Goal(
        "goalie_save_rate",
        ">=",
        SAVE_RATE,
        "our goalie saves the shots, % (issue 15)",
        quick=False,
        why_not_quick=FEW,
    ),
    Goal(
        "goalie_save_points_over_simple",
        ">=",
        0.0,
        "our goalie saves at least as many shots as the simple goalie",
        quick=False,
        why_not_quick=FEW,
    ),
)


@dataclasses.dataclass(frozen=True)
class Start:
    """One attacker start: robot pose and ball position (field frame), and the seed of its world."""

    index: int
    robot: tuple[float, float, float]
    ball: tuple[float, float]
    seed: int
    tracker: str = "fis"


@dataclasses.dataclass(frozen=True)
class Shot:
    """One shot at a keeper (KEEPERS): from `ball` at `velocity` (m/s)."""

    index: int
    ball: tuple[float, float]
    velocity: tuple[float, float]
    seed: int
    keeper: str = "goalie"


def attacker_starts(count: int, seed: int) -> list[Start]:
    """Random robot poses and ball places, reproducible from `seed`."""
    import numpy as np

    rng = np.random.default_rng(seed)
    starts = []
    while len(starts) < count:
        robot = (
            rng.uniform(-HALF_X + 0.3, HALF_X - 0.3),
            rng.uniform(-HALF_Y + 0.3, HALF_Y - 0.3),
            rng.uniform(-math.pi, math.pi),
        )
        ball = (rng.uniform(-HALF_X + 0.5, HALF_X - 0.5), rng.uniform(-HALF_Y + 0.3, HALF_Y - 0.3))
        if math.hypot(ball[0] - robot[0], ball[1] - robot[1]) < 0.5:
            continue
        starts.append(Start(len(starts), tuple(map(float, robot)), tuple(map(float, ball)), seed * 1000 + len(starts)))
    return starts


def shots(count: int, seed: int) -> list[Shot]:
    """Random shots from our half at our goal mouth, reproducible from `seed`."""
    import numpy as np

    rng = np.random.default_rng(seed + 7)
    out = []
    for i in range(count):
        bx, by = rng.uniform(-1.6, -0.6), rng.uniform(-1.3, 1.3)
        tx, ty = -HALF_X, rng.uniform(-0.35, 0.35) * field.GOAL_WIDTH / 0.8
        speed = rng.uniform(1.2, 2.0)
        d = math.hypot(tx - bx, ty - by)
        out.append(Shot(i, (float(bx), float(by)), (speed * (tx - bx) / d, speed * (ty - by) / d), seed * 1000 + i))
    return out


@dataclasses.dataclass
class Segment:
    """One stretch of a start under one action (the truth at its beginning, for judging a miss)."""

    action: str
    begun: float  # s simulated
    robot: tuple[float, float, float]  # m, m, rad: the truth
    ball: tuple[float, float]  # m: the truth
    pose_error: float | None  # rad: the pose estimate's heading error (None: no estimate)
    ended: float = 0.0  # s simulated


def heading_error(trial: PlannerTrial, truth_theta: float) -> float | None:
    """rad: the localization's heading against the truth's (for judging a kick's aim only)."""
    estimate = trial.core.localization.estimate
    if estimate is None:
        return None
    return math.remainder(estimate.theta - truth_theta, 2 * math.pi)


def run_start(start: Start) -> dict[str, object]:
    """One attacker start in its own simulator: the time it scored, or why not, and its actions' segments."""
    params = dataclasses.replace(PlannerParams.load(), head_tracker=start.tracker)
    wall = time.perf_counter()
    segments: list[Segment] = []
    with PlannerTrial(start.robot, start.ball, seed=start.seed, number=2, params=params) as trial:

        def until(t: GroundTruth) -> bool:
            action = trial.state.action if trial.state else ""
            if not segments or segments[-1].action != action:
                robot = (t.robot.x, t.robot.y, t.robot.theta)
                segments.append(Segment(action, t.time, robot, t.ball[:2], heading_error(trial, t.robot.theta)))
            segments[-1].ended = t.time
            return in_goal(t) or in_goal(t, -1.0) or out_of_play(t)

        ended = trial.run(ATTACK_TIME, until)
        truth = trial.truth()
        outcome = "scored" if in_goal(truth) else "own goal" if in_goal(truth, -1.0) else "out" if ended else "time"
        state = trial.state
        return {
            "index": start.index,
            "tracker": start.tracker,
            "outcome": outcome,
            "time": ended if outcome == "scored" else None,
            "action": state.action if state else "",
            "ball": truth.ball[:2],
            "wall": time.perf_counter() - wall,
            "segments": [dataclasses.asdict(g) for g in segments],
        }


class Recorded:
    """A keeper's planner whose last inputs and request are kept: what a conceded shot's trace prints."""

    def __init__(self, planner: Planner) -> None:
        self.planner = planner
        self.inputs: PlannerInputs | None = None
        self.request: MotionRequest | None = None

    @property
    def head(self) -> HeadRequest:
        return self.planner.head

    @head.setter
    def head(self, request: HeadRequest) -> None:
        self.planner.head = request

    @property
    def state(self) -> PlannerState | None:
        return self.planner.state

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        self.inputs, self.request = inputs, self.planner.step(inputs)
        return self.request


def sample(t: GroundTruth, keeper: Recorded) -> dict[str, object]:
    """One frame of a shot for its trace: the truth (robot, ball), the keeper's belief (its pose estimate, My
    Environment's ball: robot frame, its age and velocity), its action and its walk request."""
    inputs, request, state = keeper.inputs, keeper.request, keeper.state
    pose = inputs.pose if inputs is not None else None
    objects = inputs.environment.objects if inputs is not None and inputs.environment is not None else ()
    ball = next((o for o in objects if o.kind == "ball"), None)
    return {
        "t": t.time,
        "robot": (t.robot.x, t.robot.y, t.robot.theta),
        "ball": t.ball[:2],
        "pose": None if pose is None else (pose.x, pose.y, pose.theta),
        "seen": None
        if ball is None
        else (
            ball.distance * math.cos(ball.bearing),
            ball.distance * math.sin(ball.bearing),
            ball.age,
            ball.velocity or (0.0, 0.0),
        ),
        "action": state.action if state is not None else "",
        "walk": None if request is None else (request.forward, request.left, request.turn, request.head.scan),
    }


def run_shot(shot: Shot) -> dict[str, object]:
    """One shot at the keeper: saved or not, and the frames from the shot on (a conceded one's trace)."""
    guard = (-HALF_X + PlannerParams.load().goalie_depth, 0.0, 0.0)
    state = "SET" if shot.keeper == "statue" else "PLAYING"
    keeper = Recorded(SimpleGoalie() if shot.keeper == "simple" else MultiLayerPlanner())
    with PlannerTrial(guard, shot.ball, seed=shot.seed, number=1, state=state, planner=keeper) as trial:
        trial.run(SETTLE)  # the ball lies at the shooter's feet: the keeper sees it and takes its place
        trace = [sample(trial.truth(), keeper)]
        trial.body.place_ball(*shot.ball, *shot.velocity)
        shot_at = trial.truth().time

        def until(t: GroundTruth) -> bool:
            trace.append(sample(t, keeper))
            return in_goal(t, -1.0)

        conceded = trial.run(SHOT_TIME, until)
        truth = trial.truth()
        return {
            "index": shot.index,
            "keeper": shot.keeper,
            "saved": conceded is None,
            "conceded_after": None if conceded is None else conceded - shot_at,  # s after the shot
            "keeper_at": (truth.robot.x, truth.robot.y),  # where the keeper stood at the end (the truth: judging)
            "action": trial.state.action if trial.state else "",
            "trace": trace if conceded is not None else [],
        }


def print_trace(shot: Shot, r: dict[str, object]) -> None:
    """A conceded shot: where the ball came from and where it crossed the keeper's line, then every TRACE_EVERY-th
    frame from the shot on: the keeper's truth and belief, the ball's truth and My Environment's (field frame
    through the belief), the action and the walk request (forward, left m/s, turn rad/s; scan: the head sweeps)."""
    trace: list[dict[str, object]] = r["trace"]  # type: ignore[assignment]
    line_x = -HALF_X + PlannerParams.load().goalie_depth
    (bx, by), (vx, vy) = shot.ball, shot.velocity
    cross = by + vy * (line_x - bx) / vx
    print(
        f"  conceded: shot {shot.index} ({r['keeper']}) from ({bx:.2f}, {by:.2f}),"
        f" crossing x {line_x:.2f} at y {cross:+.2f}"
    )
    for i, g in enumerate(trace):
        if i % TRACE_EVERY == 0 or i == len(trace) - 1:
            print(f"    {g['t'] - trace[0]['t']:+5.2f} s {trace_line(g)}")  # type: ignore[operator]


def trace_line(g: dict[str, object]) -> str:
    """One frame of a conceded shot's trace (see print_trace); angles in degrees."""
    x, y, th = g["robot"]  # type: ignore[misc]
    (bx, by), pose, seen, walk = g["ball"], g["pose"], g["seen"], g["walk"]  # type: ignore[misc]
    belief, ball = "-", "-"
    if pose is not None:
        px, py, pth = pose
        belief = f"({px:5.2f}, {py:5.2f}, {math.degrees(pth):+4.0f})"
        if seen is not None:
            sx, sy, age, (svx, svy) = seen
            c, s = math.cos(pth), math.sin(pth)
            ball = (
                f"({px + c * sx - s * sy:5.2f}, {py + s * sx + c * sy:5.2f}) age {age:.2f} v ({svx:+.2f}, {svy:+.2f})"
            )
    request = "-"
    if walk is not None:
        forward, left, turn, scan = walk
        request = f"({forward:+.2f}, {left:+.2f}, {turn:+.2f}){' scan' if scan else ''}"
    return (
        f"robot ({x:5.2f}, {y:5.2f}, {math.degrees(th):+4.0f}) belief {belief} ball ({bx:5.2f}, {by:5.2f})"
        f" seen {ball} {g['action']} {request}"
    )


def paired(results: list[dict[str, object]], ours: str, theirs: str) -> tuple[int, int, float | None]:
    """On the shots both keepers faced: those `ours` saved and `theirs` conceded, the reverse, and the two-sided
    sign test's p-value on those discordant shots (None without any): how likely a split at least this uneven
    is if neither keeper is better."""
    saved = {(r["keeper"], r["index"]): bool(r["saved"]) for r in results}
    shared = sorted(i for k, i in saved if k == ours and (theirs, i) in saved)
    only_ours = sum(saved[(ours, i)] and not saved[(theirs, i)] for i in shared)
    only_theirs = sum(saved[(theirs, i)] and not saved[(ours, i)] for i in shared)
    n = only_ours + only_theirs
    if n == 0:
        return only_ours, only_theirs, None
    tail = sum(math.comb(n, k) for k in range(min(only_ours, only_theirs) + 1)) / 2**n
    return only_ours, only_theirs, min(1.0, 2 * tail)


def action_seconds(rows: list[dict[str, object]]) -> dict[str, float]:
    """s simulated spent in each action, summed over `rows` (starts)."""
    spent: dict[str, float] = {}
    for r in rows:
        for g in r["segments"]:  # type: ignore[attr-defined]
            spent[g["action"]] = spent.get(g["action"], 0.0) + g["ended"] - g["begun"]
    return spent


def print_segments(attack: list[dict[str, object]]) -> None:
    """Where the attacker's time went (mean s a start per action, each tracker), and every miss's actions in turn:
    when each began, the truth there (robot, ball) and the pose estimate's heading error."""
    for tracker in ("fis", "crisp"):
        rows = [r for r in attack if r["tracker"] == tracker]
        if rows:
            spent = sorted(action_seconds(rows).items(), key=lambda kv: -kv[1])
            shares = ", ".join(f"{a} {t / len(rows):.1f} s" for a, t in spent)
            print(f"  time per start by action ({tracker}): {shares}")
    for r in attack:
        if r["outcome"] == "scored":
            continue
        print(f"  miss: start {r['index']} ({r['tracker']}), {r['outcome']}, ball ended at {r['ball']}")
        for g in r["segments"]:  # type: ignore[attr-defined]
            x, y, theta = g["robot"]
            bx, by = g["ball"]
            err = "-" if g["pose_error"] is None else f"{math.degrees(g['pose_error']):+.0f} deg"
            print(
                f"    {g['begun']:5.1f}-{g['ended']:5.1f} s {g['action']:<14} robot ({x:5.2f}, {y:5.2f}, "
                f"{math.degrees(theta):+4.0f} deg) ball ({bx:5.2f}, {by:5.2f}) heading error {err}"
            )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help=f"{QUICK_RUNS} starts per tracker and shots per keeper")
    p.add_argument("--starts", type=int, default=20)
    p.add_argument("--shots", type=int, default=30)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--only", choices=("attacker", "goalie"), help="run one part (the results file is not written)")
    p.add_argument(
        "--keepers", nargs="+", choices=tuple(KEEPERS), default=tuple(KEEPERS), help="the keepers facing the shots"
    )
    args = p.parse_args(argv)
    n_starts, n_shots = (QUICK_RUNS, QUICK_RUNS) if args.quick else (args.starts, args.shots)
    starts = attacker_starts(n_starts, args.seed)
    jobs_a = [job for s in starts for job in (s, dataclasses.replace(s, tracker="crisp"))]  # paired, in turn
    jobs_g = [dataclasses.replace(s, keeper=k) for k in args.keepers for s in shots(n_shots, args.seed)]
    jobs_a, jobs_g = ([] if args.only == "goalie" else jobs_a), ([] if args.only == "attacker" else jobs_g)
    wall = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        attack = []
        for r in pool.imap(run_start, jobs_a, chunksize=1):  # in order; each printed as it comes (a long run)
            attack.append(r)
            t = "-" if r["time"] is None else f"{r['time']:.1f} s"
            print(f"start {r['index']} ({r['tracker']}): {r['outcome']} {t}", flush=True)
        goalie = []
        for r in pool.imap(run_shot, jobs_g, chunksize=1):
            goalie.append(r)
            print(f"shot {r['index']} ({r['keeper']}): {'saved' if r['saved'] else 'conceded'}", flush=True)
    wall = time.perf_counter() - wall

    print(
        f"{'start':>5} {'robot (x, y, theta)':>22} {'ball':>14} {'tracker':>7} {'outcome':>8} {'time s':>7} "
        f"{'last action':>14} {'wall s':>7}"
    )
    for s, r in zip(jobs_a, attack):
        t = f"{r['time']:.1f}" if r["time"] is not None else "-"
        robot = f"({s.robot[0]:5.2f}, {s.robot[1]:5.2f}, {s.robot[2]:5.2f})"
        print(
            f"{s.index:>5} {robot:>22} ({s.ball[0]:5.2f}, {s.ball[1]:5.2f}) {s.tracker:>7} {r['outcome']:>8} "
            f"{t:>7} {r['action']:>14} {r['wall']:7.0f}"
        )

    def attacker_figures(tracker: str) -> tuple[float | None, float | None, int]:
        rows = [r for r in attack if r["tracker"] == tracker]
        times = [float(r["time"]) for r in rows if r["time"] is not None]  # type: ignore[arg-type]
        rate = 100.0 * len(times) / len(rows) if rows else None
        return rate, statistics.median(times) if times else None, len(rows)

    def save_rate(keeper: str) -> float | None:
        rows = [r for r in goalie if r["keeper"] == keeper]
        return 100.0 * sum(bool(r["saved"]) for r in rows) / len(rows) if rows else None

    def ahead(ours: float | None, theirs: float | None) -> float | None:
        return None if ours is None or theirs is None else ours - theirs

    rate, med, n = attacker_figures("fis")
    base, base_med, _ = attacker_figures("crisp")
    saves = {keeper: save_rate(keeper) for keeper in KEEPERS}
    results: dict[str, dict[str, object]] = {
        "attacker_starts": {"value": n, "unit": "starts (each head tracker)"},
        "attacker_success_rate": {"value": rate, "unit": "%"},
        "attacker_median_time_to_score": {"value": med, "unit": "s simulated (over the scored starts)"},
        "attacker_baseline_crisp_success_rate": {"value": base, "unit": "%"},
        "attacker_baseline_crisp_median_time_to_score": {"value": base_med, "unit": "s simulated"},
        "attacker_time_ratio_vs_crisp": {"value": med / base_med if med and base_med else None, "unit": "x"},
        "goalie_shots": {"value": n_shots if jobs_g else 0, "unit": "shots (each keeper)"},
        "goalie_save_rate": {"value": saves["goalie"], "unit": "%"},
        "goalie_baseline_simple_save_rate": {"value": saves["simple"], "unit": "%"},
        "goalie_baseline_statue_save_rate": {"value": saves["statue"], "unit": "%"},
        "goalie_save_points_over_simple": {
            "value": ahead(saves["goalie"], saves["simple"]),
            "unit": "percentage points",
        },
        "goalie_save_points_over_statue": {
            "value": ahead(saves["goalie"], saves["statue"]),
            "unit": "percentage points",
        },
        "wall_time": {"value": wall, "unit": f"s (one run, {args.workers} workers)"},
    }
    for theirs in ("simple", "statue"):
        only_ours, only_theirs, p_value = paired(goalie, "goalie", theirs)
        results[f"goalie_saved_conceded_by_{theirs}"] = {"value": only_ours, "unit": f"shots ours saved, {theirs} not"}
        results[f"goalie_conceded_saved_by_{theirs}"] = {
            "value": only_theirs,
            "unit": f"shots {theirs} saved, ours not",
        }
        results[f"goalie_sign_test_p_vs_{theirs}"] = {"value": p_value, "unit": "two-sided, on those shots"}

    def pct(value: float | None) -> str:
        return "-" if value is None else f"{value:.0f}%"

    def sec(value: float | None) -> str:
        return "-" if value is None else f"{value:.1f} s"

    print(f"\nattacker, {n} starts each, scored within {ATTACK_TIME:.0f} s (median time to score):")
    print(f"  fuzzy head tracker (ours)        {pct(rate):>5} ({sec(med)})")
    print(f"  crisp head tracker (baseline)    {pct(base):>5} ({sec(base_med)})")
    outcomes = {o: sum(r["outcome"] == o for r in attack if r["tracker"] == "fis") for o in ("time", "out", "own goal")}
    print(f"  failures (fuzzy): {outcomes}")
    if attack:
        print_segments(attack)
    if goalie:
        print(f"\n{'shot':>4} {'ball':>14} {'speed':>5} {'aim y':>6}  " + "  ".join(f"{k:>22}" for k in args.keepers))
        outcome = {(r["keeper"], r["index"]): r for r in goalie}
        for shot in shots(n_shots, args.seed):
            cells = []
            for keeper in args.keepers:
                r = outcome[(keeper, shot.index)]
                kx, ky = r["keeper_at"]  # type: ignore[misc]
                verdict = "saved" if r["saved"] else f"in {r['conceded_after']:.1f}s"
                cells.append(f"{verdict:>8} ({kx:5.2f},{ky:5.2f})")
            bx, by = shot.ball
            vx, vy = shot.velocity
            aim = by + vy * (-HALF_X - bx) / vx
            print(f"{shot.index:>4} ({bx:5.2f}, {by:5.2f}) {math.hypot(vx, vy):5.2f} {aim:6.2f}  " + "  ".join(cells))
        for shot in shots(n_shots, args.seed):
            for keeper in args.keepers:
                if not outcome[(keeper, shot.index)]["saved"]:
                    print_trace(shot, outcome[(keeper, shot.index)])
    print(f"goalie, {n_shots} shots each, saved:")
    for keeper, what in KEEPERS.items():
        print(f"  {what:<75} {pct(saves[keeper]):>5}")
    for theirs in ("simple", "statue"):
        a, b = (
            results[f"goalie_saved_conceded_by_{theirs}"]["value"],
            results[f"goalie_conceded_saved_by_{theirs}"]["value"],
        )
        p_value = results[f"goalie_sign_test_p_vs_{theirs}"]["value"]
        shown = "-" if p_value is None else f"{p_value:.2f}"
        print(f"  paired with {theirs}: ours saved {a} it conceded, it saved {b} ours conceded (sign test p {shown})")
    print(f"wall time {wall:.0f} s with {args.workers} workers\n")
    if args.only is not None or len(args.keepers) < len(KEEPERS):
        print(f"--only or --keepers: {results_path('planner')} not written")
        return 0
    return finish("planner", results, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
