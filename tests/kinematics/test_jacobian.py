"""Geometric Jacobian against Pinocchio (LOCAL_WORLD_ALIGNED) and finite differences of FK."""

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
H = 1e-6
FD_RTOL = 1e-7


def _vee(W: np.ndarray) -> np.ndarray:
    return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])


def fd_jacobian(robot, q: np.ndarray, h: float = H) -> np.ndarray:
    """(6, n) central differences of FK: linear rows from the position, angular rows from
    vee(Ṙ Rᵀ)."""
    R0 = robot.forward_kinematics(q)[:3, :3]
    J = np.empty((6, robot.dof))
    for i in range(robot.dof):
        e = np.zeros(robot.dof)
        e[i] = h
        Tp, Tm = robot.forward_kinematics(q + e), robot.forward_kinematics(q - e)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        J[3:, i] = _vee((Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R0.T)
    return J


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_jacobian_matches_pinocchio_local_world_aligned(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, fid = pin_for(cid)
    for q, *_ in states(cid):
        J_pin = pin.computeFrameJacobian(pm, pd, q, fid, LWA)
        assert_close(robot.jacobian(q), J_pin, f"{cid} J")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_jacobian_matches_finite_differences_of_fk(cid: str) -> None:
    robot = robot_for(cid)
    for q, *_ in states(cid, count=3):
        assert_close(robot.jacobian(q), fd_jacobian(robot, q), f"{cid} J vs FD", rtol=FD_RTOL)


@pytest.mark.parametrize("cid", [c for c in CHAIN_IDS if c.endswith("p")])
def test_prismatic_columns_have_no_angular_part(cid: str) -> None:
    robot = robot_for(cid)
    q, *_ = states(cid, count=1)[0]
    J = robot.jacobian(q)
    cols = ~robot.model.is_revolute
    np.testing.assert_array_equal(J[3:, cols], 0.0)
    assert_close(np.linalg.norm(J[:3, cols], axis=0), np.ones(cols.sum()), "unit slide axes")


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), cid=st.sampled_from(["itech", "std7p", "mdh6r"]))
def test_jacobian_maps_qdot_to_the_end_twist(seed: int, cid: str) -> None:
    """Property: [v; ω] from FK along q + t q̇ equals J q̇ for any state."""
    robot = robot_for(cid)
    rng = np.random.default_rng(seed)
    q, qd = random_q(robot, rng), rng.uniform(-2, 2, robot.dof)
    Tp, Tm = robot.forward_kinematics(q + H * qd), robot.forward_kinematics(q - H * qd)
    R0 = robot.forward_kinematics(q)[:3, :3]
    twist = np.concatenate([(Tp[:3, 3] - Tm[:3, 3]) / (2 * H),
                            _vee((Tp[:3, :3] - Tm[:3, :3]) / (2 * H) @ R0.T)])
    assert_close(robot.jacobian(q) @ qd, twist, "J q̇ vs FD twist", rtol=FD_RTOL)
