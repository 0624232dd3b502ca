"""Roles by auction (player/planner/roles/auction.py): the assignment itself, then whole teams of planners talking
over real UDP on loopback (tests/team_squad.py) and real Cores on simulated robots, each in its own world."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager

from player.__main__ import CoreOptions, build_core
from player.communication import Communication
from player.core import Core
from player.planner.actions.positioning import LEFT, RIGHT, SCRUM_HOLD, SIDE_HOLD, SupportPosition
from player.planner.params import PlannerParams
from player.planner.planner import MultiLayerPlanner
from player.planner.roles.auction import ATTACKER, DEFENDER, GOALIE, SUPPORTER, Bid, assign, attack_cost, left_over
from player.planner.world_model import BallMemory, WorldModel
from protocol.teammessage import TeamMessage
from sim.body import SimBody
from sim.config import SimConfig
from tests.team_squad import FRAME, PARAMS, TEAM, Squad, free_udp_port
from tests.test_teamplay import GOALIE as GOALIE_HEARD
from tests.test_teamplay import POSE, bidding, role, situation

MARGIN = PARAMS.auction_margin  # m
#: A team of four in our half, the ball ahead of player 3 (our field frame).
POSES = {1: (-2.4, 0.0, 0.0), 2: (-1.5, 1.0, 0.0), 3: (0.5, -0.3, 0.0), 4: (-0.5, 0.8, 0.0)}
BALL = (0.9, -0.2)


def changes(frames: list[dict[int, str]], number: int) -> int:
    """How often player `number`'s role changed over `frames`."""
    roles = [f[number] for f in frames]
    return sum(a != b for a, b in zip(roles, roles[1:]))


# --- the assignment -------------------------------------------------------------------------------------


def test_the_cheapest_attacks_the_one_gaining_most_by_defending_defends_and_the_rest_support() -> None:
    bids = [Bid(2, 3.0, 1.0, 2.0), Bid(3, 1.0, 1.5, 1.0), Bid(4, 2.0, 2.0, 0.5), Bid(5, 4.0, 3.0, 3.0)]
    assert assign(bids, MARGIN) == {3: ATTACKER, 2: DEFENDER, 4: SUPPORTER, 5: SUPPORTER}
    assert assign(list(reversed(bids)), MARGIN) == assign(bids, MARGIN)  # the order heard makes no difference


def test_a_tie_goes_to_the_lower_number_and_a_holder_keeps_its_role_within_the_margin() -> None:
    assert assign([Bid(4, 1.0, 1.0, 1.0), Bid(3, 1.0, 1.0, 1.0)], MARGIN)[3] == ATTACKER
    holder, challenger = Bid(4, 1.2, 1.0, 1.0, holds=ATTACKER), Bid(3, 1.2 - 0.9 * MARGIN, 1.0, 1.0)
    assert assign([holder, challenger], MARGIN)[4] == ATTACKER
    assert assign([holder, dataclasses.replace(challenger, attack=1.2 - 1.1 * MARGIN)], MARGIN)[3] == ATTACKER


def test_two_field_players_are_an_attacker_and_a_supporter_three_or_more_have_a_defender() -> None:
    """Issue 15: "the cheapest becomes attacker, the next supporter, the rest defend"; at 3 a side (the goalie and
    two field players) a supporter in a lane is the mate a pass needs (issue 17), the goalie keeps the goal."""
    two = [Bid(2, 3.0, 0.5, 2.0), Bid(3, 1.0, 1.5, 1.0)]  # 2 would gain most by defending
    assert assign(two, MARGIN) == {3: ATTACKER, 2: SUPPORTER}
    assert assign([*two, Bid(4, 2.0, 2.0, 0.5)], MARGIN) == {3: ATTACKER, 2: DEFENDER, 4: SUPPORTER}
    assert assign(two[:1], MARGIN) == {2: ATTACKER}
    # A player its mates do not count plays what a team of them and it would leave it, the last.
    assert left_over({}) == ATTACKER
    assert left_over({2: ATTACKER}) == SUPPORTER
    assert left_over({2: ATTACKER, 4: SUPPORTER}) == DEFENDER
    assert left_over({2: ATTACKER, 4: SUPPORTER, 5: DEFENDER}) == SUPPORTER


