"""Camera image conversions for display: moved to player.vision.display (the player's Foxglove server needs them
too, and the player may not import station); kept here by name for the station's modules."""

from player.vision.display import DISPLAY_LUT, classified_rgb, yuv_to_rgb

__all__ = ["DISPLAY_LUT", "classified_rgb", "yuv_to_rgb"]
