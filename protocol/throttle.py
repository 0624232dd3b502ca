"""Which events of a kind get a log line: the 1st, 2nd, 4th, 8th... (player and station alike).

A flood (a hostile peer's malformed messages, a handler failing at 30 Hz) then shows in the log with
its count, without flooding it.
"""

from __future__ import annotations


def worth_logging(count: int) -> bool:
    """Whether the `count`-th event of a kind (counting from 1) gets a log line: when `count` is a power of two."""
    return count > 0 and count & (count - 1) == 0
