"""Test helper: a team of players' planners talking over real UDP on loopback, in simulated time.

Each player is what the Core runs for team play, without a body: its own Communication (started, on a team port
the squad shares, timed by the squad's simulated clock), a TeamChannel and a MultiLayerPlanner, fed each frame
with what the player believes (its pose, the ball it sees) as localization and My Environment would give it.
After every frame the squad waits until each message sent has reached every mate, so runs are repeatable.
"""

from __future__ import annotations

import dataclasses
import math
import socket
from dataclasses import dataclass

from player.communication import Communication
from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.planner import MultiLayerPlanner
from player.team import TeamChannel, TeamNews
from protocol.messages import Environment, EnvironmentObject, GameState, MotionRequest, PoseEstimate
from tests.waiting import wait_for

FRAME = 1.0 / 30.0  # s
TEAM = 7
PARAMS = dataclasses.replace(PlannerParams(), head_tracker="crisp")  # the defaults, a tracker without a .fis

Pose = tuple[float, float, float]  # m, m, rad: our field frame
Point = tuple[float, float]  # m


def free_udp_port() -> int:
    """A UDP port nobody uses right now (the team port, which the squad's sockets share)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def sees(time: float, pose: Pose, ball: Point | None) -> Environment:
    """What My Environment gives a robot at `pose` seeing the ball at field point `ball` (None: no ball)."""
    objects = []
    if ball is not None:
        x, y, th = pose
        distance = math.hypot(ball[0] - x, ball[1] - y)
        bearing = math.remainder(math.atan2(ball[1] - y, ball[0] - x) - th, math.tau)
        objects.append(EnvironmentObject("ball", "ball", distance, bearing, 0.9, 10, 0.0, (0.0, 0.0)))
    return Environment(time, round(time / FRAME), tuple(objects))


@dataclass
class Player:
    """One player of the squad."""

    number: int
    communication: Communication
    channel: TeamChannel
    planner: MultiLayerPlanner
    pose: Pose
    ball: Point | None  # where it sees the ball (None: it does not)
    silent: bool = False  # stopped: neither hears nor tells
    mute: bool = False  # hears but its messages are lost (its radio's sending side failed)
    penalty: str = "NONE"  # its penalty as the GameController tells it (the squad's game otherwise)
    request: MotionRequest | None = None  # its planner's last

    @property
    def role(self) -> str:
        """The role it played in the last frame."""
        assert self.planner.role is not None
        return self.planner.role.name


class Squad:
    """`with Squad({number: pose}, ball) as squad:` players of team TEAM; `squad.step()` runs one frame of all."""

    def __init__(self, poses: dict[int, Pose], ball: Point | None, params: PlannerParams = PARAMS) -> None:
        self.now = 0.0  # s, simulated
        self.game = GameState("PLAYING", team=TEAM, secs_remaining=600)
        port = free_udp_port()
        self.players: dict[int, Player] = {}
        for n, pose in poses.items():
            comm = Communication(TEAM, n, gc_port=0, team_port=port, clock=lambda: self.now)
            self.players[n] = Player(n, comm, TeamChannel(comm, params), MultiLayerPlanner(params), pose, ball)

    def __enter__(self) -> Squad:
        for p in self.players.values():
            p.communication.start()
        return self

    def __exit__(self, *_: object) -> None:
        for p in self.players.values():
            p.communication.stop()

    def silence(self, number: int) -> None:
        """Player `number` stops talking and listening (its robot is switched off)."""
        player = self.players[number]
        player.silent = True
        player.communication.stop()

    def mute(self, number: int) -> None:
        """Player `number`'s messages are lost from now on; it still hears its mates."""
        self.players[number].mute = True

    def step(self) -> dict[int, str]:
        """One frame of every talking player, each message delivered to every mate; number -> role played."""
        self.now += FRAME
        talking = [p for p in self.players.values() if not p.silent]
        expected = {p.number: self._heard(p) for p in talking}
        mates = {p.number: p.channel.mates(self.now) for p in talking}  # what came before this frame, for all alike
        for p in talking:
            env = sees(self.now, p.pose, p.ball)
            pose = PoseEstimate(self.now, *p.pose, 0.9, "sloc")
            game = dataclasses.replace(self.game, penalty=p.penalty)
            inputs = PlannerInputs(
                self.now, game, env, pose, p.number, TEAM, mates=mates[p.number], told=p.channel.own(self.now)
            )
            p.request = p.planner.step(inputs)
            if p.mute:
                continue
            if p.channel.tell(self.now, game, TeamNews(pose, env, False, p.planner.claim)) is not None:
                for n in expected:
                    expected[n] += n != p.number
        for n, count in expected.items():
            comm = self.players[n].communication
            wait_for(lambda comm=comm, count=count: comm.counters.team_in == count, what=f"player {n}'s messages")
        return {n: p.role for n, p in self.players.items() if not p.silent}

    def run(self, seconds: float) -> list[dict[int, str]]:
        """Frames for `seconds` s: the roles of each frame."""
        return [self.step() for _ in range(round(seconds / FRAME))]

    @staticmethod
    def _heard(player: Player) -> int:
        return player.communication.counters.team_in
