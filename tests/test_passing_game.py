"""Passing in games (issue 17) on staged positions: the attacker passes when an opponent stands between it and the
goal and a mate is free (player/planner/pass_decision.py), keeps the ball on a clear line or with a mate looking
away; and in a squad of real planners talking over UDP (tests/team_squad.py), the pass told bends the auction:
the passer keeps the attacker's role until its kick and yields after it, the mate told becomes the attacker and
receives, and with passing off nothing of it happens."""

from __future__ import annotations

import dataclasses
import math

from player.planner.actions.action import Cause
from player.planner.kick_model import load_kick_model
from player.planner.pass_decision import (
    KEEP_CHEAPER,
    NO_MATE,
    OPEN_LOSS,
    OUR_END,
    PASSED,
    TOO_WIDE,
    decide_pass,
    loss_chance,
)
from player.planner.pass_play import PassPlay
from player.planner.passing import PassChoice, aim_point, opponents
from player.planner.planner import MultiLayerPlanner
from player.planner.roles.attacker import GO, GRAB, RELEASE
from player.planner.roles.passing_attacker import BACKWARDS, KICK_MISSED, PassingAttacker
from player.planner.team_view import Claim
from player.planner.world_model import OPPONENT_GOAL, WorldModel
from protocol.angles import wrap
from tests.team_squad import PARAMS, Squad
from tests.test_pass_choice import mate, staged

MODEL = load_kick_model("kick_forward")
ROBOT = (0.0, 0.0, 0.0)  # m, m, rad: the attacker at the centre, facing the goal we attack (+x)
BALL = (0.15, 0.0)  # m: at its chest
IN_THE_WAY = (0.9, 0.0)  # m: an opponent on the line to the goal, 0.75 m beyond the ball
#: m, m, rad: a mate 1.3 m ahead to the left (33 degrees: within the turn the hold allows), clear of the opponent,
#: facing the ball
FREE_MATE = (1.24, 0.71, math.atan2(-0.71, 0.15 - 1.24))


def test_an_opponent_between_the_attacker_and_the_goal_and_a_free_mate_make_a_pass() -> None:
    world = staged(ROBOT, BALL, opponents=[IN_THE_WAY])
    decision = decide_pass(world, (mate(3, *FREE_MATE),), MODEL, PARAMS)
    assert decision is not None and decision.passes, decision
    assert decision.best is not None and decision.best.mate == 3
    assert decision.pass_cost < decision.keep and decision.verdict() == (PASSED,)


def test_a_clear_line_to_the_goal_keeps_the_ball() -> None:
    world = staged(ROBOT, BALL)
    decision = decide_pass(world, (mate(3, *FREE_MATE),), MODEL, PARAMS)
    assert decision is not None and decision.best is not None, "the mate could take a pass ..."
    assert not decision.passes, f"... but a free line is better: {decision}"
    assert decision.verdict() == (KEEP_CHEAPER,)
    off_the_line = staged(ROBOT, BALL, opponents=[(0.9, -0.9)])
    assert not decide_pass(off_the_line, (mate(3, *FREE_MATE),), MODEL, PARAMS).passes  # type: ignore[union-attr]


def test_no_pass_to_a_mate_looking_away_nor_to_the_goalie() -> None:
    world = staged(ROBOT, BALL, opponents=[IN_THE_WAY])
    away = (FREE_MATE[0], FREE_MATE[1], 0.0)  # facing the goal, the ball behind it
    decision = decide_pass(world, (mate(3, *away),), MODEL, PARAMS)
    assert decision is not None and decision.best is None and not decision.passes
    assert decision.verdict() == ("looking away",)
    goalie = decide_pass(world, (mate(1, *FREE_MATE),), MODEL, PARAMS)
    assert goalie is not None and not goalie.passes and goalie.verdict() == (NO_MATE,)


def test_no_pass_through_the_opponent_in_the_way_nor_one_behind_the_robot() -> None:
    """The mate straight behind the opponent: the pass would go through it. The mate behind the robot: a turn with
    the ball of more than the hold allows (holding_limit x orbit_turn)."""
    world = staged(ROBOT, BALL, opponents=[IN_THE_WAY])
    decision = decide_pass(world, (mate(3, 1.7, 0.0, math.pi),), MODEL, PARAMS)
    assert decision is not None and not decision.passes
    behind = decide_pass(world, (mate(3, -0.9, 0.7, -0.6),), MODEL, PARAMS)
    assert behind is not None and behind.best is None and behind.verdict() == (TOO_WIDE,)


