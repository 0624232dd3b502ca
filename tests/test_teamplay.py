"""Team play against the ball chasers (issue 15), on staged positions: the causes found in 4-a-side matches against
the baseline, each fixed in the team's roles and checked here on the real planners (a squad's over real UDP where
the auction decides).

- a ball lying just outside our penalty area, where no field player can get behind it, is the goalie's to clear;
  one beside the area, where they can, is theirs;
- the attack goes to the player behind the ball, not to one as near that must walk round it first;
- a player that loses sight of a ball at its own feet (an opponent in the way) keeps the attack a moment: it bids
  on its mates' ball; then a mate that sees the ball attacks and walks to it;
- a supporter that loses a ball at its feet walks to its place behind it instead of searching on top of it;
- a field player whose field mates are all penalised attacks, whatever its number.
"""

from __future__ import annotations

import dataclasses
import math

from player.localization.seen_robots import ROBOT
from player.planner.actions.positioning import goalies_ball
from player.planner.inputs import PlannerInputs
from player.planner.penalty_area import AREA_FRONT, in_own_area
from player.planner.planner import MultiLayerPlanner
from player.planner.roles.auction import ATTACKER, DEFENDER, SUPPORTER, TEAM_BALL_GRACE
from player.planner.team_view import MateState
from player.planner.world_model import BallMemory, WorldModel
from protocol import field
from protocol.messages import EnvironmentObject, GameState, PoseEstimate
from protocol.teammessage import TeamMessage
from tests.team_squad import FRAME, TEAM, Squad, sees
from tests.test_planner import PARAMS, causes, planner, run, scene

GOALIE_HOME = (-field.FIELD_LENGTH / 2 + 0.2, 0.0, 0.0)  # m, m, rad: our field frame
#: Where a ball lay 10 s in a match (seed 1, 60 s halves), 1.03 m from our goal's centre, until an opponent scored.
BY_THE_AREA = (-1.81, 0.51)


def test_a_ball_by_our_penalty_area_that_no_field_player_can_get_behind_is_the_goalie_s() -> None:
    bx, by = BY_THE_AREA
    assert math.hypot(bx + field.FIELD_LENGTH / 2, by) > PARAMS.goalie_clear_distance, "beyond the old reach"
    approach = (bx - PARAMS.approach_distance, by)  # a field player's approach point, behind it towards our goal
    assert in_own_area(*approach, PARAMS.penalty_area_margin), "a field player's walk may not go there"
    assert goalies_ball(BY_THE_AREA, PARAMS)
    assert not goalies_ball((AREA_FRONT + 0.8, 0.3), PARAMS), "farther up the field: the field players'"
    p = planner()
    t, _ = run(p, 0.2, 0.0, robot=GOALIE_HOME, ball=BY_THE_AREA, number=1)
    assert causes(p)[-1] == ("guard_goal", "ball near", "go_to_ball")
    t, _ = run(p, 0.2, t, robot=GOALIE_HOME, ball=(AREA_FRONT + 1.0, 0.3), number=1)  # gone up the field
    assert causes(p)[-1] == ("go_to_ball", "interrupted", "guard_goal")


def test_a_ball_beside_our_penalty_area_is_the_field_players_not_the_goalie_s() -> None:
    """Beside the area a field player's approach point (level with the ball) lies outside it: the goalie stays (its
    zone grown sideways by the approach distance too sent it out to 2.2 m from its goal)."""
    beside = (AREA_FRONT - 0.15, 1.0)  # m: 1.11 m from our goal's centre, 0.35 m beside the area
    assert math.hypot(beside[0] + field.FIELD_LENGTH / 2, beside[1]) > PARAMS.goalie_clear_distance
    approach = (beside[0] - PARAMS.approach_distance, beside[1])
    assert not in_own_area(*approach, PARAMS.penalty_area_margin), "a field player can get behind it"
    assert not goalies_ball(beside, PARAMS) and not goalies_ball((beside[0], -beside[1]), PARAMS)
    p = planner()
    run(p, 1.0, 0.0, robot=GOALIE_HOME, ball=beside, number=1)
    assert p.state is not None and p.state.action == "guard_goal", causes(p)
    assert "go_to_ball" not in [c[2] for c in causes(p)], causes(p)


