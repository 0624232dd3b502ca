"""Every message type that crosses a boundary (TCP dock, logs), in one place.

A new module adds its messages here with `@message("name")`; the name is the
wire type and, for monitor data, the stream name a station subscribes to.
Units are SI (metres, radians, seconds); poses are in the field frame unless named
otherwise (DESIGN.md, Conventions).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from protocol import field
from protocol.schema import Message, array_field, message

# --- session: handshake, subscriptions, commands -----------------------------


@message("hello")
class Hello(Message):
    """First message of each side of a TCP link: who is speaking and with which protocol."""

    protocol_version: int
    role: str  # "station", "player", "recorder"
    name: str = ""
    token: str | None = None  # required when the dock listens beyond loopback


@message("welcome")
class Welcome(Message):
    """The player's answer to an accepted Hello: what it offers."""

    protocol_version: int
    name: str
    team: int
    number: int
    streams: tuple[str, ...]
    commands: tuple[str, ...]
    special_actions: tuple[str, ...] = ()  # names the special_action command takes


@message("error")
class Error(Message):
    """Something the peer sent was refused; `code` is a short machine-readable word."""

    code: str
    text: str


@message("subscribe")
class Subscribe(Message):
    """Set the maximum rate (Hz) of each named stream; a rate <= 0 unsubscribes it."""

    streams: dict[str, float]


@message("command")
class Command(Message):
    """A request for the player; answered by a CommandResult with the same id."""

    id: int
    name: str
    args: dict[str, Any] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.args is None:
            object.__setattr__(self, "args", {})


@message("command_result")
class CommandResult(Message):
    """The answer to Command `id`: whether it worked, a text for people, and a value."""

    id: int
    ok: bool
    text: str = ""
    value: Any = None


# --- robot: sensing and acting ------------------------------------------------


@message("pose2d")
class Pose2D(Message):
    """A pose in the plane: x, y (m) and theta (rad, counter-clockwise)."""

    x: float
    y: float
    theta: float


@message("sensor_frame")
class SensorFrame(Message):
    """What the Body senses at one camera frame (Body.read()). Odometry is not sensed: the motion engine
    integrates it from the executed walk (the Odometry message)."""

    RETIRED = frozenset({"odometry"})  # was a Pose2D computed from the simulator's truth: old logs have it

    time: float  # s, simulated or robot time
    frame: int  # camera frame number
    image: np.ndarray | None = array_field("uint8", 3)  # YUV, 160 x 208 x 3, None between frames
    joints: np.ndarray = array_field("float32", 1)  # rad, measured, in protocol.robot.JOINTS order
    accel: np.ndarray = array_field("float32", 1)  # m/s^2, body frame (x forward, y left, z up)


@message("joint_targets")
class JointTargets(Message):
    """Joint angle targets for consecutive 8 ms motion frames (Body.write())."""

    positions: np.ndarray = array_field("float32", 2)  # rad, frames x NUM_JOINTS
    time: float = 0.0  # s, time of the first frame


@message("joint_states")
class JointStates(Message):
    """Measured and commanded joint angles, for the monitors."""

    time: float
    positions: np.ndarray = array_field("float32", 1)  # rad
    targets: np.ndarray = array_field("float32", 1)  # rad


@message("camera_image")
class CameraImage(Message):
    """One camera image, lossless YUV (as the Body delivered it)."""

    time: float
    frame: int
    image: np.ndarray = array_field("uint8", 3)  # YUV, rows x columns x 3


@message("odometry")
class Odometry(Message):
    """The robot's dead-reckoning pose since start, in its odometry frame."""

    time: float
    pose: Pose2D


@message("ground_truth")
class GroundTruth(Message):
    """Simulator truth, for monitors and benchmarks only; no player module reads it."""

    time: float
    robot: Pose2D  # field frame
    robot_height: float  # m, body centre above the carpet
    robot_roll: float  # rad, positive: left side up
    robot_pitch: float  # rad, positive: nose down (the standing robot reads about +0.25)
    ball: tuple[float, float, float]  # m, field frame
    ball_velocity: tuple[float, float, float]  # m/s


@message("robot_truth")
class RobotTruth(Message):
    """One robot of a many-robot world, as the simulator has it (part of WorldTruth)."""

    colour: str  # "red" or "blue", the uniform
    number: int  # 1..4, the player number (1: the goalie)
    pose: Pose2D  # field frame (the yellow goal at -x)
    height: float  # m, body centre above the carpet
    roll: float  # rad, positive: left side up
    pitch: float  # rad, positive: nose down
    fallen: bool  # down by sim.falls' definition


