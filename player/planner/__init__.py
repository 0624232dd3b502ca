"""Planning (report Chapter 5): the multi-layer planner and fuzzy inference.

- interface.py: Planner, what the Core asks of any planner: step(PlannerInputs) -> MotionRequest, head, state
- planner.py: MultiLayerPlanner, the multi-layer planner (Sec. 5.1.1)
- inputs.py: PlannerInputs (game state, My Environment, pose estimate, player number and team)
- world_model.py: the frame's view the layers share (ball, goals, in the robot and field frames)
- roles/: Role, a finite-state machine of actions (Sec. 5.1.2): attacker (Fig. 5.2); goalie,
  defender and supporter, one table-driven role (table_role.py); and the one-action roles of the
  game states outside PLAYING; auction.py: roles by auction among the team mates (fixed roles without them)
- actions/: Action, operations with memory and time limits that halt with a Cause (Sec. 5.1.3)
- basic_skills.py: the robot driver: walk to, turn to, track the ball, search, grab, kick (Sec. 5.1.4)
- factory.py: roles and actions made once and reset on reuse (Sec. 5.1.3)
- params.py: player/config/planner.toml
- fis/, head_tracking.py: the fuzzy inference engine and the head ball tracking (Sec. 5.2)
- ball_chaser.py: the baseline team's ball chaser (cerberus-player --planner chaser)
- stand_and_scan.py, scripted_route.py: the simple planners cerberus-player --planner stand|route picks
"""
