"""Robots seen (issue 15): detection rate, precision, and distance and bearing errors of robot percepts on arena
scenes, by distance band.

    python tests/bench/robots.py [--quick]

Scenes (tests/robot_scenes.py): an arena of red and blue robots and one robot without a uniform; the camera
robot (red 1) stands looking ahead with its head level. In each scene a target robot (red and blue in turn)
stands at one of DISTANCES (+-5 %) and a bearing within +-0.4 rad, facing anywhere; a robot of the other colour
stands at a random distance on the other side, the robot without a uniform and the ball too where they keep
clear of the others (0.5 m). Vision runs with the shipped colour table. A robot is in view when at least 3
pixels of its uniform show in the label image (a robot hidden behind another, or out of the image, is not
counted); a percept of its colour within 8 deg of its bearing finds it. A percept that finds no robot of its
colour is false (the plain robot and the ball among the candidates for it).

Figures by band (each DISTANCES value +-0.25 m, truth distance): detection rate of robots in view, median and
90th percentile of |d - d_true| / d_true, the median of (d - d_true) / d_true (the bias), median |bearing
error|; over all: precision (percepts that find a
robot / all robot percepts), and the robots stage's CPU time per frame (player.vision.robots, median).
Goals: detection >= 80 % within 2 m; median distance error <= 15 % within 2 m; median bearing error <= 3 deg;
precision >= 95 %. --quick runs 6 scenes a distance (under a minute) and judges the same goals on them.
Results: tests/bench/results/robots.json.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import numpy as np
from harness import Goal, finish, percentile, put, show  # first: puts the repository on sys.path

from player.vision.objects import level_regions
from player.vision.robots import robot_candidates
from sim.labels import UNIFORM_LABELS
from tests.robot_scenes import Placed, RobotScenes, match, robot_percepts

DISTANCES = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)  # m, the target robot's distance bands (+-0.25 m each)
BEARING = 0.4  # rad, either side of forward
CLEAR = 0.5  # m, between the centres of the things placed in a scene
MIN_PIXELS = 3  # uniform pixels in the label image for a robot to be in view
WINDOW = math.radians(8.0)  # rad, bearing window of a match
NEAR = 2.0  # m, the goals' range
GOAL_DETECTION, GOAL_DISTANCE, GOAL_BEARING, GOAL_PRECISION = 0.8, 0.15, 3.0, 0.95
GOALS = (
    Goal("detection_within_2m", ">=", GOAL_DETECTION, "robots in view within 2 m found, at least 80 %"),
    Goal("distance_error_median_within_2m", "<=", GOAL_DISTANCE, "median relative distance error within 2 m"),
    Goal("bearing_error_median_deg", "<=", GOAL_BEARING, "median bearing error, all bands (deg)"),
    Goal("precision", ">=", GOAL_PRECISION, "robot percepts that are a robot of their colour"),
)


def scene(rng: np.random.Generator, distance: float, colour: str) -> tuple[list[Placed], tuple[float, float] | None]:
    """A target of `colour` near `distance`, the other colour on the other side, the plain robot and the ball
    where they keep CLEAR of what is placed already."""
    side = 1.0 if rng.random() < 0.5 else -1.0
    target = Placed(
        colour, distance * rng.uniform(0.95, 1.05), side * rng.uniform(0.0, BEARING), rng.uniform(-math.pi, math.pi)
    )
    other = "blue" if colour == "red" else "red"
    placed = [target]
    for uniform in (other, ""):
        candidate = Placed(
            uniform, rng.uniform(0.5, 3.2), -side * rng.uniform(0.05, BEARING), rng.uniform(-math.pi, math.pi)
        )
        if all(math.dist(candidate.xy, p.xy) >= CLEAR for p in placed):
            placed.append(candidate)
    ball = (rng.uniform(0.3, 1.5), rng.uniform(-0.4, 0.4))
    return placed, (ball if all(math.dist(ball, p.xy) >= CLEAR for p in placed) else None)


def band(distance: float) -> float | None:
    """The DISTANCES value within 0.25 m of `distance`, or None."""
    return next((d for d in DISTANCES if abs(distance - d) <= 0.25), None)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="6 scenes a distance (under a minute)")
    args = parser.parse_args(argv)
    per_distance = 6 if args.quick else 30
    rng = np.random.default_rng(15)
    in_view: dict[float, int] = dict.fromkeys(DISTANCES, 0)
    found: dict[float, int] = dict.fromkeys(DISTANCES, 0)
    errors: dict[float, list[float]] = {d: [] for d in DISTANCES}  # relative, signed
    bearings: list[float] = []
    percepts = right = hidden = 0
    stage_us: list[float] = []
    started = time.perf_counter()
    with RobotScenes(red=2, blue=1) as scenes:
        for k in range(per_distance * len(DISTANCES)):
            placed, ball = scene(rng, DISTANCES[k % len(DISTANCES)], ("red", "blue")[(k // len(DISTANCES)) % 2])
            _, result, labels = scenes.show(placed, ball)
            seen = robot_percepts(result)
            percepts += len(seen)
            for colour, distance, bearing in seen:
                right += any(t.uniform == colour and match([(colour, distance, bearing)], t, WINDOW) for t in placed)
            for t in (p for p in placed if p.uniform):
                b = band(t.distance)
                if b is None:
                    continue
                if (labels == UNIFORM_LABELS[t.uniform]).sum() < MIN_PIXELS:
                    hidden += 1
                    continue
                in_view[b] += 1
                m = match([s for s in seen if s[0] == t.uniform], t, WINDOW)
                if m is not None:
                    found[b] += 1
                    errors[b].append((m[1] - t.distance) / t.distance)
                    bearings.append(abs(math.degrees(math.remainder(m[2] - t.bearing, math.tau))))
            c0 = time.thread_time()
            robot_candidates(
                result.classified.image,
                result.regions,
                level_regions(result.regions, result.pose),
                result.pose,
                scenes.vision.config.robots,
            )
            stage_us.append((time.thread_time() - c0) * 1e6)
    figures: dict[str, dict[str, object]] = {}
    put(figures, "scenes", per_distance * len(DISTANCES), "scenes")
    put(figures, "robots_hidden", hidden, "robots")
    for d in DISTANCES:
        tag = f"{d:.1f}m".replace(".", "_")
        put(figures, f"in_view_{tag}", in_view[d], "robots")
        put(figures, f"detection_{tag}", found[d] / in_view[d] if in_view[d] else None, "ratio")
        size = [abs(e) for e in errors[d]]
        put(figures, f"distance_error_median_{tag}", statistics.median(size) if size else None, "ratio")
        put(figures, f"distance_error_p90_{tag}", percentile(size, 0.9) if size else None, "ratio")
        put(figures, f"distance_bias_median_{tag}", statistics.median(errors[d]) if size else None, "ratio")
    near = [d for d in DISTANCES if d <= NEAR]
    seen_near, found_near = sum(in_view[d] for d in near), sum(found[d] for d in near)
    errors_near = [abs(e) for d in near for e in errors[d]]
    put(figures, "detection_within_2m", found_near / seen_near if seen_near else None, "ratio")
    put(figures, "distance_error_median_within_2m", statistics.median(errors_near) if errors_near else None, "ratio")
    put(figures, "bearing_error_median_deg", statistics.median(bearings) if bearings else None, "deg")
    put(figures, "bearing_error_p90_deg", percentile(bearings, 0.9) if bearings else None, "deg")
    put(figures, "robot_percepts", percepts, "percepts")
    put(figures, "precision", right / percepts if percepts else None, "ratio")
    put(figures, "robots_stage_cpu_us", statistics.median(stage_us), "CPU us")
    put(figures, "wall_s", time.perf_counter() - started, "s")
    show(f"robots ({'quick, ' if args.quick else ''}{per_distance} scenes a distance)", figures)
    return finish("robots", figures, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
