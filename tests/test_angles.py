"""The one angle wrap (protocol/angles.py): its interval, its edges, and its numba and numpy forms agree with it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from player import compiled_angles as compiled
from protocol.angles import wrap, wrap_array, wrap_period

ANGLES = st.floats(-1e4, 1e4, allow_nan=False)


@given(ANGLES)
def test_a_wrapped_angle_is_the_same_direction_within_one_turn(angle: float) -> None:
    got = wrap(angle)
    assert -math.pi <= got < math.pi
    assert abs(math.remainder(got - angle, math.tau)) < 1e-11  # whole turns only (the shift may round the last bit)


@given(st.floats(-math.pi, math.pi, exclude_max=True))
def test_an_angle_within_the_interval_comes_back_unchanged(angle: float) -> None:
    assert wrap(angle) == angle


def test_the_interval_is_half_open_at_plus_pi() -> None:
    assert wrap(math.pi) == -math.pi
    assert wrap(-math.pi) == -math.pi
    below = math.nextafter(math.pi, 0.0)
    assert wrap(below) == below  # angle / 2 pi + 1/2 rounds up to 1 here: the shift alone would give -pi - 1 ulp
    assert -math.pi <= wrap(math.nextafter(-math.pi, -4.0)) < math.pi
    assert -math.pi <= wrap(math.nextafter(3 * math.pi, 0.0)) < math.pi
    assert wrap(3 * math.pi) == pytest.approx(-math.pi)
    assert wrap(2 * math.pi) == 0.0
    assert wrap(-0.5 * math.pi) == -0.5 * math.pi


@pytest.mark.parametrize("angle", [math.nan, math.inf, -math.inf])
def test_an_angle_without_a_direction_is_nan(angle: float) -> None:
    assert math.isnan(wrap(angle)) and math.isnan(wrap_period(angle, math.pi)) and math.isnan(compiled.wrap(angle))
    assert np.isnan(wrap_array(np.array([angle, 0.5])))[0] and wrap_array(np.array([angle, 0.5]))[1] == 0.5


def test_a_period_wraps_into_its_half_open_interval() -> None:
    assert wrap_period(math.pi / 2, math.pi) == -math.pi / 2  # lines have no direction: a half turn is nothing
    assert wrap_period(0.75 * math.pi, math.pi) == pytest.approx(-0.25 * math.pi)
    assert wrap_period(-0.25, math.pi) == -0.25


def test_the_array_and_compiled_forms_give_the_same_bits_as_the_scalar_one() -> None:
    rng = np.random.default_rng(12)
    edges = [math.pi, -math.pi, 3 * math.pi, 0.0, math.nextafter(math.pi, 0.0), math.nextafter(-math.pi, -4.0)]
    angles = np.concatenate([rng.uniform(-50.0, 50.0, 2000), rng.uniform(-4.0, 4.0, 2000), edges])
    scalar = np.array([wrap(float(a)) for a in angles])
    np.testing.assert_array_equal(wrap_array(angles), scalar)
    np.testing.assert_array_equal([compiled.wrap(float(a)) for a in angles], scalar)
    np.testing.assert_array_equal(
        [compiled.wrap_period(float(a), math.pi) for a in angles], [wrap_period(float(a), math.pi) for a in angles]
    )
