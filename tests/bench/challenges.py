"""The report's technical challenges (issue 17), run as `cerberus challenge` runs them: several seeds.

    python tests/bench/challenges.py [--quick] [--seeds 3] [--only passing|new-goal] [--percepts camera]

Each run is a whole challenge with real player processes in the shared world (station/match/challenge.py), with
`--percepts camera` (vision on every robot's image) unless told otherwise; one run at a time (each is already
four or two processes on a machine of two cores). Figures per challenge, as medians over the seeds with their
spread: passing (2 minutes, three robots): successive passes (the longest run of passes across the band, each
received by a mate), passes, points, passes tried (band crossings) and pass completion (passes per pass tried;
a seed with none tried counts 0); new goal (3 minutes): goals through the frame, and collisions with the
static robots. Goals: successive passes >= 3 (the report's team: 0), completion >= 60 %, new-goal goals >= 1.
Not measured here yet: passes completed per match against `baseline` (the attacker's passing in games needs the
game behaviours being merged now; a later step).

--quick: one seed of each (about 15 minutes on a loaded machine), which judges the goals too.
Results: tests/bench/results/challenges.json.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from harness import Goal, finish, spread  # first: puts the repository on sys.path

from station.match.challenge import Challenge, ChallengeConfig, ChallengeResult
from station.match.challenge_cli import SETUPS

GOALS = [
    Goal("passing_successive_passes_median", ">=", 3, "successive passes in the 2-minute passing challenge"),
    Goal("passing_completion_median", ">=", 0.6, "pass completion in the passing challenge"),
    Goal("new_goal_goals_median", ">=", 1, "goals through the new goal in 3 minutes"),
]


def run(kind: str, seed: int, percepts: str) -> ChallengeResult:
    """One challenge run, quiet, its summary written to a temporary file (kept only in the figures)."""
    with tempfile.TemporaryDirectory() as folder:
        config = ChallengeConfig(kind, seed, None, percepts, Path(folder) / "summary.json")
        return Challenge(config, SETUPS[kind](seed)).run(progress=lambda line: print(f"  {line}", flush=True))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="one seed of each challenge")
    p.add_argument("--seeds", type=int, default=3, help="seeds per challenge (0, 1, ...)")
    p.add_argument("--only", choices=tuple(SETUPS), help="this challenge alone")
    p.add_argument("--percepts", default="camera", choices=("camera", "model"))
    args = p.parse_args(argv)
    seeds = list(range(1 if args.quick else args.seeds))
    kinds = [args.only] if args.only else list(SETUPS)
    figures: dict[str, dict[str, object]] = {
        "seeds": {"value": len(seeds), "unit": "runs"},
        "percepts": {"value": args.percepts, "unit": ""},
    }
    for kind in kinds:
        results = []
        for seed in seeds:
            print(f"{kind}, seed {seed}:", flush=True)
            result = run(kind, seed, args.percepts)
            print(f"  {result.referee.get('line')} ({result.wall_time:.0f} s wall)", flush=True)
            results.append(result)
        referees = [r.referee for r in results]
        if kind == "passing":
            for name, key, unit in (
                ("successive_passes", "longest_run", "passes"),
                ("passes", "passes", "passes"),
                ("points", "points", "points"),
                ("tried", "tried", "passes"),
                ("completion", "completion", "1"),
            ):
                figures |= spread(f"passing_{name}_median", [float(r[key]) for r in referees], unit)  # type: ignore[arg-type]
            figures |= spread("passing_intents_median", [float(r.intents) for r in results], "intents")
        else:
            figures |= spread("new_goal_goals_median", [float(r["goals"]) for r in referees], "goals")  # type: ignore[arg-type]
            figures |= spread("new_goal_collisions_median", [float(r["collisions"]) for r in referees], "collisions")  # type: ignore[arg-type]
        figures |= spread(f"{kind.replace('-', '_')}_wall_time", [r.wall_time for r in results], "s")
    goals = [g for g in GOALS if g.figure.startswith(tuple(k.replace("-", "_") for k in kinds))]
    return finish("challenges", figures, goals, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
