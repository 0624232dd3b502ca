"""The match station's panels: the game board, the team table and every robot of the shared world on the field.

Fed by three links: the officials' feed (MatchState: the GameController, the referee's calls, what the teams'
radios say, each player's dock), the world's station link (WorldTruth every robot's and the ball's truth,
WorldStatus each robot's link figures in the lockstep) and the one player shown in detail (its PlannerState
and PlayerStatus: the others send the station nothing).
"""

from __future__ import annotations

import asyncio
import logging
import math
import threading
from collections.abc import Callable
from html import escape

import viser

from protocol import field as F
from protocol.body_link import WorldStatus
from protocol.messages import Environment, MatchState, PlannerState, PlayerStatus, PoseEstimate, WorldTruth
from protocol.schema import Message
from station.panels.base import HtmlPanel, Panel
from station.panels.field import FieldView
from station.panels.field_marks import object_on_field, ring_segments
from station.panels.game import STATE_COLOURS, clock_text
from station.panels.html import QUIET, banner, note, table

log = logging.getLogger(__name__)

RGB = tuple[int, int, int]
TEAM_COLOURS: dict[str, RGB] = {"red": (215, 45, 45), "blue": (45, 85, 215)}
SELECTED_COLOUR: RGB = (255, 235, 60)
SELECTED_RING = 0.22  # m, radius of the ring under the robot shown in detail
RING_Z = 0.005  # m, rings sit just above the lines
SEES_BALL = 1.0  # s: a robot whose team message says it saw the ball this recently "sees" it
GAME_ID = "match-game"  # the game board's HTML id (for browser tests)
TEAM_ID = "match-team"  # the team table's
CALLS_SHOWN = 8  # referee calls and GameController events listed, newest first
ME_BALL_COLOUR: RGB = (255, 110, 0)  # the Localization view's ME ball (orange)
TEAM_BALL_COLOUR: RGB = (230, 40, 200)  # magenta: no robot, ball or line on the field has it
BELIEF_RING = 0.07  # m, radius of the rings drawn round the believed balls (the ball's radius is 0.042)
BELIEFS_ID = "match-beliefs"  # the ball beliefs' line HTML id (for browser tests)
NO_BELIEFS = "ball beliefs: orange ring ME's ball, magenta ring the team ball (of the robot in detail)"
SHOW_LABEL = "Show"  # the team panel's buttons, a robot each
RobotKey = tuple[str, int]
PickFn = Callable[[RobotKey], None]  # a robot clicked (on the field or in the team panel)


def robot_name(key: RobotKey) -> str:
    """'red 2': how the match names a robot (the dropdown's options too)."""
    return f"{key[0]} {key[1]}"


def parse_robot_name(name: str) -> RobotKey | None:
    """The robot `robot_name` gave, or None for anything else (the dropdown's 'none')."""
    parts = name.split()
    if len(parts) != 2 or parts[0] not in TEAM_COLOURS or not parts[1].isdigit():
        return None
    return parts[0], int(parts[1])


class GameBoard(HtmlPanel):
    """GameController state, score, half and clock, the kick-off team, each penalty with its time left, and the
    officials' latest calls with their reasons."""

    message_types = (MatchState.TYPE,)

    def __init__(self, server: viser.ViserServer) -> None:
        super().__init__(server, "waiting for the match's officials (MatchState)")

    def draw(self, latest: dict[str, Message]) -> None:
        match = latest[MatchState.TYPE]
        assert isinstance(match, MatchState)
        half = "first" if match.first_half else "second"
        kick = f" &middot; kick-off <b>{escape(match.kicking)}</b>" if match.kicking else ""
        lines = [
            f"<span id='{GAME_ID}-score'>red <b>{match.score[0]} : {match.score[1]}</b> blue</span>",
            f"{half} half &middot; {clock_text(math.ceil(match.secs_remaining))} left{kick}",
            f"team messages left: red {match.messages_left[0]}, blue {match.messages_left[1]}",
        ]
        html = banner(match.state, lines, STATE_COLOURS.get(match.state, QUIET))
        if match.penalties:
            rows = [[robot_name((p.colour, p.number)), escape(p.call), f"{p.secs_left:.0f}"] for p in match.penalties]
            html += table(rows, header=["penalised", "call", "s left"], align_right_from=2)
        calls = [
            [f"{c.time:.1f}", escape(c.source), f"<b>{escape(c.kind)}</b>: {escape(c.text)}"]
            for c in reversed(match.calls[-CALLS_SHOWN:])
        ]
        html += table(calls, header=["t s", "by", "call"], align_right_from=3) if calls else note("no calls yet")
        self.show(f"<div id='{GAME_ID}'>{html}</div>")


