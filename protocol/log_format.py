"""The log format (DESIGN.md, Wire and files): MCAP files of the wire's msgpack messages.

What a writer (protocol.log_writer) writes and a reader (protocol.log_reader) expects.
A log is an MCAP file (the `mcap` package) with profile "cerberus":

- one channel per message type: topic = the type name (also the stream name),
  message encoding "msgpack", no schema (the message registry is the schema);
- each MCAP message's data is exactly what the wire carries, `protocol.codec.encode(msg, seq, t)`,
  with `t` the wall clock (Unix s) when it was sent; numpy arrays, camera images
  included, are kept byte for byte (lossless);
- log time = the message's own `time` field (simulated s, as ns); a message without
  one (GameState) takes the time of the last message that had one. Log time never
  goes back: a clock that restarts (a restarted player) continues from where the log was;
- MCAP `sequence` = the camera frame the message belongs to (its `frame` field, or the
  last frame seen), so a reader finds a frame number without decoding messages;
- publish time = the wall clock of `t`;
- zstd chunks, closed when a writer's chunk size or age is reached (protocol.log_writer),
  and handed to the OS at once: a writer killed with SIGKILL loses at most the last second.

Files are named by the local time they were started (`2026-12-12T10-00-00.mcap`)
and never overwritten: a name that is taken gets a suffix (`...-1.mcap`).
"""

from __future__ import annotations

PROFILE = "cerberus"
ENCODING = "msgpack"
SUFFIX = ".mcap"
NS = 1_000_000_000  # ns per s: log and publish times are integer ns
MAX_FRAME_SEQUENCE = 2**32 - 1  # MCAP's sequence field (the frame number) is a uint32


class LogError(ValueError):
    """A log cannot be written or read at all; the text names the file and what is wrong."""
