"""Shared finite-difference checks for trajectory tests."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest


def _vee(W: np.ndarray) -> np.ndarray:
    return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])


def check_task_derivatives(traj, t: float, h: float = 1e-5, rtol: float = 1e-6) -> None:
    """Compare a TaskTrajectory's analytic derivatives at ``t`` with central differences.

    v against Δp, a against Δv and against the second difference of p, ω against
    vee(Ṙ Rᵀ) from ΔR, ω̇ against Δω. Tolerances scale with the size of the quantity.
    """
    s0, sp, sm = traj.sample(t), traj.sample(t + h), traj.sample(t - h)
    v_fd = (sp.position - sm.position) / (2 * h)
    a_fd = (sp.linear_velocity - sm.linear_velocity) / (2 * h)
    a_fd2 = (sp.position - 2 * s0.position + sm.position) / h**2
    w_fd = _vee(((sp.rotation - sm.rotation) / (2 * h)) @ s0.rotation.T)
    wd_fd = (sp.angular_velocity - sm.angular_velocity) / (2 * h)

    def close(analytic: np.ndarray, numeric: np.ndarray, what: str, atol: float) -> None:
        scale = max(1.0, float(np.linalg.norm(analytic)))
        np.testing.assert_allclose(analytic, numeric, atol=atol * scale, rtol=0, err_msg=f"{what} at t={t}")

    close(s0.linear_velocity, v_fd, "linear velocity", rtol)
    close(s0.linear_acceleration, a_fd, "linear acceleration", rtol)
    close(s0.linear_acceleration, a_fd2, "linear acceleration (2nd difference)", 1e-3)
    close(s0.angular_velocity, w_fd, "angular velocity", rtol)
    close(s0.angular_acceleration, wd_fd, "angular acceleration", rtol)


@pytest.fixture
def task_fd() -> Callable[..., None]:
    """The finite-difference checker :func:`check_task_derivatives`."""
    return check_task_derivatives