def test_the_supporter_of_a_team_without_a_defender_defends_while_the_ball_lies_deep_in_our_half() -> None:
    """Player 3 supports player 2's attack (its told bid loses); a ball nearer our goal line than
    supporter_fall_back: it defends; it supports again only supporter_fall_back_margin farther up (no flapping at
    the line), its claim as its role. The band is the role played, not the one its last message told (that message
    waits on the budget): told supporter all along here. With a defender in the team (three field players), the
    supporter never falls back."""
    mates = [GOALIE_HEARD, bidding(2, 0.5, ATTACKER)]
    line, band = PARAMS.supporter_fall_back, PARAMS.supporter_fall_back_margin
    supporting = bidding(3, 4.0, SUPPORTER)
    player = MultiLayerPlanner(PARAMS)
    for time, x, expected in (
        (1.0, line + 0.1, SUPPORTER),
        (1.1, line - 0.1, DEFENDER),
        (1.2, line + band / 2, DEFENDER),  # held within the band
        (1.3, line + band + 0.1, SUPPORTER),
        (1.4, line + band / 2, SUPPORTER),
    ):
        assert role(mates, told=supporting, ball=(x, 0.0), player=player, time=time) == expected, (time, x)
        assert player.claim is not None and player.claim.role == expected, (time, x, player.claim)
    assert role([*mates, bidding(4, 6.0, DEFENDER)], told=supporting, ball=(line - 0.5, 0.0)) == SUPPORTER


def test_a_ball_jittering_at_the_fall_back_line_before_the_role_s_message_goes_out_does_not_flip_the_role() -> None:
    """The ball a few centimetres either side of supporter_fall_back each frame, the supporter's last message still
    telling supporter (the change's message waits on the budget): it defends from the first deep frame on (the
    band followed the told role: at the bare line the role flipped each frame, 29 changes in 30 frames)."""
    mates, told = [GOALIE_HEARD, bidding(2, 0.5, ATTACKER)], bidding(3, 4.0, SUPPORTER)
    player = MultiLayerPlanner(PARAMS)
    frames = []
    for k in range(30):
        x = PARAMS.supporter_fall_back + (0.05 if k % 2 else -0.05)  # m
        frames.append({3: role(mates, told=told, ball=(x, 0.0), player=player, time=1.0 + k * FRAME)})
    assert frames[0][3] == DEFENDER and changes(frames, 3) == 0, [f[3] for f in frames]


def test_a_player_its_mates_do_not_count_supports_where_their_supporter_falls_back() -> None:
    """Three field players, player 3 back from a penalty (no message of its own held yet): 2 and 4 are attacker and
    supporter, and 4 defends a ball deep in our half: 3 supports (it took the defence the mates left and made a
    second defender). Up the field it defends; of two field players it is the supporter, and falls back itself."""
    mates = [GOALIE_HEARD, bidding(2, 0.5, ATTACKER), bidding(4, 3.0, SUPPORTER)]
    deep = (PARAMS.supporter_fall_back - 0.5, 0.0)
    assert role(mates, ball=deep) == SUPPORTER
    assert role(mates, ball=(PARAMS.supporter_fall_back + 1.0, 0.0)) == DEFENDER
    assert role(mates[:2], ball=deep) == DEFENDER


