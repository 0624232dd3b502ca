"""The player's line console over a real socket, on a running Core: the commands a user types, bad input, tokens."""

from __future__ import annotations

import logging
import socket
import threading
import time

import pytest

from player.__main__ import build_core
from player.commands import CommandTable
from player.console import MAX_LINE, Console
from player.dock import Dock
from player.outlets import Outlets
from protocol.messages import PLAYER_STREAMS, Command, CommandResult
from sim.body import SimBody
from sim.config import SimConfig
from tests.hostile import send_junk
from tests.waiting import wait_for


class Client:
    """A plain TCP client, as `nc` would be: send lines, read lines."""

    def __init__(self, port: int, rcvbuf: int | None = None) -> None:
        """`rcvbuf`: a receive buffer of that many bytes (a small window, as a client that reads slowly has)."""
        self.sock = socket.socket()
        if rcvbuf is not None:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)  # before connecting: it sets the window
        self.sock.settimeout(10)
        self.sock.connect(("127.0.0.1", port))
        self.buffer = b""
        self.lines: list[str] = []
        self.cursor = 0  # lines before it were returned already

    def send(self, line: str | bytes) -> None:
        self.sock.sendall(line if isinstance(line, bytes) else line.encode() + b"\n")

    def read_until(self, predicate, timeout: float = 15.0) -> list[str]:
        """Lines from the last one returned until one satisfies `predicate` (that one last)."""
        deadline = time.monotonic() + timeout
        while True:
            for k in range(self.cursor, len(self.lines)):
                if predicate(self.lines[k]):
                    out, self.cursor = self.lines[self.cursor : k + 1], k + 1
                    return out
            if time.monotonic() > deadline:
                break
            self.sock.settimeout(max(0.05, deadline - time.monotonic()))
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            if not data:
                break
            self.buffer += data
            *done, self.buffer = self.buffer.split(b"\r\n")
            self.lines += [d.decode() for d in done]
        raise AssertionError(f"no matching line within {timeout} s; got {self.lines[-10:]}")

    def ask(self, line: str) -> list[str]:
        """Send a command and read up to its answer (a line starting ok or error)."""
        self.send(line)
        return self.read_until(lambda s: s.startswith(("ok", "error", "commands", "bye")))

    def closed(self, timeout: float = 5.0) -> bool:
        self.sock.settimeout(timeout)
        try:
            while self.sock.recv(65536):
                pass
        except (TimeoutError, OSError):
            return False
        return True

    def close(self) -> None:
        self.sock.close()


class RunningPlayer:
    """Core + SimBody (no camera) + Dock + Console, the Core stepping in a thread; the console's log handler on."""

    def __init__(self, token: str | None = None) -> None:
        self.body = SimBody(SimConfig(seed=2, camera=False))
        self.core = build_core(self.body)
        self.console = Console(self.core.commands, port=0, token=token, name="player 1-2")
        self.console.register(self.core.commands)
        self.dock = Dock(name="p", team=1, number=2, streams=PLAYER_STREAMS, commands=self.core.commands.names, port=0)
        self.core.dock = Outlets(self.dock, sources=[self.console])
        self.handler = self.console.log_handler(lambda: self.core.frame.time if self.core.frame else 0.0)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.core.run, args=(self.stop.is_set,), daemon=True)

    def __enter__(self) -> RunningPlayer:
        self.dock.start()
        self.console.start()
        logging.getLogger().addHandler(self.handler)
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        logging.getLogger().removeHandler(self.handler)
        self.stop.set()
        self.thread.join(10)
        self.console.stop()
        self.dock.stop()
        self.body.close()


@pytest.fixture(scope="module")
def player():
    with RunningPlayer() as p:
        yield p


@pytest.fixture
def client(player):
    c = Client(player.console.port)
    c.read_until(lambda s: s.startswith("cerberus console"))
    yield c
    c.close()


def test_help_lists_every_command_with_its_arguments(player, client):
    client.send("help")
    lines = client.read_until(lambda s: s.startswith("  quit"))
    text = "\n".join(lines)
    for name in ("status", "walk [forward=0.0] [left=0.0] [turn=0.0]", "special_action", "fault", "get [MODULE", "log"):
        assert name in text, name
    client.send("help walk")
    client.read_until(lambda s: s.startswith("walk [forward=0.0] [left=0.0] [turn=0.0]"))


def test_status_answers_with_the_loops_health(player, client):
    lines = client.ask("status")
    assert lines[0].startswith("ok: frame ")
    client.read_until(lambda s: s.startswith("  camera_fps:"))


