"""The handshake of protocol.framing.Connection over real sockets: a socketpair and loopback TCP."""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from protocol.codec import encode
from protocol.errors import ProtocolError
from protocol.framing import HEADER, Connection, ConnectionClosed, frame
from protocol.messages import Error, Hello, Pose2D, Welcome
from protocol.schema import PROTOCOL_VERSION

TIMEOUT = 5.0
WELCOME = Welcome(PROTOCOL_VERSION, "player 1-2", 1, 2, ("odometry",), ("stand",))


@pytest.fixture
def pair() -> Iterator[tuple[Connection, Connection]]:
    """(client, server) connections over a socketpair."""
    a, b = socket.socketpair()
    client, server = Connection(a), Connection(b)
    yield client, server
    client.close()
    server.close()


@pytest.fixture
def tcp_pair() -> Iterator[tuple[Connection, Connection]]:
    """(client, server) connections over loopback TCP."""
    with socket.create_server(("127.0.0.1", 0)) as listener:
        client = Connection.connect("127.0.0.1", listener.getsockname()[1], timeout=TIMEOUT)
        accepted, _ = listener.accept()
    server = Connection(accepted)
    yield client, server
    client.close()
    server.close()


def in_thread(fn: Callable[[], Any]) -> Callable[[], Any]:
    """Run `fn` in a thread now; the returned function joins it and returns its result (or raises its error)."""
    box: dict[str, Any] = {}

    def run() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # handed to the caller
            box["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()

    def result() -> Any:
        thread.join(TIMEOUT)
        assert not thread.is_alive(), "the other side of the handshake hung"
        if "error" in box:
            raise box["error"]
        return box["value"]

    return result


def serve(server: Connection, token: str | None) -> Hello:
    """A minimal server: check the Hello, answer Welcome."""
    hello = server.server_handshake(token, timeout=TIMEOUT)
    server.send(WELCOME)
    return hello


@pytest.mark.parametrize("link", ["pair", "tcp_pair"])
def test_good_handshake(link: str, request: pytest.FixtureRequest) -> None:
    client, server = request.getfixturevalue(link)
    served = in_thread(lambda: serve(server, "s3cret"))
    reply = client.client_handshake("station", "laptop", token="s3cret", timeout=TIMEOUT)
    hello = served()
    assert hello == Hello(PROTOCOL_VERSION, "station", "laptop", "s3cret")
    assert reply == WELCOME
    # The link carries messages both ways afterwards, with increasing sequence numbers.
    client.send(Pose2D(1.0, 2.0, 3.0), t=4.5)
    env = server.receive(TIMEOUT)
    assert env.message == Pose2D(1.0, 2.0, 3.0) and env.seq == 1 and env.t == 4.5


def test_no_token_needed_on_loopback(pair: tuple[Connection, Connection]) -> None:
    client, server = pair
    served = in_thread(lambda: serve(server, None))
    assert client.client_handshake("station", timeout=TIMEOUT) == WELCOME
    assert served().token is None


@pytest.mark.parametrize(
    "hello, token, code",
    [
        (Hello(PROTOCOL_VERSION + 1, "station"), None, "version"),
        (Hello(PROTOCOL_VERSION - 1, "station", token="s3cret"), "s3cret", "version"),
        (Hello(PROTOCOL_VERSION, "station", token="guess"), "s3cret", "token"),
        (Hello(PROTOCOL_VERSION, "station", token="s3cret "), "s3cret", "token"),
        (Hello(PROTOCOL_VERSION, "station", token="s3crët"), "s3cret", "token"),
        (Hello(PROTOCOL_VERSION, "station"), "s3cret", "token"),
        (Pose2D(0.0, 0.0, 0.0), None, "handshake"),
    ],
)
def test_refused_handshake_gets_an_error_reply(
    pair: tuple[Connection, Connection], hello: Any, token: str | None, code: str
) -> None:
    client, server = pair
    served = in_thread(lambda: server.server_handshake(token, timeout=TIMEOUT))
    client.send(hello)
    with pytest.raises(ProtocolError, match="handshake"):
        served()
    reply = client.receive(TIMEOUT).message
    assert isinstance(reply, Error) and reply.code == code and reply.text


def test_client_sees_refusal_as_protocol_error(tcp_pair: tuple[Connection, Connection]) -> None:
    client, server = tcp_pair
    served = in_thread(lambda: server.server_handshake("s3cret", timeout=TIMEOUT))
    with pytest.raises(ProtocolError, match="handshake refused: token"):
        client.client_handshake("station", token="wrong", timeout=TIMEOUT)
    with pytest.raises(ProtocolError):
        served()


@pytest.mark.parametrize(
    "raw, text, code",
    [
        (frame(b"\xc1junk"), "msgpack", "malformed"),
        (frame(encode(Hello(PROTOCOL_VERSION, "station"))[:-1]), "msgpack", "malformed"),
        (HEADER.pack(1 << 30), "maximum", "framing"),
    ],
)
def test_malformed_first_frame_gets_an_error_reply(
    pair: tuple[Connection, Connection], raw: bytes, text: str, code: str
) -> None:
    client, server = pair
    served = in_thread(lambda: server.server_handshake(None, timeout=TIMEOUT))
    client.send_raw(raw)
    with pytest.raises(ProtocolError, match=text):
        served()
    reply = client.receive(TIMEOUT).message
    assert isinstance(reply, Error) and reply.code == code and text in reply.text


def test_receive_limits(pair: tuple[Connection, Connection]) -> None:
    client, server = pair
    with pytest.raises(TimeoutError):
        server.receive(0.05)
    client.close()
    with pytest.raises(ConnectionClosed):
        server.receive(TIMEOUT)


def test_oversized_frame_on_a_small_link(pair: tuple[Connection, Connection]) -> None:
    a, b = pair
    small = Connection(b.sock, max_frame=64)
    a.send(Error("big", "x" * 100))
    with pytest.raises(ProtocolError, match="maximum is 64"):
        small.receive(TIMEOUT)
    with pytest.raises(ProtocolError):
        Connection(a.sock, max_frame=64).send(Error("big", "x" * 100))


def test_sequence_numbers_go_on_the_wire_in_order_whatever_the_threads(
    tcp_pair: tuple[Connection, Connection],
) -> None:
    client, server = tcp_pair
    threads, each = 4, 500
    start = threading.Barrier(threads)

    def sender(k: int) -> None:
        start.wait()
        for i in range(each):
            client.send(Pose2D(float(k), float(i), 0.0))

    senders = [threading.Thread(target=sender, args=(k,), daemon=True) for k in range(threads)]
    for t in senders:
        t.start()
    seqs = [server.receive(TIMEOUT).seq for _ in range(threads * each)]
    for t in senders:
        t.join(TIMEOUT)
    assert seqs == list(range(threads * each)), "one seq per message, counting up in the order they were sent"