def test_at_three_a_side_the_second_field_player_supports_and_falls_back_when_the_ball_comes_deep() -> None:
    """Real UDP: the goalie and two field players agree on attacker and supporter; the ball deep in our half, the
    one not attacking defends from its place between the ball and our goal; the ball back up, it supports."""
    poses = {1: (-2.4, 0.0, 0.0), 2: (-2.0, 0.9, 0.0), 3: (0.0, 0.3, 0.0)}  # 2 attacks the deep balls, 3 is ahead
    with Squad(poses, (0.5, 0.3)) as squad:
        frames = squad.run(1.5)
        assert frames[-1] == {1: GOALIE, 2: SUPPORTER, 3: ATTACKER}, frames[-1]
        for ball, other in (((-1.5, 0.6), DEFENDER), ((-0.75, 0.6), DEFENDER), ((-0.3, 0.6), SUPPORTER)):
            for p in squad.players.values():
                p.ball = ball
            frames = squad.run(3.0)
            assert sorted(frames[-1].values()) == sorted([GOALIE, ATTACKER, other]), (ball, frames[-1])
            assert all(f == frames[-1] for f in frames[-30:]), (ball, "settled")
            second = next(p for p in squad.players.values() if p.role == other)
            assert second.planner.state is not None
            assert second.planner.state.action == ("defend_position" if other == DEFENDER else "support_position")


def test_a_supporter_clearly_nearer_a_loose_ball_than_the_attacker_s_message_says_goes_for_it_at_once() -> None:
    """Player 3 (supporting, at POSE) sees a loose ball 0.3 m ahead; the attacker's last message, its bid from a
    ball it had at its feet, puts it 2 m from this one, on the goal's side of it: 3 plays the attacker now, its
    claim still the auction's; not when the attacker is near it too, nor with a mate seen at the ball, nor as the
    defender; and for at most auction_take_time s unless the auction agrees."""
    loose = (POSE[0] + 0.3, POSE[1] - 0.1)
    far = TeamMessage(TEAM, 2, 1.0, -0.5, confidence=0.8, role=ATTACKER, attack_cost=0.5, defend_cost=5, support_cost=5)
    near = dataclasses.replace(far, x=loose[0] + 0.5, y=loose[1])
    defender = bidding(4, 6.0, DEFENDER)
    told = bidding(3, 4.0, SUPPORTER)
    player = MultiLayerPlanner(PARAMS)
    assert role([GOALIE_HEARD, far, defender], told=told, ball=loose, player=player) == ATTACKER
    assert player.claim is not None and player.claim.role != ATTACKER, "the claim: the auction's (2 bid 0.5)"
    assert role([GOALIE_HEARD, near, defender], told=told, ball=loose) == SUPPORTER
    at_ball = (loose[0] + 0.1, loose[1], "red")  # a mate in our uniform at the ball
    assert role([GOALIE_HEARD, far, defender], told=told, ball=loose, robots=(at_ball,)) == SUPPORTER
    swapped = [GOALIE_HEARD, far, bidding(4, 6.0, SUPPORTER)]
    assert role(swapped, told=bidding(3, 4.0, DEFENDER), ball=loose) == DEFENDER
    assert role([GOALIE_HEARD, near, defender], told=told, ball=loose, player=player, time=1.5) == SUPPORTER, (
        "a message of the attacker's heard since, nearer the ball, ends the take"
    )


#: The attacker's last message in the take tests: player 2 at (1.0, -0.5), its bid from a ball it had at its feet.
FAR = TeamMessage(TEAM, 2, 1.0, -0.5, confidence=0.8, role=ATTACKER, attack_cost=0.5, defend_cost=5, support_cost=5)
TAKING = [GOALIE_HEARD, FAR, bidding(4, 6.0, DEFENDER)]  # player 3 supports (its told bid loses), 4 defends
SUPPORTING = bidding(3, 4.0, SUPPORTER)


def play(player: MultiLayerPlanner, frames: list[tuple[float, tuple[float, float] | None, float]]) -> list[str]:
    """The roles `player` (3, supporting, hearing TAKING) plays over `frames`: time (s), the ball it sees (field
    point; None: none), the age of the mates' messages (s)."""
    roles = []
    for time, ball, age in frames:
        player.step(situation(TAKING, told=SUPPORTING, ball=ball, time=time, age=age))
        assert player.role is not None
        roles.append(player.role.name)
    return roles


