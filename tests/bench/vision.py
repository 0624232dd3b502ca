"""Vision benchmark: time per 208 x 160 frame by stage, regions against three baselines, and accuracy.

    python tests/bench/vision.py [--quick] [--pin] [--truth]

Frames: scenes rendered by the simulator at random robot, head and ball poses (station.vision_eval,
seeded), classified by the shipped colour table (player/config/colour_table.ctab), or with --truth
by the simulator's ground-truth labels instead.

Time (CPU time of this thread, and wall clock): each frame is processed REPEATS times back to back;
repeat r of every frame makes one sweep, and a figure is the median over the sweeps of the sweep's
median per frame, with the fastest and slowest sweep beside it (_min, _max): the stages pose,
classify, regions, lines, objects, and the whole Vision.process.

Regions: the one-pass region growing (Sec. 3.2, regions.py) against three baselines, in the same run
on the same classified frames, timed back to back on each frame:
- RLE, the report's baseline (rle.RleRegionFinder): run-length encode pixel by pixel, connect the
  runs of consecutive rows (union-find), add up each region's runs. Against it the grower gains two
  things: it finds where a run ends 8 pixels (one 64-bit word) at a time, and it connects each run
  with the row above and adds it to its region in the one pass, with no run array written and read back.
- RLE-8, the word-at-a-time RLE (rle.Rle8RegionFinder): the same RLE, encoding a whole word of the run's
  colour at once, pixel by pixel elsewhere. What the grower has over it: the one pass, and the end of
  a run inside a word found at once (the word's first byte of another colour) rather than pixel by pixel.
  (Before December 2026's run-at-a-time grower, which labelled pixels, RLE-8 measured 0.8-0.85 of the
  grower's time.)
- OpenCV's connectedComponentsWithStats run once per colour (one OpenCV thread; it gives no octagons).
All give the same regions (tests/test_vision_regions.py). Goals: the whole pipeline <= 1.0 ms median
per frame on one core (issue 13); region growing >= 2x faster than the report's RLE, and faster than the OpenCV
loop. The ratio to RLE-8, the word-at-a-time RLE, is reported beside them (ratio_rle8_over_grow); no goal.

Accuracy: ball distance error |d - d_true| / d_true (median, 90th percentile) and detection rate by
distance band, for balls with at least 20 pixels showing; goal: median <= 10% within 2 m.
Landmarks: recall over beacons and goals in full view (every corner inside the image), precision
over all beacon and goal percepts (right if that landmark shows in the image and the bearing is
within 10 deg of it, or of the goal's width); goals: precision >= 0.98 and recall >= 0.9 for
each kind. Lines: the share of straight lines showing at least 0.4 m within 2 m that are found
(direction within 6 deg, offset within 4 cm + 4% of the distance, as the camera pose's error
grows with it), and the share of found lines that are field lines (or pieces of the centre circle).

--quick (60 scenes, 20 timed): judges the time goals (medians of as many sweeps, on the same frames)
and skips the accuracy goals, which 60 scenes cannot judge (a few dozen balls within 2 m and landmark
percepts: one miss moves a precision by more than its margin).
Results: tests/bench/results/vision.json (name -> {value, unit}); exit 1 if a judged goal is NOT met.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import cv2
import numpy as np
from harness import Goal, finish, pin_to_one_core, spread  # before anything of ours: puts the repository on sys.path

from player.vision.camera_geometry import CameraPose
from player.vision.colour_table import load_colour_table
from player.vision.colours import NUM_COLOURS
from player.vision.regions import RegionFinder
from player.vision.rle import Rle8RegionFinder, RleRegionFinder
from player.vision.vision import STAGES, Vision
from protocol import field
from sim.labels import GOAL_LABELS, Label
from station.vision_eval import Rendered, SceneRenderer, random_scenes

REPEATS = 7  # timed calls per frame and stage (sweeps)
GOAL_TOTAL_MS = 1.0  # ms per frame, median CPU (issue 13; 1.5 before)
GOAL_RLE_RATIO = 2.0  # the report's RLE's time / the grower's, at least
GOAL_BALL_ERROR = 0.10  # relative distance error, median within 2 m
GOAL_PRECISION, GOAL_RECALL = 0.98, 0.9  # ratios, for beacons and goals
FEW = "60 scenes give a few dozen balls and landmark percepts: one miss moves the figure past its margin"
GOALS = (
    Goal("time_total_cpu", "<=", GOAL_TOTAL_MS, "whole pipeline, median CPU ms per frame on one core"),
    Goal("ratio_rle_over_grow", ">=", GOAL_RLE_RATIO, "region growing >= 2x faster than the report's RLE"),
    Goal("ratio_opencv_loop_over_grow", ">=", 1.0, "region growing at least as fast as the OpenCV loop"),
    Goal(
        "ball_error_median_within_2m",
        "<=",
        GOAL_BALL_ERROR,
        "ball distance error, median within 2 m",
        quick=False,
        why_not_quick=FEW,
    ),
    *(
        goal
        for kind in ("beacon", "goal")
        for goal in (
            Goal(f"{kind}_precision", ">=", GOAL_PRECISION, f"{kind} precision", quick=False, why_not_quick=FEW),
            Goal(
                f"{kind}_recall_full_view",
                ">=",
                GOAL_RECALL,
                f"{kind} recall in full view",
                quick=False,
                why_not_quick=FEW,
            ),
        )
    ),
)
#: The region finders timed: figure name -> (what it is, what the one-pass grower has over it).
REGION_FINDERS = {
    "grow": ("one-pass region growing (regions.py)", ""),
    "rle": ("RLE, the report's (pixel by pixel)", "8 pixels at a time, and one pass (no runs to connect)"),
    "rle8": ("RLE-8 (encodes 8 pixels at a time)", "one pass, and a run's end in a word at once"),
    "opencv_loop": ("OpenCV, once per colour", "one pass for all colours, octagons, no OpenCV call per colour"),
}
BANDS = ((0.0, 0.5), (0.5, 1.0), (1.0, 1.5), (1.5, 2.0), (2.0, 3.0), (3.0, 6.0))  # m
BEACONS = {b.name: b for b in field.BEACONS}


def timed(fn, *args) -> list[tuple[float, float]]:  # noqa: ANN001
    """(CPU ms, wall ms) of each of REPEATS calls of fn(*args), after one untimed call."""
    fn(*args)
    out = []
    for _ in range(REPEATS):
        c, w = time.thread_time(), time.perf_counter()
        fn(*args)
        out.append(((time.thread_time() - c) * 1e3, (time.perf_counter() - w) * 1e3))
    return out


def sweeps(per_frame: list[list[tuple[float, float]]], which: int) -> list[float]:
    """Per sweep (repeat r of every frame), the median over the frames of CPU (which 0) or wall (1) times."""
    return [statistics.median(samples[r][which] for samples in per_frame) for r in range(REPEATS)]


def opencv_regions(image: np.ndarray) -> int:
    """The OpenCV baseline: connectedComponentsWithStats once per colour (4-connectivity); regions found."""
    found = 0
    for colour in range(1, NUM_COLOURS):
        n, _, _, _ = cv2.connectedComponentsWithStats((image == colour).view(np.uint8), connectivity=4)
        found += n - 1
    return found


def stage_times(vision: Vision, frames: list[Rendered], classified: list[np.ndarray]) -> dict[str, list[list]]:
    """Per frame, the REPEATS (CPU ms, wall ms) of each stage and of the whole Vision.process."""
    table = vision.table
    out: dict[str, list[list[tuple[float, float]]]] = {name: [] for name in (*STAGES, "total")}
    for rendered, image in zip(frames, classified):
        frame = rendered.frame
        pose = CameraPose.from_joints(frame.joints)
        regions = vision.regions.find(image)
        out["pose"].append(timed(CameraPose.from_joints, frame.joints))
        out["classify"].append(timed(table.classify, frame.image) if table is not None else [(0.0, 0.0)] * REPEATS)
        out["regions"].append(timed(vision.regions.find, image))
        out["lines"].append(timed(vision.lines.detect, frame.image, image, pose))
        out["objects"].append(timed(vision.objects, frame, image, regions, pose))
        if table is not None:
            out["total"].append(timed(vision.process, frame))
        else:
            out["total"].append(timed(vision.process_classified, frame, image))
    return out


def band_of(distance: float) -> str:
    for lo, hi in BANDS:
        if lo <= distance < hi:
            return f"{lo:g}-{hi:g}m"
    return f">{BANDS[-1][1]:g}m"


def ball_accuracy(frames: list[Rendered], results: list) -> dict[str, list[float]]:
    """Per distance band, the relative distance errors of detected balls, and a 1/0 per visible ball."""
    errors: dict[str, list[float]] = {}
    detected: dict[str, list[float]] = {}
    for rendered, result in zip(frames, results):
        if (rendered.labels == Label.BALL).sum() < 20:
            continue
        distance, _ = rendered.egocentric(*rendered.truth.ball[:2])
        band = band_of(distance)
        balls = [p for p in result.percepts.objects if p.kind == "ball"]
        detected.setdefault(band, []).append(1.0 if balls else 0.0)
        if balls:
            error = abs(balls[0].distance - distance) / distance
            errors.setdefault(band, []).append(error)
            if distance < 2.0:
                errors.setdefault("within_2m", []).append(error)
    return {"errors": errors, "detected": detected}  # type: ignore[dict-item]


def goal_bearings(rendered: Rendered, colour: str) -> tuple[float, float]:
    """Bearings (rad) of the goal's two posts from the robot."""
    gx, gy = field.GOAL_CENTRES[colour]
    w = field.GOAL_WIDTH / 2
    return rendered.egocentric(gx, gy - w)[1], rendered.egocentric(gx, gy + w)[1]


