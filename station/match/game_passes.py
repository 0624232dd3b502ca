"""Passes in a match (issue 17): the officials count the passes each team tried and completed, from the truth.

The ball is followed from touch to touch (ball_touches.py). It has left a touch once it lies PASS_DISTANCE from
where it was touched (a kick or a push, not a dribble's contact). Then:

- a pass tried (`announced`): the ball left a robot that was announcing a pass (its latest team message, heard
  within passing.py's PASS_HEARD, names a mate in pass_to);
- completed (`announced_completed`): the ball is next touched by a mate of the kicker (`to_aimed` of them by the
  mate the pass named); it fails when the ball is next touched by the kicker itself or an opponent, or play stops
  or the ball is put back first (a goal, an out, the game stuck, the state leaves PLAYING): `failed` says why;
- the ball that left a robot announcing nothing and is next touched by a mate of it is counted apart
  (`unannounced_completed`): a touch that happened to reach a mate (a team that never passes has them too), not
  in the completion, which is of the announced passes only (issue 17's figure).

An intent is only heard from a robot that may pass (`intent_fault`: a player number in 1..MAX_PLAYERS, not
penalised, naming another such number); the rest is counted by why (`refused`), so that bad words neither count
passes nor grow the officials' memory. The team messages are the officials' ear (runner.py's TeamEar);
everything else is the world's truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from player.planner.passing import PASS_HEARD
from protocol.gamecontroller import MAX_PLAYERS
from protocol.messages import WorldTruth
from protocol.teammessage import NO_PASS, TeamMessage
from station.match.ball_touches import Point, Touch, TouchChain
from station.match.game_controller import COLOURS

PASS_DISTANCE = 0.5  # m: the ball this far from where it was touched has left the touch


@dataclass
class TeamPasses:
    """One team's passes."""

    announced: int = 0  # passes tried: kicked with a pass intent told
    announced_completed: int = 0  # of those, next touched by a mate
    to_aimed: int = 0  # completed by the very mate the intent named
    failed: dict[str, int] = field(default_factory=dict)  # why an announced pass failed
    unannounced_completed: int = 0  # the ball left a robot announcing nothing, next touched by a mate: no pass
    refused: dict[str, int] = field(default_factory=dict)  # intents heard and not believed, by why (intent_fault)

    def summary(self) -> dict[str, object]:
        """JSON-ready, with the completion (announced_completed per announced, 0 when none was announced)."""
        completion = round(self.announced_completed / self.announced, 3) if self.announced else 0.0
        return {
            "announced": self.announced,
            "announced_completed": self.announced_completed,
            "completion": completion,
            "to_aimed": self.to_aimed,
            "failed": dict(self.failed),
            "unannounced_completed": self.unannounced_completed,
            "refused": dict(self.refused),
        }


def intent_fault(message: TeamMessage) -> str | None:
    """Why the pass intent of `message` is not to be believed (None: it is): a player number out of 1..MAX_PLAYERS
    (`bad_number`), a penalised robot announcing (`penalised`), pass_to out of 1..MAX_PLAYERS (`out_of_range`) or
    naming the sender (`to_itself`). A message with no intent (pass_to NO_PASS) from a valid number is believed."""
    if not 1 <= message.number <= MAX_PLAYERS:
        return "bad_number"
    if message.pass_to == NO_PASS:
        return None
    if message.penalised:
        return "penalised"
    if not 1 <= message.pass_to <= MAX_PLAYERS:
        return "out_of_range"
    return "to_itself" if message.pass_to == message.number else None


def left_touch(touch: Touch, ball: Point) -> bool:
    """Whether the ball has left `touch`: PASS_DISTANCE from where it was touched."""
    return math.dist(touch.ball, ball) >= PASS_DISTANCE


class GamePasses:
    """Counts passes: `heard` each team message, `judge` each PLAYING frame, `drop` when the ball is put back."""

    def __init__(self) -> None:
        self.teams = {colour: TeamPasses() for colour in COLOURS}
        self._chain = TouchChain(left_touch)
        # (colour, number) -> (the mate its latest message named, or NO_PASS; when it was heard, s). Written by the
        # ear's thread, read by the officials': one dict item at a time, which the interpreter does atomically.
        # At most len(COLOURS) x MAX_PLAYERS items: only valid numbers of the two teams are kept.
        self._intents: dict[tuple[str, int], tuple[int, float]] = {}
        self._pending: tuple[str, int] | None = None  # an announced pass on its way: the team, the mate aimed at

    def heard(self, colour: str, message: TeamMessage, now: float) -> None:
        """A team message of `colour`'s heard at `now` (s of game time); an intent `intent_fault` finds fault with is
        refused (counted) and leaves the robot announcing nothing."""
        team = self.teams.get(colour)
        if team is None:
            return
        why = intent_fault(message)
        if why is not None:
            team.refused[why] = team.refused.get(why, 0) + 1
            if why == "bad_number":
                return
        self._intents[(colour, message.number)] = (NO_PASS if why is not None else message.pass_to, now)

    def announcing(self, robot: tuple[str, int], now: float) -> int:
        """The mate `robot` is announcing a pass to at `now` (NO_PASS: none)."""
        aimed, heard = self._intents.get(robot, (NO_PASS, 0.0))
        return aimed if now - heard <= PASS_HEARD else NO_PASS

    def judge(self, truth: WorldTruth) -> None:
        """Follow one frame of play."""
        step = self._chain.step(truth)
        if step.left is not None:
            kicker = step.left.robot
            aimed = self.announcing(kicker, truth.time)
            if aimed != NO_PASS:
                self.teams[kicker[0]].announced += 1
                self._pending = (kicker[0], aimed)
        if step.handover is None:
            return
        start, end = step.handover
        colour = start.robot[0]
        team = self.teams[colour]
        mate = end.robot[0] == colour and end.robot != start.robot
        pending, self._pending = self._pending, None
        if pending is not None:
            if mate:
                team.announced_completed += 1
                team.to_aimed += end.robot[1] == pending[1]
            else:
                why = "own touch" if end.robot == start.robot else "opponent"
                team.failed[why] = team.failed.get(why, 0) + 1
        elif mate:
            team.unannounced_completed += 1

    def drop(self, why: str) -> None:
        """The ball was put back or play stopped (`why`): an announced pass on its way fails."""
        if self._pending is not None:
            failed = self.teams[self._pending[0]].failed
            failed[why] = failed.get(why, 0) + 1
            self._pending = None
        self._chain.drop()

    def summary(self) -> dict[str, dict[str, object]]:
        """Colour -> that team's passes (TeamPasses.summary)."""
        return {colour: team.summary() for colour, team in self.teams.items()}
