"""The walk's odometry model: how far the body truly moves for the walk the engine executed.

The executed walk (forward, left, turn) is split into terms, each summed over time, and walk.toml's
calibration (tests/bench/calibrate_odometry.py fits it by least squares against the simulator) weighs
them into the motion the body makes, linearly:

- forward = odometry_forward * forward + odometry_forward_speed * forward_speed
  + odometry_backward * backward + odometry_backward_speed * backward_speed + odometry_creep * stepping
  (the factor changes with the speed; a trot drifts forward while it steps, even when asked to turn or
  side-step on the spot);
- left = odometry_left * left;
- turn = odometry_turn * turn + odometry_turn_forward * turn_forward + odometry_turn_left * turn_left
  + odometry_left_turn * left (a turn while walking turns less; a side-step turns a little).

The same terms and weights serve the MotionManager (per 8 ms frame) and the calibration (summed over
its steps), so what is fitted is what the player integrates.
"""

from __future__ import annotations

from dataclasses import dataclass

from player.motion.walk_params import WalkParams


@dataclass(frozen=True, slots=True)
class OdometryTerms:
    """The executed walk's terms over some time, before calibration (summed since start: MotionManager.totals)."""

    forward: float = 0.0  # m, executed forward distance (its forward part, >= 0)
    backward: float = 0.0  # m, executed backward distance (<= 0)
    forward_speed: float = 0.0  # m^2/s, executed forward distance weighted by the executed speed
    backward_speed: float = 0.0  # m^2/s, executed backward distance (<= 0) weighted by the executed |speed|
    left: float = 0.0  # m, executed sideways distance (left +)
    turn: float = 0.0  # rad, executed turn (counter-clockwise +)
    stepping: float = 0.0  # s, time stepping, weighted by the loci's lift (0..1: fading in and out)
    turn_forward: float = 0.0  # rad m/s, executed turn weighted by the executed |forward speed|
    turn_left: float = 0.0  # rad m/s, executed turn weighted by the executed |sideways speed|

    def __add__(self, other: OdometryTerms) -> OdometryTerms:
        # Written out: the manager adds a frame's terms every 8 ms, and a loop over values() took twice as long.
        return OdometryTerms(
            self.forward + other.forward,
            self.backward + other.backward,
            self.forward_speed + other.forward_speed,
            self.backward_speed + other.backward_speed,
            self.left + other.left,
            self.turn + other.turn,
            self.stepping + other.stepping,
            self.turn_forward + other.turn_forward,
            self.turn_left + other.turn_left,
        )

    def __sub__(self, other: OdometryTerms) -> OdometryTerms:
        return OdometryTerms(*(a - b for a, b in zip(self.values(), other.values())))

    def values(self) -> tuple[float, ...]:
        """The terms in field order."""
        return (
            self.forward,
            self.backward,
            self.forward_speed,
            self.backward_speed,
            self.left,
            self.turn,
            self.stepping,
            self.turn_forward,
            self.turn_left,
        )


def frame_terms(forward: float, left: float, turn: float, lift: float, dt: float) -> OdometryTerms:
    """The terms of `dt` s of executed walk at (m/s, m/s, rad/s), stepping with the loci's `lift` (0..1)."""
    f = forward * dt
    t = turn * dt
    return OdometryTerms(
        forward=max(f, 0.0),
        backward=min(f, 0.0),
        forward_speed=max(f, 0.0) * abs(forward),
        backward_speed=min(f, 0.0) * abs(forward),
        left=left * dt,
        turn=t,
        stepping=lift * dt,
        turn_forward=abs(forward) * t,
        turn_left=abs(left) * t,
    )


def calibrated(terms: OdometryTerms, p: WalkParams) -> tuple[float, float, float]:
    """The body's motion for `terms` through walk.toml's calibration: forward (m), left (m), turn (rad)."""
    forward = p.odometry_forward * terms.forward + p.odometry_forward_speed * terms.forward_speed
    forward += p.odometry_backward * terms.backward + p.odometry_backward_speed * terms.backward_speed
    forward += p.odometry_creep * terms.stepping
    turn = p.odometry_turn * terms.turn + p.odometry_turn_forward * terms.turn_forward
    turn += p.odometry_turn_left * terms.turn_left + p.odometry_left_turn * terms.left
    return forward, p.odometry_left * terms.left, turn
