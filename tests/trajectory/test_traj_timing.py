"""Timing laws: boundary conditions, derivatives, peaks and minimum time (thesis eq. 4.3–4.5)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armdyn.errors import TrajectoryError
from armdyn.trajectory import (
    TIMING_LAWS,
    Cubic,
    Linear,
    Quintic,
    Trapezoidal,
    fastest_timing_law,
    timing_law,
)

FAST = settings(max_examples=60, deadline=None)

LAWS = [Linear(1.3), Cubic(1.3), Quintic(1.3), Trapezoidal(1.3, 0.25), Trapezoidal(2.0, 0.5), Trapezoidal(0.7, 0.05)]
IDS = [repr(x) for x in LAWS]


def dense(law, n: int = 20001):
    t = np.linspace(0.0, law.duration, n)
    vals = np.array([law.evaluate(ti) for ti in t])
    return t, vals[:, 0], vals[:, 1], vals[:, 2]


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_boundary_conditions(law) -> None:
    r0, rd0, rdd0 = law.evaluate(0.0)
    r1, rd1, rdd1 = law.evaluate(law.duration)
    assert r0 == pytest.approx(0.0, abs=1e-15)
    assert r1 == pytest.approx(1.0, abs=1e-15)
    if isinstance(law, Linear):
        assert rd0 == rd1 == pytest.approx(1.0 / law.duration)
    else:
        assert rd0 == pytest.approx(0.0, abs=1e-15)
        assert rd1 == pytest.approx(0.0, abs=1e-15)
    if isinstance(law, Quintic):
        assert rdd0 == pytest.approx(0.0, abs=1e-15)
        assert rdd1 == pytest.approx(0.0, abs=1e-15)
    if isinstance(law, Cubic):  # eq. 4.4 has r̈(0) = 6 / t_f²
        assert rdd0 == pytest.approx(6.0 / law.duration**2)


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_monotone_and_symmetric(law) -> None:
    t, r, rd, _ = dense(law, 2001)
    assert np.all(np.diff(r) >= -1e-15)
    assert np.all((r >= -1e-15) & (r <= 1 + 1e-15))
    # all laws here are symmetric: r(t_f − t) = 1 − r(t)
    r_rev = np.array([law.evaluate(law.duration - ti)[0] for ti in t])
    np.testing.assert_allclose(r_rev, 1.0 - r, atol=1e-12)


@pytest.mark.parametrize("law", LAWS, ids=IDS)
@FAST
@given(tau=st.floats(0.001, 0.999))
def test_derivatives_match_finite_differences(law, tau: float) -> None:
    t = tau * law.duration
    h = 1e-6 * law.duration
    if any(abs(tau - b) < 1e-4 for b in law.breakpoints):
        return  # r̈ jumps there
    r_p, rd_p, _ = law.evaluate(t + h)
    r_m, rd_m, _ = law.evaluate(t - h)
    _, rd, rdd = law.evaluate(t)
    assert rd == pytest.approx((r_p - r_m) / (2 * h), rel=1e-6, abs=1e-8)
    assert rdd == pytest.approx((rd_p - rd_m) / (2 * h), rel=1e-5, abs=1e-5)


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_stated_peaks_match_sampled_peaks(law) -> None:
    _, _, rd, rdd = dense(law)
    assert law.peak_velocity == pytest.approx(rd.max(), rel=1e-6)
    if isinstance(law, Linear):
        assert law.peak_acceleration == 0.0
    else:
        assert law.peak_acceleration == pytest.approx(np.abs(rdd).max(), rel=1e-6)


def test_clamped_outside_the_interval() -> None:
    for law in LAWS:
        assert law.evaluate(-0.5) == (0.0, 0.0, 0.0)
        assert law.evaluate(law.duration + 1.0) == (1.0, 0.0, 0.0)


def test_quintic_and_cubic_known_values() -> None:
    # r(t_f/2) = 1/2; the cubic's peak rate 3/(2 t_f) and the quintic's 15/(8 t_f) at the middle
    c, q = Cubic(2.0), Quintic(2.0)
    assert c.evaluate(1.0)[:2] == pytest.approx((0.5, 0.75))
    assert q.evaluate(1.0)[:2] == pytest.approx((0.5, 15 / 16))
    assert q.evaluate(1.0)[2] == pytest.approx(0.0, abs=1e-15)


limits = st.tuples(st.floats(0.01, 5.0), st.floats(0.05, 5.0), st.floats(0.05, 20.0))


@pytest.mark.parametrize("cls", [Linear, Cubic, Quintic, Trapezoidal])
@FAST
@given(limits)
def test_minimum_time_puts_one_peak_on_its_limit(cls, lim) -> None:
    D, v_max, a_max = lim
    law = cls.from_limits(D, v_max, a_max)
    assert law.duration == pytest.approx(cls.minimum_time(D, v_max, a_max))
    _, _, rd, rdd = dense(law, 4001)
    v_peak = D * max(rd.max(), law.peak_velocity)
    a_peak = D * max(np.abs(rdd).max(), law.peak_acceleration)
    assert v_peak <= v_max * (1 + 1e-9)
    assert a_peak <= a_max * (1 + 1e-9) or cls is Linear
    on_v = v_peak == pytest.approx(v_max, rel=1e-6)
    on_a = a_peak == pytest.approx(a_max, rel=1e-6)
    assert on_v or on_a
    # minimal: a slightly faster law of the same shape breaks a limit
    faster = law.with_duration(law.duration * (1 - 1e-4))
    assert D * faster.peak_velocity > v_max or D * faster.peak_acceleration > a_max


def test_thesis_eq_4_5_for_the_cubic() -> None:
    # velocity-limited: 3|D|/(2 v) > sqrt(6|D|/a)
    D, v, a = 1.0, 0.5, 100.0
    assert Cubic.minimum_time(D, v, a) == pytest.approx(3 * D / (2 * v))
    law = Cubic.from_limits(D, v, a)
    assert D * law.peak_velocity == pytest.approx(v)
    assert D * law.peak_acceleration < a
    # acceleration-limited
    D, v, a = 1.0, 50.0, 2.0
    assert Cubic.minimum_time(D, v, a) == pytest.approx(math.sqrt(6 * D / a))
    law = Cubic.from_limits(D, v, a)
    assert D * law.peak_acceleration == pytest.approx(a)
    assert D * law.peak_velocity < v


def test_trapezoid_cruise_and_triangular_cases() -> None:
    law = Trapezoidal.from_limits(2.0, 1.0, 2.0)  # D > v²/a: cruise at v, both limits met
    assert 2.0 * law.peak_velocity == pytest.approx(1.0)
    assert 2.0 * law.peak_acceleration == pytest.approx(2.0)
    assert law.duration == pytest.approx(2.0 / 1.0 + 1.0 / 2.0)
    law = Trapezoidal.from_limits(0.1, 1.0, 2.0)  # D < v²/a: triangle, acceleration met
    assert law.blend == 0.5
    assert 0.1 * law.peak_acceleration == pytest.approx(2.0)
    assert 0.1 * law.peak_velocity < 1.0


def test_fastest_law_for_several_coordinates() -> None:
    D = np.array([1.0, -0.2, 0.0, 3.0])
    v = np.array([1.0, 0.1, 1.0, 4.0])
    a = np.array([5.0, 5.0, 1e-3, 5.0])
    law = fastest_timing_law("quintic", D, v, a)
    vel = np.abs(D) * law.peak_velocity
    acc = np.abs(D) * law.peak_acceleration
    assert np.all(vel <= v * (1 + 1e-12)) and np.all(acc <= a * (1 + 1e-12))
    assert np.isclose(vel, v).any() or np.isclose(acc, a).any()
    per_coordinate = [Quintic.minimum_time(abs(d), vi, ai) for d, vi, ai in zip(D, v, a) if d != 0]
    assert law.duration == pytest.approx(max(per_coordinate))


def test_factory_and_shape_kept() -> None:
    assert isinstance(timing_law("cubic", 2.0), Cubic)
    trap = timing_law(Trapezoidal(1.0, 0.1), 3.0)
    assert isinstance(trap, Trapezoidal) and trap.blend == 0.1 and trap.duration == 3.0
    assert timing_law(Quintic, 1.5).duration == 1.5
    assert set(TIMING_LAWS) == {"linear", "cubic", "quintic", "trapezoidal"}


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: Cubic(0.0), "duration"),
        (lambda: Quintic(-1.0), "duration"),
        (lambda: Linear(float("nan")), "duration"),
        (lambda: Trapezoidal(1.0, 0.6), "blend"),
        (lambda: Trapezoidal(1.0, 0.0), "blend"),
        (lambda: Cubic.minimum_time(1.0, 0.0, 1.0), "v_max"),
        (lambda: Cubic.minimum_time(1.0, 1.0, -2.0), "a_max"),
        (lambda: Quintic.minimum_time(0.0, 1.0, 1.0), "zero-length"),
        (lambda: Quintic.minimum_time(float("nan"), 1.0, 1.0), "distance"),
        (lambda: timing_law("septic", 1.0), "linear.*cubic.*quintic.*trapezoidal"),
        (lambda: fastest_timing_law("cubic", [0.0, 0.0], 1.0, 1.0), "zero-length"),
        (lambda: fastest_timing_law("cubic", [1.0, 1.0], [1.0, 0.0], 1.0), "v_max"),
        (lambda: fastest_timing_law("cubic", [1.0, 1.0], [1.0, 1.0, 1.0], 1.0), "v_max"),
        (lambda: Cubic(1.0).evaluate(float("nan")), "t"),
    ],
)
def test_bad_input_is_a_trajectory_error(call, match: str) -> None:
    with pytest.raises(TrajectoryError, match=match):
        call()
    assert issubclass(TrajectoryError, ValueError)