@message("world_truth")
class WorldTruth(Message):
    """The truth of a many-robot world at one camera frame: every robot and the ball. Ground truth: for the
    world's station link, the referee, the station and benchmarks only; no player receives it."""

    time: float  # s, simulated
    frame: int  # the camera frame reached (-1 before the first)
    robots: tuple[RobotTruth, ...]
    ball: tuple[float, float, float]  # m, field frame
    ball_velocity: tuple[float, float, float]  # m/s


# --- game -------------------------------------------------------------------


@message("game_state")
class GameState(Message):
    """The game as this player knows it, from the GameController (or defaults)."""

    state: str  # INITIAL, READY, SET, PLAYING, FINISHED, STANDBY
    set_play: str = "NONE"
    first_half: bool = True
    kicking_team: int = 255
    secs_remaining: int = 0
    secondary_time: int = 0
    team: int = 0
    our_score: int = 0
    their_score: int = 0
    penalty: str = "NONE"
    secs_till_unpenalised: int = 0
    packets_received: int = 0
    packets_rejected: int = 0
    last_packet_age: float | None = None  # s since the last accepted control packet
    colour: str = ""  # our field players' colour (protocol.gamecontroller.COLOURS, lower case), "" before a packet


@message("match_penalty")
class MatchPenalty(Message):
    """A robot off the field (part of MatchState)."""

    colour: str  # "red" or "blue"
    number: int  # 1..4
    call: str  # the 2006 penalty, e.g. "ILLEGAL_DEFENDER"
    secs_left: float  # s of game time until it is put back


@message("match_call")
class MatchCall(Message):
    """One of the officials' latest calls (part of MatchState): a referee call or a GameController event."""

    time: float  # s, game time
    source: str  # "referee", "gamecontroller" or "match" (a player restarted)
    kind: str  # the GameController's EventKind ("goal", "penalty", "ready", "half_time", ...), a referee call, "crash"
    text: str  # what happened and why, for people


@message("match_robot")
class MatchRobot(Message):
    """One robot as the match's officials know it (part of MatchState): its dock, what its team messages say."""

    colour: str  # "red" or "blue"
    number: int  # 1..4
    dock: str  # HOST:PORT of its player's dock ("" before it listens)
    role: str = ""  # the role its latest team message claims ("" before one)
    ball_age: float = -1.0  # s since it last saw the ball, from its latest team message (-1: never)
    messages: int = 0  # team messages heard from it
    message_rate: float = 0.0  # team messages per second of wall time, latest seconds
    last_message_age: float = -1.0  # s of wall time since its latest team message (-1: none yet)
    restarts: int = 0  # times its player exited and was restarted


@message("match_state")
class MatchState(Message):
    """The match as its officials (the GameController, the referee, the runner) have it, about 2 Hz, for the
    station's game and team panels. Truth-free: what a GameController operator sees."""

    time: float  # s, game time
    state: str  # INITIAL, READY, SET, PLAYING, FINISHED
    first_half: bool
    secs_remaining: float  # s of the half's clock
    kicking: str  # colour kicking off ("" once FINISHED)
    score: tuple[int, int]  # goals of red, of blue
    messages_left: tuple[int, int]  # team messages red and blue may still send this half
    penalties: tuple[MatchPenalty, ...] = ()
    calls: tuple[MatchCall, ...] = ()  # the latest, oldest first
    robots: tuple[MatchRobot, ...] = ()
    recording: str = ""  # the directory a match recording is being written into ("": none)
    recording_finishing: bool = False  # stopped, its logs still being closed (`recording` names it till done)
    recording_dropped: int = 0  # player messages the recording could not keep up with (dropped, counted)


# --- vision (report Chapter 3) ---------------------------------------------------
# Image coordinates: u along a row (right), v down the rows; pixel (column c, row r) is at (c, r).
# Egocentric values are in the robot frame: origin on the ground below the body centre, x forward.


@message("classified_image")
class ClassifiedImage(Message):
    """A colour-classified camera image (Sec. 3.1): one player.vision.colours.Colour value per pixel."""

    time: float
    frame: int
    image: np.ndarray = array_field("uint8", 2)  # rows x columns


@message("regions")
class Regions(Message):
    """The regions of one classified image (Sec. 3.2), one row each, in raster order of their first pixel."""

    time: float
    frame: int
    colour: np.ndarray = array_field("uint8", 1)  # Colour value
    area: np.ndarray = array_field("int32", 1)  # pixels
    box: np.ndarray = array_field("int16", 2)  # N x 4: u0, v0, u1, v1 (inclusive)
    centroid: np.ndarray = array_field("float32", 2)  # N x 2: u, v
    diagonals: np.ndarray = array_field("int16", 2)  # N x 4: min, max of u + v; min, max of u - v (octagon)