def test_the_pass_play_bends_the_role_and_the_claim_and_passing_off_leaves_them_alone() -> None:
    play = PassPlay(PARAMS)
    claim = Claim("defender", 3.0, 1.0, 2.0)
    assert play.role("defender") == "defender" and play.claim(claim, "defender") == claim
    play.decided(PassChoice(3, (1.0, 1.0), 0.5, 0.0, 1.5))
    assert play.role("defender") == "attacker", "a pass being made keeps the attacker's role"
    told = play.claim(claim, "attacker")
    assert (told.role, told.pass_to, told.pass_x, told.pass_y, told.attack) == ("attacker", 3, 1.0, 1.0, 3.0)
    play.kicked()
    assert play.role("attacker") == "supporter", "the passer does not chase its own pass"
    assert play.claim(claim, "supporter").attack > claim.attack + 5, "it yields the attack"
    off = PassPlay(dataclasses.replace(PARAMS, passing=False))
    off.decided(PassChoice(3, (1.0, 1.0), 0.5, 0.0, 1.5))
    assert off.role("supporter") == "supporter" and off.claim(claim, "supporter") == claim


PASSER = (0.0, 0.0, 0.0)  # squad poses, field frame
RECEIVER = (0.9, 1.1, -2.2)


def test_in_a_squad_the_mate_told_a_pass_becomes_the_attacker_and_receives_and_the_passer_yields() -> None:
    """Player 2 holds the ball and decides to pass to player 3 (a supporter or defender by the auction): 3 hears it,
    plays the attacker and receives; after 2's kick, 2 no longer attacks and the auction gives 3 the attacker."""
    with Squad({2: PASSER, 3: RECEIVER}, BALL) as squad:
        squad.run(0.5)
        passer, receiver = squad.players[2].planner, squad.players[3].planner
        assert squad.players[2].role == "attacker" and squad.players[3].role != "attacker"
        passer.passing.decided(PassChoice(3, (0.9, 1.1), 0.9, 0.0, 1.5))  # as the attacker would at the grab
        roles = squad.run(0.7)
        assert roles[-1] == {2: "attacker", 3: "attacker"}, "the receiver plays the attacker while the pass is made"
        assert receiver.role is not None and receiver.role.action is not None
        assert receiver.role.action.name == "receive_pass"
        assert isinstance(receiver.role, PassingAttacker)
        passer.passing.kicked()
        squad.players[2].ball = squad.players[3].ball = (0.5, 0.6)  # the ball on its way
        roles = squad.run(2.0)
        assert roles[-1][2] != "attacker" and roles[-1][3] == "attacker", roles[-1]
        assert all(r[3] == "attacker" for r in roles), "the receiver is never out-bid meanwhile"
        roles = squad.run(2.5)  # the pass told out (PASS_TOLD): the auction alone, and the ball is 3's
        assert roles[-1][3] == "attacker" and roles[-1][2] != "attacker", roles[-1]


def test_in_a_squad_with_passing_off_a_pass_told_changes_nothing() -> None:
    params = dataclasses.replace(PARAMS, passing=False)
    with Squad({2: PASSER, 3: RECEIVER}, BALL, params) as squad:
        squad.run(0.5)
        before = {n: p.role for n, p in squad.players.items()}
        squad.players[2].planner.passing.decided(PassChoice(3, (0.9, 1.1), 0.9, 0.0, 1.5))
        roles = squad.run(0.7)
        assert roles[-1] == before
        assert squad.players[2].planner.claim is not None and squad.players[2].planner.claim.pass_to == 0


#: The line-up's staging: the attacker going to the ball 0.8 m ahead of it, facing the goal through the ball, an
#: opponent on the ball's line to the goal 0.6 m beyond it, and a free mate 1.4 m from the ball 60 degrees to the
#: left of that line, facing it: farther round than the turn the hold allows from an approach that faces the goal,
#: but the robot already stands behind the ball for it. The ball lies 0.7 m right of the middle, so that a pass
#: the mate misses stays in play (the kick model's landing, 2 m on, clear of the side line).
APPROACH_BALL = (0.8, -0.7)
TO_GOAL = math.atan2(OPPONENT_GOAL[1] - APPROACH_BALL[1], OPPONENT_GOAL[0] - APPROACH_BALL[0])  # rad, field frame


