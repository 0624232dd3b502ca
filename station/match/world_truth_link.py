"""The officials' link to the world (a match's, a challenge's): its truth, every frame, over its station port."""

from __future__ import annotations

from collections.abc import Callable

from protocol.messages import WorldTruth
from station.link import PlayerLink
from station.player_process import LOOPBACK

TRUTH_RATE = 1000.0  # Hz asked of the world's truth stream: every frame
WORLD_LINK_TIMEOUT = 30.0  # s the world's station link may take to answer


def world_truth_link(station_port: int, on_truth: Callable[[object], None], who: str) -> PlayerLink:
    """A started link to the world's station port on LOOPBACK handing every WorldTruth to `on_truth`; the caller
    stops it. A world that does not answer within WORLD_LINK_TIMEOUT: the link is stopped and a RuntimeError
    names `who` (match, challenge) and the port."""
    link = PlayerLink(LOOPBACK, station_port, streams={WorldTruth.TYPE: TRUTH_RATE})
    link.add_handler(WorldTruth.TYPE, on_truth)
    link.start()
    if not link.wait_connected(WORLD_LINK_TIMEOUT):
        link.stop()
        raise RuntimeError(f"{who}: the world's station link at {LOOPBACK}:{station_port} did not answer")
    return link
