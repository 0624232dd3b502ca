"""The GRNN colour classifier (Specht 1991; report Sec. 3.1), evaluated into a ColourTable.

Training samples are (Y, U, V, radius) -> Colour. Specht's general regression neural network has
one pattern unit per sample, a Gaussian kernel of the scaled distance between the input x and the
sample x_i; a summation unit per class adds the kernels of that class's samples; the output is
the class of the largest sum. This is the Nadaraya-Watson estimate of the class probabilities

    P(c | x) = S_c(x) / sum_k S_k(x),   S_c(x) = sum_{i in c} K(x, x_i),
    K(x, x_i) = prod_d k((x_d - x_i,d) / sigma_d),   k(t) = exp(-t^2 / 2) for |t| <= cutoff, else 0,

whose argmax is the argmax of S_c. Per-dimension scaling: each input is divided by its own
smoothing sigma before the distance is taken: sigma_y, sigma_u, sigma_v in channel levels
(0..255) and sigma_radius in units of the normalised radius (0 centre .. 1 corner; see
colour_table). With cutoff = inf the kernel is Specht's Gaussian exp(-|D|^2 / 2) exactly; a finite
cutoff truncates each 1-D factor at `cutoff` sigmas (weights below exp(-cutoff^2 / 2)), which is
what makes evaluating the whole input space cheap. Where the total weight sum_k S_k(x) is below
`min_weight` (no sample near: colours never seen) the cell is UNKNOWN.

Evaluation over the table's 16 x 64 x 64 x R cell centres: the kernel is a product of 1-D
factors, so each sample's factors along each axis are computed once (a sample touches a box of
cells, about 2 * cutoff * sigma / step wide per axis); the cells are then visited per (Y, U)
block in parallel (numba prange, blocks shuffled for an even load), each block adding the
samples whose Y and U boxes contain it. No cell is written by two threads.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from pathlib import Path

import numba
import numpy as np

from player.vision.colour_table import (
    RADIUS_LEVELS,
    U_LEVELS,
    V_LEVELS,
    Y_LEVELS,
    ColourTable,
    cell_centres,
    pixel_radius,
)
from player.vision.colours import NUM_COLOURS, Colour

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 reads TOML with tomli when it is installed
    import tomli as tomllib

CONFIG_PATH = Path(__file__).resolve().parent.parent / "config" / "grnn.toml"

Progress = Callable[[float], None]  # called with the fraction done, 0..1


class GrnnConfigError(ValueError):
    """A GRNN parameter (or its file) is bad; the message names the file and key."""


@dataclass(frozen=True)
class GrnnParams:
    """Smoothing of the GRNN's kernels, per input dimension, and how cells far from every sample are treated."""

    sigma_y: float = 10.0  # channel levels (0..255)
    sigma_u: float = 3.0  # channel levels
    sigma_v: float = 3.0  # channel levels
    sigma_radius: float = 0.15  # normalised radius (0 centre .. 1 corner)
    cutoff: float = 3.0  # sigmas; each kernel factor is 0 beyond it (inf: untruncated Gaussian)
    min_weight: float = 0.01  # total kernel weight below which a cell is UNKNOWN (one sample at the centre is 1)

    _RANGES = {
        "sigma_y": (0.5, 128.0),
        "sigma_u": (0.5, 128.0),
        "sigma_v": (0.5, 128.0),
        "sigma_radius": (0.01, 10.0),
        "cutoff": (1.0, math.inf),
        "min_weight": (0.0, 1e6),
    }

    def __post_init__(self) -> None:
        for f in fields(self):
            _check_range(f.name, getattr(self, f.name), *self._RANGES[f.name], where="GrnnParams")

    @property
    def sigmas(self) -> np.ndarray:
        """(sigma_y, sigma_u, sigma_v, sigma_radius) as float64."""
        return np.array([self.sigma_y, self.sigma_u, self.sigma_v, self.sigma_radius])

    @classmethod
    def load(cls, path: str | Path = CONFIG_PATH) -> GrnnParams:
        """The parameters in a TOML file with a [grnn] table; every error names the file and key."""
        path = Path(path)
        try:
            with path.open("rb") as fh:
                doc = tomllib.load(fh)
        except OSError as exc:
            raise GrnnConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise GrnnConfigError(f"{path}: not valid TOML: {exc}") from None
        section = doc.get("grnn")
        if not isinstance(section, dict):
            raise GrnnConfigError(f"{path}: missing [grnn] table")
        known = {f.name for f in fields(cls)}
        for key in section:
            if key not in known:
                raise GrnnConfigError(f"{path}: grnn.{key}: unknown key; keys: {', '.join(sorted(known))}")
        values = {}
        for key, value in section.items():
            _check_range(key, value, *cls._RANGES[key], where=f"{path}: grnn")
            values[key] = float(value)
        return cls(**values)


