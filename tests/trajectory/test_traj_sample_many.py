"""Vectorised sampling: every ``sample_many`` / ``evaluate_many`` equals the loop of ``sample`` /
``evaluate`` to 1e-12, including times before 0, after the end and exactly at phase boundaries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armdyn.errors import TrajectoryError
from armdyn.experiments.build import build
from armdyn.experiments.scenario import load_scenario
from armdyn.kinematics import rotations as rot
from armdyn.trajectory import (
    Circle,
    Cubic,
    Hold,
    JointSamples,
    JointSegment,
    Linear,
    LineSegment,
    Quintic,
    TaskSamples,
    TaskSequence,
    TimingLaw,
    Trapezoidal,
    pick_and_place,
    sample_joint,
    sample_task,
    synchronized,
)

ATOL = 1e-12
TASK_FIELDS = ("position", "rotation", "linear_velocity", "angular_velocity", "linear_acceleration",
               "angular_acceleration")


def grid(duration: float, boundaries: tuple[float, ...] = (), n: int = 257) -> np.ndarray:
    """Times over [−0.3, duration + 0.3] [s] plus 0, the end, the boundaries and their neighbours."""
    base = np.linspace(-0.3, duration + 0.3, n)
    marks = np.array([0.0, duration, *boundaries])
    near = np.concatenate([marks, np.nextafter(marks, -np.inf), np.nextafter(marks, np.inf)])
    return np.concatenate([base, near, [-1e9, 1e9]])


def assert_task_equal(traj, t: np.ndarray) -> None:
    batch = traj.sample_many(t)
    assert isinstance(batch, TaskSamples)
    np.testing.assert_array_equal(batch.t, t)
    n = t.size
    for field in TASK_FIELDS:
        got = getattr(batch, field)
        want = np.array([getattr(traj.sample(float(ti)), field) for ti in t])
        assert got.shape == ((n, 3, 3) if field == "rotation" else (n, 3)), field
        np.testing.assert_allclose(got, want, rtol=0.0, atol=ATOL, err_msg=field)


def assert_joint_equal(traj, t: np.ndarray) -> None:
    batch = traj.sample_many(t)
    assert isinstance(batch, JointSamples)
    for field in ("q", "qd", "qdd"):
        want = np.array([getattr(traj.sample(float(ti)), field) for ti in t])
        np.testing.assert_allclose(getattr(batch, field), want, rtol=0.0, atol=ATOL, err_msg=field)


LAWS: list[TimingLaw] = [Linear(1.3), Cubic(0.7), Quintic(2.1), Trapezoidal(1.5, 0.2),
                         Trapezoidal(0.9, 0.5)]


@pytest.mark.parametrize("law", LAWS, ids=repr)
def test_evaluate_many_equals_evaluate(law: TimingLaw) -> None:
    tf = law.duration
    t = grid(tf, tuple(b * tf for b in law.breakpoints))
    r, rd, rdd = law.evaluate_many(t)
    want = np.array([law.evaluate(float(ti)) for ti in t])
    np.testing.assert_allclose(np.stack([r, rd, rdd], axis=1), want, rtol=0.0, atol=ATOL)


def test_evaluate_many_refuses_bad_times() -> None:
    with pytest.raises(TrajectoryError, match="times"):
        Cubic(1.0).evaluate_many([0.1, float("nan")])
    with pytest.raises(TrajectoryError, match="times"):
        Cubic(1.0).evaluate_many(np.zeros((2, 2)))


def test_default_shape_many_loops_over_shape() -> None:
    class Sine(TimingLaw):  # a user law without its own shape_many
        name = "sine"

        def shape(self, tau: float) -> tuple[float, float, float]:
            return (0.5 - 0.5 * math.cos(math.pi * tau), 0.5 * math.pi * math.sin(math.pi * tau),
                    0.5 * math.pi**2 * math.cos(math.pi * tau))

        velocity_factor = 0.5 * math.pi  # type: ignore[assignment]
        acceleration_factor = 0.5 * math.pi**2  # type: ignore[assignment]

        def with_duration(self, duration: float) -> TimingLaw:
            return Sine(duration)

    law = Sine(1.2)
    t = grid(1.2)
    np.testing.assert_allclose(np.stack(law.evaluate_many(t), axis=1),
                               [law.evaluate(float(x)) for x in t], rtol=0.0, atol=ATOL)


R0 = rot.rot_y(np.pi / 2)
R1 = rot.rot_z(0.8) @ rot.rot_x(-0.4) @ R0


@pytest.mark.parametrize("law", ["linear", "cubic", "quintic", Trapezoidal(1.0, 0.3)], ids=repr)
@pytest.mark.parametrize("orientation", ["slerp", "euler"])
def test_line_segment(law, orientation: str) -> None:
    seg = LineSegment([0.3, 0.1, 0.2], R0, [0.45, -0.1, 0.05], R1, duration=1.1, law=law,
                      orientation=orientation)  # type: ignore[arg-type]
    assert_task_equal(seg, grid(seg.duration, tuple(b * seg.duration for b in seg.law.breakpoints)))


@pytest.mark.parametrize("seq", ["ZYZ", "XYZ", "ZYX"])
def test_line_segment_from_pose_vectors(seq: str) -> None:
    seg = LineSegment.from_pose_vectors([0.3, 0.0, 0.2, 0.1, 0.9, -0.3], [0.4, 0.1, 0.1, 1.2, 0.4, 0.6],
                                        euler_sequence=seq, duration=0.8, law="quintic")
    assert_task_equal(seg, grid(seg.duration))


def test_line_segment_without_rotation_and_tiny_rotation() -> None:
    still = LineSegment([0, 0, 0], R0, [0.1, 0, 0], R0, duration=0.5)
    tiny = LineSegment([0, 0, 0], R0, [0.1, 0, 0], R0 @ rot.rot_z(1e-7), duration=0.5)
    half_turn = LineSegment([0, 0, 0], R0, [0.1, 0, 0], R0 @ rot.rot_x(math.pi - 1e-9), duration=0.5)
    for seg in (still, tiny, half_turn):
        assert_task_equal(seg, grid(seg.duration))


def test_hold() -> None:
    h = Hold(rot.homogeneous(R1, [0.3, -0.2, 0.1]), 0.6)
    assert_task_equal(h, grid(h.duration))


@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("law", ["quintic", "cubic", Trapezoidal(1.0, 0.25)], ids=repr)
def test_circle(direction: int, law) -> None:
    c = Circle([0.4, 0.0, 0.1], 0.05, normal=[1.0, 0.2, 0.1], start_angle=0.3,
               direction=direction,  # type: ignore[arg-type]
               arc=1.5 * math.pi, law=law, peak_speed=0.86, rotation=R1)
    assert_task_equal(c, grid(c.duration, tuple(b * c.duration for b in c.law.breakpoints)))


def test_joint_segment() -> None:
    for seg in (JointSegment([0.1, -0.4, 0.3], [0.9, 0.2, -0.5], "quintic", 1.7),
                synchronized([0.0, 0.5], [1.0, -0.5], [1.0, 2.0], [3.0, 3.0], "trapezoidal"),
                JointSegment([0.2], [0.2], Linear(0.4))):
        assert_joint_equal(seg, grid(seg.duration, tuple(b * seg.duration for b in seg.law.breakpoints)))
        via = sample_joint(seg, np.linspace(0.0, seg.duration, 7))
        assert via.q.shape == (7, seg.dof)


START = rot.homogeneous(R0, [0.35, 0.0, 0.0])
OBJECT = rot.homogeneous(rot.rot_z(0.5) @ R0, [0.45, 0.15, 0.1])
TARGET = rot.homogeneous(rot.rot_z(-0.4) @ R0, [0.45, -0.2, 0.05])


@pytest.mark.parametrize("orientation", ["slerp", "euler"])
def test_pick_and_place(orientation: str) -> None:
    seq = pick_and_place(START, OBJECT, TARGET, approach_offset=[-0.06, 0.0, 0.0], v_max=0.3, a_max=1.0,
                         omega_max=1.0, alpha_max=3.0, grasp_time=0.4, release_time=0.3,
                         orientation=orientation)  # type: ignore[arg-type]
    bounds = tuple(seq.start_times) + tuple(p.end for p in seq.phases)
    assert_task_equal(seq, grid(seq.duration, bounds, n=401))


def test_sequence_with_dwells_and_a_foreign_segment() -> None:
    class OnlySample:  # a task trajectory without sample_many: sampled one time at a time
        def __init__(self, inner: Hold) -> None:
            self._inner = inner
            self.duration = inner.duration

        def sample(self, t: float):  # noqa: ANN201
            return self._inner.sample(t)

    line = LineSegment([0.3, 0.0, 0.2], R0, [0.4, 0.0, 0.2], R1, duration=0.9)
    circle = Circle([0.4, 0.05, 0.2], 0.05, start_angle=-math.pi / 2, duration=1.3, rotation=R1)
    end = circle.sample(circle.duration)
    foreign = OnlySample(Hold(end.pose, 0.25))
    seq = TaskSequence([("line", line), ("circle", circle), ("rest", foreign)], dwell=[0.2, 0.1])
    bounds = tuple(seq.start_times) + tuple(p.end for p in seq.phases)
    assert_task_equal(seq, grid(seq.duration, bounds))


def test_bundled_circle_scenario_reference() -> None:
    reference = build(load_scenario("circle")).reference
    bounds = tuple(reference.start_times) + tuple(p.end for p in reference.phases)
    t = np.concatenate([grid(reference.duration, bounds, n=2001),
                        np.arange(0.0, reference.duration + 0.05, 1e-3)])
    assert_task_equal(reference, t)


def test_sample_task_uses_sample_many_and_matches_the_loop() -> None:
    seg = LineSegment([0.3, 0.1, 0.2], R0, [0.45, -0.1, 0.05], R1, duration=1.1)
    t = grid(seg.duration, n=33)
    batch = sample_task(seg, t)
    for field in TASK_FIELDS:
        want = np.array([getattr(seg.sample(float(ti)), field) for ti in t])
        np.testing.assert_allclose(getattr(batch, field), want, rtol=0.0, atol=ATOL)
    with pytest.raises(TrajectoryError, match="times"):
        seg.sample_many([])
    with pytest.raises(TrajectoryError, match="times"):
        Hold(START, 1.0).sample_many([0.0, float("inf")])
