"""The monitor streams of one camera frame: what the stations (and a recording) see of the player's modules.

Each message is made and published only while an outlet wants its stream (a monitor that is off costs the
player nothing). A stage that failed this frame gives None here and publishes nothing: its monitor shows the
last frame it worked in. The Core calls `publish_monitors` once a frame; its PlayerStatus is its own.
"""

from __future__ import annotations

from dataclasses import dataclass

from player.localization.switch import LocalizerSwitch
from player.motion.manager import MotionManager
from player.outlets import Sink
from player.planner.interface import Planner
from player.vision.vision import VisionResult
from protocol.messages import CameraImage, Environment, GameState, JointStates, Odometry, PlannerState, SensorFrame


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


def publish_monitors(outlet: Sink, m: FrameMonitors) -> None:
    """Publish to `outlet` each of the frame's monitor messages it wants."""
    frame = m.frame
    if frame.image is not None and outlet.wants(CameraImage.TYPE):
        outlet.publish(CameraImage(frame.time, frame.frame, frame.image))
    if outlet.wants(Odometry.TYPE):
        outlet.publish(Odometry(frame.time, m.motion.odometry))  # from the executed walk
    if outlet.wants(JointStates.TYPE):
        outlet.publish(JointStates(frame.time, frame.joints, m.motion.current.astype(frame.joints.dtype)))
    if outlet.wants(GameState.TYPE):
        outlet.publish(m.game)
    if m.vision is not None:  # the monitors of report Fig. 3.1
        for message in (m.vision.classified, m.vision.regions, m.vision.percepts, m.vision.lines):
            if message is not None and outlet.wants(message.TYPE):
                outlet.publish(message)
    if m.environment is not None and outlet.wants(Environment.TYPE):
        outlet.publish(m.environment)
    for message in m.localization.monitor(outlet.wants):  # pose_estimate, particles
        outlet.publish(message)
    state = m.planner.state
    if state is not None and outlet.wants(PlannerState.TYPE):
        outlet.publish(state)
