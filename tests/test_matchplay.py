"""Match play (issue 15) on the multi-layer planner, with staged inputs: robots in the way are walked round, a mate
at the ball is not charged, contact with an opponent ahead ends in a back-off before the pushing call, a field
player keeps out of its own penalty area, a held ball is let go before the holding call, and the kick-off
positions are legal. No simulator here: where a test needs the robot to move, it moves by its own walk requests
(the request's velocities integrated over each frame), as if the walk were perfect.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from player.planner.basic_skills import kick_spots
from player.planner.inputs import PlannerInputs
from player.planner.obstacles import AHEAD, steer_around
from player.planner.penalty_area import AREA_FRONT, AREA_HALF_WIDTH
from player.planner.planner import MultiLayerPlanner
from player.planner.world_model import SeenRobot
from protocol import field
from protocol import robot as spec
from protocol.messages import Environment, EnvironmentObject, GameState, MotionRequest, PoseEstimate
from tests.test_planner import FRAME, PARAMS, Crisp, causes, local

#: The referee's numbers (station/match/referee.py, rules.py), for judging what the planner did.
BALL_HOLDING_TIME = 3.0  # s
PUSHING_TIME = 3.0  # s
NOSE = 0.16  # m, a robot's nose ahead of its centre (the referee's OUTLINE_X)
Pose = tuple[float, float, float]
Robot = tuple[float, float, str]  # field x, y (m) and uniform


def planner(**changes: object) -> MultiLayerPlanner:
    return MultiLayerPlanner(dataclasses.replace(PARAMS, **changes), tracker=Crisp())


def scene(
    time: float, robot: Pose, ball: tuple[float, float] | None, robots: tuple[Robot, ...] = (), number: int = 2
) -> PlannerInputs:
    """What a red robot believing itself at `robot` (field frame, believed exactly) sees: the ball and `robots`."""
    objects = []
    for kind, name, point in [("ball", "ball", ball)] + [("robot", c, (x, y)) for x, y, c in robots]:
        if point is not None:
            x, y = local(robot, point)
            objects.append(EnvironmentObject(kind, name, math.hypot(x, y), math.atan2(y, x), 0.9, 10, 0.0))
    game = GameState("PLAYING", team=1, kicking_team=1, colour="red")
    pose = PoseEstimate(time, *robot, 0.9, "sloc")
    return PlannerInputs(time, game, Environment(time, round(time * 30), tuple(objects)), pose, number, 1)


def moved(robot: Pose, request: MotionRequest) -> Pose:
    """The pose one frame later, had the walk done exactly what `request` asks (a special action: standing)."""
    x, y, th = robot
    if request.special_action:
        return robot
    c, s = math.cos(th), math.sin(th)
    return (
        x + (c * request.forward - s * request.left) * FRAME,
        y + (s * request.forward + c * request.left) * FRAME,
        th + request.turn * FRAME,
    )


def walk(p: MultiLayerPlanner, robot: Pose, ball: tuple[float, float], seconds: float, **args: object) -> list[Pose]:
    """Step `p` for `seconds`, the robot moving by its requests; the poses, frame by frame."""
    poses = [robot]
    for i in range(round(seconds / FRAME)):
        request = p.step(scene(i * FRAME, poses[-1], ball, **args))  # type: ignore[arg-type]
        poses.append(moved(poses[-1], request))
    return poses


# --- robots in the way -------------------------------------------------------------------------------------------


def seen(x: float, y: float, mate: bool = False) -> SeenRobot:
    return SeenRobot(x, y, "red" if mate else "blue", mate, 0.0, 0.9)


def test_a_robot_on_the_path_gives_a_side_step_point_beside_it_on_the_far_side():
    c = PARAMS.avoid_clearance
    wx, wy = steer_around(2.0, 0.0, [seen(1.0, 0.1)], c, PARAMS.avoid_near)
    assert (wx, wy) == pytest.approx((1.0 + AHEAD * c, 0.1 - c)), "it lies left of the path: pass on its right"
    assert steer_around(2.0, 0.0, [seen(1.0, -0.1)], c, 0.15) == pytest.approx((1.0 + AHEAD * c, c - 0.1))
    assert steer_around(2.0, 0.0, [seen(1.0, c + 0.05)], c, 0.15) == (2.0, 0.0), "wide of the path"
    assert steer_around(2.0, 0.0, [seen(-0.5, 0.0)], c, 0.15) == (2.0, 0.0), "behind us"
    assert steer_around(2.0, 0.0, [seen(2.5, 0.0)], c, 0.15) == (2.0, 0.0), "beyond the target"
    assert steer_around(2.0, 0.0, [seen(1.9, 0.0)], c, 0.15) == (2.0, 0.0), "at the target: no way round"
    assert steer_around(2.0, 0.0, [seen(2.0 - c * 0.8, 0.0)], c, 0.15) != (2.0, 0.0), "near it: still round"
    assert steer_around(0.1, 0.0, [seen(0.05, 0.0)], c, 0.15) == (0.1, 0.0), "the last few cm: straight"


def test_walking_to_the_ball_goes_round_a_robot_standing_in_the_way():
    start, ball, other = (-1.5, 0.0, 0.0), (0.5, 0.0), (-0.6, 0.03, "blue")
    straight = walk(planner(), start, ball, 0.5)
    assert max(abs(y) for _, y, _ in straight) < 0.01, "nothing in the way: straight at it"
    poses = walk(planner(), start, ball, 12.0, robots=(other,))
    gap = min(math.hypot(x - other[0], y - other[1]) for x, y, _ in poses)
    assert gap > PARAMS.avoid_clearance * 0.6, f"passed within {gap:.2f} m of it"
    assert min(math.hypot(x - ball[0], y - ball[1]) for x, y, _ in poses) < PARAMS.approach_done, "and got there"
    assert gap > 0.25, "out of contact (the referee's PUSH_DISTANCE)"


def test_walking_to_a_position_goes_round_a_robot_in_the_way():
    p = planner()
    start, other = (-1.0, 0.0, 0.0), (-0.6, 0.0, "red")  # a mate, standing on the way to the kick-off spot
    poses = []
    robot = start
    for i in range(round(6.0 / FRAME)):
        inputs = dataclasses.replace(scene(i * FRAME, robot, None, (other,)), game=GameState("READY", team=1))
        robot = moved(robot, p.step(inputs))
        poses.append(robot)
    assert min(math.hypot(x - other[0], y - other[1]) for x, y, _ in poses) > PARAMS.avoid_clearance * 0.6


# --- a mate at the ball ------------------------------------------------------------------------------------------


def test_a_mate_at_the_ball_is_not_charged_we_keep_our_distance():
    ball, mate = (0.0, 0.0), (0.12, 0.0, "red")  # the mate has the ball at its chest
    p = planner()
    poses = walk(p, (-1.2, 0.0, 0.0), ball, 8.0, robots=(mate,))
    nearest = min(math.hypot(x - ball[0], y - ball[1]) for x, y, _ in poses)
    assert nearest > PARAMS.mate_keep_distance - 0.15, f"came within {nearest:.2f} m of the mate's ball"
    assert all(action != "grab_ball" for action, _, _ in causes(p)), "never grabbed"
    # The same ball with an opponent at it is ours to fight for: we close in.
    p = planner()
    poses = walk(p, (-1.2, 0.0, 0.0), ball, 8.0, robots=((0.12, 0.0, "blue"),))
    assert min(math.hypot(x - ball[0], y - ball[1]) for x, y, _ in poses) < 0.45


@pytest.mark.parametrize(
    ("robot", "ball"),
    [
        ((0.3, 1.6, math.pi), (0.0, 1.77)),  # on the side line: it was circled 2.17 m out (the carpet ends at 2.0)
        ((1.0, -1.5, 0.0), (1.6, -1.78)),  # on the other: 1.94 m
        ((-2.4, -1.4, math.pi / 2), (-2.7, -0.9)),  # on our goal line: 2.92 m behind it (the carpet ends at 3.0)
    ],
)
def test_a_ball_on_a_line_is_played_without_leaving_the_carpet(robot: Pose, ball: tuple[float, float]):
    """The referee takes out a robot whose centre is beyond the carpet's edge, 0.2 m beyond the side lines and 0.3 m
    behind the goal lines: going round such a ball to get behind it, the walk stops edge_margin short of the edge."""
    poses = walk(planner(), robot, ball, 12.0)
    assert max(abs(x) for x, _, _ in poses) <= field.CARPET_LENGTH / 2 - PARAMS.edge_margin + 0.02
    assert max(abs(y) for _, y, _ in poses) <= field.CARPET_WIDTH / 2 - PARAMS.edge_margin + 0.02
    assert min(math.hypot(x - ball[0], y - ball[1]) for x, y, _ in poses) < 0.3, "it still plays the ball"


def test_a_robot_too_near_a_mate_s_ball_backs_off_to_the_distance():
    p = planner()
    request = p.step(scene(0.0, (-0.3, 0.0, 0.0), (0.0, 0.0), ((0.12, 0.0, "red"),)))
    assert request.forward < 0, "nearer than mate_keep_distance: back off"


# --- pushing -----------------------------------------------------------------------------------------------------


def backing_times(leaves: float, seconds: float = 4.5) -> tuple[list[float], list[MotionRequest]]:
    """The frames (s) a robot in contact with an opponent ahead backs off in, and every request: the opponent
    stands between it and the ball and is seen there until `leaves` s (then it is gone)."""
    p = planner()
    robot, ball, other = (0.0, 0.0, 0.0), (0.6, 0.05), (0.22, 0.05, "blue")
    requests = []
    for i in range(round(seconds / FRAME)):
        t = i * FRAME
        requests.append(p.step(scene(t, robot, ball, (other,) if t < leaves else ())))
    assert p.push_guard.back_offs == 1
    return [i * FRAME for i, r in enumerate(requests) if r.forward < 0], requests


def test_in_contact_with_an_opponent_ahead_we_back_off_well_before_the_pushing_call():
    backing, requests = backing_times(math.inf)
    assert backing, "never backed off"
    assert PARAMS.push_back_off_after - 0.1 <= backing[0] <= PARAMS.push_back_off_after + 0.1
    assert backing[0] < PUSHING_TIME - 0.5, "well before the pushing call"
    first = requests[round(backing[0] / FRAME)]
    assert first.turn < 0, "turns away from it (it lies to our left)"
    assert first.forward == -PARAMS.back_off_speed
    # Still in contact: on, up to back_off_limit (a robot locked to the other dragged it along for seconds).
    assert len(backing) == pytest.approx(PARAMS.back_off_limit / FRAME, abs=2), "for back_off_limit"
    # The contact broken half a second into the back-off: back_off_time, no longer.
    backing, _ = backing_times(PARAMS.push_back_off_after + 0.5)
    assert len(backing) == pytest.approx(PARAMS.back_off_time / FRAME, abs=2), "for back_off_time"


def test_we_walk_no_nearer_to_an_opponent_nose_to_nose_but_step_round_it():
    """Nearer than push_brake_distance ahead, the forward walk is cut and the robot steps sideways away from the
    opponent (robots that walked nose past nose locked together), turning as it would; one beyond it, or beside us,
    or a mate, is walked on to."""
    p = planner()
    ball = (0.8, 0.05)  # beyond it: the walk to it goes straight on
    near = p.step(scene(0.0, (0.0, 0.0, 0.0), ball, ((0.3, 0.05, "blue"),)))
    assert near.forward == 0.0 and near.left == -PARAMS.push_brake_step and near.turn > 0.0, near
    assert p.push_guard.brakes == 1
    for other in ((0.45, 0.05, "blue"), (0.05, 0.3, "blue"), (0.3, 0.05, "red")):
        p = planner()
        request = p.step(scene(0.0, (0.0, 0.0, 0.0), ball, (other,)))
        assert request.forward > 0.0, (other, request)


def test_a_ball_at_an_opponent_s_chin_is_reached_round_it_and_the_brake_lets_go_in_time():
    """An opponent standing across our way with the ball at its chin, we coming from behind the ball: the brake's
    side step takes us round it to the ball (cut to a standstill, the attacker stood 0.25 m off the ball for good:
    the walk to a ball goes straight at it in its last 0.25 m). And no stretch of braking outlasts push_brake_time."""
    opponent, ball = (0.0, 0.0), (0.0, 0.18)  # it faces +y, the ball at its chin
    start = (ball[0] + 1.2 * math.cos(2.6), ball[1] + 1.2 * math.sin(2.6), 2.6 + math.pi)  # 150 degrees round
    p = planner()
    poses = walk(p, start, ball, 6.0, robots=((*opponent, "blue"),))
    assert p.push_guard.brakes > 0, "the staging: it was braked"
    assert min(math.hypot(x - ball[0], y - ball[1]) for x, y, _ in poses) < 0.2, "it reached the ball"
    p = planner()  # an opponent just beyond contact, right ahead, seen on and on (we stand still)
    requests = [p.step(scene(i * FRAME, (0.0, 0.0, 0.0), (0.8, 0.05), ((0.33, 0.0, "blue"),))) for i in range(120)]
    assert p.push_guard.brakes == pytest.approx(PARAMS.push_brake_time / FRAME, abs=2)
    assert requests[-1].forward > 0.0, "after push_brake_time, walked on"


def test_a_mate_in_contact_or_an_opponent_beside_us_is_not_pushing():
    for other in ((0.22, 0.0, "red"), (0.0, 0.22, "blue")):
        p = planner()
        for i in range(round(3 / FRAME)):
            p.step(scene(i * FRAME, (0.0, 0.0, 0.0), (0.6, 0.3), (other,)))
        assert p.push_guard.back_offs == 0, other


# --- the illegal-defender area ------------------------------------------------------------------------------------


def front_legs_in_own_area(pose: Pose) -> bool:
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    fx, fy = x + c * spec.SHOULDER_X, y + s * spec.SHOULDER_X
    legs = [(fx - s * side, fy + c * side) for side in (spec.SHOULDER_Y, -spec.SHOULDER_Y)]
    return all(lx <= AREA_FRONT and abs(ly) <= AREA_HALF_WIDTH for lx, ly in legs)


@pytest.mark.parametrize(
    "number, ball",
    [(2, (-2.4, 0.2)), (3, (-2.4, 0.2)), (2, (AREA_FRONT + 0.05, 0.2))],  # in our area, or just before its front
)
def test_a_field_player_chasing_a_ball_in_its_penalty_area_stops_outside(number: int, ball: tuple[float, float]):
    poses = walk(planner(), (-1.0, 0.3, math.pi), ball, 12.0, number=number)
    assert not any(front_legs_in_own_area(pose) for pose in poses)
    assert min(x for x, _, _ in poses) > AREA_FRONT, "never even reached the area's line"
    if number == 2:
        assert poses[-1][0] < AREA_FRONT + PARAMS.penalty_area_margin + 0.2, "the attacker waits at its edge"


def test_a_ball_beside_our_penalty_area_is_gone_round_on_the_side_away_from_it():
    # On the goal's side of the ball, between it and the area: our side's way round lies in the area, the other not.
    ball = (-2.13, 0.94)  # beside the area (|y| > its half width), level with it
    p = planner()
    poses = walk(p, (-1.7, 0.6, math.pi), ball, 15.0)
    assert not any(front_legs_in_own_area(pose) for pose in poses)
    assert "grab_ball" in [h.next_action for h in p.state.history], "never got behind the ball to take it"


def test_a_ball_just_outside_our_penalty_area_is_taken_from_the_side():
    # From behind (the goal we attack through the ball) the approach point lies in the area: it is turned aside.
    ball = (AREA_FRONT, AREA_HALF_WIDTH + 0.04)  # level with the area's front line, just beside it
    p = planner()
    poses = walk(p, (-1.0, -0.5, 2.25), ball, 12.0)
    assert not any(front_legs_in_own_area(pose) for pose in poses)
    assert "grab_ball" in [h.next_action for h in p.state.history], "never took the ball"


def test_the_goalie_still_goes_to_a_ball_in_its_area():
    ball = (-2.3, 0.1)
    poses = walk(planner(), (-2.55, 0.0, 0.0), ball, 4.0, number=1)
    assert min(math.hypot(x - ball[0], y - ball[1]) for x, y, _ in poses) < 0.3


# --- ball holding ------------------------------------------------------------------------------------------------


def grabbed(p: MultiLayerPlanner, robot: Pose) -> float:
    """Bring `p` (at `robot`, facing the goal) to the ball at its chest: approach, grab; the time then."""
    ball = (robot[0] + 0.3, robot[1])
    t = 0.0
    for _ in range(6):
        p.step(scene(t, robot, ball))
        t += FRAME
    chest = (robot[0] + 0.14, robot[1])
    while p.state.action in ("go_to_ball", "grab_ball") and t < 3.0:
        p.step(scene(t, robot, chest))
        t += FRAME
    assert p.state.action in ("align_to_goal", "dribble", "kick_ball"), p.state.action
    return t


@pytest.mark.parametrize("kick", [PARAMS.kick_action, ""])
def test_a_dribbled_ball_is_let_go_before_the_holding_call(kick: str):
    # Far from the goal. With a kick: aligning on (aligned, it would kick at once), 0.1 rad off the goal; without:
    # dribbling on.
    p = planner(kick_action=kick, align_tolerance=0.01 if kick else PARAMS.align_tolerance)
    robot = (-2.0, 0.0, 0.1 if kick else 0.0)
    start = grabbed(p, robot)
    t = start
    while p.state.action in ("align_to_goal", "dribble") and t < start + 5.0:
        p.step(scene(t, robot, (robot[0] + 0.14, 0.0)))  # it stays at the chest (the robot stands in the test)
        t += FRAME
    limit = [h for h in p.state.history if h.cause == "hold limit"]
    assert limit, "never let go"
    assert limit[0].time - start <= PARAMS.holding_limit + 0.1 < BALL_HOLDING_TIME - 0.5
    assert limit[0].next_action == ("kick_ball" if kick else "release_ball"), "the goal ahead: kicked if it can"
    if not kick:
        request = p.step(scene(t, robot, None))
        assert request.forward < 0, "letting go: steps back off the ball"


def test_a_grab_with_the_ball_stuck_at_the_chin_off_centre_lets_go_in_time():
    p = planner()
    robot = (-2.0, 0.0, 0.0)
    t = 0.0
    for _ in range(6):
        p.step(scene(t, robot, (robot[0] + 0.3, 0.0)))
        t += FRAME
    assert p.state.action == "grab_ball"
    ball = (robot[0] + 0.15, -0.06)  # at the chin, but wider than grab_width: the grab never succeeds
    start = t
    while t < start + 3.0:
        p.step(scene(t, robot, ball))
        t += FRAME
    limit = [h for h in p.state.history if h.cause == "hold limit"]
    assert (limit[0].action, limit[0].next_action) == ("grab_ball", "kick_ball"), "goal ahead: kicked away"
    assert limit[0].time - start <= PARAMS.holding_limit + 0.1 < BALL_HOLDING_TIME - 0.5


def test_walking_round_a_ball_stuck_at_the_chin_lets_go_in_time():
    p = planner()
    robot = (0.0, 0.0, 2.0)  # facing away from the goal: go_to_ball walks round the ball, which sticks at the chin
    ball = (0.0 + 0.14 * math.cos(2.0), 0.14 * math.sin(2.0))
    t = 0.0
    while t < 3.0:
        p.step(scene(t, robot, ball))
        t += FRAME
    limit = [h for h in p.state.history if h.cause == "hold limit"]
    assert [h.action for h in limit] == ["go_to_ball"]
    assert limit[0].time <= PARAMS.holding_limit + 0.1


def test_a_kick_set_up_lets_go_of_a_held_ball_first_and_never_kicks_it_from_the_chin():
    # A kick from the chin swings the paw past the ball between the front legs: the robot steps onto it and tips
    # over backwards (the --sim-percepts demo did, at a dribble's hold limit). The set-up walks back first.
    p = planner()
    robot = (1.5, 0.0, 0.0)  # in kick range
    start = grabbed(p, robot)
    assert p.state.action == "kick_ball"
    t, requests = start, []
    while p.state.action == "kick_ball" and t < start + 4.0:
        requests.append(p.step(scene(t, robot, (robot[0] + 0.14, 0.0))))  # the ball never leaves the chin
        t += FRAME
    assert all(r.special_action != PARAMS.kick_action for r in requests), "kicked the ball from the chin"
    assert all(r.forward < 0 and r.left == 0 for r in requests[:-1]), "the set-up walks straight back first"
    limit = [h for h in p.state.history if h.cause == "hold limit"]
    assert [(h.action, h.next_action) for h in limit] == [("kick_ball", "release_ball")], "then lets go outright"
    assert limit[0].time - start <= PARAMS.holding_limit + PARAMS.release_time + 0.1 < BALL_HOLDING_TIME


def test_a_kick_set_up_goes_on_once_the_ball_is_off_the_chin():
    p = planner()
    robot = (1.5, 0.0, 0.0)
    start = grabbed(p, robot)
    sx, sy = kick_spots()[PARAMS.kick_action]
    t, kicked = start, None
    while kicked is None and t < start + 6.0:
        # At the chin for the hold's limit (the walk back takes a while), then at the spot, as the set-up puts it.
        ball = (robot[0] + 0.14, 0.0) if t - start < PARAMS.holding_limit else (robot[0] + sx, robot[1] + sy)
        request = p.step(scene(t, robot, ball))
        kicked = t if request.special_action == PARAMS.kick_action else None
        t += FRAME
    assert [h for h in p.state.history if h.cause == "hold limit"] == [], "the hold ended when the ball left the chin"
    assert kicked is not None, p.state


def test_a_hold_that_carries_the_ball_too_far_is_let_go():
    p = planner(kick_action="")
    robot = (-2.0, 0.0, 0.0)
    t = grabbed(p, robot)
    x = robot[0]
    while p.state.action in ("align_to_goal", "dribble") and x < robot[0] + 1.0:
        p.step(scene(t, (x, 0.0, 0.0), (x + 0.14, 0.0)))
        t, x = t + FRAME, x + 0.3 * FRAME  # faster than the walk: the distance limit comes before the time's
    assert [h.next_action for h in p.state.history if h.cause == "hold limit"] == ["release_ball"]
    assert x - robot[0] == pytest.approx(PARAMS.hold_carry, abs=0.03)


def test_a_jump_of_the_pose_estimate_is_not_carrying():
    p = planner(kick_action="")
    robot = (-2.0, 0.0, 0.0)
    t = grabbed(p, robot)
    jumped = (-1.4, 0.3, 0.0)  # localization moves us 0.67 m at once
    for _ in range(round(1.0 / FRAME)):
        p.step(scene(t, jumped, (jumped[0] + 0.14, jumped[1])))
        t += FRAME
    assert [h for h in p.state.history if h.cause == "hold limit"] == [], "still holding, within the time"


# --- ready positions ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kicking", [True, False])
@pytest.mark.parametrize("number", [1, 2, 3, 4])
def test_kick_off_positions_are_legal(number: int, kicking: bool):
    x, y, theta = field.kickoff_position(number, kicking)
    assert x + NOSE < 0.0, "in our own half, nose included"
    assert theta == 0.0, "facing the opponent goal"
    assert abs(y) < field.FIELD_WIDTH / 2 - 0.2
    if not kicking:
        assert math.hypot(x, y) > field.CENTRE_CIRCLE_RADIUS + NOSE, "outside the centre circle, nose included"
    in_area = x < AREA_FRONT and abs(y) < AREA_HALF_WIDTH
    assert in_area == (number == 1), "the goalie in its area, the field players out of it"
    assert not front_legs_in_own_area((x, y, theta)) or number == 1