def from_ball(distance: float, angle: float) -> tuple[float, float]:
    """m, field frame: `distance` from the approach's ball, `angle` rad to the left of its line to the goal."""
    return (
        APPROACH_BALL[0] + distance * math.cos(TO_GOAL + angle),
        APPROACH_BALL[1] + distance * math.sin(TO_GOAL + angle),
    )


APPROACH_ROBOT = (*from_ball(-0.8, 0.0), TO_GOAL)
GOAL_LINE_OPPONENT = from_ball(0.6, 0.0)
LEFT_MATE = (*from_ball(1.4, math.pi / 3), wrap(TO_GOAL + math.pi / 3 + math.pi))


def with_goal(world: WorldModel) -> WorldModel:
    """`world` with the goal we attack where its pose estimate puts it (staged() leaves target_goal out)."""
    return dataclasses.replace(world, target_goal=world.to_robot(*OPPONENT_GOAL))


def approach(mates: tuple, opponents: list, passing: bool = True, robot=APPROACH_ROBOT, ball=APPROACH_BALL,  # noqa: ANN001, ANN201
             action: str = GO, missed: bool = False):  # fmt: skip
    """A PassingAttacker in its approach (go_to_ball, or `action`) for one frame, `missed`: a kick of its has
    missed (the next hold dribbles); its role, its request and the planner."""
    planner = MultiLayerPlanner(dataclasses.replace(PARAMS, passing=passing))
    role = planner.make_role("attacker")
    assert isinstance(role, PassingAttacker)
    planner.passing.mates = mates
    planner.passing.attach(role)
    role.kick_missed = missed
    role.action = role.make_action(action)
    role.entered(role.action)
    request = role.step(with_goal(staged(robot, ball, opponents=opponents)), planner.skills)
    return role, request, planner


def test_an_approach_lines_up_behind_the_ball_for_a_pass_the_grab_could_not_turn_to() -> None:
    """The grab facing the goal could not turn to the mate (turn too wide); the approach lines up for it instead:
    it steps right to stand behind the ball on the pass's line, where the goal's approach walks straight on. A free
    line to the goal, a pass the grab can turn to, or a mate straight beside the ball (lining up would go round the
    ball), keeps the goal's approach."""
    mates = (mate(3, *LEFT_MATE),)
    at_grab = decide_pass(staged(APPROACH_ROBOT, APPROACH_BALL, opponents=[GOAL_LINE_OPPONENT]), mates, MODEL, PARAMS)
    assert at_grab is not None and at_grab.verdict() == (TOO_WIDE,)
    role, lined, planner = approach(mates, [GOAL_LINE_OPPONENT])
    assert planner.passing.line_ups == 1 and role.action is not None and role.action.name == GO
    _, for_goal, _ = approach(mates, [GOAL_LINE_OPPONENT], passing=False)
    assert abs(for_goal.left) < 0.02 and abs(for_goal.turn) < 0.05, for_goal
    assert lined.left < -0.02, lined
    _, free, planner = approach(mates, [])
    assert planner.passing.line_ups == 0 and abs(free.left) < 0.02
    within_the_turn = (mate(3, *from_ball(1.4, 0.44), wrap(TO_GOAL + math.pi + 0.44)),)
    _, for_the_grab, planner = approach(within_the_turn, [GOAL_LINE_OPPONENT])
    assert planner.passing.line_ups == 0 and abs(for_the_grab.left) < 0.02, "the grab turns to it"
    beside = (mate(3, *from_ball(1.4, math.pi / 2), wrap(TO_GOAL - math.pi / 2)),)
    _, round_the_ball, planner = approach(beside, [GOAL_LINE_OPPONENT])
    assert planner.passing.line_ups == 0 and abs(round_the_ball.left) < 0.02


