"""What vision made of the vision benchmark's quick scenes, recorded once, to hold a faster vision to it.

    python tests/vision_reference.py     # (re)writes tests/data/vision_reference.json

The scenes are tests/bench/vision.py's quick run (SceneRenderer seed 7, random_scenes(60, seed 21)),
classified by the shipped colour table. Per scene the file holds:
- digests (SHA-256) of the camera image, the label image and the classified image: the simulator's
  camera must give the same pixels, and the table the same colours (exact);
- the regions (exact: integers, and the float32 centroids' bytes);
- every ball, beacon and goal candidate (after phases 1 and 2: probability, factors, point), the
  percepts, the horizon, the image lines and the line percepts (floats, compared to 1e-9).
The file was written by the code of main at 17dd8be, before vision was made faster
(tests/test_vision_reference.py compares), and rewritten twice since, on purpose: for the colour table
that learnt the uniforms (issue 15: 4 pixels of the 60 scenes classified otherwise, 2 in scene 19 and 2 in
scene 48, misclassified pixels against the labels 30 before and after; scene 48's beacon candidate rose
from 0.18 to 0.49 and is now perceived), and for the servo at 75/s (issue 13: the standing camera sits 1 mm
higher and pitched 0.3 deg less, so every pixel moved; the same percepts in 59 of 60 scenes, scene 25's beacon
4.1 m away fell from 0.34 to 0.27, under its 0.3 threshold; distances moved by 0.5 % median). Rewrite it only
for a change that is meant to change what vision sees, and say so in the commit (scenes whose record moved by
less than the tolerance keep their old line).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a script: the repository on sys.path

from player.vision.camera_geometry import CameraPose  # noqa: E402
from player.vision.colour_table import load_colour_table  # noqa: E402
from player.vision.landmarks import beacon_candidates, goal_candidates  # noqa: E402
from player.vision.objects import ball_candidates, field_region, level_regions  # noqa: E402
from player.vision.vision import Vision  # noqa: E402
from station.vision_eval import SceneRenderer, random_scenes  # noqa: E402

PATH = Path(__file__).parent / "data" / "vision_reference.json"
RENDER_SEED, SCENE_SEED, SCENES = 7, 21, 60  # tests/bench/vision.py --quick
REGION_FIELDS = ("colour", "area", "box", "centroid", "diagonals")
TOLERANCE = 1e-9  # absolute, on every float (px, m, rad, probabilities)


def digest(array: np.ndarray) -> str:
    """SHA-256 of an array's dtype, shape and bytes."""
    a = np.ascontiguousarray(array)
    return hashlib.sha256(f"{a.dtype}{a.shape}".encode() + a.tobytes()).hexdigest()


def plain(value: object) -> object:
    """JSON-ready: numpy scalars and arrays as Python numbers and lists, dataclasses as dicts, inf and NaN as text."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    if isinstance(value, (np.integer, bool, np.bool_)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else repr(f)
    return value


def record_scene(vision: Vision, frame, labels: np.ndarray) -> dict:  # noqa: ANN001 - a SensorFrame
    """Everything vision made of one frame (see the module's docstring)."""
    result = vision.process(frame)
    classified = result.classified.image
    regions = result.regions
    pose = CameraPose.from_joints(frame.joints)
    cfg = vision.config.objects
    levelled = level_regions(regions, pose)
    region = field_region(regions, levelled, cfg)
    beacons = beacon_candidates(regions, levelled, pose, vision.shape, cfg)
    used = {i for c in beacons if c.probability >= cfg.beacon_min_probability for i in c.regions}
    return {
        "image": digest(frame.image),
        "labels": digest(labels),
        "classified": digest(classified),
        "regions": {name: digest(getattr(regions, name)) for name in REGION_FIELDS},
        "levelled": {"low": plain(levelled.low), "high": plain(levelled.high)},  # (the corners: too many to keep)
        "field_region": plain(region),
        "ball_candidates": plain(ball_candidates(classified, regions, levelled, region, pose, cfg)),
        "beacon_candidates": plain(beacons),
        "goal_candidates": plain(goal_candidates(regions, levelled, region, pose, vision.shape, used, cfg)),
        "percepts": plain(result.percepts.objects),
        "horizon": plain(result.percepts.horizon),
        "image_lines": plain(vision.lines.image_lines(frame.image, classified)),
        "lines": plain(result.lines.lines),
    }


def record() -> list[dict]:
    """The record of every scene, rendered now."""
    vision = Vision(load_colour_table())
    with SceneRenderer(seed=RENDER_SEED) as renderer:
        return [record_scene(vision, r.frame, r.labels) for r in renderer.render_all(random_scenes(SCENES, SCENE_SEED))]


def differences(found: object, expected: object, where: str = "") -> list[str]:
    """Where `found` differs from `expected`: floats by more than TOLERANCE, anything else at all."""
    if isinstance(expected, dict) and isinstance(found, dict):
        if found.keys() != expected.keys():
            return [f"{where}: keys {sorted(found)} != {sorted(expected)}"]
        return [d for k in expected for d in differences(found[k], expected[k], f"{where}.{k}")]
    if isinstance(expected, list) and isinstance(found, list):
        if len(found) != len(expected):
            return [f"{where}: {len(found)} items != {len(expected)}"]
        return [d for i, (a, b) in enumerate(zip(found, expected)) for d in differences(a, b, f"{where}[{i}]")]
    if isinstance(expected, float) and isinstance(found, (float, int)) and not isinstance(found, bool):
        return [] if abs(found - expected) <= TOLERANCE else [f"{where}: {found!r} != {expected!r}"]
    return [] if found == expected else [f"{where}: {found!r} != {expected!r}"]


def main() -> None:
    PATH.parent.mkdir(exist_ok=True)
    scenes = [json.dumps(scene, separators=(",", ":")) for scene in record()]
    PATH.write_text("[\n" + ",\n".join(scenes) + "\n]\n")  # one scene a line
    print(f"wrote {PATH} ({SCENES} scenes)")


if __name__ == "__main__":
    main()
