"""Colour table (report Sec. 3.1): GRNN training time, classification time, table size, and accuracy against the
simulator's segmentation on held-out frames, with and without the radius input, under radial distortion.

    python tests/bench/colour_table.py [--quick]

Frames are rendered by the simulator at random robot and head poses (station.calibration.samples); the
held-out frames come from another seed (other poses, other noise). Two conditions: the simulator's
defaults (radial distortion 1, sensor noise sigma 2) and a hard one (distortion 2.5, noise 6) in which
the corners' colour shift makes colours overlap. 20,000 class-balanced training samples.

Baselines, measured in the same run:
  * accuracy: a nearest-class-mean classifier (the mean of each class's samples in the GRNN's scaled
    (Y, U, V, radius) space, no GRNN), evaluated into a table the same way; and the GRNN table without
    the radius input (one radius level, 64 KiB);
  * training time: the direct Nadaraya-Watson sum (numpy, every sample at every cell), timed on a slice of
    the cells and scaled to all 524,288 (marked "extrapolated");
  * classification time: the same look-up as one numpy fancy-indexing expression.
Goals (issue 4): training 20,000 samples within 60 s on 2 cores; classification well under 0.3 ms per
208 x 160 frame. Both are judged on CPU time, which other load on a shared machine does not change, and
are labelled as judged: training within 120 CPU seconds (60 s on each of 2 cores; numba's threads add
up, so a run on one busy core may take longer than 60 s of wall time and still pass), classification
at most 0.3 CPU ms (the look-up runs on one thread). --quick judges both: it trains on the same 20,000
samples and classifies the same frames, fewer of them. Every time is the median of repeats (training,
the direct sum) or of passes over the held-out frames (classification), the spread beside it; the wall
clock is recorded too. Results: tests/bench/results/colour_table.json (name -> {value, unit}).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np
from harness import Goal, finish, put, ratio, show, spread  # first: puts the repository on sys.path

from player.vision.colour_table import (
    RADIUS_LEVELS,
    RING_CELLS,
    ColourTable,
    cell_centres,
)
from player.vision.colours import NUM_COLOURS, Colour
from player.vision.grnn import ColourSamples, GrnnParams, train_table
from station.calibration.accuracy import Confusion, evaluate
from station.calibration.samples import LabelledFrame, SimFrameSource, frames_samples

SAMPLES = 20_000
GOAL_TRAIN_CPU_S = 2 * 60.0  # CPU s for 20,000 samples: 60 s on each of 2 cores
GOAL_CLASSIFY_CPU_MS = 0.3  # CPU ms per 208 x 160 frame ("well under")
GOALS = [
    Goal("train_cpu_s_radius", "<=", GOAL_TRAIN_CPU_S,
         f"training {SAMPLES:,} samples in at most {GOAL_TRAIN_CPU_S:g} CPU s (issue 4: 60 s on 2 cores, as CPU time)"),
    Goal("classify_cpu_ms", "<=", GOAL_CLASSIFY_CPU_MS, "classification of a 208 x 160 frame well under 0.3 ms"),
]
T = TypeVar("T")
CONDITIONS = {"default": (1.0, 2.0), "hard": (2.5, 6.0)}  # name -> (distortion strength, noise sigma)


def render(seed: int, count: int, distortion: float, noise: float) -> list[LabelledFrame]:
    with SimFrameSource(seed, distortion=distortion, noise_sigma=noise) as source:
        return source.frames(count)


def nearest_mean_table(samples: ColourSamples, params: GrnnParams, radius_levels: int) -> ColourTable:
    """The baseline: each cell gets the class whose sample mean is nearest in the GRNN's scaled space."""
    x = np.concatenate([samples.yuv.astype(np.float64), samples.radius[:, None].astype(np.float64)], axis=1)
    x = x / params.sigmas
    present = [c for c in range(NUM_COLOURS) if (samples.colour == c).any()]
    means = np.stack([x[samples.colour == c].mean(axis=0) for c in present])
    yc, uc, vc, rc = cell_centres(radius_levels)
    cells = np.empty((radius_levels, 16, 64, 64), np.uint8)
    grid = np.stack(np.meshgrid(yc, uc, vc, indexing="ij"), axis=-1).reshape(-1, 3) / params.sigmas[:3]
    for r in range(radius_levels):
        point = np.concatenate([grid, np.full((len(grid), 1), rc[r] / params.sigma_radius)], axis=1)
        if radius_levels == 1:
            point[:, 3] = 0.0
            use = means.copy()
            use[:, 3] = 0.0
        else:
            use = means
        d = ((point[:, None, :] - use[None, :, :]) ** 2).sum(axis=-1)
        cells[r] = np.array(present, np.uint8)[d.argmin(axis=1)].reshape(16, 64, 64)
    return ColourTable(cells)


