"""The Vision module (report Chapter 3, Fig. 3.1): camera frame -> classified image, regions, lines, percepts.

    pose       camera pose from the measured joint angles         camera_geometry.py
    classify   colour table (Sec. 3.1)                             colour_table.py
    regions    one-pass region growing (Sec. 3.2)                  regions.py
    lines      Hough on white next to green (Sec. 3.3)             lines.py
    objects    rotated octagons, ball, goals, beacons, checks      objects.py, ball.py, landmarks.py
               (Sec. 3.4); robots from their uniforms              robots.py

Parameters: player/config/vision.toml, tables [regions], [lines], [objects] and [robots].
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from player.config_file import CONFIG_DIR, check, integer, read_toml
from player.config_file import from_table as config_from_table
from player.vision.camera_geometry import CameraPose
from player.vision.landmarks import beacon_candidates, goal_candidates, landmark_percepts
from player.vision.lines import LineConfig, LineDetector
from player.vision.objects import ObjectConfig, ball_candidates, ball_percept, field_region, level_regions
from player.vision.regions import RegionFinder
from player.vision.robots import RobotConfig, robot_candidates, robot_percepts
from protocol import robot
from protocol.messages import ClassifiedImage, LinePercepts, Percepts, Regions, SensorFrame

CONFIG_PATH = CONFIG_DIR / "vision.toml"
STAGES = ("pose", "classify", "regions", "lines", "objects")


class Classifier(Protocol):
    """What Vision needs of a colour table (player.vision.colour_table.ColourTable)."""

    def classify(self, yuv: np.ndarray) -> np.ndarray:
        """The Colour value (uint8, H x W) of every pixel of an H x W x 3 uint8 YUV image."""
        ...


@dataclass(frozen=True)
class RegionConfig:
    """Parameters of region finding (player/config/vision.toml, table [regions])."""

    min_area: int = integer(3, 1, 40000, "px")  # smaller regions are dropped (the minimum-area filter)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class VisionConfig:
    """All of Vision's parameters, one table each in player/config/vision.toml."""

    regions: RegionConfig = dataclasses.field(default_factory=RegionConfig)
    lines: LineConfig = dataclasses.field(default_factory=LineConfig)
    objects: ObjectConfig = dataclasses.field(default_factory=ObjectConfig)
    robots: RobotConfig = dataclasses.field(default_factory=RobotConfig)

    @classmethod
    def load(cls, path: str | Path = CONFIG_PATH) -> VisionConfig:
        """Read the file; ConfigError naming the file and the key if anything in it is wrong."""
        data = read_toml(path)
        source = str(path)
        return cls(
            config_from_table(RegionConfig, data, source, "regions"),
            config_from_table(LineConfig, data, source, "lines"),
            config_from_table(ObjectConfig, data, source, "objects"),
            config_from_table(RobotConfig, data, source, "robots"),
        )


@dataclass(frozen=True)
class VisionResult:
    """Every phase of one frame (Fig. 3.1); the classified image is None for a frame without an image."""

    classified: ClassifiedImage | None
    regions: Regions
    lines: LinePercepts
    percepts: Percepts
    pose: CameraPose
    timings: dict[str, float]  # ms per stage (STAGES)


class Vision:
    """Runs the vision pipeline on camera frames of protocol.robot's camera size."""

    def __init__(self, table: Classifier | None = None, config: VisionConfig | None = None) -> None:
        """`table`: the colour table used when process() is given none; `config`: defaults to vision.toml."""
        self.table = table
        self.config = config if config is not None else VisionConfig.load()
        width, height = robot.CAMERA_WIDTH, robot.CAMERA_HEIGHT
        self.shape = (height, width)
        self.regions = RegionFinder(width, height, self.config.regions.min_area)
        self.lines = LineDetector(width, height, self.config.lines)

    def process(self, frame: SensorFrame, table: Classifier | None = None) -> VisionResult:
        """Everything vision sees in `frame`, with `table` (or the one given at construction)."""
        table = table if table is not None else self.table
        if table is None:
            raise ValueError("Vision.process: no colour table")
        marks = [time.perf_counter()]
        pose = CameraPose.from_joints(frame.joints)
        marks.append(time.perf_counter())
        if frame.image is None:
            return self._empty(frame, pose)
        if frame.image.shape != (*self.shape, 3):
            raise ValueError(f"Vision.process: expected a {self.shape[0]} x {self.shape[1]} x 3 image, "
                             f"got {frame.image.shape}")
        classified = table.classify(frame.image)
        marks.append(time.perf_counter())
        return self._from_classified(frame, frame.image, classified, pose, marks)

    def process_classified(self, frame: SensorFrame, classified: np.ndarray) -> VisionResult:
        """The pipeline from a given classified image (e.g. the simulator's ground truth) instead of a table."""
        marks = [time.perf_counter()]
        pose = CameraPose.from_joints(frame.joints)
        marks.extend([time.perf_counter(), time.perf_counter()])
        image = frame.image if frame.image is not None else np.zeros((*self.shape, 3), np.uint8)
        return self._from_classified(frame, image, np.ascontiguousarray(classified, dtype=np.uint8), pose, marks)

    def _from_classified(
        self, frame: SensorFrame, image: np.ndarray, classified: np.ndarray, pose: CameraPose, marks: list[float]
    ) -> VisionResult:
        regions = dataclasses.replace(self.regions.find(classified), time=frame.time, frame=frame.frame)
        marks.append(time.perf_counter())
        lines = LinePercepts(frame.time, frame.frame, self.lines.detect(image, classified, pose))
        marks.append(time.perf_counter())
        percepts = self.objects(frame, classified, regions, pose)
        marks.append(time.perf_counter())
        timings = {stage: (b - a) * 1000 for stage, a, b in zip(STAGES, marks[:-1], marks[1:])}
        return VisionResult(
            ClassifiedImage(frame.time, frame.frame, classified), regions, lines, percepts, pose, timings
        )

    def objects(self, frame: SensorFrame, classified: np.ndarray, regions: Regions, pose: CameraPose) -> Percepts:
        """Sec. 3.4: rotate the regions, then the ball, the beacons, the goals among the rest, and the robots."""
        cfg = self.config.objects
        levelled = level_regions(regions, pose)
        region = field_region(regions, levelled, cfg)
        objects = []
        ball = ball_percept(ball_candidates(classified, regions, levelled, region, pose, cfg), cfg)
        if ball is not None:
            objects.append(ball)
        beacons = beacon_candidates(regions, levelled, pose, self.shape, cfg)
        found = landmark_percepts(beacons, cfg.beacon_min_probability)
        used = {i for c in beacons if c.probability >= cfg.beacon_min_probability for i in c.regions}
        goals = goal_candidates(regions, levelled, region, pose, self.shape, used, cfg)
        objects.extend(found)
        objects.extend(landmark_percepts(goals, cfg.goal_min_probability))
        objects.extend(robot_percepts(robot_candidates(classified, regions, levelled, pose, self.config.robots)))
        horizon = (pose.horizon_v(0.0), pose.horizon_v(float(self.shape[1] - 1)))
        return Percepts(frame.time, frame.frame, tuple(objects), horizon)

    def _empty(self, frame: SensorFrame, pose: CameraPose) -> VisionResult:
        empty = self.regions.find(np.zeros(self.shape, np.uint8))
        return VisionResult(
            None,
            dataclasses.replace(empty, time=frame.time, frame=frame.frame),
            LinePercepts(frame.time, frame.frame),
            Percepts(frame.time, frame.frame),
            pose,
            {stage: 0.0 for stage in STAGES},
        )
