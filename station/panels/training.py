"""The walk-training panel (report Fig. 6.13): init file, start and stop, generation, best fitness, status.

As in the report's frame, the user names the init file (a path, or an uploaded file, which is saved
in the output folder), and starts and stops the training; the panel shows the generation number,
the overall best fitness, a status label, the progress, and a plot of the fitness over the
generations. It runs the same training as `cerberus train` (station.training.session), in a
background thread: in the simulator (a process pool on this machine, or serially), or on the
connected player (robot). Starting again on the same folder resumes from its checkpoint.

Robot trials go through the station's own link: the panel takes the player's walk_trial_result
messages from the UI's routing and sends commands with the UI's command function.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import viser
import viser.uplot

from protocol.messages import CommandResult, WalkTrialResult
from protocol.schema import Message
from station.link import LinkState
from station.panels.base import Panel
from station.panels.html import note
from station.panels.line_plot import add_line_plot
from station.training.session import DEFAULT_INIT, TrainingOptions, TrainingSession
from station.training.trainer import DONE, FAILED, RUNNING, STOPPING, TrainingStatus

log = logging.getLogger(__name__)

CommandFn = Callable[..., CommandResult]
PANEL_BACKENDS = ("pool", "serial", "robot")


class PanelLink:
    """What RobotFitness needs of a link, made of the UI's command function and the messages routed to the panel."""

    def __init__(self, command: CommandFn) -> None:
        self._command = command
        self._handlers: list[Callable[[Message], None]] = []
        self._connected = threading.Event()

    def command(self, name: str, args: dict[str, Any] | None = None, timeout: float = 2.0) -> CommandResult:
        return self._command(name, dict(args or {}))

    def add_handler(self, message_type: str, handler: Callable[[Message], None]) -> None:
        self._handlers.append(handler)

    def subscribe(self, streams: dict[str, float]) -> None:
        """The station's page subscribes to walk_trial_result already (station.ui.DEFAULT_STREAMS)."""

    def wait_connected(self, timeout: float) -> bool:
        return self._connected.wait(timeout)

    def deliver(self, message: Message) -> None:
        for handler in list(self._handlers):
            handler(message)

    def show_state(self, state: LinkState) -> None:
        if state.connected:
            self._connected.set()
        else:
            self._connected.clear()


