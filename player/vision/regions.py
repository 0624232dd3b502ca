"""Finding regions (report Sec. 3.2): one-pass region growing with merge notes.

Starting from the top-left pixel, the pass goes through the image in raster order and gives every
pixel a label by the report's two rules: a pixel passes its label to the consecutive pixel on its
right and to the one below it when they have its colour, and where two labels meet in one colour
they are noted to be united. The pass applies the right-hand rule a run at a time: the pixels of a
row from a change of colour to the next one all get one label, so a label is given to a run, not to
each of its pixels. The bottom rule then connects a run with the runs of the row above it that it
touches (shares a column with) and that have its colour: it takes the label of the first of them,
and the labels of the others are noted to be united with it; a run touching none gets a new label.
After the one pass the sub-regions are combined according to the notes, and the regions filtered
by area. Only the runs of the row above are kept (no labels per pixel, no run-length code of the
image): finding the components and building the regions happen in the same pass, as the report's
grower does, where its RLE baseline (rle.RleRegionFinder) encodes the whole image first, then
connects the runs, then adds them up.

The notes are kept as a union-find forest (the smaller label is the root) while the pass runs, and
a run taking a label from above takes that label's root: the rows below then inherit the united
label, so a seam between two sub-regions does not run down the rest of the image. The statistics
are still combined after the pass.

A run's end is found 8 pixels (one 64-bit word) at a time: a word equal to the run's colour in every
byte is skipped whole, and in the word where the run ends, the first byte of another colour (the
lowest non-zero byte of the word XOR the colour in every byte) is where the next run starts. That is
what makes the pass more than twice as fast as the report's RLE baseline, which compares pixel by
pixel; rle.Rle8RegionFinder, the RLE with the whole-word skip in its encoding, shows what the one
pass alone is worth (tests/bench/vision.py measures all three).

Connectivity is 4 (the report compares a pixel with its right and bottom neighbours only); the
RLE baseline (rle.py) and the OpenCV comparison in the tests use 4 as well.

Each sub-region's statistics are gathered during the pass, run by run, so combining regions is a
merge of a few numbers per label and no second pass over the image: area, sums of u and v
(centroid), bounding box, and the extremes of u + v and u - v, which with the box give the bounding
octagon (Sec. 3.4.1).

Regions come out in raster order of their first pixel (a region's root is its smallest label, the
one given to the run holding its first pixel).
"""

from __future__ import annotations

import numba
import numpy as np
from numba.cpython.unsafe.numbers import trailing_zeros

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
# Columns of a run of the row above (int32): first and last column, colour, label.
RUN_U0, RUN_U1, RUN_COLOUR, RUN_LABEL = range(4)


