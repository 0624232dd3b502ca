"""Offline re-processing: re-run player modules on a log's raw camera frames with other parameters.

Report Sec. 2.1: "Since each sub-module of the robot code is hardware independent, all
modules can be tested and debugged in the station." An offline module takes the
recorded messages of a frame (the raw camera image, and whatever else it needs:
joint angles for the camera's pose) and returns what it computes: a preview
image shown beside the recorded one, a line of summary, and messages for a second set
of monitors (the same panel classes as the live page's).

A module registers a factory in `OFFLINE_MODULES` under its name. Built in:

- `vision`: the player's whole vision (player.vision.vision.Vision, report Chapter 3) on
  the frame rebuilt from the log (image, measured joints), with another colour
  table, another vision.toml, or single parameters changed (`regions.min_area=8`); its
  classified image, regions, lines and percepts go to the second set of monitors.
- `colour_table`: only the colour classification (Sec. 3.1), with another table.

Localization registers here the same way once it can be re-run (`register_module`).
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from player.vision.colour_table import DEFAULT_TABLE_PATH, ColourTable, load_colour_table
from player.vision.colours import NUM_COLOURS, Colour
from player.vision.vision import CONFIG_PATH, Vision, VisionConfig
from protocol.messages import CameraImage, JointStates, SensorFrame
from protocol.schema import Message
from station.imaging import classified_rgb

#: Standard gravity along the body's up axis: what a standing robot's accelerometer reads (m/s^2).
GRAVITY = 9.81


@dataclass(frozen=True)
class OfflineResult:
    """What a module computed for one frame."""

    frame: int
    time: float  # s, log time of the frame
    preview: np.ndarray | None = None  # RGB H x W x 3, shown beside the recorded frame
    summary: str = ""
    messages: tuple[Message, ...] = ()  # for the second set of monitors
    recorded: np.ndarray | None = None  # RGB: what the log holds for the same view, if not the camera image


class OfflineModule(Protocol):
    """A re-runnable module: named parameters (text in, checked by `configure`), and `process` per frame."""

    name: str
    description: str
    trigger: str  # the message type that makes a frame (camera_image)
    needs: tuple[str, ...]  # other message types it reads (their newest before the trigger)

    @property
    def parameters(self) -> dict[str, str]: ...

    def configure(self, **values: object) -> None: ...

    def reset(self) -> None: ...

    def process(self, trigger: Message, latest: dict[str, Message]) -> OfflineResult: ...


OFFLINE_MODULES: dict[str, Callable[[], OfflineModule]] = {}


def register_module(name: str, factory: Callable[[], OfflineModule]) -> None:
    """Offer a module for offline runs (the station's Offline tab lists these)."""
    if name in OFFLINE_MODULES:
        raise ValueError(f"offline module {name!r} is registered twice")
    OFFLINE_MODULES[name] = factory


def sensor_frame(image: CameraImage, latest: dict[str, Message]) -> SensorFrame:
    """The SensorFrame the player had at this camera frame, rebuilt from a log: the image and the measured
    joints (joint_states of the same frame); the accelerometer as standing still (not logged)."""
    joints = latest.get(JointStates.TYPE)
    if not isinstance(joints, JointStates):
        raise ValueError("the log has no joint_states before this frame: the camera's pose needs the joint angles")
    return SensorFrame(
        time=image.time,
        frame=image.frame,
        image=image.image,
        joints=joints.positions,
        accel=np.array([0.0, 0.0, GRAVITY], np.float32),
    )


@dataclass
class ColourTableRerun:
    """Classify the recorded raw frames with a colour table: the shipped one, or a table file to compare."""

    name: str = "colour_table"
    description: str = "classify the raw frames with a colour table (report 3.1)"
    trigger: str = CameraImage.TYPE
    needs: tuple[str, ...] = ()
    _path: str = ""
    _table: ColourTable | None = None
    _lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def parameters(self) -> dict[str, str]:
        return {"table": self._path or str(DEFAULT_TABLE_PATH)}

    def configure(self, **values: object) -> None:
        """`table`: path of a colour table file ("" for the shipped one); ValueError naming what is wrong."""
        unknown = sorted(set(values) - {"table"})
        if unknown:
            raise ValueError(f"{self.name} has no parameter {', '.join(unknown)}; it has: table")
        path = str(values.get("table", self._path)).strip()
        table = load_colour_table(Path(path) if path else None)  # ColourTableError (a ValueError) names the file
        with self._lock:
            self._path, self._table = path, table

    def reset(self) -> None:
        """Nothing carries from frame to frame."""

    def process(self, trigger: Message, latest: dict[str, Message]) -> OfflineResult:
        assert isinstance(trigger, CameraImage)
        with self._lock:
            if self._table is None:
                self._table = load_colour_table(Path(self._path) if self._path else None)
            table = self._table
        classes = table.classify(trigger.image)
        counts = np.bincount(classes.ravel(), minlength=NUM_COLOURS)
        total = max(int(counts.sum()), 1)
        shares = [(Colour(c).name.lower(), int(n) * 100 / total) for c, n in enumerate(counts) if n]
        summary = ", ".join(f"{name} {share:.0f}%" for name, share in sorted(shares, key=lambda s: -s[1]))
        return OfflineResult(trigger.frame, trigger.time, classified_rgb(classes), summary)


VISION_SECTIONS = ("regions", "lines", "objects")  # the tables of vision.toml


class VisionRerun:
    """The player's vision on the recorded frames, with another colour table, config file or parameters."""

    name = "vision"
    description = "re-run vision (report Ch. 3): classified image, regions, lines, percepts"
    trigger = CameraImage.TYPE
    needs = (JointStates.TYPE,)

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._table_path, self._config_path = "", ""
        self._overrides: dict[str, object] = {}
        self._vision: Vision | None = None

    @property
    def parameters(self) -> dict[str, str]:
        shown = {"table": self._table_path or str(DEFAULT_TABLE_PATH), "config": self._config_path or str(CONFIG_PATH)}
        shown.update({key: str(value) for key, value in self._overrides.items()})
        return shown

    def configure(self, **values: object) -> None:
        """`table` (colour table file), `config` (a vision.toml), `SECTION.KEY=value` for one parameter of
        vision.toml (regions, lines, objects); ValueError (ConfigError) naming what is wrong."""
        table_path = str(values.pop("table", self._table_path)).strip()
        config_path = str(values.pop("config", self._config_path)).strip()
        if table_path == str(DEFAULT_TABLE_PATH):
            table_path = ""
        if config_path == str(CONFIG_PATH):
            config_path = ""
        overrides = {**self._overrides, **values}
        table = load_colour_table(Path(table_path) if table_path else None)
        config = VisionConfig.load(Path(config_path) if config_path else CONFIG_PATH)
        for key, value in overrides.items():
            section, _, field_name = key.partition(".")
            if section not in VISION_SECTIONS or not field_name:
                raise ValueError(
                    f"vision has no parameter {key!r}; it takes table, config and "
                    f"{', '.join(s + '.KEY' for s in VISION_SECTIONS)} (see vision.toml)"
                )
            part = getattr(config, section)
            if field_name not in {f.name for f in dataclasses.fields(part)}:
                names = ", ".join(f.name for f in dataclasses.fields(part))
                raise ValueError(f"vision.toml [{section}] has no {field_name!r}; it has {names}")
            config = dataclasses.replace(config, **{section: dataclasses.replace(part, **{field_name: value})})
        vision = Vision(table, config)
        with self._lock:
            self._table_path, self._config_path, self._overrides, self._vision = (
                table_path,
                config_path,
                overrides,
                vision,
            )

    def reset(self) -> None:
        """Vision keeps nothing from frame to frame."""

    def process(self, trigger: Message, latest: dict[str, Message]) -> OfflineResult:
        assert isinstance(trigger, CameraImage)
        with self._lock:
            if self._vision is None:
                self._vision = Vision(load_colour_table())
            vision = self._vision
        result = vision.process(sensor_frame(trigger, latest))
        out = tuple(m for m in (result.classified, result.regions, result.lines, result.percepts) if m is not None)
        preview = classified_rgb(result.classified.image) if result.classified is not None else None
        seen = ", ".join(f"{p.name} {p.distance:.2f} m" for p in result.percepts.objects) or "no objects"
        summary = (
            f"{seen}; {len(result.lines.lines)} lines, {len(result.regions.area)} regions, "
            f"{sum(result.timings.values()):.1f} ms"
        )
        return OfflineResult(trigger.frame, trigger.time, preview, summary, out)


register_module("vision", VisionRerun)
register_module("colour_table", ColourTableRerun)


class OfflineRunner:
    """Feeds one module from the replay's messages and hands each result to `on_result`.

    A frame runs once the module has what it needs of that frame: the replay gives a frame's
    messages in log order, the camera image first, so the trigger waits for the newest of each
    needed type at its time (or for the next trigger, or `flush()`, when the log lacks one).
    A module's error is reported, not raised.
    """

    def __init__(self, module: OfflineModule, on_result: Callable[[OfflineResult | str], None]) -> None:
        self.module = module
        self._on_result = on_result
        self._latest: dict[str, Message] = {}
        self._pending: Message | None = None
        self._lock = threading.Lock()
        self._run_lock = threading.Lock()  # one frame at a time (the replay's thread, the render thread)
        self.runs = 0
        self.errors = 0

    def reset(self) -> None:
        with self._lock:
            self._latest.clear()
            self._pending = None
        self.module.reset()

    def feed(self, message: Message) -> None:
        """Replay listener: note what the module needs, run a frame when it is complete."""
        run: list[Message | None] = []
        with self._lock:
            if message.TYPE in self.module.needs:
                self._latest[message.TYPE] = message
                if self._pending is not None and self._complete(self._pending):
                    run.append(self._pending)
                    self._pending = None
            elif message.TYPE == self.module.trigger:
                run.append(self._pending)  # a newer frame came: the older runs with what there is
                self._pending = message
                if self._complete(message):
                    run.append(message)
                    self._pending = None
        for trigger in run:
            self._run(trigger)

    def flush(self) -> None:
        """Run a waiting frame with what there is (the log may lack a type the module uses)."""
        with self._lock:
            ready, self._pending = self._pending, None
        self._run(ready)

    def _complete(self, trigger: Message) -> bool:
        t = getattr(trigger, "time", None)
        for name in self.module.needs:
            have = self._latest.get(name)
            if have is None or (t is not None and getattr(have, "time", t) < t):
                return False
        return True

    def _run(self, trigger: Message | None) -> None:
        if trigger is None:
            return
        with self._lock:
            latest = dict(self._latest)
        with self._run_lock:
            try:
                result: OfflineResult | str = self.module.process(trigger, latest)
                self.runs += 1
            except Exception as exc:  # a module's bug is what offline runs are for: show it, keep replaying
                self.errors += 1
                result = f"{self.module.name} raised {type(exc).__name__}: {exc}"
        self._on_result(result)


def module_names() -> list[str]:
    """The registered offline modules, in the order they were registered (the first is the default)."""
    return list(OFFLINE_MODULES)


def make_module(name: str) -> OfflineModule:
    """A new instance of a registered module (ValueError naming the modules if unknown)."""
    factory = OFFLINE_MODULES.get(name)
    if factory is None:
        raise ValueError(f"no offline module {name!r}; modules: {', '.join(module_names())}")
    return factory()
