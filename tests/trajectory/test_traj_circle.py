"""Circular paths: geometry, derivatives, peak speed, and the thesis's 10 cm / 0.86 m/s circle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armdyn.errors import TrajectoryError
from armdyn.kinematics import rotations as rot
from armdyn.trajectory import Circle, TaskTrajectory, Trapezoidal, plane_basis, sample_task

C = np.array([0.35, -0.05, 0.2])
N = np.array([1.0, 2.0, -0.5])


def circles():
    return [
        Circle(C, 0.1, normal=N, law="quintic", duration=1.5),
        Circle(C, 0.1, normal=N, law="cubic", duration=1.5, direction=-1, start_angle=0.7),
        Circle(C, 0.05, basis=([1, 0, 0], [0.3, 1, 0]), law=Trapezoidal(1.0, 0.2), peak_speed=0.5),
        Circle(C, 0.2, law="linear", duration=2.0, arc=math.pi / 2, direction="cw"),
    ]


CIRCLES = circles()
IDS = ["quintic", "cubic-cw", "trapezoid-basis", "linear-arc"]


@pytest.mark.parametrize("circle", CIRCLES, ids=IDS)
def test_constant_radius_in_its_plane(circle: Circle) -> None:
    assert isinstance(circle, TaskTrajectory)
    s = sample_task(circle, np.linspace(-0.1, circle.duration + 0.1, 501))
    rel = s.position - circle.center
    np.testing.assert_allclose(np.linalg.norm(rel, axis=1), circle.radius, rtol=1e-13)
    np.testing.assert_allclose(rel @ circle.normal, 0.0, atol=1e-15)
    np.testing.assert_allclose(s.linear_velocity @ circle.normal, 0.0, atol=1e-13)
    np.testing.assert_allclose(s.linear_acceleration @ circle.normal, 0.0, atol=1e-12)
    np.testing.assert_allclose(s.rotation, np.tile(circle.rotation, (501, 1, 1)))
    np.testing.assert_allclose(s.angular_velocity, 0.0)


@pytest.mark.parametrize("circle", CIRCLES, ids=IDS)
@pytest.mark.parametrize("tau", [0.04, 0.3, 0.5, 0.66, 0.93])
def test_derivatives_match_finite_differences(circle: Circle, tau: float, task_fd) -> None:
    task_fd(circle, tau * circle.duration)


@pytest.mark.parametrize("circle", CIRCLES, ids=IDS)
def test_start_end_direction_and_arc(circle: Circle) -> None:
    s0, s1 = circle.sample(0.0), circle.sample(circle.duration)
    np.testing.assert_allclose(s0.position, circle.start_position, atol=1e-15)
    np.testing.assert_allclose(s1.position, circle.end_position, atol=1e-14)
    # sense of rotation: (p − c) × v along +n for ccw, −n for cw
    s = circle.sample(0.5 * circle.duration)
    turn = np.cross(s.position - circle.center, s.linear_velocity) @ circle.normal
    sigma = 1.0 if circle in (CIRCLES[0], CIRCLES[2]) else -1.0
    assert math.copysign(1.0, turn) == sigma
    # the distance travelled (integrated speed) is the arc length
    t = np.linspace(0.0, circle.duration, 20001)
    speed = sample_task(circle, t).speed
    travelled = float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t)))  # trapezoid rule
    assert travelled == pytest.approx(circle.arc_length, rel=1e-6)


def test_start_angle_is_measured_from_u_towards_v() -> None:
    c = Circle(C, 0.1, normal=[0, 0, 1], start_angle=math.pi / 2, duration=1.0)
    u, v = c.basis
    np.testing.assert_allclose(u, [1, 0, 0])
    np.testing.assert_allclose(v, [0, 1, 0])
    np.testing.assert_allclose(c.start_position, C + [0, 0.1, 0], atol=1e-15)


@pytest.mark.parametrize("circle", CIRCLES, ids=IDS)
def test_speed_and_centripetal_acceleration(circle: Circle) -> None:
    t = np.linspace(0.0, circle.duration, 801)
    s = sample_task(circle, t)
    e_r = (s.position - circle.center) / circle.radius
    a_radial = np.einsum("ij,ij->i", s.linear_acceleration, e_r)
    np.testing.assert_allclose(a_radial, -s.speed**2 / circle.radius, atol=1e-10)
    np.testing.assert_allclose(np.einsum("ij,ij->i", s.linear_velocity, e_r), 0.0, atol=1e-13)


@pytest.mark.parametrize("law", ["linear", "cubic", "quintic", Trapezoidal(1.0, 0.1), Trapezoidal(1.0, 0.5)],
                         ids=["linear", "cubic", "quintic", "trap0.1", "trap0.5"])
def test_peak_speed_equals_the_asked_speed(law) -> None:
    c = Circle(C, 0.1, normal=N, law=law, peak_speed=0.86)
    s = sample_task(c, np.linspace(0.0, c.duration, 20001))
    assert s.speed.max() == pytest.approx(0.86, rel=1e-7)
    assert c.peak_speed == pytest.approx(0.86, rel=1e-12)
    assert c.peak_acceleration == pytest.approx(s.acceleration_norm.max(), rel=1e-3)


def test_thesis_circle_10cm_at_0_86_m_per_s(capsys) -> None:
    """Thesis §5: 10 cm radius, 0.86 m/s peak speed; it reports 3.99 m/s² reached."""
    lines = []
    for law in ("cubic", "quintic", "trapezoidal"):
        c = Circle([0.0, 0.3, 0.0], 0.10, normal=[1, 0, 0], law=law, peak_speed=0.86)
        s = sample_task(c, np.linspace(0.0, c.duration, 20001))
        assert s.speed.max() == pytest.approx(0.86, rel=1e-7)
        np.testing.assert_allclose(np.linalg.norm(s.position - c.center, axis=1), 0.10, rtol=1e-13)
        # at the instant of peak speed the centripetal part alone is v²/ρ = 7.396 m/s²
        assert s.acceleration_norm.max() >= 0.86**2 / 0.10 * (1 - 1e-6)
        lines.append(
            f"thesis circle, {law:11s}: t_f = {c.duration:.3f} s, peak speed = {s.speed.max():.3f} m/s, "
            f"peak acceleration = {s.acceleration_norm.max():.3f} m/s² (thesis reports 3.99 m/s²)"
        )
    with capsys.disabled():
        print("\n" + "\n".join(lines))


def test_plane_basis_is_orthonormal_and_right_handed() -> None:
    for n in ([0, 0, 1], [1, 0, 0], [1, 1, 1], [-0.2, 0.1, 3.0]):
        u, v = plane_basis(n)
        nn = np.asarray(n, dtype=float) / np.linalg.norm(n)
        np.testing.assert_allclose([u @ u, v @ v, u @ v, u @ nn, v @ nn], [1, 1, 0, 0, 0], atol=1e-15)
        np.testing.assert_allclose(np.cross(u, v), nn, atol=1e-15)


def test_fixed_orientation_is_kept() -> None:
    R = rot.rotation_about_axis([0, 1, 1], 0.4)
    c = Circle(C, 0.1, duration=1.0, rotation=R)
    np.testing.assert_allclose(c.sample(0.3).rotation, R)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(radius=0.0, duration=1.0), "radius"),
        (dict(radius=-0.1, duration=1.0), "radius"),
        (dict(radius=0.1, duration=0.0), "duration"),
        (dict(radius=0.1, peak_speed=-1.0), "peak_speed"),
        (dict(radius=0.1), "duration"),
        (dict(radius=0.1, duration=1.0, peak_speed=1.0), "not both"),
        (dict(radius=0.1, duration=1.0, normal=[0, 0, 0]), "normal"),
        (dict(radius=0.1, duration=1.0, basis=([1, 0, 0], [2, 0, 0])), "parallel"),
        (dict(radius=0.1, duration=1.0, normal=[0, 0, 1], basis=([1, 0, 0], [0, 1, 0])), "not both"),
        (dict(radius=float("nan"), duration=1.0), "radius"),
        (dict(radius=0.1, duration=1.0, direction=2), "direction"),
        (dict(radius=0.1, duration=1.0, arc=0.0), "arc"),
        (dict(radius=0.1, duration=1.0, rotation=np.diag([1.0, 1.0, -1.0])), "rotation"),
    ],
)
def test_bad_input(kwargs: dict, match: str) -> None:
    with pytest.raises(TrajectoryError, match=match):
        Circle(C, **kwargs)
