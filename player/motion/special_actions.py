"""Special actions: keyframe motions read from text files, one file per action (player/config/actions/).

File format (one directive or keyframe a line; `#` starts a comment)::

    # Sit down.
    joints lf_rotator lf_abductor lf_knee rf_rotator ...     <- the joints the action drives
    0.5  smooth  s  s  s  ...                                 <- duration (s), interpolation, one value per joint
    0.8  linear  -20 5 100 = ...
    ball 0.17 -0.08                                           <- optional: where the action wants the ball

A keyframe line gives the time (s) to move from the previous keyframe (the first: from where the joints
are when the action starts) and how: `linear`, `smooth` (cosine ease in and out) or `step` (jump at the
end). Values are degrees, or `s` (the joint's angle in the stand posture), `=` (the angle the joint had
when the action started) or `*` (the previous keyframe's value). Joints the action does not list keep
their other driver: the head its head control, the rest the angles they had at the start. A kick names
with `ball x y` where the ball's centre must lie when it starts (m, robot frame: x forward from the body
centre, y left), so that the planner can put the ball there first (its paw swings through that point).
The action's name is the file's name without `.txt`. Any mistake raises ActionFileError naming the file
and line. `mirrored` gives an action's mirror image (left and right swapped), as a second try of a one-sided
motion (the roll off the back) the other way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from protocol import robot
from protocol.posture import stand_pose

DEFAULT_DIR = Path(__file__).resolve().parent.parent / "config" / "actions"
INTERPOLATIONS = ("linear", "smooth", "step")
STAND = "s"  # value: the joint's stand-posture angle
START = "="  # value: the joint's angle when the action starts
PREVIOUS = "*"  # value: the previous keyframe's value
BALL_REACH = 0.5  # m: a `ball` spot farther than this from the body centre (either axis) is not in front of a paw
SIDES = {"l": "r", "r": "l"}  # a leg's first letter, swapped in the mirror image
PANS = ("head_pan", "tail_pan")  # joints whose angle (positive: to the left) changes sign in the mirror image


class ActionFileError(ValueError):
    """A special-action file is broken; the message names the file and line."""

    def __init__(self, path: str, line: int, text: str) -> None:
        super().__init__(f"{path}:{line}: {text}" if line else f"{path}: {text}")
        self.path = path
        self.line = line


@dataclass(frozen=True)
class Keyframe:
    """Values (rad; NaN = the angle at the start) reached `duration` s after the previous keyframe."""

    duration: float  # s
    interpolation: str
    values: tuple[float, ...]  # rad, one per SpecialAction.joints; NaN: the start angle


@dataclass(frozen=True)
class SpecialAction:
    """A named keyframe motion over some joints (indices into protocol.robot.JOINTS)."""

    name: str
    joints: tuple[int, ...]
    keyframes: tuple[Keyframe, ...]
    source: str = ""
    ball: tuple[float, float] | None = None  # m, robot frame: where the ball must lie at the start (kicks)

    @property
    def duration(self) -> float:
        """s, from start to the last keyframe."""
        return sum(k.duration for k in self.keyframes)

    def drives(self, joint: int) -> bool:
        """Whether the action moves joint `joint` (an index into JOINTS)."""
        return joint in self.joints

    def angles(self, elapsed: float, start: np.ndarray) -> np.ndarray:
        """Angles (rad) of the action's joints `elapsed` s after it started from the angles `start` (all joints)."""
        previous = start[list(self.joints)].astype(np.float64)
        for key in self.keyframes:
            goal = np.where(np.isnan(key.values), start[list(self.joints)], key.values)
            if elapsed < key.duration:
                f = elapsed / key.duration
                if key.interpolation == "smooth":
                    f = 0.5 - 0.5 * math.cos(math.pi * f)
                elif key.interpolation == "step":
                    f = 0.0
                return previous + f * (goal - previous)
            elapsed -= key.duration
            previous = goal
        return previous


def mirrored(action: SpecialAction) -> SpecialAction:
    """The mirror image of `action` about the body's midplane: left and right legs swapped, the pans and the
    `ball` spot's y negated (every range is symmetric, so the values stay in range). Named NAME_mirrored."""
    names = [robot.JOINT_NAMES[j] for j in action.joints]
    joints = tuple(robot.JOINT_INDEX[SIDES[n[0]] + n[1:] if n[:2] in robot.LEGS else n] for n in names)
    signs = np.array([-1.0 if n in PANS else 1.0 for n in names])
    keyframes = tuple(
        Keyframe(k.duration, k.interpolation, tuple(float(v) for v in signs * np.asarray(k.values)))
        for k in action.keyframes
    )
    ball = None if action.ball is None else (action.ball[0], -action.ball[1])
    return SpecialAction(f"{action.name}_mirrored", joints, keyframes, action.source, ball)


