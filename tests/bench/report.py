"""Write tests/bench/RESULTS.md from the results files of a full benchmark run.

    python tests/bench/report.py [--allow-quick] [--results DIR] [--output FILE]

`make bench-full` runs every benchmark without --quick, then this. Per benchmark (one results file,
tests/bench/results/NAME.json, written by harness.finish): the machine, the date and commit, quick or
full, its goals with their verdicts (met / NOT met / skipped) and a table of its figures (value, unit, and
the spread of a median of repeats). A benchmark script in tests/bench/ without a results file is listed
as missing (it did not finish).

RESULTS.md holds full runs: a results file of a --quick run is refused, and nothing is written, unless
--allow-quick (to look at the page, not to commit it). So is a file that is not in the results format or
was not written by harness.finish (no `quick` figure).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from harness import RESULTS_DIR, ROOT, about_the_run, check_figures, format_value, rows  # first: the repository

BENCH_DIR = Path(__file__).resolve().parent
OUTPUT = BENCH_DIR / "RESULTS.md"
NOT_BENCHES = frozenset({"harness", "report"})  # scripts in tests/bench/ that are not benchmarks
GOAL_PREFIX = "goal: "
MACHINE_PREFIX = "machine_"
#: How each machine figure of harness.machine() reads on the page ({} is its value); others read `name: value unit`.
MACHINE_TEXT = {
    "machine_cpu": "{}", "machine_cores": "{} cores", "machine_python": "Python {}", "machine_numpy": "numpy {}",
    "machine_numba": "numba {}", "machine_load_1min": "load average {} at the end",
}

Figures = Mapping[str, Mapping[str, object]]


class ReportError(ValueError):
    """A results file RESULTS.md cannot be written from; the message names the file and why."""


@dataclass(frozen=True)
class BenchResults:
    """One benchmark's results file: its name (the file's stem) and its figures."""

    name: str
    figures: Figures

    @property
    def quick(self) -> bool:
        return self.figures["quick"]["value"] is True

    def about(self, key: str) -> str:
        """The value of the run figure `key` (run_date, run_commit, ...), formatted, or "unknown"."""
        entry = self.figures.get(key)
        return "unknown" if entry is None else f"{format_value(entry['value'])} {entry['unit']}".strip()

    def machine(self) -> str:
        """The machine figures as one line: `AMD EPYC, 2 cores, Python 3.11.7, ...`."""
        return ", ".join(
            MACHINE_TEXT[name].format(format_value(self.figures[name]["value"])) if name in MACHINE_TEXT
            else f"{name.removeprefix(MACHINE_PREFIX)}: {self.about(name)}"
            for name in self.figures if name.startswith(MACHINE_PREFIX)
        )

    def goals(self) -> list[tuple[str, str]]:
        """(goal, verdict) for every goal the benchmark judged, in its order."""
        return [(name.removeprefix(GOAL_PREFIX), str(entry["value"])) for name, entry in self.figures.items()
                if name.startswith(GOAL_PREFIX)]

    def count(self, verdict: str) -> int:
        """How many goals got `verdict` ("met", "NOT met"; "skipped" counts every skipped one)."""
        return sum(v == verdict or (verdict == "skipped" and v.startswith("skipped")) for _, v in self.goals())


def load(path: Path, allow_quick: bool = False) -> BenchResults:
    """The results file `path`; ReportError when it is malformed, not from harness.finish, or (unless
    `allow_quick`) from a --quick run."""
    where = str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)
    try:
        figures = json.loads(path.read_text())
        check_figures(figures, where)
    except (OSError, json.JSONDecodeError, ValueError) as error:
        raise ReportError(f"{where}: not a results file: {error}") from error
    if "quick" not in figures or not isinstance(figures["quick"]["value"], bool):
        raise ReportError(f"{where}: no 'quick' figure: not written by harness.finish (run the bench again)")
    results = BenchResults(path.stem, figures)
    if results.quick and not allow_quick:
        raise ReportError(
            f"{where} is from a --quick run; RESULTS.md holds full runs: run `make bench-full` "
            "(or the bench without --quick), or pass --allow-quick to look without committing"
        )
    return results


def bench_names(bench_dir: Path = BENCH_DIR) -> list[str]:
    """The benchmark scripts in `bench_dir`, by name (harness and report are not benchmarks)."""
    return sorted(p.stem for p in bench_dir.glob("*.py") if p.stem not in NOT_BENCHES)


def cell(text: str) -> str:
    """`text` safe in a markdown table cell."""
    return text.replace("|", "\\|").replace("\n", " ")


def table(header: tuple[str, ...], body: list[tuple[str, ...]]) -> list[str]:
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(cell(c) for c in row) + " |" for row in body]


def render(benches: list[BenchResults], missing: list[str]) -> str:
    """RESULTS.md: a summary of every benchmark, then per benchmark its run, machine, goals and figures."""
    out = [
        "# Benchmark results",
        "",
        "Written by `tests/bench/report.py` from `tests/bench/results/*.json` (`make bench-full`); do not edit it",
        "by hand. Every figure depends on the machine it was measured on, named with it; absolute times are",
        "medians of repeats, with the smallest and largest repeat beside them.",
        "",
    ]
    if any(b.quick for b in benches):
        out += ["**Some of these are --quick runs (report.py --allow-quick): not for committing.**", ""]
    out += table(
        ("bench", "run", "date", "commit", "goals met", "NOT met", "skipped"),
        [(f"[{b.name}](#{b.name})", "quick" if b.quick else "full", b.about("run_date"), b.about("run_commit"),
          str(b.count("met")), str(b.count("NOT met")), str(b.count("skipped"))) for b in benches],
    )
    if missing:
        out += ["", "No results (the bench did not finish): " + ", ".join(f"`{name}`" for name in missing) + "."]
    for b in benches:
        out += [
            "",
            f"## {b.name}",
            "",
            f"{'Quick' if b.quick else 'Full'} run, {b.about('run_date')}, commit {b.about('run_commit')}, "
            f"{b.about('run_wall')}.",
            "",
            f"Machine: {b.machine() or 'unknown'}.",
            "",
        ]
        goals = b.goals()
        out += table(("goal", "verdict"), [(goal, f"**{v}**" if v == "NOT met" else v) for goal, v in goals])
        if not goals:
            out += ["", "(no goals)"]
        measured = [name for name in b.figures if not about_the_run(name)]
        out += [""] + table(("figure", "value", "unit", "spread (min .. max, repeats)"), rows(b.figures, measured))
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--allow-quick", action="store_true", help="accept results of --quick runs (not to commit)")
    parser.add_argument("--results", type=Path, default=RESULTS_DIR, help="the results folder")
    parser.add_argument("--output", type=Path, default=OUTPUT, help="the page to write")
    parser.add_argument("--benches", type=Path, default=BENCH_DIR, help="the folder of bench scripts (for missing)")
    args = parser.parse_args(argv)
    paths = sorted(args.results.glob("*.json"))
    try:
        if not paths:
            raise ReportError(f"{args.results}: no results files: run `make bench-full` first")
        benches = [load(path, args.allow_quick) for path in paths]
    except ReportError as error:
        print(f"report: {error}; {args.output} not written", file=sys.stderr)
        return 1
    missing = [name for name in bench_names(args.benches) if name not in {b.name for b in benches}]
    args.output.write_text(render(benches, missing))
    print(f"report: {len(benches)} benches, {len(missing)} missing, written to {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
