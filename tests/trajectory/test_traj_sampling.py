"""Sampling helpers: time grids and arrays that agree with single samples."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.errors import TrajectoryError
from armdyn.trajectory import Circle, JointSegment, sample_joint, sample_task, time_grid


def test_time_grid_includes_both_ends() -> None:
    t = time_grid(1.0, 0.25)
    np.testing.assert_allclose(t, [0, 0.25, 0.5, 0.75, 1.0])
    t = time_grid(1.0, 0.3)
    np.testing.assert_allclose(t, [0, 0.3, 0.6, 0.9, 1.0])
    t = time_grid(2.0, 1e-3, start=1.0)
    assert t.size == 2001 and t[0] == 1.0 and t[-1] == 3.0
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(time_grid(0.0, 0.1), [0.0])
    with pytest.raises(TrajectoryError, match="dt"):
        time_grid(1.0, 0.0)


def test_sample_task_matches_single_samples() -> None:
    c = Circle([0.1, 0.2, 0.3], 0.1, normal=[0, 1, 1], duration=1.0)
    t = time_grid(c.duration, 0.1)
    s = sample_task(c, t)
    assert s.position.shape == (t.size, 3) and s.rotation.shape == (t.size, 3, 3)
    for i in (0, 3, t.size - 1):
        one = c.sample(t[i])
        np.testing.assert_array_equal(s.position[i], one.position)
        np.testing.assert_array_equal(s.linear_velocity[i], one.linear_velocity)
        np.testing.assert_array_equal(s.linear_acceleration[i], one.linear_acceleration)
        np.testing.assert_array_equal(s.rotation[i], one.rotation)
    np.testing.assert_allclose(s.speed, np.linalg.norm(s.linear_velocity, axis=1))


def test_sample_joint_shapes() -> None:
    seg = JointSegment([0.0, 1.0, 2.0], [1.0, 0.0, 2.0], "quintic", duration=2.0)
    s = sample_joint(seg, np.linspace(0, 2, 11))
    assert s.q.shape == s.qd.shape == s.qdd.shape == (11, 3)
    np.testing.assert_allclose(s.q[5], [0.5, 0.5, 2.0])


def test_bad_times() -> None:
    c = Circle([0, 0, 0], 0.1, duration=1.0)
    with pytest.raises(TrajectoryError, match="times"):
        sample_task(c, [0.0, np.nan])
    with pytest.raises(TrajectoryError, match="times"):
        sample_task(c, [])