class TrainingPanel(Panel):
    """Starts, stops and shows one walk training at a time."""

    message_types = (WalkTrialResult.TYPE,)

    def __init__(self, server: viser.ViserServer, command: CommandFn | None, folder: str = "training") -> None:
        super().__init__()
        self.link = PanelLink(command) if command is not None else None
        gui = server.gui
        self.init_path = gui.add_text("Init file", str(DEFAULT_INIT), hint="path of the ES init file (Sec. 6.5)")
        self.upload = gui.add_upload_button(
            "Upload init file", icon=viser.Icon.UPLOAD, hint="saved in the output folder"
        )
        self.folder = gui.add_text("Output folder", folder, hint="checkpoint, output.txt, history, best walk.toml")
        self.backend = gui.add_dropdown(
            "Fitness",
            PANEL_BACKENDS,
            initial_value="pool",
            hint="pool/serial: the simulator; robot: the connected player",
        )
        self.seed = gui.add_number("Seed", 0, min=0, step=1)
        self.motion_time = gui.add_number("MOTIONTIME (s)", 6.0, min=0.5, max=60.0, step=0.5)
        self.tries = gui.add_number("NUMOFTRY", 3, min=1, max=20, step=1)
        self.start = gui.add_button("Start training", color="green", icon=viser.Icon.PLAYER_PLAY)
        self.stop = gui.add_button("Stop", color="red", icon=viser.Icon.PLAYER_STOP, disabled=True)
        self.generation = gui.add_text("Generation", "-", disabled=True)
        self.best = gui.add_text("Best fitness", "-", disabled=True)
        self.progress = gui.add_progress_bar(0.0)
        self.plot = add_line_plot(
            gui,
            "fitness over generations",
            (
                viser.uplot.Series(label="generation"),
                viser.uplot.Series(label="best", stroke="#1f77b4"),
                viser.uplot.Series(label="mean", stroke="#2ca02c", dash=(4, 4)),
                viser.uplot.Series(label="overall best", stroke="#d62728"),
            ),
        )
        self._label = gui.add_html(note("status: idle"))
        self._session: TrainingSession | None = None
        self._thread: threading.Thread | None = None
        self._status: TrainingStatus | None = None
        self._status_lock = threading.Lock()
        self._text = "idle"
        self._drawn: tuple[Any, ...] = ()
        self.start.on_click(lambda _event: self.start_training())
        self.stop.on_click(lambda _event: self.stop_training())
        self.upload.on_upload(lambda _event: self._uploaded())

    # --- controls ---------------------------------------------------------------------------

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    @property
    def status_text(self) -> str:
        """The status label's text (for tests)."""
        return self._text

    def options(self) -> TrainingOptions:
        return TrainingOptions(
            init_file=self.init_path.value.strip(),
            folder=self.folder.value.strip(),
            seed=int(self.seed.value),
            backend=self.backend.value,
            workers=None,
            motion_time=float(self.motion_time.value),
            tries=int(self.tries.value),
        )

    def start_training(self) -> bool:
        """Start (or resume) the training the controls describe; False (and the reason in the label) if it cannot."""
        if self.running:
            self._say("already training")
            return False
        try:
            options = self.options()
            if options.backend == "robot" and self.link is None:
                raise ValueError("no player to train on (a replay)")
            session = TrainingSession(options, link=self.link, on_status=self._on_status)
        except Exception as exc:  # a bad init file, folder or option: say so, never raise into viser
            self._say(f"cannot start: {exc}")
            return False
        self._session = session
        self._on_status(session.trainer.status)
        self.start.disabled, self.stop.disabled = True, False
        self._thread = threading.Thread(target=self._run, args=(session,), name="walk-training", daemon=True)
        self._thread.start()
        return True

    def stop_training(self) -> None:
        """Stop after the trial under way (the checkpoint keeps it; Start resumes)."""
        if self._session is not None:
            self._session.stop()

    def wait(self, timeout: float) -> bool:
        """Wait for the training thread to end (tests); True if it has."""
        if self._thread is not None:
            self._thread.join(timeout)
        return not self.running

    def close(self) -> None:
        self.stop_training()
        self.wait(30.0)

    def _run(self, session: TrainingSession) -> None:
        try:
            session.run()
        except Exception as exc:
            log.exception("walk training failed")
            self._say(f"failed: {type(exc).__name__}: {exc} (Start resumes from the checkpoint)")
        finally:
            session.close()
            self.start.disabled, self.stop.disabled = False, True

    def _uploaded(self) -> None:
        upload = self.upload.value
        folder = Path(self.folder.value.strip() or "training")
        try:
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / Path(upload.name).name
            path.write_bytes(upload.content)
        except OSError as exc:
            self._say(f"cannot save the upload: {exc}")
            return
        self.init_path.value = str(path)
        self._say(f"init file {path} ({len(upload.content)} bytes) uploaded")

    # --- messages and drawing ------------------------------------------------------------------

    def handle(self, message: Message) -> None:
        """walk_trial_result goes straight to the robot fitness (it waits for it), not to a render."""
        if self.link is not None:
            self.link.deliver(message)

    def show_state(self, state: LinkState) -> None:
        if self.link is not None:
            self.link.show_state(state)

    def _on_status(self, status: TrainingStatus) -> None:
        with self._status_lock:
            self._status = status
        if status.state in (FAILED,):
            return  # the thread's message says more
        self._say(f"{status.state}: {status.message}")

    def _say(self, text: str) -> None:
        self._text = text
        self._label.content = note(f"status: {text}")

    def render(self) -> None:
        with self._status_lock:
            status = self._status
        if status is None:
            return
        key = (status.state, status.generation, status.evaluated, status.best, len(status.history))
        if key == self._drawn:
            return
        self._drawn = key
        shown = min(status.generation + (status.state in (RUNNING, STOPPING)), status.max_generations)
        if status.state == DONE:
            shown = status.generation
        self.generation.value = f"{shown} / {status.max_generations}"
        self.best.value = "-" if status.best is None else f"{status.best:.4f}"
        self.progress.value = 100.0 * status.progress
        if status.history:
            columns = np.array(status.history, dtype=float).T
            self.plot.data = tuple(np.ascontiguousarray(c) for c in columns)

    def draw(self, latest: dict[str, Message]) -> None:  # Panel's hook; this panel draws from its status
        pass
