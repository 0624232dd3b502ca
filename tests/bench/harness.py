"""What the benchmarks in tests/bench/ share: the repository on sys.path, pinning to one CPU, and the results file.

    python tests/bench/harness.py        # checks the format of every file in tests/bench/results/

A benchmark is run as `python tests/bench/NAME.py` from any folder, so Python puts tests/bench/ (not the
repository) first on sys.path and finds this module there. Importing it puts the repository's root on
sys.path, so that the script's next imports (player, sim, station) resolve, and points numba's cache at
.cache/numba (as the Makefile does) unless NUMBA_CACHE_DIR is set. Import it before anything of ours.

A results file is flat JSON: figure name -> {"value": number, bool, string or null, "unit": string};
null is a figure that is undefined in that run (nothing to divide by).

Goals. A benchmark declares its goals as `Goal`s on its figures and ends with `finish(name, figures, goals,
quick=...)`: it adds the machine (`machine_*`: CPU model, cores, Python, numpy, numba) and one `goal: ...`
figure per goal ("met", "NOT met", or "skipped (--quick)"), prints the goals, writes the results file and
returns the exit code: 1 when a judged goal is NOT met, so `make bench` is red on a regression. A goal
with `quick=False` cannot be judged honestly by a quick run (too few samples, too short a run); under
--quick it is printed as skipped, with its reason. Absolute times are medians of repeats: `spread()`
gives the median with the smallest and largest repeat, so the spread is stated beside the figure.
`finish` also records the run (`run_date`, `run_commit`, `run_wall`) and whether it was `quick`;
tests/bench/report.py turns the results files of a full run into tests/bench/RESULTS.md.

Printing is shared too: `show(title, figures)` prints figures as an aligned table, `format_value` is how
every value is shown (here and in RESULTS.md), and `ratio(a, b)` is a/b, or None when b is not positive.
`put(figures, name, value, unit)` records a figure (NaN and None as null), `percentile(values, q)` is the
q-quantile of samples (the nearest rank at or above it).
"""

from __future__ import annotations

import json
import math
import operator
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RESULTS_DIR = ROOT / "tests" / "bench" / "results"
FIELDS = {"value", "unit"}
STARTED = time.monotonic()  # s, when the benchmark imported this module: about when its process started
# Figures `finish` adds about the run, not measured by the bench: these names, and those with these prefixes.
RUN_FIGURES = ("quick", "run_date", "run_commit", "run_wall")
RUN_PREFIXES = ("machine_", "goal: ")

sys.path.insert(0, str(ROOT))
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".cache" / "numba"))


def pin_to_one_core() -> str:
    """Run on a single CPU (Linux); the name of the core, or why not."""
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    core = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    return f"pinned to cpu {core}"


def check_figures(figures: Mapping[str, object], where: str = "figures") -> None:
    """Raise ValueError, naming `where` and the figure, unless `figures` is {name: {"value", "unit"}}."""
    if not isinstance(figures, Mapping) or not figures:
        raise ValueError(f"{where}: expected a non-empty mapping of figure name -> {{value, unit}}")
    for name, entry in figures.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"{where}: figure name {name!r} is not a non-empty string")
        if not isinstance(entry, Mapping) or set(entry) != FIELDS:
            raise ValueError(f"{where}: figure {name!r} must be {{'value': ..., 'unit': ...}}, not {entry!r}")
        value, unit = entry["value"], entry["unit"]
        if value is not None and not isinstance(value, (bool, int, float, str)):
            raise ValueError(f"{where}: figure {name!r}: value {value!r} is not a number, bool, string or null")
        if not isinstance(unit, str):
            raise ValueError(f"{where}: figure {name!r}: unit {unit!r} is not a string")


def results_path(name: str) -> Path:
    """Where the benchmark `name` writes its figures: tests/bench/results/NAME.json."""
    return RESULTS_DIR / f"{name}.json"


