"""The commands a station (or the console) can give a program (the player, the world), in one table.

Each command takes keyword arguments from Command.args and returns (text, value);
a wrong name or argument, or any exception in a handler, becomes a failed
CommandResult naming the problem, its text clipped (it may quote what the peer sent). The
table knows no Core: it answers `ping` itself, and every other command is added with
`CommandTable.add` next to what it works on (the Core's own in player/core.py, the motion
engine's walk commands in player/motion/commands.py, the world's in sim/server.py, ...).
"""

from __future__ import annotations

import inspect
import logging
from collections.abc import Callable
from typing import Any

from protocol.errors import clip, quote
from protocol.messages import Command, CommandResult

log = logging.getLogger("protocol.command_table")


class CommandTable:
    """Name -> handler of every command of a program."""

    def __init__(self) -> None:
        self.handlers: dict[str, Callable[..., tuple[str, Any]]] = {"ping": self.ping}

    def add(self, name: str, handler: Callable[..., tuple[str, Any]]) -> None:
        """Register a command; its keyword arguments are the command's args."""
        if name in self.handlers:
            raise ValueError(f"command {name!r} is registered twice")
        self.handlers[name] = handler

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.handlers)

    def execute(self, command: Command) -> CommandResult:
        """Run one command; never raises: a handler's exception becomes a failed result naming it."""
        handler = self.handlers.get(command.name)
        if handler is None:
            return _failed(command, f"unknown command {quote(command.name)}; try: {', '.join(self.names)}")
        try:
            inspect.signature(handler).bind(**command.args)
        except TypeError as exc:  # names an argument the peer gave, however long
            return _failed(command, f"{command.name}: {exc}")
        try:
            text, value = handler(**command.args)
        except (ValueError, TypeError) as exc:  # a wrong argument: the handler's text says which (and may quote it)
            return _failed(command, f"{command.name}: {exc}")
        except Exception as exc:  # a handler's bug must not reach the Core's loop
            log.exception("command %s raised", command.name)
            return _failed(command, f"{command.name} failed: {type(exc).__name__}: {exc}")
        return CommandResult(command.id, True, text, value)

    def ping(self) -> tuple[str, Any]:
        """Answer at once (for latency checks)."""
        return "pong", None


def _failed(command: Command, text: str) -> CommandResult:
    """The failed result of `command`, its text clipped: an answer quoting a peer is never as long as what it sent."""
    return CommandResult(command.id, False, clip(text))
