"""The one exception type for anything malformed that crosses a boundary, and how its texts quote a peer.

What a peer sent may be as large as a frame (16 MB). A text that names it (an Error, a CommandResult, a
log line) quotes it with `quote`, a few dozen characters, and a whole text built from a peer's input is
cut with `clip`: so an answer is never as large as what provoked it, and a log line never carries megabytes.
"""

from __future__ import annotations

import reprlib

QUOTE_CHARS = 80  # characters of a peer's value quoted in a text
TEXT_CHARS = 1024  # characters of a text built from a peer's input (an Error's, a logged one)
CUT = "...(cut)"  # ends a value or text that was cut


class ProtocolError(ValueError):
    """A message, frame or packet is malformed; the text names what and where."""


class _Short(reprlib.Repr):
    """reprlib's size limits (a few items of a container, the ends of a long string), bytes cut like str."""

    def __init__(self) -> None:
        super().__init__()
        self.maxstring = self.maxother = QUOTE_CHARS
        self.maxlist = self.maxtuple = self.maxset = self.maxfrozenset = self.maxdict = 4
        self.maxlevel = 2

    # reprlib knows no bytes: it would repr all of them before cutting; str's way slices first.
    repr_bytes = reprlib.Repr.repr_str


_SHORT = _Short()


def quote(value: object) -> str:
    """`repr(value)` in at most QUOTE_CHARS characters, ending with CUT if it was cut: a peer's value in a text."""
    return clip(_SHORT.repr(value), QUOTE_CHARS)


def clip(text: str, limit: int = TEXT_CHARS) -> str:
    """`text` if it has at most `limit` characters, else its first `limit` and CUT."""
    return text if len(text) <= limit else text[:limit] + CUT
