"""Localization benchmark: S-Loc (on My Environment and on raw percepts), SRL, and MCL with 100 and 1,000 particles.

    python tests/bench/localization.py [--quick] [--seed N] [--logs DIR]

Three scripted runs of the walking robot in the simulator (station.localization.scenarios: a route
around the field, a random walk, and the route with a kidnap halfway) are recorded as MCAP logs of
percepts, line percepts, odometry and ground truth (station.localization.runs), each twice: with
percepts from the player's vision on the rendered camera image (the headline: what the robot plays
with, vision's errors included), and from the simulated-percept sensor model (the second column:
sim.percept_model, ground truth plus noise, no camera; localization's own errors alone). Then every
localizer is replayed on exactly those inputs (station.localization.evaluation), starting from the
true pose.

Figures, per percept source and localizer: position and heading RMSE over the route and the random
walk, the time to recover after the kidnap (error below 0.3 m for 1 s), and the median wall time of
one update (us): every run is replayed REPEATS times, and a cost is the median over the replays of
the replay's median update, with the fastest and slowest replay beside it (_min, _max); the errors
are the first replay's. Baseline: MCL with 1,000 particles, measured in the same run on the same
inputs; ratios are against it. The Core runs My Environment every frame whatever the localizer
(the planner takes the ball from it), so S-Loc's cost against MCL's is the S-Loc update alone, ME
left out of both (S-Loc on ME with ME's update is printed beside it).

Goals, on the player's localizer (S-Loc on ME), judged on the vision percepts first, then on the
sensor model where they are about localization's own accuracy: position RMSE within 1.25x of
MCL-1000's (vision; model); kidnap recovery within 3 s (vision; model); S-Loc's update at most 1/20
of MCL-1000's, and at most 50 us median (vision, the inputs of a game). S-Loc on raw percepts, SRL
and MCL-100 are reported for comparison, without goals.
--quick: 15 s runs instead of 60 s (about a minute on two idle cores, the full run about 4 minutes; several
times longer on a loaded machine, as vision renders the camera); it skips the RMSE goals,
as 15 s walk only a quarter of the full run's route (3 m of 12), whose error is not the whole lap's (in
one run S-Loc's vision RMSE ratio was 1.56 over 15 s and 1.20 over 60 s), and keeps the rest (one kidnap
either way, with 7.5 s after it; costs over 1,350 frames).
Results: tests/bench/results/localization.json (figure -> {value, unit}); exit 1 if a judged goal is NOT met.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from harness import Goal, finish, spread  # before anything of ours: puts the repository on sys.path

from station.localization.evaluation import Result, Run, contenders, load_run, replay
from station.localization.runs import record
from station.localization.scenarios import scenarios

BASELINE = "mcl_1000"
PLAYER = "sloc_me"  # the player's localizer: S-Loc on My Environment
SOURCES = {"vision": "vision percepts (headline)", "model": "sensor model"}  # in the order shown and judged
REPEATS = 3  # replays of every run, for the update costs
GOAL_RMSE_RATIO = 1.25  # S-Loc position RMSE / MCL-1000's, at most
GOAL_COST_RATIO = 1 / 20  # S-Loc update / MCL-1000's, at most
GOAL_RECOVERY = 3.0  # s
GOAL_SLOC_US = 50.0  # us, median S-Loc update
TRACKING = ("route", "random_walk")
SHORT = "15 s runs walk a quarter of the 60 s runs' route (3 m of 12): not the whole lap's error"
GOALS = (
    Goal(f"position_rmse_ratio_{PLAYER}_vision", "<=", GOAL_RMSE_RATIO,
         "vision percepts: S-Loc position RMSE within 1.25x MCL-1000's", quick=False, why_not_quick=SHORT),
    Goal(f"kidnap_recovery_{PLAYER}_vision", "<=", GOAL_RECOVERY, "vision percepts: S-Loc recovers from the kidnap"),
    Goal(f"cost_ratio_{PLAYER}_without_me_vision", "<=", GOAL_COST_RATIO,
         "vision percepts: an S-Loc update at most 1/20 of an MCL-1000 update (ME left out of both)"),
    Goal(f"update_us_{PLAYER}_without_me_vision", "<=", GOAL_SLOC_US, "vision percepts: S-Loc update, median us"),
    Goal(f"position_rmse_ratio_{PLAYER}_model", "<=", GOAL_RMSE_RATIO,
         "sensor model: S-Loc position RMSE within 1.25x MCL-1000's", quick=False, why_not_quick=SHORT),
    Goal(f"kidnap_recovery_{PLAYER}_model", "<=", GOAL_RECOVERY, "sensor model: S-Loc recovers from the kidnap"),
)


def recorded_runs(source: str, duration: float, seed: int, directory: Path) -> list[Run]:
    """The three scenarios' logs with percepts from `source` (recorded unless already in `directory`)."""
    runs = []
    for scenario in scenarios(duration, seed):
        path = directory / f"{scenario.name}-{source}-{duration:g}s-seed{scenario.seed}.mcap"
        if not path.exists():
            t0 = time.monotonic()
            record(scenario, path, source=source)
            print(f"recorded {scenario.name} ({source}): {duration:g} s simulated in {time.monotonic() - t0:.1f} s")
        runs.append(load_run(path))
    return runs