def write_results(name: str, figures: Mapping[str, Mapping[str, object]]) -> Path:
    """Check `figures` (an error leaves the previous file as it was), write them to results_path(name) and say where."""
    path = results_path(name)
    check_figures(figures, str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(figures, indent=2) + "\n")
    print(f"results written to {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
    return path


def format_value(value: object) -> str:
    """A figure's value as printed and in RESULTS.md: 4 significant digits, whole numbers >= 10,000 in full."""
    if value is None:
        return "n/a"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if abs(value) >= 10_000 or (isinstance(value, int) and abs(value) >= 1_000):
        return f"{value:,.0f}"
    return f"{value:.4g}"


def ratio(numerator: float, denominator: float) -> float | None:
    """numerator / denominator, or None (an undefined figure) when the denominator is not positive or is NaN."""
    return numerator / denominator if denominator > 0 else None


def put(figures: dict[str, dict[str, object]], name: str, value: float | None, unit: str) -> None:
    """Record figure `name` in `figures`; an undefined one (None, or NaN: nothing to divide by, no samples) is null."""
    figures[name] = {"value": None if value is None or math.isnan(value) else float(value), "unit": unit}


def percentile(values: list[float], q: float) -> float:
    """The `q`-quantile (0..1) of `values`: the sample at rank floor(q n) of the sorted ones; NaN without samples."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else float("nan")


SPREAD_SUFFIXES = ("_min", "_max", "_repeats")  # the figures `spread` adds beside a median
Row = tuple[str, str, str, str]  # a figure as shown: name, value, unit, spread (or "")


def about_the_run(name: str) -> bool:
    """Whether `name` is a figure `finish` adds about the run (machine, date, verdicts, quick), not a measurement."""
    return name in RUN_FIGURES or name.startswith(RUN_PREFIXES)


def spread_of(figures: Mapping[str, Mapping[str, object]], name: str) -> str:
    """`min .. max, n runs` when `spread` made `name`, else ""."""
    if not all(name + suffix in figures for suffix in SPREAD_SUFFIXES):
        return ""
    low, high, runs = (format_value(figures[name + suffix]["value"]) for suffix in SPREAD_SUFFIXES)
    return f"{low} .. {high}, {runs} runs"


def rows(figures: Mapping[str, Mapping[str, object]], names: Iterable[str] | None = None) -> list[Row]:
    """(name, value, unit, spread) of the figures `names` (default: every measurement, none about the run), the
    values formatted; a median made by `spread` carries its spread, and its _min/_max/_repeats no rows of their own."""
    chosen = [n for n in figures if not about_the_run(n)] if names is None else list(names)
    folded = {name + suffix for name in chosen if spread_of(figures, name) for suffix in SPREAD_SUFFIXES}
    return [
        (name, format_value(figures[name]["value"]), str(figures[name]["unit"]), spread_of(figures, name))
        for name in chosen
        if name not in folded
    ]


def show(title: str, figures: Mapping[str, Mapping[str, object]], names: Iterable[str] | None = None) -> None:
    """Print `title`, then `rows(figures, names)` aligned: `name  value unit  (min .. max, n runs)`."""
    print(title)
    table = rows(figures, names)
    width = max((len(row[0]) for row in table), default=0)
    for name, value, unit, spread_text in table:
        print(f"  {name:<{width}}  {value:>12} {unit}  {f'({spread_text})' if spread_text else ''}".rstrip())


OPS: dict[str, Callable[[float, float], bool]] = {
    ">=": operator.ge, "<=": operator.le, "==": operator.eq, ">": operator.gt, "<": operator.lt,
}


@dataclass(frozen=True)
class Goal:
    """A target on one figure: `figure` `op` `target`, e.g. Goal("ratio_rle_over_grow", ">=", 2.0, "...");
    `op` is one of OPS (>=, <=, ==, >, <).

    `text` says what it means to a reader; `quick=False` marks a goal that a --quick run cannot judge
    honestly, and `why_not_quick` says why (printed when it is skipped).
    """

    figure: str
    op: str
    target: float
    text: str
    quick: bool = True
    why_not_quick: str = ""

    def __post_init__(self) -> None:
        if self.op not in OPS:
            raise ValueError(f"goal on {self.figure!r}: op {self.op!r} is not one of {', '.join(OPS)}")

    def label(self) -> str:
        """The goal as one short line: `text (figure op target)`."""
        return f"{self.text} ({self.figure} {self.op} {self.target:g})"

    def judge(self, figures: Mapping[str, Mapping[str, object]], quick: bool) -> str:
        """The verdict, "met", "NOT met" or "skipped (--quick)"; a missing or undefined figure is NOT met."""
        if quick and not self.quick:
            return "skipped (--quick)"
        entry = figures.get(self.figure)
        value = None if entry is None else entry.get("value")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
            return "NOT met"
        return "met" if OPS[self.op](value, self.target) else "NOT met"


def machine() -> dict[str, dict[str, object]]:
    """What the figures depend on: CPU model, usable cores, Python, numpy and numba versions, and the load
    average at the end of the run (other work on a shared machine: it moves the wall-clock figures)."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 0
    out: dict[str, dict[str, object]] = {
        "machine_cpu": {"value": model, "unit": ""},
        "machine_cores": {"value": cores, "unit": "cores"},
        "machine_python": {"value": platform.python_version(), "unit": ""},
    }
    if hasattr(os, "getloadavg"):
        out["machine_load_1min"] = {"value": round(os.getloadavg()[0], 2), "unit": "runnable tasks"}
    for package in ("numpy", "numba"):
        module = sys.modules.get(package)
        if module is None:
            try:
                module = __import__(package)
            except ImportError:
                continue
        out[f"machine_{package}"] = {"value": getattr(module, "__version__", "?"), "unit": ""}
    return out


def run_figures() -> dict[str, dict[str, object]]:
    """When and of what this run was: UTC date, the repository's commit (`+dirty` with uncommitted changes), and the
    wall-clock seconds since the benchmark started (since it imported this module)."""
    try:
        git = ["git", "-C", str(ROOT)]
        commit = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True)
        dirty = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True)
        revision = commit.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        revision = "unknown"
    return {
        "run_date": {"value": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "unit": ""},
        "run_commit": {"value": revision, "unit": ""},
        "run_wall": {"value": round(time.monotonic() - STARTED, 1), "unit": "s"},
    }


