"""Finding regions (report Sec. 3.2): one-pass region growing with merge notes.

Starting from the top-left pixel, each pixel in raster order gets a label: the label of the
pixel above if it has the same colour (the report's "consecutive pixel at the bottom" rule, seen
from below), else that of the pixel on its left if it has the same colour (the "consecutive pixel
on the right" rule), else a new one. When a pixel took the label from above and its left
neighbour has the same colour but another label, the two labels are noted to be united. After
the one pass the sub-regions are combined according to the notes, and the regions filtered by area.

The notes are kept as a union-find forest (the smaller label is the root) while the pass runs, and
a pixel taking a label from above takes that label's root: the rows below then inherit the
united label, so a seam between two sub-regions does not run down the rest of the image (with
notes kept in a list, a sloping edge leaves one sub-region per row under it, and the pass slows
with every seam). The statistics are still combined after the pass.

Where 8 pixels in a row (one 64-bit word) all have the colour of the pixel on their left, and the
8 above them all have that colour and the left pixel's label, or none has that colour, the rules
give all 8 the left label and no note; the pass then labels them at once. That is most of a
camera image, and what makes the pass about twice as fast as the report's RLE baseline, which
looks at every pixel (rle.RleRegionFinder); the labelling is the same. That lead is the shortcut's,
not the one pass's: the RLE with the same shortcut in its encoding (rle.Rle8RegionFinder), which
writes the runs and connects them in a second pass, has measured faster than this pass on camera
frames (0.8-0.85 of its time, December 2026, after the label-first test below; tests/bench/vision.py
measures all three).

Connectivity is 4 (the report compares a pixel with its right and bottom neighbours only); the
RLE baseline (rle.py) and the OpenCV comparison in the tests use 4 as well.

Each sub-region's statistics are gathered during the pass, span by span (a span is a run of
pixels of one row with the same label), so combining regions is a merge of a few numbers per
label and no second pass over the image: area, sums of u and v (centroid), bounding box, and the
extremes of u + v and u - v, which with the box give the bounding octagon (Sec. 3.4.1).

Regions come out in raster order of their first pixel (the root label is the first pixel's).
"""

from __future__ import annotations

import numba
import numpy as np

from player.vision.colours import Colour
from protocol.messages import Regions

# Columns of a raw region row (int64), shared with rle.py.
AREA, SUM_U, SUM_V, U0, V0, U1, V1, S0, S1, D0, D1, COLOUR = range(12)
STATS = 12
BIG = 1 << 30  # larger than any coordinate
PAD = 255  # pixel value of the padding columns (not a Colour: never wanted)


def wanted_colours(colours: tuple[Colour, ...] | None = None) -> np.ndarray:
    """A uint8 mask over colour values: 1 for the colours to find regions of (default: all but UNKNOWN)."""
    mask = np.zeros(256, np.uint8)
    for c in colours if colours is not None else tuple(Colour)[1:]:
        mask[int(c)] = 1
    mask[PAD] = 0
    return mask


@numba.njit(cache=True, nogil=True, inline="always")
def _find(parent: np.ndarray, x: int) -> int:  # pragma: no cover - compiled
    while parent[x] != x:
        parent[x] = parent[parent[x]]  # path halving
        x = parent[x]
    return x


@numba.njit(cache=True, nogil=True, inline="always")
def init_stats(stats: np.ndarray, k: int, colour: int) -> None:  # pragma: no cover - compiled
    """Empty statistics for label k of `colour`."""
    stats[k, AREA] = 0
    stats[k, SUM_U] = 0
    stats[k, SUM_V] = 0
    stats[k, U0] = BIG
    stats[k, V0] = BIG
    stats[k, U1] = -BIG
    stats[k, V1] = -BIG
    stats[k, S0] = BIG
    stats[k, S1] = -BIG
    stats[k, D0] = BIG
    stats[k, D1] = -BIG
    stats[k, COLOUR] = colour


@numba.njit(cache=True, nogil=True, inline="always")
def add_span(stats: np.ndarray, k: int, a: int, b: int, v: int) -> None:  # pragma: no cover - compiled
    """Add the pixels u = a..b of row v to label k's statistics."""
    n = b - a + 1
    stats[k, AREA] += n
    stats[k, SUM_U] += (a + b) * n // 2  # exact: (a + b) * n is even
    stats[k, SUM_V] += v * n
    if a < stats[k, U0]:
        stats[k, U0] = a
    if b > stats[k, U1]:
        stats[k, U1] = b
    if v < stats[k, V0]:
        stats[k, V0] = v
    if v > stats[k, V1]:
        stats[k, V1] = v
    if a + v < stats[k, S0]:
        stats[k, S0] = a + v
    if b + v > stats[k, S1]:
        stats[k, S1] = b + v
    if a - v < stats[k, D0]:
        stats[k, D0] = a - v
    if b - v > stats[k, D1]:
        stats[k, D1] = b - v