def test_get_and_set_module_parameters_with_typed_values(player, client):
    assert client.ask("get")[-1] == "ok: modules with parameters: walk"
    client.send("get walk")
    client.read_until(lambda s: s.strip().startswith("pStep:"))
    assert client.ask("set walk pStep=48 fLocH=0.021")[-1].startswith("ok: walk parameters: pStep=48, fLocH=0.021")
    assert client.ask("get walk pStep")[-1] == "ok: pStep = 48"
    assert player.core.motion.params.pStep == 48
    refused = client.ask("set walk pStep=3")[-1]
    assert refused.startswith("error:") and "pStep" in refused  # out of range, named
    assert player.core.motion.params.pStep == 48, "a refused value changes nothing"
    assert "no parameter 'bogus'" in client.ask("get walk bogus")[-1]
    assert "has no parameters" in client.ask("get vision")[-1]


def test_walk_and_special_action_go_through_the_command_table(player, client):
    assert client.ask("walk forward=0.1 turn=0.2")[-1].startswith("ok")
    assert client.ask("special_action stand")[-1].startswith("ok")  # positional: the command's first argument
    no = client.ask("special_action backflip")[-1]
    assert no.startswith("error") and "backflip" in no and "kick_forward" in no
    assert client.ask("release_motion")[-1].startswith("ok")


def test_unknown_commands_and_malformed_lines_get_a_clear_message_and_the_session_goes_on(player, client):
    assert client.ask("fly to=moon")[-1] == "error: unknown command 'fly'; type help for the commands"
    assert "unclosed quote" in client.ask('walk forward="0.1')[-1]
    assert "takes forward, left, turn" in client.ask("walk 1 2 3 4")[-1]
    assert "forward must be a finite number" in client.ask("walk forward=fast")[-1]
    client.send(b"\xff\xfd\x18\xff\xfb\x1f")  # telnet negotiation: ignored
    client.send(b"\x00\x01\xfe\xfa garbage \x80\x81\n")
    assert client.read_until(lambda s: s.startswith("error"))[-1].startswith("error: unknown command")
    assert client.ask("ping")[-1] == "ok: pong"
    frame = player.core.frame.frame
    time.sleep(0.3)
    assert player.core.frame.frame > frame, "the Core never noticed"


def test_the_log_streams_to_the_session_until_switched_off(player, client):
    client.ask("fault planner")
    client.read_until(lambda s: "ERROR player.core: module planner raised ModuleFault" in s)
    assert client.ask("log off")[-1] == "ok: log lines off"
    client.ask("fault planner")
    client.ask("ping")
    assert not any("module planner raised" in s for s in client.lines[-3:])
    assert client.ask("log loud")[-1].startswith("error: log takes on, off")


@pytest.mark.parametrize("junk_mb", [0, 16], ids=["a 10 kB line", "16 MB without a newline"])
def test_a_line_too_long_closes_the_session_saying_why(player, junk_mb):
    c = Client(player.console.port)
    try:
        c.read_until(lambda s: s.startswith("cerberus console"))
        if junk_mb:
            assert send_junk(c.sock.sendall, junk_mb) < junk_mb, "the console read it all"
        else:
            c.send(b"x" * 10_000 + b"\n")
        why = c.read_until(lambda s: s.startswith("error"))[-1]
        assert why == f"error: a line of more than {MAX_LINE} bytes; closing the session"
        assert c.closed()
    finally:
        c.close()
    fresh = Client(player.console.port)  # the console itself goes on
    assert fresh.ask("ping")[-1] == "ok: pong"
    fresh.close()


@pytest.fixture
def coreless_console():
    """A console whose Core is the test: it takes the commands (ping, status) and answers them (or not) itself."""
    table = CommandTable()
    table.add("status", lambda: ("never run: the test answers", None))
    console = Console(table, port=0, command_timeout=0.3).start()
    yield console
    console.stop()


def test_a_late_answer_is_not_taken_for_the_next_commands(coreless_console):
    c = Client(coreless_console.port)
    c.read_until(lambda s: s.startswith("cerberus console"))
    assert c.ask("ping")[-1].startswith("error: no answer within 0.3 s")
    c.send("status")
    wait_for(lambda: len(coreless_console._server.inbox) == 2)
    (first_session, first), (session, second) = coreless_console.take_commands()
    assert (first.name, second.name) == ("ping", "status")
    coreless_console.reply(first_session, CommandResult(first.id, True, "late pong"))
    coreless_console.reply(session, CommandResult(second.id, True, "frame 7"))
    assert c.read_until(lambda s: s.startswith(("ok", "error")))[-1] == "ok: frame 7"
    assert "ok: late pong" not in c.lines
    c.close()


