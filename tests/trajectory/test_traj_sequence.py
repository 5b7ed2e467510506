"""Segment sequences with dwell times, and the pick-and-place reference (thesis §5.4)."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.errors import TrajectoryError
from armdyn.kinematics import rotations as rot
from armdyn.trajectory import (
    Circle,
    Hold,
    LineSegment,
    Sequence,
    TaskSequence,
    TaskTrajectory,
    pick_and_place,
    sample_task,
)

R_START = rot.rot_y(np.pi / 2)
START = rot.homogeneous(R_START, [0.35, 0.0, 0.0])
OBJECT = rot.homogeneous(rot.rot_z(0.5) @ R_START, [0.45, 0.15, 0.1])
TARGET = rot.homogeneous(rot.rot_z(-0.4) @ R_START, [0.45, -0.2, 0.05])
OFFSET = np.array([-0.06, 0.0, 0.0])  # "above" = against gravity, which is +x for the ITECH arm


def pnp(**kw) -> TaskSequence:
    args = dict(approach_offset=OFFSET, v_max=0.3, a_max=1.0, omega_max=1.0, alpha_max=3.0, grasp_time=0.4,
                release_time=0.3)
    args.update(kw)
    return pick_and_place(START, OBJECT, TARGET, **args)


def test_pick_and_place_phases_and_times() -> None:
    seq = pnp()
    assert isinstance(seq, TaskTrajectory)
    assert seq.names == ["approach", "descend", "grasp", "lift", "carry", "lower", "release", "retreat", "return"]
    starts = seq.start_times
    assert starts[0] == 0.0
    ends = [seq.interval(n)[1] for n in seq.names]
    np.testing.assert_allclose(starts[1:], ends[:-1])
    assert seq.duration == pytest.approx(ends[-1])
    assert seq.interval("grasp")[1] - seq.interval("grasp")[0] == pytest.approx(0.4)
    assert seq.phase_at(np.mean(seq.interval("carry"))).name == "carry"
    assert seq.phase_at(seq.interval("carry")[0]).name == "carry"  # a boundary belongs to the later phase
    # the waypoints are visited
    np.testing.assert_allclose(seq.sample(seq.interval("grasp")[0]).pose, OBJECT, atol=1e-12)
    np.testing.assert_allclose(seq.sample(seq.interval("release")[0]).pose, TARGET, atol=1e-12)
    np.testing.assert_allclose(seq.sample(seq.interval("carry")[0]).position, OBJECT[:3, 3] + OFFSET, atol=1e-12)
    np.testing.assert_allclose(seq.sample(seq.duration).pose, START, atol=1e-12)
    np.testing.assert_allclose(seq.sample(seq.duration + 5).pose, START, atol=1e-12)
    np.testing.assert_allclose(seq.sample(-1.0).pose, START, atol=1e-12)


def test_pick_and_place_respects_limits_and_is_continuous() -> None:
    seq = pnp()
    dt = 1e-3
    s = sample_task(seq, np.arange(0.0, seq.duration, dt))
    assert s.speed.max() <= 0.3 * (1 + 1e-9)
    assert s.acceleration_norm.max() <= 1.0 * (1 + 1e-9)
    assert np.linalg.norm(s.angular_velocity, axis=1).max() <= 1.0 * (1 + 1e-9)
    # continuity: steps bounded by the speed limit, and the velocity (quintic laws) by the accel limit
    steps = np.linalg.norm(np.diff(s.position, axis=0), axis=1)
    assert steps.max() <= 0.3 * dt * (1 + 1e-6)
    dv = np.linalg.norm(np.diff(s.linear_velocity, axis=0), axis=1)
    assert dv.max() <= 1.0 * dt * (1 + 1e-6)
    turns = [rot.geodesic_angle(a, b) for a, b in zip(s.rotation[:-1], s.rotation[1:])]
    assert max(turns) <= 1.0 * dt * (1 + 1e-6)
    # the dwells rest
    for name in ("grasp", "release"):
        a, b = seq.interval(name)
        mid = seq.sample(0.5 * (a + b))
        np.testing.assert_allclose(mid.twist, 0.0)
        np.testing.assert_allclose(mid.acceleration, 0.0)


def test_derivatives_inside_phases_match_finite_differences(task_fd) -> None:
    seq = pnp(law="cubic")
    for phase in seq.phases:
        for frac in (0.2, 0.6):
            task_fd(seq, phase.start + frac * phase.duration)


def test_payload_interval_is_from_grasp_to_release() -> None:
    seq = pnp()
    t_attach, t_detach = seq.interval("grasp")[1], seq.interval("release")[0]
    assert seq.interval("lift")[0] == pytest.approx(t_attach)
    assert seq.interval("lower")[1] == pytest.approx(t_detach)
    assert t_attach < seq.interval("carry")[0] < seq.interval("carry")[1] < t_detach


def test_pick_and_place_without_offset_or_dwells() -> None:
    seq = pnp(approach_offset=[0, 0, 0], grasp_time=0.0, release_time=0.0, orientation="euler",
              euler_sequence="ZYX")
    assert seq.names == ["approach", "carry", "return"]


def test_dwell_arguments_and_names() -> None:
    T0 = rot.homogeneous(np.eye(3), [0.0, 0.0, 0.0])
    a = LineSegment([0, 0, 0], np.eye(3), [0.1, 0, 0], np.eye(3), duration=1.0)
    b = LineSegment([0.1, 0, 0], np.eye(3), [0.1, 0.1, 0], rot.rot_z(0.3), duration=0.5)
    seq = Sequence([("a", a), ("b", b)], dwell=0.25)
    assert seq.names == ["a", "a:dwell", "b"]
    assert seq.duration == pytest.approx(1.75)
    assert seq.phase("a:dwell").dwell
    seq = TaskSequence([a, b], dwell=[0.1, 0.2])
    assert seq.names == ["segment_0", "segment_0:dwell", "segment_1", "segment_1:dwell"]
    assert seq.duration == pytest.approx(1.8)
    np.testing.assert_allclose(seq.sample(1.75).rotation, rot.rot_z(0.3), atol=1e-12)
    seq = TaskSequence([Hold(T0, 0.5), a])
    assert seq.interval("segment_1") == (0.5, 1.5)


def test_a_line_then_a_circle() -> None:
    circle = Circle([0.4, 0.0, 0.2], 0.1, normal=[1, 0, 0], peak_speed=0.86)
    start = rot.homogeneous(np.eye(3), [0.3, 0.0, 0.0])
    line = LineSegment(start[:3, 3], np.eye(3), circle.start_position, circle.rotation, v_max=0.5, a_max=2.0)
    seq = TaskSequence([("to_start", line), ("circle", circle)], dwell=[0.5, 0.0])
    s = sample_task(seq, np.linspace(0, seq.duration, 3001))
    assert s.speed.max() == pytest.approx(0.86, rel=1e-4)
    np.testing.assert_allclose(s.position[-1], circle.end_position, atol=1e-12)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: TaskSequence([]), "at least one"),
        (lambda: TaskSequence([object()]), "not a task trajectory"),
        (lambda: TaskSequence([Hold(np.eye(4), 1.0), Hold(rot.homogeneous(np.eye(3), [0, 0, 0.1]), 1.0)]),
         "does not start where"),
        (lambda: TaskSequence([("x", Hold(np.eye(4), 1.0)), ("x", Hold(np.eye(4), 1.0))]), "unique"),
        (lambda: TaskSequence([Hold(np.eye(4), 1.0)] * 3, dwell=[1.0]), "dwell"),
        (lambda: TaskSequence([Hold(np.eye(4), 1.0)] * 2, dwell=-1.0), "dwell"),
        (lambda: TaskSequence([Hold(np.eye(4), 1.0)] * 2, dwell=float("nan")), "dwell"),
        (lambda: pnp(v_max=0.0), "v_max"),
        (lambda: pnp(grasp_time=float("nan")), "grasp_time"),
        (lambda: pnp().interval("drop"), "carry"),
    ],
)
def test_bad_input(call, match: str) -> None:
    with pytest.raises(TrajectoryError, match=match):
        call()
