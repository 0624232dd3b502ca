"""FIS surface panel (report Sec. 5.2): one output of a .fis fuzzy system over two of its inputs, as a picture.

The report's team drew such surfaces in MATLAB to check the ball-tracking controller before running
it on the robot. Choose a .fis file (the shipped head-tracking FIS by default), the two inputs for
the axes and the output; the other inputs, if any, are held at the middle of their ranges. The
picture is a heat map with contour lines, axes with ticks and labels and a colour bar, drawn with
OpenCV and shown as a GUI image. A broken file is reported in the panel and the last picture stays.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from html import escape
from pathlib import Path

import cv2
import numpy as np
import viser

from player.planner.fis import FisEngine, FisError, load_fis
from player.planner.head_tracking import DEFAULT_FIS
from station.panels.html import BAD, GOOD, banner, note

log = logging.getLogger(__name__)

GRID = 81  # samples along each axis
IMAGE_SIZE = (400, 340)  # px, width and height of the picture (shown about 260 px wide in the tab)
MARGIN_LEFT, MARGIN_RIGHT, MARGIN_TOP, MARGIN_BOTTOM = 78, 84, 30, 54  # px around the plot
CONTOURS = 8  # contour lines between the lowest and highest value
FONT = cv2.FONT_HERSHEY_SIMPLEX
FONT_SCALE = 0.5
NAME_SCALE = 0.55  # axis and output names
INK = (40, 40, 40)  # RGB of text and axes
ELEMENT_ID = "fis-surface-status"


@dataclass(frozen=True)
class Surface:
    """Output values over a grid of two inputs: z[i, j] at (x[j], y[i]); the others held at `fixed`."""

    x_name: str
    y_name: str
    z_name: str
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    fixed: dict[str, float]


def compute_surface(engine: FisEngine, x_input: str, y_input: str, output: str, grid: int = GRID) -> Surface:
    """Evaluate `output` on a grid x grid lattice over the ranges of inputs `x_input` and `y_input`."""
    system = engine.system
    xi, yi, oi = system.input_index(x_input), system.input_index(y_input), system.output_index(output)
    if xi == yi:
        raise ValueError("choose two different inputs")
    xs = np.linspace(*system.inputs[xi].range, grid)
    ys = np.linspace(*system.inputs[yi].range, grid)
    gx, gy = np.meshgrid(xs, ys)
    rows = np.tile([v.midpoint for v in system.inputs], (gx.size, 1))
    rows[:, xi], rows[:, yi] = gx.ravel(), gy.ravel()
    z = engine.evaluate(rows)[:, oi].reshape(grid, grid)
    fixed = {v.name: v.midpoint for i, v in enumerate(system.inputs) if i not in (xi, yi)}
    return Surface(x_input, y_input, output, xs, ys, z, fixed)


def _ticks(lo: float, hi: float, count: int = 5) -> np.ndarray:
    """About `count` round tick values within lo..hi."""
    raw = (hi - lo) / max(1, count - 1)
    magnitude = 10 ** np.floor(np.log10(raw)) if raw > 0 else 1.0
    step = min((s * magnitude for s in (1, 2, 2.5, 5, 10) if s * magnitude >= raw), default=raw)
    first = np.ceil(lo / step - 1e-9) * step
    return np.arange(first, hi + step * 1e-6, step)


def _label(value: float) -> str:
    return f"{value:.3g}" if value != 0 else "0"


def _text(img: np.ndarray, text: str, org: tuple[int, int], anchor: str = "left", scale: float = FONT_SCALE) -> None:
    (w, h), _ = cv2.getTextSize(text, FONT, scale, 1)
    x, y = org
    if anchor == "centre":
        x -= w // 2
    elif anchor == "right":
        x -= w
    cv2.putText(img, text, (x, y + h // 2), FONT, scale, INK, 1, cv2.LINE_AA)


def render_surface(surface: Surface, size: tuple[int, int] = IMAGE_SIZE, title: str = "") -> np.ndarray:
    """The surface as an RGB picture (height x width x 3 uint8): heat map, contours, axes, colour bar."""
    width, height = size
    img = np.full((height, width, 3), 255, np.uint8)
    x0, y0 = MARGIN_LEFT, MARGIN_TOP
    pw, ph = width - MARGIN_LEFT - MARGIN_RIGHT, height - MARGIN_TOP - MARGIN_BOTTOM
    z = surface.z
    lo, hi = float(z.min()), float(z.max())
    span = hi - lo if hi > lo else 1.0
    scaled = cv2.resize(((z - lo) / span).astype(np.float32), (pw, ph), interpolation=cv2.INTER_LINEAR)
    scaled = np.flipud(scaled)  # row 0 of the picture is the top: the largest y
    levels = np.clip(scaled * 255, 0, 255).astype(np.uint8)
    heat = cv2.cvtColor(cv2.applyColorMap(levels, cv2.COLORMAP_VIRIDIS), cv2.COLOR_BGR2RGB)
    for k in range(1, CONTOURS):
        mask = (scaled >= k / CONTOURS).astype(np.uint8)
        contours, _ = cv2.findContours(mask, cv2.RETR_LIST, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(heat, contours, -1, (255, 255, 255), 1, cv2.LINE_AA)
    img[y0 : y0 + ph, x0 : x0 + pw] = heat
    cv2.rectangle(img, (x0 - 1, y0 - 1), (x0 + pw, y0 + ph), INK, 1)

    # Axes: ticks and values along x (bottom) and y (left), then the input names.
    xlo, xhi, ylo, yhi = surface.x[0], surface.x[-1], surface.y[0], surface.y[-1]
    for t in _ticks(xlo, xhi):
        px = int(round(x0 + (t - xlo) / (xhi - xlo) * (pw - 1)))
        cv2.line(img, (px, y0 + ph), (px, y0 + ph + 4), INK, 1)
        _text(img, _label(t), (px, y0 + ph + 15), "centre")
    for t in _ticks(ylo, yhi):
        py = int(round(y0 + ph - 1 - (t - ylo) / (yhi - ylo) * (ph - 1)))
        cv2.line(img, (x0 - 5, py), (x0 - 1, py), INK, 1)
        _text(img, _label(t), (x0 - 8, py), "right")
    _text(img, surface.x_name, (x0 + pw // 2, height - 14), "centre", NAME_SCALE)
    (tw, th), _ = cv2.getTextSize(surface.y_name, FONT, NAME_SCALE, 1)
    strip = np.full((th + 8, tw + 4, 3), 255, np.uint8)
    cv2.putText(strip, surface.y_name, (2, th + 2), FONT, NAME_SCALE, INK, 1, cv2.LINE_AA)
    strip = cv2.rotate(strip, cv2.ROTATE_90_COUNTERCLOCKWISE)[:ph]  # reads bottom to top
    sy = y0 + (ph - strip.shape[0]) // 2
    img[sy : sy + strip.shape[0], 4 : 4 + strip.shape[1]] = strip

    # Colour bar with the output's lowest and highest value.
    bx, bw = x0 + pw + 14, 14
    bar = np.linspace(255, 0, ph).astype(np.uint8)[:, None].repeat(bw, axis=1)
    img[y0 : y0 + ph, bx : bx + bw] = cv2.cvtColor(cv2.applyColorMap(bar, cv2.COLORMAP_VIRIDIS), cv2.COLOR_BGR2RGB)
    cv2.rectangle(img, (bx - 1, y0 - 1), (bx + bw, y0 + ph), INK, 1)
    for t in _ticks(lo, hi, 4) if hi > lo else [lo]:
        py = int(round(y0 + ph - 1 - (t - lo) / span * (ph - 1)))
        _text(img, _label(t), (bx + bw + 4, py))
    _text(img, surface.z_name, (bx + bw // 2, y0 - 12), "centre", NAME_SCALE)
    if title:
        _text(img, title, (x0, y0 - 12), "left", NAME_SCALE)
    return img


class FisSurfacePanel:
    """The controls (file, inputs, output) and the picture; the work runs in viser's callbacks."""

    def __init__(self, server: viser.ViserServer, path: str | Path = DEFAULT_FIS) -> None:
        self._lock = threading.RLock()  # one computation at a time (callbacks may overlap)
        self._quiet = False  # set while load() fills the dropdowns (each assignment calls their callbacks)
        self.engine: FisEngine | None = None
        self.surface: Surface | None = None
        self.renders = 0  # pictures drawn (for tests)
        self.file = server.gui.add_text("FIS file", str(path), hint="a MATLAB .fis file")
        self.load_button = server.gui.add_button("Load", icon=viser.Icon.FILE_IMPORT)
        self.x_input = server.gui.add_dropdown("X input", ("-",))
        self.y_input = server.gui.add_dropdown("Y input", ("-",))
        self.output = server.gui.add_dropdown("Output", ("-",))
        self._status = server.gui.add_html(note("no file loaded"))
        self.image = server.gui.add_image(
            np.full((IMAGE_SIZE[1], IMAGE_SIZE[0], 3), 255, np.uint8), label="Surface", format="png"
        )
        self._fixed = server.gui.add_html("")
        self.load_button.on_click(lambda _event: self.load(self.file.value))
        for dropdown in (self.x_input, self.y_input, self.output):
            dropdown.on_update(lambda _event: None if self._quiet else self.draw())
        self.load(path)

    @property
    def status(self) -> str:
        """The status line's HTML."""
        return self._status.content

    def load(self, path: str | Path) -> bool:
        """Read the .fis file and draw its first output over its first two inputs; False (and say why) if broken."""
        try:
            system = load_fis(path)
        except FisError as exc:
            self._status.content = banner("cannot load", [escape(str(exc))], BAD, ELEMENT_ID)
            return False
        with self._lock:
            self.engine = FisEngine(system)
            inputs, outputs = system.input_names, system.output_names
            self._quiet = True
            try:
                self.x_input.options, self.y_input.options, self.output.options = inputs, inputs, outputs
                self.x_input.value, self.y_input.value = inputs[0], inputs[1 % len(inputs)]
                self.output.value = outputs[0]
            finally:
                self._quiet = False
            return self.draw()

    def draw(self) -> bool:
        """Compute and show the chosen surface; False (and say why) if it cannot be drawn."""
        with self._lock:
            engine = self.engine
            if engine is None:
                return False
            try:
                surface = compute_surface(engine, self.x_input.value, self.y_input.value, self.output.value)
            except (KeyError, ValueError) as exc:
                text = exc.args[0] if exc.args else str(exc)
                self._status.content = banner("cannot draw", [escape(str(text))], BAD, ELEMENT_ID)
                return False
            system = engine.system
            title = f"{system.name} ({system.type})"
            self.image.image = render_surface(surface, title=title)
            self.surface = surface
            self.renders += 1
            z = surface.z
            self._status.content = banner(
                f"{surface.z_name} over {surface.x_name}, {surface.y_name}",
                [escape(f"{len(system.rules)} rules; {surface.z_name} {z.min():.4g} .. {z.max():.4g}")],
                GOOD,
                ELEMENT_ID,
            )
            fixed = ", ".join(f"{k} = {v:g}" for k, v in surface.fixed.items())
            self._fixed.content = note(f"other inputs at mid-range: {fixed}") if fixed else ""
            return True
