"""The officials' link to the world (a match's, a challenge's): its truth, every frame, over its station port."""

from __future__ import annotations

from collections.abc import Callable

from protocol.body_link import WorldStatus
from protocol.messages import WorldTruth
from station.link import PlayerLink
from station.player_process import LOOPBACK

TRUTH_RATE = 1000.0  # Hz asked of the world's truth stream: every frame
STATUS_RATE = 2.0  # Hz asked of the world's status (it sends about 1 Hz): every one
WORLD_LINK_TIMEOUT = 30.0  # s the world's station link may take to answer


def world_truth_link(
    station_port: int,
    on_truth: Callable[[object], None],
    who: str,
    on_status: Callable[[object], None] | None = None,
) -> PlayerLink:
    """A started link to the world's station port on LOOPBACK handing every WorldTruth to `on_truth` (and every
    WorldStatus to `on_status`, if given); the caller stops it. A world that does not answer within
    WORLD_LINK_TIMEOUT: the link is stopped and a RuntimeError names `who` (match, challenge) and the port."""
    streams = {WorldTruth.TYPE: TRUTH_RATE} | ({WorldStatus.TYPE: STATUS_RATE} if on_status is not None else {})
    link = PlayerLink(LOOPBACK, station_port, streams=streams)
    link.add_handler(WorldTruth.TYPE, on_truth)
    if on_status is not None:
        link.add_handler(WorldStatus.TYPE, on_status)
    link.start()
    if not link.wait_connected(WORLD_LINK_TIMEOUT):
        link.stop()
        raise RuntimeError(f"{who}: the world's station link at {LOOPBACK}:{station_port} did not answer")
    return link
