"""Differential inverse kinematics: inverse, pseudo-inverse, damped least squares, transpose."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import assert_close, random_q, robot_for  # noqa: E402

from armdyn.kinematics.rotations import orientation_error_axis_angle
from armdyn.kinematics.velocity_ik import (DLS_EPSILON, DLS_LAMBDA_MAX, dls_damping,
                                           joint_velocities, solve_velocity)
from armdyn.model.dh import DHJoint, model_from_dh
from armdyn.robot import Robot


def _sigma_min(J: np.ndarray) -> float:
    return float(np.linalg.svd(J, compute_uv=False)[-1])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(seed=st.integers(0, 2**32 - 1), method=st.sampled_from(["inverse", "pinv", "dls"]))
def test_square_methods_reproduce_the_twist_away_from_singularities(seed: int, method: str) -> None:
    robot = robot_for("itech")
    rng = np.random.default_rng(seed)
    q = random_q(robot, rng)
    J = robot.jacobian(q)
    assume(_sigma_min(J) > (DLS_EPSILON if method == "dls" else 1e-3))
    v = rng.uniform(-1, 1, 6)
    qd = joint_velocities(robot, q, v, method)
    assert_close(J @ qd, v, f"J q̇ = v ({method})", rtol=1e-9 / _sigma_min(J))


def test_pinv_on_a_redundant_arm_reproduces_the_twist_with_minimum_norm() -> None:
    robot = robot_for("std7r")
    rng = np.random.default_rng(4)
    q = random_q(robot, rng)
    J = robot.jacobian(q)
    v = rng.uniform(-1, 1, 6)
    qd = joint_velocities(robot, q, v, "pinv")
    assert_close(J @ qd, v, "J q̇ = v")
    null = np.linalg.svd(J)[2][-1]  # J null = 0
    assert abs(null @ qd) < 1e-10 * np.linalg.norm(qd)
    # adding any null-space motion only makes q̇ longer
    assert np.linalg.norm(qd + 0.1 * null) > np.linalg.norm(qd)


def test_position_only_uses_the_linear_rows() -> None:
    robot = robot_for("itech")
    q = np.array([0.3, 0.5, -0.4, 0.9, 0.6, 0.2])
    v = np.array([0.1, -0.2, 0.05])
    qd = joint_velocities(robot, q, v, "pinv", position_only=True)
    assert_close(robot.jacobian(q)[:3] @ qd, v, "linear velocity")


def test_dls_equals_pinv_where_sigma_min_exceeds_epsilon() -> None:
    robot = robot_for("itech")
    q = np.array([0.3, 0.5, -0.4, 0.9, 0.6, 0.2])
    J = robot.jacobian(q)
    v = np.linspace(-1, 1, 6)
    eps = 0.5 * _sigma_min(J)
    assert_close(solve_velocity(J, v, "dls", epsilon=eps), np.linalg.solve(J, v), "no damping")


def test_damping_rule() -> None:
    assert dls_damping(DLS_EPSILON) == 0.0
    assert dls_damping(2 * DLS_EPSILON) == 0.0
    assert dls_damping(0.0) == pytest.approx(DLS_LAMBDA_MAX**2)
    assert dls_damping(0.5 * DLS_EPSILON) == pytest.approx(0.75 * DLS_LAMBDA_MAX**2)
    s = np.linspace(0, 0.1, 50)
    lam = [dls_damping(x) for x in s]
    assert all(a >= b for a, b in zip(lam, lam[1:]))  # continuous, decreasing to 0


def _two_link() -> Robot:
    j = dict(mass=1.0, com=(-0.2, 0, 0), inertia=np.diag([0.001, 0.01, 0.01]))
    return Robot(model_from_dh([DHJoint(0.5, 0, 0, 0, **j), DHJoint(0.4, 0, 0, 0, **j)]))


@pytest.mark.parametrize("q2", [1e-3, 1e-6, 0.0])
def test_dls_stays_bounded_at_the_stretched_two_link_arm(q2: float) -> None:
    robot = _two_link()
    q = np.array([0.4, q2])
    J = robot.jacobian(q)[:2]
    v = np.array([np.cos(0.4), np.sin(0.4)])  # along the stretched arm: no joint motion does it
    qd = solve_velocity(J, v, "dls")
    lam = np.sqrt(dls_damping(_sigma_min(J)))
    assert np.linalg.norm(qd) <= np.linalg.norm(v) / (2 * lam) + 1e-12
    assert np.linalg.norm(qd) < 20.0
    if q2 > 0:
        assert np.linalg.norm(solve_velocity(J, v, "pinv")) > 100.0  # what dls avoids
    else:
        with pytest.raises(ValueError, match="singular"):
            solve_velocity(J, v, "inverse")


def test_dls_bounded_at_the_itech_zero_pose() -> None:
    robot = robot_for("itech")
    q = np.zeros(6)
    assert _sigma_min(robot.jacobian(q)) < 1e-12  # shoulder and wrist axes line up
    for v in np.eye(6):
        qd = joint_velocities(robot, q, v, "dls")
        assert np.isfinite(qd).all() and np.linalg.norm(qd) <= 1 / (2 * DLS_LAMBDA_MAX) + 1e-9


def _pose_error(robot: Robot, q: np.ndarray, Td: np.ndarray) -> np.ndarray:
    T = robot.forward_kinematics(q)
    return np.r_[Td[:3, 3] - T[:3, 3], orientation_error_axis_angle(Td[:3, :3], T[:3, :3])]


def test_transpose_method_reduces_the_error() -> None:
    robot = robot_for("itech")
    q_target = np.array([0.3, 0.5, -0.4, 0.9, 0.6, 0.2])
    Td = robot.forward_kinematics(q_target)
    q = q_target + np.array([0.15, -0.1, 0.2, -0.15, 0.1, 0.2])
    errors = []
    for _ in range(400):
        e = _pose_error(robot, q, Td)
        errors.append(np.linalg.norm(e))
        q = q + 0.05 * joint_velocities(robot, q, e, "transpose", gain=[20, 20, 20, 2, 2, 2])
    assert errors[-1] < 0.05 * errors[0]
    assert all(b <= a * (1 + 1e-9) for a, b in zip(errors, errors[1:]))


def test_transpose_is_a_descent_direction() -> None:
    robot = robot_for("std7p")
    rng = np.random.default_rng(0)
    q = random_q(robot, rng)
    e = rng.normal(size=6)
    K = np.diag([3.0, 3, 3, 1, 1, 1])
    qd = joint_velocities(robot, q, e, "transpose", gain=K)
    assert_close(qd, robot.jacobian(q).T @ K @ e, "Jᵀ K e")
    assert e @ K @ robot.jacobian(q) @ qd > 0


def test_bad_inputs() -> None:
    robot = robot_for("std7r")
    q = np.zeros(7)
    with pytest.raises(ValueError, match="square"):
        joint_velocities(robot, q, np.zeros(6), "inverse")
    with pytest.raises(ValueError, match="method"):
        joint_velocities(robot, q, np.zeros(6), "newton")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="twist"):
        joint_velocities(robot, q, np.zeros(5), "pinv")
    with pytest.raises(ValueError, match="twist"):
        joint_velocities(robot, q, [0, 0, np.nan, 0, 0, 0], "dls")
    with pytest.raises(ValueError, match="^q"):
        joint_velocities(robot, np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="gain"):
        joint_velocities(robot, q, np.zeros(6), "transpose", gain=-1.0)
    with pytest.raises(ValueError, match="epsilon"):
        joint_velocities(robot, q, np.zeros(6), "dls", epsilon=0.0)
