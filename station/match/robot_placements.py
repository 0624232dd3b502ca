"""The officials' side of the world's place_robots (sim/server.py): several robots, and the ball, placed in one
world frame by one command. A command costs the officials' thread a world frame (the world serves its station
link between frames), so a carry of eight robots one by one missed frames; in one batch it costs one.

`place_robots_args` builds the command's arguments, `read_answer` reads the world's answer: which robots it placed
and which it refused, and why (a wrong placement is refused alone, the others are placed).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from station.match.placement import Place


@dataclass(frozen=True)
class RobotPlacement:
    """Robot `colour` `number` to be set down at `place` (world frame), standing."""

    colour: str
    number: int
    place: Place


@dataclass(frozen=True)
class PlacementAnswer:
    """What the world did with a place_robots: the placements it carried out, those it refused with why, and
    the ball's outcome ("placed", a why, or None: no ball asked)."""

    placed: tuple[RobotPlacement, ...]
    refused: dict[tuple[str, int], str]
    ball: str | None


def place_robots_args(placements: Sequence[RobotPlacement], ball: tuple[float, float] | None) -> dict[str, object]:
    """The arguments of the world's place_robots for `placements` and the ball at `ball` (m, or None: left)."""
    robots = [
        {"colour": p.colour, "number": p.number, "x": p.place[0], "y": p.place[1], "theta": p.place[2]}
        for p in placements
    ]
    args: dict[str, object] = {"robots": robots}
    if ball is not None:
        args["ball"] = {"x": ball[0], "y": ball[1]}
    return args


def read_answer(placements: Sequence[RobotPlacement], value: object) -> PlacementAnswer:
    """The world's answer `value` to place_robots of `placements`; ValueError naming what is wrong if it is not
    one (a placement neither placed nor refused, an index out of range)."""
    if not isinstance(value, dict) or not {"placed", "refused", "ball"} <= set(value):
        raise ValueError(f"place_robots: the world's answer {value!r} is not {{placed, refused, ball}}")
    placed, refused = value["placed"], value["refused"]
    if not isinstance(placed, list) or not isinstance(refused, list):
        raise ValueError(f"place_robots: placed {placed!r} and refused {refused!r} must be lists")
    if not all(isinstance(entry, list) and len(entry) == 2 and isinstance(entry[0], int) for entry in refused):
        raise ValueError(f"place_robots: the answer's refused {refused!r} is not a list of [index, why]")
    indices = [*placed, *(entry[0] for entry in refused)]
    if sorted(i for i in indices if isinstance(i, int)) != list(range(len(placements))):
        raise ValueError(f"place_robots: the answer's placements {indices} are not each of 0..{len(placements) - 1}")
    ball = value["ball"]
    if ball is not None and not isinstance(ball, str):
        raise ValueError(f"place_robots: the answer's ball {ball!r} is not a text")
    by_index = {i: placements[i] for i in range(len(placements))}
    return PlacementAnswer(
        placed=tuple(by_index[i] for i in sorted(placed)),
        refused={(by_index[i].colour, by_index[i].number): str(why) for i, why in refused},
        ball=ball,
    )
