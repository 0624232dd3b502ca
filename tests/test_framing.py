"""Framing's sending and reading of large frames over real sockets: parts gathered by the kernel arrive whole
and in order however the sends are cut, and a reader asks for the rest of a frame in one read."""

from __future__ import annotations

import socket
import threading

import numpy as np

from protocol.framing import HEADER, RECV_BYTES, Connection, FrameReader, Outgoing, send_parts
from protocol.messages import SensorFrame


def test_parts_sent_through_a_small_buffer_arrive_whole_and_in_order() -> None:
    ours, theirs = socket.socketpair()
    ours.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 4096)  # many short sends: parts cut anywhere
    parts = [bytes([i]) * size for i, size in enumerate((1, 0, 70_000, 3, 250_000, 5))]
    got = bytearray()

    def read() -> None:
        while len(got) < sum(map(len, parts)):
            got.extend(theirs.recv(1000))  # slowly: the sender's buffer fills up

    reader = threading.Thread(target=read)
    reader.start()
    try:
        send_parts(ours, parts)
        reader.join(10)
    finally:
        ours.close()
        theirs.close()
    assert bytes(got) == b"".join(parts)


def test_more_parts_than_one_sendmsg_takes_all_go() -> None:
    ours, theirs = socket.socketpair()
    parts = [bytes([i % 256]) for i in range(3000)]
    try:
        send_parts(ours, parts)
        got = b""
        while len(got) < len(parts):
            got += theirs.recv(1 << 16)
    finally:
        ours.close()
        theirs.close()
    assert got == b"".join(parts)


def test_a_reader_knows_what_is_missing_of_the_frame_it_reads() -> None:
    reader = FrameReader(1000)
    assert reader.missing == HEADER.size
    assert reader.feed(HEADER.pack(600)[:2]) == [] and reader.missing == 2
    assert reader.feed(HEADER.pack(600)[2:] + b"x" * 100) == [] and reader.missing == 500
    assert reader.feed(b"x" * 500) == [b"x" * 600] and reader.missing == HEADER.size


def test_a_camera_frame_crosses_a_connection_whole() -> None:
    ours, theirs = socket.socketpair()
    sender, receiver = Connection(ours, 1 << 20), Connection(theirs, 1 << 20)
    image = np.arange(160 * 208 * 3, dtype=np.uint8).reshape(160, 208, 3)
    frames = [SensorFrame(float(i), i, image, np.zeros(18, np.float32), np.zeros(3, np.float32)) for i in range(3)]
    sending = threading.Thread(target=sender.send_all, args=([Outgoing.of(f, 1.0, 1 << 20) for f in frames],))
    sending.start()  # more than the socket buffers hold: sent while received
    try:
        got = [receiver.receive(30.0) for _ in frames]
        sending.join(30)
    finally:
        sender.close()
        receiver.close()
    assert [e.seq for e in got] == [0, 1, 2] and [e.message for e in got] == frames
    assert RECV_BYTES < image.nbytes  # the frame is larger than a read's least, as the test means