class TeamTable(HtmlPanel):
    """A row per robot: number, role, the action under way, sees the ball, last team message, messages/s and the
    team's budget left, Core time, crashes, link lateness. Action, Core time and the player's crash count come
    from the robot shown in detail only (the others send nothing); the rest from the officials and the world."""

    message_types = (MatchState.TYPE, WorldStatus.TYPE, PlannerState.TYPE, PlayerStatus.TYPE)

    def __init__(self, server: viser.ViserServer, on_pick: PickFn | None = None) -> None:
        """`on_pick`: called with the robot whose button (under the table, one a row) is clicked."""
        super().__init__(server, "no robots yet (waiting for the match's officials)")
        # viser has no clickable table rows: a button a row, in the rows' order, under the table.
        self.buttons = server.gui.add_button_group(
            SHOW_LABEL, ["none"], visible=False, hint="show this robot in detail (as the dropdown below does)"
        )
        self._on_pick = on_pick
        self.buttons.on_click(self._clicked)
        self.selected: RobotKey | None = None
        self._match: MatchState | None = None
        self._world: WorldStatus | None = None
        self._planner: PlannerState | None = None
        self._status: PlayerStatus | None = None

    def select(self, key: RobotKey | None) -> None:
        """Show `key`'s player details from now on (what the old one sent is dropped)."""
        with self._lock:
            self.selected = key
            self._planner = self._status = None
            self._latest.pop(PlannerState.TYPE, None)
            self._latest.pop(PlayerStatus.TYPE, None)
            if self._match is not None:
                self._latest.setdefault(MatchState.TYPE, self._match)  # redraw with the new selection

    def forget(self) -> None:
        super().forget()
        with self._lock:
            self._match = self._world = self._planner = self._status = None

    async def _clicked(self, event: viser.GuiEvent[viser.GuiButtonGroupHandle]) -> None:
        """A button clicked. The group's value is shared by every browser: it is read here, on viser's event
        loop right after this click set it (a coroutine runs before the next message is handled), so that two
        browsers clicking at once each pick their own robot. The pick itself (it stops and starts links) runs
        on a worker thread, not on the event loop."""
        key = parse_robot_name(str(event.target.value))
        if key is not None and self._on_pick is not None:
            future = asyncio.get_running_loop().run_in_executor(None, self._on_pick, key)
            future.add_done_callback(_log_failure)

    def _show_buttons(self, match: MatchState) -> None:
        """A button a robot, in the table's order (sent only when the robots change)."""
        names = tuple(robot_name((r.colour, r.number)) for r in match.robots)
        if names and tuple(self.buttons.options) != names:
            self.buttons.options = names
        self.buttons.visible = bool(names)

    def draw(self, latest: dict[str, Message]) -> None:
        with self._lock:
            for kind in (MatchState, WorldStatus, PlannerState, PlayerStatus):
                message = latest.get(kind.TYPE)
                if isinstance(message, kind):
                    setattr(self, _SLOTS[kind.TYPE], message)
            match, world, planner, status, selected = (
                self._match,
                self._world,
                self._planner,
                self._status,
                self.selected,
            )
        if match is None:
            return
        self._show_buttons(match)
        links = {(r.colour, r.number): r for r in world.robots} if world is not None else {}
        budget = dict(zip(("red", "blue"), match.messages_left))
        rows = []
        for robot in match.robots:
            key = (robot.colour, robot.number)
            mine = key == selected
            link = links.get(key)
            late = "&ndash;"
            if link is not None and link.frames:
                late = f"{link.late} ({100.0 * link.late / link.frames:.0f}%)"
            seen = "&ndash;" if robot.last_message_age < 0 else ("yes" if 0 <= robot.ball_age <= SEES_BALL else "no")
            heard = "&ndash;" if robot.last_message_age < 0 else f"{robot.last_message_age:.1f} s"
            action = escape(planner.action) if mine and planner is not None else "&ndash;"
            core = f"{status.core_ms:.1f}" if mine and status is not None else "&ndash;"
            crashes = str(robot.restarts) + (f" +{status.crashes}" if mine and status is not None else "")
            name = f"<b>{robot_name(key)}</b>" if mine else robot_name(key)
            colour = TEAM_COLOURS.get(robot.colour, (0, 0, 0))
            name = f"<span style='color:rgb{colour}'>&#9632;</span> {name}"
            rows.append(
                [
                    name,
                    escape(robot.role) or "&ndash;",
                    action,
                    seen,
                    heard,
                    f"{robot.message_rate:.1f}",
                    str(budget.get(robot.colour, 0)),
                    core,
                    crashes,
                    late,
                ]
            )
        header = ["robot", "role", "action", "ball", "msg", "msg/s", "left", "core ms", "crash", "late"]
        html = f"<div id='{TEAM_ID}' style='white-space:nowrap;overflow-x:auto'>"
        html += table(rows, header=header, align_right_from=4) + "</div>"
        if selected is None:
            html += note("click a robot (here, on the field or below) to see its camera, vision, planner ...")
        self.show(html)