@numba.njit(cache=True, nogil=True, inline="always")
def merge_stats(stats: np.ndarray, into: int, k: int) -> None:  # pragma: no cover - compiled
    """Fold label k's statistics into label `into`'s."""
    stats[into, AREA] += stats[k, AREA]
    stats[into, SUM_U] += stats[k, SUM_U]
    stats[into, SUM_V] += stats[k, SUM_V]
    for j in (U0, V0, S0, D0):
        if stats[k, j] < stats[into, j]:
            stats[into, j] = stats[k, j]
    for j in (U1, V1, S1, D1):
        if stats[k, j] > stats[into, j]:
            stats[into, j] = stats[k, j]


@numba.njit(cache=True, nogil=True)
def collect(stats: np.ndarray, roots: np.ndarray, count: int, min_area: np.ndarray) -> np.ndarray:  # pragma: no cover
    """Rows of `stats` whose label is a root (roots[k] == k) and whose area reaches min_area[colour]."""
    keep = 0
    for k in range(count):
        if roots[k] == k and stats[k, AREA] >= min_area[stats[k, COLOUR]]:
            keep += 1
    out = np.empty((keep, STATS), np.int64)
    i = 0
    for k in range(count):
        if roots[k] == k and stats[k, AREA] >= min_area[stats[k, COLOUR]]:
            out[i] = stats[k]
            i += 1
    return out


ONES = np.uint64(0x0101010101010101)  # one in every byte of a 64-bit word
HIGHS = np.uint64(0x8080808080808080)  # the top bit of every byte


@numba.njit(cache=True, nogil=True)
def _grow(
    image: np.ndarray,
    wanted: np.ndarray,
    min_area: np.ndarray,
    rows: np.ndarray,
    word_labels: np.ndarray,
    parent: np.ndarray,
    stats: np.ndarray,
) -> np.ndarray:  # pragma: no cover - compiled
    """The one pass, the merge and the filter; returns the raw region rows (see AREA ... COLOUR).

    The pass reads the image as 64-bit words of 8 pixels too (the width is a multiple of 8: RegionFinder
    pads). `rows` holds the labels of the row above and of this row; `word_labels` the label shared
    by all 8 pixels of a word of those rows, or -1 where they differ (then `rows` has them).
    Where 8 pixels share the colour of their left neighbour, and the 8 above are either all that
    colour with the left pixel's label or none of that colour, the rules give all 8 the left label
    with no note: the pass then labels the 8 at once (the same labelling, fewer steps).
    """
    height, width = image.shape
    words = image.view(np.uint64)  # (here: one array fewer to pass costs less per call)
    n_words = width >> 3
    init_stats(stats, 0, 0)
    count = 1  # labels given; label 0 is "none" (unwanted colours)
    above, here = 0, 1  # which row of `rows` and `word_labels` is the row above and which this row
    for v in range(height):
        vu = v - 1 if v > 0 else 0  # the row above (2-D indexing: row views would cost reference counting)
        # The row's first pixel has no left neighbour: label it by the rules, then go on word by word.
        colour = np.int64(image[v, 0])
        if wanted[colour] == 0:
            label = 0
        elif v > 0 and image[vu, 0] == colour:
            label = _find(parent, word_labels[above, 0] if word_labels[above, 0] >= 0 else rows[above, 0])
        else:
            label = count
            parent[count] = count
            init_stats(stats, count, colour)
            count += 1
        rows[here, 0] = label
        span_label, span_start, left_colour = label, 0, colour
        same = ONES * np.uint64(colour)  # left_colour in every byte
        w = 0
        while True:
            # Words handled at once: all 8 pixels have the left pixel's colour, and above them either
            # all have that colour and the left pixel's label, or none has the colour (or an unwanted
            # colour, or the first row: no label to take from above).
            if span_label == 0 or v == 0:
                while w < n_words and words[v, w] == same:
                    word_labels[here, w] = span_label
                    w += 1
            else:
                # A word above labelled span_label (not 0) is all of span_label's colour, left_colour: the
                # label test is the colour test too.
                while (
                    w + 1 < n_words
                    and word_labels[above, w] == span_label
                    and word_labels[above, w + 1] == span_label
                    and words[v, w] == same
                    and words[v, w + 1] == same
                ):
                    word_labels[here, w] = span_label  # the common case, two words at a time
                    word_labels[here, w + 1] = span_label
                    w += 2
                while w < n_words and words[v, w] == same:
                    if word_labels[above, w] != span_label:
                        x = words[vu, w] ^ same  # zero bytes: pixels above of this colour
                        if ((x - ONES) & ~x & HIGHS) != 0:
                            break
                    word_labels[here, w] = span_label
                    w += 1
            if w == n_words:
                break
            u0 = w << 3
            mixed = False
            above_label = word_labels[above, w]
            for u in range(u0 + (1 if w == 0 else 0), u0 + 8):
                colour = np.int64(image[v, u])
                if colour == left_colour:
                    label = span_label  # the pixel on the left labelled this one ...
                    if label != 0 and v > 0 and image[vu, u] == colour:
                        up = above_label if above_label >= 0 else rows[above, u]  # ... and so did the one above
                        if up != label:
                            # The merge note: the two labels are one region. The notes are kept as a
                            # union-find forest (the smaller label is the root) while the pass runs, so
                            # the rows below inherit the root and the seam does not run down the image.
                            up = _find(parent, up)
                            if up < label:
                                parent[label] = up
                                label = up
                            elif label < up:
                                parent[up] = label
                elif wanted[colour] == 0:
                    label = 0
                elif v > 0 and image[vu, u] == colour:
                    label = _find(parent, above_label if above_label >= 0 else rows[above, u])  # from above
                else:
                    label = count
                    parent[count] = count
                    init_stats(stats, count, colour)
                    count += 1
                rows[here, u] = label
                if label != span_label:
                    if span_label != 0:
                        add_span(stats, span_label, span_start, u - 1, v)
                    span_label, span_start = label, u
                    mixed = mixed or u > u0
                left_colour = colour
            word_labels[here, w] = -1 if mixed else span_label
            same = ONES * np.uint64(left_colour)
            w += 1
        if span_label != 0:
            add_span(stats, span_label, span_start, width - 1, v)
        above, here = here, above
    # Combine the sub-regions according to the notes.
    for k in range(1, count):
        r = _find(parent, k)
        parent[k] = r
        if r != k:
            merge_stats(stats, r, k)  # r < k: k is folded once, into its final root
    parent[0] = -1
    return collect(stats, parent, count, min_area)