@message("percept")
class Percept(Message):
    """One perceived object (Sec. 3.4): egocentric distance and bearing, a confidence, where it was seen."""

    kind: str  # "ball", "goal", "beacon" or "robot" (player/vision/robots.py)
    name: str  # "ball", a goal colour (protocol.field.YELLOW, SKYBLUE), a beacon name (protocol.field.BEACONS) or
    # a robot's uniform ("red", "blue")
    distance: float  # m, on the ground from the robot frame's origin
    bearing: float  # rad, counter-clockwise from forward
    confidence: float  # 0..1, the sanity checks' probability
    field_position: tuple[float, float] | None = None  # m, field frame of the yellow-goal team (landmarks)
    image_box: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # u0, v0, u1, v1 (ball: its fitted circle)


@message("percepts")
class Percepts(Message):
    """The objects perceived in one camera frame."""

    time: float
    frame: int
    objects: tuple[Percept, ...] = ()
    horizon: tuple[float, float] = (0.0, 0.0)  # image row v of the horizon at u = 0 and at the last column


@message("line_percept")
class LinePercept(Message):
    """A straight field line seen in one image (Sec. 3.3): a segment on the ground, robot frame."""

    x0: float  # m, nearer end
    y0: float
    x1: float  # m, farther end
    y1: float
    distance: float  # m, from the origin to the (infinite) line
    angle: float  # rad, direction of the line's normal from the origin (of the nearest point)
    image: tuple[float, float, float, float]  # u0, v0, u1, v1: the segment in the image
    votes: int  # Hough votes of the line's cell
    confidence: float  # 0..1


@message("line_percepts")
class LinePercepts(Message):
    """The field lines seen in one camera frame."""

    time: float
    frame: int
    lines: tuple[LinePercept, ...] = ()


# --- localization (report Chapter 4) -------------------------------------------------


@message("environment_object")
class EnvironmentObject(Message):
    """One object as My Environment estimates it from its window of records (Sec. 4.1), robot frame."""

    kind: str  # "beacon", "goal", "ball" or "robot" (as in Percept; robots: player/localization/seen_robots.py)
    name: str
    distance: float  # m (Eq. 4.10)
    bearing: float  # rad, counter-clockwise from forward (Eq. 4.11)
    confidence: float  # 0..1 (Eq. 4.9, erratum 3)
    records: int  # known records in the window (n_j, Eq. 4.8)
    age: float  # s since the newest known record
    velocity: tuple[float, float] | None = None  # m/s, robot frame; dynamic objects only (erratum 6)


@message("environment")
class Environment(Message):
    """My Environment's output for one camera frame: the objects whose estimate is available."""

    time: float
    frame: int
    objects: tuple[EnvironmentObject, ...] = ()


@message("pose_estimate")
class PoseEstimate(Message):
    """The robot's pose as a localizer estimates it, in our team's field frame (+x towards the goal we attack)."""

    time: float
    x: float  # m
    y: float  # m
    theta: float  # rad
    confidence: float  # 0..1
    localizer: str  # which one: sloc, sloc_raw, mcl, srl
    defending: str = field.YELLOW  # the goal our team defends, naming the frame (protocol.field.team_frame)


@message("particles")
class Particles(Message):
    """The sample set of a particle filter (MCL, SRL), our team's field frame (as PoseEstimate); weights sum to 1."""

    time: float
    localizer: str
    x: np.ndarray = array_field("float32", 1)  # m
    y: np.ndarray = array_field("float32", 1)  # m
    theta: np.ndarray = array_field("float32", 1)  # rad
    weight: np.ndarray = array_field("float32", 1)
    defending: str = field.YELLOW  # the goal our team defends, naming the frame


# --- planning (report Chapter 5) ----------------------------------------------------------


@message("planner_transition")
class PlannerTransition(Message):
    """One halt of a planner action (Fig. 5.3): when, in which role, which action, why, and what followed."""

    time: float  # s
    role: str
    action: str
    cause: str  # success, timeout, ball lost, hold limit, failed, ball near
    next_action: str


