"""StationUI: the monitor page laid out on a viser server, fed with messages from any source.

The UI knows nothing of sockets: a PlayerLink (live) or a log reader (replay)
calls `handle(message)` and `show_state(state)`, and something calls `render()`
about ten times a second (station.app.StationApp does all three).
"""

from __future__ import annotations

import logging

import viser

from protocol.messages import (
    CameraImage,
    CrashReport,
    Environment,
    GameState,
    GroundTruth,
    JointStates,
    Odometry,
    Particles,
    PlannerState,
    PlayerStatus,
    PoseEstimate,
    TextLog,
    WalkTrialResult,
)
from protocol.schema import Message
from station.link import LinkState
from station.logtools import LogTools
from station.panels import (
    CameraPanel,
    ConnectionPanel,
    FieldView,
    GamePanel,
    HeadPanel,
    JointsPanel,
    LogPanel,
    Panel,
    StatusPanel,
)
from station.panels.calibration import CalibrationPanel
from station.panels.fis_surface import FisSurfacePanel
from station.panels.head import CommandFn
from station.panels.html import note
from station.panels.localization import LocalizationView
from station.panels.locomotion import LocomotionPanel
from station.panels.offline import PanelFactory
from station.panels.planner import PlannerPanel
from station.panels.training import TrainingPanel
from station.panels.vision import VisionPanel

log = logging.getLogger(__name__)

#: Stream rates (Hz) the monitor page asks for. The camera at its full 30 Hz; the 3D field and
#: joints at 10 Hz (the 3D field is drawn about 10 times a second anyway, VISER-NOTES). Event
#: streams (log lines, crash reports) are never thinned by the dock, whatever the rate.
EVERY_MESSAGE = 1e6  # Hz: a rate no stream reaches, i.e. every message published
DEFAULT_STREAMS: dict[str, float] = {
    CameraImage.TYPE: 30.0,
    GroundTruth.TYPE: 10.0,
    Odometry.TYPE: 10.0,
    JointStates.TYPE: 10.0,
    GameState.TYPE: 2.5,
    PlayerStatus.TYPE: 2.5,
    TextLog.TYPE: 1.0,
    CrashReport.TYPE: 1.0,
    PoseEstimate.TYPE: 10.0,
    Environment.TYPE: 10.0,
    Particles.TYPE: 5.0,  # 1,000 particles are 16 kB
    WalkTrialResult.TYPE: EVERY_MESSAGE,  # robot-in-the-loop walk trials (an event stream)
    PlannerState.TYPE: 5.0,
}


#: What a live page says until the player's first image and status: a player just started compiles its
#: numba kernels for 10-15 s on a fresh machine (cached afterwards) before its loop runs.
WAITING_IMAGE = "waiting for the player's first image (a player just started compiles its kernels: 10-15 s)"
WAITING_STATUS = (
    "waiting for the player's first status (sent once a second once its loop runs; a player just "
    "started compiles its kernels first: 10-15 s)"
)