def test_after_a_missed_kick_no_pass_is_weighed_nor_lined_up_for() -> None:
    """After a missed kick the next hold dribbles (roles/attacker.py): a pass decided then was told to the mate,
    which walked to receive it, and the align's success dribbled instead (a camera match, seed 2). The grab weighs
    no pass and says why; the approach lines up for none."""
    mates = (mate(3, *FREE_MATE),)
    role, _, planner = approach(mates, [IN_THE_WAY], robot=ROBOT, ball=BALL, action=GRAB)
    assert role._offered is not None and role._verdict == (PASSED,), "a pass on offer (so the test can fail)"
    role, _, planner = approach(mates, [IN_THE_WAY], robot=ROBOT, ball=BALL, action=GRAB, missed=True)
    assert role._offered is None and role._verdict == (KICK_MISSED,)
    _, _, planner = approach((mate(3, *LEFT_MATE),), [GOAL_LINE_OPPONENT], missed=True)
    assert planner.passing.line_ups == 0


def test_an_approach_drops_its_line_up_when_the_mate_cannot_take_the_pass_and_does_not_line_up_again() -> None:
    mates = (mate(3, *LEFT_MATE),)
    role, _, planner = approach(mates, [GOAL_LINE_OPPONENT])
    world, play = staged(APPROACH_ROBOT, APPROACH_BALL, opponents=[GOAL_LINE_OPPONENT]), planner.passing
    play.mates = (mate(3, LEFT_MATE[0], LEFT_MATE[1], 0.0),)  # it turns away
    assert abs(role.step(world, planner.skills).left) < 0.02, "back to the goal's approach"
    play.mates = mates  # it faces the ball again: this approach stays with the goal
    assert abs(role.step(world, planner.skills).left) < 0.02 and play.line_ups == 1


def test_an_opponent_beside_the_ball_blocks_neither_keeping_it_nor_the_pass() -> None:
    """Keeping the ball is judged with the pass's lane: an opponent in the scrum beside the ball (0.25 m right of it)
    is not in the way to the goal either (the old segment's clearance all round the ball made keeping lose, so a
    pass almost always won in a scrum)."""
    world = staged(ROBOT, BALL, opponents=[(0.2, -0.25)])
    assert loss_chance(BALL, opponents(world)) == OPEN_LOSS
    decision = decide_pass(world, (mate(3, *FREE_MATE),), MODEL, PARAMS)
    assert decision is not None and decision.best is not None and decision.verdict() == (KEEP_CHEAPER,), decision


def test_no_pass_lands_past_our_goal_line_and_no_line_up_for_a_backwards_pass() -> None:
    """The reviewer's scrum near our goal: the robot at (-0.5, 0.3) facing our goal, the ball 0.45 m ahead of it, a
    mate at (-2.0, -0.2) facing the ball, an opponent beside the ball: the pass (about -160 degrees) lands past our
    goal line by the post, and is refused (it lined up for it). A backwards pass in midfield that beats keeping the
    ball and lands well is not lined up for either."""
    robot, ball, beside, deep = (-0.5, 0.3, math.pi), (-0.95, 0.3), (-0.9, 0.55), (-2.0, -0.2)
    to_ball = (mate(3, *deep, math.atan2(ball[1] - deep[1], ball[0] - deep[0])),)
    decision = decide_pass(staged(robot, ball, opponents=[beside]), to_ball, MODEL, PARAMS, lined_up=True)
    assert decision is not None and decision.best is None and decision.verdict() == (OUR_END,), decision
    _, _, planner = approach(to_ball, [beside], robot=robot, ball=ball)
    assert planner.passing.line_ups == 0
    robot, ball, in_the_way, behind = (1.95, 0.3, math.pi), (1.6, 0.3), (2.2, 0.2), (0.3, -0.5)
    back = (mate(3, *behind, math.atan2(ball[1] - behind[1], ball[0] - behind[0])),)
    decision = decide_pass(staged(robot, ball, opponents=[in_the_way]), back, MODEL, PARAMS, lined_up=True)
    assert decision is not None and decision.passes and decision.best is not None, decision
    assert math.cos(decision.best.heading) < BACKWARDS, "a backwards pass (its heading follows the kick model)"
    _, _, planner = approach(back, [in_the_way], robot=robot, ball=ball)
    assert planner.passing.line_ups == 0


def test_a_pass_rolling_on_over_their_goal_line_is_still_a_pass() -> None:
    """A pass to a mate near their goal line whose roll, if the mate missed it, would end past that line beside
    the goal: the mate on its line stops it (refusing it refused the staged game's pass, test_passing_game_world)."""
    ball, near_their_line = (0.9, 0.5), (2.2, 1.0)
    to_ball = (mate(3, *near_their_line, math.atan2(ball[1] - near_their_line[1], ball[0] - near_their_line[0])),)
    decision = decide_pass(staged((0.75, 0.5, 0.0), ball), to_ball, MODEL, PARAMS)
    assert decision is not None and decision.best is not None, decision
    assert MODEL.landing(ball, decision.best.heading)[0] > 2.6 and not MODEL.stays_in_play(ball, decision.best.heading)


