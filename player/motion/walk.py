"""The walk engine (report Secs. 6.2-6.3): paw positions per 8 ms frame for a walk request.

Omnidirectional motion treats the legs as the wheels of a shopping cart (Sec. 6.3): each leg's step
is the vector sum of the forward, sideways and turn components; the turn component of a leg is
perpendicular to the line from the body centre to its neutral paw, i.e. at atan(width / length) to
the sideways axis. Our sideways axis is left-positive and turn counter-clockwise (erratum 10).

Paws are planned in the "walk frame": x forward and y left along the ground, z up, origin at the
body centre's height above the ground point under it (the body itself is pitched, see
kinematics.body_pitch). On the ground (stance) a paw moves exactly opposite to the body's executed
motion, so it does not slip whatever the request does; in the air (swing) it follows the locus
from where it lifted off to where it must land for the current request (half a stance stroke ahead
of its neutral point). The executed speeds follow the request within acceleration limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.motion.gaits import Gait, gait
from player.motion.kinematics import body_pitch, ground_from_body, leg_geometry, reach_shell
from player.motion.loci import locus
from player.motion.walk_params import WalkParams
from player.motion.walk_reach import CHECK_POINTS, WalkReach, clip_to_reach
from protocol import robot

Vector = tuple[float, float, float]

#: A stopped walk puts its paws back within this distance of neutral before it stands still (m).
HOME_TOLERANCE = 0.002
#: Fraction of a step cycle over which the lift fades in when walking starts, and out when it stops.
FADE_CYCLES = 0.25


@dataclass(frozen=True)
class WalkVelocity:
    """A walk request or the executed walk: forward (m/s), left (m/s), turn (rad/s, counter-clockwise)."""

    forward: float = 0.0
    left: float = 0.0
    turn: float = 0.0

    @property
    def is_zero(self) -> bool:
        return self.forward == 0.0 and self.left == 0.0 and self.turn == 0.0


class WalkEngine:
    """Per frame: where each paw goes (walk frame) and what the body executes."""

    def __init__(self, params: WalkParams) -> None:
        self.params = params
        self.phase = 0.0  # fraction of the step cycle, the gait's clock
        self.executed = WalkVelocity()
        self.lift = 0.0  # 0..1, fades the loci in and out at start and stop
        self.paws: dict[str, Vector] = {}
        self._liftoff: dict[str, Vector] = {}
        self._swinging: dict[str, bool] = {}
        self.set_params(params)
        self.reset()

    # --- configuration -------------------------------------------------------------

    def set_params(self, params: WalkParams) -> None:
        """Use new parameters from the next frame (the paws move to the new neutral points by stepping)."""
        self.params = params
        self.gait: Gait = gait(params.gait)
        self._locus = locus(params.locus)
        self.pitch = body_pitch(params.hF, params.hB)
        self.height = (params.hF + params.hB) / 2  # m, body centre (between the rotator axes) above the ground
        self.shoulders = {leg: ground_from_body(self.pitch, leg_geometry(leg).shoulder) for leg in robot.LEGS}
        self.neutral = {leg: self._neutral(leg) for leg in robot.LEGS}
        self._near = {leg: reach_shell(leg_geometry(leg))[0] for leg in robot.LEGS}  # m, the bent knee's reach
        #: How these parameters' paw paths fit the legs' reach (the locus is clipped under it: walk_reach.py).
        self.reach: WalkReach = check_reach(self)

    def _neutral(self, leg: str) -> Vector:
        """The paw's standing point (walk frame): the report's initial paw location (hF, hB, fs0, ff0, bs0, bf0)."""
        p = self.params
        front = leg.endswith("f")
        side = 1.0 if leg.startswith("l") else -1.0
        sx, sy, _ = self.shoulders[leg]
        ahead, out = (p.ff0, p.fs0) if front else (p.bf0, p.bs0)
        return (sx + ahead, sy + side * out, robot.PAW_RADIUS - self.height)

    def reset(self) -> None:
        """Stand still with every paw at its neutral point."""
        self.phase = 0.0
        self.executed = WalkVelocity()
        self.lift = 0.0
        self.paws = dict(self.neutral)
        self._liftoff = dict(self.neutral)
        self._swinging = {leg: False for leg in robot.LEGS}

    @property
    def period(self) -> float:
        """s, one full step cycle (pStep frames)."""
        return self.params.pStep * robot.MOTION_FRAME

    @property
    def standing(self) -> bool:
        """True when the walk has stopped: paws home, nothing lifted, nothing executed."""
        return self.lift == 0.0 and self.executed.is_zero

    # --- one frame -------------------------------------------------------------------

    def step(self, request: WalkVelocity, dt: float = robot.MOTION_FRAME) -> dict[str, Vector]:
        """Advance one frame of `dt` s towards `request`; the paw targets (walk frame, m) for that frame."""
        target = self._limit(request)
        self.executed = self._follow(self.executed, target, dt)
        stopping = target.is_zero and self.executed.is_zero and self._home()  # paws home: asked only when stopped
        fade = dt / (FADE_CYCLES * self.period)
        self.lift = max(0.0, self.lift - fade) if stopping else min(1.0, self.lift + fade)
        if self.lift == 0.0 and stopping:
            for leg in robot.LEGS:  # standing: put any paw still lifted back on the ground
                x, y, _ = self.paws[leg]
                self.paws[leg] = (x, y, self.neutral[leg][2])
            return dict(self.paws)
        self.phase = (self.phase + dt / self.period) % 1.0
        for leg in robot.LEGS:
            self.paws[leg] = self._paw(leg, dt)
        return dict(self.paws)

    def _home(self) -> bool:
        """Whether every paw is within HOME_TOLERANCE of its neutral point (on the ground plane)."""
        return all(math.dist(self.paws[leg][:2], self.neutral[leg][:2]) <= HOME_TOLERANCE for leg in robot.LEGS)

    def _limit(self, request: WalkVelocity) -> WalkVelocity:
        """The request within the configured maximum speeds; a combined request is scaled as a whole."""
        p = self.params
        ratios = [abs(request.forward) / p.max_forward if p.max_forward else (math.inf if request.forward else 0.0)]
        ratios.append(abs(request.left) / p.max_left if p.max_left else (math.inf if request.left else 0.0))
        ratios.append(abs(request.turn) / p.max_turn if p.max_turn else (math.inf if request.turn else 0.0))
        worst = max(ratios)
        if worst <= 1.0:
            return request

        def scaled(v: float, limit: float) -> float:
            return 0.0 if limit == 0.0 else v / worst

        return WalkVelocity(
            scaled(request.forward, p.max_forward), scaled(request.left, p.max_left), scaled(request.turn, p.max_turn)
        )

    def _follow(self, now: WalkVelocity, target: WalkVelocity, dt: float) -> WalkVelocity:
        p = self.params

        def towards(v: float, goal: float, accel: float) -> float:
            step = accel * dt
            return goal if abs(goal - v) <= step else v + math.copysign(step, goal - v)

        return WalkVelocity(
            towards(now.forward, target.forward, p.accel_forward),
            towards(now.left, target.left, p.accel_left),
            towards(now.turn, target.turn, p.accel_turn),
        )

    def leg_velocity(self, leg: str, point: Vector | None = None) -> tuple[float, float]:
        """The body's executed velocity (m/s, walk frame) at the leg's neutral paw point (or `point`): forward,
        sideways and turn components added as vectors (Sec. 6.3)."""
        x, y, _ = point if point is not None else self.neutral[leg]
        v = self.executed
        return v.forward - v.turn * y, v.left + v.turn * x  # turn: omega x r, at atan(width/length) at a corner

    def _paw(self, leg: str, dt: float) -> Vector:
        g = self.gait
        own = g.leg_phase(leg, self.phase)
        swinging = own >= g.duty
        x, y, z = self.paws[leg]
        ground = self.neutral[leg][2]
        if not swinging:
            vx, vy = self.leg_velocity(leg, (x, y, z))
            self._swinging[leg] = False
            return (x - vx * dt, y - vy * dt, ground)  # on the ground: exactly against the body's motion
        if not self._swinging[leg]:
            self._liftoff[leg] = (x, y, ground)
            self._swinging[leg] = True
        return self.swing_point(leg, (own - g.duty) / (1.0 - g.duty))

    def swing_point(self, leg: str, s: float) -> Vector:
        """The paw in the air at swing progress `s` (0..1): on the locus from lift-off to the landing point."""
        p = self.params
        front = leg.endswith("f")
        height, dh = (p.fLocH, p.fLocDH) if front else (p.bLocH, p.bLocDH)
        u, z = self._locus(s, height, dh)
        return self._in_reach(leg, on_chord(self._liftoff[leg], self.landing(leg), u, self.lift * z))

    def _in_reach(self, leg: str, point: Vector) -> Vector:
        """A swing point moved onto the knee's reach where the locus would leave it (walk_reach.py)."""
        return clip_to_reach(point, self.shoulders[leg], self._near[leg])

    def landing(self, leg: str) -> Vector:
        """Where the paw lands for the executed motion: half a stance stroke ahead of its neutral point."""
        nx, ny, nz = self.neutral[leg]
        vx, vy = self.leg_velocity(leg)
        half = self.gait.duty * self.period / 2
        return (nx + vx * half, ny + vy * half, nz)

    def stance_chord(self, leg: str, velocity: WalkVelocity) -> tuple[Vector, Vector]:
        """Lift-off and landing points (walk frame) of a steady walk at `velocity` (for pictures of the locus)."""
        saved = self.executed
        self.executed = velocity
        try:
            land = self.landing(leg)
        finally:
            self.executed = saved
        nx, ny, nz = self.neutral[leg]
        return (2 * nx - land[0], 2 * ny - land[1], nz), land

    def locus_points(self, leg: str, velocity: WalkVelocity, count: int = 40, clip: bool = True) -> list[Vector]:
        """The swing locus of a steady walk at `velocity`, `count` points from lift-off to landing (walk frame),
        clipped under the legs' reach as the paw flies it (`clip`), or as the locus draws it."""
        start, end = self.stance_chord(leg, velocity)
        points = [on_chord(start, end, u, z) for u, z in self.locus_shape(leg, count)]
        return [self._in_reach(leg, point) for point in points] if clip else points

    def locus_shape(self, leg: str, count: int) -> list[tuple[float, float]]:
        """The leg's locus at `count` even steps of swing progress: (u along the chord, -1..1; z above ground, m)."""
        p = self.params
        height, dh = (p.fLocH, p.fLocDH) if leg.endswith("f") else (p.bLocH, p.bLocDH)
        return [self._locus(i / (count - 1), height, dh) for i in range(count)]


