"""The planner's parameters (player/config/planner.toml): roles by number, the head tracker, and every skill's limits.

One table, [planner], one dataclass; every value is checked against its range and an error names the
file and the key (player/config_file.py). SI units: m, s, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from player.config_file import CONFIG_DIR, check, choice, flag, integer, load, number

CONFIG_PATH = CONFIG_DIR / "planner.toml"
ROLES: tuple[str, ...] = ("goalie", "attacker", "defender", "supporter")
HEAD_TRACKERS: tuple[str, ...] = ("fis", "crisp")
BUDGET_REFILLS: tuple[str, ...] = ("half", "game")


@dataclass(frozen=True)
class PlannerParams:
    """Everything the planner's layers read; the shipped file lists every key with its unit and range."""

    # Roles by player number (Sec. 5.1.1: the planner holds each robot's role).
    role_1: str = choice("goalie", ROLES)
    role_2: str = choice("attacker", ROLES)
    role_3: str = choice("defender", ROLES)
    role_4: str = choice("supporter", ROLES)
    role_other: str = choice("supporter", ROLES)  # players 5 and up
    # Basic skills: the head and the walk.
    head_tracker: str = choice("fis", HEAD_TRACKERS)  # Sec. 5.2: the fuzzy tracker, or the crisp one
    max_forward: float = number(0.3, 0.0, 0.5, "m/s")
    max_left: float = number(0.15, 0.0, 0.4, "m/s")
    max_turn: float = number(1.5, 0.0, 4.0, "rad/s")
    position_gain: float = number(1.5, 0.01, 20.0, "1/s")  # walk speed per metre of distance still to go
    turn_gain: float = number(2.0, 0.01, 20.0, "1/s")  # turn rate per radian of heading error
    walk_cone: float = number(0.6, 0.05, math.pi, "rad")  # beyond this heading error the robot turns before walking
    arrive_distance: float = number(0.12, 0.01, 2.0, "m")  # a walk to a pose is done this near
    arrive_angle: float = number(0.25, 0.01, math.pi, "rad")  # ... and facing this close to the pose's heading
    # Seeing the ball.
    ball_lost_time: float = number(2.0, 0.1, 30.0, "s")  # unseen this long (and not held): the ball is lost
    # Search ball: head scan while turning on the spot.
    search_turn: float = number(1.2, 0.0, 4.0, "rad/s")
    search_time_limit: float = number(20.0, 1.0, 600.0, "s")
    # Go to ball: to a point behind the ball on the line from the target (goal) through it.
    approach_distance: float = number(0.28, 0.05, 1.5, "m")  # behind the ball, measured from the ball
    approach_done: float = number(0.38, 0.1, 2.0, "m")  # this near the ball (and in front) hands over to the grab
    go_to_ball_time_limit: float = number(40.0, 1.0, 600.0, "s")
    # Grab: close in until the ball is at the chest.
    grab_distance: float = number(0.17, 0.05, 0.5, "m")  # ball centre this near the robot frame's origin: held
    grab_width: float = number(0.05, 0.0, 0.3, "m")  # ... and at most this far to either side
    grab_speed: float = number(0.15, 0.01, 0.5, "m/s")
    grab_time_limit: float = number(6.0, 0.5, 60.0, "s")
    # Align to goal: turn about the held ball (walk sideways while turning), within the holding limit.
    holding_limit: float = number(2.0, 0.1, 30.0, "s")  # let go this long after the grab (the rule: 3 s)
    orbit_radius: float = number(0.15, 0.05, 0.5, "m")  # the circle the body centre walks about the ball
    orbit_turn: float = number(0.9, 0.05, 4.0, "rad/s")
    align_tolerance: float = number(0.15, 0.01, math.pi, "rad")  # aligned when the goal is this close ahead
    kick_anyway: float = number(0.6, 0.0, math.pi, "rad")  # after the holding limit: kick if this close
    # Kick and dribble.
    kick_action: str = choice("kick_forward", ("kick_forward", "head_kick", "kick_left", "kick_right", ""))
    kick_range: float = number(1.5, 0.0, 10.0, "m")  # a dribble (no kick playable) kicks this near the goal
    kick_duration: float = number(2.0, 0.1, 10.0, "s")  # how long the kick's special action is asked for
    kick_setup_speed: float = number(0.1, 0.01, 0.5, "m/s")  # walk limit while putting the ball at the kick's spot
    kick_setup_gain: float = number(4.0, 0.01, 20.0, "1/s")  # ... walk speed per metre the ball is off the spot
    kick_setup_tolerance: float = number(0.012, 0.001, 0.1, "m")  # the ball this near the spot (each axis): kick
    kick_setup_time: float = number(3.0, 0.0, 30.0, "s")  # then: kick if the ball is near the spot, else give up
    # ... turn limit towards the aim meanwhile; at least 0.1: 0 never turned, and every aimed kick waited for the
    # set-up's time-up (and then gave up unless aimed already); a kick that need not aim is the role's (`aimed`)
    kick_setup_turn: float = number(0.3, 0.1, 2.0, "rad/s")
    kick_setup_aim: float = number(0.08, 0.005, math.pi, "rad")  # ... the aim this close ahead (and the ball): kick
    dribble_speed: float = number(0.3, 0.01, 0.5, "m/s")
    dribble_turn: float = number(0.25, 0.0, 2.0, "rad/s")  # steering limit with the ball at the chest
    dribble_lost: float = number(0.4, 0.1, 3.0, "m")  # the ball seen this far away: no longer dribbled
    dribble_time_limit: float = number(40.0, 1.0, 600.0, "s")
    # Goalie: a line in front of the own goal, clearing the ball when it comes near.
    goalie_depth: float = number(0.2, 0.0, 1.0, "m")  # in front of the own goal line
    goalie_clear_distance: float = number(0.9, 0.0, 3.0, "m")  # the ball this near the own goal: clear it
    goalie_stance_angle: float = number(1.1, 0.0, 1.4, "rad")  # the goalie stands turned this far from the ball
    goalie_arrive_distance: float = number(0.06, 0.01, 2.0, "m")  # its place is reached this near
    goalie_block_gain: float = number(5.0, 0.01, 20.0, "1/s")  # block: walk speed per metre to the shot's line
    # Defender and supporter positions.
    defender_line: float = number(-1.3, -2.7, 2.7, "m")  # field x the defender never passes towards the goal
    defender_clear_distance: float = number(0.6, 0.0, 3.0, "m")  # the ball this near (in our half): clear it
    # The supporter's passing lane ahead of the ball, off the kick's line from the ball towards the opponent goal.
    supporter_distance: float = number(1.5, 0.6, 3.0, "m")  # from the ball
    supporter_angle: float = number(0.55, 0.0, 1.5, "rad")  # off the kick's line, to one side
    supporter_scrum_radius: float = number(0.5, 0.0, 2.0, "m")  # an opponent and our attacker this near: a scrum
    supporter_scrum_distance: float = number(0.7, 0.3, 3.0, "m")  # in a scrum: this near the ball ...
    supporter_scrum_angle: float = number(0.6, 0.0, 1.5, "rad")  # ... this far off the kick's line
    supporter_fall_back: float = number(-0.9, -2.7, 2.7, "m")  # no defender in the team: the ball nearer our goal
    # line than this field x, the supporter defends ...
    supporter_fall_back_margin: float = number(0.3, 0.0, 3.0, "m")  # ... until it is this much farther up again
    # Match play (issue 15): robots in the way, a mate at the ball, pushing, the illegal-defender area, holding.
    avoid_clearance: float = number(0.5, 0.1, 2.0, "m")  # a path passing a seen robot's centre nearer: go round
    avoid_near: float = number(0.15, 0.0, 1.0, "m")  # a walk target nearer than this is walked to straight
    mate_ball_radius: float = number(0.3, 0.0, 2.0, "m")  # a seen mate this near the ball is at the ball
    mate_keep_distance: float = number(0.7, 0.0, 3.0, "m")  # ... and we keep this far from the ball
    push_distance: float = number(0.25, 0.0, 1.0, "m")  # the referee's PUSH_DISTANCE: in contact, centre to centre
    push_cone: float = number(math.radians(45.0), 0.0, math.pi, "rad")  # the referee's PUSH_CONE: ahead of us
    push_margin: float = number(0.05, 0.0, 0.5, "m")  # added to push_distance for our estimate's error
    push_back_off_after: float = number(1.5, 0.0, 3.0, "s")  # in contact this long: back off (the rule: 3 s)
    push_contact_gap: float = number(1.0, 0.0, 3.0, "s")  # contact unseen this long is over (sightings flicker)
    push_brake_distance: float = number(0.35, 0.0, 1.0, "m")  # an opponent this near ahead: walk no nearer ...
    push_brake_step: float = number(0.1, 0.0, 0.5, "m/s")  # ... stepping sideways away from it ...
    push_brake_time: float = number(2.0, 0.0, 10.0, "s")  # ... for this long at a stretch at most
    back_off_time: float = number(1.0, 0.1, 5.0, "s")  # backing off at least this long ...
    back_off_limit: float = number(2.5, 0.1, 5.0, "s")  # ... and on while the contact is seen, up to this long
    back_off_speed: float = number(0.3, 0.0, 0.5, "m/s")
    back_off_turn: float = number(1.0, 0.0, 4.0, "rad/s")  # turning away from the robot pushed
    edge_margin: float = number(0.2, 0.0, 1.0, "m")  # this near the carpet's edge: no walking out over it ...
    edge_confidence: float = number(0.3, 0.0, 1.0, "1")  # ... by a pose estimate at least this sure
    penalty_area_margin: float = number(0.15, 0.0, 1.0, "m")  # a field player's targets stay this far outside
    hold_carry: float = number(0.35, 0.0, 0.5, "m")  # let go after carrying the ball this far (the rule: 0.5 m)
    release_speed: float = number(0.12, 0.01, 0.5, "m/s")  # letting go: walk back at this speed ...
    release_time: float = number(0.8, 0.1, 5.0, "s")  # ... for this long
    # Passing in games (issue 17; player/planner/pass_play.py): off, the attacker never passes.
    passing: bool = flag(True)
    # Roles by auction (Cerberus 2005's market-driven auction, Kose et al. 2003; player/planner/roles/auction.py).
    auction_ball_weight: float = number(1.0, 0.0, 10.0, "1")  # attack cost per metre from the robot to the ball
    auction_goal_weight: float = number(0.5, 0.0, 10.0, "1")  # ... per metre from the ball to the opponent goal
    auction_ahead: float = number(1.0, 0.0, 10.0, "1")  # ... per metre it stands on the goal's side of the ball
    auction_fallen: float = number(2.0, 0.0, 20.0, "m")  # added to the attack cost of a fallen robot
    auction_no_ball: float = number(10.0, 0.0, 100.0, "m")  # the attack cost of a robot that knows of no ball
    auction_margin: float = number(0.3, 0.0, 5.0, "m")  # a challenger must bid this much less than the holder
    auction_split_margin: float = number(1.0, 0.0, 5.0, "m")  # ... for the defender of the rest
    auction_take_margin: float = number(1.0, 0.0, 20.0, "m")  # a supporter this much cheaper on a loose ball than
    # the attacker's last message makes it (less max_forward x its age) goes for the ball at once ...
    auction_take_time: float = number(3.0, 0.0, 30.0, "s")  # ... for at most this long unless the auction agrees;
    # then no take for as long
    # Team messages (player/team.py): mates, the team ball, when to send within the budget.
    mate_stale: float = number(10.0, 1.0, 60.0, "s")  # a mate not heard for this long is left out
    mate_field_margin: float = number(0.5, 0.0, 5.0, "m")  # a mate's pose or ball this far off the carpet: junk
    mate_cost_limit: float = number(100.0, 1.0, 10000.0, "m")  # a mate's bid above this: junk
    team_ball_age: float = number(4.0, 0.1, 30.0, "s")  # a mate's ball older than this is not used
    team_ball_age_scale: float = number(1.0, 0.1, 30.0, "s")  # a mate's ball this old weighs half as much
    team_ball_agree: float = number(0.5, 0.0, 5.0, "m")  # estimates this near the weightiest are averaged with it
    team_ball_near: float = number(0.6, 0.0, 5.0, "m")  # a team ball this near us is left to our own eyes
    send_min_interval: float = number(0.5, 0.05, 10.0, "s")  # between two of our messages, at least
    send_heartbeat: float = number(3.0, 0.1, 60.0, "s")  # a message after this long without news, budget allowing
    send_moved: float = number(0.3, 0.01, 5.0, "m")  # news: the pose moved this far since the last message
    send_burst: float = number(3.0, 2.0, 10.0, "messages")  # messages saved up at most (a heartbeat keeps one)
    budget_reserve: float = number(0.1, 0.0, 0.9, "1")  # the part of the budget left over time left kept unspent
    team_size: int = integer(4, 1, 20, "robots")  # robots sharing the team's budget
    game_messages: int = integer(1200, 0, 65535, "messages")  # a team's budget before the GameController says
    budget_refill: str = choice("half", BUDGET_REFILLS)  # the GameController's budget lasts a half, or the game
    game_length: float = number(1200.0, 1.0, 7200.0, "s")  # the game's length before the GameController says

    def __post_init__(self) -> None:
        check(self)

    @classmethod
    def load(cls, path: str | Path = CONFIG_PATH) -> PlannerParams:
        """The [planner] table of a TOML file; ConfigError names the file and the key of any problem."""
        return load(cls, path, "planner")

    def role_for(self, player_number: int) -> str:
        """The role of player `player_number` (1 is the goalie by default)."""
        return {1: self.role_1, 2: self.role_2, 3: self.role_3, 4: self.role_4}.get(player_number, self.role_other)
