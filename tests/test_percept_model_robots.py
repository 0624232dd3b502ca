"""Robots in the sensor model (sim/percept_model.py, the `--percepts model` path), against a real Arena's truth:
the other robots are seen as vision's robot percepts are (kind "robot", named by the uniform), by the same rules as
the landmarks and the ball (in the field of view, within range, detected with the model's probability, with its
distance and bearing noise), nearest first; never the robot itself, nor a robot behind it or out of range."""

from __future__ import annotations

import math
import statistics
from pathlib import Path

from protocol.angles import wrap
from protocol.messages import Percept, Pose2D
from sim.arena import Arena, ArenaConfig, RobotId
from sim.percept_model import ROBOT, OtherRobot, PerceptModelConfig, SimulatedPercepts

SEED = 3
FRAMES = 200  # camera frames looked at
#: Where the robots stand (field frame, m, m, rad). The camera robot, red 1, looks along +x with its head level.
PLACES = {
    ("red", 1): (-1.0, 0.0, 0.0),
    ("blue", 1): (0.0, 0.2, math.pi),  # 1.02 m ahead, a little left: seen
    ("red", 2): (-0.4, -0.3, 0.0),  # 0.67 m ahead, right: seen (a mate)
    ("blue", 2): (-2.0, 0.0, 0.0),  # behind: not seen
    ("red", 3): (2.3, 0.1, 0.0),  # 3.3 m ahead: beyond robot_max_distance
    ("blue", 3): (-1.0, 1.2, 0.0),  # straight left, out of the field of view
}
SEEN = {("blue", 1), ("red", 2)}


def placement(tmp_path: Path) -> Path:
    rows = [f"[{c}.{n}]\nx = {x}\ny = {y}\ntheta = {th}" for (c, n), (x, y, th) in PLACES.items()]
    path = tmp_path / "robots.toml"
    path.write_text("\n".join(rows) + "\n[ball]\nx = 0.5\ny = -1.0\n")
    return path


def true_polar(me: Pose2D, other: Pose2D) -> tuple[float, float]:
    dx, dy = other.x - me.x, other.y - me.y
    return math.hypot(dx, dy), wrap(math.atan2(dy, dx) - me.theta)


def robot_percepts(percepts: tuple[Percept, ...]) -> list[Percept]:
    return [p for p in percepts if p.kind == ROBOT]


def test_the_arena_s_sensor_model_sees_the_robots_in_view_by_their_uniform(tmp_path: Path):
    config = ArenaConfig(red=3, blue=3, seed=SEED, camera=False, placement=placement(tmp_path))
    me = RobotId("red", 1)
    seen: dict[str, list[Percept]] = {"red": [], "blue": []}
    with Arena(config) as arena:
        for _ in range(FRAMES):
            arena.advance()
            frame = robot_percepts(arena.percepts(me)[0].objects)
            assert [p.distance for p in frame] == sorted(p.distance for p in frame), "nearest first"
            assert len(frame) <= len(SEEN), f"saw a robot out of view, or itself: {frame}"
            for p in frame:
                seen[p.name].append(p)
        truth = {(r.colour, r.number): r.pose for r in arena.truth().robots}
    cfg = PerceptModelConfig()
    for colour, number in SEEN:
        d, bearing = true_polar(truth[me.colour, me.number], truth[colour, number])
        percepts = seen[colour]
        rate = len(percepts) / FRAMES
        assert abs(rate - cfg.detection) < 0.07, f"{colour} {number}: seen in {rate:.0%} of frames"
        distance_error = statistics.median(abs(p.distance - d) / d for p in percepts)
        assert 0.1 * cfg.distance_noise * d < distance_error < 2 * cfg.distance_noise * d, "the distance's noise"
        bearing_error = statistics.median(abs(wrap(p.bearing - bearing)) for p in percepts)
        assert 0.1 * cfg.bearing_noise < bearing_error < 2 * cfg.bearing_noise, "the bearing's noise"
        assert all(p.confidence == cfg.confidence and p.field_position is None for p in percepts)


def test_robots_out_of_view_draw_no_noise_and_change_nothing_else():
    """A robot out of view or range costs the model no draw: the rest of the frame is as without it (a single-robot
    run, which has no others, gets the percepts it always got)."""
    robot, pan = Pose2D(-1.0, 0.0, 0.0), 0.0
    hidden = [OtherRobot("blue", -2.0, 0.0), OtherRobot("red", 3.0, 0.0), OtherRobot("blue", -1.0, 1.0)]
    alone, with_hidden = SimulatedPercepts(seed=SEED), SimulatedPercepts(seed=SEED)
    for k in range(30):
        assert alone.sense(k / 30, k, robot, pan, (0.0, 0.0)) == with_hidden.sense(
            k / 30, k, robot, pan, (0.0, 0.0), hidden
        )


def test_a_robot_the_head_turns_to_is_seen():
    """The field of view follows the head: a robot straight left is seen once the head pans towards it."""
    model = SimulatedPercepts(PerceptModelConfig(detection=1.0), seed=SEED)
    robot, left = Pose2D(0.0, 0.0, 0.0), [OtherRobot("blue", 0.0, 1.0)]
    assert robot_percepts(model.sense(0.0, 0, robot, 0.0, None, left)[0].objects) == []
    (percept,) = robot_percepts(model.sense(0.0, 1, robot, math.pi / 2, None, left)[0].objects)
    assert percept.name == "blue" and abs(percept.distance - 1.0) < 0.1 and abs(percept.bearing - math.pi / 2) < 0.1