def on_chord(start: Vector, end: Vector, u: float, z: float) -> Vector:
    """The locus point at `u` (-1 at `start`, +1 at `end`) along the chord between two ground points, `z` above
    the ground (the chord's height, that of `start`)."""
    (x0, y0, ground), (x1, y1, _) = start, end
    return ((x0 + x1) / 2 + u * (x1 - x0) / 2, (y0 + y1) / 2 + u * (y1 - y0) / 2, ground + z)


def check_reach(engine: WalkEngine) -> WalkReach:
    """The WalkReach of `engine`'s parameters: its steady walks at the corners of the request limits."""
    p = engine.params
    corners = [(f, s, t) for f in (-1, 0, 1) for s in (-1, 0, 1) for t in (-1, 0, 1)]
    velocities = [WalkVelocity(f * p.max_forward, s * p.max_left, t * p.max_turn) for f, s, t in corners]
    clipped: dict[str, float] = {}
    beyond: dict[str, float] = {}
    for leg in engine.neutral:
        near, far = reach_shell(leg_geometry(leg))
        shoulder = engine.shoulders[leg]
        shape = engine.locus_shape(leg, CHECK_POINTS)
        stance = [(i / (CHECK_POINTS - 1) * 2 - 1, 0.0) for i in range(CHECK_POINTS)]
        worst_clip = worst_stance = 0.0
        for velocity in velocities:
            start, end = engine.stance_chord(leg, velocity)
            for u, z in shape:
                point = on_chord(start, end, u, z)
                worst_clip = max(worst_clip, math.dist(point, clip_to_reach(point, shoulder, near)))
            for u, z in stance:
                d = math.dist(on_chord(start, end, u, z), shoulder)
                worst_stance = max(worst_stance, d - far, near - d)
        clipped[leg], beyond[leg] = worst_clip, worst_stance
    return WalkReach(clipped, beyond)