def test_a_take_holds_through_a_ball_flickering_out_of_sight_for_auction_take_time_then_none_for_as_long() -> None:
    """Player 3 takes a loose ball 0.5 m ahead that it sees 0.2 s in each 0.7 (it flickers out of view): the take
    holds for auction_take_time s, then no take for as long though the ball is fresh and loose again, then one
    anew on the attacker's next message. (Each frame the ball went unseen ended the take: 3 supported 0.3 s in, and
    the next sighting began a new one, for good.)"""
    limit = PARAMS.auction_take_time
    ball = (POSE[0] + 0.5, POSE[1])
    times = [1.0 + k * FRAME for k in range(round((2 * limit + 1.0) / FRAME))]
    seen = [ball if (t - 1.0) % 0.7 < 0.2 else None for t in times]
    heard = [t - 0.9 if t < 1.0 + 2 * limit else t - (1.0 + 2 * limit) + 0.1 for t in times]  # next message: anew
    roles = play(MultiLayerPlanner(PARAMS), list(zip(times, seen, heard, strict=True)))
    taken = [r for t, r in zip(times, roles, strict=True) if t < 1.0 + limit - FRAME / 2]
    assert set(taken) == {ATTACKER}, taken
    after = [(r, b) for t, r, b in zip(times, roles, seen, strict=True) if 1.0 + limit + FRAME < t < 1.0 + 2 * limit]
    assert any(b is not None for _, b in after) and {r for r, _ in after} == {SUPPORTER}, after
    anew = [r for t, r, b in zip(times, roles, seen, strict=True) if t >= 1.0 + 2 * limit and b is not None]
    assert anew[0] == ATTACKER, anew


def test_a_take_holds_with_the_ball_under_the_chin_unseen_while_the_role_holds_it() -> None:
    """Player 3 takes a loose ball at its chin that then goes unseen (under the chin): grab, dribble, the kick's
    set-up; the take holds past ball_lost_time (the ball lost to the eyes) while the attacker holds the ball, to
    auction_take_time s. (The take ended 0.3 s into the grab, the supporter came back and walked off with the ball
    at its chin: ball holding.)"""
    player = MultiLayerPlanner(PARAMS)
    limit = PARAMS.auction_take_time
    held = PARAMS.holding_limit + 0.5  # s: the hold's let-go (the kick's set-up) under way, within the take's limit
    assert held < limit
    times = [1.0 + k * FRAME for k in range(round(held / FRAME))]
    last_seen = times[2]
    seen = [(POSE[0] + 0.2, POSE[1]) if t <= last_seen else None for t in times]
    roles = play(player, [(t, b, t - 0.9) for t, b in zip(times, seen, strict=True)])
    assert set(roles) == {ATTACKER}, list(zip(times, roles, strict=True))
    assert times[-1] - last_seen > PARAMS.ball_lost_time + 0.2, "the ball lost to the eyes at the end"
    assert player.role is not None and player.role.action is not None
    assert getattr(player.role.action, "held", None) is not None, player.role.action.name
    assert play(player, [(1.0 + limit + 0.1, None, limit + 0.2)]) == [SUPPORTER], "auction_take_time at most"


