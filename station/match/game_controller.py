"""The GameController of a simulated match: the 2006 game's states, clock, score, kick-off and penalties.

It is the state machine alone, driven by the world's time (`update(now)`, seconds of simulated time, so a
match slower or faster than real time keeps the rules' times) and by the referee's calls (`goal`,
`penalise`). What the players hear is `packet()`, a v18 control packet (protocol/gamecontroller.py); the
UDP side is station/match/gc_link.py. Because the players need nothing but those packets, the league's
GameController3 could stand in for this module.

The game (RULES-2006.md): INITIAL, then READY (the players walk to their kick-off positions; at most
`ready_time`, or less when the referee says all are in place), SET (`set_time`), PLAYING. A goal in
PLAYING scores and gives the other team the kick-off in a new READY. The half's clock runs in PLAYING only.
When it runs out, the first half ends and the second starts with a READY, the ends changed (the packets'
firstHalf tells the players) and the kick-off to the team that did not kick off first; after the second
half the game is FINISHED. A penalised robot is out for `penalty_time` s of game time, in any state, or till
half time (the officials place every robot for the second half); its release is an event, so that the match
runner puts it back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

from protocol.gamecontroller import (
    MAX_PLAYERS,
    NO_TEAM,
    STATES,
    ControlPacket,
    RobotInfo,
    TeamInfo,
)
from station.match import rules
from station.match.rules import Call

COLOURS = ("red", "blue")
HALF_TIME = "half time"  # the reason of every release at half time, in its event's text
#: The v18 colour codes of the uniforms (protocol.gamecontroller.COLOURS: 0 blue, 1 red).
COLOUR_CODES = {"red": 1, "blue": 0}
GOALIE = 1  # the goalie's player number


def check_colour(colour: str, where: str) -> None:
    """ValueError naming `where` unless `colour` is one of COLOURS."""
    if colour not in COLOURS:
        raise ValueError(f"{where}: colour {colour!r} is not one of {', '.join(COLOURS)}")


def other(colour: str) -> str:
    """The other team's colour."""
    return COLOURS[1 - COLOURS.index(colour)]


@dataclass(frozen=True)
class GameSettings:
    """One match's settings (times in seconds of game time)."""

    red_team: int = 1  # GameController team number of the red team
    blue_team: int = 2  # ... and of the blue team
    players: int = 4  # per team, the goalie included
    half: float = rules.HALF
    ready_time: float = rules.READY_TIME
    set_time: float = rules.SET_TIME
    penalty_time: float = rules.PENALTY_TIME
    first_kick_off: str = "red"  # the colour kicking off the first half

    def __post_init__(self) -> None:
        numbers = (self.red_team, self.blue_team)
        if self.red_team == self.blue_team or not all(0 <= n < NO_TEAM for n in numbers):
            raise ValueError(f"team numbers {numbers}: two different numbers in 0..{NO_TEAM - 1}")
        if not 1 <= self.players <= MAX_PLAYERS:
            raise ValueError(f"players {self.players}: outside 1..{MAX_PLAYERS}")
        times = {"half": self.half, "ready_time": self.ready_time, "set_time": self.set_time}
        times["penalty_time"] = self.penalty_time
        for name, value in times.items():
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} {value}: must be a positive number of seconds")
        if self.first_kick_off not in COLOURS:
            raise ValueError(f"first_kick_off {self.first_kick_off!r}: one of {', '.join(COLOURS)}")

    def team_number(self, colour: str) -> int:
        """The GameController team number of `colour`."""
        return self.red_team if colour == "red" else self.blue_team


class EventKind(StrEnum):
    """What a GameEvent is: the match runner acts on its kind, people read its text (the summary's and the log's
    `kind` is the value)."""

    READY = "ready"  # the game entered READY: a half begins, or after a goal
    SET = "set"
    PLAYING = "playing"
    FINISHED = "finished"
    GOAL = "goal"
    GOAL_REFUSED = "goal_refused"
    PENALTY = "penalty"
    RELEASED = "released"  # a penalty served, or ended by hand: the robot is put back
    RELEASED_AT_HALF_TIME = "released_at_half_time"  # a penalty ended by half time: the half-time carry places it
    HALF_TIME = "half_time"  # the first half is over, the teams change ends
    FULL_TIME = "full_time"  # the second half is over
    BUDGET = "budget"  # a team sent more team messages than its budget


#: The kind of the event of entering each state.
STATE_KINDS = {
    "READY": EventKind.READY,
    "SET": EventKind.SET,
    "PLAYING": EventKind.PLAYING,
    "FINISHED": EventKind.FINISHED,
}


@dataclass(frozen=True)
class GameEvent:
    """Something the GameController did, for the match log and the station's list of calls."""

    time: float  # s, game time
    kind: EventKind
    text: str  # what happened and why, for people
    colour: str | None = None  # the team concerned, if one
    number: int | None = None  # the robot concerned, if one


