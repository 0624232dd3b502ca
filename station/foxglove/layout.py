"""The Foxglove layout shipped with the project (station/foxglove/layout.json), built with the SDK's layouts.

    python -m station.foxglove.layout      # rewrites station/foxglove/layout.json from this file

Left: the camera with the percepts, lines and regions over it, and the classified image. Middle: the 3D field
(the field, the robot at truth and at its estimate, the particles, the camera placed by /tf). Right: plots of
the numbers (Core time, real-time factor, walk speed, the localizer's confidence) and the log. The layout names
topics of player.foxglove.conversions and protocol.foxglove_scene; tests/test_foxglove.py checks the shipped file
against this one and every topic it names against the conversions.
"""

from __future__ import annotations

import json
from pathlib import Path

import foxglove.layouts as fl

from player.foxglove import conversions as c
from protocol.foxglove_scene import FIELD_FRAME, FIELD_TOPIC, TRUTH_TOPIC

LAYOUT_PATH = Path(__file__).with_name("layout.json")


def _plot(title: str, series: list[tuple[str, str]]) -> fl.SplitItem:
    paths = [fl.PlotSeries(value=f"{topic}.{name}") for topic, name in series]
    return fl.SplitItem(content=fl.PlotPanel(title=title, config=fl.PlotConfig(paths=paths, show_legend=True)))


def layout() -> fl.Layout:
    """The project's Foxglove layout: a camera, a 3D panel, plots and a log panel."""
    overlays = (c.PERCEPTS_TOPIC, c.LINES_TOPIC, c.REGIONS_TOPIC)
    camera = fl.ImagePanel(
        title="camera",
        config=fl.ImageConfig(
            image_mode=fl.ImageModeConfig(
                image_topic=c.IMAGE_TOPIC,
                calibration_topic=c.CALIBRATION_TOPIC,
                annotations={topic: fl.ImageAnnotationSettings(visible=True) for topic in overlays},
            )
        ),
    )
    classified = fl.ImagePanel(
        title="classified",
        config=fl.ImageConfig(image_mode=fl.ImageModeConfig(image_topic=c.CLASSIFIED_TOPIC)),
    )
    scene_topics = (FIELD_TOPIC, TRUTH_TOPIC, c.ESTIMATE_TOPIC)
    topics: dict = {topic: fl.BaseRendererSceneUpdateTopicSettings(visible=True) for topic in scene_topics}
    topics[c.PARTICLES_TOPIC] = fl.BaseRendererPosesTopicSettings(visible=True, type="arrow")
    topics[c.CALIBRATION_TOPIC] = fl.BaseRendererCameraTopicSettings(visible=True)
    field = fl.ThreeDeePanel(title="field", config=fl.ThreeDeeConfig(fixed_frame=FIELD_FRAME, topics=topics))
    numbers = fl.SplitContainer(
        direction="column",
        items=[
            _plot(
                "Core time (ms), real-time factor", [(c.STATUS_TOPIC, "core_ms"), (c.STATUS_TOPIC, "real_time_factor")]
            ),
            _plot(
                "walk speed (m/s, rad/s)", [(c.WALK_TOPIC, "forward"), (c.WALK_TOPIC, "left"), (c.WALK_TOPIC, "turn")]
            ),
            _plot("localization confidence", [(c.LOCALIZATION_TOPIC, "confidence")]),
            fl.SplitItem(content=fl.LogPanel(title="log", config=fl.LogConfig(topic_to_render=c.LOG_TOPIC))),
        ],
    )
    images = fl.SplitContainer(
        direction="column", items=[fl.SplitItem(content=camera), fl.SplitItem(content=classified)]
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[
                fl.SplitItem(proportion=1, content=images),
                fl.SplitItem(proportion=2, content=field),
                fl.SplitItem(proportion=1, content=numbers),
            ],
        )
    )


def layout_json() -> str:
    """The layout as the shipped file holds it (indented JSON, a newline at the end)."""
    return json.dumps(json.loads(layout().to_json()), indent=2) + "\n"


if __name__ == "__main__":
    LAYOUT_PATH.write_text(layout_json(), "utf-8")
    print(f"wrote {LAYOUT_PATH}")