def test_no_take_on_a_stale_attacker_message_an_attacker_at_its_ball_or_a_mate_s_pass_under_way() -> None:
    """Issue 15: do not charge a mate that holds the ball. The attacker's message is a pose up to mate_stale old: what
    it may have walked since (max_forward) counts for it; its message putting its own recent ball at its feet, it is
    at a ball; a mate's pass under way to another player is not cut in on."""
    loose = (POSE[0] + 0.3, POSE[1] - 0.1)
    coming = dataclasses.replace(FAR, x=loose[0] + 1.5, y=loose[1])  # 1.5 m ahead of the ball
    ours = attack_cost(loose, POSE[:2], False, PARAMS)
    gap = attack_cost(loose, (coming.x, coming.y), False, PARAMS) - ours - PARAMS.auction_take_margin  # m
    walked = gap / (PARAMS.auction_ball_weight * PARAMS.max_forward)  # s: it may have come this near since
    assert 1.0 < walked < PARAMS.mate_stale - 1.0, walked
    heard = [GOALIE_HEARD, coming, TAKING[2]]
    assert role(heard, told=SUPPORTING, ball=loose, age=walked - 0.3) == ATTACKER
    assert role(heard, told=SUPPORTING, ball=loose, age=walked + 0.3) == SUPPORTER, "it may be at the ball now"
    at_its_feet = dataclasses.replace(FAR, ball_x=FAR.x + 0.15, ball_y=FAR.y, ball_age=0.2, ball_confidence=0.9)
    assert role([GOALIE_HEARD, at_its_feet, TAKING[2]], told=SUPPORTING, ball=loose) == SUPPORTER
    long_ago = dataclasses.replace(at_its_feet, ball_age=PARAMS.ball_lost_time + 0.5)
    assert role([GOALIE_HEARD, long_ago, TAKING[2]], told=SUPPORTING, ball=loose) == ATTACKER, "a ball seen long ago"
    passing = dataclasses.replace(FAR, pass_to=4, pass_x=0.0, pass_y=1.0)
    assert role([GOALIE_HEARD, passing, TAKING[2]], told=SUPPORTING, ball=loose) == SUPPORTER


def test_no_take_of_a_ball_in_a_scrum_seen_within_scrum_hold() -> None:
    """A mate nearer the ball than us (not at it: beyond mate_ball_radius) and an opponent both within
    supporter_scrum_radius of it: a scrum, the ball not loose; nor while the scrum was seen within SCRUM_HOLD s
    (My Environment loses robots hidden a moment)."""
    loose = (POSE[0] + 0.7, POSE[1])
    mate, opponent = (loose[0], loose[1] + 0.4, "red"), (loose[0] + 0.3, loose[1], "blue")
    assert PARAMS.mate_ball_radius < 0.4 <= PARAMS.supporter_scrum_radius
    player = MultiLayerPlanner(PARAMS)
    for time, robots, expected in (
        (1.0, (mate, opponent), SUPPORTER),
        (1.0 + SCRUM_HOLD - 0.1, (), SUPPORTER),
        (1.0 + SCRUM_HOLD + 0.1, (), ATTACKER),
    ):
        assert role(TAKING, told=SUPPORTING, ball=loose, robots=robots, player=player, time=time) == expected, time


def test_the_supporter_s_bid_weighs_the_place_its_role_walks_to_on_one_lane_side() -> None:
    """One lane side serves the bid and the walk: player 3 supports with opponents left of the ball (its lane:
    right), attacks a moment while they go right, then supports again: the side is held SIDE_HOLD s after its
    choice for the walk as for the bid, then goes left for both. (The auction's own place bid on the right side
    while the role, reset on entering, walked to the left one.)"""
    left = tuple((x, y, "blue") for x, y in ((1.1, 0.9), (1.5, 0.5)))
    right = tuple((x, -y, colour) for x, y, colour in left)
    mates = [GOALIE_HEARD, bidding(2, 0.5, ATTACKER), bidding(4, 6.0, DEFENDER)]
    player = MultiLayerPlanner(PARAMS)

    def support(time: float, opponents: tuple[tuple[float, float, str], ...]) -> float:
        """Step the planner supporting at `time`; the lane's side, checked against the claim's support bid."""
        inputs = situation(mates, told=bidding(3, 4.0, SUPPORTER), robots=opponents, time=time)
        player.step(inputs)
        assert player.role is not None and isinstance(player.role.action, SupportPosition)
        place = player.role.action.target(WorldModel.build(inputs, BallMemory(), 2.0))
        assert place is not None and player.claim is not None
        assert math.isclose(player.claim.support, math.dist(place[:2], POSE[:2]), abs_tol=1e-5), (place, player.claim)
        return player.role.action.side

    assert support(1.0, left) == RIGHT
    assert support(1.5, right) == RIGHT, "held"
    attacking = situation([GOALIE_HEARD, bidding(2, 3.0, SUPPORTER)], told=bidding(3, 0.5, ATTACKER), time=1.7)
    player.step(attacking)
    assert player.role is not None and player.role.name == ATTACKER
    assert support(2.0, right) == RIGHT, "still held, back in the role"
    assert support(1.0 + SIDE_HOLD + 0.1, right) == LEFT, "then the freer side, for the bid and the walk"


