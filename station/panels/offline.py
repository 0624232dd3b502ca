"""Offline panel: re-run a player module (station.offline) on the replayed raw frames, with other parameters or
another colour table, and show its result beside what was recorded.

The image is the recorded frame (left) and the re-run's result (right), side by side. Messages a
module returns go to a second set of monitors: new instances of the panel classes the live page
uses for those types (built in this tab as the types first appear), so they are drawn by the same code.
"""

from __future__ import annotations

import html
import logging
from collections.abc import Callable

import cv2
import numpy as np
import viser

from player.console_syntax import ConsoleSyntaxError, parse_line
from protocol.messages import CameraImage, ClassifiedImage
from protocol.robot import CAMERA_HEIGHT, CAMERA_WIDTH
from protocol.schema import Message
from station.imaging import classified_rgb, yuv_to_rgb
from station.offline import OfflineResult, OfflineRunner, make_module, module_names
from station.panels.base import Panel
from station.panels.html import note
from station.replay import Replay

log = logging.getLogger(__name__)

#: The id of the caption under the side-by-side image.
ELEMENT_ID = "station-offline"
GAP = 4  # pixels between the two images

PanelFactory = Callable[[viser.ViserServer], Panel]


def side_by_side(left: np.ndarray | None, right: np.ndarray | None) -> np.ndarray:
    """Two RGB images of the camera's size next to each other (grey where one is missing)."""
    blank = np.full((CAMERA_HEIGHT, CAMERA_WIDTH, 3), 60, np.uint8)

    def fit(image: np.ndarray | None) -> np.ndarray:
        if image is None:
            return blank
        if image.shape[:2] != (CAMERA_HEIGHT, CAMERA_WIDTH):
            return cv2.resize(image, (CAMERA_WIDTH, CAMERA_HEIGHT), interpolation=cv2.INTER_NEAREST)
        return image

    gap = np.full((CAMERA_HEIGHT, GAP, 3), 255, np.uint8)
    return np.concatenate([fit(left), gap, fit(right)], axis=1)


