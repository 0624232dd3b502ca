"""The Body interface: what the player drives. A simulated or a real robot implements it.

It has no ground truth: a real robot knows none, and no module may read it. A simulated body's truth
reaches the stations through the composition root alone (player/__main__.py, its truth monitor).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from protocol.messages import JointTargets, LinePercepts, Percepts, SensorFrame


@runtime_checkable
class Body(Protocol):
    """A robot body in lockstep with the player.

    `read()` advances the body to its next camera frame, executing the joint
    targets written so far (one per 8 ms motion frame; the last one is held when
    they run out), and returns what it senses then. `write()` queues targets for
    the motion frames that follow.
    """

    def read(self) -> SensorFrame:
        """Advance to the next camera frame and return what the robot senses."""
        ...

    def write(self, targets: JointTargets) -> None:
        """Queue joint targets, one row per 8 ms motion frame, in protocol.robot.JOINTS order."""
        ...

    def close(self) -> None:
        """Release the body's resources."""
        ...


class PerceptSource(Protocol):
    """Where the Core's percepts come from instead of vision: a sensor model of a simulated world (the in-process
    StandIn of `--sim-percepts`, a remote world's `--percepts model`). Called once a frame with that frame."""

    def __call__(self, frame: SensorFrame) -> tuple[Percepts, LinePercepts | None]:
        """The percepts and line percepts of `frame` (line percepts None: none this frame)."""
        ...