def _log_failure(future: asyncio.Future[None]) -> None:
    if not future.cancelled() and future.exception() is not None:
        log.error("picking a robot failed", exc_info=future.exception())


_SLOTS = {
    MatchState.TYPE: "_match",
    WorldStatus.TYPE: "_world",
    PlannerState.TYPE: "_planner",
    PlayerStatus.TYPE: "_status",
}


class WorldRobots(Panel):
    """Every robot of the world's truth on the field, solid in its team colour, the ball, and a ring under the
    robot shown in detail (its own estimate is drawn faint by the Localization view, from its player)."""

    message_types = (WorldTruth.TYPE,)

    def __init__(
        self, server: viser.ViserServer, field: FieldView, root: str = "/field/world", on_pick: PickFn | None = None
    ) -> None:
        """`on_pick`: called with the robot clicked on the field."""
        super().__init__()
        self._server, self._field, self._root, self._on_pick = server, field, root, on_pick
        self._robots: dict[RobotKey, viser.FrameHandle] = {}
        self._selected: RobotKey | None = None
        self._last: WorldTruth | None = None
        self._select_lock = threading.Lock()  # guards _selected and _last (render thread, callbacks)
        self.ring = add_ring(server, f"{root}/selected", SELECTED_RING, SELECTED_COLOUR, 0.02)

    @property
    def robots(self) -> dict[RobotKey, viser.FrameHandle]:
        """The robots drawn so far (scene frames by colour and number)."""
        return dict(self._robots)

    def select(self, key: RobotKey | None) -> None:
        """Ring `key` from the next truth on (None: no ring)."""
        with self._select_lock:
            self._selected = key
        if key is None:
            self.ring.visible = False

    def where(self, key: RobotKey | None) -> tuple[float, float, float] | None:
        """(x, y, theta) of robot `key` (None: the ball, theta 0) in the latest truth drawn; None if not known."""
        with self._select_lock:
            truth = self._last
        if truth is None:
            return None
        if key is None:
            return truth.ball[0], truth.ball[1], 0.0
        for robot in truth.robots:
            if (robot.colour, robot.number) == key:
                return robot.pose.x, robot.pose.y, robot.pose.theta
        return None

    def draw(self, latest: dict[str, Message]) -> None:
        truth = latest[WorldTruth.TYPE]
        assert isinstance(truth, WorldTruth)
        with self._select_lock:
            selected, self._last = self._selected, truth
        for robot in truth.robots:
            key = (robot.colour, robot.number)
            node = self._robots.get(key)
            if node is None:
                colour = TEAM_COLOURS.get(robot.colour, (90, 90, 100))
                name = f"{self._root}/{robot.colour}_{robot.number}"
                node = self._robots[key] = self._field.add_robot(name, colour, None)
                if self._on_pick is not None:  # a click on its body or head (children of the frame) picks it
                    node.on_click(lambda _event, key=key, pick=self._on_pick: pick(key))
            pose = robot.pose
            self._field.place(node, (pose.x, pose.y, robot.height, robot.roll, robot.pitch, pose.theta))
            if key == selected:
                self._field.place(self.ring, (pose.x, pose.y, 0.0, 0.0, 0.0, 0.0))
        self._field.place(self._field.ball, (*truth.ball, 0.0, 0.0, 0.0))


