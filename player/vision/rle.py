"""The RLE baselines of report Sec. 3.2 (CMVision style): run-length encode, connect runs, build regions.

1. Each row is encoded as runs of one colour (unwanted colours, e.g. UNKNOWN, make no runs).
2. Runs of consecutive rows that share a column (4-connectivity, as regions.py) and a colour are
   united (union-find over run indices; the smaller index is the root, so a region's root is the
   run holding its first pixel in raster order).
3. Each run's pixels are added to its root's statistics; roots big enough are the regions.

Two finders: RleRegionFinder, the report's baseline, compares pixel by pixel while encoding;
Rle8RegionFinder encodes with the shortcut of our region growing (regions.py): where a run reaches
a whole 64-bit word of 8 pixels all of its colour, it takes the 8 at once. Steps 2 and 3 are the same.
Both give the same regions, in the same order, as the one-pass region growing of regions.py, which
the report found about two times faster than RLE (tests/bench/vision.py measures all three).
"""

from __future__ import annotations

import numba
import numpy as np

from player.vision.regions import ONES, STATS, Finder, add_span, collect, in_words, init_stats, word_buffer


@numba.njit(cache=True, nogil=True, inline="always")
def _put_run(runs: np.ndarray, n: int, colour: int, u0: int, u1: int, v: int) -> None:  # pragma: no cover
    """Write run n: (colour, first column, last column, row)."""
    runs[n, 0] = colour
    runs[n, 1] = u0
    runs[n, 2] = u1
    runs[n, 3] = v


@numba.njit(cache=True, nogil=True)
def _encode(image: np.ndarray, wanted: np.ndarray, runs: np.ndarray, row_start: np.ndarray) -> int:  # pragma: no cover
    """Runs (colour, u0, u1, v) of every row; row_start[v] is row v's first run; returns the number of runs."""
    height, width = image.shape
    n = 0
    for v in range(height):
        row_start[v] = n
        u = 0
        while u < width:
            colour = image[v, u]
            start = u
            u += 1
            while u < width and image[v, u] == colour:
                u += 1
            if wanted[colour]:
                _put_run(runs, n, colour, start, u - 1, v)
                n += 1
    row_start[height] = n
    return n


@numba.njit(cache=True, nogil=True)
def _encode8(
    image: np.ndarray, words: np.ndarray, wanted: np.ndarray, runs: np.ndarray, row_start: np.ndarray
) -> int:  # pragma: no cover - compiled
    """As _encode, taking 8 pixels at a time where a run covers a whole word (`words`: the image as uint64)."""
    height, width = image.shape
    n = 0
    for v in range(height):
        row_start[v] = n
        u = 0
        while u < width:
            colour = image[v, u]
            same = ONES * np.uint64(colour)  # the run's colour in every byte
            start = u
            u += 1
            while u < width:
                if (u & 7) == 0 and words[v, u >> 3] == same:
                    u += 8  # a whole word of the run's colour
                elif image[v, u] == colour:
                    u += 1
                else:
                    break
            if wanted[colour]:
                _put_run(runs, n, colour, start, u - 1, v)
                n += 1
    row_start[height] = n
    return n


@numba.njit(cache=True, nogil=True)
def _root(parent: np.ndarray, x: int) -> int:  # pragma: no cover - compiled
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


@numba.njit(cache=True, nogil=True)
def _connect(
    runs: np.ndarray, row_start: np.ndarray, height: int, parent: np.ndarray, n: int
) -> None:  # pragma: no cover
    """Unite overlapping same-colour runs of consecutive rows."""
    for i in range(n):
        parent[i] = i
    for v in range(1, height):
        i, i_end = row_start[v - 1], row_start[v]  # runs of the row above
        j, j_end = row_start[v], row_start[v + 1]  # runs of this row
        while i < i_end and j < j_end:
            if runs[i, 2] < runs[j, 1]:
                i += 1  # the run above ends before this one starts
                continue
            if runs[j, 2] < runs[i, 1]:
                j += 1
                continue
            if runs[i, 0] == runs[j, 0]:  # overlapping columns, same colour
                a, b = _root(parent, i), _root(parent, j)
                if a < b:
                    parent[b] = a
                elif b < a:
                    parent[a] = b
            if runs[i, 2] < runs[j, 2]:  # advance whichever ends first
                i += 1
            else:
                j += 1


@numba.njit(cache=True, nogil=True)
def _build(
    runs: np.ndarray, n: int, parent: np.ndarray, stats: np.ndarray, min_area: np.ndarray
) -> np.ndarray:  # pragma: no cover - compiled
    """Each run's pixels added to its root's statistics (a root is its region's first run), filtered by area."""
    for k in range(n):
        r = _root(parent, k)
        parent[k] = r
        if r == k:
            init_stats(stats, k, runs[k, 0])
        add_span(stats, r, runs[k, 1], runs[k, 2], runs[k, 3])
    return collect(stats, parent, n, min_area)


@numba.njit(cache=True, nogil=True)
def _rle_regions(
    image: np.ndarray,
    wanted: np.ndarray,
    min_area: np.ndarray,
    runs: np.ndarray,
    row_start: np.ndarray,
    parent: np.ndarray,
    stats: np.ndarray,
) -> np.ndarray:  # pragma: no cover - compiled
    n = _encode(image, wanted, runs, row_start)
    _connect(runs, row_start, image.shape[0], parent, n)
    return _build(runs, n, parent, stats, min_area)


@numba.njit(cache=True, nogil=True)
def _rle8_regions(
    image: np.ndarray,
    words: np.ndarray,
    wanted: np.ndarray,
    min_area: np.ndarray,
    runs: np.ndarray,
    row_start: np.ndarray,
    parent: np.ndarray,
    stats: np.ndarray,
) -> np.ndarray:  # pragma: no cover - compiled
    n = _encode8(image, words, wanted, runs, row_start)
    _connect(runs, row_start, image.shape[0], parent, n)
    return _build(runs, n, parent, stats, min_area)


class RleRegionFinder(Finder):
    """The RLE + union-find region finder, with the interface of regions.RegionFinder."""

    def _allocate(self, width: int, height: int) -> None:
        most = width * height
        self._runs = np.zeros((most, 4), np.int32)
        self._row_start = np.zeros(height + 1, np.int32)
        self._parent = np.zeros(most, np.int32)
        self._stats = np.zeros((most, STATS), np.int64)

    def _raw(self, image: np.ndarray) -> np.ndarray:
        return _rle_regions(image, self._wanted, self._min_area, self._runs, self._row_start, self._parent, self._stats)


class Rle8RegionFinder(RleRegionFinder):
    """The RLE + union-find region finder encoding 8 pixels at a time where it can (regions.py's shortcut)."""

    def _allocate(self, width: int, height: int) -> None:
        super()._allocate(width, height)
        self._padded = word_buffer(width, height)  # the encoding reads rows as 64-bit words

    def _raw(self, image: np.ndarray) -> np.ndarray:
        image = in_words(image, self._padded)
        return _rle8_regions(
            image,
            image.view(np.uint64),
            self._wanted,
            self._min_area,
            self._runs,
            self._row_start,
            self._parent,
            self._stats,
        )
