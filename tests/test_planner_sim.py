"""The planner playing in the simulator: the whole player (camera, vision, My Environment, S-Loc, planner, motion)
on a simulated robot; the simulator's truth only judges. And the player daemon publishing its planner's state.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import threading
import time

import pytest

from protocol import field
from protocol.messages import PlannerState
from station.link import PlayerLink
from station.planner_trial import PlannerTrial, in_goal
from station.player_process import PlayerProcess

pytestmark = pytest.mark.timeout(300)


def test_the_attacker_reaches_and_kicks_a_ball_placed_in_front_of_it():
    """Camera on, real vision: the ball 0.5 m ahead, the goal 1.1 m beyond it."""
    with PlannerTrial((1.1, 0.0, 0.0), (1.6, 0.0), seed=3) as trial:
        scored = trial.run(40.0, in_goal)
        state = trial.state
        assert state is not None
        halts = [(h.action, h.cause, h.next_action) for h in state.history]
        assert ("go_to_ball", "success", "grab_ball") in halts, halts
        assert any(h[2] == "kick_ball" for h in halts), f"it kicked: {halts}"
        assert scored is not None, f"the ball is in the goal: it lies at {trial.truth().ball}"


def test_the_attacker_kicks_a_ball_far_from_the_goal_once_aligned_without_dribbling_first():
    """Camera on, real vision: the ball 3.3 m from the goal (beyond kick_range). Aligned, the attacker kicks at once
    (a dribble first carried the ball 0.35 m within the holding limit and then left the kick's set-up too little of
    it: in a match most such set-ups let the ball go unkicked), and the ball rolls on towards the goal."""
    with PlannerTrial((-1.0, 0.0, 0.0), (-0.6, 0.0), seed=3) as trial:
        rolled = trial.run(25.0, lambda truth: truth.ball[0] > 0.4)
        state = trial.state
        assert state is not None
        halts = [(h.action, h.cause, h.next_action) for h in state.history]
        assert ("align_to_goal", "success", "kick_ball") in halts, halts
        assert all(h[0] != "dribble" for h in halts), f"no dribble: {halts}"
        assert rolled is not None, f"kicked 1 m on towards the goal: the ball lies at {trial.truth().ball}"


def test_an_attacker_defending_the_sky_blue_goal_scores_in_the_yellow_goal():
    """The same shot on the simulator's other half: the sky-blue team attacks the yellow goal (at the simulator's -x),
    on its own pose estimate and its own map; the ball 0.5 m ahead, the goal 1.1 m beyond it."""
    with PlannerTrial((-1.1, 0.0, math.pi), (-1.6, 0.0), seed=3, defend=field.SKYBLUE) as trial:
        scored = trial.run(40.0, lambda truth: in_goal(truth, side=-1.0))
        assert trial.core.localization.estimate.defending == field.SKYBLUE
        assert trial.state is not None and any(h.next_action == "kick_ball" for h in trial.state.history)
        assert scored is not None, f"the ball is in the yellow goal: it lies at {trial.truth().ball}"


def test_ready_walks_towards_the_kickoff_position():
    """READY: the robot (on its own pose estimate) walks to protocol.field.kickoff_position."""
    target = field.kickoff_position(2, kicking=False)
    start = (-2.2, 1.0, -0.3)
    with PlannerTrial(start, (0.0, 0.0), seed=4, state="READY") as trial:
        trial.run(12.0)
        robot = trial.truth().robot
        before = math.hypot(start[0] - target[0], start[1] - target[1])
        after = math.hypot(robot.x - target[0], robot.y - target[1])
        assert trial.state is not None and trial.state.action == "go_to_kickoff"
        assert after < before - 0.6, f"from {before:.2f} m to {after:.2f} m of the kick-off position"


def test_the_player_daemon_plays_with_the_planner_and_publishes_its_state():
    """`cerberus-player --state PLAYING` plays the attacker (player 2) and streams planner_state."""
    states: list[PlannerState] = []
    with PlayerProcess(0, seed=2, realtime=False, quiet=True, extra=["--state", "PLAYING", "--no-camera"]) as player:
        port = player.wait_listening(60.0)
        with PlayerLink("127.0.0.1", port, streams={PlannerState.TYPE: 10.0}) as link:
            link.add_handler(PlannerState.TYPE, states.append)
            deadline = time.monotonic() + 60.0
            while len(states) < 5 and time.monotonic() < deadline:
                time.sleep(0.1)
    assert len(states) >= 5, "planner_state arrives"
    last = states[-1]
    assert (last.game_state, last.role, last.player_role) == ("PLAYING", "attacker", "attacker")
    assert last.action == "search_ball", "without a camera it never sees the ball: it searches"
    assert last.time > states[0].time


def test_cerberus_demo_starts_a_robot_that_plays_the_attacker():
    """`cerberus demo`: the player starts in PLAYING with the multi-layer planner; player 2 is the attacker."""
    tool = subprocess.Popen(
        [sys.executable, "-m", "station.cli", "demo", "--station-port", "0", "--seed", "6"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    ports: list[int] = []

    def scan() -> None:
        assert tool.stdout is not None
        for line in tool.stdout:
            found = re.search(r"station at http://\S+ +\(player pid \d+ on 127\.0\.0\.1:(\d+)", line)
            if found and not ports:
                ports.append(int(found.group(1)))

    threading.Thread(target=scan, daemon=True).start()
    states: list[PlannerState] = []
    try:
        deadline = time.monotonic() + 90.0
        while not ports and time.monotonic() < deadline and tool.poll() is None:
            time.sleep(0.1)
        assert ports, "the demo says where its player is"
        with PlayerLink("127.0.0.1", ports[0], streams={PlannerState.TYPE: 10.0}) as link:
            link.add_handler(PlannerState.TYPE, states.append)
            while not any(s.history for s in states) and time.monotonic() < deadline:
                time.sleep(0.1)
    finally:
        tool.send_signal(signal.SIGINT)
        try:
            tool.wait(15.0)
        except subprocess.TimeoutExpired:
            tool.kill()
    assert states, "planner_state arrives from the demo's player"
    assert (states[-1].game_state, states[-1].role) == ("PLAYING", "attacker")
    assert any(s.history for s in states), "it plays: its actions change"
