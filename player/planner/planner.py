"""The multi-layer planner (report Sec. 5.1.1), a Planner (interface.py): `step(inputs) -> MotionRequest`.

Each camera frame the planner builds its view of the moment (WorldModel) from the robot's own
estimates and its mates' words (the team ball), picks the role for the game state (INITIAL, FINISHED:
stand; READY: walk to the kick-off position; SET: stand and watch the ball; PLAYING: the role the auction
gives, roles/auction.py, or with no mate heard the role of our player number; penalised: stand until
unpenalised), and passes the request down: Planner -> Role -> Action -> Basic Skills (chain of
responsibility). Roles and actions come from the factory, made once and reset on reuse. In PLAYING a field
player's request (the goalie's outside its penalty area) passes the pushing guard last (pushing.py): in contact
with an opponent ahead for a while, it backs off. Unpenalised, every request then keeps the robot on the carpet
(carpet_edge.py): near the edge, the walk out over it is cut. A pass under way (issue 17) bends the PLAYING role and the
claim (pass_play.py).

A station may take the head over (`head = HeadRequest(...)`, the set_head command); a request with
`scan=True` (head_scan on) gives the head back to the planner, whose trackers scan when the ball is lost.
"""

from __future__ import annotations

import dataclasses
from collections import deque

from player.planner.actions.action import HoldAware
from player.planner.actions.release_ball import ReleaseBall
from player.planner.basic_skills import BasicSkills
from player.planner.carpet_edge import keep_on_carpet
from player.planner.factory import PlanFactory
from player.planner.head_tracking import HeadTracker, make_tracker
from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.pass_play import PassPlay
from player.planner.pushing import PushGuard
from player.planner.roles.auction import Auction
from player.planner.roles.role import Role, Transition
from player.planner.team_view import Claim, TeamBall, team_ball
from player.planner.world_model import BallMemory, WorldModel
from protocol.messages import HeadRequest, MotionRequest, PlannerState, PlannerTransition

HISTORY = 24  # halts kept for the monitor
PENALISED = "PENALISED"  # the game state the monitor shows for a penalised robot
STATE_ROLES = {"READY": "ready", "SET": "set"}  # PLAYING: the player's own role; anything else: standing


class MultiLayerPlanner:
    """Holds the robot's current role and drives it each frame."""

    def __init__(self, params: PlannerParams | None = None, tracker: HeadTracker | None = None) -> None:
        """`params` default to player/config/planner.toml; `tracker` to the one it names (head_tracker)."""
        self.params = params if params is not None else PlannerParams.load()
        tracker = tracker if tracker is not None else make_tracker(self.params.head_tracker)
        self.skills = BasicSkills(self.params, tracker)
        self.factory = PlanFactory(self.params)
        self.memory = BallMemory()
        self.auction = Auction(self.params, self.factory.action)  # the places its bids weigh are the roles' own
        self.push_guard = PushGuard(self.params)
        self.passing = PassPlay(self.params)  # passes in games (issue 17): it bends the auction's role and claim
        #: What we would tell our mates of our part in the auction, after the last frame (team_view.py's Claims).
        self.claim: Claim | None = None
        self.role: Role | None = None
        self.history: deque[PlannerTransition] = deque(maxlen=HISTORY)
        self.state: PlannerState | None = None  # for the monitor, after the first step
        self.team_ball: TeamBall | None = None  # the mates' ball as of the last step
        self._head_override: HeadRequest | None = None
        self._head = HeadRequest(scan=True)  # the head last asked for
        self._penalised = False

    @property
    def head(self) -> HeadRequest:
        """The head request of the last frame (the station's, while it holds the head)."""
        return self._head_override or self._head

    @head.setter
    def head(self, request: HeadRequest) -> None:
        self._head_override = None if request.scan else request

    def role_for(self, inputs: PlannerInputs, world: WorldModel) -> str:
        """The role to play now: by the game state, and in PLAYING `playing_role`'s."""
        game = inputs.game
        if game.state == "PLAYING" and game.penalty == "NONE":
            return self.playing_role(inputs, world)
        self.claim = self.passing.stop(self.claim)  # no pass is told from off the field, nor out of play
        if game.penalty != "NONE":
            return "standing"
        return STATE_ROLES.get(game.state, "standing")

    def playing_role(self, inputs: PlannerInputs, world: WorldModel) -> str:
        """The role in PLAYING: the auction's (with no mate heard, ours by number); sets our claim."""
        action = self.role.action if self.role is not None else None
        holding = isinstance(action, HoldAware) and action.held is not None  # the ball at our chin, as of last frame
        role, claim = self.auction.decide(inputs, world, holding)
        role = self.passing.role(role)
        self.claim = self.passing.claim(claim, role)
        return role

    def make_role(self, name: str) -> Role:
        """Role `name`, reset (from the factory)."""
        return self.factory.role(name)

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        """The motion request for this camera frame."""
        penalised = inputs.game.penalty != "NONE"
        if penalised != self._penalised:
            self.memory.reset()  # the referee carries the robot off and back: where the ball was means nothing
            self._penalised = penalised
        p = self.params
        self.team_ball = team_ball(inputs.mates, p)  # the planner monitor shows it
        world = WorldModel.build(inputs, self.memory, p.ball_lost_time, self.team_ball, p.team_ball_near)
        self.passing.update(inputs)
        name = self.role_for(inputs, world)
        if self.role is None or self.role.name != name:
            self.role = self.make_role(name)
        self.passing.attach(self.role)
        self.skills.clock = inputs.time
        request = self.role.step(world, self.skills)
        if inputs.game.state == "PLAYING" and not penalised and self.push_guard.guards(name, world.pose):
            action = self.role.action  # the let-go too: the ball stays under the chin until it is seen off it
            holding = isinstance(action, ReleaseBall) or (isinstance(action, HoldAware) and action.held is not None)
            request = self.push_guard.step(inputs.time, world.robots, request, holding)
        else:
            self.push_guard.reset()
        if not penalised:
            request = keep_on_carpet(request, world.pose, p.edge_margin, p.edge_confidence)
        if self._head_override is not None:
            request = dataclasses.replace(request, head=self._head_override)
        self._head = request.head
        self._report(inputs)
        return request

    def _report(self, inputs: PlannerInputs) -> None:
        role = self.role
        assert role is not None and role.action is not None
        for t in role.transitions:
            self.history.append(_message(t))
        role.transitions.clear()
        action = role.action
        game = PENALISED if inputs.game.penalty != "NONE" else inputs.game.state
        self.state = PlannerState(
            time=inputs.time,
            game_state=game,
            role=role.name,
            player_role=self.params.role_for(inputs.number),
            action=action.name,
            action_time=action.elapsed(inputs.time),
            last_cause=role.last_cause.value if role.last_cause is not None else "",
            history=tuple(self.history),
            team_ball=(self.team_ball.x, self.team_ball.y) if self.team_ball is not None else None,
            team_ball_mates=self.team_ball.mates if self.team_ball is not None else 0,
        )


def _message(t: Transition) -> PlannerTransition:
    return PlannerTransition(t.time, t.role, t.action, t.cause.value, t.next_action)