def summary(replays: list[dict[str, Result]]) -> dict[str, object]:
    """Errors (the first replay's: RMSE over the route and random walk, the kidnap's recovery) and costs per replay.

    Costs (us): the median over all frames of each replay, of the localizer's update alone ("localizer"),
    of My Environment's ("me"), and of both ("with_me"; the localizer's alone if it does not read ME).
    """
    first = replays[0]
    tracking = [first[name] for name in TRACKING if name in first]
    position = np.concatenate([r.position_error for r in tracking])
    heading = np.concatenate([r.heading_error for r in tracking])
    recovery = first["kidnap"].recoveries[0] if "kidnap" in first and first["kidnap"].recoveries else None
    costs: dict[str, list[float]] = {"localizer": [], "me": [], "with_me": []}
    for per_run in replays:
        localizer = np.concatenate([r.update_us for r in per_run.values()])
        me = np.concatenate([r.me_us for r in per_run.values()])
        costs["localizer"].append(float(np.median(localizer)))
        costs["me"].append(float(np.median(me)) if me.size else 0.0)
        costs["with_me"].append(float(np.median(localizer + me)) if me.size else costs["localizer"][-1])
    return {
        "position_rmse": float(np.sqrt(np.mean(position**2))),
        "heading_rmse": float(np.sqrt(np.mean(heading**2))),
        "recovery": None if recovery is None else round(recovery, 3),
        "costs": costs,
        "frames": sum(len(r.times) for r in first.values()),
    }


def figures_of(source: str, summaries: dict[str, dict[str, object]]) -> dict[str, dict[str, object]]:
    """The results' figures of one percept source (every name ends in _<source>)."""
    base = summaries[BASELINE]
    base_us = statistics.median(base["costs"]["localizer"])  # type: ignore[index]
    out: dict[str, dict[str, object]] = {}
    for label, s in summaries.items():
        costs: dict[str, list[float]] = s["costs"]  # type: ignore[assignment]
        uses_me = any(costs["me"])
        out[f"position_rmse_{label}_{source}"] = {"value": round(s["position_rmse"], 4), "unit": "m"}  # type: ignore[arg-type]
        out[f"heading_rmse_{label}_{source}"] = {"value": round(s["heading_rmse"], 4), "unit": "rad"}  # type: ignore[arg-type]
        out[f"kidnap_recovery_{label}_{source}"] = {"value": s["recovery"], "unit": "s (null: not within the run)"}
        out[f"position_rmse_ratio_{label}_{source}"] = {
            "value": round(s["position_rmse"] / base["position_rmse"], 3),  # type: ignore[operator]
            "unit": f"x {BASELINE}",
        }
        alone = "without_me_" if uses_me else ""
        out.update(spread(f"update_us_{label}_{alone}{source}", costs["localizer"], "us (median update)"))
        out[f"cost_ratio_{label}_{alone}{source}"] = {
            "value": round(statistics.median(costs["localizer"]) / base_us, 4),
            "unit": f"x {BASELINE} (medians)",
        }
        if uses_me:
            out.update(spread(f"update_us_{label}_{source}", costs["with_me"], "us (median update, ME's included)"))
            out.update(spread(f"update_us_me_{source}", costs["me"], "us (median ME update)"))
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="15 s runs instead of 60 s")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulator and the sensor model")
    p.add_argument("--logs", type=Path, default=None, help="keep the recorded logs in DIR (reused if present)")
    args = p.parse_args()
    duration = 15.0 if args.quick else 60.0
    directory = args.logs or Path(tempfile.mkdtemp(prefix="localization-bench-"))
    directory.mkdir(parents=True, exist_ok=True)

    started = time.monotonic()
    summaries: dict[str, dict[str, dict[str, object]]] = {}
    for source in SOURCES:
        runs = recorded_runs(source, duration, args.seed, directory)
        replays = {c.label: [{run.name: replay(run, c) for run in runs} for _ in range(REPEATS)] for c in contenders()}
        summaries[source] = {label: summary(r) for label, r in replays.items()}

    figures: dict[str, dict[str, object]] = {}
    for source in SOURCES:
        figures.update(figures_of(source, summaries[source]))

    head = f"{'pos RMSE':>9s} {'x MCL1k':>7s} {'head RMSE':>9s} {'kidnap':>7s} {'us/update':>9s} {'x MCL1k':>7s}"
    print(f"\n{'':10s} | " + " | ".join(f"{SOURCES[s]:<{len(head)}s}" for s in SOURCES))
    print(f"{'localizer':10s} | " + " | ".join(head for _ in SOURCES))
    for label in summaries["vision"]:
        cells = []
        for source in SOURCES:
            s, base = summaries[source][label], summaries[source][BASELINE]
            us = statistics.median(s["costs"]["localizer"])  # type: ignore[index]
            base_us = statistics.median(base["costs"]["localizer"])  # type: ignore[index]
            rec = "never" if s["recovery"] is None else f"{s['recovery']:.2f} s"
            cells.append(f"{s['position_rmse']:8.3f}m {s['position_rmse'] / base['position_rmse']:7.2f} "  # type: ignore[operator]
                         f"{s['heading_rmse']:7.3f}rd {rec:>7s} {us:9.1f} {us / base_us:7.3f}")
        print(f"{label:10s} | " + " | ".join(cells))
    for source in SOURCES:
        s = summaries[source][PLAYER]
        me = statistics.median(s["costs"]["me"])  # type: ignore[index]
        with_me = statistics.median(s["costs"]["with_me"])  # type: ignore[index]
        print(f"({SOURCES[source]}: S-Loc on ME costs {with_me:.1f} us with ME's {me:.1f} us; medians over "
              f"{s['frames']} frames of 3 runs of {duration:g} s, {REPEATS} replays)")
    print("us/update: the localizer's update alone (ME, which the Core runs for any localizer, left out)\n")

    figures["run_seconds"] = {"value": duration, "unit": "s simulated per run"}
    figures["percept_sources"] = {"value": ", ".join(SOURCES.values()), "unit": "vision: player.vision on the "
                                  "camera; sensor model: sim.percept_model"}
    figures["wall_seconds"] = {"value": round(time.monotonic() - started, 1), "unit": "s (one run)"}
    return finish("localization", figures, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
