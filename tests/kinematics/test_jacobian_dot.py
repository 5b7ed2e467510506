"""J̇ and J̇q̇ against Pinocchio and against finite differences of J along q + t q̇."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import CHAIN_IDS, assert_close, pin_for, random_q, robot_for, states  # noqa: E402

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
H = 1e-5
FD_RTOL = 1e-7


def _pin_classical(cid: str, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    pm, pd, fid = pin_for(cid)
    pin.forwardKinematics(pm, pd, q, qd, np.zeros_like(q))
    lin = pin.getFrameClassicalAcceleration(pm, pd, fid, LWA).linear
    ang = pin.getFrameAcceleration(pm, pd, fid, LWA).angular
    return np.concatenate([lin, ang])


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_jdqd_matches_pinocchio_classical_acceleration(cid: str) -> None:
    robot = robot_for(cid)
    for q, qd, *_ in states(cid):
        assert_close(robot.jacobian_dot_qdot(q, qd), _pin_classical(cid, q, qd), f"{cid} J̇q̇")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_jacobian_dot_matches_pinocchio_time_variation(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, fid = pin_for(cid)
    for q, qd, *_ in states(cid):
        pin.computeJointJacobiansTimeVariation(pm, pd, q, qd)
        dJ = pin.getFrameJacobianTimeVariation(pm, pd, fid, LWA)
        Jd = robot.jacobian_dot(q, qd)
        assert_close(Jd, dJ, f"{cid} J̇")
        assert_close(Jd @ qd, robot.jacobian_dot_qdot(q, qd), f"{cid} J̇ q̇ = jdqd")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_jacobian_dot_matches_finite_differences_along_the_motion(cid: str) -> None:
    robot = robot_for(cid)
    for q, qd, *_ in states(cid, count=3):
        Jd_fd = (robot.jacobian(q + H * qd) - robot.jacobian(q - H * qd)) / (2 * H)
        assert_close(robot.jacobian_dot(q, qd), Jd_fd, f"{cid} J̇ vs FD", rtol=FD_RTOL)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), cid=st.sampled_from(["itech", "std7p", "mdh12r"]))
def test_jdqd_is_the_end_acceleration_at_zero_qdd(seed: int, cid: str) -> None:
    """Property: along q(t) = q + t q̇ (q̈ = 0) the end acceleration is J̇q̇: linear part from
    the second difference of the position, angular part from the difference of ω = J q̇."""
    robot = robot_for(cid)
    rng = np.random.default_rng(seed)
    q, qd = random_q(robot, rng), rng.uniform(-2, 2, robot.dof)
    h = 1e-4
    p = [robot.forward_kinematics(q + s * h * qd)[:3, 3] for s in (-1, 0, 1)]
    a_lin = (p[2] - 2 * p[1] + p[0]) / h**2
    w = [robot.jacobian(q + s * H * qd)[3:] @ qd for s in (-1, 1)]
    a_ang = (w[1] - w[0]) / (2 * H)
    out = robot.jacobian_dot_qdot(q, qd)
    assert_close(out[:3], a_lin, "linear J̇q̇ vs FD", rtol=2e-5)
    assert_close(out[3:], a_ang, "angular J̇q̇ vs FD", rtol=FD_RTOL)


def test_jdqd_vanishes_at_rest_and_is_quadratic_in_qdot() -> None:
    robot = robot_for("std7p")
    q, qd, *_ = states("std7p", count=1)[0]
    np.testing.assert_array_equal(robot.jacobian_dot_qdot(q, np.zeros(robot.dof)), 0.0)
    assert_close(robot.jacobian_dot_qdot(q, 3.0 * qd), 9.0 * robot.jacobian_dot_qdot(q, qd),
                 "J̇q̇(3q̇) = 9 J̇q̇(q̇)")
