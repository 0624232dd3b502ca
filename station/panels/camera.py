"""Camera monitor: the player's camera images, live, as JPEG in the GUI panel."""

from __future__ import annotations

import time
from collections import deque

import cv2
import numpy as np
import viser

from protocol.messages import CameraImage
from protocol.robot import CAMERA_HEIGHT, CAMERA_WIDTH
from protocol.schema import Message
from station.imaging import yuv_to_rgb
from station.panels.base import Panel
from station.panels.html import note


class CameraPanel(Panel):
    """Shows each CameraImage as it arrives (not throttled: the subscription rate sets the pace).

    The image lives in the GUI panel, not the 3D scene: in software WebGL a
    scene update is drawn about 10 times a second, GUI images over 40 (VISER-NOTES).
    """

    message_types = (CameraImage.TYPE,)

    def __init__(
        self, server: viser.ViserServer, jpeg_quality: int = 85, scale: int = 2, waiting: str = "no image yet"
    ) -> None:
        """`scale`: each camera pixel is shown as scale x scale pixels (the browser shows an image no
        larger than its own size, and 208 x 160 is small in a 340-pixel panel). `waiting`: the caption
        until the first image, saying what the panel waits for."""
        super().__init__()
        self._scale = scale
        blank = np.zeros((CAMERA_HEIGHT * scale, CAMERA_WIDTH * scale, 3), np.uint8)
        self._image = server.gui.add_image(blank, label="Camera", format="jpeg", jpeg_quality=jpeg_quality)
        self._caption = server.gui.add_html(note(waiting))
        self._arrivals: deque[float] = deque(maxlen=60)  # wall times of recent images, for the received rate
        self._frame = -1
        self.shown = 0  # images pushed to viser

    def handle(self, message: Message) -> None:
        """Convert and show the image now (on the caller's thread)."""
        if not isinstance(message, CameraImage):
            return
        rgb = yuv_to_rgb(message.image)
        if self._scale != 1:  # nearest neighbour: camera pixels stay sharp squares, as the robot sees them
            rgb = cv2.resize(rgb, None, fx=self._scale, fy=self._scale, interpolation=cv2.INTER_NEAREST)
        self._image.image = rgb
        with self._lock:
            self._arrivals.append(time.monotonic())
            self._frame = message.frame
            self.shown += 1

    def render(self) -> None:
        """Update the caption (frame number and received rate)."""
        with self._lock:
            arrivals = list(self._arrivals)
            frame = self._frame
        if frame < 0:
            return
        rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0]) if len(arrivals) > 1 else 0.0
        if time.monotonic() - arrivals[-1] > 1.0:
            rate = 0.0  # stalled: say so rather than show the last rate
        text = note(f"frame {frame} \u00b7 {rate:.1f} images/s received")
        if self._caption.content != text:
            self._caption.content = text
