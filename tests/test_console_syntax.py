"""The console's line syntax without a socket: lines into typed arguments and commands, results into lines."""

from __future__ import annotations

import pytest

from player.console_syntax import (
    ConsoleSyntaxError,
    bind_positional,
    help_lines,
    parameters_command,
    parse_line,
    parse_value,
    result_lines,
)
from protocol.messages import CommandResult


@pytest.mark.parametrize(
    "line, expected",
    [
        ("walk forward=0.2 left=-1 turn=3e-1", ("walk", [], {"forward": 0.2, "left": -1, "turn": 0.3})),
        ('say text="a b \\"c\\"" n=none ok=TRUE', ("say", [], {"text": 'a b "c"', "n": None, "ok": True})),
        ("set walk gait='trot' xs=[1,2]", ("set", ["walk"], {"gait": "trot", "xs": [1, 2]})),
        ("special_action kick_forward", ("special_action", ["kick_forward"], {})),
        ("   ", ("", [], {})),
    ],
)
def test_lines_parse_into_typed_arguments(line, expected):
    assert parse_line(line) == expected


@pytest.mark.parametrize("line", ["a=1", "walk x=1 2", "walk x=1 x=2", "walk xs=[1,", "'unclosed"])
def test_malformed_lines_are_refused(line):
    with pytest.raises(ConsoleSyntaxError):
        parse_line(line)


def test_values_are_typed_only_when_they_look_so():
    assert parse_value("12") == 12 and parse_value("-0.5") == -0.5 and parse_value(".5") == 0.5
    assert parse_value("False") is False and parse_value("null") is None
    assert parse_value("1.2.3") == "1.2.3" and parse_value("kick") == "kick"


def walk(forward: float = 0.0, turn: float = 0.0) -> str:
    """Walk at a speed."""
    return "walking"


COMMANDS = {"walk": walk, "get_walk_params": walk, "set_walk_params": walk}


def test_positional_values_fill_the_parameters_not_given_by_key_in_order():
    assert bind_positional(walk, "walk", [0.5], {}) == {"forward": 0.5}
    assert bind_positional(walk, "walk", [0.5], {"forward": 0.1}) == {"forward": 0.1, "turn": 0.5}
    with pytest.raises(ConsoleSyntaxError, match="walk takes forward, turn; got 3 positional"):
        bind_positional(walk, "walk", [1, 2, 3], {})


def test_get_and_set_name_a_module_s_params_commands():
    assert parameters_command("get", [], {}, COMMANDS) == ("", [], None)  # the modules are the answer
    assert parameters_command("get", ["walk"], {}, COMMANDS) == ("get_walk_params", [], "")
    assert parameters_command("get", ["walk", "fLocH"], {}, COMMANDS) == ("get_walk_params", [], "fLocH")
    assert parameters_command("set", ["walk"], {"fLocH": 0.02}, COMMANDS) == ("set_walk_params", [], None)
    with pytest.raises(ConsoleSyntaxError, match="module 'kick' has no parameters to get; these do: walk"):
        parameters_command("get", ["kick"], {}, COMMANDS)
    with pytest.raises(ConsoleSyntaxError, match="name the module first"):
        parameters_command("set", [], {"x": 1}, COMMANDS)


def test_a_result_prints_its_head_then_its_value_or_the_one_parameter_asked_for():
    params = {"values": {"fLocH": 0.02, "gait": "trot"}, "specs": {"fLocH": "m"}}
    status = result_lines(CommandResult(1, True, "frame 7", {"rtf": 1.0, "modes": ["a", 2]}), None)
    assert status == ["ok: frame 7", "  rtf: 1", "  modes:", "    a", "    2"]
    assert result_lines(CommandResult(2, True, "", params), "") == ["ok", "  fLocH: 0.02", "  gait: 'trot'"]
    assert result_lines(CommandResult(3, True, "", params), "gait") == ["ok: gait = 'trot'"]
    assert result_lines(CommandResult(4, True, "", params), "pStep")[0].startswith("error: no parameter 'pStep'")
    assert result_lines(CommandResult(5, False, "no such gait"), None) == ["error: no such gait"]


def test_help_lists_every_command_with_its_arguments_and_one_in_full():
    lines = help_lines({"walk": walk})
    assert "  walk [forward=0.0] [turn=0.0]  -  Walk at a speed." in lines
    assert any(line.startswith("  quit") for line in lines)  # the console's own commands too
    assert help_lines({"walk": walk}, "walk") == ["walk [forward=0.0] [turn=0.0]", "  Walk at a speed."]
    assert help_lines({"walk": walk}, "fly")[0].startswith("error: unknown command 'fly'")
