"""The console's line syntax: a typed line into a command's call, a command's result into lines of text.

A line is a command name and its arguments, `key=value` (or positional, in the command's
order); values are typed: `12` int, `0.5` float, `true`/`false`, `none`, `[1,2]` a list,
`"a b"` or `'a b'` text, anything else text.

`get M` and `set M ...` are the commands `get_M_params` and `set_M_params` a module
registers (the motion engine's `get_walk_params`, for instance): a module gets console
get/set by naming its commands so.

Nothing here knows of sockets or sessions (player.console does); the station's offline
tab reads its parameter lines with `parse_line` too.
"""

from __future__ import annotations

import inspect
import json
import re
from collections.abc import Callable, Collection, Mapping
from typing import Any

from protocol.messages import CommandResult

BUILTINS = {
    "help": "help [COMMAND]: the commands, or one command's arguments",
    "get": "get [MODULE [KEY]]: a module's parameters (its get_MODULE_params command); no MODULE: which have some",
    "set": "set MODULE key=value ...: change a module's parameters (its set_MODULE_params command)",
    "log": "log on|off|DEBUG|INFO|WARNING|ERROR: this session's log lines (on: INFO)",
    "quit": "quit: close this session (also: exit)",
}
_TOKEN = re.compile(
    r"""\s*(?:(?P<key>[A-Za-z_][A-Za-z0-9_.]*)=)?(?:"(?P<dq>(?:[^"\\]|\\.)*)"|'(?P<sq>[^']*)'|(?P<bare>[^\s"']+))"""
)
_PARAMS = re.compile(r"(get|set)_(?P<module>\w+)_params")
_INT = re.compile(r"[+-]?\d+")
_FLOAT = re.compile(r"[+-]?(\d+\.\d*|\.\d+|\d+)([eE][+-]?\d+)?")


class ConsoleSyntaxError(ValueError):
    """A console line cannot be parsed; the text says where."""


# --- from a line to a command ------------------------------------------------------------


