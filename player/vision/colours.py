"""The colour classes of the classified image (report Sec. 3.1), one byte per pixel."""

from __future__ import annotations

from enum import IntEnum


class Colour(IntEnum):
    """Colour class of a pixel. The value is what the colour table and classified images hold."""

    UNKNOWN = 0
    GREEN = 1  # field carpet
    WHITE = 2  # lines, beacon bottoms, goal frames
    ORANGE = 3  # ball
    YELLOW = 4  # yellow goal, yellow beacon bands
    SKYBLUE = 5  # sky-blue goal, sky-blue beacon bands
    PINK = 6  # beacon bands
    RED = 7  # red team's uniform (appended: values 0..6 keep their meaning in old logs and tables)
    BLUE = 8  # blue team's uniform


NUM_COLOURS = len(Colour)

#: RGB used to draw each class in monitors (classified image, regions).
DISPLAY_RGB: dict[Colour, tuple[int, int, int]] = {
    Colour.UNKNOWN: (40, 40, 40),
    Colour.GREEN: (30, 140, 40),
    Colour.WHITE: (245, 245, 245),
    Colour.ORANGE: (255, 130, 0),
    Colour.YELLOW: (240, 220, 0),
    Colour.SKYBLUE: (60, 170, 240),
    Colour.PINK: (255, 90, 200),
    Colour.RED: (200, 0, 20),
    Colour.BLUE: (20, 40, 200),
}

#: The uniform colour class of each team colour name (sim.robot.UNIFORMS' keys, GameState.colour's values).
UNIFORM_COLOURS: dict[str, Colour] = {"red": Colour.RED, "blue": Colour.BLUE}