def spread(name: str, samples: Iterable[float], unit: str) -> dict[str, dict[str, object]]:
    """Figures for repeated measurements: `name` is the median, `name_min`/`name_max` the spread, `name_repeats` n."""
    values = [float(v) for v in samples]
    if not values:
        raise ValueError(f"spread({name!r}): no samples")
    return {
        name: {"value": statistics.median(values), "unit": unit},
        f"{name}_min": {"value": min(values), "unit": unit},
        f"{name}_max": {"value": max(values), "unit": unit},
        f"{name}_repeats": {"value": len(values), "unit": "runs"},
    }


def finish(name: str, figures: Mapping[str, Mapping[str, object]], goals: Iterable[Goal], *, quick: bool) -> int:
    """Judge `goals`, print them, write the results (with machine and verdicts); 1 if any judged goal is NOT met."""
    out: dict[str, Mapping[str, object]] = dict(figures)
    goals = list(goals)
    verdicts: list[str] = []
    print(f"{name} goals ({'quick run' if quick else 'full run'}):")
    for goal in goals:
        verdict = goal.judge(figures, quick)
        entry = figures.get(goal.figure)
        shown = "missing" if entry is None else format_value(entry.get("value"))
        reason = f": {goal.why_not_quick}" if verdict.startswith("skipped") and goal.why_not_quick else ""
        print(f"  {verdict:<18} {goal.label()}: {shown}{reason}")
        verdicts.append(verdict)
        out[f"goal: {goal.label()}"] = {"value": verdict, "unit": ""}
    out.update(machine())
    out.update(run_figures())
    out["quick"] = {"value": quick, "unit": ""}
    write_results(name, out)
    failed, skipped = verdicts.count("NOT met"), sum(v.startswith("skipped") for v in verdicts)
    summary = f"{name}: {verdicts.count('met')} goal(s) met, {failed} NOT met, {skipped} skipped"
    print(summary, file=sys.stderr if failed else sys.stdout)
    return 1 if failed else 0


def main() -> int:
    """Check every results file; 1 if any is malformed. (Arguments, such as `make bench`'s --quick, are ignored.)"""
    paths = sorted(RESULTS_DIR.glob("*.json"))
    failed = 0
    for path in paths:
        where = str(path.relative_to(ROOT))
        try:
            check_figures(json.loads(path.read_text()), where)
        except json.JSONDecodeError as error:
            print(f"{where}: not JSON: {error}", file=sys.stderr)
            failed += 1
        except ValueError as error:
            print(error, file=sys.stderr)
            failed += 1
    print(f"harness: {len(paths)} results files in {RESULTS_DIR.relative_to(ROOT)}, {failed} malformed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
