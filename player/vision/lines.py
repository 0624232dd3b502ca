"""Line perception (report Sec. 3.3): field lines from white pixels next to green, by a Hough transform.

1. Edge points: each 2 x 2 block of the image holding a white and a green pixel whose Roberts
   cross response on Y is strong enough; the point is the block's centre, its gradient direction
   the line's normal.
2. Hough voting over (theta, rho), theta in [0, pi), rho signed from the image centre. Each point
   votes for the angles within `vote_window` of its gradient direction (our choice: the Roberts
   cross gives a direction, and voting for all angles only adds noise and time).
3. A cell is a line if its votes reach `min_votes`, the sum over it and its 8 neighbours reaches
   `min_neighbourhood_votes`, and it is a local maximum.
4. Its angle and distance are refined to the vote-weighted mean over the 3 x 3 neighbourhood.
5. The points near the refined line give the segment (the longest run without gaps).
6. The edge is a border of the (thick) white line: following the normal at intervals across the
   white pixels gives the shift to the line's centre.
7-8. The segment's ends are projected through the camera pose (head pan, tilt, nod and the body's
   pitch: the "rotation by the camera pose") onto the ground, in the robot frame.
9. Copies of the same line (the two borders of one line, say) are removed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from player.config_file import check, integer, number
from player.vision.camera_geometry import CX, CY, CameraPose
from player.vision.colours import Colour
from protocol import field
from protocol.messages import LinePercept

WHITE, GREEN = int(Colour.WHITE), int(Colour.GREEN)


@dataclass(frozen=True)
class LineConfig:
    """Parameters of line perception (player/config/vision.toml, table [lines])."""

    edge_threshold: int = integer(40, 1, 1020, "Y levels")  # |Roberts cross| sum of an edge point
    theta_bins: int = integer(90, 8, 720, "cells")  # Hough angle cells over [0, pi)
    rho_step: float = number(2.0, 0.5, 16.0, "px")  # Hough distance cell
    vote_window: float = number(0.5236, 0.0, math.pi / 2, "rad")  # 30 deg: angles voted for around the gradient
    min_votes: int = integer(25, 1, 10000, "votes")  # of a line's cell (the first threshold)
    min_neighbourhood_votes: int = integer(60, 1, 100000, "votes")  # of the cell and its 8 neighbours (the second)
    max_lines: int = integer(12, 1, 64, "lines")  # Hough peaks examined per image, strongest first
    point_tolerance: float = number(1.5, 0.1, 10.0, "px")  # distance of an edge point from the line to be on it
    max_gap: float = number(8.0, 1.0, 100.0, "px")  # gap between edge points that ends a segment
    min_length: float = number(20.0, 1.0, 300.0, "px")  # shortest segment kept
    min_density: float = number(0.5, 0.0, 10.0, "points/px")  # edge points per px of segment, at least
    centre_samples: int = integer(12, 1, 64, "samples")  # places along the segment where the normal is followed
    max_width: int = integer(24, 1, 200, "px")  # farthest the normal is followed across white
    width_factor: float = number(3.0, 1.0, 100.0, "1")  # wider than this times a field line's width there: not one
    max_distance: float = number(4.0, 0.1, 20.0, "m")  # farthest a line end is projected on the ground
    min_ground_length: float = number(0.15, 0.0, 10.0, "m")  # shortest line kept, on the ground
    duplicate_angle: float = number(0.1396, 0.0, math.pi / 2, "rad")  # 8 deg: lines closer in direction ...
    duplicate_distance: float = number(0.08, 0.0, 2.0, "m")  # ... and in offset than these are the same line

    def __post_init__(self) -> None:
        check(self)


ONES = np.uint64(0x0101010101010101)  # one in every byte of a 64-bit word
LOW_BYTE = np.uint64(0xFF)


def edge_points(yuv: np.ndarray, classified: np.ndarray, threshold: int, out: np.ndarray) -> int:
    """White-next-to-green 2 x 2 blocks with a strong Roberts cross on Y: rows (u, v, gradient angle) in `out`.

    Returns the number of points written. The gradient angle is in [0, pi) (the normal's direction).
    """
    # 8 one-byte pixels a word (the camera's 208 columns are); a wider type (int64: one pixel a word) goes by pixel
    if classified.itemsize == 1 and classified.flags.c_contiguous and classified.shape[1] % 8 == 0:
        return _edge_points(yuv, classified, classified.view(np.uint64), threshold, out)
    return _edge_points(yuv, classified, np.zeros((0, 0), np.uint64), threshold, out)


@numba.njit(cache=True, nogil=True)
def _edge_points(
    yuv: np.ndarray, classified: np.ndarray, words: np.ndarray, threshold: int, out: np.ndarray
) -> int:  # pragma: no cover - compiled
    """`edge_points`, with `words` the classified image as 64-bit words of 8 pixels (or empty: pixel by pixel).

    Where 8 pixels of a row and the 8 below them are all one colour, the blocks starting at the first 7 of
    them are skipped at once (the common case: most of an image is carpet); the 8th block reaches into the
    next word and is looked at as usual. The points come out as the pixel by pixel scan gives them.
    """
    height, width = classified.shape
    by_words = words.shape[0] == height
    n = 0
    for v in range(height - 1):
        u = 0
        while u < width - 1:
            if by_words and (u & 7) == 0:
                word = words[v, u >> 3]
                if word == words[v + 1, u >> 3] and word == ONES * (word & LOW_BYTE):
                    u += 7
                    continue
            x = u  # the block's left column
            u += 1
            a, b = classified[v, x], classified[v, x + 1]
            c, d = classified[v + 1, x], classified[v + 1, x + 1]
            if a == b and b == c and c == d:
                continue  # the common case: one colour
            white = a == WHITE or b == WHITE or c == WHITE or d == WHITE
            green = a == GREEN or b == GREEN or c == GREEN or d == GREEN
            if not (white and green):
                continue
            g1 = np.int32(yuv[v, x, 0]) - np.int32(yuv[v + 1, x + 1, 0])  # Roberts cross, the two diagonals
            g2 = np.int32(yuv[v, x + 1, 0]) - np.int32(yuv[v + 1, x, 0])
            if abs(g1) + abs(g2) < threshold or n >= out.shape[0]:
                continue
            du = 0.5 * (g2 - g1)  # dY/du
            dv = -0.5 * (g1 + g2)  # dY/dv
            angle = math.atan2(dv, du)
            if angle < 0.0:
                angle += math.pi
            if angle >= math.pi:
                angle -= math.pi
            out[n, 0] = x + 0.5
            out[n, 1] = v + 0.5
            out[n, 2] = angle
            n += 1
    return n


@numba.njit(cache=True, nogil=True)
def hough(
    points: np.ndarray, n: int, cos_t: np.ndarray, sin_t: np.ndarray, rho_step: float, window: int, acc: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Vote each point for the angle cells within `window` cells of its gradient angle (acc is zeroed first)."""
    acc[:] = 0
    n_theta, n_rho = acc.shape
    centre = (n_rho - 1) // 2
    step = math.pi / n_theta
    for i in range(n):
        x, y = points[i, 0] - CX, points[i, 1] - CY
        t0 = int(math.floor(points[i, 2] / step + 0.5))
        for dt in range(-window, window + 1):
            t = t0 + dt  # modulo n_theta by adding or taking it: an integer division per vote costs more
            while t < 0:
                t += n_theta
            while t >= n_theta:
                t -= n_theta
            r = int(math.floor((x * cos_t[t] + y * sin_t[t]) / rho_step + 0.5)) + centre
            if 0 <= r < n_rho:
                acc[t, r] += 1


@numba.njit(cache=True, nogil=True)
def _cell(acc: np.ndarray, t: int, r: int) -> int:  # pragma: no cover - compiled
    """Votes of cell (t, r), t possibly one beyond [0, n_theta): theta -/+ pi is the same line with rho negated."""
    n_theta, n_rho = acc.shape
    if r < 0 or r >= n_rho:
        return 0
    if t < 0:
        return acc[t + n_theta, n_rho - 1 - r]
    if t >= n_theta:
        return acc[t - n_theta, n_rho - 1 - r]
    return acc[t, r]


@numba.njit(cache=True, nogil=True)
def peaks(acc: np.ndarray, min_votes: int, min_sum: int, rho_step: float, out: np.ndarray) -> int:  # pragma: no cover
    """Cells passing both thresholds and the local-maximum test: rows (theta, rho, votes), refined (Sec. 3.3).

    Ties between neighbours are broken by scan order, so a plateau gives one peak. Returns the count.
    """
    n_theta, n_rho = acc.shape
    centre = (n_rho - 1) // 2
    step = math.pi / n_theta
    n = 0
    for t in range(n_theta):
        for r in range(n_rho):
            votes = acc[t, r]
            if votes < min_votes:
                continue
            total = 0
            best = True
            sw, st, sr = 0.0, 0.0, 0.0
            for dt in range(-1, 2):
                for dr in range(-1, 2):
                    value = _cell(acc, t + dt, r + dr)
                    total += value
                    if dt != 0 or dr != 0:
                        if value > votes or (value == votes and (dt < 0 or (dt == 0 and dr < 0))):
                            best = False
                    # Weighted mean in unwrapped coordinates: a wrapped neighbour's cell holds the same
                    # line at theta - pi with the opposite rho, i.e. this cell's (t + dt, r + dr).
                    sw += value
                    st += value * (t + dt)
                    sr += value * (r + dr - centre)
            if not best or total < min_sum or n >= out.shape[0]:
                continue
            theta = st / sw * step
            rho = sr / sw * rho_step
            if theta < 0.0:
                theta += math.pi
                rho = -rho
            elif theta >= math.pi:
                theta -= math.pi
                rho = -rho
            out[n, 0] = theta
            out[n, 1] = rho
            out[n, 2] = votes
            n += 1
    return n


@numba.njit(cache=True, nogil=True)
def segment(
    points: np.ndarray,
    n: int,
    used: np.ndarray,
    theta: float,
    rho: float,
    tolerance: float,
    window: float,
    max_gap: float,
) -> tuple[float, float, int]:  # pragma: no cover - compiled
    """The longest gap-free run of unused edge points on line (theta, rho); marks them used.

    Returns (t start, t end, points) with t the position along the line (px). A point is on the
    line when it is within `tolerance` of it and its gradient within `window` of the line's normal.
    Marking points used means a weaker Hough peak made of the same points (the wings of a strong
    line's peak) finds no support of its own.
    """
    c, s = math.cos(theta), math.sin(theta)
    ts = np.empty(n)
    index = np.empty(n, np.int64)
    k = 0
    for i in range(n):
        if used[i]:
            continue
        x, y = points[i, 0] - CX, points[i, 1] - CY
        if abs(x * c + y * s - rho) > tolerance:
            continue
        diff = abs(points[i, 2] - theta)
        diff = min(diff, math.pi - diff)
        if diff > window:
            continue
        ts[k] = -x * s + y * c
        index[k] = i
        k += 1
    if k == 0:
        return 0.0, 0.0, 0
    order = np.argsort(ts[:k])
    best_a, best_b, best_n = 0, 0, 1
    a = 0
    for i in range(1, k + 1):
        if i == k or ts[order[i]] - ts[order[i - 1]] > max_gap:
            if i - a > best_n:
                best_a, best_b, best_n = a, i - 1, i - a
            a = i
    for i in range(best_a, best_b + 1):
        used[index[order[i]]] = True
    return ts[order[best_a]], ts[order[best_b]], best_n


@numba.njit(cache=True, nogil=True)
def segments(
    points: np.ndarray, n: int, lines: np.ndarray, tolerance: float, window: float, max_gap: float
) -> np.ndarray:  # pragma: no cover - compiled
    """`segment` of each line (rows theta, rho, ...) in turn, each marking its points used: rows (t0, t1, points)."""
    used = np.zeros(n, np.bool_)
    out = np.empty((lines.shape[0], 3))
    for i in range(lines.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = segment(points, n, used, lines[i, 0], lines[i, 1], tolerance, window, max_gap)
    return out


@numba.njit(cache=True, nogil=True)
def centre_offset(
    classified: np.ndarray, theta: float, rho: float, t0: float, t1: float, samples: int, max_width: int
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """(median shift along the normal to the white line's centre px, median width px, share of places too wide).

    At `samples` places along the segment the normal is followed both ways across white pixels; a
    place where the white runs on for max_width pixels is too wide for a line (a beacon's white pole
    standing on the carpet, say). Shift and width are 0 where no place gave them.
    """
    height, width = classified.shape
    c, s = math.cos(theta), math.sin(theta)
    shifts = np.empty(samples)
    widths = np.empty(samples)
    k = 0
    wide = 0
    for i in range(samples):
        t = t0 + (t1 - t0) * (i + 0.5) / samples
        x, y = CX + rho * c - t * s, CY + rho * s + t * c
        ends = np.zeros(2)
        for side in range(2):
            sign = 1.0 if side == 0 else -1.0
            run = 0
            for step in range(1, max_width + 1):
                u = int(math.floor(x + sign * (step - 0.5) * c + 0.5))
                v = int(math.floor(y + sign * (step - 0.5) * s + 0.5))
                if u < 0 or v < 0 or u >= width or v >= height or classified[v, u] != WHITE:
                    break
                run = step
            ends[side] = run
        if ends[0] == max_width or ends[1] == max_width:
            wide += 1
            continue
        if ends[0] + ends[1] == 0:
            continue  # no white here (a gap in the line)
        shifts[k] = 0.5 * (ends[0] - ends[1])
        widths[k] = ends[0] + ends[1]
        k += 1
    share = wide / samples
    if k == 0:
        return 0.0, 0.0, share
    return np.median(shifts[:k]), np.median(widths[:k]), share


@dataclass(frozen=True)
class ImageLine:
    """A line found in the image: Hough (theta rad, rho px from the image centre), segment ends, support."""

    theta: float
    rho: float
    start: tuple[float, float]  # u, v
    end: tuple[float, float]
    votes: int
    points: int
    width: float  # px, the white line's apparent width across it


class LineDetector:
    """Finds field lines in one classified image and puts them on the ground (robot frame)."""

    def __init__(self, width: int, height: int, config: LineConfig | None = None) -> None:
        self.config = cfg = config if config is not None else LineConfig()
        self._theta = np.arange(cfg.theta_bins) * (math.pi / cfg.theta_bins)
        self._cos, self._sin = np.cos(self._theta), np.sin(self._theta)
        r_max = math.hypot(width / 2, height / 2)
        n_rho = 2 * math.ceil(r_max / cfg.rho_step) + 1  # odd: symmetric about rho = 0
        self._acc = np.zeros((cfg.theta_bins, n_rho), np.int32)
        self._points = np.zeros((width * height, 3))
        self._peaks = np.zeros((4 * cfg.max_lines, 3))
        self._window = max(0, round(cfg.vote_window / (math.pi / cfg.theta_bins)))
        self.n_points = 0

    @property
    def accumulator(self) -> np.ndarray:
        """The last Hough table (theta cells x rho cells)."""
        return self._acc

    @property
    def points(self) -> np.ndarray:
        """The last edge points: rows (u, v, gradient angle)."""
        return self._points[: self.n_points]

    def image_lines(self, yuv: np.ndarray, classified: np.ndarray) -> list[ImageLine]:
        """Steps 1-6: the lines in image coordinates, shifted to the white line's centre."""
        cfg = self.config
        n = edge_points(yuv, classified, cfg.edge_threshold, self._points)
        self.n_points = n
        if n == 0:
            return []
        hough(self._points, n, self._cos, self._sin, cfg.rho_step, self._window, self._acc)
        k = peaks(self._acc, cfg.min_votes, cfg.min_neighbourhood_votes, cfg.rho_step, self._peaks)
        found = self._peaks[:k]
        strongest = found[np.argsort(-found[:, 2], kind="stable")[: cfg.max_lines]]
        window = cfg.vote_window + math.pi / cfg.theta_bins
        spans = segments(self._points, n, strongest, cfg.point_tolerance, window, cfg.max_gap)
        lines = []
        for (theta, rho, votes), (t0, t1, support) in zip(strongest.tolist(), spans.tolist()):
            if t1 - t0 < cfg.min_length or support < cfg.min_votes or support < cfg.min_density * (t1 - t0):
                continue
            shift, line_width, too_wide = centre_offset(
                classified, theta, rho, t0, t1, cfg.centre_samples, cfg.max_width
            )
            if too_wide > 0.5:
                continue  # the edge of something white and wide, not of a line
            rho += shift
            c, s = math.cos(theta), math.sin(theta)
            start = (CX + rho * c - t0 * s, CY + rho * s + t0 * c)
            end = (CX + rho * c - t1 * s, CY + rho * s + t1 * c)
            lines.append(ImageLine(float(theta), float(rho), start, end, int(votes), int(support), float(line_width)))
        return lines

    def detect(self, yuv: np.ndarray, classified: np.ndarray, pose: CameraPose) -> tuple[LinePercept, ...]:
        """All steps: the field lines seen, on the ground in the robot frame, without duplicates."""
        lines = self.image_lines(yuv, classified)
        if not lines:
            return ()
        # Every line's probe points on the ground in one call (a call per line cost more than its work).
        probes = np.array([point for line in lines for point in _probes(line)], dtype=np.float64)
        ground = pose.ground_points(probes, 0.0, self.config.max_distance).tolist()
        percepts = []
        for i, line in enumerate(lines):
            percept = self.to_ground(line, pose, ground[4 * i : 4 * i + 4])
            if percept is not None:
                percepts.append(percept)
        return remove_duplicates(percepts, self.config)

    def to_ground(
        self, line: ImageLine, pose: CameraPose, ground: list[list[float]] | None = None
    ) -> LinePercept | None:
        """Steps 7-8: the image segment on the ground (robot frame), or None if it is not a field line there.

        `ground`: the line's `_probes` on the ground (rows x, y; NaN: none), if already projected."""
        cfg = self.config
        if ground is None:
            ground = pose.ground_points(np.array(_probes(line)), 0.0, cfg.max_distance).tolist()
        a, b = line.start, line.end
        (x0, y0), (x1, y1) = ground[0], ground[1]
        if math.isnan(x0) or math.isnan(y0) or math.isnan(x1) or math.isnan(y1):
            # an end beyond max_distance or the horizon: keep the part within
            a, b = _clip_to_ground(np.array(a), np.array(b), pose, cfg.max_distance)
            if a is None or b is None:
                return None
            (x0, y0), (x1, y1) = pose.ground_points(np.stack([a, b]), 0.0, cfg.max_distance).tolist()
        (xl, yl), (xr, yr) = ground[2], ground[3]
        if not math.isnan(xl) and not math.isnan(xr):
            # The apparent width of a field line (LINE_WIDTH) across the segment's middle, in px. The
            # ground distance across the image normal overstates the distance across an obliquely seen
            # line, which only makes the test more lenient.
            metres_per_px = math.hypot(xr - xl, yr - yl) / 2.0
            expected = field.LINE_WIDTH / max(metres_per_px, 1e-9)
            if line.width > cfg.width_factor * expected + 2.0:
                return None  # too wide for a field line here (a beacon's white pole, say)
        if math.hypot(x0, y0) > math.hypot(x1, y1):
            x0, y0, x1, y1, a, b = x1, y1, x0, y0, b, a
        length = math.hypot(x1 - x0, y1 - y0)
        if length < max(cfg.min_ground_length, 1e-6):
            return None  # a short piece (a corner's or the circle's) gives no reliable direction
        normal_x, normal_y = -(y1 - y0) / length, (x1 - x0) / length
        distance = normal_x * x0 + normal_y * y0
        if distance < 0:
            normal_x, normal_y, distance = -normal_x, -normal_y, -distance
        confidence = min(1.0, line.points / (4.0 * cfg.min_votes)) * min(1.0, length / 0.3)
        return LinePercept(
            x0=x0,
            y0=y0,
            x1=x1,
            y1=y1,
            distance=distance,
            angle=math.atan2(normal_y, normal_x),
            image=(float(a[0]), float(a[1]), float(b[0]), float(b[1])),
            votes=line.votes,
            confidence=float(confidence),
        )


def _probes(line: ImageLine) -> list[tuple[float, float]]:
    """The image points of a line put on the ground: its ends, and a pixel either side of its middle."""
    (au, av), (bu, bv) = line.start, line.end
    length_px = max(1e-9, math.hypot(bu - au, bv - av))
    across_u, across_v = -((bv - av) / length_px), (bu - au) / length_px  # unit normal to the segment
    mid_u, mid_v = (au + bu) / 2, (av + bv) / 2
    return [line.start, line.end, (mid_u - across_u, mid_v - across_v), (mid_u + across_u, mid_v + across_v)]


def _clip_to_ground(
    a: np.ndarray, b: np.ndarray, pose: CameraPose, max_distance: float
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The part of image segment a-b that projects onto the ground within max_distance (ends moved inwards).

    That part is one interval of the segment (below the horizon, and within a disc on the ground).
    """
    ts = np.linspace(0.0, 1.0, 33)
    uv = a[None, :] + ts[:, None] * (b - a)[None, :]
    ok = ~np.isnan(pose.ground_points(uv, 0.0, max_distance)[:, 0])
    if not ok.any():
        return None, None
    first, last = int(np.argmax(ok)), len(ok) - 1 - int(np.argmax(ok[::-1]))
    return uv[first], uv[last]


def remove_duplicates(lines: list[LinePercept], config: LineConfig) -> tuple[LinePercept, ...]:
    """Step 9: of lines with nearly the same direction and offset whose segments overlap, keep the best-voted."""
    kept: list[LinePercept] = []
    for line in sorted(lines, key=lambda x: -x.votes):
        if not any(_same_line(line, other, config) for other in kept):
            kept.append(line)
    return tuple(kept)


def _same_line(a: LinePercept, b: LinePercept, config: LineConfig) -> bool:
    da = math.atan2(a.y1 - a.y0, a.x1 - a.x0)
    db = math.atan2(b.y1 - b.y0, b.x1 - b.x0)
    diff = abs((da - db + math.pi / 2) % math.pi - math.pi / 2)  # direction difference modulo pi
    if diff > config.duplicate_angle:
        return False
    # Offset: distance of a's middle from b's infinite line.
    mx, my = (a.x0 + a.x1) / 2, (a.y0 + a.y1) / 2
    ux, uy = math.cos(db), math.sin(db)
    if abs(-(mx - b.x0) * uy + (my - b.y0) * ux) > config.duplicate_distance:
        return False
    # Overlap along b's direction.
    ta = sorted(((a.x0 - b.x0) * ux + (a.y0 - b.y0) * uy, (a.x1 - b.x0) * ux + (a.y1 - b.y0) * uy))
    tb = (0.0, math.hypot(b.x1 - b.x0, b.y1 - b.y0))
    return ta[0] <= tb[1] + config.duplicate_distance and ta[1] >= tb[0] - config.duplicate_distance
