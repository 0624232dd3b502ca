"""The station's planner monitor fed with PlannerState messages, as a live link or a replay feeds it."""

from __future__ import annotations

from protocol.messages import PlannerState, PlannerTransition
from station.panels.planner import SHOWN, PlannerPanel
from station.ui import DEFAULT_STREAMS, StationUI


def state(**changes: object) -> PlannerState:
    history = (
        PlannerTransition(1.0, "attacker", "search_ball", "success", "go_to_ball"),
        PlannerTransition(9.5, "attacker", "align_to_goal", "hold limit", "kick_ball"),
    )
    values = dict(time=10.0, game_state="PLAYING", role="attacker", player_role="attacker", action="kick_ball",
                  action_time=0.4, last_cause="hold limit", history=history)
    values.update(changes)
    return PlannerState(**values)  # type: ignore[arg-type]


def test_the_monitor_shows_role_action_last_cause_and_history_newest_first(server):
    panel = PlannerPanel(server)
    assert "no planner state" in panel.content
    panel.handle(state())
    panel.render()
    html = panel.content
    for text in ("PLAYING", "attacker", "kick_ball", "0.4 s", "hold limit", "search_ball", "align_to_goal"):
        assert text in html, text
    assert html.index("align_to_goal") < html.index("search_ball"), "the newest halt first"
    assert "ready:" not in html
    earlier = PlannerTransition(0.5, "ready", "go_to_kickoff", "timeout", "go_to_kickoff")
    panel.handle(state(history=(earlier, *state().history)))
    panel.render()
    assert "ready:</span> go_to_kickoff" in panel.content, "a halt of another role names that role"


def test_the_monitor_marks_a_penalised_robot_and_the_role_it_will_play(server):
    panel = PlannerPanel(server)
    panel.handle(state(game_state="PENALISED", role="standing", action="stand", last_cause="", history=()))
    panel.render()
    html = panel.content
    assert "PENALISED" in html and "standing" in html and "plays attacker" in html and "no halts yet" in html
    assert "#b3261e" in html, "in the alarm colour"


def test_the_monitor_lists_only_the_latest_halts_and_escapes_names(server):
    panel = PlannerPanel(server)
    many = tuple(PlannerTransition(float(i), "attacker", f"a{i}", "timeout", "<b>x</b>") for i in range(30))
    panel.handle(state(history=many))
    panel.render()
    html = panel.content
    assert f"a{29}" in html and f"a{30 - SHOWN}" in html and f"a{29 - SHOWN}<" not in html
    assert "<b>x</b>" not in html and "&lt;b&gt;x&lt;/b&gt;" in html


def test_the_page_has_the_planner_monitor_and_asks_for_its_stream(server):
    ui = StationUI(server, "replay.mcap", command=None)
    assert PlannerState.TYPE in DEFAULT_STREAMS and PlannerState.TYPE in ui.message_types
    ui.handle(state(action="dribble"))
    ui.render()
    assert "dribble" in ui.planner.content
