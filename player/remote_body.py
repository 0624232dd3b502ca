"""RemoteBody: a robot of a shared world (`cerberus-sim`) as a player Body, over the body link.

`read()` waits for the world's next BodyFrame and returns its SensorFrame; `write()` answers it with
BodyTargets (protocol/body_link.py). The world steps in lockstep with its players, so to the Core this
is a SimBody in another process. One write per frame read: the world sends the next frame once the last
is answered and keeps only the latest answer of a frame (the Core writes once a frame, all its motion
frames at once); a second write in the same frame replaces the first. With the world's `--percepts model`
each frame also carries the sensor model's percepts instead of an image: `percepts` hands them to the Core
(the PerceptSource of player/body.py, the path `--sim-percepts` takes).

A lost link (the network dropped, the world closed it) is reconnected with backoff, the robot claimed
again; meanwhile `read()` waits, the Core with it, and the world holds the robot (it stands or goes
limp, as the world's `--on-disconnect` says). `on_reconnect` is called once the robot is the player's
again (the composition root resyncs the motion engine from the measured joints there).

A world that restarted meanwhile (its Claimed says a frame or a time not after the last frame read) is
not driven on: simulated time went back, and the player's time-keyed state (packet ageing, the fall
timer, the recorder's timestamps, the odometry history) assumes it never does. `read()` raises
WorldRestarted, and the player exits (its supervisor, the match runner, starts it anew).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from urllib.parse import urlsplit

from protocol.body_link import BUSY_ERRORS, MAX_FRAME, BodyFrame, BodyTargets, Claimed, ClaimRefused, claim_robot
from protocol.errors import ProtocolError, clip
from protocol.framing import Connection, ConnectionClosed
from protocol.messages import Error, JointTargets, LinePercepts, Percepts, SensorFrame

log = logging.getLogger("player.remote_body")

POLL_S = 0.25  # s between two looks at should_stop while waiting for the world
BACKOFF_S = (0.1, 2.0)  # s, the first and the longest wait between two attempts to reach the world
CONNECT_TIMEOUT = 10.0  # s the first claim may take (the world may be starting), refusals aside
SCHEME = "tcp"


def parse_body_address(url: str) -> tuple[str, int]:
    """(host, port) of a body link address `tcp://HOST:PORT`; ValueError naming what is wrong."""
    parts = urlsplit(url)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme != SCHEME or not parts.hostname or port is None or parts.path not in ("", "/"):
        raise ValueError(f"--body {url!r}: expected {SCHEME}://HOST:PORT, e.g. tcp://127.0.0.1:55000")
    return parts.hostname, port


class BodyStopped(ConnectionError):
    """`read()` gave up waiting for the world because the player is stopping (`should_stop`)."""


class WorldRestarted(ConnectionError):
    """The world claimed again is not the one the player drove: its frames and time started anew."""


class RemoteBody:
    """A robot of a shared world, driven over the body link; implements player.body.Body structurally."""

    def __init__(
        self,
        host: str,
        port: int,
        team: int,
        number: int,
        *,
        token: str | None = None,
        name: str = "",
        should_stop: Callable[[], bool] = lambda: False,
        connect_timeout: float = CONNECT_TIMEOUT,
    ) -> None:
        """Connect and claim the robot (`team`, `number`); ClaimRefused if the world refuses it (already claimed,
        no such robot, wrong version), ConnectionError if the world cannot be reached within `connect_timeout` s."""
        self.host, self.port, self.team, self.number = host, port, team, number
        self.token, self.name, self.should_stop = token, name, should_stop
        self._conn: Connection | None = None
        self._frame: BodyFrame | None = None  # the last frame read on this link
        self._last_seen: tuple[int, float] | None = None  # (frame, simulated s) of the last frame read, any link
        self.claimed: Claimed = self._connect(connect_timeout)
        #: Called after a lost link is claimed again (the robot may have been moved or gone limp meanwhile).
        self.on_reconnect: Callable[[], None] | None = None
        self.reconnects = 0  # links lost and claimed again
        self._closed = False

    @property
    def model_percepts(self) -> bool:
        """Whether the world sends the sensor model's percepts instead of images (its `--percepts model`)."""
        return self.claimed.percepts == "model"

    # --- Body -----------------------------------------------------------------------------

    def read(self) -> SensorFrame:
        """Wait for the world's next camera frame (reconnecting if the link is lost) and return what it senses.

        BodyStopped once `should_stop()` is true while waiting.
        """
        while True:
            if self._conn is None:
                self._reconnect()
            try:
                msg = self._conn.receive(POLL_S).message  # type: ignore[union-attr]
            except TimeoutError:
                if self.should_stop():
                    raise BodyStopped("stopping while waiting for the world") from None
                continue
            except (ConnectionClosed, OSError, ProtocolError) as exc:
                self._lose(f"the link failed: {exc}")
                continue
            if isinstance(msg, BodyFrame):
                self._frame = msg
                self._last_seen = (msg.sensor.frame, msg.sensor.time)
                return msg.sensor
            if isinstance(msg, Error):
                self._lose(clip(f"the world closed the link: {msg.code}: {msg.text}"))
            else:
                self._lose(f"the world sent {msg.TYPE}, not a body_frame")

    def write(self, targets: JointTargets) -> None:
        """Answer the last frame read with `targets`; a failed send loses the link (the next read reconnects)."""
        if self._conn is None or self._frame is None:
            return  # the link was lost after the frame was read: the world holds the robot meanwhile
        try:
            self._conn.send(BodyTargets(self._frame.sensor.frame, targets))
        except OSError as exc:
            self._lose(f"sending targets failed: {exc}")

    def close(self) -> None:
        """Close the link: the world holds the robot until a player claims it again."""
        self._closed = True
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    # --- PerceptSource (with the world's --percepts model) -----------------------------------------

    def percepts(self, frame: SensorFrame) -> tuple[Percepts, LinePercepts | None]:
        """The sensor model's percepts that came with `frame` (nothing seen if they did not come with it)."""
        last = self._frame
        if last is None or last.sensor.frame != frame.frame or last.percepts is None:
            return Percepts(frame.time, frame.frame), None
        return last.percepts, last.lines

    # --- the link -----------------------------------------------------------------------------

    def _connect(self, timeout: float) -> Claimed:
        """Connect and claim, retrying an unreachable or busy world with backoff for `timeout` s (other refusals
        raise)."""
        deadline = time.monotonic() + timeout
        wait = BACKOFF_S[0]
        while True:
            try:
                return self._claim()
            except ClaimRefused as exc:
                if exc.code not in BUSY_ERRORS or time.monotonic() + wait > deadline or self.should_stop():
                    raise
            except (ConnectionError, TimeoutError, OSError) as exc:
                if time.monotonic() + wait > deadline or self.should_stop():
                    raise ConnectionError(f"body link {self.host}:{self.port}: {exc}") from None
            time.sleep(wait)
            wait = min(2 * wait, BACKOFF_S[1])

    def _claim(self) -> Claimed:
        conn = Connection.connect(self.host, self.port, timeout=BACKOFF_S[1], max_frame=MAX_FRAME)
        try:
            claimed = claim_robot(conn, self.team, self.number, self.token, self.name)
        except BaseException:
            conn.close()
            raise
        self._conn = conn
        log.info("body link %s:%d: %s %d claimed", self.host, self.port, claimed.colour, claimed.number)
        return claimed

    def _lose(self, why: str) -> None:
        log.warning("body link %s:%d: %s; reconnecting", self.host, self.port, why)
        if self._conn is not None:
            self._conn.close()
        self._conn = None
        self._frame = None

    def _check_same_world(self, claimed: Claimed) -> None:
        """WorldRestarted (the link closed) if `claimed` is from a world whose frames or time went back."""
        if self._last_seen is None:
            return
        frame, at = self._last_seen
        if claimed.frame <= frame or claimed.time < at:
            self.close()
            raise WorldRestarted(
                f"body link {self.host}:{self.port}: world restarted (it is at frame {claimed.frame}, "
                f"{claimed.time:.2f} s; this player last read frame {frame}, {at:.2f} s): simulated time went back"
            )

    def _reconnect(self) -> None:
        """Claim the robot again, with backoff, until it is ours or the player stops (BodyStopped)."""
        wait = BACKOFF_S[0]
        while not self._closed:
            if self.should_stop():
                raise BodyStopped("stopping while reconnecting to the world")
            try:
                self.claimed = self._claim()
            except ClaimRefused as exc:  # e.g. the world has not yet seen the old link close
                log.warning("body link %s:%d: %s; trying again in %.1f s", self.host, self.port, exc, wait)
            except (ProtocolError, ConnectionError, TimeoutError, OSError) as exc:
                log.debug("body link %s:%d: %s", self.host, self.port, exc)
            else:
                self._check_same_world(self.claimed)
                self.reconnects += 1
                if self.on_reconnect is not None:
                    self.on_reconnect()
                return
            time.sleep(wait)
            wait = min(2 * wait, BACKOFF_S[1])
        raise BodyStopped("the body is closed")
