"""The benchmarks' harness and report: goals judged, exit codes, results with the machine, RESULTS.md.

The benchmarks are scripts (tests/bench/NAME.py), not tests; these tests check what they share
(tests/bench/harness.py), the page their results make (tests/bench/report.py), and that every
benchmark declares its goals and ends in `finish`, so that `make bench` is red on a regression.
"""

from __future__ import annotations

import ast
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

BENCH_DIR = Path(__file__).resolve().parent / "bench"
sys.path.insert(0, str(BENCH_DIR))  # the scripts import each other by name, as when run from any folder

import harness  # noqa: E402
import report  # noqa: E402
from harness import Goal, finish, percentile, put, spread  # noqa: E402


def figures(**values: object) -> dict[str, dict[str, object]]:
    """{name: {value, unit}} with an empty unit."""
    return {name: {"value": value, "unit": ""} for name, value in values.items()}


@pytest.fixture
def results_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """harness writes its results files here instead of tests/bench/results/."""
    folder = tmp_path / "results"
    monkeypatch.setattr(harness, "RESULTS_DIR", folder)
    return folder


# --- Goal.judge ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("op", "target", "value", "verdict"),
    [
        (">=", 3.0, 3.0, "met"),
        (">=", 3.0, 2.9, "NOT met"),
        ("<=", 0.3, 0.1, "met"),
        ("<=", 0.3, 0.31, "NOT met"),
        ("==", 0, 0, "met"),
        ("==", 0, 1, "NOT met"),
        ("<", 0.1, 0.1, "NOT met"),
        (">", 1.0, 1.5, "met"),
    ],
)
def test_a_goal_is_met_or_not_by_its_figure(op: str, target: float, value: float, verdict: str) -> None:
    assert Goal("x", op, target, "x").judge(figures(x=value), quick=False) == verdict


@pytest.mark.parametrize("value", [None, math.nan, True, "fast"])
def test_an_undefined_figure_does_not_meet_its_goal(value: object) -> None:
    assert Goal("x", ">=", 0.0, "x").judge(figures(x=value), quick=False) == "NOT met"


def test_a_missing_figure_does_not_meet_its_goal() -> None:
    assert Goal("x", ">=", 0.0, "x").judge(figures(y=1.0), quick=False) == "NOT met"


def test_a_goal_a_quick_run_cannot_judge_is_skipped_under_quick_only() -> None:
    goal = Goal("x", ">=", 10.0, "x", quick=False, why_not_quick="too short")
    assert goal.judge(figures(x=1.0), quick=True) == "skipped (--quick)"
    assert goal.judge(figures(x=1.0), quick=False) == "NOT met"
    assert Goal("x", ">=", 10.0, "x").judge(figures(x=1.0), quick=True) == "NOT met"


def test_a_goal_with_an_unknown_op_is_refused() -> None:
    with pytest.raises(ValueError, match="op '=>'"):
        Goal("x", "=>", 1.0, "x")


# --- spread and finish ----------------------------------------------------------


def test_spread_is_the_median_with_the_smallest_and_largest_repeat() -> None:
    assert spread("t", [3.0, 1.0, 2.0, 10.0], "ms") == {
        "t": {"value": 2.5, "unit": "ms"},
        "t_min": {"value": 1.0, "unit": "ms"},
        "t_max": {"value": 10.0, "unit": "ms"},
        "t_repeats": {"value": 4, "unit": "runs"},
    }
    with pytest.raises(ValueError, match="no samples"):
        spread("t", [], "ms")


def test_put_records_a_figure_and_an_undefined_one_as_null() -> None:
    figures: dict[str, dict[str, object]] = {}
    put(figures, "rate", 29, "Hz")
    put(figures, "ratio", float("nan"), "x")
    put(figures, "none", None, "x")
    assert figures == {"rate": {"value": 29.0, "unit": "Hz"}, "ratio": {"value": None, "unit": "x"},
                       "none": {"value": None, "unit": "x"}}


