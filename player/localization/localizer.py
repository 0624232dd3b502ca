"""What every localizer offers the Core: one update per camera frame, a reset, and (particle filters) samples.

Each localizer takes the same inputs and picks what it uses: S-Loc My Environment's estimates or
vision's percepts (its `input` option), MCL and SRL the percepts (a particle filter wants
independent observations, which ME's smoothed windows are not); all of them the seen lines and the
cumulative odometry. So the Core, a replay and a benchmark call every localizer the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from player.localization.landmarks import LandmarkMap
from player.localization.observations import ObservationBuilder
from protocol import field
from protocol.messages import Environment, LinePercepts, Particles, Percepts, Pose2D, PoseEstimate


@dataclass(frozen=True)
class Placement:
    """Where the rules say the robot was just put by hand (its kick-off place, in our team's frame: before a match
    and at half time) and how far to trust it: it may not be there (nobody carried it), so a localizer holds it
    beside its own estimate and lets the observations decide (`Localizer.seed`)."""

    x: float  # m
    y: float  # m
    theta: float  # rad
    share: float = 0.5  # 1: the part of a particle set drawn around the place; S-Loc's confidence in it
    spread: float = 0.3  # m: those particles' standard deviation in x and in y
    heading_spread: float = 0.3  # rad: their heading's


class Localizer(Protocol):
    """The interface of S-Loc, MCL and SRL."""

    name: str

    def update(
        self, environment: Environment | None, percepts: Percepts | None, lines: LinePercepts | None, odometry: Pose2D
    ) -> PoseEstimate:
        """Odometry update, then perception update, for one camera frame; the new estimate."""
        ...

    def reset(self, pose: PoseEstimate | None = None) -> None:
        """Start again from `pose` (its confidence says how sure), or knowing nothing (None)."""
        ...

    def use_map(self, landmarks: LandmarkMap) -> None:
        """Localize on `landmarks` from now on, keeping the estimate (turned, if the teams changed ends)."""
        ...

    def seed(self, place: Placement) -> None:
        """The robot may have been put at `place` (our frame): hold that beside the estimate, for the next
        updates' observations to choose between (the returned estimates show it from the next update on)."""
        ...

    def particles(self, time: float) -> Particles | None:
        """The current sample set (None for a localizer without one)."""
        ...


def frame_time(environment: Environment | None, percepts: Percepts | None, last: float | None) -> float:
    """The time of this frame's inputs (s): the percepts', else ME's, else the last one (else 0)."""
    if percepts is not None:
        return percepts.time
    if environment is not None:
        return environment.time
    return last if last is not None else 0.0


class OnLandmarkMap:
    """What every localizer does with its map: the landmarks, their observation builder and field segments,
    and, when the teams change ends, the pose (x, y, theta: floats or particle arrays) turned half a turn."""

    landmarks: LandmarkMap
    x: Any
    y: Any
    theta: Any

    def _set_map(self, landmarks: LandmarkMap) -> None:
        self.landmarks = landmarks
        self._builder = ObservationBuilder(landmarks)
        self._segments = landmarks.segments

    def use_map(self, landmarks: LandmarkMap) -> None:
        """Localize on `landmarks` from now on; on the other team's map (the ends changed) the pose turns too."""
        if landmarks.defending != self.landmarks.defending:  # the robot stays put; its frame turns half a turn
            self.x, self.y, self.theta = field.half_turn(self.x, self.y, self.theta)
        self._set_map(landmarks)
        self._map_changed()

    def _map_changed(self) -> None:
        """After use_map: bring what follows from the pose up to date."""