@message("planner_state")
class PlannerState(Message):
    """The multi-layer planner's state for the monitor (player/planner/planner.py)."""

    time: float  # s
    game_state: str  # the state played: INITIAL ... FINISHED, or PENALISED
    role: str  # the role in use: the player's own in PLAYING, else standing, ready or set
    player_role: str  # the role of this player number (planner.toml)
    action: str  # the role's current action
    action_time: float  # s since the current action began
    last_cause: str  # why the last action halted ("" before the first halt)
    history: tuple[PlannerTransition, ...] = ()  # the latest halts, oldest first
    team_ball: tuple[float, float] | None = None  # m, our team's frame: the mates' ball fused (team_view.py)
    team_ball_mates: int = 0  # mates whose estimates made the team ball


# --- walk training (report Sec. 6.5) ---------------------------------------------------


@message("walk_trial_result")
class WalkTrialResult(Message):
    """Where a robot-in-the-loop walk trial is (player/motion/beacon_trials.py), or how it ended.

    The station matches a result to its parameters by `trial_id` (and the parameters' digest), so a
    result can never be given to the wrong parameter set (the failure the report describes).
    """

    trial_id: str
    state: str  # approach, turn, run, done, aborted, unknown
    params_digest: str = ""  # sha256 (first 16 hex digits) of the parameters as sent, canonical JSON
    steps: int = 0  # planner steps (camera frames) from the first beacon to the second so far
    fitness: float | None = None  # 1000 / steps once done
    reason: str = ""  # reached, timeout, aborted by a newer trial, ...
    time: float = 0.0  # s, robot time of this report


# --- diagnostics ----------------------------------------------------------------


@message("text_log")
class TextLog(Message):
    """One line of the player's log."""

    time: float
    level: str  # DEBUG, INFO, WARNING, ERROR
    source: str
    text: str


@message("crash_report")
class CrashReport(Message):
    """A stage of the Core's frame raised (`module`: a module, or the Core's own work such as `commands`); the
    Core went on with that stage's fallback for this frame: nothing seen (vision, My Environment), the
    localizer's own estimate, standing still (planner), the standing posture (motion), or nothing."""

    time: float
    frame: int
    module: str
    exception: str
    traceback: str


@message("player_status")
class PlayerStatus(Message):
    """Health of the player loop, about once a second."""

    time: float  # s, simulated
    frame: int
    camera_fps: float  # camera frames processed per wall-clock second
    real_time_factor: float  # simulated seconds per wall-clock second
    core_ms: float  # ms, median Core time per frame
    crashes: int
    dropped: int  # monitor messages dropped for slow stations
    stations: int  # connected stations
    refused: int = 0  # commands answered busy (the player's inbox was full); absent in older logs
    ik_calls: int = 0  # the walk's inverse-kinematics calls since start; absent in older logs
    ik_out_of_reach: int = 0  # of those, paw targets out of the legs' reach; absent in older logs


#: Messages a player publishes as monitor streams (stream name == message type).
PLAYER_STREAMS: tuple[str, ...] = (
    CameraImage.TYPE,
    GroundTruth.TYPE,
    Odometry.TYPE,
    JointStates.TYPE,
    GameState.TYPE,
    TextLog.TYPE,
    CrashReport.TYPE,
    PlayerStatus.TYPE,
    ClassifiedImage.TYPE,
    Regions.TYPE,
    Percepts.TYPE,
    LinePercepts.TYPE,
    WalkTrialResult.TYPE,
    Environment.TYPE,
    PoseEstimate.TYPE,
    Particles.TYPE,
    PlannerState.TYPE,
)

#: Streams of events rather than samples: a subscriber gets every one, whatever rate it asked for.
EVENT_STREAMS: frozenset[str] = frozenset({TextLog.TYPE, CrashReport.TYPE, WalkTrialResult.TYPE})


# --- module outputs ------------------------------------------------------------


@message("head_request")
class HeadRequest(Message):
    """Head joint targets (rad); `scan` asks the motion engine's head scanner instead, `look_at` aims the camera."""

    tilt: float = 0.0
    pan: float = 0.0
    nod: float = 0.0
    scan: bool = False
    look_at: tuple[float, float, float] | None = None  # m, robot frame (origin on the ground under the body centre)


@message("motion_request")
class MotionRequest(Message):
    """What the planner asks of the motion engine for the next camera frame."""

    forward: float = 0.0  # m/s
    left: float = 0.0  # m/s
    turn: float = 0.0  # rad/s, counter-clockwise
    head: HeadRequest = None  # type: ignore[assignment]
    special_action: str = ""  # name of a keyframe motion, "" for none; "stand" holds the stand posture

    def __post_init__(self) -> None:
        if self.head is None:
            object.__setattr__(self, "head", HeadRequest(scan=True))
