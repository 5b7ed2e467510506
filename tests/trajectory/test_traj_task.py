"""Task-space straight segments: Euler-angle (thesis eq. 4.6–4.8) and geodesic interpolation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as ScipyRotation

from armdyn.errors import TrajectoryError
from armdyn.kinematics import rotations as rot
from armdyn.trajectory import Hold, LineSegment, Quintic, TaskTrajectory, Trapezoidal, euler_reference, sample_task

P0 = np.array([0.3, -0.1, 0.2])
P1 = np.array([0.1, 0.25, 0.35])


def R_random(seed: int) -> np.ndarray:
    return ScipyRotation.random(random_state=seed).as_matrix()


def segments():
    R0, R1 = R_random(1), R_random(2)
    out = []
    for law in ("cubic", "quintic", Trapezoidal(1.0, 0.3)):
        out.append(LineSegment(P0, R0, P1, R1, duration=1.4, law=law, orientation="slerp"))
        for seq in rot.SUPPORTED_EULER_SEQUENCES:
            out.append(LineSegment(P0, R0, P1, R1, duration=1.4, law=law, orientation="euler", euler_sequence=seq))
    return out


SEGMENTS = segments()
SEG_IDS = [f"{s.orientation}-{s.euler_sequence if s.orientation == 'euler' else ''}-{type(s.law).__name__}" for s in SEGMENTS]


@pytest.mark.parametrize("seg", SEGMENTS, ids=SEG_IDS)
def test_endpoints_and_rest(seg: LineSegment) -> None:
    assert isinstance(seg, TaskTrajectory)
    s0, s1 = seg.sample(0.0), seg.sample(seg.duration)
    np.testing.assert_allclose(s0.position, P0, atol=1e-15)
    np.testing.assert_allclose(s1.position, P1, atol=1e-15)
    np.testing.assert_allclose(s0.rotation, R_random(1), atol=1e-12)
    np.testing.assert_allclose(s1.rotation, R_random(2), atol=1e-12)
    for s in (s0, s1, seg.sample(-0.2), seg.sample(9.0)):
        np.testing.assert_allclose(s.twist, 0.0, atol=1e-15)


@pytest.mark.parametrize("seg", SEGMENTS, ids=SEG_IDS)
@pytest.mark.parametrize("tau", [0.03, 0.21, 0.5, 0.77, 0.96])
def test_derivatives_match_finite_differences(seg: LineSegment, tau: float, task_fd) -> None:
    task_fd(seg, tau * seg.duration)


@pytest.mark.parametrize("seg", SEGMENTS, ids=SEG_IDS)
def test_position_on_the_straight_line(seg: LineSegment) -> None:
    s = sample_task(seg, np.linspace(0, seg.duration, 101))
    d = (P1 - P0) / np.linalg.norm(P1 - P0)
    off = s.position - P0
    np.testing.assert_allclose(off - np.outer(off @ d, d), 0.0, atol=1e-14)


def test_slerp_turns_about_one_axis_at_the_law_rate() -> None:
    R0, R1 = R_random(3), R_random(4)
    seg = LineSegment(P0, R0, P1, R1, duration=2.0, law="quintic")
    theta = rot.geodesic_angle(R0, R1)
    law = Quintic(2.0)
    axis = None
    for t in np.linspace(0.05, 1.95, 9):
        s = seg.sample(t)
        r, rd, _ = law.evaluate(t)
        assert rot.geodesic_angle(R0, s.rotation) == pytest.approx(r * theta, abs=1e-10)
        assert rot.geodesic_angle(s.rotation, R1) == pytest.approx((1 - r) * theta, abs=1e-10)
        assert np.linalg.norm(s.angular_velocity) == pytest.approx(rd * theta, rel=1e-12)
        k = s.angular_velocity / np.linalg.norm(s.angular_velocity)
        if axis is not None:
            np.testing.assert_allclose(k, axis, atol=1e-12)
        axis = k
    # and agrees with quaternion slerp at the progress r
    q0, q1 = rot.rotation_to_quaternion(R0), rot.rotation_to_quaternion(R1)
    r = law.evaluate(0.8)[0]
    np.testing.assert_allclose(seg.sample(0.8).rotation, rot.quaternion_to_rotation(rot.slerp(q0, q1, r)), atol=1e-12)


@pytest.mark.parametrize("seq", rot.SUPPORTED_EULER_SEQUENCES)
def test_euler_angles_are_linear_in_r_thesis_eq_4_8(seq: str) -> None:
    x0 = np.array([0.3, -0.1, 0.2, 0.2, 0.6, -0.4])
    x1 = np.array([0.1, 0.25, 0.35, 1.1, 1.0, 0.7])
    seg = LineSegment.from_pose_vectors(x0, x1, euler_sequence=seq, duration=1.5, law="cubic")
    law = seg.law
    for t in (0.0, 0.4, 0.75, 1.5):
        r, rd, rdd = law.evaluate(t)
        phi, phid, phidd = seg.euler(t)
        np.testing.assert_allclose(phi, x0[3:] + r * (x1[3:] - x0[3:]), atol=1e-15)
        np.testing.assert_allclose(phid, rd * (x1[3:] - x0[3:]), atol=1e-15)
        np.testing.assert_allclose(phidd, rdd * (x1[3:] - x0[3:]), atol=1e-15)
        s = seg.sample(t)
        np.testing.assert_allclose(s.rotation, rot.euler_to_rotation(phi, seq), atol=1e-15)
        # the generic converter recovers the same angles and rates (on the standard branch)
        e = euler_reference(s, seq)
        np.testing.assert_allclose(e[0], phi, atol=1e-12)
        np.testing.assert_allclose(e[1], phid, atol=1e-10)
        np.testing.assert_allclose(e[2], phidd, atol=1e-9)


def test_euler_interpolation_takes_the_short_way_around_the_wrap() -> None:
    R0, R1 = rot.rot_z(3.0), rot.rot_z(-3.0)  # 0.283 rad apart through ±π
    seg = LineSegment(P0, R0, P1, R1, duration=1.0, orientation="euler", euler_sequence="ZYX")
    assert rot.geodesic_angle(R0, seg.sample(0.5).rotation) == pytest.approx((2 * math.pi - 6.0) / 2, abs=1e-12)
    np.testing.assert_allclose(seg.sample(1.0).rotation, R1, atol=1e-12)


def test_euler_and_slerp_differ_in_general_but_share_ends() -> None:
    R0, R1 = R_random(7), R_random(8)
    a = LineSegment(P0, R0, P1, R1, duration=1.0, orientation="slerp")
    b = LineSegment(P0, R0, P1, R1, duration=1.0, orientation="euler")
    assert rot.geodesic_angle(a.sample(0.5).rotation, b.sample(0.5).rotation) > 1e-3
    with pytest.raises(TrajectoryError, match="slerp"):
        a.euler(0.5)


def test_linear_limits_are_met_exactly() -> None:
    R = R_random(5)
    seg = LineSegment(P0, R, P1, R, v_max=0.3, a_max=100.0, law="quintic")
    s = sample_task(seg, np.linspace(0, seg.duration, 4001))
    assert s.speed.max() == pytest.approx(0.3, rel=1e-6)
    assert seg.peak_speed == pytest.approx(0.3)
    seg = LineSegment(P0, R, P1, R, v_max=100.0, a_max=0.5, law="quintic")
    s = sample_task(seg, np.linspace(0, seg.duration, 4001))
    assert s.acceleration_norm.max() == pytest.approx(0.5, rel=1e-5)
    assert s.speed.max() < 100.0


def test_angular_limits_bind_a_pure_rotation() -> None:
    R0, R1 = np.eye(3), rot.rotation_about_axis([1, 1, 0], 2.0)
    seg = LineSegment(P0, R0, P0, R1, omega_max=0.5, alpha_max=10.0, law="cubic")
    s = sample_task(seg, np.linspace(0, seg.duration, 4001))
    w = np.linalg.norm(s.angular_velocity, axis=1)
    assert w.max() == pytest.approx(0.5, rel=1e-6)
    np.testing.assert_allclose(s.position, np.tile(P0, (4001, 1)))
    # with both, the slower of translation and rotation wins
    seg2 = LineSegment(P0, R0, P1, R1, v_max=10.0, a_max=100.0, omega_max=0.5, alpha_max=10.0, law="cubic")
    assert seg2.duration == pytest.approx(seg.duration)


def test_hold() -> None:
    T = rot.homogeneous(R_random(9), P1)
    h = Hold(T, 0.7)
    assert isinstance(h, TaskTrajectory)
    s = h.sample(0.3)
    np.testing.assert_allclose(s.pose, T)
    np.testing.assert_allclose(s.acceleration, 0.0)
    s.position[0] = 99.0  # samples are copies
    assert h.sample(0.1).position[0] == P1[0]


def test_euler_reference_refuses_singular_orientation() -> None:
    s = Hold(rot.homogeneous(np.eye(3), P0), 1.0).sample(0.0)
    with pytest.raises(TrajectoryError, match="singular"):
        euler_reference(s, "ZYZ")  # identity is ZYZ's θ = 0
    phi, phid, phidd = euler_reference(s, "ZYX")
    np.testing.assert_allclose(phi, 0.0)


R = np.eye(3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R, duration=0.0), "duration"),
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R, duration=-1.0), "duration"),
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R), "duration"),
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R, duration=1.0, v_max=1.0, a_max=1.0), "not both"),
        (dict(p_start=P0, R_start=R, p_end=P0, R_end=R, v_max=1.0, a_max=1.0), "zero-length"),
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R, v_max=0.0, a_max=1.0), "v_max"),
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R, v_max=1.0), "a_max"),
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R, omega_max=1.0, alpha_max=1.0), "v_max"),
        (dict(p_start=[0, np.nan, 0], R_start=R, p_end=P1, R_end=R, duration=1.0), "p_start"),
        (dict(p_start=P0, R_start=2 * R, p_end=P1, R_end=R, duration=1.0), "R_start"),
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R, duration=1.0, orientation="lerp"), "orientation"),
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R, duration=1.0, orientation="euler",
              euler_sequence="XZX"), "ZYZ.*XYZ.*ZYX"),
        (dict(p_start=P0, R_start=R, p_end=P1, R_end=R, duration=1.0, law="septic"), "law"),
    ],
)
def test_bad_input(kwargs: dict, match: str) -> None:
    with pytest.raises(TrajectoryError, match=match):
        LineSegment(**kwargs)


def test_hold_bad_input() -> None:
    with pytest.raises(TrajectoryError, match="duration"):
        Hold(np.eye(4), 0.0)
    with pytest.raises(TrajectoryError, match="pose"):
        Hold(np.eye(3), 1.0)