class BallBeliefs(HtmlPanel):
    """The robot in detail's two beliefs about the ball, on the field: My Environment's ball (an orange ring,
    placed from its pose estimate) and the team ball its planner fused from its mates' messages (a magenta
    ring); and a line saying where each is. Both are in the player's team frame, turned onto the field by the
    estimate's `defending` (protocol.field.team_frame)."""

    message_types = (PoseEstimate.TYPE, Environment.TYPE, PlannerState.TYPE)

    def __init__(self, server: viser.ViserServer, root: str = "/field/beliefs") -> None:
        super().__init__(server, NO_BELIEFS)
        self._estimate: PoseEstimate | None = None
        self._said: dict[str, str] = {}  # what the line says of each belief (each from its own message)
        # Bumped by forget() (another robot picked): a draw begun before it shows nothing of the old robot.
        self._generation = 0
        self.me_ball = add_ring(server, f"{root}/me_ball", BELIEF_RING, ME_BALL_COLOUR, 0.025)
        self.team_ball = add_ring(server, f"{root}/team_ball", BELIEF_RING, TEAM_BALL_COLOUR, 0.025)

    def forget(self) -> None:
        super().forget()
        with self._lock:
            self._generation += 1
            self._estimate = None
            self._said = {}
            self.me_ball.visible = self.team_ball.visible = False
            self.show(note(NO_BELIEFS))

    def draw(self, latest: dict[str, Message]) -> None:
        with self._lock:
            estimate = latest.get(PoseEstimate.TYPE)
            if isinstance(estimate, PoseEstimate) and estimate.defending in F.GOALS:
                self._estimate = estimate
            estimate, generation = self._estimate, self._generation
        if estimate is None:
            return  # no frame to draw the beliefs in yet
        x, y, theta = F.team_frame(estimate.x, estimate.y, estimate.theta, estimate.defending)
        said: dict[str, str] = {}
        places: dict[str, tuple[float, float] | None] = {}  # "me", "team": where the ring goes (None: hidden)
        environment = latest.get(Environment.TYPE)
        if isinstance(environment, Environment):
            ball = next((o for o in environment.objects if o.kind == "ball"), None)
            if ball is None:
                places["me"], said["me"] = None, "no ME ball"
            else:
                place = places["me"] = object_on_field(x, y, theta, ball.distance, ball.bearing)
                said["me"] = f"ME ball ({place[0]:+.2f}, {place[1]:+.2f}) m, {ball.age:.1f} s old"
        planner = latest.get(PlannerState.TYPE)
        if isinstance(planner, PlannerState):
            if planner.team_ball is None:
                places["team"], said["team"] = None, "no team ball (no mate has seen it lately)"
            else:
                tx, ty, _ = F.team_frame(planner.team_ball[0], planner.team_ball[1], 0.0, estimate.defending)
                places["team"] = (tx, ty)
                said["team"] = f"team ball ({tx:+.2f}, {ty:+.2f}) m from {planner.team_ball_mates} mate(s)"
        with self._lock:
            if generation != self._generation:
                return  # forgotten meanwhile: these beliefs are the old robot's
            for kind, place in places.items():
                _put(self.me_ball if kind == "me" else self.team_ball, place)
            self._said.update(said)
            if self._said:
                line = " &middot; ".join(self._said[k] for k in ("me", "team") if k in self._said)
                self.show(f"<span id='{BELIEFS_ID}'>{note(line)}</span>")


def _put(ring: viser.LineSegmentsHandle, place: tuple[float, float] | None) -> None:
    """The ring at `place` on the carpet, or hidden (None)."""
    if place is None:
        ring.visible = False
        return
    ring.position = (place[0], place[1], 0.0)
    ring.visible = True


def add_ring(
    server: viser.ViserServer, name: str, radius: float, colour: RGB, thickness: float
) -> viser.LineSegmentsHandle:
    """A ring of `radius` m on the carpet (hidden until placed), its centre at the node's position."""
    points = ring_segments(radius, RING_Z)
    return server.scene.add_line_segments(name, points=points, colors=colour, thickness=thickness, visible=False)


def field_box() -> tuple[float, float]:
    """Half the carpet's length and width (m): where a ball or a robot may be placed."""
    return F.CARPET_LENGTH / 2, F.CARPET_WIDTH / 2
