"""SimConfig: the simulator's settings, validated; every error names the bad field."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from protocol import field
from protocol.robot import MOTION_FRAME


class ConfigFieldError(ValueError):
    """A field of a settings dataclass is out of range; the message is `SETTINGS.field: text`, `field` names it."""

    settings = "settings"  # the dataclass's name (each subclass its own)

    def __init__(self, name: str, text: str) -> None:
        super().__init__(f"{self.settings}.{name}: {text}")
        self.field = name
        self.text = text


class SimConfigError(ConfigFieldError):
    """A SimConfig field is out of range; `field` names it."""

    settings = "SimConfig"


@dataclass(frozen=True)
class SimConfig:
    """Settings of one simulated robot and its world. Units: SI; image levels are 0..255."""

    seed: int = 0  # seeds every random stream (image noise, accelerometer)
    # Hz, physics steps per second; 8 ms motion frames need a multiple of 125. DESIGN.md asks for 500 Hz
    # or 1 kHz; the default is lower because PyBullet's stepSimulation alone, with this 18-joint
    # position-controlled robot, runs at only about 20x real time at 500 Hz (about 95 us a step, 40 of
    # them the 18 joint motors), so SimBody without camera makes 19-21x there, on the edge of the 20x
    # goal, and about 38x at 250 Hz (tests/bench/sim_rtf.py). Standing and a simple open-loop trot
    # behave alike at 250, 500 and 1000 Hz (gains are scaled with the rate).
    physics_hz: int = 250
    solver_iterations: int = 10  # constraint solver iterations per physics step
    camera: bool = True  # False: no rendering, SensorFrame.image is None (fast runs)
    distortion: float = 1.0  # strength of the radial colour distortion; 0 = clean image
    noise_sigma: float = 2.0  # image levels, standard deviation of the per-pixel sensor noise
    accel_noise: float = 0.05  # m/s^2, standard deviation of the accelerometer noise
    start_pose: tuple[float, float, float] = (-1.0, 0.0, 0.0)  # m, m, rad: robot pose, field frame
    ball: tuple[float, float] = (0.0, 0.0)  # m, ball position, field frame

    def __post_init__(self) -> None:
        _check_int(self, "seed", 0, 2**63 - 1)
        _check_int(self, "physics_hz", 125, 4000)
        if self.physics_hz % round(1.0 / MOTION_FRAME):
            raise SimConfigError(
                "physics_hz", f"must be a multiple of 125 Hz (8 ms motion frames), got {self.physics_hz}"
            )
        _check_int(self, "solver_iterations", 1, 1000)
        if not isinstance(self.camera, bool):
            raise SimConfigError("camera", f"must be a bool, got {self.camera!r}")
        for name, hi in (
            ("distortion", 5.0),
            ("noise_sigma", 64.0),
            ("accel_noise", 10.0),
        ):
            _check_float(self, name, 0.0, hi)
        hx, hy = field.CARPET_LENGTH / 2, field.CARPET_WIDTH / 2
        _check_vector(self, "start_pose", ((-hx, hx), (-hy, hy), (-2 * math.pi, 2 * math.pi)))
        _check_vector(self, "ball", ((-hx, hx), (-hy, hy)))

    def replace(self, **changes: object) -> SimConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


def _check_int(cfg: SimConfig, name: str, lo: int, hi: int) -> None:
    value = getattr(cfg, name)
    if not isinstance(value, int) or isinstance(value, bool):
        raise SimConfigError(name, f"must be an int, got {value!r}")
    if not lo <= value <= hi:
        raise SimConfigError(name, f"must be in {lo}..{hi}, got {value}")


def _check_number(name: str, value: object, lo: float, hi: float) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SimConfigError(name, f"must be a finite number, got {value!r}")
    if not lo <= value <= hi:
        raise SimConfigError(name, f"must be in {lo:g}..{hi:g}, got {value:g}")


def _check_float(cfg: SimConfig, name: str, lo: float, hi: float) -> None:
    _check_number(name, getattr(cfg, name), lo, hi)


def _check_vector(cfg: SimConfig, name: str, ranges: tuple[tuple[float, float], ...]) -> None:
    value = getattr(cfg, name)
    if not isinstance(value, (tuple, list)) or len(value) != len(ranges):
        raise SimConfigError(name, f"must be {len(ranges)} numbers, got {value!r}")
    for i, (v, (lo, hi)) in enumerate(zip(value, ranges)):
        _check_number(f"{name}[{i}]", v, lo, hi)
