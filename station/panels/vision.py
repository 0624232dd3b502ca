"""Vision monitors (report Fig. 3.1): original, classified, regions, perceived objects and lines, egocentric view.

Each monitor is switched on and off by its checkbox. The panel subscribes to the streams the
monitors that are on need (classified_image, regions, percepts, line_percepts, at MONITOR_HZ) and
unsubscribes those none needs, so monitors that are off cost the player nothing. The camera
image is on the page's default subscription already (the camera panel). Monitors are redrawn at
the station's render rate; an overlay is drawn on the camera image of the same frame when the
station still has it.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Callable, Mapping

import cv2
import numpy as np
import viser

from player.vision.colours import DISPLAY_RGB, Colour
from player.vision.regions import octagon_vertices
from protocol.messages import CameraImage, ClassifiedImage, LinePercepts, Percepts, Regions
from protocol.robot import CAMERA_HEIGHT, CAMERA_WIDTH
from protocol.schema import Message
from station.imaging import classified_rgb, yuv_to_rgb
from station.panels.base import Panel
from station.panels.html import note

MONITOR_HZ = 10.0  # Hz, rate of the vision streams while a monitor shows them
SCALE = 2  # each camera pixel is drawn as SCALE x SCALE pixels
EGO_SIZE = 320  # px, side of the egocentric view
EGO_RANGE = 4.0  # m, ahead of the robot at the top of the egocentric view
FRAMES_KEPT = 8  # camera and classified images kept to pair overlays with their own frame

#: Monitor name -> (label, the streams it draws from).
MONITORS: dict[str, tuple[str, tuple[str, ...]]] = {
    "original": ("Original", (CameraImage.TYPE,)),
    "classified": ("Classified", (ClassifiedImage.TYPE,)),
    "regions": ("Regions", (ClassifiedImage.TYPE, Regions.TYPE)),
    "objects": ("Objects and lines", (CameraImage.TYPE, Percepts.TYPE, LinePercepts.TYPE)),
    "egocentric": ("Egocentric view", (Percepts.TYPE, LinePercepts.TYPE)),
}
#: Monitors on when the page opens, so a newcomer sees the robot's view and its colours at once.
ON_AT_START = ("original", "classified")
#: Streams this panel subscribes to itself (camera_image belongs to the page's default subscription).
OWN_STREAMS = (ClassifiedImage.TYPE, Regions.TYPE, Percepts.TYPE, LinePercepts.TYPE)

Subscribe = Callable[[Mapping[str, float]], None]

OUTLINE = (0, 0, 0)  # RGB of region outlines
LINE_RGB = (255, 0, 255)  # RGB of perceived lines in the image
HORIZON_RGB = (255, 255, 0)
KIND_RGB = {"ball": DISPLAY_RGB[Colour.ORANGE], "goal": (255, 255, 255), "beacon": DISPLAY_RGB[Colour.PINK]}
NAME_RGB = {"yellow": DISPLAY_RGB[Colour.YELLOW], "skyblue": DISPLAY_RGB[Colour.SKYBLUE]}


def _pt(u: float, v: float) -> tuple[int, int]:
    """An image point (u, v, camera pixels) as a drawing coordinate at SCALE."""
    return int(round((u + 0.5) * SCALE)), int(round((v + 0.5) * SCALE))


def draw_regions(classified: np.ndarray, regions: Regions) -> np.ndarray:
    """The classified image (at SCALE) with each region's bounding octagon and centroid drawn over it."""
    rgb = np.ascontiguousarray(classified_rgb(classified, SCALE))
    for box, diagonals, centroid in zip(regions.box, regions.diagonals, regions.centroid):
        corners = octagon_vertices(box, diagonals)
        points = np.array([_pt(u, v) for u, v in corners], np.int32)
        cv2.polylines(rgb, [points], True, OUTLINE, 1)
        cv2.circle(rgb, _pt(*centroid), 2, OUTLINE, -1)
    return rgb


