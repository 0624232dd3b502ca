"""Pass or keep the ball (issue 17, passing in games): the cost the attacker weighs a pass against its own play by.

The cost of an option is the expected time (s) for the ball to reach a scoring position (within the planner's
kick_range of the goal we attack, where the attacker kicks at goal), plus the chance of losing the ball on the
way times LOSS_TIME (what a lost ball costs us: winning it back and coming again):

- keep it (dribble, then kick at goal): the dribble from the ball to the scoring position at DRIBBLE_SPEED, lost
  with the chance BLOCKED_LOSS when an opponent My Environment remembers stands on the ball's line to the goal
  within BLOCK_RANGE of the ball (in passing.py's lane, as for a pass: beside or behind the ball is the scrum, not
  the way), else OPEN_LOSS;
- pass (passing.py's pass_to, for each mate it allows: facing the ball, within reach, no opponent on the pass's
  line, not the goalie; and only a pass the robot can turn to with the ball at the chest within the holding
  limit, leaving the kick's set-up release_time to back off the ball before the hold's end: half of
  (holding_limit - release_time) x orbit_turn, plus align_tolerance, from its heading, about 40 degrees (the hold
  begins at the chin, before the grab's success, and the turn overshoots; in a staged game a turn of 0.6 rad ran
  the kick's set-up past the hold, which let the ball go, and going round the ball to line up a pass behind the
  robot took 10 s; the forward kick is the only one that carries a pass): the turn (at orbit_turn), the
  ball's roll to the mate's meeting point, TAKE_TIME for the mate to stop it, grab it and turn, then the
  mate's dribble from there; lost with the chance PASS_LOSS that the pass is not received, else with the mate's
  own chance of losing it on its line to the goal (as for keeping it, from the target). A pass the kick model
  lands in our own penalty area, or out over our goal line or a side line (OUR_END, `lands_badly`), is no pass: a
  backwards pass past our goal line by the post was set up in a staged scrum.

A pass is chosen when its cost is lower than keeping the ball; of several, the cheapest. With the defaults, a free
line to the goal keeps the ball (a pass costs about 10 s of expected loss alone), and an opponent on the line
within 1.5 m makes a pass to a free mate beside or ahead of the ball the better option. The figures are judged,
not measured: LOSS_TIME and the chances are the weights, DRIBBLE_SPEED is what the walk makes with the ball at
the chest (planner.toml's dribble_speed note). All of it is the robot's own belief and its mates' words.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.planner.kick_model import KickModel
from player.planner.params import PlannerParams
from player.planner.passing import PassChoice, Point, in_lane, opponents, pass_to
from player.planner.roles.auction import GOALIE_NUMBER  # the goalie keeps its goal: never passed to
from player.planner.team_view import MateState
from player.planner.world_model import OPPONENT_GOAL, WorldModel
from protocol import field
from protocol.angles import wrap

DRIBBLE_SPEED = 0.22  # m/s: what the walk makes with the ball at the chest
BLOCK_RANGE = 1.5  # m: an opponent on the line to the goal within this of the ball is in the way
LOSS_TIME = 30.0  # s: what losing the ball costs (winning it back and coming again)
OPEN_LOSS = 0.1  # chance of losing the ball on a free line to the goal
BLOCKED_LOSS = 0.7  # chance of losing it with an opponent in the way
PASS_LOSS = 0.2  # chance that a pass is not received (a game's opponents move, the kick spreads)
TAKE_TIME = 3.0  # s: the mate stops the ball, grabs it and turns, after the ball's roll
#: Why a pass was not made, besides passing.py's pass_to reasons for a mate (PassDecision.verdict's words)
NO_MATE = "no mate heard"
TOO_WIDE = "turn too wide"
KEEP_CHEAPER = "dribbling cheaper"
OUR_END = "lands out of play or in our area"
PASSED = "pass"


@dataclass(frozen=True)
class PassDecision:
    """The costs weighed (s): keeping the ball, and the best pass (None: no mate can take one), and its cost."""

    keep: float
    best: PassChoice | None
    pass_cost: float  # math.inf without a pass
    refused: tuple[str, ...] = ()  # why each mate weighed (the goalie aside) was not the pass

    @property
    def passes(self) -> bool:
        """Whether the pass beats keeping the ball."""
        return self.best is not None and self.pass_cost < self.keep

    def verdict(self) -> tuple[str, ...]:
        """Why no pass (a mate's reason each, or that dribbling is cheaper, or no mate), or PASSED."""
        if self.passes:
            return (PASSED,)
        if self.best is not None:
            return (KEEP_CHEAPER,)
        return self.refused or (NO_MATE,)


def blocked(at: Point, others: list[Point]) -> bool:
    """Whether an opponent stands in the lane (passing.py's in_lane) from `at` towards the goal we attack, within
    BLOCK_RANGE of `at`: judged as a pass is, so that a scrum at the ball does not tip the weighing to the pass."""
    gx, gy = OPPONENT_GOAL
    length = math.hypot(gx - at[0], gy - at[1])
    if length == 0.0:
        return False
    reach = min(BLOCK_RANGE, length) / length
    end = (at[0] + reach * (gx - at[0]), at[1] + reach * (gy - at[1]))
    return any(in_lane(o, at, end) for o in others)


def lands_badly(ball: Point, choice: PassChoice, model: KickModel) -> bool:
    """Whether the kick model lands `choice` from `ball` inside our own penalty area, or out of play (its
    stays_in_play) other than over their goal line: a pass rolling on that far is stopped by the mate on its line,
    and refusing it refused the staged game's pass (test_passing_game_world: the pass's roll ends 0.55 m short of
    their goal line, within the kick model's margin once the pose estimate's heading is off)."""
    x, y = model.landing(ball, choice.heading)
    if x < -field.FIELD_LENGTH / 2 + field.PENALTY_BOX_DEPTH and abs(y) < field.PENALTY_BOX_WIDTH / 2:
        return True
    margin = model.miss_radius(1.0)  # m: stays_in_play's own margin
    on_beyond = x > field.FIELD_LENGTH / 2 - margin and abs(y) <= field.FIELD_WIDTH / 2 - margin
    return not on_beyond and not model.stays_in_play(ball, choice.heading)


def dribble_time(at: Point, kick_range: float) -> float:
    """s: the dribble from `at` to within kick_range of the goal we attack."""
    return max(0.0, math.hypot(OPPONENT_GOAL[0] - at[0], OPPONENT_GOAL[1] - at[1]) - kick_range) / DRIBBLE_SPEED


def loss_chance(at: Point, others: list[Point]) -> float:
    """The chance of losing the ball on the way to the goal from `at`: BLOCKED_LOSS with an opponent in the way."""
    return BLOCKED_LOSS if blocked(at, others) else OPEN_LOSS


def keep_cost(at: Point, others: list[Point], kick_range: float) -> float:
    """s: keeping the ball at `at`: the dribble, plus the expected loss on the way."""
    return dribble_time(at, kick_range) + loss_chance(at, others) * LOSS_TIME


def pass_cost(choice: PassChoice, turn: float, others: list[Point], params: PlannerParams) -> float:
    """s: the turn of `turn` rad with the ball, the pass's roll, the receive, then the mate's dribble from the
    target; lost if not received, or after."""
    loss = PASS_LOSS + (1.0 - PASS_LOSS) * loss_chance(choice.target, others)
    roll = turn / params.orbit_turn + choice.time + TAKE_TIME
    return roll + dribble_time(choice.target, params.kick_range) + loss * LOSS_TIME


def turn_reach(params: PlannerParams) -> float:
    """rad: the widest turn with the ball at the chest that leaves the kick's set-up its back-off within the hold."""
    return 0.5 * max(0.0, params.holding_limit - params.release_time) * params.orbit_turn + params.align_tolerance


def decide_pass(
    world: WorldModel, mates: tuple[MateState, ...], model: KickModel, params: PlannerParams, lined_up: bool = False
) -> PassDecision | None:
    """Pass or keep the ball, from where we see it (None: no ball on the field or no pose, so nothing to weigh).
    `lined_up`: weighed on the approach, which lines the robot up behind the ball for the pass: no turn with it."""
    ball = world.ball.field_position if world.ball is not None else None
    if ball is None or world.pose is None:
        return None
    others = opponents(world)
    keep = keep_cost(ball, others, params.kick_range)
    reach = turn_reach(params)
    best, best_cost = None, math.inf
    refused: list[str] = []
    for mate in mates:
        if mate.number == GOALIE_NUMBER or mate.number == world.number:
            continue
        choice = pass_to(world, mate, model)
        if not isinstance(choice, PassChoice):
            refused.append(choice)
            continue
        if lands_badly(ball, choice, model):
            refused.append(OUR_END)
            continue
        turn = 0.0 if lined_up else abs(wrap(choice.heading - world.pose.theta))
        if turn > reach:
            refused.append(TOO_WIDE)
            continue
        cost = pass_cost(choice, turn, others, params)
        if cost < best_cost:
            best, best_cost = choice, cost
    return PassDecision(keep, best, best_cost, tuple(refused))