def landmark_accuracy(frames: list[Rendered], results: list) -> dict[str, dict[str, int]]:
    """True and false percepts, and full-view landmarks found and missed, for beacons and goals."""
    counts = {kind: {"tp": 0, "fp": 0, "found": 0, "missed": 0} for kind in ("beacon", "goal")}
    for rendered, result in zip(frames, results):
        percepts = result.percepts.objects
        for name in rendered.beacons_in_view():
            hit = any(p.kind == "beacon" and p.name == name for p in percepts)
            counts["beacon"]["found" if hit else "missed"] += 1
        for colour in rendered.goals_in_view():
            hit = any(p.kind == "goal" and p.name == colour for p in percepts)
            counts["goal"]["found" if hit else "missed"] += 1
        for p in percepts:
            if p.kind == "beacon":
                beacon = BEACONS[p.name]
                shows = any(rendered.in_image(rendered.pixel(beacon.x, beacon.y, z), -3.0) for z in (0.15, 0.25, 0.35))
                right = shows and abs(
                    math.remainder(p.bearing - rendered.egocentric(beacon.x, beacon.y)[1], 2 * math.pi)
                ) < math.radians(10)
                counts["beacon"]["tp" if right else "fp"] += 1
            elif p.kind == "goal":
                shows = bool((rendered.labels == GOAL_LABELS[p.name]).any())
                a, b = goal_bearings(rendered, p.name)
                lo, hi = min(a, b), max(a, b)
                if hi - lo > math.pi:  # straddles +-pi: behind the robot, cannot be in view
                    shows = False
                right = shows and lo - math.radians(10) <= p.bearing <= hi + math.radians(10)
                counts["goal"]["tp" if right else "fp"] += 1
    return counts