def test_the_attack_goes_to_the_player_behind_the_ball_not_one_as_near_on_the_goal_s_side_of_it() -> None:
    ball = (0.0, 0.0)
    poses = {1: (-2.4, 0.0, 0.0), 2: (0.45, 0.1, math.pi), 3: (-0.5, -0.1, 0.0), 4: (-1.5, 1.0, 0.0)}
    with Squad(poses, ball) as squad:
        roles = squad.run(2.0)[-1]
    assert roles[3] == ATTACKER, roles  # 2 is nearer (0.46 m against 0.51 m) but must walk round the ball


def test_a_player_that_loses_sight_of_the_ball_at_its_feet_keeps_the_attack_a_moment_then_a_mate_plays_it() -> None:
    """It bids on its mates' ball for TEAM_BALL_GRACE s; then a mate that sees the ball attacks and walks to it (the
    blind one, kept attacker on the mates' ball, searched on top of it for good and nobody played the ball)."""
    ball = (0.3, 0.2)
    poses = {1: (-2.4, 0.0, 0.0), 2: (0.15, 0.2, 0.0), 3: (-0.7, -0.3, 0.0), 4: (-0.6, 0.9, 0.0)}
    with Squad(poses, ball) as squad:
        assert squad.run(1.5)[-1][2] == ATTACKER
        squad.players[2].ball = None  # hidden behind an opponent's legs; its mates still see it
        frames = squad.run(PARAMS.ball_lost_time + TEAM_BALL_GRACE - 0.1)
        assert all(f[2] == ATTACKER for f in frames), [f for f in frames if f[2] != ATTACKER][:1]
        for _ in range(round(2.0 / FRAME)):  # s: the handover waits for the blind one's next message
            roles = squad.step()
            attacker = squad.players[next(n for n, r in roles.items() if r == ATTACKER)]
            if attacker.number != 2:
                break
        assert sorted(roles.values()) == ["attacker", "defender", "goalie", "supporter"], roles
        assert attacker.number != 2, f"still the blind one's after {PARAMS.ball_lost_time + TEAM_BALL_GRACE + 2.0} s"
        assert attacker.planner.state is not None
        assert attacker.planner.state.action == "go_to_ball", causes(attacker.planner)


def test_a_supporter_that_loses_the_ball_at_its_feet_walks_to_its_place_instead_of_searching_on_it() -> None:
    p = planner()
    robot = (-0.7, 0.25, 0.0)
    t, _ = run(p, 0.5, 0.0, robot=robot, ball=(-0.55, 0.25), number=4)  # at its feet
    assert p.state is not None and p.state.role == "supporter"
    t, request = run(p, PARAMS.ball_lost_time + 0.5, t, robot=robot, ball=None, number=4)  # under its chin now
    assert p.state.action == "support_position", causes(p)
    assert "search_ball" not in [c[2] for c in causes(p)]
    assert request.forward < 0 or abs(request.turn) > 0, "on its way back to its place, 1 m behind the ball"


POSE, BALL = (-1.2, 0.5, 0.0), (0.3, 0.0)  # m, m, rad and m: player 3 ahead of its mates, the ball ahead of it
GOALIE = TeamMessage(TEAM, 1, -2.5, 0.0, role="goalie")


