"""The body link: a player drives one robot of a shared world (`cerberus-sim`) over TCP.

The same framing, codec, handshake and token rule as the dock (protocol/framing.py): the player
sends Hello with role "body" (and the token, when the world listens beyond loopback), the world
answers Welcome; the player then sends a Claim (its GameController team number, its player number
and BODY_LINK_VERSION) and the world answers Claimed (the robot's colour, the world's settings) or an
Error naming why (the codes in CLAIM_ERRORS) and closes the link.

Then, each camera frame, the world sends a BodyFrame (the robot's SensorFrame, and with
`--percepts model` the sensor model's Percepts and LinePercepts, no image) and the player answers
BodyTargets (its JointTargets, naming the frame it answers). Anything else the player sends, a
frame above MAX_FRAME or one that does not decode, closes the link with an Error (LINK_ERRORS).

`claim_robot` is the player's side of the opening (RemoteBody's, tests', benches').
"""

from __future__ import annotations

from protocol.errors import ProtocolError, clip
from protocol.framing import Connection
from protocol.messages import Error, Hello, JointTargets, LinePercepts, Percepts, SensorFrame, Welcome
from protocol.schema import PROTOCOL_VERSION, Message, message

#: Bumped whenever a body-link message changes incompatibly; checked at the claim.
BODY_LINK_VERSION = 1
ROLE = "body"  # Hello.role of a body link
#: bytes: the largest frame either end sends (a BodyFrame: its 99,840-byte image, joints and percepts, with room);
#: what a player sends is far smaller, and a FrameReader holds at most one frame.
MAX_FRAME = 256 * 1024
CLAIM_TIMEOUT = 2.0  # s a new link has for its Claim after the Welcome (and a player for each answer of the opening)
HELLO_TIMEOUT = 1.0  # s a new link has for its Hello: a peer that has not proved itself holds an opening's place
PERCEPTS_MODES = ("camera", "model")  # camera: images, the player's vision; model: the sensor model's percepts
COLOURS = ("red", "blue")
#: Error codes that refuse a claim (after the handshake's own: version, token, handshake).
CLAIM_ERRORS = ("claimed", "no_robot", "link_version", "claim", "full", "busy")
#: Refusals that say "not now" (the world serves too many links, or too many opening): a player tries again.
BUSY_ERRORS = ("full", "busy")
#: Error codes that close a link after the claim.
LINK_ERRORS = ("framing", "malformed", "unexpected", "targets")


@message("claim")
class Claim(Message):
    """The player's claim of one robot: its GameController team number and player number."""

    version: int  # BODY_LINK_VERSION of the player
    team: int  # GameController team number (the world maps it to a colour: --red-team, --blue-team)
    number: int  # player number, 1..4 (1: the goalie)


@message("claimed")
class Claimed(Message):
    """The world's answer to a good claim: the robot is the player's until its link closes."""

    colour: str  # the uniform: "red" or "blue"
    number: int  # player number
    team: int  # GameController team number
    percepts: str  # PERCEPTS_MODES: "camera" (BodyFrames carry images) or "model" (percepts instead)
    camera_fps: float  # Hz, camera frames per simulated second
    frame: int  # number of the next camera frame the world reaches
    time: float  # s, simulated time now


@message("body_frame")
class BodyFrame(Message):
    """One camera frame of the robot: what it senses, and with `--percepts model` what the sensor model sees."""

    sensor: SensorFrame
    percepts: Percepts | None = None  # --percepts model only
    lines: LinePercepts | None = None  # --percepts model only


@message("body_targets")
class BodyTargets(Message):
    """The player's answer to a BodyFrame: joint targets for the motion frames that follow it."""

    frame: int  # the camera frame answered (BodyFrame.sensor.frame)
    targets: JointTargets


@message("robot_link")
class RobotLink(Message):
    """How one robot's body link fares (in WorldStatus, and printed at exit)."""

    colour: str
    number: int
    claimed: bool  # a player drives it now
    held: str  # "": its player drives it; "stand" or "limp": held (no player, or a station's hold)
    claims: int  # claims granted over the world's life
    frames: int  # BodyFrames sent
    answered: int  # frames answered in time (lockstep: before the world moved on)
    late: int  # frames sent that its player did not answer in time: the robot kept its last targets
    dropped: int  # frames not sent because its player had not answered the one before (one frame in flight)
    refused: int  # links closed for what the player sent (malformed, unexpected, bad targets)
    reply_ms: float | None = None  # ms, median from a frame's sending to its answer, latest frames (None: none yet)
    not_waited: int = 0  # lockstep frames the world did not wait for it: late LATE_RUN frames in a row, still silent


@message("world_status")
class WorldStatus(Message):
    """The world's health, about once a second on the station link."""

    time: float  # s, simulated
    frame: int  # next camera frame
    real_time_factor: float  # simulated s per wall s, since the last status
    step_ms: float  # ms, median wall time of the world's own work per frame (physics, sensing, sending)
    waiting: bool  # the world has not started: fewer players than --wait-players ever claimed
    robots: tuple[RobotLink, ...] = ()
    refused_claims: int = 0  # claims refused (already claimed, no such robot, wrong version, malformed)
    busy: int = 0  # connections refused at once: too many links, or too many still opening (from one address)
    openings_lost: int = 0  # connections gone (closed, silent past the deadline) before their claim
    #: ms per frame since the last status (sim/stage_times.py): the world thread's CPU in each stage of a frame
    #: (commands, physics, truth, cameras, sensing, encoding, answers, sending), "waiting" (wall: for answers or
    #: the wall clock) and "other_threads" (CPU: the links' readers and writers, the station link)
    stage_ms: dict[str, float] | None = None


class ClaimRefused(ProtocolError):
    """The world refused a claim; `code` is its Error's (CLAIM_ERRORS, or the handshake's)."""

    def __init__(self, code: str, text: str) -> None:
        super().__init__(clip(f"claim refused: {code}: {text}"))
        self.code = code


def claim_robot(conn: Connection, team: int, number: int, token: str | None = None, name: str = "") -> Claimed:
    """The player's opening of a body link on `conn`: Hello (role "body"), Claim; the world's Claimed.

    ClaimRefused naming why when the world refuses the link or the claim (its Error's code and text: the
    handshake's, BUSY_ERRORS, CLAIM_ERRORS), ProtocolError when it answers nonsense; ConnectionClosed or
    TimeoutError when it does not answer.
    """
    conn.send(Hello(PROTOCOL_VERSION, ROLE, name, token))
    for expected in (Welcome, Claimed):
        reply = conn.receive(CLAIM_TIMEOUT).message
        if isinstance(reply, Error):
            raise ClaimRefused(reply.code, reply.text)
        if not isinstance(reply, expected):
            raise ProtocolError(f"body link: expected {expected.TYPE}, got {reply.TYPE}")
        if expected is Welcome:
            conn.send(Claim(BODY_LINK_VERSION, team, number))
    return reply  # type: ignore[return-value]
