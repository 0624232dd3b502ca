"""Localization on the 3D field: the estimate and its confidence, My Environment's objects, MCL/SRL particles.

Beside the ground-truth robot FieldView draws, this panel adds, under /field/localization:

- the estimate: a cyan heading arrow and a ring whose radius grows as the confidence falls
  (RING_SURE when fully confident, RING_UNSURE at confidence 0);
- My Environment's objects: dots placed from the *estimated* pose, so they sit on their
  landmarks exactly when the robot's belief is right (cyan: landmarks, orange: the ball);
- the particles of MCL or SRL as purple dots (the first MAX_PARTICLES of the set).

Its GUI (the "Localization" tab) has a localizer dropdown that sends `set_localizer {name}` and a
line with the estimate, its confidence and, when ground truth arrives, its error.

The player estimates in its own team's frame (+x towards the goal it attacks), which its messages
name (`defending`); the field, the ground truth and the simulator are in the frame of the team
defending the yellow goal. So the estimate and the particles of a team defending the sky-blue goal
are turned half a turn (protocol.field.team_frame) before they are drawn or compared with the truth.
"""

from __future__ import annotations

import math

import numpy as np
import viser
import viser.transforms as vtf

from player.localization.switch import LOCALIZERS
from protocol import field as F
from protocol.angles import wrap
from protocol.messages import Environment, GroundTruth, Particles, Pose2D, PoseEstimate
from protocol.schema import Message
from station.panels.base import Panel
from station.panels.field_marks import object_on_field, ring_segments
from station.panels.html import note
from station.panels.sender import CommandFn, CommandSender

LABELS = {"sloc": "S-Loc on My Environment", "sloc_raw": "S-Loc on raw percepts", "mcl": "MCL", "srl": "SRL"}
ESTIMATE = (0, 200, 230)  # RGB
LANDMARK = ESTIMATE  # ME's landmarks are part of the belief: the estimate's colour
BALL = (255, 110, 0)
PARTICLE = (150, 60, 200)
RING_SURE, RING_UNSURE = 0.08, 0.6  # m, ring radius at confidence 1 and 0
Z = 0.012  # m, just above the lines
MAX_PARTICLES = 1000


