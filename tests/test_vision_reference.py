"""Vision sees what it saw before it was made faster: the benchmark's scenes against tests/data/vision_reference.json.

The reference was recorded by main's vision and camera (tests/vision_reference.py). Pixels, colours and
regions must be identical (digests); every float of the candidates, percepts and lines equal to 1e-9.
"""

from __future__ import annotations

import json

import pytest

from tests.vision_reference import PATH, differences, record

REFERENCE = json.loads(PATH.read_text())


@pytest.fixture(scope="module")
def recorded() -> list[dict]:
    return record()


def test_the_camera_gives_the_same_pixels_and_the_table_the_same_colours(recorded):
    for name in ("image", "labels", "classified", "regions"):
        changed = [i for i, (a, b) in enumerate(zip(recorded, REFERENCE)) if a[name] != b[name]]
        assert not changed, f"{name} differs in scenes {changed}"


def test_candidates_percepts_and_lines_are_the_same(recorded):
    assert len(recorded) == len(REFERENCE)
    found = differences(recorded, REFERENCE)
    assert not found, f"{len(found)} differences, the first: {found[:10]}"


def test_a_difference_is_found():
    scene = json.loads(json.dumps(REFERENCE[0]))
    assert differences(scene, REFERENCE[0]) == []
    percept = next(s for s in REFERENCE if s["percepts"])["percepts"][0]
    moved = dict(percept, distance=percept["distance"] + 2e-9)
    assert differences(moved, percept) == [f".distance: {moved['distance']!r} != {percept['distance']!r}"]
    assert differences(dict(percept, distance=percept["distance"] + 5e-10), percept) == []
    assert differences({**percept, "name": "other"}, percept) != []
    assert differences([percept], []) == [": 1 items != 0"]