def parse_action(text: str, name: str, source: str) -> SpecialAction:
    """A SpecialAction from a file's text; ActionFileError names `source` and the line of any mistake."""
    stand = stand_pose()
    joints: list[int] | None = None
    keyframes: list[Keyframe] = []
    ball: tuple[float, float] | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        words = raw.split("#", 1)[0].split()
        if not words:
            continue
        if words[0] == "ball":
            if ball is not None:
                raise ActionFileError(source, number, "a second 'ball' line")
            ball = _ball(words, source, number)
            continue
        if words[0] == "joints":
            if joints is not None:
                raise ActionFileError(source, number, "a second 'joints' line")
            joints = []
            for word in words[1:]:
                if word not in robot.JOINT_INDEX:
                    raise ActionFileError(
                        source, number, f"no joint named {word!r}; joints: {', '.join(robot.JOINT_NAMES)}"
                    )
                if robot.JOINT_INDEX[word] in joints:
                    raise ActionFileError(source, number, f"joint {word!r} listed twice")
                joints.append(robot.JOINT_INDEX[word])
            if not joints:
                raise ActionFileError(source, number, "'joints' names no joint")
            continue
        if joints is None:
            raise ActionFileError(source, number, "expected a 'joints ...' line before the first keyframe")
        keyframes.append(_keyframe(words, joints, keyframes, stand, source, number))
    if joints is None:
        raise ActionFileError(source, 0, "no 'joints' line")
    if not keyframes:
        raise ActionFileError(source, 0, "no keyframes")
    return SpecialAction(name, tuple(joints), tuple(keyframes), source, ball)


def _ball(words: list[str], source: str, number: int) -> tuple[float, float]:
    """The `ball x y` line: metres, robot frame, each within BALL_REACH."""
    if len(words) != 3:
        raise ActionFileError(source, number, f"'ball' takes x and y (m), got {len(words) - 1} values")
    try:
        x, y = float(words[1]), float(words[2])
    except ValueError:
        raise ActionFileError(source, number, f"'ball' x and y must be numbers of metres, got {words[1:]}") from None
    if not (math.isfinite(x) and math.isfinite(y) and abs(x) <= BALL_REACH and abs(y) <= BALL_REACH):
        raise ActionFileError(source, number, f"'ball' x and y must be within +/-{BALL_REACH} m, got {x} {y}")
    return x, y


def _keyframe(
    words: list[str], joints: list[int], before: list[Keyframe], stand: np.ndarray, source: str, number: int
) -> Keyframe:
    if len(words) != 2 + len(joints):
        raise ActionFileError(
            source, number, f"a keyframe is: duration, interpolation and {len(joints)} values; got {len(words)} words"
        )
    try:
        duration = float(words[0])
    except ValueError:
        raise ActionFileError(source, number, f"duration {words[0]!r} is not a number of seconds") from None
    if not (math.isfinite(duration) and 0.0 < duration <= 60.0):
        raise ActionFileError(source, number, f"duration must be in (0, 60] s, got {words[0]}")
    if words[1] not in INTERPOLATIONS:
        raise ActionFileError(
            source, number, f"interpolation must be one of {', '.join(INTERPOLATIONS)}, got {words[1]!r}"
        )
    values: list[float] = []
    for column, (joint, word) in enumerate(zip(joints, words[2:])):
        spec = robot.JOINTS[joint]
        if word == STAND:
            value = float(stand[joint])
        elif word == START:
            value = math.nan
        elif word == PREVIOUS:
            if not before:
                raise ActionFileError(source, number, f"{spec.name}: '*' needs a previous keyframe")
            value = before[-1].values[column]
        else:
            try:
                value = math.radians(float(word))
            except ValueError:
                raise ActionFileError(
                    source, number, f"{spec.name}: {word!r} is not a number of degrees, s, = or *"
                ) from None
            if not math.isfinite(value):
                raise ActionFileError(source, number, f"{spec.name}: {word!r} is not finite")
            lo, hi = math.degrees(spec.lower), math.degrees(spec.upper)
            if not spec.lower - 1e-9 <= value <= spec.upper + 1e-9:
                raise ActionFileError(
                    source, number, f"{spec.name}: {word} deg is outside its range {lo:.0f}..{hi:.0f} deg"
                )
        values.append(value)
    return Keyframe(duration, words[1], tuple(values))


def load_action(path: str | Path) -> SpecialAction:
    """One action file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ActionFileError(str(path), 0, f"cannot be read: {exc}") from None
    return parse_action(text, path.stem, str(path))


def load_actions(folder: str | Path = DEFAULT_DIR) -> dict[str, SpecialAction]:
    """Every `*.txt` action in `folder`, by name (sorted)."""
    folder = Path(folder)
    files = sorted(folder.glob("*.txt"))
    if not files:
        raise ActionFileError(str(folder), 0, "holds no action files (*.txt)")
    return {f.stem: load_action(f) for f in files}
