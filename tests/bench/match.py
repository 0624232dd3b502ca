"""Whole matches: our team against the baseline, the fixed-role ablation and the passing ablation (issues 15, 17).

    python tests/bench/match.py [--quick] [--matches N] [--half S] [--players N] [--percepts camera|model]
                                [--backend pool|serial|ray] [--workers N] [--seed 0] [--rows baseline,fixed,nopass]

Each match is `cerberus match` (station/match/runner.py) with real processes: the world (cerberus-sim), one
player daemon per robot and the officials. Pairings (rows), each over the same seeds:
- baseline: cerberus (our planner, roles by auction, team messages, passing) against baseline (four ball chasers,
  shipped in the project: player/planner/ball_chaser.py);
- fixed: cerberus against fixed (our planner, roles by number, no team messages: the ablation of team play);
- nopass (issue 17; not in the default rows, it adds a third to the full run's hour: ask for it with
  `--rows baseline,fixed,nopass`): cerberus against cerberus-nopass (our planner with passing off).
Figures per pairing, from the match summaries: matches won, drawn and lost by cerberus; the mean goal difference
scaled to 10 minutes of play, with a 95 % confidence interval (normal approximation: mean +- 1.96 s / sqrt(n));
penalties per team per 10 minutes by call; team messages (the most a team sent in a half against the budget, and
the largest in bytes); role changes per minute (flapping shows here); crashes; passes announced (tried) and
announced_completed per match by each side, and apart the unannounced touches that reached a mate
(station/match/game_passes.py; `passes_announced_completed_per_match_vs_baseline` is issue 17's figure, reported
without a goal; a pass needs two field players a team besides the goalie, so --quick's one robot a team
never passes: `--players 3 --half 60 --percepts model --rows baseline,nopass --matches 1` is a short look, about
11 minutes).

Goals (issue 15): against baseline, at least 80 % of matches won and a mean goal difference of at least +2 per
10 minutes; against fixed, a mean goal difference above 0 (its interval printed beside it); never over the
message budget or 128 B; illegal-defender and ball-holding penalties per 10 minutes fewer than baseline's.
Robot detection (precision and recall within 2 m) is measured by tests/bench/robots.py; the goalie against
shots by tests/bench/planner.py.

The full run: 4 robots a team, 2 x 120 s halves, --percepts camera, 3 matches a pairing, one at a time (eight
camera players fill this 2-core machine; about an hour). --quick: 1 match a pairing of 1 robot a team,
2 x 20 s halves, --percepts model (a smoke run, several minutes: matches cannot be shorter and still start);
its goals are skipped, since one short match says nothing about who is better.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

from harness import Goal, finish, put, show  # first: puts the repository on sys.path

from station.match.rules import message_budget
from station.match.runner import Match, MatchConfig
from station.training.evaluators import make_evaluator

#: row -> (red, blue): the pairings, named by the team cerberus meets
PAIRINGS = {
    "baseline": ("cerberus", "baseline"),
    "fixed": ("cerberus", "fixed"),
    "nopass": ("cerberus", "cerberus-nopass"),
}
DEFAULT_ROWS = ("baseline", "fixed")
TEN_MINUTES = 600.0  # s
GOALS = [
    Goal(
        "baseline_won_share",
        ">=",
        80.0,
        "cerberus wins against baseline, % of matches",
        quick=False,
        why_not_quick="one short match",
    ),
    Goal(
        "baseline_goal_difference_per_10min",
        ">=",
        2.0,
        "cerberus's mean goal difference against baseline per 10 minutes",
        quick=False,
        why_not_quick="one short match",
    ),
    Goal(
        "fixed_goal_difference_per_10min",
        ">",
        0.0,
        "cerberus's mean goal difference against fixed per 10 minutes",
        quick=False,
        why_not_quick="one short match",
    ),
    Goal("messages_over_budget", "==", 0, "team messages never over the half's budget (matches over it)"),
    Goal("largest_message_bytes", "<=", 128, "the largest team message, bytes"),
    Goal(
        "fewer_illegal_defender_than_baseline",
        "==",
        1,
        "cerberus's illegal-defender penalties per 10 minutes fewer than baseline's (or none)",
        quick=False,
        why_not_quick="one short match",
    ),
    Goal(
        "fewer_ball_holding_than_baseline",
        "==",
        1,
        "cerberus's ball-holding penalties per 10 minutes fewer than baseline's (or none)",
        quick=False,
        why_not_quick="one short match",
    ),
]


def play(spec: tuple) -> dict:
    """One match (a picklable trial for the evaluators): its summary as a plain dict."""
    red, blue, seed, half, players, percepts = spec  # the team numbers: the match's own, free and held (team_ports.py)
    with tempfile.TemporaryDirectory() as tmp:
        config = MatchConfig(
            red=red,
            blue=blue,
            players=players,
            half=half,
            seed=seed,
            percepts=percepts,
            summary=Path(tmp) / "summary.json",
        )
        started = time.monotonic()
        result = Match(config).run(progress=lambda _line: None)
    return {
        "red": red,
        "blue": blue,
        "seed": seed,
        "score": result.score,
        "penalties": result.penalties,
        "team_messages": result.team_messages,
        "largest": result.largest_message,
        "over_budget": sum(1 for c in result.calls if c["kind"] == "budget"),
        "role_changes": result.role_changes,
        "crashes": sum(result.crashes.values()),
        "passes": result.passes,
        "game_time": result.game_time,
        "wall": time.monotonic() - started,
    }


def interval(values: list[float]) -> tuple[float, float, float]:
    """Mean and its 95 % interval (normal approximation; the interval is the mean alone for one value)."""
    mean = statistics.fmean(values)
    if len(values) < 2:
        return mean, mean, mean
    half = 1.96 * statistics.stdev(values) / math.sqrt(len(values))
    return mean, mean - half, mean + half


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="1 short match a pairing, 1 robot a team, model percepts")
    p.add_argument("--matches", type=int, default=None, help="matches a pairing (default 3; --quick 1)")
    p.add_argument("--half", type=float, default=None, help="s a half (default 120; --quick 20)")
    p.add_argument("--players", type=int, default=None, help="robots a team (default 4; --quick 1)")
    p.add_argument("--percepts", default=None, choices=("camera", "model"), help="default camera (--quick model)")
    p.add_argument(
        "--backend",
        default="serial",
        choices=("serial", "pool", "ray"),
        help="where matches run (default serial: one match fills this machine)",
    )
    p.add_argument("--workers", type=int, default=1, help="matches at once with --backend pool or ray")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rows", default=",".join(DEFAULT_ROWS), help=f"the pairings to play, of {','.join(PAIRINGS)}")
    args = p.parse_args()
    rows = args.rows.split(",")
    unknown = sorted(set(rows) - set(PAIRINGS))
    if unknown:
        p.error(f"--rows: unknown row(s) {', '.join(unknown)}; rows: {', '.join(PAIRINGS)}")
    pairings = [(row, PAIRINGS[row]) for row in PAIRINGS if row in rows]
    matches = args.matches or (1 if args.quick else 3)
    half = args.half or (20.0 if args.quick else 120.0)
    players = args.players or (1 if args.quick else 4)
    percepts = args.percepts or ("model" if args.quick else "camera")
    specs = [(red, blue, args.seed + k, half, players, percepts) for _, (red, blue) in pairings for k in range(matches)]
    print(f"match bench: {len(specs)} matches, {players} a team, 2 x {half:g} s, percepts {percepts}", flush=True)
    evaluator = make_evaluator(args.backend, args.workers)
    results: list[dict] = []
    try:
        for _, summary in evaluator.map(play, specs):  # type: ignore[arg-type]
            results.append(summary)
            print(
                f"  {summary['red']} {summary['score']['red']} : {summary['score']['blue']} {summary['blue']}"
                f" (seed {summary['seed']}, {summary['wall']:.0f} s)",
                flush=True,
            )
    finally:
        evaluator.close()
    figures: dict[str, dict[str, object]] = {}
    put(figures, "matches_per_pairing", matches, "matches")
    put(figures, "half", half, "s")
    put(figures, "players_per_team", players, "robots")
    put(figures, "percepts_camera", 1 if percepts == "camera" else 0, "1: camera, 0: the sensor model")
    budget = message_budget(half)
    over = largest = 0
    per_10 = TEN_MINUTES / (2 * half)
    penalties: dict[str, dict[str, float]] = {}
    for name, (red_kind, blue_kind) in pairings:
        games = [r for r in results if (r["red"], r["blue"]) == (red_kind, blue_kind)]
        diffs = [(g["score"]["red"] - g["score"]["blue"]) * per_10 for g in games]
        mean, low, high = interval(diffs)
        put(figures, f"{name}_won_share", 100.0 * sum(d > 0 for d in diffs) / len(diffs), "%")
        put(figures, f"{name}_drawn_share", 100.0 * sum(d == 0 for d in diffs) / len(diffs), "%")
        put(figures, f"{name}_goal_difference_per_10min", mean, "goals")
        put(figures, f"{name}_goal_difference_ci_low", low, "goals (95 %)")
        put(figures, f"{name}_goal_difference_ci_high", high, "goals (95 %)")
        minutes = sum(g["game_time"] for g in games) / 60.0
        for colour, kind in (("red", red_kind), ("blue", blue_kind)):
            rates = penalties.setdefault(kind if colour == "blue" else f"cerberus_vs_{name}", {})
            for g in games:
                for call, count in g["penalties"].get(colour, {}).items():
                    rates[call] = rates.get(call, 0.0) + count * per_10 / len(games)
            role_changes = sum(g["role_changes"].get(colour, 0) for g in games)
            put(
                figures,
                f"{name}_{colour}_role_changes_per_minute",
                role_changes / minutes if minutes else None,
                "changes/min",
            )
            for count in ("announced", "announced_completed", "unannounced_completed"):
                passes = sum(int(g["passes"].get(colour, {}).get(count, 0)) for g in games)
                put(figures, f"{name}_{colour}_passes_{count}_per_match", passes / len(games), "passes (mean)")
        over += sum(g["over_budget"] for g in games)
        largest = max([largest, *(max(g["largest"].values()) for g in games)])
        put(figures, f"{name}_crashes", sum(g["crashes"] for g in games), "player restarts")
    for who, rates in penalties.items():
        for call, rate in rates.items():
            put(figures, f"penalties_{who}_{call.replace(' ', '_')}", rate, "per team per 10 min")
    if "baseline" in rows:  # issue 17's figure, and the penalties against baseline's
        completed = figures["baseline_red_passes_announced_completed_per_match"]["value"]
        figure = "passes_announced_completed_per_match_vs_baseline"
        put(figures, figure, completed, "passes (mean)")  # type: ignore[arg-type]
        ours = penalties.get("cerberus_vs_baseline", {})
        theirs = penalties.get("baseline", {})
        for call, figure in (
            ("illegal defender", "fewer_illegal_defender_than_baseline"),
            ("ball holding", "fewer_ball_holding_than_baseline"),
        ):
            mine, base = ours.get(call, 0.0), theirs.get(call, 0.0)
            put(figures, figure, 1 if (mine < base or mine == 0) else 0, "1: yes")
    put(figures, "messages_over_budget", over, "matches' budget calls")
    put(figures, "message_budget_per_half", budget, "messages a team")
    put(figures, "largest_message_bytes", largest, "bytes")
    put(figures, "wall_per_match", statistics.median(r["wall"] for r in results), "s (median)")
    show("match", figures)
    skipped = [row for row in PAIRINGS if row not in rows]  # a pairing not played judges no goal
    goals = [g for g in GOALS if g.figure in figures or not skipped]
    return finish("match", figures, goals, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