def test_no_bid_from_a_penalised_player_the_goalie_or_a_message_without_costs() -> None:
    bidding = TeamMessage(TEAM, 3, attack_cost=1.0, defend_cost=2.0, support_cost=3.0, role=ATTACKER)
    assert Bid.of(bidding) == Bid(3, 1.0, 2.0, 3.0, ATTACKER)
    for silent in (
        dataclasses.replace(bidding, penalised=True),
        dataclasses.replace(bidding, number=1),
        TeamMessage(TEAM, 3),
    ):
        assert Bid.of(silent) is None


# --- a team of planners over UDP -----------------------------------------------------------------------


def test_the_players_agree_on_the_roles_from_the_same_messages_and_the_nearest_attacks() -> None:
    with Squad(POSES, BALL) as squad:
        frames = squad.run(2.0)
        roles = frames[-1]
        assert roles == {1: "goalie", 3: ATTACKER, 2: DEFENDER, 4: SUPPORTER}, roles  # 2 attacks by number
        assert all(f == roles for f in frames[1:]), "agreed from the first frame after the first messages"
        # Every player's view: each message it heard claims the role the sender plays.
        for p in squad.players.values():
            claimed = {m.number: m.message.role for m in p.channel.mates(squad.now)}
            assert claimed == {n: r for n, r in roles.items() if n != p.number}


def loose_ball_to_the_supporter(params: PlannerParams = PARAMS) -> list[dict[int, str]]:
    """The frames of a squad whose ball rolls, loose, from player 3 (attacking) to player 4 (supporting), player 2
    farther from it, behind it; checked: always an attacker, a handover, settled."""
    with Squad(POSES, BALL, params) as squad:
        before = squad.run(1.0)[-1]
        assert before[3] == ATTACKER and before[4] == SUPPORTER, before
        for p in squad.players.values():
            p.ball = (-0.7, 0.9)  # near player 4 now
        frames = squad.run(8.0)  # the bids go out as the budget allows: a message each 4.5 s or so, saved up
        assert frames[-1][4] == ATTACKER, frames[-1]
        assert all(ATTACKER in f.values() and list(f.values()).count(GOALIE) == 1 for f in frames)
        assert all(changes(frames, n) <= 2 for n in POSES), "a handover, maybe by way of another role, no more"
        assert all(f == frames[-1] for f in frames[-90:]), "settled"
        assert sorted(frames[-1].values()) == sorted(before.values()), "one of each role"
        return frames


def test_the_ball_rolling_to_another_player_hands_the_attack_over_for_everyone_at_once() -> None:
    """The supporter, clearly nearer the loose ball than the attacker's last message places the attacker, goes for
    it in the very frame it sees it there; two attackers only until its message is out (one frame here: the last
    one went long enough ago); the claim, and so the team's roles, the auction's."""
    frames = loose_ball_to_the_supporter()
    assert frames[0][4] == ATTACKER, frames[0]
    doubled = [f for f in frames if list(f.values()).count(ATTACKER) > 1]
    assert len(doubled) <= round(PARAMS.send_min_interval / FRAME), doubled
    waiting = loose_ball_to_the_supporter(dataclasses.replace(PARAMS, auction_take_margin=20.0))  # never taken
    assert waiting[0][4] == SUPPORTER and all(list(f.values()).count(ATTACKER) == 1 for f in waiting), (
        "without the take it waits for its message (so the test can fail)"
    )