def direct_seconds_per_cell(samples: ColourSamples, params: GrnnParams, cells: int) -> float:
    """Wall seconds the direct Nadaraya-Watson sum (numpy, float32, untruncated Gaussian: every sample at every
    cell) takes per table cell, timed on `cells` random cells."""
    x = (np.concatenate([samples.yuv, samples.radius[:, None]], axis=1) / params.sigmas).astype(np.float32)
    rng = np.random.default_rng(0)
    yc, uc, vc, rc = cell_centres(RADIUS_LEVELS)
    pick = rng.integers(0, [16, 64, 64, RADIUS_LEVELS], (cells, 4))
    points = np.stack([yc[pick[:, 0]], uc[pick[:, 1]], vc[pick[:, 2]], rc[pick[:, 3]]], axis=1)
    points = (points / params.sigmas).astype(np.float32)
    onehot = np.eye(NUM_COLOURS, dtype=np.float32)[samples.colour]
    start = time.perf_counter()
    for chunk in np.array_split(points, max(cells // 64, 1)):
        d2 = (chunk**2).sum(1)[:, None] - 2.0 * chunk @ x.T + (x**2).sum(1)[None, :]
        scores = np.exp(-0.5 * d2) @ onehot
        scores.argmax(axis=1)
    return (time.perf_counter() - start) / cells


def classify_times(table: ColourTable, frames: list[LabelledFrame], passes: int) -> dict[str, list[float]]:
    """Per pass over `frames`, the median ms per frame: the numba look-up's CPU time (`cpu`) and wall time
    (`wall`), and the same look-up in numpy (`numpy`, wall: the baseline)."""
    ring = table.ring_offsets(208, 160)
    flat = table.cells.reshape(-1)
    out: dict[str, list[float]] = {"cpu": [], "wall": [], "numpy": []}
    for _ in range(passes):
        cpu_ms, wall_ms, numpy_ms = [], [], []
        for f in frames:
            yuv = f.yuv
            c0, t0 = time.process_time(), time.perf_counter()
            table.classify(yuv)
            t1, c1 = time.perf_counter(), time.process_time()
            y, u, v = yuv[..., 0].astype(np.int32), yuv[..., 1].astype(np.int32), yuv[..., 2].astype(np.int32)
            baseline = flat[ring + ((y >> 4) << 12) + ((u >> 2) << 6) + (v >> 2)]
            t2 = time.perf_counter()
            cpu_ms.append((c1 - c0) * 1e3)
            wall_ms.append((t1 - t0) * 1e3)
            numpy_ms.append((t2 - t1) * 1e3)
        out["cpu"].append(statistics.median(cpu_ms))
        out["wall"].append(statistics.median(wall_ms))
        out["numpy"].append(statistics.median(numpy_ms))
    assert np.array_equal(baseline, table.classify(yuv)), "the baseline computes the same look-up"
    return out


def timed(repeats: int, run: Callable[..., T], *args: object) -> tuple[T, list[float], list[float]]:
    """The result of run(*args) called `repeats` times (the last call's), and each call's wall and CPU seconds."""
    walls, cpus = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        result = run(*args)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return result, walls, cpus


def accuracy_of(table: ColourTable, frames: list[LabelledFrame]) -> Confusion:
    return evaluate(table.classify, ((f.yuv, f.colours) for f in frames))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (under a minute)")
    args = parser.parse_args(argv)
    n_train, n_test = (30, 15) if args.quick else (120, 60)
    repeats = 3 if args.quick else 5
    params = GrnnParams.load()
    results: dict[str, dict[str, object]] = {}

    import numba  # here, not above: numba reads NUMBA_CACHE_DIR when imported, which harness sets

    threads = numba.config.NUMBA_NUM_THREADS
    print(f"colour_table ({'quick, ' if args.quick else ''}{n_train} training and {n_test} held-out frames, "
          f"{SAMPLES} samples, numba threads {threads}, {repeats} repeats)")
    put(results, "numba_threads", threads, "threads")
    put(results, "training_samples", SAMPLES, "samples")

    main_table: ColourTable | None = None
    for condition, (distortion, noise) in CONDITIONS.items():
        train = render(1, n_train, distortion, noise)
        test = render(1001, n_test, distortion, noise)
        samples = frames_samples(train, SAMPLES, np.random.default_rng(0))
        tables: dict[str, ColourTable] = {}
        for name, levels in (("radius", RADIUS_LEVELS), ("no_radius", 1)):
            start = time.perf_counter()
            train_table(samples, params, levels)  # the first call also loads (or compiles) the numba kernels
            if condition == "default":
                put(results, f"train_s_{name}_first_call", time.perf_counter() - start, "s")
            tables[name], walls, cpus = timed(repeats, train_table, samples, params, levels)
            if condition == "default":
                results |= spread(f"train_s_{name}", walls, "s")
                results |= spread(f"train_cpu_s_{name}", cpus, "CPU s")
        tables["baseline_ncm"] = nearest_mean_table(samples, params, RADIUS_LEVELS)
        prefix = "" if condition == "default" else f"{condition}_"
        put(results, f"{prefix}distortion", distortion, "strength")
        put(results, f"{prefix}noise_sigma", noise, "levels")
        confusions = {name: accuracy_of(table, test) for name, table in tables.items()}
        for name, confusion in confusions.items():
            put(results, f"{prefix}accuracy_{name}", 100.0 * confusion.accuracy, "%")
        errors = {name: c.total - int(np.trace(c.matrix)) for name, c in confusions.items()}
        for name, count in errors.items():
            put(results, f"{prefix}misclassified_{name}", count, "pixels")
        put(results, f"{prefix}ratio_error_no_radius_vs_radius", ratio(errors["no_radius"], errors["radius"]), "ratio")
        put(results, f"{prefix}ratio_error_ncm_vs_grnn", ratio(errors["baseline_ncm"], errors["radius"]), "ratio")
        for colour in Colour:
            for name in ("radius", "no_radius", "baseline_ncm"):
                c = confusions[name]
                put(results, f"{prefix}precision_{colour.name.lower()}_{name}", 100.0 * c.precision(colour), "%")
                put(results, f"{prefix}recall_{colour.name.lower()}_{name}", 100.0 * c.recall(colour), "%")
        main = confusions["radius"]
        for t in Colour:
            for p in Colour:
                total = main.matrix[t].sum()
                share = 100.0 * main.matrix[t, p] / total if total else float("nan")
                put(results, f"{prefix}confusion_{t.name.lower()}_as_{p.name.lower()}", share, "% of true")
        print(f"\n[{condition}: distortion {distortion:g}, noise sigma {noise:g}; {main.total} held-out pixels]")
        for name, c in confusions.items():
            print(f"  accuracy {name:<13} {100.0 * c.accuracy:8.3f} %  ({errors[name]} pixels wrong)")
        for what, key in (("no-radius / radius", "no_radius_vs_radius"), ("nearest-mean / GRNN", "ncm_vs_grnn")):
            value = results[f"{prefix}ratio_error_{key}"]["value"]
            shown = "n/a (no errors to compare)" if value is None else f"{value:.2f}"
            print(f"  misclassified pixels, {what}: {shown}")
        print("  GRNN with radius:\n" + "\n".join("    " + line for line in main.text().splitlines()))
        if condition == "default":
            main_table = tables["radius"]
            passes = classify_times(main_table, test, repeats)
            results |= spread("classify_cpu_ms", passes["cpu"], "CPU ms")
            results |= spread("classify_ms", passes["wall"], "ms")
            results |= spread("baseline_classify_numpy_ms", passes["numpy"], "ms")
            put(results, "ratio_classify_numpy_vs_numba", ratio(statistics.median(passes["numpy"]),
                                                       statistics.median(passes["wall"])), "ratio")
            no_radius = classify_times(tables["no_radius"], test[:5], repeats)
            results |= spread("classify_cpu_ms_no_radius", no_radius["cpu"], "CPU ms")
            cells = 256 if args.quick else 1024
            per_cell = [direct_seconds_per_cell(samples, params, cells) for _ in range(repeats)]
            results |= spread("baseline_train_direct_s_extrapolated",
                              [c * RADIUS_LEVELS * RING_CELLS for c in per_cell], "s")
            put(results, "ratio_train_direct_vs_grnn", ratio(results["baseline_train_direct_s_extrapolated"]["value"],
                                                    results["train_s_radius"]["value"]), "ratio")  # type: ignore[arg-type]
            put(results, "table_bytes_radius", tables["radius"].nbytes, "B")
            put(results, "table_bytes_no_radius", tables["no_radius"].nbytes, "B")
            put(results, "file_bytes_radius", len(tables["radius"].to_bytes()), "B")

    timing = (
        "train_s_radius", "train_cpu_s_radius", "train_s_radius_first_call", "train_s_no_radius",
        "train_cpu_s_no_radius", "baseline_train_direct_s_extrapolated", "ratio_train_direct_vs_grnn",
        "classify_cpu_ms", "classify_ms", "classify_cpu_ms_no_radius", "baseline_classify_numpy_ms",
        "ratio_classify_numpy_vs_numba", "table_bytes_radius", "table_bytes_no_radius", "file_bytes_radius",
    )
    show("\n[timing and size]", results, timing)
    return finish("colour_table", results, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