def line_error(line, start: np.ndarray, end: np.ndarray) -> tuple[float, float, float]:  # noqa: ANN001
    a, b = np.array([line.x0, line.y0]), np.array([line.x1, line.y1])
    along = (end - start) / np.hypot(*(end - start))
    normal = np.array([-along[1], along[0]])
    mid = (a + b) / 2
    diff = abs(math.remainder(math.atan2(*(b - a)[::-1]) - math.atan2(along[1], along[0]), math.pi))
    return diff, abs(float((mid - start) @ normal)), float((mid - start) @ along) / float(np.hypot(*(end - start)))


def line_accuracy(frames: list[Rendered], results: list) -> dict[str, int]:
    counts = {"visible": 0, "found": 0, "lines": 0, "right": 0, "circle": 0}
    for rendered, result in zip(frames, results):
        truth = rendered.lines_in_robot_frame()
        matched = set()
        for line in result.lines.lines:
            counts["lines"] += 1
            best = None
            for k, (start, end) in enumerate(truth):
                diff, offset, t = line_error(line, start, end)
                far = math.hypot((line.x0 + line.x1) / 2, (line.y0 + line.y1) / 2)
                if diff < math.radians(6) and offset < 0.04 + 0.04 * far and -0.05 <= t <= 1.05:
                    best = k
            if best is not None:
                counts["right"] += 1
                matched.add(best)
                continue
            cx, cy = rendered.to_robot(0.0, 0.0)
            if all(
                abs(
                    math.hypot(line.x0 + t * (line.x1 - line.x0) - cx, line.y0 + t * (line.y1 - line.y0) - cy)
                    - field.CENTRE_CIRCLE_RADIUS
                )
                < 0.1
                for t in np.linspace(0, 1, 5)
            ):
                counts["circle"] += 1
        visible = rendered.visible_lines(min_length=0.4, max_distance=2.0)
        counts["visible"] += len(visible)
        counts["found"] += len(set(visible) & matched)
    return counts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (under a minute)")
    parser.add_argument("--pin", action="store_true", help="pin the process to one CPU")
    parser.add_argument("--truth", action="store_true", help="classify by the simulator's labels, not the table")
    parser.add_argument("--scenes", type=int, default=0, help="scenes to render (default 60 quick, 300 full)")
    args = parser.parse_args(argv)
    where = pin_to_one_core() if args.pin else "one thread, not pinned"
    cv2.setNumThreads(1)
    scenes = args.scenes or (60 if args.quick else 300)
    timed_frames = 20 if args.quick else 60

    started = time.perf_counter()
    with SceneRenderer(seed=7) as renderer:
        frames = list(renderer.render_all(random_scenes(scenes, seed=21)))
    render_s = time.perf_counter() - started
    table = None if args.truth else load_colour_table()
    vision = Vision(table)
    classified = [f.colours if table is None else table.classify(f.frame.image) for f in frames]
    if table is None:
        results = [vision.process_classified(f.frame, c) for f, c in zip(frames, classified)]
    else:
        results = [vision.process(f.frame) for f in frames]

    out: dict[str, dict[str, float | str]] = {}
    out["scenes"] = {"value": float(scenes), "unit": "frames"}
    out["classification"] = {"value": "ground truth labels" if args.truth else "colour table", "unit": ""}

    # --- time -----------------------------------------------------------------------------
    stages = stage_times(vision, frames[:timed_frames], classified[:timed_frames])
    for name, per_frame in stages.items():
        out.update(spread(f"time_{name}_cpu", sweeps(per_frame, 0), "ms"))
        out.update(spread(f"time_{name}_wall", sweeps(per_frame, 1), "ms"))
    width, height = frames[0].labels.shape[1], frames[0].labels.shape[0]
    finders = {
        "grow": RegionFinder(width, height).raw,
        "rle": RleRegionFinder(width, height).raw,
        "rle8": Rle8RegionFinder(width, height).raw,
        "opencv_loop": opencv_regions,
    }
    region_times: dict[str, list[list[tuple[float, float]]]] = {name: [] for name in finders}
    for image in classified[:timed_frames]:
        for name, find in finders.items():  # back to back on the same frame
            region_times[name].append(timed(find, image))
    medians = {}
    for name, per_frame in region_times.items():
        us = [ms * 1e3 for ms in sweeps(per_frame, 0)]
        out.update(spread(f"regions_{name}_cpu", us, "us"))
        medians[name] = statistics.median(us)
    for name in ("rle", "rle8", "opencv_loop"):
        out[f"ratio_{name}_over_grow"] = {"value": medians[name] / medians["grow"], "unit": "x (of the medians)"}

    # --- accuracy ---------------------------------------------------------------------------
    balls = ball_accuracy(frames, results)
    for band, errors in sorted(balls["errors"].items()):
        out[f"ball_error_median_{band}"] = {"value": float(np.median(errors)), "unit": "ratio"}
        out[f"ball_error_p90_{band}"] = {"value": float(np.percentile(errors, 90)), "unit": "ratio"}
        out[f"ball_count_{band}"] = {"value": float(len(errors)), "unit": "balls"}
    for band, hits in sorted(balls["detected"].items()):
        out[f"ball_detection_rate_{band}"] = {"value": float(np.mean(hits)), "unit": "ratio"}
    landmarks = landmark_accuracy(frames, results)
    for kind, c in landmarks.items():
        out[f"{kind}_precision"] = {"value": c["tp"] / max(1, c["tp"] + c["fp"]), "unit": "ratio"}
        out[f"{kind}_recall_full_view"] = {"value": c["found"] / max(1, c["found"] + c["missed"]), "unit": "ratio"}
        out[f"{kind}_percepts"] = {"value": float(c["tp"] + c["fp"]), "unit": "percepts"}
        out[f"{kind}_in_full_view"] = {"value": float(c["found"] + c["missed"]), "unit": "landmarks"}
    lines = line_accuracy(frames, results)
    out["line_detection_rate"] = {"value": lines["found"] / max(1, lines["visible"]), "unit": "ratio"}
    out["line_precision"] = {"value": (lines["right"] + lines["circle"]) / max(1, lines["lines"]), "unit": "ratio"}
    out["lines_visible"] = {"value": float(lines["visible"]), "unit": "lines"}
    out["lines_circle_pieces"] = {"value": float(lines["circle"]), "unit": "lines"}

    # --- report -----------------------------------------------------------------------------
    label = max(map(len, out))
    print(
        f"vision ({'quick, ' if args.quick else ''}{scenes} scenes rendered in {render_s:.0f} s, "
        f"{timed_frames} timed x {REPEATS}; {where}; {out['classification']['value']})"
    )
    for name, entry in out.items():
        value = entry["value"]
        shown = f"{value:10.3f}" if isinstance(value, float) else f"{value:>10}"
        print(f"  {name:<{label}}  {shown} {entry['unit']}")
    print(f"\nregions, median CPU us per frame (fastest-slowest of {REPEATS} sweeps), the same regions from each:")
    for name, (what, gain) in REGION_FINDERS.items():
        us, lo, hi = (out[f"regions_{name}_cpu{end}"]["value"] for end in ("", "_min", "_max"))
        line = f"  {what:<38} {us:7.1f} us ({lo:.1f}-{hi:.1f})"
        if gain:
            r = out[f"ratio_{name}_over_grow"]["value"]
            verdict = f"grower {r:.2f}x faster" if r >= 1 else f"grower {1 / r:.2f}x SLOWER"  # type: ignore[operator]
            line += f"  {verdict}; what the grower has over it: {gain}"
        print(line)
    if out["time_total_wall"]["value"] > 1.2 * out["time_total_cpu"]["value"]:  # type: ignore[operator]
        print("  warning: wall-clock times are well above the CPU times: the machine is busy")
    print()
    code = finish("vision", out, GOALS, quick=args.quick)
    return code


if __name__ == "__main__":
    sys.exit(main())