def draw_percepts(rgb: np.ndarray, percepts: Percepts | None, lines: LinePercepts | None) -> np.ndarray:
    """The camera image (RGB at SCALE) with the horizon, the perceived lines and objects drawn over it."""
    rgb = np.ascontiguousarray(rgb).copy()
    if percepts is not None:
        h0, h1 = percepts.horizon
        if math.isfinite(h0) and math.isfinite(h1):
            cv2.line(rgb, _pt(0, h0), _pt(CAMERA_WIDTH - 1, h1), HORIZON_RGB, 1)
    for line in lines.lines if lines is not None else ():
        u0, v0, u1, v1 = line.image
        cv2.line(rgb, _pt(u0, v0), _pt(u1, v1), LINE_RGB, 2)
    for p in percepts.objects if percepts is not None else ():
        u0, v0, u1, v1 = p.image_box
        colour = NAME_RGB.get(p.name, KIND_RGB.get(p.kind, (255, 255, 255)))
        if p.kind == "ball":
            centre = _pt((u0 + u1) / 2, (v0 + v1) / 2)
            cv2.circle(rgb, centre, max(1, int(round((u1 - u0) / 2 * SCALE))), (255, 255, 255), 2)
        else:
            cv2.rectangle(rgb, _pt(u0 - 0.5, v0 - 0.5), _pt(u1 + 0.5, v1 + 0.5), colour, 2)
        label = f"{p.name} {p.distance:.2f}m {math.degrees(p.bearing):.0f}deg"
        anchor = _pt(max(0.0, u0), max(6.0, v0 - 2))
        cv2.putText(rgb, label, anchor, cv2.FONT_HERSHEY_SIMPLEX, 0.35, (0, 0, 0), 2, cv2.LINE_AA)
        cv2.putText(rgb, label, anchor, cv2.FONT_HERSHEY_SIMPLEX, 0.35, (255, 255, 255), 1, cv2.LINE_AA)
    return rgb