def test_a_line_up_holds_through_a_frame_of_doubt_and_finishes_on_its_line_when_dropped_near_the_ball() -> None:
    """One frame of pose confidence below MIN_CONFIDENCE, or the ball's distance just past LINE_UP_RANGE, keeps the
    line-up (it flapped back to the goal's approach). Dropped near the ball (its mate turns away), the approach
    ends on the pass's line instead of walking round the ball for the goal (a mate about 66 degrees round: 0.3 m behind
    the ball on the pass's line, the robot is less than half the approach's distance behind it for the goal)."""
    round_by = 1.15 + MODEL.direction  # rad: the pass's heading 1.15 rad off the goal's, whatever the kick's pull
    wide = (*from_ball(1.4, round_by), wrap(TO_GOAL + round_by + math.pi))
    mates = (mate(3, *wide),)
    role, _, planner = approach(mates, [GOAL_LINE_OPPONENT])
    world = with_goal(staged(APPROACH_ROBOT, APPROACH_BALL, opponents=[GOAL_LINE_OPPONENT]))
    assert world.pose is not None
    doubt = dataclasses.replace(world, pose=dataclasses.replace(world.pose, confidence=0.2))
    assert role.step(doubt, planner.skills).left < -0.02, "still lined up"
    farther = with_goal(
        staged((*from_ball(-1.3, 0.0), TO_GOAL), APPROACH_BALL, [GOAL_LINE_OPPONENT])
    )  # the ball 1.3 m off
    assert role.step(farther, planner.skills).left < -0.02 and planner.passing.line_ups == 1
    lined_choice = role._lined
    assert lined_choice is not None
    h = lined_choice.heading  # rad: the robot faces this for the pass, on its line 0.3 m behind the ball
    near = (APPROACH_BALL[0] - 0.3 * math.cos(h), APPROACH_BALL[1] - 0.3 * math.sin(h), h)
    world = with_goal(staged(near, APPROACH_BALL, opponents=[GOAL_LINE_OPPONENT]))
    assert role.step(world, planner.skills).left < 0.03 and role._lined is not None, "on its line, still lined up"
    planner.passing.mates = (mate(3, wide[0], wide[1], TO_GOAL),)  # it turns away: dropped
    finish = role.step(world, planner.skills)
    _, for_goal, _ = approach(mates, [GOAL_LINE_OPPONENT], passing=False, robot=near)
    assert abs(finish.turn) < 0.15 and abs(finish.left) < 0.03, f"straight on along the pass's line: {finish}"
    assert abs(for_goal.turn) > 0.3 or abs(for_goal.left) > 0.05, f"the goal's approach goes round: {for_goal}"


def test_a_hold_ending_on_a_line_up_plays_for_the_goal_not_the_untold_pass() -> None:
    """The approach lined up and turned to the pass (the goal 50 degrees to the right): a hold's end then is judged
    by the goal's bearing (let go), not by the pass's aim ahead (a kick towards a mate told of nothing)."""
    mates = (mate(3, *LEFT_MATE),)
    role, _, planner = approach(mates, [GOAL_LINE_OPPONENT])
    lined_choice = role._lined
    assert lined_choice is not None
    h = lined_choice.heading
    on_line = (APPROACH_BALL[0] - 0.3 * math.cos(h), APPROACH_BALL[1] - 0.3 * math.sin(h), h)
    world = with_goal(staged(on_line, APPROACH_BALL, opponents=[GOAL_LINE_OPPONENT]))
    role.step(world, planner.skills)
    assert role._lined is not None and planner.passing.preparing is None
    aim = aim_point(world, role._lined, role.model)
    assert aim is not None and abs(math.atan2(aim[1], aim[0])) < PARAMS.kick_anyway, "the pass's aim is ahead"
    towards_pass = dataclasses.replace(world, target_goal=aim)  # the world the line-up hands go_to_ball
    assert role.next_action(GO, Cause.HOLD_LIMIT, towards_pass) == RELEASE
