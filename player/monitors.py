"""The monitor streams of one camera frame: what the stations (and a recording) see of the player's modules.

Each message is made and published only while an outlet wants its stream (a monitor that is off costs the
player nothing); the outlet is asked once for all of them, and takes the frame's messages in one go. A stage
that failed this frame gives None here and publishes nothing: its monitor shows the last frame it worked in.
The Core calls `publish_monitors` once a frame; its PlayerStatus is its own.
"""

from __future__ import annotations

from dataclasses import dataclass

from player.localization.switch import LocalizerSwitch
from player.motion.manager import MotionManager
from player.outlets import FrameOutlet
from player.planner.interface import Planner
from player.vision.vision import VisionResult
from protocol.messages import (
    CameraImage,
    ClassifiedImage,
    Environment,
    GameState,
    JointStates,
    LinePercepts,
    Odometry,
    Particles,
    Percepts,
    PlannerState,
    PoseEstimate,
    Regions,
    SensorFrame,
)
from protocol.schema import Message

#: The streams of a frame's monitors, in the order they are published.
MONITOR_STREAMS = (
    CameraImage.TYPE,
    Odometry.TYPE,
    JointStates.TYPE,
    GameState.TYPE,
    ClassifiedImage.TYPE,
    Regions.TYPE,
    Percepts.TYPE,
    LinePercepts.TYPE,
    Environment.TYPE,
    PoseEstimate.TYPE,
    Particles.TYPE,
    PlannerState.TYPE,
)


@dataclass(frozen=True)
class FrameMonitors:
    """One frame's outputs (None: the stage failed this frame) and the modules whose own state is shown."""

    frame: SensorFrame
    game: GameState
    vision: VisionResult | None
    environment: Environment | None
    motion: MotionManager  # odometry and the joint targets sent
    localization: LocalizerSwitch  # the estimate and a particle filter's samples
    planner: Planner  # the planner's state (the multi-layer planner's monitor)


def publish_monitors(outlet: FrameOutlet, m: FrameMonitors) -> None:
    """Publish to `outlet` each of the frame's monitor messages it wants, together (asked and sent in one go)."""
    wanted = outlet.wanted(MONITOR_STREAMS)
    if not wanted:
        return
    frame = m.frame
    messages: list[Message] = []
    if frame.image is not None and CameraImage.TYPE in wanted:
        messages.append(CameraImage(frame.time, frame.frame, frame.image))
    if Odometry.TYPE in wanted:
        messages.append(Odometry(frame.time, m.motion.odometry))  # from the executed walk
    if JointStates.TYPE in wanted:
        messages.append(JointStates(frame.time, frame.joints, m.motion.current.astype(frame.joints.dtype)))
    if GameState.TYPE in wanted:
        messages.append(m.game)
    if m.vision is not None:  # the monitors of report Fig. 3.1
        for message in (m.vision.classified, m.vision.regions, m.vision.percepts, m.vision.lines):
            if message is not None and message.TYPE in wanted:
                messages.append(message)
    if m.environment is not None and Environment.TYPE in wanted:
        messages.append(m.environment)
    messages.extend(m.localization.monitor(wanted.__contains__))  # pose_estimate, particles
    state = m.planner.state
    if state is not None and PlannerState.TYPE in wanted:
        messages.append(state)
    outlet.publish_all(messages)