def egocentric_view(percepts: Percepts | None, lines: LinePercepts | None, size: int = EGO_SIZE) -> np.ndarray:
    """A top-down picture (size x size RGB) of the percepts in the robot frame: forward is up, left is left.

    The robot sits at the bottom middle; rings every metre up to EGO_RANGE.
    """
    img = np.full((size, size, 3), (24, 90, 32), np.uint8)
    scale = (size - 20) / EGO_RANGE  # px per metre
    origin = (size // 2, size - 10)

    def px(x: float, y: float) -> tuple[int, int]:
        return int(round(origin[0] - y * scale)), int(round(origin[1] - x * scale))

    for r in range(1, int(EGO_RANGE) + 1):
        cv2.circle(img, origin, int(r * scale), (60, 130, 70), 1)
        cv2.putText(
            img,
            f"{r} m",
            (origin[0] + 3, origin[1] - int(r * scale) + 12),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.35,
            (150, 200, 150),
            1,
            cv2.LINE_AA,
        )
    for line in lines.lines if lines is not None else ():
        cv2.line(img, px(line.x0, line.y0), px(line.x1, line.y1), (245, 245, 245), 2)
    for p in percepts.objects if percepts is not None else ():
        x, y = p.distance * math.cos(p.bearing), p.distance * math.sin(p.bearing)
        colour = NAME_RGB.get(p.name, KIND_RGB.get(p.kind, (255, 255, 255)))
        if p.kind == "ball":
            cv2.circle(img, px(x, y), 6, colour, -1)
        elif p.kind == "goal":
            cv2.rectangle(img, px(x, y - 0.2), px(x + 0.05, y + 0.2), colour, -1)
        else:  # a beacon: its two band colours, pink and the goal colour of its name
            band = NAME_RGB.get(p.name.split("-")[0], (255, 255, 255))
            cv2.circle(img, px(x, y), 7, DISPLAY_RGB[Colour.PINK], -1)
            cv2.circle(img, px(x, y), 4, band, -1)
        cv2.putText(
            img,
            p.name,
            (px(x, y)[0] + 8, px(x, y)[1] + 4),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.35,
            (255, 255, 255),
            1,
            cv2.LINE_AA,
        )
    cv2.fillConvexPoly(img, np.array([px(0.1, 0), px(-0.05, 0.06), px(-0.05, -0.06)], np.int32), (40, 40, 40))
    return img


class VisionPanel(Panel):
    """The five monitors of Fig. 3.1, each with a checkbox; ON_AT_START on when the page opens, the others off."""

    message_types = (CameraImage.TYPE, *OWN_STREAMS)

    def __init__(self, server: viser.ViserServer, subscribe: Subscribe | None = None) -> None:
        super().__init__()
        self._subscribe = subscribe
        self._frames_lock = threading.Lock()
        self._camera: OrderedDict[int, np.ndarray] = OrderedDict()  # frame -> YUV image
        self._classified: OrderedDict[int, np.ndarray] = OrderedDict()
        server.gui.add_html(note("tick a monitor to stream it (off: the player sends nothing for it)"))
        blank = np.zeros((CAMERA_HEIGHT * SCALE, CAMERA_WIDTH * SCALE, 3), np.uint8)
        self.toggles: dict[str, viser.GuiCheckboxHandle] = {}
        self.images: dict[str, viser.GuiImageHandle] = {}
        for name, (label, _streams) in MONITORS.items():
            toggle = server.gui.add_checkbox(label, initial_value=name in ON_AT_START)
            image = server.gui.add_image(
                np.zeros((EGO_SIZE, EGO_SIZE, 3), np.uint8) if name == "egocentric" else blank,
                label=label,
                format="png" if name in ("classified", "regions", "egocentric") else "jpeg",
                visible=name in ON_AT_START,
            )
            toggle.on_update(lambda _event, n=name: self._toggled(n))
            self.toggles[name], self.images[name] = toggle, image
        self.drawn: dict[str, int] = {name: 0 for name in MONITORS}  # images pushed per monitor
        self.subscribed: dict[str, float] = {}  # the rates last asked for

    def connect(self, subscribe: Subscribe | None) -> None:
        """Use `subscribe` (PlayerLink.subscribe) to ask the player for the streams; None: replay only."""
        self._subscribe = subscribe
        self._resubscribe()

    def on(self, name: str) -> bool:
        """Whether monitor `name` is switched on."""
        return bool(self.toggles[name].value)

    def wanted_streams(self) -> dict[str, float]:
        """Rate (Hz, 0 = none) of each of this panel's own streams for the monitors that are on."""
        needed = {s for name, (_, streams) in MONITORS.items() if self.on(name) for s in streams}
        return {s: (MONITOR_HZ if s in needed else 0.0) for s in OWN_STREAMS}

    def _toggled(self, name: str) -> None:
        self.images[name].visible = self.on(name)
        self._resubscribe()

    def _resubscribe(self) -> None:
        wanted = self.wanted_streams()
        self.subscribed = wanted
        if self._subscribe is not None:
            self._subscribe(wanted)

    def handle(self, message: Message) -> None:
        """Record the latest message of each type; keep the last few camera and classified images by frame."""
        if isinstance(message, CameraImage):
            with self._frames_lock:
                _keep(self._camera, message.frame, message.image)
        elif isinstance(message, ClassifiedImage):
            with self._frames_lock:
                _keep(self._classified, message.frame, message.image)
        super().handle(message)

    def forget(self) -> None:
        """Drop what is shown (a replay jumps elsewhere)."""
        with self._frames_lock:
            self._camera.clear()
            self._classified.clear()
        with self._lock:
            self._latest = {}

    def draw(self, latest: dict[str, Message]) -> None:
        """Redraw the monitors that are on and whose inputs changed."""
        camera = latest.get(CameraImage.TYPE)
        classified = latest.get(ClassifiedImage.TYPE)
        regions = latest.get(Regions.TYPE)
        percepts = latest.get(Percepts.TYPE)
        lines = latest.get(LinePercepts.TYPE)
        if self.on("original") and isinstance(camera, CameraImage):
            self._show("original", _scaled(yuv_to_rgb(camera.image)))
        if self.on("classified") and isinstance(classified, ClassifiedImage):
            self._show("classified", classified_rgb(classified.image, SCALE))
        if self.on("regions") and isinstance(regions, Regions):
            image = self._frame_image(self._classified, regions.frame)
            if image is not None:
                self._show("regions", draw_regions(image, regions))
        if self.on("objects") and (isinstance(percepts, Percepts) or isinstance(lines, LinePercepts)):
            frame = percepts.frame if isinstance(percepts, Percepts) else lines.frame  # type: ignore[union-attr]
            image = self._frame_image(self._camera, frame)
            if image is not None:
                self._show("objects", draw_percepts(_scaled(yuv_to_rgb(image)), percepts, lines))  # type: ignore[arg-type]
        if self.on("egocentric") and (percepts is not None or lines is not None):
            self._show("egocentric", egocentric_view(percepts, lines))  # type: ignore[arg-type]

    def _frame_image(self, images: OrderedDict[int, np.ndarray], frame: int) -> np.ndarray | None:
        """The image of `frame` if still kept, else the newest one (None if there is none)."""
        with self._frames_lock:
            if frame in images:
                return images[frame]
            return next(reversed(images.values())) if images else None

    def _show(self, name: str, rgb: np.ndarray) -> None:
        self.images[name].image = rgb
        self.drawn[name] += 1


def _keep(store: OrderedDict[int, np.ndarray], frame: int, image: np.ndarray) -> None:
    store[frame] = image
    while len(store) > FRAMES_KEPT:
        store.popitem(last=False)


def _scaled(rgb: np.ndarray) -> np.ndarray:
    return cv2.resize(rgb, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)