@numba.njit(cache=True, nogil=True)
def _grow(
    image: np.ndarray,
    wanted: np.ndarray,
    min_area: np.ndarray,
    runs: np.ndarray,
    parent: np.ndarray,
    stats: np.ndarray,
) -> np.ndarray:  # pragma: no cover - compiled
    """The one pass, the merge and the filter; returns the raw region rows (see AREA ... COLOUR).

    The pass reads the image as 64-bit words of 8 pixels too (the width is a multiple of 8: RegionFinder
    pads). `runs[above]` holds the runs (RUN_U0 ... RUN_LABEL) of wanted colours of the row above,
    `runs[here]` those of this row.
    """
    height, width = image.shape
    words = image.view(np.uint64)  # (here: one array fewer to pass costs less per call)
    n_words = width >> 3
    count = 0  # labels given
    above, here, n_above = 0, 1, 0
    for v in range(height):
        n_here = 0
        first = 0  # the first run above that may touch this run
        u = 0
        while u < width:
            colour = image[v, u]
            start = u
            # The right-hand rule, a run at once: the run ends at the first pixel of another colour, the
            # lowest non-zero byte of a word XOR the colour in every byte (the image is little-endian),
            # after any whole words of the run's colour. (Written out here: as a function it cost more.)
            same = ONES * np.uint64(colour)
            w = u >> 3
            shift = np.uint64((u & 7) * 8)
            other = ((words[v, w] ^ same) >> shift) << shift  # non-zero bytes: other colours, from u on
            if other == 0:
                w += 1
                while w < n_words and words[v, w] == same:
                    w += 1
                if w < n_words:
                    other = words[v, w] ^ same
            u = width if other == 0 else (w << 3) + (trailing_zeros(other) >> 3)
            if wanted[colour] == 0:
                continue
            end = u - 1
            while first < n_above and runs[above, first, RUN_U1] < start:
                first += 1
            # The bottom rule: the runs above of this colour sharing a column with this one give it their
            # label; where two labels meet, the merge note (the root of both is the smaller one).
            label = -1
            k = first
            while k < n_above and runs[above, k, RUN_U0] <= end:
                if runs[above, k, RUN_COLOUR] == colour:
                    up = _find(parent, runs[above, k, RUN_LABEL])
                    if label < 0:
                        label = up
                    elif up < label:
                        parent[label] = up
                        label = up
                    elif label < up:
                        parent[up] = label
                k += 1
            if k > first:
                first = k - 1  # the last run above touching this one may touch the next one too
            if label < 0:
                label = count
                parent[count] = count
                init_stats(stats, count, colour)
                count += 1
            add_span(stats, label, start, end, v)
            runs[here, n_here, RUN_U0] = start
            runs[here, n_here, RUN_U1] = end
            runs[here, n_here, RUN_COLOUR] = colour
            runs[here, n_here, RUN_LABEL] = label
            n_here += 1
        above, here, n_above = here, above, n_here
    # Combine the sub-regions according to the notes.
    for k in range(count):
        r = _find(parent, k)
        parent[k] = r
        if r != k:
            merge_stats(stats, r, k)  # r < k: k is folded once, into its final root
    return collect(stats, parent, count, min_area)


def regions_from_rows(rows: np.ndarray) -> Regions:
    """The Regions message (time 0, frame -1) of raw region rows (AREA ... COLOUR columns)."""
    colour, area, box, centroid, diagonals = _columns(rows)
    return Regions(time=0.0, frame=-1, colour=colour, area=area, box=box, centroid=centroid, diagonals=diagonals)


@numba.njit(cache=True, nogil=True)
def _columns(
    rows: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """Regions' colour, area, box, centroid and diagonals columns of raw region rows, in one pass (a dozen
    numpy calls on a few rows cost more than their work, with the caches cold)."""
    n = rows.shape[0]
    colour, area = np.empty(n, np.uint8), np.empty(n, np.int32)
    box, diagonals = np.empty((n, 4), np.int16), np.empty((n, 4), np.int16)
    centroid = np.empty((n, 2), np.float32)
    for i in range(n):
        safe = max(rows[i, AREA], 1)
        colour[i], area[i] = rows[i, COLOUR], rows[i, AREA]
        box[i, 0], box[i, 1], box[i, 2], box[i, 3] = rows[i, U0], rows[i, V0], rows[i, U1], rows[i, V1]
        centroid[i, 0], centroid[i, 1] = rows[i, SUM_U] / safe, rows[i, SUM_V] / safe
        diagonals[i, 0], diagonals[i, 1], diagonals[i, 2], diagonals[i, 3] = (
            rows[i, S0],
            rows[i, S1],
            rows[i, D0],
            rows[i, D1],
        )
    return colour, area, box, centroid, diagonals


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
        self._padded = word_buffer(width, height)  # the pass reads rows as 64-bit words
        padded = self._padded.shape[1] if self._padded is not None else width
        self._runs = np.zeros((2, padded, 4), np.int32)  # at most one run per pixel of a row
        labels = width * height  # at most one per pixel
        self._parent = np.zeros(labels, np.int32)
        self._stats = np.zeros((labels, STATS), np.int64)

    def _raw(self, image: np.ndarray) -> np.ndarray:
        image = in_words(image, self._padded)
        return _grow(image, self._wanted, self._min_area, self._runs, self._parent, self._stats)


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