def test_commands_beyond_the_inbox_are_answered_busy_and_counted():
    console = Console(CommandTable(), port=0, command_timeout=0.001).start()
    dock = Dock(name="p", team=1, number=2, streams=(), commands=(), port=0)
    try:
        c = Client(console.port)
        c.read_until(lambda s: s.startswith("cerberus console"))
        c.send("ping\n" * 256)  # nobody takes them: they fill the inbox, each timing out
        for _ in range(256):
            c.read_until(lambda s: s.startswith("error: no answer"))
        assert len(console._server.inbox) == 256
        busy = c.ask("ping")[-1]
        assert busy.startswith("error: busy: 256 commands already wait"), busy
        assert console.refused == 1
        assert Outlets(dock, sources=[console]).refused == 1, "PlayerStatus counts the console's refusals too"
        c.close()
    finally:
        console.stop()


def test_quit_closes_the_session(player, client):
    assert client.ask("quit")[-1] == "bye"
    assert client.closed()


def test_a_console_with_a_token_lets_in_only_with_it_or_a_ticket_from_the_dock():
    with pytest.raises(ValueError, match="needs --token"):
        Console(None, host="0.0.0.0", port=0)  # type: ignore[arg-type]
    with RunningPlayer(token="s3cret") as p:
        c = Client(p.console.port)
        c.read_until(lambda s: s.startswith("token required"))
        assert c.ask("status")[-1].startswith("error: token required first")
        assert c.ask("token s3cret")[-1] == "ok: let in"
        assert c.ask("status")[-1].startswith("ok: frame")
        c.close()
        bad = Client(p.console.port)
        assert bad.ask("token guess")[-1] == "error: wrong token; bye"
        assert bad.closed()
        ticket = p.core.commands.execute(Command(1, "console")).value["ticket"]  # what a station gets via the dock
        t = Client(p.console.port)
        assert t.ask(f"token {ticket}")[-1] == "ok: let in"
        t.close()
        again = Client(p.console.port)
        assert again.ask(f"token {ticket}")[-1] == "error: wrong token; bye", "a ticket is good once"


@pytest.mark.parametrize("chatty", [False, True], ids=["silent", "sending lines without the token"])
def test_a_session_that_never_gives_the_token_is_closed_at_the_deadline(chatty):
    console = Console(CommandTable(), port=0, token="s3cret", auth_timeout=0.5).start()
    try:
        c = Client(console.port)
        c.read_until(lambda s: s.startswith("token required"))
        started = time.monotonic()
        if chatty:
            for _ in range(10):  # one line every 0.1 s: each read comes well within any per-read timeout
                c.send("status")
                time.sleep(0.1)
        assert c.read_until(lambda s: s.startswith("error: no token"), 3.0)[-1] == "error: no token within 0.5 s; bye"
        assert c.closed() and time.monotonic() - started < 2.0
        c.close()
        wait_for(lambda: console._server.connections == 0, what="its place is free")
    finally:
        console.stop()


def test_without_a_token_an_idle_session_is_not_cut_off(coreless_console):
    coreless_console.auth_timeout = 0.2  # would it apply, the session would be gone after the sleep
    c = Client(coreless_console.port)
    c.read_until(lambda s: s.startswith("cerberus console"))
    time.sleep(0.5)
    assert c.ask("log off")[-1] == "ok: log lines off"
    c.close()


def test_the_last_line_reaches_a_client_whose_window_is_full(coreless_console):
    c = Client(coreless_console.port, rcvbuf=4096)
    c.read_until(lambda s: s.startswith("cerberus console"))
    (session,) = coreless_console._server.peers()
    session.sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)  # the console's kernel takes it all
    c.send("help\n" * 20)  # some 20 kB of answers the client does not read yet
    c.send(b"x" * (MAX_LINE + 1000))
    wait_for(lambda: not session.alive, what="the console closes the session")
    c.send(b"y" * 32768)  # what the client still sends: unread, it would make the close a reset
    time.sleep(0.2)
    assert c.read_until(lambda s: s.startswith("error: a line"))[-1].endswith("closing the session")
    assert c.closed()
    c.close()