def parse_value(text: str) -> Any:
    """A typed value from an unquoted token: int, float, bool, None, JSON list or map, else the text itself."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    if _INT.fullmatch(text):
        return int(text)
    if _FLOAT.fullmatch(text):
        return float(text)
    if text[:1] in "[{":
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConsoleSyntaxError(f"{text!r} is not a valid list or map: {exc.msg}") from None
    return text


def parse_line(line: str) -> tuple[str, list[Any], dict[str, Any]]:
    """(command name, positional values, keyword values) of a console line; ConsoleSyntaxError if malformed."""
    pos, tokens = 0, []
    line = line.rstrip()
    while pos < len(line):
        found = _TOKEN.match(line, pos)
        if found is None or found.end() == pos:
            raise ConsoleSyntaxError(f"cannot read column {pos + 1}: {line[pos:pos + 20]!r} (unclosed quote?)")
        if found["dq"] is not None:
            value: Any = re.sub(r"\\(.)", r"\1", found["dq"])
        elif found["sq"] is not None:
            value = found["sq"]
        else:
            value = parse_value(found["bare"])
        tokens.append((found["key"], value))
        pos = found.end()
        while pos < len(line) and line[pos].isspace():
            pos += 1
    if not tokens:
        return "", [], {}
    key, name = tokens[0]
    if key is not None or not isinstance(name, str):
        raise ConsoleSyntaxError("a line starts with a command name")
    args: list[Any] = []
    kwargs: dict[str, Any] = {}
    for key, value in tokens[1:]:
        if key is None:
            if kwargs:
                raise ConsoleSyntaxError(f"positional value {value!r} after key=value arguments")
            args.append(value)
        elif key in kwargs:
            raise ConsoleSyntaxError(f"{key} is given twice")
        else:
            kwargs[key] = value
    return name, args, kwargs


def bind_positional(handler: Callable[..., Any], name: str, args: list[Any], kwargs: dict[str, Any]) -> dict[str, Any]:
    """Keyword arguments for `handler` from positional and keyword values (positional in its parameter order)."""
    if not args:
        return kwargs
    params = [
        p.name
        for p in inspect.signature(handler).parameters.values()
        if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    ]
    free = [p for p in params if p not in kwargs]
    if len(args) > len(free):
        raise ConsoleSyntaxError(f"{name} takes {', '.join(params) or 'no arguments'}; got {len(args)} positional")
    return {**dict(zip(free, args)), **kwargs}


def parameter_modules(commands: Collection[str]) -> list[str]:
    """Modules whose parameters `get` reads, among the command names `commands` (they have get_MODULE_params)."""
    found = (_PARAMS.fullmatch(name) for name in commands)
    return sorted({m["module"] for m in found if m and m[1] == "get"})


def parameters_command(
    verb: str, args: list[Any], kwargs: dict[str, Any], commands: Collection[str]
) -> tuple[str, list[Any], Any]:
    """`get M [KEY]` / `set M k=v` as (command name, positional values, key to show), among the command names
    `commands`; a plain `get` is ("", [], None): the modules with parameters are the answer."""
    if not args:
        if verb == "set" or kwargs:
            modules = ", ".join(parameter_modules(commands)) or "none"
            raise ConsoleSyntaxError(f"{verb} MODULE ...: name the module first ({modules})")
        return "", [], None
    module, rest = str(args[0]), args[1:]
    command = f"{verb}_{module}_params"
    if command not in commands:
        modules = ", ".join(parameter_modules(commands)) or "none"
        raise ConsoleSyntaxError(f"module {module!r} has no parameters to {verb}; these do: {modules}")
    if verb == "get":
        if len(rest) > 1 or kwargs:
            raise ConsoleSyntaxError("get MODULE [KEY]")
        return command, [], (str(rest[0]) if rest else "")
    if rest:
        raise ConsoleSyntaxError(f"set {module}: give key=value pairs")
    return command, [], None


# --- from a result to lines --------------------------------------------------------------


def result_lines(result: CommandResult, key: str | None) -> list[str]:
    """A command's result as the lines a session prints: "ok: ..." or "error: ...", then its value.

    `key` is what the line asked to see: None the whole value, "" a `get MODULE`'s values (not their
    specs), else one parameter of it (`get MODULE KEY`).
    """
    head = f"{'ok' if result.ok else 'error'}: {result.text}" if result.text else ("ok" if result.ok else "error")
    value = result.value
    if key == "" and result.ok and isinstance(value, dict) and isinstance(value.get("values"), dict):
        value = value["values"]  # `get MODULE`: the values, not their specs
    elif key and result.ok:
        value = _pick(value, key)
        if value is _MISSING:
            head, value = f"error: no parameter {key!r}; type get and the module name for the list", None
        else:
            head, value = f"ok: {key} = {value!r}", None
    return [head, *format_value(value)]


def format_value(value: Any, indent: str = "  ") -> list[str]:
    """A command's value as text lines (maps one key a line, lists one item a line)."""
    if value is None:
        return []
    if isinstance(value, dict):
        lines = []
        for key, item in value.items():
            if isinstance(item, (dict, list)) and item:
                lines.append(f"{indent}{key}:")
                lines += format_value(item, indent + "  ")
            else:
                lines.append(f"{indent}{key}: {_short(item)}")
        return lines
    if isinstance(value, list):
        return [f"{indent}{item if isinstance(item, str) else _short(item)}" for item in value]
    return [f"{indent}{line}" for line in str(value).splitlines()]


def help_lines(handlers: Mapping[str, Callable[..., Any]], command: Any = None) -> list[str]:
    """`help`: every command with its arguments and the first line of its doc, or one command (`help NAME`)."""
    if command:
        if command in BUILTINS:
            return [BUILTINS[command]]
        handler = handlers.get(command)
        if handler is None:
            return [f"error: unknown command {command!r}; type help for the commands"]
        doc = (inspect.getdoc(handler) or "").strip()
        return [f"{command}{_signature(handler)}", *(f"  {line}" for line in doc.splitlines())]
    lines = ["commands (arguments as key=value, or positional in this order):"]
    for name, handler in handlers.items():
        doc = (inspect.getdoc(handler) or "").strip().splitlines()
        lines.append(f"  {name}{_signature(handler)}  -  {doc[0] if doc else ''}")
    lines += [f"  {text}" for text in BUILTINS.values()]
    return lines


def _short(item: Any) -> str:
    """A value for people: text quoted, floats to 6 significant digits."""
    if isinstance(item, str):
        return repr(item)
    if isinstance(item, float):
        return f"{item:.6g}"
    return str(item)


_MISSING = object()


def _pick(value: Any, key: str) -> Any:
    """`value[key]`, looking one level down into a "values" map (get_walk_params returns values with specs)."""
    if isinstance(value, dict):
        if key in value:
            return value[key]
        inner = value.get("values")
        if isinstance(inner, dict) and key in inner:
            return inner[key]
    return _MISSING


def _signature(handler: Callable[..., Any]) -> str:
    parts = []
    for p in inspect.signature(handler).parameters.values():
        if p.kind is p.VAR_KEYWORD:
            parts.append("key=value ...")
        elif p.default is p.empty:
            parts.append(p.name)
        else:
            parts.append(f"[{p.name}={p.default!r}]")
    return (" " + " ".join(parts)) if parts else ""