def test_percentile_is_the_sample_at_the_nearest_rank_and_nan_without_samples() -> None:
    values = [float(v) for v in range(100, 0, -1)]  # 1..100, unsorted
    assert (percentile(values, 0.0), percentile(values, 0.5), percentile(values, 0.95)) == (1.0, 51.0, 96.0)
    assert percentile(values, 1.0) == 100.0 and percentile([7.0], 0.95) == 7.0
    assert math.isnan(percentile([], 0.95))


GOALS = [
    Goal("speed", ">=", 1.0, "fast enough"),
    Goal("error", "<=", 0.1, "accurate enough", quick=False, why_not_quick="too few samples"),
]


def test_finish_writes_the_figures_the_machine_and_the_verdicts(
    results_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    measured = {"speed": {"value": 2.0, "unit": "m/s"}, "error": {"value": 0.05, "unit": "m/m"}}
    assert finish("demo", measured, GOALS, quick=False) == 0
    written = json.loads((results_dir / "demo.json").read_text())
    harness.check_figures(written)
    assert written["speed"] == {"value": 2.0, "unit": "m/s"}
    for name in ("machine_cpu", "machine_cores", "machine_python", "machine_numpy", "run_date", "run_commit"):
        assert name in written, name
    assert written["machine_cores"]["value"] >= 1
    assert written["quick"]["value"] is False
    assert written["goal: fast enough (speed >= 1)"]["value"] == "met"
    assert written["goal: accurate enough (error <= 0.1)"]["value"] == "met"
    assert "demo: 2 goal(s) met, 0 NOT met, 0 skipped" in capsys.readouterr().out


def test_finish_exits_1_when_a_judged_goal_is_not_met(results_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    slow = {"speed": {"value": 0.5, "unit": "m/s"}, "error": {"value": 0.05, "unit": "m/m"}}
    assert finish("demo", slow, GOALS, quick=False) == 1
    assert json.loads((results_dir / "demo.json").read_text())["goal: fast enough (speed >= 1)"]["value"] == "NOT met"
    assert "1 NOT met" in capsys.readouterr().err


def test_finish_under_quick_skips_and_says_why(results_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    wrong = {"speed": {"value": 2.0, "unit": "m/s"}, "error": {"value": 0.5, "unit": "m/m"}}
    assert finish("demo", wrong, GOALS, quick=True) == 0  # the error's goal is not judged by a quick run
    written = json.loads((results_dir / "demo.json").read_text())
    assert written["quick"]["value"] is True
    assert written["goal: accurate enough (error <= 0.1)"]["value"] == "skipped (--quick)"
    assert "too few samples" in capsys.readouterr().out


def test_finish_exits_1_when_a_goals_figure_is_missing(results_dir: Path) -> None:
    assert finish("demo", {"error": {"value": 0.05, "unit": "m/m"}}, GOALS, quick=False) == 1


def test_show_puts_a_median_and_its_spread_on_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    harness.show("title", {**spread("t", [1.0, 2.0, 3.0], "ms"), "n": {"value": 12_345, "unit": "B"}})
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "title"
    assert lines[1].split() == ["t", "2", "ms", "(1", "..", "3,", "3", "runs)"]
    assert lines[2].split() == ["n", "12,345", "B"]
    assert len(lines) == 3


def test_only_what_finish_adds_is_about_the_run() -> None:
    for name in ("quick", "run_date", "run_commit", "run_wall", "machine_cpu", "goal: fast enough (speed >= 1)"):
        assert harness.about_the_run(name), name
    for name in ("run_seconds", "speed", "quick_ratio"):  # a bench's own figures, shown in RESULTS.md
        assert not harness.about_the_run(name), name


def test_the_harness_checks_every_results_file(results_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(harness, "ROOT", results_dir.parent)
    finish("demo", {"speed": {"value": 2.0, "unit": "m/s"}}, GOALS[:1], quick=True)
    assert harness.main() == 0
    (results_dir / "broken.json").write_text('{"speed": 2.0}')
    assert harness.main() == 1


# --- report.py --------------------------------------------------------------------


def write_bench(results_dir: Path, name: str, quick: bool) -> None:
    """A results file as `name` would write it, with one goal met and one NOT met."""
    measured = {**spread("speed", [1.5, 2.0, 2.5], "m/s"), "error": {"value": 0.5, "unit": "m/m"}}
    finish(name, measured, GOALS, quick=quick)


def test_report_renders_full_runs_into_markdown(results_dir: Path, tmp_path: Path) -> None:
    write_bench(results_dir, "alpha", quick=False)
    write_bench(results_dir, "beta", quick=False)
    scripts = tmp_path / "scripts"
    scripts.mkdir()
    for name in ("alpha", "beta", "gamma", "harness", "report"):
        (scripts / f"{name}.py").write_text("")
    output = tmp_path / "RESULTS.md"
    argv = ["--results", str(results_dir), "--output", str(output), "--benches", str(scripts)]
    assert report.main(argv) == 0
    page = output.read_text()
    assert page.startswith("# Benchmark results")
    assert "## alpha" in page and "## beta" in page
    assert "Full run" in page and "Quick run" not in page
    machine = harness.machine()
    assert f"Machine: {machine['machine_cpu']['value']}, {machine['machine_cores']['value']} cores, Python" in page
    assert "| fast enough (speed >= 1) | met |" in page
    assert "| accurate enough (error <= 0.1) | **NOT met** |" in page
    assert "| speed | 2 | m/s | 1.5 .. 2.5, 3 runs |" in page
    assert "speed_min" not in page  # folded into the spread column
    assert "| error | 0.5 | m/m |  |" in page
    assert "No results (the bench did not finish): `gamma`." in page
    assert "machine_cpu" not in page and "run_date" not in page  # about the run, not a figure row


def test_report_refuses_quick_runs_unless_allowed(
    results_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_bench(results_dir, "alpha", quick=False)
    write_bench(results_dir, "beta", quick=True)
    output = tmp_path / "RESULTS.md"
    argv = ["--results", str(results_dir), "--output", str(output), "--benches", str(tmp_path)]
    assert report.main(argv) == 1
    assert "beta.json is from a --quick run" in capsys.readouterr().err
    assert not output.exists()
    assert report.main([*argv, "--allow-quick"]) == 0
    assert "Quick run" in output.read_text() and "not for committing" in output.read_text()


def test_report_refuses_results_not_written_by_finish(
    results_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    results_dir.mkdir(parents=True)
    (results_dir / "old.json").write_text(json.dumps(figures(speed=1.0)))
    assert report.main(["--results", str(results_dir), "--output", str(tmp_path / "R.md")]) == 1
    assert "no 'quick' figure" in capsys.readouterr().err
    assert report.main(["--results", str(tmp_path / "empty"), "--output", str(tmp_path / "R.md")]) == 1


# --- every benchmark ----------------------------------------------------------------


def called_names(path: Path) -> set[str]:
    """The names of every function called in the script at `path` (f(...) and module.f(...))."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Call):
            func = node.func
            names.add(func.id if isinstance(func, ast.Name) else getattr(func, "attr", ""))
    return names


@pytest.mark.parametrize("name", report.bench_names(BENCH_DIR))
def test_every_bench_declares_goals_and_ends_in_finish(name: str) -> None:
    calls = called_names(BENCH_DIR / f"{name}.py")
    assert "Goal" in calls, f"tests/bench/{name}.py declares no Goal"
    assert "finish" in calls, f"tests/bench/{name}.py does not end in harness.finish (its goals would not fail it)"


def test_every_bench_starts() -> None:
    """Each bench imports what it uses and parses its options (`--help`): a rename elsewhere cannot leave a bench
    that fails only when `make bench` runs it. All at once, each in a process of its own."""
    names = report.bench_names(BENCH_DIR)
    runs = {
        name: subprocess.Popen(
            [sys.executable, str(BENCH_DIR / f"{name}.py"), "--help"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )
        for name in names
    }
    failed = {}
    for name, process in runs.items():
        _, err = process.communicate(timeout=120)
        if process.returncode != 0:
            failed[name] = err.strip().splitlines()[-1:] if err.strip() else [f"exit {process.returncode}"]
    assert not failed, f"benches that do not start: {failed}"