def regions_from_rows(rows: np.ndarray) -> Regions:
    """The Regions message (time 0, frame -1) of raw region rows (AREA ... COLOUR columns)."""
    area = rows[:, AREA]
    safe = np.maximum(area, 1)
    centroid = np.stack([rows[:, SUM_U] / safe, rows[:, SUM_V] / safe], axis=1).astype(np.float32)
    return Regions(
        time=0.0,
        frame=-1,
        colour=rows[:, COLOUR].astype(np.uint8),
        area=area.astype(np.int32),
        box=rows[:, [U0, V0, U1, V1]].astype(np.int16),
        centroid=centroid.reshape(-1, 2),
        diagonals=rows[:, [S0, S1, D0, D1]].astype(np.int16),
    )


def min_area_table(min_area: int | dict[Colour, int]) -> np.ndarray:
    """Per colour value, the smallest area (pixels) a region must have to be kept."""
    table = np.ones(256, np.int64)
    if isinstance(min_area, dict):
        for colour, area in min_area.items():
            table[int(colour)] = area
    else:
        table[:] = min_area
    return table


class Finder:
    """What the region finders share: the image size, the colours wanted and the area filter.

    A finder allocates its work arrays once (`_allocate`) and labels each classified image with them
    (`_raw`); regions.RegionFinder grows regions in one pass, rle.RleRegionFinder and rle.Rle8RegionFinder are
    the RLE baselines.
    """

    def __init__(
        self,
        width: int,
        height: int,
        min_area: int | dict[Colour, int] = 1,
        colours: tuple[Colour, ...] | None = None,
    ) -> None:
        """`min_area`: pixels, one for all colours or per colour (others 1); `colours`: those to find (all known)."""
        self.shape = (height, width)
        self._wanted = wanted_colours(colours)
        self._min_area = min_area_table(min_area)
        self._allocate(width, height)

    def _allocate(self, width: int, height: int) -> None:
        """Allocate the work arrays for images of this size."""
        raise NotImplementedError

    def _raw(self, image: np.ndarray) -> np.ndarray:
        """The raw region rows of a checked, contiguous classified image."""
        raise NotImplementedError

    def raw(self, classified: np.ndarray) -> np.ndarray:
        """The raw region rows (int64, N x 12; see AREA ... COLOUR) of a classified image."""
        return self._raw(check_classified(classified, self.shape))

    def find(self, classified: np.ndarray) -> Regions:
        """The regions of a classified image (uint8 Colour values, H x W)."""
        return regions_from_rows(self.raw(classified))