def situation(
    messages: list[TeamMessage],
    number: int = 3,
    told: TeamMessage | None = None,
    ball: tuple[float, float] | None = BALL,
    robots: tuple[tuple[float, float, str], ...] = (),
    time: float = 1.0,
    age: float = 0.1,
) -> PlannerInputs:
    """Player `number` at POSE at `time` s, seeing `ball` (None: none) and robots at the field points `robots` (x, y
    and uniform: "red" ours), hearing `messages` (received `age` s ago), its own last one held as `told`."""
    game = GameState("PLAYING", team=TEAM, secs_remaining=600)
    environment = sees(time, POSE, ball)
    seen = []
    for x, y, colour in robots:
        bearing = math.remainder(math.atan2(y - POSE[1], x - POSE[0]) - POSE[2], math.tau)
        seen.append(EnvironmentObject(ROBOT, colour, math.hypot(x - POSE[0], y - POSE[1]), bearing, 0.9, 10, 0.0))
    return PlannerInputs(
        time,
        game,
        dataclasses.replace(environment, objects=(*environment.objects, *seen)),
        PoseEstimate(time, *POSE, 0.9, "sloc"),
        number,
        TEAM,
        mates=tuple(MateState(m, age) for m in messages),
        told=MateState(told, 0.1) if told is not None else None,
    )


def role(messages: list[TeamMessage], number: int = 3, told: TeamMessage | None = None, **more: object) -> str:
    """The role `situation(messages, number, told, **more)` gives a new planner (or `player=`, one of ours)."""
    player = more.pop("player", None) or MultiLayerPlanner(PARAMS)
    assert isinstance(player, MultiLayerPlanner)
    inputs = situation(messages, number, told, **more)  # type: ignore[arg-type]
    return player.role_for(inputs, WorldModel.build(inputs, BallMemory(), 2.0))


def test_a_field_player_whose_field_mates_are_all_penalised_attacks_whatever_its_number() -> None:
    """In a match player 3 defended by its number for 18 s while 2 and 4 were out, and nobody attacked."""
    out = [TeamMessage(TEAM, n, role="attacker" if n == 2 else "supporter", penalised=True) for n in (2, 4)]
    assert role([]) == DEFENDER, "no mate heard: its role by number"
    assert role([GOALIE]) == DEFENDER, "the goalie alone heard (it never bids): its role by number"
    assert role([GOALIE, *out]) == ATTACKER
    assert role(out) == ATTACKER


def test_field_players_hearing_only_the_goalie_play_by_number_not_all_attacking() -> None:
    """After a kick-off the field mates' messages may wait on the budget: each of 2, 3, 4 hearing only the goalie
    ran the auction alone and attacked."""
    assert [role([GOALIE], n) for n in (2, 3, 4)] == [ATTACKER, DEFENDER, SUPPORTER]


def bidding(number: int, attack: float, holds: str = "") -> TeamMessage:
    """A message of player `number` bidding `attack` (m) for the attack, 5 m for the rest, claiming `holds`."""
    return TeamMessage(TEAM, number, attack_cost=attack, defend_cost=5.0, support_cost=5.0, role=holds)


def test_a_player_counted_by_its_mates_plays_the_role_its_told_bid_gives_not_its_bid_of_now() -> None:
    """Player 3 sees the ball 1.5 m ahead (a bid of about 2.3 m now); what decides is its bid as its mates hold it."""
    mates = [GOALIE, bidding(2, 2.0, ATTACKER), bidding(4, 6.0, SUPPORTER)]
    assert role(mates, told=bidding(3, 0.5, DEFENDER)) == ATTACKER, "its told bid is the cheapest"
    assert role(mates, told=bidding(3, 4.0, ATTACKER)) == DEFENDER, "its told bid loses by more than the margin"
    assert role(mates) == DEFENDER, "uncounted: what the mates leave (2 attacks, 4 supports: two bidders)"


def test_the_supporter_s_place_is_never_deeper_than_our_penalty_area_s_front() -> None:
    """A ball by our goal line put the supporter's place beside the area near the goal line, which it reached across
    the area's corner (an illegal-defender call in a match, seed 2)."""
    p = planner()
    robot = (-2.16, -1.2, 1.7)
    for t in (0.0, 1.0):
        run(p, 0.2, t, robot=robot, ball=(-1.76, -0.6), number=4)
        place = p.role.action.target(WorldModel.build(scene(t, robot, (-1.76, -0.6), number=4), BallMemory(), 2.0))  # type: ignore[union-attr]
        assert place is not None and place[0] >= AREA_FRONT + PARAMS.penalty_area_margin, place
