"""Region finding (report Sec. 3.2): the one-pass region growing, the two RLE baselines and OpenCV agree exactly.

OpenCV's connectedComponentsWithStats, run once per colour with 4-connectivity (the report's
right-and-bottom neighbours), is the reference for area, box and centroid; the octagon's
diagonal extremes are computed from OpenCV's label image by brute force.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from player.vision.colour_table import load_colour_table
from player.vision.colours import NUM_COLOURS, Colour
from player.vision.regions import RegionFinder, find_regions, octagon_vertices
from player.vision.rle import Rle8RegionFinder, RleRegionFinder
from protocol.messages import Regions
from station.vision_eval import SceneRenderer, random_scenes

FIELDS = ("colour", "area", "box", "centroid", "diagonals")


def reference(image: np.ndarray, min_area: int = 1) -> list[tuple]:
    """(colour, area, u0, v0, u1, v1, s0, s1, d0, d1, cu, cv) of every region, by OpenCV per colour, sorted."""
    vs, us = np.mgrid[0 : image.shape[0], 0 : image.shape[1]]
    out = []
    for colour in range(1, NUM_COLOURS):
        n, labels, stats, centroids = cv2.connectedComponentsWithStats(
            (image == colour).astype(np.uint8), connectivity=4
        )
        for k in range(1, n):
            x, y, w, h, area = (int(a) for a in stats[k])
            if area < min_area:
                continue
            mask = labels == k
            s, d = (us + vs)[mask], (us - vs)[mask]
            out.append((colour, area, x, y, x + w - 1, y + h - 1, int(s.min()), int(s.max()), int(d.min()),
                        int(d.max()), float(centroids[k, 0]), float(centroids[k, 1])))
    return sorted(out)


def rows(regions: Regions) -> list[tuple]:
    """The same tuples from a Regions message, sorted."""
    return sorted(
        (int(c), int(a), *(int(x) for x in b), *(int(x) for x in d), float(ce[0]), float(ce[1]))
        for c, a, b, d, ce in zip(regions.colour, regions.area, regions.box, regions.diagonals, regions.centroid)
    )


def assert_same(found: list[tuple], expected: list[tuple]) -> None:
    assert len(found) == len(expected)
    for a, b in zip(found, expected):
        assert a[:10] == b[:10]
        assert a[10:] == pytest.approx(b[10:], abs=1e-3)


def assert_all_agree(image: np.ndarray, min_area: int = 1) -> Regions:
    height, width = image.shape
    grown = RegionFinder(width, height, min_area).find(image)
    for baseline in (RleRegionFinder, Rle8RegionFinder):  # pixel by pixel, and 8 at a time where it can
        rle = baseline(width, height, min_area).find(image)
        for name in FIELDS:  # identical arrays, in the same (raster) order
            assert np.array_equal(getattr(grown, name), getattr(rle, name)), (baseline.__name__, name)
    assert_same(rows(grown), reference(image, min_area))
    return grown


@st.composite
def classified_images(draw: st.DrawFn) -> np.ndarray:
    """Blocky random images (regions of many shapes and sizes), some with speckle noise."""
    height, width = draw(st.integers(1, 48)), draw(st.integers(1, 70))
    colours = draw(st.integers(1, NUM_COLOURS))
    gh, gw = draw(st.integers(1, height)), draw(st.integers(1, width))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    grid = rng.integers(0, colours, (gh, gw)).astype(np.uint8)
    image = cv2.resize(grid, (width, height), interpolation=cv2.INTER_NEAREST)
    if draw(st.booleans()):
        noise = rng.random(image.shape) < draw(st.floats(0.0, 0.3))
        image[noise] = rng.integers(0, NUM_COLOURS, int(noise.sum()))
    return np.ascontiguousarray(image)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(classified_images(), st.integers(1, 12))
def test_region_growing_rle_and_opencv_agree_on_random_images(image, min_area):
    assert_all_agree(image, min_area)


@pytest.fixture(scope="module")
def rendered():
    """Classified camera frames: the simulator's ground truth and the shipped colour table's output."""
    table = load_colour_table()
    with SceneRenderer(seed=3) as renderer:
        frames = list(renderer.render_all(random_scenes(8, seed=11)))
    return [f.colours for f in frames] + [table.classify(f.frame.image) for f in frames]


def test_region_growing_rle_and_opencv_agree_on_rendered_frames(rendered):
    for image in rendered:
        regions = assert_all_agree(image)
        assert len(regions.area) >= 1
        assert_all_agree(image, min_area=20)


def test_regions_come_in_raster_order_of_their_first_pixel(rendered):
    for image in rendered[:4]:
        first = {}  # region key (colour, area, box) -> raster index of its first pixel, from OpenCV's labels
        for colour in range(1, NUM_COLOURS):
            n, labels, stats, _ = cv2.connectedComponentsWithStats((image == colour).astype(np.uint8), connectivity=4)
            for k in range(1, n):
                x, y, w, h, area = (int(a) for a in stats[k])
                first[(colour, area, x, y, x + w - 1, y + h - 1)] = int(np.flatnonzero(labels.ravel() == k)[0])
        regions = find_regions(image)
        order = [first[(int(c), int(a), *(int(x) for x in b))] for c, a, b in zip(regions.colour, regions.area,
                                                                                 regions.box)]
        assert order == sorted(order) and len(order) == len(first)


def test_the_bounding_octagon_holds_every_pixel_and_touches_each_cut():
    image = np.zeros((40, 50), np.uint8)
    cv2.circle(image, (22, 19), 12, int(Colour.ORANGE), -1)
    cv2.fillPoly(image, [np.array([[3, 30], [15, 38], [3, 38]], np.int32)], int(Colour.YELLOW))
    regions = find_regions(image)
    for box, diagonals, colour in zip(regions.box, regions.diagonals, regions.colour):
        vs, us = np.nonzero(image == colour)
        s, d = us + vs, us - vs
        assert (s.min(), s.max(), d.min(), d.max()) == tuple(int(x) for x in diagonals)
        corners = octagon_vertices(box, diagonals)
        assert cv2.pointPolygonTest(corners.astype(np.float32), (float(us.mean()), float(vs.mean())), False) > 0
        # Every pixel centre lies inside (or on) the octagon.
        inside = [cv2.pointPolygonTest(corners.astype(np.float32), (float(u), float(v)), True) for u, v in zip(us, vs)]
        assert min(inside) >= -1e-6


def test_values_beyond_the_colours_make_no_region_and_bad_images_are_refused():
    image = np.full((10, 16), 200, np.uint8)
    image[2:5, 3:9] = Colour.GREEN
    regions = find_regions(image)
    assert regions.colour.tolist() == [Colour.GREEN] and regions.area.tolist() == [18]
    finder = RegionFinder(16, 10)
    with pytest.raises(ValueError, match="10 x 16 uint8"):
        finder.find(np.zeros((10, 15), np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        finder.find(np.zeros((10, 16), np.int32))