class RegionFinder(Finder):
    """Finds the regions of classified images of one size by one-pass region growing, reusing its work arrays."""

    def _allocate(self, width: int, height: int) -> None:
        labels = width * height + 1
        self._padded = word_buffer(width, height)  # the pass reads rows as 64-bit words
        padded = self._padded.shape[1] if self._padded is not None else width
        self._rows = np.zeros((2, padded), np.int32)
        self._word_labels = np.zeros((2, padded // 8), np.int32)
        self._parent = np.zeros(labels, np.int32)
        self._stats = np.zeros((labels, STATS), np.int64)

    def _raw(self, image: np.ndarray) -> np.ndarray:
        image = in_words(image, self._padded)
        return _grow(
            image,
            self._wanted,
            self._min_area,
            self._rows,
            self._word_labels,
            self._parent,
            self._stats,
        )


def word_buffer(width: int, height: int) -> np.ndarray | None:
    """For a width that is not a multiple of 8, a height x (width rounded up to 8) buffer of PAD; else None.

    A pass that reads rows as 64-bit words of 8 pixels copies such images into it (`in_words`); PAD is a
    value no region is wanted of.
    """
    padded = -(-width // 8) * 8
    return np.full((height, padded), PAD, np.uint8) if padded != width else None


def in_words(image: np.ndarray, buffer: np.ndarray | None) -> np.ndarray:
    """`image`, or a copy of it in `buffer` (word_buffer's) padded to whole 64-bit words."""
    if buffer is None:
        return image
    buffer[:, : image.shape[1]] = image
    return buffer


def find_regions(classified: np.ndarray, min_area: int | dict[Colour, int] = 1) -> Regions:
    """The regions of one classified image (a RegionFinder for repeated use avoids re-allocating)."""
    height, width = np.shape(classified)[:2]
    return RegionFinder(width, height, min_area).find(classified)


def check_classified(classified: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    if not isinstance(classified, np.ndarray) or classified.dtype != np.uint8 or classified.shape != shape:
        got = f"{getattr(classified, 'shape', None)} {getattr(classified, 'dtype', type(classified).__name__)}"
        raise ValueError(f"regions: expected a {shape[0]} x {shape[1]} uint8 classified image, got {got}")
    return np.ascontiguousarray(classified)  # values beyond the Colours are simply not wanted


def octagon_vertices(box: np.ndarray, diagonals: np.ndarray) -> np.ndarray:
    """The 8 corners (8 x 2, image u, v, clockwise from the top edge's left end) of a bounding octagon.

    The octagon is the intersection of the box u0 <= u <= u1, v0 <= v <= v1 with the bands
    s0 <= u + v <= s1 and d0 <= u - v <= d1 (some corners coincide when a cut is inactive).
    """
    return octagons(np.reshape(box, (1, 4)), np.reshape(diagonals, (1, 4)))[0]


def octagons(box: np.ndarray, diagonals: np.ndarray) -> np.ndarray:
    """octagon_vertices of N regions at once: N x 8 x 2 from boxes and diagonals (N x 4 each, Regions' columns)."""
    return _octagons(np.asarray(box, np.float64), np.asarray(diagonals, np.float64))


@numba.njit(cache=True, nogil=True)
def _octagons(box: np.ndarray, diagonals: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    out = np.empty((box.shape[0], 8, 2))
    for i in range(box.shape[0]):
        u0, v0, u1, v1 = box[i, 0], box[i, 1], box[i, 2], box[i, 3]
        s0, s1, d0, d1 = diagonals[i, 0], diagonals[i, 1], diagonals[i, 2], diagonals[i, 3]
        c = out[i]
        c[0, 0], c[0, 1] = max(u0, s0 - v0), v0  # top edge, left end (cut by u + v >= s0)
        c[1, 0], c[1, 1] = min(u1, d1 + v0), v0  # top edge, right end (u - v <= d1)
        c[2, 0], c[2, 1] = u1, max(v0, u1 - d1)  # right edge
        c[3, 0], c[3, 1] = u1, min(v1, s1 - u1)  # (u + v <= s1)
        c[4, 0], c[4, 1] = min(u1, s1 - v1), v1  # bottom edge, right end
        c[5, 0], c[5, 1] = max(u0, d0 + v1), v1  # bottom edge, left end (u - v >= d0)
        c[6, 0], c[6, 1] = u0, min(v1, u0 - d0)  # left edge
        c[7, 0], c[7, 1] = u0, max(v0, s0 - u0)
    return out
