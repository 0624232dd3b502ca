"""The one map from the simulator's ground-truth labels (sim.labels.Label) to colour classes (Colour).

Vision tests and benchmarks use it to make "perfectly classified" images from a rendered frame's
label image, and the colour calibration uses it to label training pixels automatically. The
robots' dark shells carry no colour class of the report, so ROBOT maps to UNKNOWN; their uniforms'
patches (ROBOT_RED, ROBOT_BLUE) are the RED and BLUE classes.
"""

from __future__ import annotations

import numpy as np

from player.vision.colours import Colour
from sim.labels import Label

#: The colour class each ground-truth label shows.
LABEL_COLOURS: dict[Label, Colour] = {
    Label.UNKNOWN: Colour.UNKNOWN,
    Label.FIELD: Colour.GREEN,
    Label.LINE: Colour.WHITE,
    Label.BALL: Colour.ORANGE,
    Label.GOAL_YELLOW: Colour.YELLOW,
    Label.GOAL_SKYBLUE: Colour.SKYBLUE,
    Label.BEACON_PINK: Colour.PINK,
    Label.BEACON_YELLOW: Colour.YELLOW,
    Label.BEACON_SKYBLUE: Colour.SKYBLUE,
    Label.BEACON_WHITE: Colour.WHITE,
    Label.ROBOT: Colour.UNKNOWN,
    Label.ROBOT_RED: Colour.RED,
    Label.ROBOT_BLUE: Colour.BLUE,
}

#: LABEL_COLOUR_LUT[label] is the Colour value of that label (uint8, indexed by Label value).
LABEL_COLOUR_LUT: np.ndarray = np.zeros(max(Label) + 1, dtype=np.uint8)
for _label, _colour in LABEL_COLOURS.items():
    LABEL_COLOUR_LUT[_label] = _colour


def colours_from_labels(labels: np.ndarray) -> np.ndarray:
    """A classified image (uint8 Colour values, same shape) from a label image (uint8 Label values)."""
    labels = np.asarray(labels)
    if labels.dtype != np.uint8:
        raise ValueError(f"expected a uint8 label image, got dtype {labels.dtype}")
    if labels.size and int(labels.max()) >= len(LABEL_COLOUR_LUT):
        raise ValueError(f"label value {int(labels.max())} is not a sim.labels.Label")
    return LABEL_COLOUR_LUT[labels]