def near_tie_changes(margin: float, amplitude: float = 0.03) -> int:
    """Role changes of players 3 and 4, about as far from a ball that jitters `amplitude` m each way between them
    (as noisy estimates do) for 5 s, with hysteresis `margin` (m)."""
    poses = {1: (-2.4, 0.0, 0.0), 2: (-1.8, 1.0, 0.0), 3: (0.0, -0.5, 0.0), 4: (0.0, 0.5, 0.0)}
    with Squad(poses, (0.8, 0.0), dataclasses.replace(PARAMS, auction_margin=margin)) as squad:
        squad.run(2.0)  # settled: the roles first claimed all at once are sorted out
        frames = []
        for k in range(150):
            wobble = amplitude * math.sin(k * 1.3)  # m: the bids cross 20-odd times
            for p in squad.players.values():
                p.ball = (0.8, wobble)
            frames.append(squad.step())
        assert sorted(frames[-1].values()) == ["attacker", "defender", "goalie", "supporter"]
        return changes(frames, 3) + changes(frames, 4)


def test_no_flicker_at_a_near_tie() -> None:
    assert near_tie_changes(MARGIN) == 0
    assert near_tie_changes(0.0) >= 2, "without the margin the roles do flip (so the test can fail)"


def test_the_defender_of_the_rest_keeps_its_role_through_a_metre_of_swing() -> None:
    """In camera matches the defender and the supporter swapped every second or so (26 role changes a minute, a
    third held under 1 s): the defend - support bid swings by metres as the supporter's place jumps between its
    lane and a scrum. The defender keeps the role unless a mate gains auction_split_margin more by defending; the
    attack's hysteresis stays the small auction_margin (a large one kept a first claim made before the mates were
    heard: the attack went to a player that must walk round the ball)."""
    split = PARAMS.auction_split_margin
    assert split >= 2.5 * MARGIN
    attacker = Bid(2, 0.5, 3.0, 3.0, holds=ATTACKER)
    holder = Bid(3, 2.0, 1.5, 1.5, holds=DEFENDER)  # gains 0 by defending
    for swing in (0.2, 0.6, 0.9):  # m: the challenger gains this much more by defending
        challenger = Bid(4, 2.0, 1.5 - swing, 1.5, holds=SUPPORTER)
        assert assign([attacker, holder, challenger], MARGIN, split)[3] == DEFENDER, swing
        flipped = assign([attacker, holder, challenger], MARGIN, MARGIN)[3] != DEFENDER
        assert flipped == (swing > MARGIN), swing  # with the attack's margin it flips (so the test can fail)
    beyond = Bid(4, 2.0, 1.5 - split - 0.1, 1.5, holds=SUPPORTER)
    assert assign([attacker, holder, beyond], MARGIN, split)[4] == DEFENDER  # a clear gain still moves it


def test_roles_fall_back_to_fixed_roles_when_the_mates_go_silent() -> None:
    with Squad(POSES, BALL) as squad:
        assert squad.run(1.0)[-1][3] == ATTACKER
        for n in (1, 2, 4):
            squad.silence(n)
        frames = squad.run(PARAMS.mate_stale + 0.5)
        assert frames[0][3] == ATTACKER, "the mates' messages hold until they are stale"
        assert frames[-1] == {3: PARAMS.role_for(3)} == {3: DEFENDER}, "alone: its role by number"


def test_a_player_whose_own_message_went_stale_plays_what_its_mates_leave() -> None:
    """Player 3 attacks, then its messages are lost: after mate_stale its mates leave it out and, two bidders, share
    attack and support; it must leave itself out as they do (its stale bid would make a second attacker) and
    defend."""
    with Squad(POSES, BALL) as squad:
        assert squad.run(1.0)[-1][3] == ATTACKER
        squad.mute(3)
        frames = squad.run(PARAMS.mate_stale + 1.0)
        assert frames[0][3] == ATTACKER, "its last message holds for the mates until it is stale"
        assert all(sorted(f.values()) == ["attacker", "defender", "goalie", "supporter"] for f in frames), [
            f for f in frames if sorted(f.values()) != ["attacker", "defender", "goalie", "supporter"]
        ][:3]
        assert frames[-1][3] == DEFENDER and squad.players[3].channel.own(squad.now) is None


