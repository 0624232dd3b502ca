"""The commands a station (or the console) can give the player, in one table.

Each command takes keyword arguments from Command.args and returns (text, value);
a wrong name or argument, or any exception in a handler, becomes a failed
CommandResult naming the problem, its text clipped (it may quote what the peer sent). The
Core's own commands are here; a subsystem adds its own with `CommandTable.add`
(e.g. the motion engine's walk commands), keeping each next to its module.
"""

from __future__ import annotations

import inspect
import logging
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from protocol.errors import clip, quote
from protocol.messages import Command, CommandResult, HeadRequest
from protocol.schema import to_plain

if TYPE_CHECKING:
    from player.core import Core

log = logging.getLogger("player.commands")


class CommandTable:
    """Name -> handler of every player command."""

    def __init__(self, core: Core) -> None:
        self.core = core
        self.handlers: dict[str, Callable[..., tuple[str, Any]]] = {
            "ping": self.ping,
            "status": self.status,
            "set_head": self.set_head,
            "head_scan": self.head_scan,
            "fault": self.fault,
        }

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

    # --- the commands ----------------------------------------------------------------

    def ping(self) -> tuple[str, Any]:
        """Answer at once (for latency checks)."""
        return "pong", None

    def status(self) -> tuple[str, Any]:
        """The loop's health as a map."""
        s = self.core.status()
        return f"frame {s.frame}, {s.crashes} crashes, {s.stations} stations", to_plain(s)

    def set_head(self, tilt: float = 0.0, pan: float = 0.0, nod: float = 0.0) -> tuple[str, Any]:
        """Hold the head at tilt/pan/nod (rad); stops the scan."""
        values = {"tilt": tilt, "pan": pan, "nod": nod}
        for key, v in values.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{key} must be a number of radians, got {v!r}")
        self.core.planner.head = HeadRequest(float(tilt), float(pan), float(nod), scan=False)
        return f"head at tilt {tilt:.2f}, pan {pan:.2f}, nod {nod:.2f} rad", None

    def head_scan(self, on: bool = True) -> tuple[str, Any]:
        """Sweep the head across the field (on) or hold it where it is (off)."""
        old = self.core.planner.head
        self.core.planner.head = HeadRequest(old.tilt, old.pan, old.nod, scan=bool(on))
        return ("scanning" if on else "scan off"), None

    def fault(self, module: str = "planner") -> tuple[str, Any]:
        """Make a stage of the frame (a module, or e.g. write, publish) raise once, to see crash reports travel."""
        self.core.inject_fault(module)
        return f"fault armed in {module}", None


def _failed(command: Command, text: str) -> CommandResult:
    """The failed result of `command`, its text clipped: an answer quoting a peer is never as long as what it sent."""
    return CommandResult(command.id, False, clip(text))
