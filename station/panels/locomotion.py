"""The locomotion test panel (report Sec. 2.1): drive the walk, tune its parameters and play special actions.

Everything goes to the player as commands through the link: `walk`, `release_motion`,
`set_walk_params`, `reset_walk_params`, `save_walk_params`, `get_walk_params`, `special_action`.
The head has its own controls (the Head folder, station.panels.head), which this panel does not repeat.

Live plots: commanded (what this panel sent) against measured speed (from the simulator's ground truth,
or the player's odometry without it), and one leg's joint angles, measured and target. A picture
shows the current swing loci of a front and a rear paw, computed here with the player's own walk
engine for the parameters and request on the panel.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from typing import Any

import cv2
import numpy as np
import viser
import viser.uplot

from player.motion.walk import WalkEngine, WalkVelocity
from player.motion.walk_params import (
    CHOICES,
    REPORT_PARAMETERS,
    WalkConfigError,
    WalkParams,
    load_walk_params,
    params_from_mapping,
)
from protocol.angles import wrap
from protocol.messages import GroundTruth, JointStates, Odometry, Pose2D
from protocol.robot import JOINT_INDEX, LEG_JOINTS, LEGS
from protocol.schema import Message
from station.link import LinkState
from station.panels.base import Panel
from station.panels.html import note
from station.panels.line_plot import add_line_plot
from station.panels.sender import CommandFn, CommandSender

PLOT_SECONDS = 20.0  # s of history in the plots
SPEED_WINDOW = 0.5  # s, measured speed = displacement over this window
LIMITS = {"forward": 0.5, "left": 0.4, "turn": 4.0}  # m/s, m/s, rad/s: the sliders' ends (walk_params' widest)
LOCUS_SIZE = (320, 150)  # px, the locus picture (width, height)
LOCUS_PREVIEW_SPEED = 0.15  # m/s forward, drawn when the sliders stand at zero


class LocomotionPanel(Panel):
    """Walk sliders, gait/locus/parameters with apply/reset/save, special-action buttons, plots and locus picture."""

    message_types = (JointStates.TYPE, GroundTruth.TYPE, Odometry.TYPE)

    def __init__(self, server: viser.ViserServer, command: CommandFn | None) -> None:
        super().__init__()
        self.server = server
        disabled = command is None
        self._feedback = server.gui.add_html(note("locomotion: not commanded yet" if command else "replay: no player"))
        self._sender = CommandSender(command, lambda text: setattr(self._feedback, "content", note(text)))
        self._history_lock = threading.Lock()
        self._commanded = (0.0, 0.0, 0.0)  # what the sliders last sent (m/s, m/s, rad/s)
        self._speeds: deque[tuple[float, ...]] = deque()  # (t, cmd f, meas f, cmd l, meas l, cmd turn, meas turn)
        self._joints: deque[tuple[float, ...]] = deque()  # (t, 3 measured, 3 targets) of the chosen leg
        self._poses: deque[tuple[float, Pose2D]] = deque()  # for the measured speed
        self._truth_seen = False
        self._player_params: dict[str, Any] | None = load_walk_params().values()  # this tree's walk.toml until read

        with server.gui.add_folder("Walk request"):
            self.forward = server.gui.add_slider(
                "Forward (m/s)", -LIMITS["forward"], LIMITS["forward"], 0.01, 0.0, disabled=disabled
            )
            self.left = server.gui.add_slider(
                "Sideways, left + (m/s)", -LIMITS["left"], LIMITS["left"], 0.01, 0.0, disabled=disabled
            )
            self.turn = server.gui.add_slider(
                "Turn, CCW + (rad/s)", -LIMITS["turn"], LIMITS["turn"], 0.05, 0.0, disabled=disabled
            )
            self.stop = server.gui.add_button("Stop", disabled=disabled, hint="all three to zero: the robot stands")
            self.release = server.gui.add_button("Give back to planner", disabled=disabled)
        for slider in (self.forward, self.left, self.turn):
            slider.on_update(lambda _event: self._send_walk())
        self.stop.on_click(lambda _event: self.stop_walking())
        self.release.on_click(lambda _event: self._sender.send("release_motion", dict))

        #: Set once the inputs show the player's parameters (read on each connection, on a thread of its own).
        self.params_read = threading.Event()
        with server.gui.add_folder("Walk parameters", expand_by_default=False):
            start = self._player_params
            self.gait = server.gui.add_dropdown("Gait", CHOICES["gait"], initial_value=start["gait"], disabled=disabled)
            self.locus = server.gui.add_dropdown(
                "Locus", CHOICES["locus"], initial_value=start["locus"], disabled=disabled
            )
            self.numbers: dict[str, viser.GuiNumberHandle[Any]] = {}
            for key, spec in REPORT_PARAMETERS.items():
                step = 1 if spec.integer else 0.001
                initial = self._player_params[key]
                self.numbers[key] = server.gui.add_number(
                    f"{key} ({spec.unit})",
                    initial,
                    min=spec.lower,
                    max=spec.upper,
                    step=step,
                    disabled=disabled,
                    hint=f"{spec.text}; {spec.lower:g}..{spec.upper:g} {spec.unit}",
                )
            self.apply_button = server.gui.add_button(
                "Apply", disabled=disabled, hint="set_walk_params with the values above"
            )
            self.reset = server.gui.add_button("Reset", disabled=disabled, hint="the player's walk.toml values")
            self.reload = server.gui.add_button("Read from player", disabled=disabled)
            self.path = server.gui.add_text(
                "Save to", "", disabled=disabled, hint="a .toml path on the player; empty: its walk.toml"
            )
            self.save = server.gui.add_button("Save to file", disabled=disabled)
        self.apply_button.on_click(lambda _event: self.apply())
        self.reset.on_click(lambda _event: self.reset_params())
        self.reload.on_click(lambda _event: self.read_params())
        self.save.on_click(lambda _event: self.save_to_file())
        for handle in (self.gait, self.locus, *self.numbers.values()):
            handle.on_update(lambda _event: self._draw_locus())

        self._actions_folder = server.gui.add_folder("Special actions")
        with self._actions_folder:
            self._actions_note = server.gui.add_html(note("the player's actions appear here once connected"))
        self.action_buttons: dict[str, viser.GuiButtonHandle] = {}
        self._disabled = disabled

        server.gui.add_html(note("head: the Head controls on the left (tilt, pan, nod, scan)"))
        self.speed_plot = add_line_plot(
            server.gui,
            "speed: forward, left (m/s), turn (rad/s); commanded dashed",
            (
                viser.uplot.Series(label="t (s)"),
                viser.uplot.Series(label="fwd cmd", stroke="#1f77b4", dash=(4, 4)),
                viser.uplot.Series(label="fwd", stroke="#1f77b4"),
                viser.uplot.Series(label="left cmd", stroke="#2ca02c", dash=(4, 4)),
                viser.uplot.Series(label="left", stroke="#2ca02c"),
                viser.uplot.Series(label="turn cmd", stroke="#d62728", dash=(4, 4)),
                viser.uplot.Series(label="turn", stroke="#d62728"),
            ),
        )
        self.leg = server.gui.add_dropdown("Plotted leg", LEGS, initial_value="lf")
        self.leg.on_update(lambda _event: self._clear_joints())
        self.joint_plot = add_line_plot(
            server.gui,
            "joint angles (deg), targets dashed",
            (
                viser.uplot.Series(label="t (s)"),
                *(viser.uplot.Series(label=j, stroke=c) for j, c in zip(LEG_JOINTS, ("#1f77b4", "#2ca02c", "#d62728"))),
                *(
                    viser.uplot.Series(label=f"{j} target", stroke=c, dash=(4, 4))
                    for j, c in zip(LEG_JOINTS, ("#1f77b4", "#2ca02c", "#d62728"))
                ),
            ),
        )
        self.locus_image = server.gui.add_image(self._locus_picture(None), label="swing loci (side view)", format="png")
        self._locus_note = server.gui.add_html(note("loci: this station's walk.toml until read from the player"))
        self._draw_locus()

    # --- commands --------------------------------------------------------------------

    @property
    def feedback(self) -> str:
        """The last command's outcome as shown (for tests)."""
        return self._feedback.content

    def walk_args(self) -> dict[str, float]:
        """The walk command's arguments the sliders show now."""
        return {"forward": float(self.forward.value), "left": float(self.left.value), "turn": float(self.turn.value)}

    def _send_walk(self) -> None:
        args = self.walk_args()
        result = self._sender.send("walk", lambda: args)
        if result is not None and result.ok:
            self._commanded = (args["forward"], args["left"], args["turn"])
        self._draw_locus()

    def stop_walking(self) -> None:
        """All three sliders to zero and walk 0, 0, 0 (the Stop button)."""
        for slider in (self.forward, self.left, self.turn):
            slider.value = 0.0  # each change sends walk
        self._send_walk()

    def param_values(self) -> dict[str, Any]:
        """gait, locus and the 11 parameters as the panel shows them."""
        values: dict[str, Any] = {"gait": self.gait.value, "locus": self.locus.value}
        for key, handle in self.numbers.items():
            values[key] = int(handle.value) if REPORT_PARAMETERS[key].integer else float(handle.value)
        return values

    def apply(self) -> None:
        """Send the gait, locus and parameters shown (the Apply button)."""
        self._sender.send("set_walk_params", self.param_values)

    def save_to_file(self) -> None:
        """Ask the player to save its parameters to the path shown (the Save button)."""
        self._sender.send("save_walk_params", lambda: {"path": self.path.value})

    def reset_params(self) -> None:
        """Back to the player's walk.toml, and show them (the Reset button)."""
        self._sender.send("reset_walk_params", dict)
        self.read_params()

    def read_params(self) -> None:
        """Fill the parameter inputs from the player (get_walk_params)."""
        result = self._sender.send("get_walk_params", dict)
        if result is None or not result.ok or not isinstance(result.value, dict):
            return
        values = result.value.get("values", {})
        self._player_params = values
        if values.get("gait") in CHOICES["gait"]:
            self.gait.value = values["gait"]
        if values.get("locus") in CHOICES["locus"]:
            self.locus.value = values["locus"]
        for key, handle in self.numbers.items():
            if isinstance(values.get(key), (int, float)):
                handle.value = values[key]
        self._draw_locus()
        self.params_read.set()

    def play(self, name: str) -> None:
        """Ask the player to play special action `name`."""
        self._sender.send("special_action", lambda: {"name": name})

    def show_state(self, state: LinkState) -> None:
        """On (re)connection: a button for every special action the player's Welcome names; its parameters."""
        if not state.connected or state.welcome is None:
            return
        names = tuple(state.welcome.special_actions)
        if names != tuple(self.action_buttons):
            for button in self.action_buttons.values():
                button.remove()
            self.action_buttons = {}
            with self._actions_folder:
                for name in names:
                    button = self.server.gui.add_button(name.replace("_", " "), disabled=self._disabled)
                    button.on_click(lambda _event, n=name: self.play(n))
                    self.action_buttons[name] = button
            self._actions_note.content = note(f"{len(names)} actions" if names else "the player reports no actions")
        threading.Thread(target=self.read_params, name="locomotion-params", daemon=True).start()

    # --- monitors ----------------------------------------------------------------------

    def handle(self, message: Message) -> None:
        """Record plot samples (the link's thread); drawing waits for render()."""
        super().handle(message)
        if isinstance(message, GroundTruth):
            self._truth_seen = True
            self._speed_sample(message.time, message.robot)
        elif isinstance(message, Odometry) and not self._truth_seen:
            self._speed_sample(message.time, message.pose)
        elif isinstance(message, JointStates):
            idx = [JOINT_INDEX[f"{self.leg.value}_{j}"] for j in LEG_JOINTS]
            if len(message.positions) > max(idx) and len(message.targets) > max(idx):
                row = (
                    message.time,
                    *(math.degrees(float(message.positions[i])) for i in idx),
                    *(math.degrees(float(message.targets[i])) for i in idx),
                )
                with self._history_lock:
                    self._append(self._joints, row)

    def _speed_sample(self, t: float, pose: Pose2D) -> None:
        with self._history_lock:
            if self._poses and t < self._poses[-1][0]:
                self._poses.clear()  # time went back: a new run
                self._speeds.clear()
            self._poses.append((t, pose))
            while self._poses and self._poses[0][0] < t - SPEED_WINDOW:
                self._poses.popleft()
            t0, p0 = self._poses[0]
            dt = t - t0
            if dt < SPEED_WINDOW / 2:
                return
            dx, dy = pose.x - p0.x, pose.y - p0.y
            c, s = math.cos(p0.theta), math.sin(p0.theta)
            measured = ((c * dx + s * dy) / dt, (-s * dx + c * dy) / dt, wrap(pose.theta - p0.theta) / dt)
            f, lt, tr = self._commanded
            self._append(self._speeds, (t, f, measured[0], lt, measured[1], tr, measured[2]))

    @staticmethod
    def _append(history: deque[tuple[float, ...]], row: tuple[float, ...]) -> None:
        if history and row[0] < history[-1][0]:
            history.clear()
        history.append(row)
        while history and history[0][0] < row[0] - PLOT_SECONDS:
            history.popleft()

    def _clear_joints(self) -> None:
        with self._history_lock:
            self._joints.clear()

    def draw(self, latest: dict[str, Message]) -> None:
        with self._history_lock:
            speeds, joints = list(self._speeds), list(self._joints)
        if speeds:
            self.speed_plot.data = tuple(np.array(col, dtype=np.float64) for col in zip(*speeds))
        if joints:
            self.joint_plot.data = tuple(np.array(col, dtype=np.float64) for col in zip(*joints))

    # --- the locus picture ---------------------------------------------------------------

    def _draw_locus(self) -> None:
        try:
            base = self._player_params
            params = params_from_mapping({**base, **self.param_values()}, "locomotion panel") if base else None
        except (WalkConfigError, TypeError) as exc:
            self._locus_note.content = note(f"loci: {exc}")
            return
        self.locus_image.image = self._locus_picture(params)
        if params is not None:
            self._locus_note.content = note(f"loci: {params.gait}, {params.locus}; front blue, rear red; mm")

    def _locus_picture(self, params: WalkParams | None) -> np.ndarray:
        """Side view (forward right, up) of a front and a rear paw's swing locus and stance, as an RGB image."""
        width, height = LOCUS_SIZE
        img = np.full((height, width, 3), 255, dtype=np.uint8)
        if params is None:
            cv2.putText(img, "no parameters yet", (10, height // 2), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (120, 120, 120), 1)
            return img
        f, lt, tr = (float(self.forward.value), float(self.left.value), float(self.turn.value))
        velocity = WalkVelocity(f, lt, tr) if (f or lt or tr) else WalkVelocity(LOCUS_PREVIEW_SPEED)
        engine = WalkEngine(params)
        scale = 2.0  # px per mm
        ground = height - 20
        for leg, colour, centre in (("lf", (31, 119, 180), width * 0.28), ("lh", (214, 39, 40), width * 0.72)):
            points = engine.locus_points(leg, velocity, 60)
            nx, ny, nz = engine.neutral[leg]
            direction = (
                np.array([velocity.forward, velocity.left])
                if (velocity.forward or velocity.left)
                else np.array([1.0, 0.0])
            )
            direction = direction / np.linalg.norm(direction)
            pixels = []
            for x, y, z in points:
                along = (x - nx) * direction[0] + (y - ny) * direction[1]
                pixels.append((int(round(centre + along * 1000 * scale)), int(round(ground - (z - nz) * 1000 * scale))))
            cv2.polylines(img, [np.array(pixels, dtype=np.int32)], False, colour, 2, cv2.LINE_AA)
            cv2.line(img, pixels[-1], pixels[0], colour, 1, cv2.LINE_AA)  # the stance stroke on the ground
            cv2.putText(
                img,
                "front" if leg == "lf" else "rear",
                (int(centre) - 18, 14),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.45,
                colour,
                1,
            )
        cv2.line(img, (0, ground), (width, ground), (90, 160, 90), 1)
        cv2.putText(img, "10 mm", (width - 60, height - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (80, 80, 80), 1)
        cv2.line(img, (width - 60, height - 14), (width - 60 + int(10 * scale), height - 14), (80, 80, 80), 2)
        return img
