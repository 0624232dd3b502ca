"""MatchStationApp: the station watching a whole match, live: the world, the officials, and one robot in detail.

Three kinds of link, each a PlayerLink (they all speak the dock's protocol):
- the world's station link (`--world`): WorldTruth for the field (10 Hz), WorldStatus for the team table, and
  the coach's controls (pause, resume, step, place_ball, place_robot), which the world logs;
- the officials' feed (`--match`, station/match/match_feed.py): MatchState for the game board and the team
  table, and each player's dock; and the recording's controls (record_start, record_stop: the runner records
  the match into a directory it names, which the page shows, replayable with --replay-match);
- the robot picked in detail: a link to that player's dock only, feeding every tab of the single-player page
  (camera, vision, localization, planner, walk, console, crashes) and its ball beliefs on the field (ME's ball,
  the team ball). The other players send the station nothing.

A robot is picked from the dropdown, by clicking it on the field, or by its button under the team table; the
dropdown always names the robot shown.
"""

from __future__ import annotations

import logging
import math
import threading
from html import escape
from pathlib import Path
from typing import Any

import numpy as np
import viser
import viser.transforms as vtf

from protocol.body_link import WorldStatus
from protocol.log_format import LogError
from protocol.messages import CommandResult, MatchState, PlannerState, PlayerStatus, WorldTruth
from protocol.schema import Message
from station.address import parse_address
from station.app import LOOPBACK, ServedPage
from station.link import DISCONNECTED, LinkError, LinkState, PlayerLink
from station.match_replay import MatchReplay, MatchReplayControls, player_log
from station.panels.base import Panel
from station.panels.connection import NO_ROBOT
from station.panels.html import BAD, GOOD, QUIET, banner, note
from station.panels.match import (
    BallBeliefs,
    GameBoard,
    RobotKey,
    TeamTable,
    WorldRobots,
    field_box,
    parse_robot_name,
    robot_name,
)
from station.recording import DEFAULT_DIRECTORY
from station.ui import DEFAULT_STREAMS, StationUI

log = logging.getLogger(__name__)

RENDER_HZ = 10.0  # the panels' render rate (the 3D scene is drawn about 10 times a second anyway)
WORLD_STREAMS = {WorldTruth.TYPE: 10.0, WorldStatus.TYPE: 2.0}  # Hz
FEED_STREAMS = {MatchState.TYPE: 10.0}  # Hz (the officials send about 2 a second)
PICK_ONE = "pick one in Match, above: Robot in detail"
NOBODY = "none"  # the robot dropdown's option for no robot in detail
BALL = "ball"  # the place dropdown's option for the ball
LINKS_ID = "match-links"  # the links' line HTML id (for browser tests)
COMMAND_TIMEOUT = 3.0  # s a world command may take (a paused world still answers)
RECORD_TIMEOUT = 15.0  # s the officials may take to start or finish a recording (every player's log closed)
RECORDING_ID = "match-recording"  # the recording line's HTML id (for browser tests)
MATCH_PANEL_WIDTH = 560  # px, the left panel: the team table has ten columns