class LocalizationView(Panel):
    """Draws pose_estimate, environment and particles on the field; the localizer dropdown sends set_localizer."""

    message_types = (PoseEstimate.TYPE, Environment.TYPE, Particles.TYPE, GroundTruth.TYPE)

    def __init__(self, server: viser.ViserServer, command: CommandFn | None, root: str = "/field/localization") -> None:
        super().__init__()
        scene = self._scene = server.scene
        self._root = root
        self._estimate: PoseEstimate | None = None
        self._truth: GroundTruth | None = None
        self.dropdown = server.gui.add_dropdown(
            "Localizer",
            LOCALIZERS,
            initial_value="sloc",
            disabled=command is None,
            hint="S-Loc on My Environment, S-Loc on raw percepts, MCL or SRL (set_localizer)",
        )
        self._line = server.gui.add_html(note("no estimate yet"))
        self._feedback = server.gui.add_html(note("" if command else "replay: the localizer cannot be switched"))
        self._sender = CommandSender(command, lambda text: setattr(self._feedback, "content", note(text)))
        self._syncing = False  # the dropdown follows the player's localizer without sending it back
        self.dropdown.on_update(lambda _event: self._select())
        server.gui.add_html(
            note(
                "cyan: estimate (ring: the less sure, the wider) and ME's landmarks seen from it "
                "\u00b7 orange dot: ME's ball \u00b7 purple: particles"
            )
        )
        self.pose = scene.add_frame(f"{root}/estimate", show_axes=False, visible=False)
        arrow = np.array(
            [[(0.0, 0.0, Z), (0.5, 0.0, Z)], [(0.5, 0.0, Z), (0.4, 0.07, Z)], [(0.5, 0.0, Z), (0.4, -0.07, Z)]],
            np.float32,
        )
        scene.add_line_segments(f"{root}/estimate/heading", points=arrow, colors=ESTIMATE, thickness=0.03)
        self.ring = scene.add_line_segments(
            f"{root}/estimate/ring", points=ring_segments(RING_UNSURE, Z), colors=ESTIMATE, thickness=0.02
        )
        self.objects = scene.add_point_cloud(
            f"{root}/objects",
            points=np.zeros((1, 3), np.float32),
            colors=LANDMARK,
            point_size=0.12,
            point_shape="circle",
            visible=False,
        )
        self.particles = scene.add_point_cloud(
            f"{root}/particles",
            points=np.zeros((1, 3), np.float32),
            colors=PARTICLE,
            point_size=0.018,
            point_shape="circle",
            visible=False,
        )
        self._ring_radius = RING_UNSURE

    def _select(self) -> None:
        if not self._syncing:
            self._sender.send("set_localizer", lambda: {"name": self.dropdown.value})

    @property
    def text(self) -> str:
        """The estimate line as shown (for tests)."""
        return self._line.content

    def forget(self) -> None:
        super().forget()
        with self._lock:
            self._estimate = self._truth = None

    def draw(self, latest: dict[str, Message]) -> None:
        estimate, truth = latest.get(PoseEstimate.TYPE), latest.get(GroundTruth.TYPE)
        with self._lock:
            if isinstance(truth, GroundTruth):
                self._truth = truth
            if isinstance(estimate, PoseEstimate):
                self._estimate = estimate
            estimate, truth = self._estimate, self._truth
        if estimate is None:
            return
        if estimate.defending not in F.GOALS:  # a player of another version: no frame to draw it in
            self._line.content = note(f"estimate in an unknown frame (defending {estimate.defending!r})")
            return
        on_field = Pose2D(*F.team_frame(estimate.x, estimate.y, estimate.theta, estimate.defending))
        if PoseEstimate.TYPE in latest:
            self._draw_estimate(estimate, on_field, truth)
        environment = latest.get(Environment.TYPE)
        if isinstance(environment, Environment):
            self._draw_objects(environment, on_field)
        particles = latest.get(Particles.TYPE)
        if isinstance(particles, Particles) and particles.defending in F.GOALS:
            self._draw_particles(particles)
        if estimate.localizer not in ("mcl", "srl"):
            self.particles.visible = False

    def _draw_estimate(self, e: PoseEstimate, on_field: Pose2D, truth: GroundTruth | None) -> None:
        """The estimate `e` drawn where it is on the field (`on_field`); the line shows it as the player says."""
        self.pose.position = (on_field.x, on_field.y, 0.0)
        self.pose.wxyz = vtf.SO3.from_z_radians(on_field.theta).wxyz
        self.pose.visible = True
        radius = RING_SURE + (RING_UNSURE - RING_SURE) * (1.0 - min(1.0, max(0.0, e.confidence)))
        if abs(radius - self._ring_radius) > 0.01:
            self._ring_radius = radius
            self.ring.points = ring_segments(radius, Z)
        label = LABELS.get(e.localizer, e.localizer)
        parts = [
            f"{label}: x {e.x:+.2f} m, y {e.y:+.2f} m, \u03b8 {math.degrees(e.theta):+.0f}\u00b0",
            f"confidence {e.confidence:.2f}",
        ]
        if e.defending != F.YELLOW:
            parts.append(f"defending {e.defending} (its frame: the field turned half a turn)")
        if truth is not None:
            error = math.hypot(on_field.x - truth.robot.x, on_field.y - truth.robot.y)
            turn = math.degrees(abs(wrap(on_field.theta - truth.robot.theta)))
            parts.append(f"error {error:.2f} m, {turn:.0f}\u00b0")
        html = note(" \u00b7 ".join(parts))
        if html != self._line.content:
            self._line.content = html
        if e.localizer != self.dropdown.value and e.localizer in LOCALIZERS:
            self._syncing = True  # viser runs on_update at once, in this thread
            try:
                self.dropdown.value = e.localizer
            finally:
                self._syncing = False

    def _draw_objects(self, env: Environment, e: Pose2D) -> None:
        if not env.objects:
            self.objects.visible = False
            return
        points, colours = [], []
        for o in env.objects:
            points.append((*object_on_field(e.x, e.y, e.theta, o.distance, o.bearing), Z))
            colours.append(BALL if o.kind == "ball" else LANDMARK)
        self.objects.points = np.array(points, np.float32)
        self.objects.colors = np.array(colours, np.uint8)
        self.objects.visible = True

    def _draw_particles(self, p: Particles) -> None:
        n = min(MAX_PARTICLES, p.x.shape[0])
        if n == 0:
            self.particles.visible = False
            return
        x, y, _ = F.team_frame(p.x[:n], p.y[:n], p.theta[:n], p.defending)
        points = np.stack([x, y, np.full(n, Z, np.float32)], axis=1).astype(np.float32)
        self.particles.points = points
        self.particles.visible = True