class StationUI:
    """The monitor page: connection, camera and head controls on the left; status and game, joints, and log
    in tabs on the right; the 3D field in the middle."""

    def __init__(self, server: viser.ViserServer, target: str, command: CommandFn | None = None) -> None:
        """`target` is shown in the connection panel; `command` sends player commands (None in a replay)."""
        self.server = server
        server.gui.configure_theme(show_share_button=False, control_width="medium", brand_color=(30, 110, 60))
        server.initial_camera.position = (0.0, -4.6, 3.6)
        server.initial_camera.look_at = (0.0, 0.0, 0.0)

        # Left: what a user watches and touches.
        server.gui.set_panel_label("Cerberus station")
        server.gui.main_panel.dock_left()
        server.gui.main_panel.set_width(340)
        live = command is not None
        self.connection = ConnectionPanel(server, target, replay_only=not live)
        self.camera = CameraPanel(server, waiting=WAITING_IMAGE if live else "no image yet: open a log (Replay, below)")
        # Replay, recording, crash list, console, offline re-runs: fed through the page's own methods.
        self.tools = LogTools(self.handle, self.forget, self.panel_classes, target, command)
        with server.gui.add_folder("Replay"):
            self.tools.add_replay(server)
        with server.gui.add_folder("Head"):
            self.head = HeadPanel(server, command)

        # Right: the player's insides, one tab each.
        details = server.gui.add_panel()
        with details.add_tab("Status", viser.Icon.HEART_RATE_MONITOR):
            self.status = StatusPanel(server, WAITING_STATUS if live else "no status yet: open a log")
            self.game = GamePanel(server)
        with details.add_tab("Planner", viser.Icon.ROUTE):
            self.planner = PlannerPanel(server)  # role, action, the last halt's cause, history (Sec. 5.1)
        with details.add_tab("Joints", viser.Icon.ADJUSTMENTS):
            self.joints = JointsPanel(server)
        with details.add_tab("Log", viser.Icon.LIST):
            self.log = LogPanel(server)
        with details.add_tab("Localization", viser.Icon.MAP_PIN):
            self.localization = LocalizationView(server, command)  # estimate, ME objects, particles
        with details.add_tab("Walk", viser.Icon.WALK):
            self.locomotion = LocomotionPanel(server, command)
        with details.add_tab("Vision", viser.Icon.EYE):
            self.vision = VisionPanel(server)  # Fig. 3.1's monitors, each switchable; StationApp connects it
        with details.add_tab("Colours", viser.Icon.PALETTE):
            self.calibration = CalibrationPanel(server, command)
        with details.add_tab("Training", viser.Icon.CHART_LINE):
            self.training = TrainingPanel(server, command)  # walk training, Fig. 6.13
        with details.add_tab("Crashes", viser.Icon.BUG):
            self.tools.add_crashes(server)
        with details.add_tab("Console", viser.Icon.TERMINAL_2):
            self.tools.add_console(server)
        with details.add_tab("Offline", viser.Icon.FLASK):
            self.tools.add_offline(server)
        with details.add_tab("FIS", viser.Icon.CHART_DOTS):
            self.fis_surface = FisSurfacePanel(server)  # a fuzzy system's output surface, report Sec. 5.2
        details.dock_right()
        details.set_width(330)

        self.field = FieldView(server)
        with server.gui.add_folder("3D field", expand_by_default=False):
            server.gui.add_html(note("solid: ground truth \u00b7 faint purple: odometry"))
            realign = server.gui.add_button("Realign odometry", hint="put the odometry marker back on the truth")
            realign.on_click(lambda _event: self.field.realign())

        self.panels: tuple[Panel, ...] = (
            self.camera,
            self.status,
            self.game,
            self.joints,
            self.log,
            self.locomotion,
            self.calibration,
            self.field,
        )
        self.panels += (self.training, self.localization)
        self.panels += (self.vision,)
        self.panels += (self.planner,)
        self.panels += self.tools.panels
        self._routes: dict[str, list[Panel]] = {}
        for panel in self.panels:
            for message_type in panel.message_types:
                self._routes.setdefault(message_type, []).append(panel)

    def add_panel(self, panel: Panel) -> None:
        """Feed, render and forget `panel` with the page's own (a page built on this one adds its panels)."""
        self.panels += (panel,)
        for message_type in panel.message_types:
            self._routes.setdefault(message_type, []).append(panel)

    @property
    def message_types(self) -> tuple[str, ...]:
        """Every message type some panel takes."""
        return tuple(self._routes)

    def panel_classes(self) -> dict[str, list[PanelFactory]]:
        """The page's panel classes by the message type they draw (the offline tab builds a second set of them)."""
        return {name: [type(p) for p in panels] for name, panels in self._routes.items()}

    def handle(self, message: Message) -> None:
        """Give `message` to the panels that take its type (others are ignored)."""
        for panel in self._routes.get(message.TYPE, ()):
            panel.handle(message)

    def handle_live(self, message: Message) -> None:
        """A message from the live player: shown unless a replay is (the page shows one source at a time)."""
        if not self.tools.showing_replay:
            self.handle(message)

    def forget(self) -> None:
        """Make every panel forget what it shows (before a replay shows another moment)."""
        for panel in self.panels:
            panel.forget()

    def show_state(self, state: LinkState) -> None:
        """Show the link's state; a new connection re-anchors the odometry ghost (a restarted player starts at 0)."""
        self.connection.show_state(state)
        self.training.show_state(state)  # robot trials wait for a connected player
        self.locomotion.show_state(state)  # a button per special action in the Welcome
        if state.connected:
            self.field.realign()

    def render(self) -> None:
        """Push what changed to the browser (call about 10 times a second); a failing panel does not stop the rest."""
        for panel in self.panels:
            try:
                panel.render()
            except Exception:
                log.exception("panel %s failed to render", type(panel).__name__)