# --- real Cores -------------------------------------------------------------------------------------------


@contextmanager
def team_of_cores(poses: dict[int, tuple[float, float, float]], ball: tuple[float, float]) -> Iterator[list[Core]]:
    """One Core per player (the multi-layer planner, the sensor model's percepts), each on a simulated robot in its
    own world (the same placement in each), sharing a team port on loopback; no GameController: PLAYING."""
    port = free_udp_port()
    with ExitStack() as stack:
        cores = []
        for number, pose in poses.items():
            body = SimBody(SimConfig(seed=number, camera=False, start_pose=pose, ball=ball))
            stack.callback(body.close)
            comm = Communication(
                TEAM, number, gc_port=0, team_port=port, default_state="PLAYING", clock=lambda body=body: body.time
            )
            core = build_core(body, CoreOptions(sim_percepts=True), communication=comm, planner=MultiLayerPlanner())
            comm.start()
            stack.callback(comm.stop)
            cores.append(core)
        yield cores


def test_real_cores_give_the_attack_to_the_player_nearest_the_ball() -> None:
    poses = {1: (-2.4, 0.0, 0.0), 2: (-1.6, 0.8, 0.0), 3: (0.4, -0.4, 0.0)}
    with team_of_cores(poses, (1.0, -0.3)) as cores:
        for _ in range(150):  # 5 s
            for core in cores:
                core.step()
        roles = {c.communication.number: c.planner.role.name for c in cores}  # type: ignore[union-attr]
        assert roles == {1: "goalie", 2: SUPPORTER, 3: ATTACKER}, roles  # by number 2 would attack, 3 defend
        for core in cores:
            assert core.team is not None and core.team.sent["first"] == 1
            heard = {m.number for m in core.team.mates(core.frame.time)}  # type: ignore[union-attr]
            assert heard == set(poses) - {core.communication.number}  # type: ignore[union-attr]


def test_a_fixed_team_sends_nothing_and_plays_by_number() -> None:
    """The ablation: roles by number, no messages (cerberus-player --team-comm off)."""
    body = SimBody(SimConfig(seed=1, camera=False, start_pose=(0.4, -0.4, 0.0), ball=(1.0, -0.3)))
    comm = Communication(
        TEAM, 3, gc_port=0, team_port=free_udp_port(), default_state="PLAYING", clock=lambda: body.time
    )
    try:
        core = build_core(
            body, CoreOptions(sim_percepts=True, team_comm=False), communication=comm, planner=MultiLayerPlanner()
        )
        comm.start()
        for _ in range(30):
            core.step()
        assert core.team is None and comm.counters.team_out == 0
        assert core.planner.role is not None and core.planner.role.name == DEFENDER  # type: ignore[attr-defined]
    finally:
        comm.stop()
        body.close()


def test_a_player_back_from_a_penalty_makes_no_second_defender_of_a_deep_ball() -> None:
    """Real UDP: three field players, the ball deep in our half; player 4 comes back from a penalty: until its
    message is out its mates count it out, and the one of them not attacking defends (it falls back): 4 supports
    meanwhile, then the three share attacker, defender and supporter. (4 took the defence they left: two defenders.)"""
    poses = {1: (-2.4, 0.0, 0.0), 2: (-2.0, 0.9, 0.0), 3: (0.0, 0.3, 0.0), 4: (-0.5, -0.8, 0.0)}
    with Squad(poses, (-1.5, 0.6)) as squad:
        squad.players[4].penalty = "PLAYER_PUSHING"
        squad.run(3.0)
        squad.players[4].penalty = "NONE"
        frames = squad.run(2.0)
    assert all(list(f.values()).count(DEFENDER) == 1 for f in frames), [f for f in frames if f[4] == DEFENDER][:3]
    assert any(f[4] == SUPPORTER for f in frames[:5]), frames[:5]
    assert sorted(frames[-1].values()) == [ATTACKER, DEFENDER, GOALIE, SUPPORTER], frames[-1]
