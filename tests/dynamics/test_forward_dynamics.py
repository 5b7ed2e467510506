"""Forward dynamics against Pinocchio's ABA and as the inverse of RNEA."""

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

from armdyn.model.dh import DHJoint, model_from_dh
from armdyn.robot import Robot


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_forward_dynamics_matches_pinocchio_aba(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, _ = pin_for(cid)
    for q, qd, _, tau in states(cid):
        assert_close(robot.forward_dynamics(q, qd, tau), pin.aba(pm, pd, q, qd, tau),
                     f"{cid} q̈", rtol=1e-9)


def test_forward_dynamics_with_armature_matches_pinocchio() -> None:
    rng = np.random.default_rng(9)
    model = random_dh_model(rng, 7, "modified_dh", prismatic=0.3, armature=True)
    robot = Robot(model)
    pm, _ = to_pinocchio(model)
    pd = pm.createData()
    for _ in range(5):
        q, qd, tau = random_q(robot, rng), rng.normal(size=7), rng.normal(size=7) * 5
        assert_close(robot.forward_dynamics(q, qd, tau), pin.aba(pm, pd, q, qd, tau), "q̈ armature")
        qdd = robot.forward_dynamics(q, qd, tau, armature=False)
        assert_close(robot.inverse_dynamics(q, qd, qdd, armature=False), tau, "no-armature pair")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_forward_dynamics_inverts_rnea(cid: str) -> None:
    robot = robot_for(cid)
    for q, qd, qdd, tau in states(cid):
        assert_close(robot.forward_dynamics(q, qd, robot.inverse_dynamics(q, qd, qdd)), qdd,
                     f"{cid} FD(RNEA(q̈)) = q̈", rtol=1e-8)
        assert_close(robot.inverse_dynamics(q, qd, robot.forward_dynamics(q, qd, tau)), tau,
                     f"{cid} RNEA(FD(τ)) = τ")
        qdd0 = robot.forward_dynamics(q, qd, tau, gravity=False)
        assert_close(robot.inverse_dynamics(q, qd, qdd0, gravity=False), tau, f"{cid} no gravity")


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1),
       cid=st.sampled_from(["itech", "std2p", "std7p", "mdh6p", "mdh12r"]),
       scale=st.floats(0.01, 100.0))
def test_rnea_of_forward_dynamics_is_tau(seed: int, cid: str, scale: float) -> None:
    """Property: RNEA(q, q̇, FD(q, q̇, τ)) = τ for any state and torque."""
    robot = robot_for(cid)
    rng = np.random.default_rng(seed)
    n = robot.dof
    q, qd, tau = random_q(robot, rng), rng.uniform(-3, 3, n), scale * rng.normal(size=n)
    qdd = robot.forward_dynamics(q, qd, tau)
    assert_close(robot.inverse_dynamics(q, qd, qdd), tau, "RNEA(FD(τ)) = τ")


def test_forward_dynamics_equals_solving_b_qdd() -> None:
    robot = robot_for("itech")
    for q, qd, _, tau in states("itech"):
        expected = np.linalg.solve(robot.mass_matrix(q), tau - robot.nonlinear_effects(q, qd))
        assert_close(robot.forward_dynamics(q, qd, tau), expected, "B⁻¹(τ − N)")


def test_singular_mass_matrix_raises_value_error() -> None:
    """A chain whose last joint moves no mass has a singular B: a clear ValueError."""
    model = model_from_dh([DHJoint(0.3, 0.0, 0.0, 0.0, mass=1.0, com=(-0.15, 0, 0),
                                   inertia=np.diag([0.001, 0.01, 0.01])),
                           DHJoint(0.3, 0.0, 0.0, 0.0, mass=0.0)])
    robot = Robot(model)
    with pytest.raises(ValueError, match="singular"):
        robot.forward_dynamics([0.1, 0.2], [0.0, 0.0], [1.0, 1.0])
