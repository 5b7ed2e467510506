"""Analytic Jacobian J_A = T_A(φ)⁻¹ J against finite differences of the pose vector."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import assert_close, random_q, robot_for  # noqa: E402

from armdyn.kinematics.analytic import (analytic_jacobian, analytic_jacobian_dot_qdot,
                                        end_pose_vector, euler_rates)
from armdyn.kinematics.rotations import euler_to_rotation, rotation_to_euler

SEQS = ["ZYZ", "XYZ", "ZYX"]
H = 1e-6


def _gimbal(seq: str, phi: np.ndarray) -> float:
    return abs(np.sin(phi[1])) if seq == "ZYZ" else abs(np.cos(phi[1]))


def _wrap(d: np.ndarray) -> np.ndarray:
    return (d + np.pi) % (2 * np.pi) - np.pi


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), seq=st.sampled_from(SEQS),
       cid=st.sampled_from(["itech", "std7p", "mdh6r"]))
def test_analytic_jacobian_is_the_derivative_of_the_pose_vector(seed: int, seq: str,
                                                                cid: str) -> None:
    robot = robot_for(cid)
    rng = np.random.default_rng(seed)
    q = random_q(robot, rng)
    phi = end_pose_vector(robot, q, seq)[3:]
    assume(_gimbal(seq, phi) > 0.05 and np.abs(np.abs(phi[[0, 2]]) - np.pi).min() > 1e-3)
    JA = analytic_jacobian(robot, q, seq)
    cols = []
    for e in np.eye(robot.dof):
        xp, xm = end_pose_vector(robot, q + H * e, seq), end_pose_vector(robot, q - H * e, seq)
        cols.append(np.r_[xp[:3] - xm[:3], _wrap(xp[3:] - xm[3:])] / (2 * H))
    fd = np.column_stack(cols)
    scale = 1.0 / _gimbal(seq, phi) ** 2
    assert_close(JA, fd, f"J_A {seq}", rtol=1e-6 * scale)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), seq=st.sampled_from(SEQS))
def test_analytic_jdqd_is_the_pose_acceleration_at_zero_qdd(seed: int, seq: str) -> None:
    robot = robot_for("itech")
    rng = np.random.default_rng(seed)
    q, qd = random_q(robot, rng), rng.uniform(-1, 1, 6)
    phi = end_pose_vector(robot, q, seq)[3:]
    assume(_gimbal(seq, phi) > 0.1 and np.abs(np.abs(phi[[0, 2]]) - np.pi).min() > 1e-2)
    h = 1e-4
    x = [end_pose_vector(robot, q + s * h * qd, seq) for s in (-1, 0, 1)]
    acc = np.r_[x[2][:3] - 2 * x[1][:3] + x[0][:3],
                _wrap(x[2][3:] - x[1][3:]) - _wrap(x[1][3:] - x[0][3:])] / h**2
    scale = 1.0 / _gimbal(seq, phi) ** 3
    assert_close(analytic_jacobian_dot_qdot(robot, q, qd, seq), acc, f"J̇_A q̇ {seq}",
                 rtol=1e-4 * scale)


@pytest.mark.parametrize("seq", SEQS)
def test_analytic_and_geometric_jacobians_share_the_linear_rows(seq: str) -> None:
    robot = robot_for("std7p")
    q = random_q(robot, np.random.default_rng(1))
    JA, J = analytic_jacobian(robot, q, seq), robot.jacobian(q)
    np.testing.assert_array_equal(JA[:3], J[:3])
    qd = np.linspace(-1, 1, 7)
    assert_close(euler_rates(robot, q, J[3:] @ qd, seq), JA[3:] @ qd, "φ̇ = T⁻¹ ω")


@pytest.mark.parametrize("seq", SEQS)
def test_representation_singularity_raises(seq: str) -> None:
    """A one-joint arm rotating about z_0 has R = Rz(q): θ = 0 for ZYZ (singular); for XYZ
    and ZYX we tilt the tool so that θ = π/2."""
    from armdyn.model.dh import DHJoint, model_from_dh
    from armdyn.robot import Robot

    tool = np.eye(4)
    if seq != "ZYZ":
        tool[:3, :3] = euler_to_rotation([0.0, np.pi / 2, 0.0], seq)
    robot = Robot(model_from_dh([DHJoint(0.1, 0.0, 0.0, 0.0, mass=1.0,
                                         inertia=np.diag([0.01, 0.01, 0.01]))], tool=tool))
    phi = rotation_to_euler(robot.forward_kinematics([0.0])[:3, :3], seq)
    assert _gimbal(seq, phi) < 1e-12
    with pytest.raises(ValueError, match="singular"):
        analytic_jacobian(robot, [0.0], seq)


def test_unknown_sequence_is_refused() -> None:
    with pytest.raises(ValueError, match="ZYZ"):
        analytic_jacobian(robot_for("itech"), np.zeros(6), "XYX")
