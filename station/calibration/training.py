"""Colour calibration end to end: labelled frames -> balanced samples -> GRNN table -> accuracy on held-out frames."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from player.vision.colour_table import RADIUS_LEVELS, ColourTable
from player.vision.grnn import ColourSamples, GrnnParams, train_table
from station.calibration.accuracy import Confusion, evaluate
from station.calibration.samples import LabelledFrame, frames_samples

DEFAULT_SAMPLES = 20_000  # class-balanced training samples (labelled pixels) drawn for the GRNN
Progress = Callable[[str, float], None]  # (phase, fraction done 0..1)


@dataclass(frozen=True)
class Calibration:
    """A trained table, its accuracy on held-out frames, and what it took."""

    table: ColourTable
    confusion: Confusion  # on the held-out frames (empty matrix if there were none)
    samples: int  # training samples used
    train_seconds: float  # GRNN training and evaluation into the table


def calibrate(
    train_frames: Sequence[LabelledFrame],
    test_frames: Sequence[LabelledFrame],
    samples: int = DEFAULT_SAMPLES,
    params: GrnnParams | None = None,
    radius_levels: int = RADIUS_LEVELS,
    extra: ColourSamples | None = None,
    seed: int = 0,
    progress: Progress | None = None,
) -> Calibration:
    """Draw `samples` class-balanced samples from `train_frames` (plus all of `extra`, e.g. painted masks),
    train a table and measure it on `test_frames`."""
    if not train_frames and (extra is None or len(extra) == 0):
        raise ValueError("calibrate: no training frames and no extra samples")
    params = params if params is not None else GrnnParams.load()
    rng = np.random.default_rng(seed)
    parts = [frames_samples(list(train_frames), samples, rng)] if train_frames else []
    if extra is not None:
        parts.append(extra)
    training = ColourSamples.concat(parts)
    started = time.perf_counter()
    table = train_table(
        training, params, radius_levels, progress=(lambda f: progress("train", f)) if progress else None
    )
    seconds = time.perf_counter() - started
    if progress:
        progress("evaluate", 0.0)
    confusion = evaluate(table.classify, ((f.yuv, f.colours) for f in test_frames))
    if progress:
        progress("evaluate", 1.0)
    return Calibration(table, confusion, len(training), seconds)
