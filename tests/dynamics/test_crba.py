"""Joint-space mass matrix B(q) (CRBA) against Pinocchio, RNEA columns and its properties."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import (CHAIN_IDS, assert_close, pin_for, random_dh_model, random_q,  # noqa: E402
                         robot_for, states)
from peers import to_pinocchio  # noqa: E402

from armdyn.robot import Robot


def _pin_crba(pm, pd, q: np.ndarray) -> np.ndarray:
    B = pin.crba(pm, pd, q)
    return np.triu(B) + np.triu(B, 1).T


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_mass_matrix_matches_pinocchio(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, _ = pin_for(cid)
    for q, *_ in states(cid):
        assert_close(robot.mass_matrix(q), _pin_crba(pm, pd, q), f"{cid} B")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_mass_matrix_is_symmetric_positive_definite_and_filled(cid: str) -> None:
    robot = robot_for(cid)
    for q, *_ in states(cid):
        B = robot.mass_matrix(q)
        np.testing.assert_array_equal(B, B.T)
        assert np.linalg.eigvalsh(B)[0] > 0.0
        np.linalg.cholesky(B)


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_mass_matrix_columns_are_rnea_of_unit_accelerations(cid: str) -> None:
    robot = robot_for(cid)
    n = robot.dof
    for q, *_ in states(cid, count=2):
        cols = np.column_stack([robot.inverse_dynamics(q, np.zeros(n), e, gravity=False)
                                for e in np.eye(n)])
        assert_close(robot.mass_matrix(q), cols, f"{cid} B vs RNEA columns")


def test_armature_adds_to_the_diagonal_and_matches_pinocchio() -> None:
    rng = np.random.default_rng(5)
    model = random_dh_model(rng, 7, "standard_dh", prismatic=0.3, armature=True)
    robot = Robot(model)
    pm, _ = to_pinocchio(model)
    pd = pm.createData()
    for _ in range(5):
        q = random_q(robot, rng)
        B = robot.mass_matrix(q)
        assert_close(B, _pin_crba(pm, pd, q), "B with armature")
        assert_close(B - robot.mass_matrix(q, armature=False), np.diag(model.armature),
                     "armature on the diagonal")


def test_mass_matrix_depends_on_q_only_through_later_joints() -> None:
    """B(q) does not depend on q_1 (the first joint's rotation about the base axis moves the
    whole arm rigidly, and B is frame-invariant)."""
    robot = robot_for("std7r")
    q, *_ = states("std7r", count=1)[0]
    q2 = q.copy()
    q2[0] += 1.234
    assert_close(robot.mass_matrix(q2), robot.mass_matrix(q), "B independent of q_1")


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), cid=st.sampled_from(["itech", "std7p", "mdh12r"]))
def test_kinetic_energy_is_sum_of_link_energies(seed: int, cid: str) -> None:
    """Property: ½ q̇ᵀ B q̇ equals Σ ½ m |v_c|² + ½ ωᵀ I ω over the links (each link's CoM
    velocity and angular velocity from its own Jacobian, built here from joint frames)."""
    robot = robot_for(cid)
    m = robot.model
    rng = np.random.default_rng(seed)
    q, qd = random_q(robot, rng), rng.uniform(-2, 2, robot.dof)
    J = robot.joint_poses(q)
    z = np.einsum("nij,nj->ni", J[:, :3, :3], m.axis)
    T = 0.0
    for i in range(robot.dof):
        c = J[i, :3, :3] @ m.com[i] + J[i, :3, 3]
        v, w = np.zeros(3), np.zeros(3)
        for k in range(i + 1):
            if m.is_revolute[k]:
                v += np.cross(z[k], c - J[k, :3, 3]) * qd[k]
                w += z[k] * qd[k]
            else:
                v += z[k] * qd[k]
        I_w = J[i, :3, :3] @ m.inertia[i] @ J[i, :3, :3].T
        T += 0.5 * m.mass[i] * v @ v + 0.5 * w @ I_w @ w
    assert_close(robot.kinetic_energy(q, qd, armature=False), T, "kinetic energy")
