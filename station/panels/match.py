"""The match station's panels: the game board, the team table and every robot of the shared world on the field.

Fed by three links: the officials' feed (MatchState: the GameController, the referee's calls, what the teams'
radios say, each player's dock), the world's station link (WorldTruth every robot's and the ball's truth,
WorldStatus each robot's link figures in the lockstep) and the one player shown in detail (its PlannerState
and PlayerStatus: the others send the station nothing).
"""

from __future__ import annotations

import math
import threading
from html import escape

import numpy as np
import viser

from protocol import field as F
from protocol.body_link import WorldStatus
from protocol.messages import MatchState, PlannerState, PlayerStatus, WorldTruth
from protocol.schema import Message
from station.panels.base import HtmlPanel, Panel
from station.panels.field import FieldView
from station.panels.game import STATE_COLOURS, clock_text
from station.panels.html import QUIET, banner, note, table

RGB = tuple[int, int, int]
TEAM_COLOURS: dict[str, RGB] = {"red": (215, 45, 45), "blue": (45, 85, 215)}
SELECTED_COLOUR: RGB = (255, 235, 60)
SELECTED_RING = 0.22  # m, radius of the ring under the robot shown in detail
SEES_BALL = 1.0  # s: a robot whose team message says it saw the ball this recently "sees" it
GAME_ID = "match-game"  # the game board's HTML id (for browser tests)
TEAM_ID = "match-team"  # the team table's
CALLS_SHOWN = 8  # referee calls and GameController events listed, newest first
RobotKey = tuple[str, int]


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

    def __init__(self, server: viser.ViserServer) -> None:
        super().__init__(server, "no robots yet (waiting for the match's officials)")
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
            html += note("pick a robot below to see its camera, vision, planner ...")
        self.show(html)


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

    def __init__(self, server: viser.ViserServer, field: FieldView, root: str = "/field/world") -> None:
        super().__init__()
        self._server, self._field, self._root = server, field, root
        self._robots: dict[RobotKey, viser.FrameHandle] = {}
        self._selected: RobotKey | None = None
        self._last: WorldTruth | None = None
        self._select_lock = threading.Lock()  # guards _selected and _last (render thread, callbacks)
        angles = np.linspace(0.0, 2 * math.pi, 33)
        ring = [(SELECTED_RING * math.cos(a), SELECTED_RING * math.sin(a), 0.004) for a in angles]
        self.ring = server.scene.add_line_segments(
            f"{root}/selected",
            points=np.array(list(zip(ring[:-1], ring[1:])), np.float32),
            colors=SELECTED_COLOUR,
            thickness=0.02,
            visible=False,
        )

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
            pose = robot.pose
            self._field.place(node, (pose.x, pose.y, robot.height, robot.roll, robot.pitch, pose.theta))
            if key == selected:
                self._field.place(self.ring, (pose.x, pose.y, 0.0, 0.0, 0.0, 0.0))
        self._field.place(self._field.ball, (*truth.ball, 0.0, 0.0, 0.0))


def field_box() -> tuple[float, float]:
    """Half the carpet's length and width (m): where a ball or a robot may be placed."""
    return F.CARPET_LENGTH / 2, F.CARPET_WIDTH / 2