class OfflinePanel(Panel):
    """Pick a module, set its parameters, switch re-running on: every replayed frame is re-processed."""

    def __init__(
        self,
        server: viser.ViserServer,
        replay: Replay,
        panel_factories: Callable[[], dict[str, list[PanelFactory]]] | None = None,
    ) -> None:
        """`panel_factories()`: message type -> panel classes that draw it (the live page's), for the second set."""
        super().__init__()
        self.server = server
        self.replay = replay
        self.panel_factories = panel_factories or dict
        self.monitors: dict[str, list[Panel]] = {}  # the second set, by message type
        gui = server.gui
        names = module_names()
        self.module_choice = gui.add_dropdown("Module", names, initial_value=names[0])
        self.params = gui.add_text("Parameters", "", hint="key=value ..., e.g. table=logs/other.ctab")
        self.apply = gui.add_button("Apply parameters")
        self.enabled = gui.add_checkbox("Re-run while replaying", False, hint="re-process every frame shown")
        self._image = gui.add_image(side_by_side(None, None), label="recorded | re-run", format="png")
        self._caption = gui.add_html(self._render_caption("re-run off"))
        self._folder = gui.add_folder("Re-run monitors", expand_by_default=True)
        self._runner: OfflineRunner | None = None
        self._result: OfflineResult | None = None
        self._recorded: CameraImage | None = None
        self._recorded_classes: ClassifiedImage | None = None  # what the player classified, if recorded
        self._status = "re-run off"
        self._dirty = False
        self.results = 0
        self._select(names[0])
        replay.add_listener(self._feed)
        self.module_choice.on_update(lambda _event: self._select(self.module_choice.value))
        self.apply.on_click(lambda _event: self.configure(self.params.value))
        self.enabled.on_update(lambda _event: self._switched())

    # --- actions -------------------------------------------------------------------------

    def configure(self, text: str) -> bool:
        """Apply `key=value ...` to the module; False (the reason shown) if it refuses."""
        runner = self._runner
        if runner is None:
            return False
        try:
            _, args, values = parse_line("set " + text)
            if args:
                raise ConsoleSyntaxError("give parameters as key=value")
            runner.module.configure(**values)
        except (ValueError, TypeError) as exc:
            self._set_status(f"not applied: {exc}")
            return False
        self._set_status(f"{runner.module.name}: {self._parameters_text()}")
        self.rerun_current()
        return True

    def rerun_current(self) -> None:
        """Re-process the frame shown now (after a parameter change, or when switched on)."""
        recorded, runner = self._recorded, self._runner
        if recorded is not None and runner is not None and self.enabled.value:
            runner.feed(recorded)

    def log_opened(self) -> None:
        """A new log: forget the last frame and the module's state."""
        with self._lock:
            self._recorded, self._recorded_classes, self._result = None, None, None
        if self._runner is not None:
            self._runner.reset()

    def _select(self, name: str) -> None:
        try:
            module = make_module(name)
        except ValueError as exc:
            self._set_status(str(exc))
            return
        self._runner = OfflineRunner(module, self._took)
        self.params.value = self._parameters_text()
        self._set_status(module.description)

    def _switched(self) -> None:
        self._set_status("re-running every frame shown" if self.enabled.value else "re-run off")
        self.rerun_current()

    def _parameters_text(self) -> str:
        runner = self._runner
        if runner is None:
            return ""
        return " ".join(f"{k}={v}" for k, v in runner.module.parameters.items())

    # --- from the replay -------------------------------------------------------------------

    def _feed(self, message: Message) -> None:
        if isinstance(message, CameraImage):
            with self._lock:
                self._recorded = message
        elif isinstance(message, ClassifiedImage):
            with self._lock:
                self._recorded_classes = message
        runner = self._runner
        if runner is not None and self.enabled.value:
            runner.feed(message)

    def _took(self, result: OfflineResult | str) -> None:
        if isinstance(result, str):
            self._set_status(result)
            return
        with self._lock:
            self._result = result
            self._dirty = True
            self.results += 1
        for message in result.messages:
            for panel in self._monitors_for(message.TYPE):
                panel.handle(message)

    def _monitors_for(self, message_type: str) -> list[Panel]:
        panels = self.monitors.get(message_type)
        if panels is None:
            panels = []
            with self._folder:
                for factory in self.panel_factories().get(message_type, []):
                    try:
                        panels.append(factory(self.server))
                    except TypeError:  # a panel that needs more than the server: not offered here
                        log.info("offline: %r cannot be built for the second set of monitors", factory)
            self.monitors[message_type] = panels
        return panels

    def _set_status(self, text: str) -> None:
        with self._lock:
            self._status = text
            self._dirty = True

    # --- drawing ---------------------------------------------------------------------------

    def forget(self) -> None:
        """A seek: the next frame shown is re-processed afresh."""
        if self._runner is not None:
            self._runner.reset()

    def render(self) -> None:
        if self._runner is not None and self.enabled.value:
            self._runner.flush()  # a frame still waiting for a type the log lacks
        with self._lock:
            if not self._dirty:
                return
            result, status, self._dirty = self._result, self._status, False
        for panels in list(self.monitors.values()):
            for panel in panels:
                panel.render()
        lines = [status]
        if result is not None:
            recorded = result.recorded
            classes = self._recorded_classes
            if recorded is None and classes is not None and classes.frame == result.frame:
                recorded = classified_rgb(classes.image)  # recorded and re-run classification, side by side
            elif recorded is None and self._recorded is not None and self._recorded.frame == result.frame:
                recorded = yuv_to_rgb(self._recorded.image)
            self._image.image = side_by_side(recorded, result.preview)
            if self.enabled.value:
                lines.insert(0, f"frame {result.frame}, t = {result.time:.2f} s: {result.summary}")
        content = self._render_caption(*lines)
        if self._caption.content != content:
            self._caption.content = content

    @staticmethod
    def _render_caption(*lines: str) -> str:
        return f'<div id="{ELEMENT_ID}">{"".join(note(line) for line in lines)}</div>'

    @property
    def caption(self) -> str:
        """The caption's text now shown, HTML entities decoded (for tests)."""
        return html.unescape(self._caption.content)
