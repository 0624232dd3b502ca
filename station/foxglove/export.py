"""`cerberus log export --foxglove IN OUT`: a log (protocol.log_format) rewritten with Foxglove's schemas.

Every message of IN goes through the player's conversions (player.foxglove.conversions) and the truth's
(protocol.foxglove_scene: the robot at truth, and every robot of a match world's log), in log-time order, into
a new MCAP file OUT that Foxglove shows without set-up (station/foxglove/layout.json arranges it). The field is
drawn at the start and again every FIELD_PERIOD s of log time, so a seek anywhere finds it. IN is read by
protocol.log_reader: a log cut off by a kill is exported up to its last whole chunk, a damaged chunk is skipped
with a warning naming it, and a message that cannot be converted (or that the SDK cannot encode) is skipped and
counted (a warning per type). An export that fails on anything else removes its half-written OUT and says so.
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import foxglove
from foxglove.mcap import MCAPWriteOptions
from foxglove.messages import SceneUpdate

from player.foxglove.conversions import robot_conversions
from player.foxglove.converter import Converter, FoxgloveChannels
from protocol.foxglove_conversion import Conversion, Converted
from protocol.foxglove_scene import FIELD_TOPIC, TRUTH_CONVERSIONS, field_scene
from protocol.log_format import NS, LogError
from protocol.log_reader import LogReader

log = logging.getLogger("station.foxglove.export")

FIELD_PERIOD = 1.0  # s of log time between two drawings of the field
PROFILE = "cerberus-foxglove"
COMPRESSION_LEVEL = 1  # zstd: level 1 costs 16 % less CPU than the default for 6 % more bytes (measured)


@dataclass
class ExportReport:
    """What an export read and wrote: counts, the log's duration, the wall and CPU time it took, warnings."""

    source: Path
    target: Path
    read: int = 0  # messages read from the source
    written: int = 0  # Foxglove messages written
    skipped: Counter[str] = field(default_factory=Counter)  # messages that could not be converted, by type
    topics: set[str] = field(default_factory=set)  # topics written to
    duration: float = 0.0  # s of log time
    wall: float = 0.0  # s
    cpu: float = 0.0  # s of this process's CPU (all threads)
    warnings: list[str] = field(default_factory=list)  # the reader's (damage) and the conversions'

    @property
    def speed(self) -> float | None:
        """Log seconds exported per wall second (None for an empty log)."""
        return self.duration / self.wall if self.wall > 0 and self.duration > 0 else None


def export_foxglove(
    source: str | Path,
    target: str | Path,
    progress: Callable[[int, int], None] | None = None,
    conversions: Iterable[Conversion] = (),
) -> ExportReport:
    """Export the log `source` to a new Foxglove MCAP file `target` (never overwritten); LogError if `source` is not
    a log or `target` cannot be written, or if the export fails part way (then `target` is removed: no half-written
    file is left). `progress(done, total)` is called now and then. `conversions`: more than the player's and the
    truth's."""
    source, target = Path(source), Path(target)
    if target.exists():
        raise LogError(f"{target} exists: an export never overwrites a file")
    wall, cpu = time.perf_counter(), time.process_time()
    reader = LogReader(source)  # LogError if it is not a log at all
    report = ExportReport(source, target)
    context = foxglove.Context()  # its own: nothing else logged in this process reaches the file
    try:
        options = MCAPWriteOptions(profile=PROFILE, compression_level=COMPRESSION_LEVEL, compression_threads=0)
        writer = foxglove.open_mcap(target, context=context, writer_options=options)
    except Exception as exc:  # the SDK's own error type: a path that cannot be created
        reader.close()
        raise LogError(f"cannot create {target}: {exc}") from None
    converter = Converter([*robot_conversions(), *TRUTH_CONVERSIONS, *conversions])
    channels = FoxgloveChannels(context, {FIELD_TOPIC: SceneUpdate})
    try:
        with reader, writer:
            report.duration = reader.duration
            next_field = None
            total = len(reader)
            for item in reader.read():
                ns = round(item.time * NS)
                if next_field is None or ns >= next_field:
                    _write(channels, report, [(FIELD_TOPIC, field_scene(ns))], ns)
                    next_field = ns + round(FIELD_PERIOD * NS)
                report.read += 1
                kind = item.message.TYPE
                try:
                    for conversion in converter.conversions(kind):
                        channels.add(conversion.topics)
                    _write(channels, report, converter.convert(item.message, ns), ns)  # the SDK encodes here
                except Exception as exc:  # bad data in one message (a wrong shape, a value the SDK cannot encode)
                    report.skipped[kind] += 1
                    if report.skipped[kind] == 1:
                        _warn(
                            report,
                            f"{source}: a {kind} message at log time {item.time:.3f} s cannot be converted "
                            f"({type(exc).__name__}: {exc}); skipped, and any further ones counted",
                        )
                if progress is not None and report.read % 1000 == 0:
                    progress(report.read, total)
            report.warnings[:0] = reader.warnings  # damage first: it is what a user must know
    except BaseException as exc:  # Ctrl-C too: a half-written file looks like a whole one to a viewer
        target.unlink(missing_ok=True)
        if not isinstance(exc, Exception):
            log.warning("export interrupted: the half-written %s is removed", target)
            raise
        raise LogError(
            f"exporting {source} to {target} failed after {report.read} messages ({type(exc).__name__}: {exc}); "
            f"the half-written {target} is removed"
        ) from exc
    report.wall, report.cpu = time.perf_counter() - wall, time.process_time() - cpu
    return report


def _write(channels: FoxgloveChannels, report: ExportReport, converted: Converted, ns: int) -> None:
    """Log each pair (one at a time: what was written before an encoding error is counted)."""
    for topic, payload in converted:
        channels.log([(topic, payload)], ns)
        report.written += 1
        report.topics.add(topic)


def _warn(report: ExportReport, text: str) -> None:
    report.warnings.append(text)
    log.warning("%s", text)