class MatchStationApp(ServedPage):
    """The match station on `host:port` (127.0.0.1 by default; `port=0`: a free one, see `url`)."""

    def __init__(
        self,
        world: tuple[str, int] | None,
        match: tuple[str, int] | None = None,
        token: str | None = None,
        host: str = LOOPBACK,
        port: int = 8080,
        log_directory: str = str(DEFAULT_DIRECTORY),
        replay: str | Path | None = None,
    ) -> None:
        """`world`: the world's station link; `match`: the officials' feed (None: no game board, no robot in
        detail, since the feed names the docks). `replay`: a match recording's directory instead of both
        (LogError if its world log cannot be read)."""
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self._host, self._token, self._log_directory = host, token, log_directory
        self._lock = threading.Lock()  # guards the player link and the docks
        # One pick at a time, start to end (two quick clicks, the dropdown and a restarted player's new dock):
        # the link shown, the tabs, the ring and the team table then all name the same robot.
        self._pick_lock = threading.Lock()
        self.player: PlayerLink | None = None
        self.selected: RobotKey | None = None
        self._docks: dict[RobotKey, str] = {}
        live = self._live = world is not None
        target = f"{world[0]}:0" if world is not None else f"match recording {replay}"
        self.ui = StationUI(self.server, target, command=self.command_player if live else None)
        if live:
            self.ui.connection.retarget(PICK_ONE)
        self.ui.show_state(LinkState(DISCONNECTED, NO_ROBOT))
        self.ui.vision.connect(self._subscribe_player)
        self.ui.tools.attach(None, log_directory)
        self.server.gui.main_panel.set_width(MATCH_PANEL_WIDTH)
        self._states: dict[str, LinkState] = {}
        with self.server.gui.add_folder("Match", order=-100):
            self.status_line = self.server.gui.add_html(note("linking to the world and the officials ..."))
            self.board = GameBoard(self.server)
            self.team = TeamTable(self.server, on_pick=self.choose)
            self.pick = self.server.gui.add_dropdown(
                "Robot in detail", [NOBODY], initial_value=NOBODY, hint="the robot every tab shows"
            )
            self._naming = False  # the dropdown is being set to the robot shown: not a pick
            self.pick.on_update(lambda _event: None if self._naming else self.select(parse_robot_name(self.pick.value)))
            self.beliefs = BallBeliefs(self.server, root="/field/beliefs")
        self.ui.add_panel(self.beliefs)  # fed by the robot in detail, live or from its log
        self.robots = WorldRobots(self.server, self.ui.field, on_pick=self.choose)
        self.panels: tuple[Panel, ...] = (self.board, self.team, self.robots)
        self.world: PlayerLink | None = None
        self.feed: PlayerLink | None = None
        self.match_replay: MatchReplay | None = None
        if world is None:
            self.status_line.content = note(f"replaying the match recorded in {replay}")
            try:
                self.match_replay = MatchReplay(str(replay), self._replayed, self._forget_match)
            except BaseException:
                self.ui.tools.stop()
                self.server.stop()
                raise
            with self.server.gui.add_folder("Match replay", order=-99):
                self.replay_controls = MatchReplayControls(self.server, self.match_replay, self._follow)
            self.panels += (self.replay_controls,)
            self._stop = threading.Event()
            self._renderer = threading.Thread(target=self._render_loop, name="match-station-render", daemon=True)
            return
        with self.server.gui.add_folder("World controls", order=-99):
            self._add_controls()
        self.world = PlayerLink(world[0], world[1], streams=WORLD_STREAMS, token=token, name="match station")
        self.world.add_handler(WorldTruth.TYPE, self.robots.handle)
        self.world.add_handler(WorldStatus.TYPE, self.team.handle)
        self.world.on_state(lambda state: self._show_link("world", state))
        if match is not None:
            with self.server.gui.add_folder("Recording", order=-98):
                self._add_recording_controls()
            self.feed = PlayerLink(match[0], match[1], streams=FEED_STREAMS, token=token, name="match station")
            for handler in (self.board.handle, self.team.handle, self._learn_docks, self._show_recording):
                self.feed.add_handler(MatchState.TYPE, handler)
            self.feed.on_state(lambda state: self._show_link("officials", state))
        self._stop = threading.Event()
        self._renderer = threading.Thread(target=self._render_loop, name="match-station-render", daemon=True)

    # --- life ---------------------------------------------------------------------------------------

    def start(self) -> MatchStationApp:
        """Start the links and the render loop."""
        for link in (self.world, self.feed):
            if link is not None:
                link.start()
        self._renderer.start()
        return self

    def stop(self) -> None:
        """Stop every link, the render loop and the web server; safe to call twice."""
        self._stop.set()
        with self._lock:
            player, self.player = self.player, None
        for link in (self.world, self.feed, player):
            if link is not None:
                link.stop()
        if self._renderer.is_alive():
            self._renderer.join(2.0)
        if self.match_replay is not None:
            self.match_replay.stop()
        self.ui.tools.stop()
        self.server.stop()

    def __enter__(self) -> MatchStationApp:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # --- the robot in detail -----------------------------------------------------------------------------

    def select(self, key: RobotKey | None, relink: bool = False) -> None:
        """Show `key` in every tab: link to its player's dock (and drop the old link); None: no robot.
        `relink`: link to `key`'s dock again (it moved) if it is still the robot shown."""
        with self._pick_lock:
            self._select(key, relink)

    def _select(self, key: RobotKey | None, relink: bool) -> None:
        with self._lock:
            if relink and key != self.selected:
                return  # another robot was picked meanwhile
            if not relink and key == self.selected and (key is None or self.player is not None):
                return
            old, self.player, self.selected = self.player, None, key
            dock = self._docks.get(key) if key is not None else None
        if old is not None:
            old.stop()  # before the new one feeds the tabs: nothing of the old robot is shown after
        self.ui.forget()
        self.team.select(key)
        self.robots.select(key)
        if self.match_replay is not None:
            self._open_player_log(key)
            return
        if key is None or not dock:
            why = NO_ROBOT if key is None else f"{robot_name(key)}: its dock is not known yet"
            self.ui.connection.retarget(PICK_ONE if key is None else why)
            self.ui.show_state(LinkState(DISCONNECTED, why))
            return
        host, port = parse_address(dock)
        streams = {**DEFAULT_STREAMS, **self.ui.vision.wanted_streams()}
        link = PlayerLink(host, port, streams=streams, token=self._token, name="match station")
        for message_type in self.ui.message_types:
            link.add_handler(message_type, self.ui.handle_live)
        link.add_handler(PlannerState.TYPE, self.team.handle)
        link.add_handler(PlayerStatus.TYPE, self.team.handle)
        self.ui.connection.retarget(f"{robot_name(key)} at {dock}")
        link.on_state(self.ui.show_state)
        self.ui.tools.attach(link, self._log_directory)
        with self._lock:
            self.player = link
        link.start()

    def choose(self, key: RobotKey) -> None:
        """Show `key` in detail as picking it in the dropdown does (a click on the field or in the team panel);
        the dropdown names it."""
        name = robot_name(key)
        if name in self.pick.options and self.pick.value != name:
            self.pick.value = name  # its on_update selects, in this thread
        else:
            self.select(key)  # not offered yet (no dock known), or named already

    def command_player(self, name: str, args: dict[str, Any] | None = None, timeout: float = 2.0) -> CommandResult:
        """A command to the player shown in detail (LinkError when none is)."""
        with self._lock:
            link = self.player
        if link is None:
            raise LinkError(f"command {name!r} not sent: no robot picked")
        return link.command(name, args, timeout)

    def _subscribe_player(self, streams: dict[str, float]) -> None:
        with self._lock:
            link = self.player
        if link is not None:
            link.subscribe(streams)

    def _learn_docks(self, message: object) -> None:
        """The docks the officials name; the dropdown's options; a pick waiting for its dock is linked."""
        assert isinstance(message, MatchState)
        docks = {(r.colour, r.number): r.dock for r in message.robots}
        with self._lock:
            changed = docks != self._docks
            self._docks = docks
            selected, linked = self.selected, self.player is not None
        if not changed:
            return
        options = [NOBODY, *(robot_name(k) for k in docks)]
        if list(self.pick.options) != options:
            self.pick.options = options  # viser may reset the value to the first option: name the robot shown
        self._name_shown()
        if not self._live:
            return  # a recording's docks are gone: a pick opens the robot's log
        self.place_target.options = [BALL, *(robot_name(k) for k in docks)]
        if selected is not None and (not linked or docks.get(selected) != self._linked_dock()):
            self.select(selected, relink=True)  # a restarted player has a new dock: link again

    def _name_shown(self) -> None:
        """The dropdown names the robot shown (`none` if it is not offered), without picking anything."""
        with self._lock:
            selected = self.selected
        name = robot_name(selected) if selected is not None else NOBODY
        if name in self.pick.options and self.pick.value != name:
            self._naming = True  # viser runs on_update at once, in this thread
            try:
                self.pick.value = name
            finally:
                self._naming = False

    def _linked_dock(self) -> str:
        with self._lock:
            link = self.player
        return f"{link.host}:{link.port}" if link is not None else ""

    # --- the coach's controls (the world's commands) ---------------------------------------------------------

    def _add_controls(self) -> None:
        gui = self.server.gui
        with gui.add_folder("Play", expand_by_default=True):
            pause = gui.add_button("Pause", hint="freeze the world: the players wait for their next frame")
            resume = gui.add_button("Resume")
            step = gui.add_button("Step one frame", hint="advance a paused world by one camera frame")
        pause.on_click(lambda _e: self.world_command("pause"))
        resume.on_click(lambda _e: self.world_command("resume"))
        step.on_click(lambda _e: self.world_command("step", frames=1))
        half_length, half_width = field_box()
        with gui.add_folder("Place", expand_by_default=False):
            self.place_target = gui.add_dropdown("What", [BALL], initial_value=BALL)
            self._place_x = gui.add_number("x m", 0.0, min=-half_length, max=half_length, step=0.05)
            self._place_y = gui.add_number("y m", 0.0, min=-half_width, max=half_width, step=0.05)
            self._place_theta = gui.add_number("theta deg", 0.0, min=-180.0, max=180.0, step=5.0)
            place = gui.add_button("Place", hint="teleport it there (the world logs the station's command)")
            self.drag = gui.add_checkbox("Drag on the field", False, hint="a handle on it in the 3D view")
        place.on_click(lambda _e: self._place())
        # A handle on the field: dropped, it places what it holds there (the same command as the button).
        self.gizmo = self.server.scene.add_transform_controls(
            "/drag", scale=0.4, active_axes=(True, True, False), disable_sliders=True, visible=False
        )
        self.gizmo.on_update(lambda event: self.dropped() if event.phase == "end" else None)
        self.drag.on_update(lambda _e: self._show_gizmo())
        self.place_target.on_update(lambda _e: self._show_gizmo())
        self._command_html = gui.add_html(note("controls: the world's station link"))

    def _show_gizmo(self) -> None:
        """The drag handle on what the Place folder names, where the world has it now (hidden when off)."""
        where = self.robots.where(parse_robot_name(self.place_target.value)) if self.drag.value else None
        if where is None:
            self.gizmo.visible = False
            return
        x, y, theta = where
        self.gizmo.position = (x, y, 0.05)
        self.gizmo.wxyz = vtf.SO3.from_z_radians(theta).wxyz
        self.gizmo.visible = True

    def dropped(self) -> None:
        """The handle was let go: place what it holds there, turned as it is turned."""
        x, y = float(self.gizmo.position[0]), float(self.gizmo.position[1])
        half_length, half_width = field_box()
        self._place_x.value = min(max(x, -half_length), half_length)
        self._place_y.value = min(max(y, -half_width), half_width)
        self._place_theta.value = math.degrees(vtf.SO3(np.asarray(self.gizmo.wxyz)).as_rpy_radians().yaw)
        self._place()

    def _place(self) -> None:
        x, y = float(self._place_x.value), float(self._place_y.value)
        target = parse_robot_name(self.place_target.value)
        if target is None:
            self.world_command("place_ball", x=x, y=y)
            return
        theta = math.radians(float(self._place_theta.value))
        self.world_command("place_robot", colour=target[0], number=target[1], x=x, y=y, theta=theta)

    def world_command(self, name: str, **args: Any) -> CommandResult | None:
        """Send one of the coach's commands to the world and show its answer (None when it could not be sent)."""
        if self.world is None:
            return None  # a replay: no world to command (its page has no controls)
        try:
            result = self.world.command(name, args, timeout=COMMAND_TIMEOUT)
        except LinkError as exc:
            self._command_html.content = banner(name, [str(exc)], BAD)
            return None
        self._command_html.content = banner(name, [result.text], GOOD if result.ok else BAD)
        return result

    # --- recording the match (the officials' feed) ----------------------------------------------------------

    def _add_recording_controls(self) -> None:
        gui = self.server.gui
        start = gui.add_button(
            "Start match recording", hint="the runner records the world, the officials and every player"
        )
        stop = gui.add_button("Stop match recording")
        self._recording_html = gui.add_html(f"<div id='{RECORDING_ID}'>{note('not recording')}</div>")
        self._record_answer = gui.add_html(note("recordings go where `cerberus match --record-into` says"))
        self._recorded = ""  # the directory of the recording last stopped from here
        self._recording_since = ("", 0.0)  # the recording in progress, and the game time (s) this page first saw it
        start.on_click(lambda _e: self.record(True))
        stop.on_click(lambda _e: self.record(False))

    def record(self, on: bool) -> CommandResult | None:
        """Start (`on`) or stop the match's recording on the officials' feed; the answer, which names the
        directory, is shown (None when it could not be sent)."""
        if self.feed is None:
            return None
        name = "record_start" if on else "record_stop"
        try:
            result = self.feed.command(name, {}, timeout=RECORD_TIMEOUT)
        except LinkError as exc:
            self._record_answer.content = banner(name, [escape(str(exc))], BAD)
            return None
        if result.ok and not on and isinstance(result.value, dict):
            self._recorded = str(result.value.get("directory", ""))
        self._record_answer.content = banner(name, [escape(result.text)], GOOD if result.ok else BAD)
        return result

    def _show_recording(self, message: object) -> None:
        """Where the officials record now (each MatchState says), how much play it holds (counted from the first
        MatchState naming it that this page received), or where the last recording went."""
        assert isinstance(message, MatchState)
        if message.recording and message.recording != self._recording_since[0]:
            self._recording_since = (message.recording, message.time)
        where = message.recording or self._recorded
        if where:
            verb = "recording" if message.recording else "recorded"
            if message.recording_finishing:
                verb = "finishing (every player's log being closed)"
            lines = [f"into {escape(where)}", f"replay: cerberus-station --replay-match {escape(where)}"]
            if message.recording:
                lines.append(f"{message.time - self._recording_since[1]:.0f} s of play so far")
            if message.recording_dropped:
                lines.append(f"{message.recording_dropped} player messages dropped (the disk fell behind)")
            live = message.recording and not message.recording_finishing
            html = banner(verb, lines, GOOD if live else QUIET)
        else:
            html = note("not recording")
        html = f"<div id='{RECORDING_ID}'>{html}</div>"
        if html != self._recording_html.content:
            self._recording_html.content = html

    # --- a match recording ---------------------------------------------------------------------------------

    def _replayed(self, message: Message) -> None:
        """A message of the world's log, to the panels that take it."""
        for panel in (self.board, self.team, self.robots):
            if message.TYPE in panel.message_types:
                panel.handle(message)
        if isinstance(message, MatchState):
            self._learn_docks(message)

    def _forget_match(self) -> None:
        for panel in (self.board, self.team, self.robots):
            panel.forget()

    def _open_player_log(self, key: RobotKey | None) -> None:
        """Play the picked robot's own log in the tabs, at the match's time; a warning naming a missing one."""
        assert self.match_replay is not None
        self.status_line.content = note(f"replaying the match recorded in {self.match_replay.directory}")
        if key is None:
            self.ui.tools.replay.close()
            return
        try:
            self.ui.tools.open(player_log(self.match_replay.directory, *key))
        except LogError as exc:
            self.ui.tools.replay.close()
            self.status_line.content = banner(f"{robot_name(key)}: no details", [escape(str(exc))], BAD)
            log.warning("match replay: %s", exc)
            return
        self._follow()

    def _follow(self) -> None:
        """Keep the picked robot's log at the match's time and pace (after a seek, a play or a pause)."""
        if self.match_replay is None or self.selected is None:
            return
        state = self.match_replay.replay.state
        player = self.ui.tools.replay
        player.speed = state.speed
        player.seek_time(state.time)
        if state.playing:
            player.play()
        else:
            player.pause()

    # --- drawing -------------------------------------------------------------------------------------------

    def _show_link(self, what: str, state: LinkState) -> None:
        self._states[what] = state
        parts = [f"{name}: {'connected' if s.connected else s.phase}" for name, s in self._states.items()]
        colours = GOOD if all(s.connected for s in self._states.values()) else QUIET
        self.status_line.content = banner("links", [" &middot; ".join(parts)], colours, LINKS_ID)

    def _render_loop(self) -> None:
        while not self._stop.wait(1.0 / RENDER_HZ):
            self.ui.render()
            for panel in self.panels:
                try:
                    panel.render()
                except Exception:
                    log.exception("panel %s failed to render", type(panel).__name__)
