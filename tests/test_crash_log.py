"""The crash log: its text format both ways, malformed files, and the player's writer with its exception hooks."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import traceback
from pathlib import Path

import pytest

from player.crashlog import CrashLogWriter
from protocol.crashlog import CrashEntry, format_entry, parse, traceback_location
from protocol.messages import CrashReport
from station.crashlog import CrashList

ROOT = Path(__file__).resolve().parents[1]


def real_traceback() -> str:
    def planner_step() -> None:
        values = {"ball": 1}
        values["goal"] += 1  # KeyError, on this line

    try:
        planner_step()
    except KeyError:
        return traceback.format_exc()
    raise AssertionError("no exception")


def test_an_entry_reads_back_as_written_with_file_line_and_source():
    trace = real_traceback()
    entry = CrashEntry("2026-12-12T10:00:03.123+01:00", 12.3667, 371, "planner", "KeyError: 'goal'", trace.rstrip())
    parsed = parse(format_entry(entry) + format_entry(entry), "x.crash.txt")
    assert parsed.warnings == [] and parsed.entries == [entry, entry]
    file, line, function, source = parsed.entries[0].location
    assert file == __file__ and function == "planner_step" and source == 'values["goal"] += 1  # KeyError, on this line'
    assert parsed.entries[0].file_line == f"{__file__}:{line}"


def test_text_that_looks_like_the_format_inside_a_traceback_cannot_end_the_entry():
    entry = CrashEntry("w", None, None, "daemon", "ValueError: x\n=== end ===", "=== end ===\n=== crash ===\nmodule: x")
    parsed = parse(format_entry(entry))
    assert parsed.warnings == [] and len(parsed.entries) == 1
    assert parsed.entries[0].traceback == entry.traceback and parsed.entries[0].exception == "ValueError: x === end ==="
    assert parsed.entries[0].time is None and parsed.entries[0].frame is None


def test_a_malformed_or_cut_file_is_read_as_far_as_it_goes_with_warnings():
    good = format_entry(CrashEntry("w", 1.0, 30, "motion", "E: 1", 'Traceback\n  File "a.py", line 3, in f\n    x()'))
    text = "junk before\n" + good + "=== crash ===\ntime: soon\nframe: 7\nmodule: planner\nexception: E: 2\n| tb"
    parsed = parse(text, "p.crash.txt")
    assert [e.module for e in parsed.entries] == ["motion", "planner"]
    assert parsed.entries[1].time is None and parsed.entries[1].frame == 7
    assert any("cut short" in w for w in parsed.warnings)
    assert any("'soon' is not a number" in w for w in parsed.warnings)
    assert any("outside any entry" in w for w in parsed.warnings)
    lacking = parse("=== crash ===\ntime: 1\n=== end ===\n")
    assert lacking.entries == [] and "lacks module, exception" in lacking.warnings[0]
    assert traceback_location("no frames here") == ("", 0, "", "")


@pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")  # the hook passes it on
def test_the_writer_appends_core_reports_and_uncaught_thread_exceptions(tmp_path):
    clock = {"time": 4.5, "frame": 135}
    writer = CrashLogWriter(tmp_path / "crashes" / "p.crash.txt", lambda: (clock["time"], clock["frame"]))
    writer.install_hooks()
    try:
        writer.publish(CrashReport(4.0, 120, "planner", "ModuleFault: x", real_traceback()))

        def boom() -> None:
            raise RuntimeError("thread went wrong")

        t = threading.Thread(target=boom, name="gc-listener")
        t.start()
        t.join()
    finally:
        writer.uninstall_hooks()
    entries = parse(writer.path.read_text()).entries
    assert [(e.module, e.frame) for e in entries] == [("planner", 120), ("thread gc-listener", 135)]
    assert entries[1].exception == "RuntimeError: thread went wrong" and entries[1].location[2] == "boom"
    text, value = writer.fetch()
    assert "2 crash(es)" in text and parse(value["text"]).entries == entries
    with pytest.raises(ValueError, match="max_bytes"):
        writer.fetch(max_bytes=0)
    _, value = writer.fetch(max_bytes=len(format_entry(entries[1])) + 10)
    assert [e.module for e in parse(value["text"]).entries] == ["thread gc-listener"], "whole entries, newest"


def test_an_uncaught_exception_that_ends_a_process_is_in_its_crash_log(tmp_path):
    path = tmp_path / "daemon.crash.txt"
    script = (
        "from player.crashlog import CrashLogWriter\n"
        f"w = CrashLogWriter({str(path)!r}, lambda: (7.25, 217))\n"
        "w.install_hooks()\n"
        "def main():\n"
        "    raise OSError('the disk went away')\n"
        "main()\n"
    )
    program = tmp_path / "daemon.py"
    program.write_text(script)
    out = subprocess.run([sys.executable, str(program)], capture_output=True, text=True, cwd=ROOT, timeout=60,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert out.returncode == 1 and "OSError: the disk went away" in out.stderr  # still printed as before
    entries = CrashList()
    added, warnings = entries.load_file(path)
    assert added == 1 and warnings == []
    e = entries.items[0].entry
    assert (e.module, e.time, e.frame, e.exception) == ("daemon", 7.25, 217, "OSError: the disk went away")
    assert e.location[2] == "main" and e.location[3] == "raise OSError('the disk went away')"
    assert traceback_location('  File "<string>", line 5, in main\nOSError: x')[3] == "", "no source: none shown"


def test_the_crash_list_holds_each_crash_once_whatever_told_it():
    crashes = CrashList()
    report = CrashReport(4.0, 120, "planner", "ModuleFault: x", "tb")
    assert crashes.add_report(report, "live")
    assert not crashes.add_report(report, "replay")
    added, _ = crashes.load_text(format_entry(CrashEntry("w", 4.0, 120, "planner", "ModuleFault: x", "tb")), "f")
    assert added == 0 and len(crashes) == 1
