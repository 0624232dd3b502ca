"""The robots My Environment remembers (issue 15): dynamic objects of which there are many of one name.

ME's windows (my_environment.py) hold one object per (kind, name); robots come several to a colour, so
each robot seen is a track of its own: a robot-frame position, moved by the odometry every frame as ME's
records are (erratum 4), corrected by the percepts of its colour that fall within its gate, and forgotten
`memory` s after it was last seen. A percept no track takes starts a new one; at most `max_tracks` are
kept (the oldest goes first), so bad input cannot grow memory, and what is turned away is counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from player.config_file import CONFIG_DIR, check, integer, load, number
from player.localization.odometry import NO_MOTION, Motion
from protocol.messages import EnvironmentObject, Percept

ROBOT = "robot"  # Percept.kind of a robot (player.vision.robots.KIND)
COLOURS = ("red", "blue")  # Percept.name of a robot: its uniform


@dataclass(frozen=True)
class SeenRobotsParams:
    """How robots are remembered (player/config/me.toml, table [robots])."""

    memory: float = number(2.0, 0.0, 60.0, "s")  # a robot not seen for this long is forgotten
    gate: float = number(0.35, 0.01, 5.0, "m")  # a percept this near a track (plus gate_ratio of its distance)...
    gate_ratio: float = number(0.15, 0.0, 1.0, "1")  # ... is that robot again
    blend: float = number(0.6, 0.0, 1.0, "1")  # weight of a new percept against the track's position
    max_tracks: int = integer(8, 1, 64, "tracks")  # robots remembered at once (the field holds 7 others)

    def __post_init__(self) -> None:
        check(self)

    @classmethod
    def load(cls, path: str | Path = CONFIG_DIR / "me.toml") -> SeenRobotsParams:
        """The [robots] table of a TOML file; ConfigError names the file and key of any problem."""
        return load(cls, path, "robots")


@dataclass
class _Track:
    colour: str
    x: float  # m, robot frame
    y: float
    seen: float  # s, when last seen
    confidence: float  # of the last percept
    records: int  # percepts taken


class SeenRobots:
    """Tracks of the robots seen: `update(percepts, motion, time)` once per camera frame -> EnvironmentObjects."""

    def __init__(self, params: SeenRobotsParams | None = None) -> None:
        self.params = params if params is not None else SeenRobotsParams()
        self.tracks: list[_Track] = []
        self.refused = 0  # robot percepts not taken: unknown colour, values not finite, distance < 0
        self.evicted = 0  # tracks dropped to make room (more robots than max_tracks)

    def update(self, percepts: tuple[Percept, ...], motion: Motion, time: float) -> tuple[EnvironmentObject, ...]:
        """Move the tracks by `motion`, take this frame's robot percepts, forget the stale; the robots remembered."""
        p = self.params
        if motion != NO_MOTION:
            ct, st = math.cos(motion.turn), math.sin(motion.turn)
            for t in self.tracks:  # ME's record transform (erratum 4), in Cartesian form
                c, s = t.x - motion.forward, t.y - motion.left
                t.x, t.y = ct * c + st * s, -st * c + ct * s
        taken: set[int] = set()
        for seen in percepts:
            if seen.kind != ROBOT:
                continue
            if seen.name not in COLOURS or not (
                math.isfinite(seen.distance) and math.isfinite(seen.bearing) and seen.distance >= 0.0
            ):
                self.refused += 1
                continue
            x, y = seen.distance * math.cos(seen.bearing), seen.distance * math.sin(seen.bearing)
            track = self._nearest(seen.name, x, y, seen.distance, taken)
            if track is None:
                if len(self.tracks) >= p.max_tracks:
                    self.tracks.remove(min(self.tracks, key=lambda t: t.seen))
                    self.evicted += 1
                track = _Track(seen.name, x, y, time, seen.confidence, 0)
                self.tracks.append(track)
            else:
                track.x += p.blend * (x - track.x)
                track.y += p.blend * (y - track.y)
            track.seen, track.confidence, track.records = time, seen.confidence, track.records + 1
            taken.add(id(track))
        self.tracks = [t for t in self.tracks if time - t.seen <= p.memory]
        return tuple(
            EnvironmentObject(
                ROBOT,
                t.colour,
                math.hypot(t.x, t.y),
                math.atan2(t.y, t.x),
                t.confidence * (1.0 - (time - t.seen) / p.memory if p.memory > 0 else 1.0),
                t.records,
                time - t.seen,
            )
            for t in self.tracks
        )

    def _nearest(self, colour: str, x: float, y: float, distance: float, taken: set[int]) -> _Track | None:
        """The track of `colour` nearest (x, y) within the gate, not yet corrected this frame; None if none."""
        gate = self.params.gate + self.params.gate_ratio * distance
        best, best_d = None, gate
        for t in self.tracks:
            d = math.hypot(t.x - x, t.y - y)
            if t.colour == colour and id(t) not in taken and d <= best_d:
                best, best_d = t, d
        return best
