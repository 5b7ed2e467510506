"""Joint-space segments (thesis eq. 4.1–4.2) and their synchronisation from per-joint limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armdyn.errors import TrajectoryError
from armdyn.trajectory import Cubic, JointSegment, JointTrajectory, Quintic, Trapezoidal, sample_joint, synchronized

QI = np.array([0.1, -0.5, 1.0, 0.0, 0.3, -1.2])
QF = np.array([1.2, 0.5, 1.0, -2.0, 0.35, 0.4])
V = np.array([1.0, 1.0, 2.0, 1.5, 0.01, 3.0])
A = np.array([2.0, 4.0, 2.0, 1.0, 3.0, 9.0])


def test_segment_endpoints_rest_and_protocol() -> None:
    seg = JointSegment(QI, QF, Quintic(2.0))
    assert isinstance(seg, JointTrajectory)
    s0, s1 = seg.sample(0.0), seg.sample(2.0)
    np.testing.assert_allclose(s0.q, QI)
    np.testing.assert_allclose(s1.q, QF)
    for s in (s0, s1, seg.sample(-1.0), seg.sample(5.0)):
        np.testing.assert_allclose(s.qd, 0.0, atol=1e-15)
        np.testing.assert_allclose(s.qdd, 0.0, atol=1e-15)
    np.testing.assert_allclose(seg.sample(-1.0).q, QI)
    np.testing.assert_allclose(seg.sample(5.0).q, QF)


@pytest.mark.parametrize("law", [Cubic(1.7), Quintic(1.7), Trapezoidal(1.7, 0.3)], ids=repr)
@settings(max_examples=40, deadline=None)
@given(tau=st.floats(0.01, 0.99))
def test_segment_derivatives_match_finite_differences(law, tau: float) -> None:
    seg = JointSegment(QI, QF, law)
    t, h = tau * seg.duration, 1e-6
    if any(abs(tau - b) < 1e-4 for b in law.breakpoints):
        return
    s, sp, sm = seg.sample(t), seg.sample(t + h), seg.sample(t - h)
    np.testing.assert_allclose(s.qd, (sp.q - sm.q) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(s.qdd, (sp.qd - sm.qd) / (2 * h), atol=1e-5)
    # every joint lies on the straight line q_i + r D with the same r
    r = (s.q - QI)[0] / (QF - QI)[0]
    np.testing.assert_allclose(s.q, QI + r * (QF - QI), atol=1e-12)


def test_segment_by_name_and_duration() -> None:
    seg = JointSegment([0.0, 1.0], [1.0, 0.0], "cubic", duration=2.0)
    assert seg.duration == 2.0
    assert seg.dof == 2
    with pytest.raises(TrajectoryError, match="duration"):
        JointSegment([0.0], [1.0], "cubic")


@pytest.mark.parametrize("law", ["cubic", "quintic", "linear", "trapezoidal"])
def test_synchronized_slowest_joint_sets_duration_and_meets_its_limit(law: str) -> None:
    seg = synchronized(QI, QF, V, A, law=law)
    t = np.linspace(0.0, seg.duration, 6001)
    s = sample_joint(seg, t)
    np.testing.assert_allclose(s.q[-1], QF, atol=1e-12)  # all joints arrive together
    peak_v = np.abs(s.qd).max(axis=0)
    peak_a = np.abs(s.qdd).max(axis=0)
    assert np.all(peak_v <= V * (1 + 1e-9))
    if law != "linear":
        assert np.all(peak_a <= A * (1 + 1e-9))
    # analytic peaks (dense sampling can miss the exact top by a little)
    at_v = np.isclose(seg.peak_velocity, V, rtol=1e-9)
    at_a = np.isclose(seg.peak_acceleration, A, rtol=1e-9)
    assert (at_v | at_a).any(), "no joint is on a limit: the duration is not minimal"
    # no joint is faster than allowed
    assert np.all(seg.peak_velocity <= V * (1 + 1e-12))
    if law != "linear":
        assert np.all(seg.peak_acceleration <= A * (1 + 1e-12))


@pytest.mark.parametrize("cls", [Cubic, Quintic])
def test_synchronized_duration_is_the_slowest_joints_minimum_time(cls) -> None:
    seg = synchronized(QI, QF, V, A, law=cls)
    per_joint = [cls.minimum_time(abs(d), v, a) for d, v, a in zip(QF - QI, V, A) if d != 0.0]
    assert seg.duration == pytest.approx(max(per_joint))
    slowest = int(np.argmax([cls.minimum_time(abs(d), v, a) if d else 0 for d, v, a in zip(QF - QI, V, A)]))
    assert slowest == 4  # joint 5 moves 0.05 rad at 0.01 rad/s
    assert seg.peak_velocity[slowest] == pytest.approx(V[slowest])


def test_synchronized_trapezoid_is_no_slower_than_needed() -> None:
    seg = synchronized(QI, QF, V, A, law="trapezoidal")
    per_joint = [Trapezoidal.minimum_time(abs(d), v, a) for d, v, a in zip(QF - QI, V, A) if d != 0.0]
    assert seg.duration >= max(per_joint) * (1 - 1e-12)
    faster = JointSegment(QI, QF, seg.law.with_duration(seg.duration * (1 - 1e-4)))
    assert (faster.peak_velocity > V).any() or (faster.peak_acceleration > A).any()


def test_synchronized_scalar_limits() -> None:
    seg = synchronized([0.0, 0.0], [1.0, 2.0], 1.0, 1.0, law="cubic")
    assert seg.duration == pytest.approx(Cubic.minimum_time(2.0, 1.0, 1.0))


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: synchronized(QI, QI, V, A), "zero-length"),
        (lambda: synchronized(QI, QF, V * 0, A), "v_max"),
        (lambda: synchronized(QI, QF, V, -A), "a_max"),
        (lambda: synchronized(QI, QF[:3], V, A), "q_end"),
        (lambda: synchronized(QI, QF, V[:2], A), "v_max"),
        (lambda: synchronized([0.0, np.nan], [1.0, 1.0], 1.0, 1.0), "q_start"),
        (lambda: JointSegment([], [], "cubic", duration=1.0), "q_start"),
        (lambda: JointSegment([0.0], [1.0], "cubic", duration=0.0), "duration"),
    ],
)
def test_bad_input(call, match: str) -> None:
    with pytest.raises(TrajectoryError, match=match):
        call()