def _check_range(name: str, value: object, lo: float, hi: float, where: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        raise GrnnConfigError(f"{where}.{name}: must be a number, got {value!r}")
    if not lo <= value <= hi:
        raise GrnnConfigError(f"{where}.{name}: must be in {lo:g}..{hi:g}, got {value:g}")


# --- samples ------------------------------------------------------------------------


@dataclass(frozen=True)
class ColourSamples:
    """Training samples: pixel YUV (N x 3 uint8), normalised radius (N float32, 0..1) and Colour (N uint8)."""

    yuv: np.ndarray
    radius: np.ndarray
    colour: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.yuv)
        if self.yuv.dtype != np.uint8 or self.yuv.shape != (n, 3):
            raise ValueError(f"ColourSamples.yuv: expected N x 3 uint8, got {self.yuv.shape} {self.yuv.dtype}")
        if self.radius.shape != (n,) or self.radius.dtype != np.float32:
            raise ValueError(f"ColourSamples.radius: expected {n} float32 values, got {self.radius.shape}")
        if self.colour.shape != (n,) or self.colour.dtype != np.uint8:
            raise ValueError(f"ColourSamples.colour: expected {n} uint8 values, got {self.colour.shape}")
        if n and (float(self.radius.min()) < 0.0 or float(self.radius.max()) > 1.0):
            raise ValueError("ColourSamples.radius: values must be in 0..1")
        if n and int(self.colour.max()) >= NUM_COLOURS:
            raise ValueError(f"ColourSamples.colour: {int(self.colour.max())} is not a Colour")

    def __len__(self) -> int:
        return len(self.colour)

    @classmethod
    def empty(cls) -> ColourSamples:
        return cls(np.zeros((0, 3), np.uint8), np.zeros(0, np.float32), np.zeros(0, np.uint8))

    @classmethod
    def from_image(cls, yuv: np.ndarray, colours: np.ndarray, keep: np.ndarray | None = None) -> ColourSamples:
        """Every pixel of an H x W x 3 YUV image with its Colour (H x W uint8), where `keep` (H x W bool) is true."""
        if yuv.ndim != 3 or yuv.shape[2] != 3 or yuv.dtype != np.uint8:
            raise ValueError(f"expected an H x W x 3 uint8 YUV image, got {yuv.shape} {yuv.dtype}")
        if colours.shape != yuv.shape[:2]:
            raise ValueError(f"colour image is {colours.shape[1]} x {colours.shape[0]}, image is "
                             f"{yuv.shape[1]} x {yuv.shape[0]} (width x height): they must match")
        radius = pixel_radius(yuv.shape[1], yuv.shape[0])
        mask = np.ones(colours.shape, bool) if keep is None else keep
        return cls(
            np.ascontiguousarray(yuv[mask]), np.minimum(radius[mask], np.float32(1.0)), colours[mask].astype(np.uint8)
        )

    @classmethod
    def concat(cls, parts: Sequence[ColourSamples]) -> ColourSamples:
        """All samples of `parts`, in order."""
        if not parts:
            return cls.empty()
        return cls(
            np.concatenate([p.yuv for p in parts]),
            np.concatenate([p.radius for p in parts]),
            np.concatenate([p.colour for p in parts]),
        )

    def counts(self) -> np.ndarray:
        """Samples per Colour value (int64, NUM_COLOURS)."""
        return np.bincount(self.colour, minlength=NUM_COLOURS)

    def subset(self, index: np.ndarray) -> ColourSamples:
        return ColourSamples(self.yuv[index], self.radius[index], self.colour[index])

    def balanced(self, n: int, rng: np.random.Generator) -> ColourSamples:
        """At most `n` samples, as evenly spread over the classes present as their counts allow.

        A class with fewer samples than its share gives all of them and the rest is shared among
        the others (the field's green would otherwise crowd out the ball's orange).
        """
        counts = self.counts()
        take = np.zeros(NUM_COLOURS, np.int64)
        remaining, open_classes = n, [c for c in range(NUM_COLOURS) if counts[c] > 0]
        while remaining > 0 and open_classes:
            share = max(remaining // len(open_classes), 1)
            for c in list(open_classes):
                extra = min(share, counts[c] - take[c], remaining)
                take[c] += extra
                remaining -= extra
                if take[c] >= counts[c]:
                    open_classes.remove(c)
                if remaining == 0:
                    break
        index = np.concatenate(
            [rng.choice(np.flatnonzero(self.colour == c), take[c], replace=False) for c in range(NUM_COLOURS)]
        ).astype(np.int64)
        return self.subset(np.sort(index))


# --- the network, evaluated over the table's cells ---------------------------------------


def _axis_factors(values: np.ndarray, centres: np.ndarray, sigma: float, cutoff: float) -> tuple[np.ndarray, ...]:
    """Per sample, the kernel factor at each cell centre of one axis (N x cells float32) and the box of
    cells where it is non-zero, as [lo, hi) (int32 each)."""
    t = (centres[None, :] - values[:, None].astype(np.float64)) / sigma
    factor = np.where(np.abs(t) <= cutoff, np.exp(-0.5 * t * t), 0.0).astype(np.float32)
    nonzero = factor > 0
    any_nonzero = nonzero.any(axis=1)
    lo = np.where(any_nonzero, nonzero.argmax(axis=1), 0).astype(np.int32)
    hi = np.where(any_nonzero, centres.size - nonzero[:, ::-1].argmax(axis=1), 0).astype(np.int32)
    return factor, lo, hi


@numba.njit(parallel=True, cache=True)
def _scores_kernel(  # pragma: no cover - compiled
    blocks: np.ndarray,
    wy: np.ndarray, y_lo: np.ndarray, y_hi: np.ndarray,
    wu: np.ndarray, u_lo: np.ndarray, u_hi: np.ndarray,
    wv: np.ndarray, v_lo: np.ndarray, v_hi: np.ndarray,
    wr: np.ndarray, r_lo: np.ndarray, r_hi: np.ndarray,
    colour: np.ndarray, members: np.ndarray, member_start: np.ndarray,
    scores: np.ndarray,
) -> None:
    """scores[y, u, v, r, c] += the kernels of class-c samples, for every (y, u) block in `blocks`."""
    n_u = scores.shape[1]
    for k in numba.prange(blocks.size):
        y = blocks[k] // n_u
        u = blocks[k] % n_u
        for m in range(member_start[y], member_start[y + 1]):  # samples whose Y box holds y
            s = members[m]
            if u < u_lo[s] or u >= u_hi[s]:
                continue
            w_yu = wy[s, y] * wu[s, u]
            c = colour[s]
            for v in range(v_lo[s], v_hi[s]):
                w_yuv = w_yu * wv[s, v]
                for r in range(r_lo[s], r_hi[s]):
                    scores[y, u, v, r, c] += w_yuv * wr[s, r]


@numba.njit(parallel=True, cache=True)
def _decide_kernel(scores: np.ndarray, min_weight: float, unknown: int, cells: np.ndarray) -> None:  # pragma: no cover
    """cells[r, y, u, v] = argmax_c scores[y, u, v, r, c], or `unknown` where the sum is below min_weight."""
    n_y, n_u, n_v, n_r, n_c = scores.shape
    for y in numba.prange(n_y):
        for u in range(n_u):
            for v in range(n_v):
                for r in range(n_r):
                    best, best_c, total = -1.0, unknown, 0.0
                    for c in range(n_c):
                        s = scores[y, u, v, r, c]
                        total += s
                        if s > best:
                            best, best_c = s, c
                    cells[r, y, u, v] = best_c if total >= min_weight and total > 0.0 else unknown


def class_scores(
    samples: ColourSamples,
    params: GrnnParams = GrnnParams(),
    radius_levels: int = RADIUS_LEVELS,
    progress: Progress | None = None,
) -> np.ndarray:
    """The summation units S_c at every cell centre: float32 (16, 64, 64, radius_levels, NUM_COLOURS).

    With radius_levels = 1 the radius is not an input (its factor is 1 for every sample).
    """
    if radius_levels < 1:
        raise ValueError(f"radius_levels must be >= 1, got {radius_levels}")
    centres = cell_centres(radius_levels)
    cutoff = params.cutoff
    axes = [
        _axis_factors(samples.yuv[:, 0], centres[0], params.sigma_y, cutoff),
        _axis_factors(samples.yuv[:, 1], centres[1], params.sigma_u, cutoff),
        _axis_factors(samples.yuv[:, 2], centres[2], params.sigma_v, cutoff),
    ]
    n = len(samples)
    if radius_levels == 1:
        axes.append((np.ones((n, 1), np.float32), np.zeros(n, np.int32), np.ones(n, np.int32)))
    else:
        axes.append(_axis_factors(samples.radius, centres[3], params.sigma_radius, cutoff))
    (wy, y_lo, y_hi) = axes[0]
    # Bucket the samples by the Y levels their boxes cover (CSR: members[member_start[y]:member_start[y + 1]]).
    covers = (np.arange(Y_LEVELS)[:, None] >= y_lo[None, :]) & (np.arange(Y_LEVELS)[:, None] < y_hi[None, :])
    member_start = np.concatenate([[0], np.cumsum(covers.sum(axis=1))]).astype(np.int64)
    members = np.nonzero(covers)[1].astype(np.int64)
    scores = np.zeros((Y_LEVELS, U_LEVELS, V_LEVELS, radius_levels, NUM_COLOURS), np.float32)
    # Shuffled (Y, U) blocks: numba splits a prange into equal chunks per thread, and the samples
    # crowd a few colours; shuffling gives each thread a like share of the busy blocks.
    blocks = np.random.default_rng(0).permutation(Y_LEVELS * U_LEVELS).astype(np.int64)
    chunks = np.array_split(blocks, 16) if progress is not None else [blocks]
    flat = [a for axis in axes for a in axis]
    for i, chunk in enumerate(chunks):
        _scores_kernel(chunk, *flat, samples.colour, members, member_start, scores)
        if progress is not None:
            progress((i + 1) / len(chunks))
    return scores


def decide(scores: np.ndarray, min_weight: float) -> np.ndarray:
    """The table cells (radius_levels, 16, 64, 64) uint8 from class scores (see class_scores)."""
    n_y, n_u, n_v, n_r, _ = scores.shape
    cells = np.empty((n_r, n_y, n_u, n_v), np.uint8)
    _decide_kernel(scores, float(min_weight), int(Colour.UNKNOWN), cells)
    return cells


def train_table(
    samples: ColourSamples,
    params: GrnnParams = GrnnParams(),
    radius_levels: int = RADIUS_LEVELS,
    progress: Progress | None = None,
) -> ColourTable:
    """Train the GRNN on `samples` and evaluate it over the whole input space into a ColourTable."""
    if len(samples) == 0:
        raise ValueError("train_table: no training samples")
    scores = class_scores(samples, params, radius_levels, progress)
    return ColourTable(decide(scores, params.min_weight))