@dataclass
class Penalty:
    """A robot out of play: the call, and the game time it is released."""

    call: Call
    until: float  # s, game time


@dataclass
class _Team:
    score: int = 0
    messages: int = 0  # team messages counted so far
    over_budget: bool = False
    penalties: dict[int, Penalty] = field(default_factory=dict)  # player number -> penalty


class GameController:
    """The 2006 game as a state machine (module docstring); every change is a GameEvent in `events`.

    Every call takes the game time `now` and first advances the clocks to it (`update`), so a call may
    come between two updates; game time never goes back (ValueError).
    """

    def __init__(self, settings: GameSettings | None = None) -> None:
        self.settings = settings if settings is not None else GameSettings()
        self.state = "INITIAL"
        self.first_half = True
        self.kicking = self.settings.first_kick_off
        self.remaining = self.settings.half  # s of the half's clock
        self.budget = rules.message_budget(self.settings.half)
        self.events: list[GameEvent] = []
        self.kick_off_time: float | None = None  # s, game time PLAYING last began after a kick-off
        self._teams = {colour: _Team() for colour in COLOURS}
        self._now = 0.0
        self._state_since = 0.0  # s, game time the state began

    # --- the game's course ----------------------------------------------------------------------------------

    def start(self, now: float) -> None:
        """INITIAL -> READY: the players walk to their kick-off positions."""
        if self.state != "INITIAL":
            raise RuntimeError(f"start(): the game is {self.state}, not INITIAL")
        self._now = now
        self._enter("READY", now, f"first half, {self.kicking} kicks off")

    def update(self, now: float) -> list[GameEvent]:
        """Advance the clocks to `now` (s of game time, never backwards); return the events this caused."""
        if now < self._now:
            raise ValueError(f"update({now}): game time went back from {self._now}")
        first = len(self.events)
        if self.state == "PLAYING":
            self.remaining -= now - self._now
        self._now = now
        for colour in COLOURS:
            for number, penalty in sorted(self._teams[colour].penalties.items()):
                if now >= penalty.until:
                    self._release(colour, number, now, f"{penalty.call.value}: {self.settings.penalty_time:g} s served")
        since = now - self._state_since
        if self.state == "READY" and since >= self.settings.ready_time:
            self._enter("SET", now, f"READY's {self.settings.ready_time:g} s are over")
        elif self.state == "SET" and since >= self.settings.set_time:
            self._enter("PLAYING", now, f"kick-off for {self.kicking}")
            self.kick_off_time = now
        elif self.state == "PLAYING" and self.remaining <= 0.0:
            self._end_half(now)
        return self.events[first:]

    def all_in_place(self, now: float) -> None:
        """The referee says every robot is at its kick-off position: READY -> SET before READY's time is up."""
        self.update(now)
        if self.state == "READY":
            self._enter("SET", now, "every robot in place")

    def goal(self, colour: str, now: float, reason: str) -> bool:
        """`colour` scored (the referee's call, with why). Counted in PLAYING only; then READY, the other team
        kicks off. A team over its message budget scores nothing (RULES-2006.md). True if the goal counts."""
        check_colour(colour, "the GameController")
        self.update(now)
        if self.state != "PLAYING":
            self._event(now, EventKind.GOAL_REFUSED, f"{colour}: no goal in {self.state} ({reason})", colour)
            return False
        team = self._teams[colour]
        if team.over_budget:
            text = f"{colour}: over its message budget, the goal does not count"
            self._event(now, EventKind.GOAL_REFUSED, text, colour)
        else:
            team.score += 1
            self._event(now, EventKind.GOAL, f"{colour} scores ({reason}): {self.score_text()}", colour)
        self.kicking = other(colour)
        self._enter("READY", now, f"after the goal, {self.kicking} kicks off")
        return not team.over_budget

    def penalise(self, colour: str, number: int, call: Call, now: float, reason: str) -> None:
        """Take robot (`colour`, `number`) out for `penalty_time` s for `call` (the referee's, with why)."""
        self._check_robot(colour, number)
        self.update(now)
        team = self._teams[colour]
        if number in team.penalties:
            raise ValueError(f"{colour} {number} is already penalised ({team.penalties[number].call.value})")
        team.penalties[number] = Penalty(call, now + self.settings.penalty_time)
        self._event(now, EventKind.PENALTY, f"{colour} {number}: {call.value} ({reason})", colour, number)

    def release(self, colour: str, number: int, now: float, reason: str) -> None:
        """Put a penalised robot back in play (its time served, or by hand); ValueError if it is not out."""
        self._check_robot(colour, number)
        self.update(now)
        if number not in self._teams[colour].penalties:
            raise ValueError(f"{colour} {number} is not penalised")
        self._release(colour, number, now, reason)

    def count_message(self, colour: str, now: float) -> None:
        """One team message of `colour` was sent; past the half's budget the team's goals are lost (RULES-2006.md)."""
        check_colour(colour, "the GameController")
        self.update(now)
        team = self._teams[colour]
        team.messages += 1
        if team.messages > self.budget and not team.over_budget:
            team.over_budget, lost = True, team.score
            team.score = 0
            text = f"{colour} sent more than its {self.budget} team messages: its {lost} goal(s) are lost"
            self._event(now, EventKind.BUDGET, text, colour)

    # --- what it tells ----------------------------------------------------------------------------------------

    def score(self, colour: str) -> int:
        """Goals of `colour` so far."""
        return self._teams[colour].score

    def score_text(self) -> str:
        """The score as the match prints it: 'red 1 : 3 blue'."""
        return f"red {self.score('red')} : {self.score('blue')} blue"

    def penalty(self, colour: str, number: int) -> Penalty | None:
        """The penalty robot (`colour`, `number`) is serving, or None."""
        return self._teams[colour].penalties.get(number)

    def messages_left(self, colour: str) -> int:
        """Team messages `colour` may still send in this half."""
        return max(0, self.budget - self._teams[colour].messages)

    def packet(self, packet_number: int = 0) -> ControlPacket:
        """The v18 control packet of the game now (teams in the order red, blue)."""
        secondary = 0.0
        if self.state == "READY":
            secondary = self.settings.ready_time - (self._now - self._state_since)
        elif self.state == "SET":
            secondary = self.settings.set_time - (self._now - self._state_since)
        return ControlPacket(
            packet_number=packet_number % 256,
            players_per_team=self.settings.players,
            state=STATES.index(self.state),
            first_half=int(self.first_half),
            kicking_team=self.settings.team_number(self.kicking) if self.state != "FINISHED" else NO_TEAM,
            secs_remaining=max(0, math.ceil(self.remaining)),
            secondary_time=max(0, math.ceil(secondary)),
            teams=(self._team_info("red"), self._team_info("blue")),
        )

    # --- inside -------------------------------------------------------------------------------------------

    def _team_info(self, colour: str) -> TeamInfo:
        team = self._teams[colour]
        players = tuple(self._robot_info(team, number) for number in range(1, MAX_PLAYERS + 1))
        code = COLOUR_CODES[colour]
        return TeamInfo(
            team_number=self.settings.team_number(colour),
            field_player_colour=code,
            goalkeeper_colour=code,
            goalkeeper=GOALIE,
            score=team.score,
            message_budget=self.messages_left(colour),
            players=players,
        )

    def _robot_info(self, team: _Team, number: int) -> RobotInfo:
        penalty = team.penalties.get(number)
        if penalty is None:
            return RobotInfo()
        return RobotInfo(penalty.call.code, min(255, max(0, math.ceil(penalty.until - self._now))))

    def _release(self, colour: str, number: int, now: float, reason: str, at_half_time: bool = False) -> None:
        del self._teams[colour].penalties[number]
        kind = EventKind.RELEASED_AT_HALF_TIME if at_half_time else EventKind.RELEASED
        self._event(now, kind, f"{colour} {number} back in play ({reason})", colour, number)

    def _end_half(self, now: float) -> None:
        if not self.first_half:
            self._event(now, EventKind.FULL_TIME, f"the second half is over: {self.score_text()}")
            self._enter("FINISHED", now, "the game is over")
            return
        self.first_half = False
        self.remaining = self.settings.half
        for colour in COLOURS:  # the officials carry every robot to its new half: no penalty outlasts half time
            for number in sorted(self._teams[colour].penalties):
                self._release(colour, number, now, HALF_TIME, at_half_time=True)
        for team in self._teams.values():  # a budget for each half (rules.message_budget); goals lost stay lost
            team.messages, team.over_budget = 0, False
        self.kicking = other(self.settings.first_kick_off)
        self._event(now, EventKind.HALF_TIME, f"half time, {self.score_text()}; the teams change ends")
        self._enter("READY", now, f"second half, {self.kicking} kicks off")

    def _enter(self, state: str, now: float, reason: str) -> None:
        self.state, self._state_since = state, now
        self._event(now, STATE_KINDS[state], f"{state}: {reason}")

    def _event(
        self, now: float, kind: EventKind, text: str, colour: str | None = None, number: int | None = None
    ) -> None:
        self.events.append(GameEvent(now, kind, text, colour, number))

    def _check_robot(self, colour: str, number: int) -> None:
        check_colour(colour, "the GameController")
        if not 1 <= number <= self.settings.players:
            raise ValueError(f"{colour} {number}: player numbers are 1..{self.settings.players}")
