"""Operational-space terms against Pinocchio: Λ = (J B⁻¹ Jᵀ)⁻¹ from pin's crba and frame
Jacobian (LOCAL_WORLD_ALIGNED), μ from pin's nonLinearEffects, gravity and the frame's classical
acceleration at q̈ = 0; and the defining property Λ ẍ + μ + p = F for τ = Jᵀ F by armdyn's own
forward dynamics (an independent algorithm, ABA)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import assert_close, pin_for, robot_for, states  # noqa: E402

import armdyn
from armdyn.dynamics.operational_space import operational_space, task_inertia


def _pin_terms(chain: str, q: np.ndarray, qd: np.ndarray):
    pm, pd, fid = pin_for(chain)
    B = pin.crba(pm, pd, q)
    B = np.triu(B) + np.triu(B, 1).T
    pin.computeJointJacobians(pm, pd, q)
    pin.forwardKinematics(pm, pd, q, qd, np.zeros_like(q))
    pin.updateFramePlacements(pm, pd)
    J = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)
    acc = pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED).vector
    nle = pin.nonLinearEffects(pm, pd, q, qd)
    g = pin.computeGeneralizedGravity(pm, pd, q)
    return B, J, acc, nle, g


@pytest.mark.parametrize("chain", ["itech", "mdh6r", "mdh7r", "std7r"])
def test_lambda_and_mu_match_pinocchio(chain: str) -> None:
    robot = robot_for(chain)
    checked = 0
    for q, qd, _, _ in states(chain, count=8):
        B, J, acc, nle, g = _pin_terms(chain, q, qd)
        B = B + np.diag(robot.model.armature)
        Bi = np.linalg.inv(B)
        Lam_inv = J @ Bi @ J.T
        os_ = operational_space(robot, q, qd)
        # J B⁻¹ Jᵀ everywhere; Λ and μ where J is far from singular (random chains pass close
        # to singular states, where inverting loses the digits)
        assert_close(os_.J @ os_.B_inv @ os_.J.T, Lam_inv, f"{chain} Λ⁻¹", rtol=1e-8)
        if np.linalg.cond(Lam_inv) < 1e4:
            checked += 1
            Lam = np.linalg.inv(Lam_inv)
            assert_close(os_.Lambda, Lam, f"{chain} Λ", rtol=1e-7)
            mu = Lam @ (J @ Bi @ (nle - g) - acc)
            assert_close(os_.mu, mu, f"{chain} μ", rtol=1e-7)
            assert_close(os_.p, Lam @ J @ Bi @ g, f"{chain} p", rtol=1e-7)
            assert_close(task_inertia(robot, q), os_.Lambda, "task_inertia", rtol=1e-8)
    assert checked >= 1


def test_task_dynamics_identity_and_nullspace_on_panda() -> None:
    robot = armdyn.load_robot("panda")
    rng = np.random.default_rng(2)
    for _ in range(4):
        q = rng.uniform(robot.model.lower, robot.model.upper) * 0.8
        qd = rng.uniform(-1, 1, 7)
        os_ = operational_space(robot, q, qd)
        F = rng.normal(size=6) * 10
        tau = os_.J.T @ F
        qdd = robot.forward_dynamics(q, qd, tau)
        xdd = os_.J @ qdd + os_.jdqd
        assert_close(os_.Lambda @ xdd + os_.mu + os_.p, F, "Λẍ + μ + p = F", rtol=1e-7)
        # a null-space torque does not move the end frame beyond what the bias does
        t0 = rng.normal(size=7) * 5
        qdd0 = robot.forward_dynamics(q, qd, np.zeros(7))
        qdd1 = robot.forward_dynamics(q, qd, os_.N @ t0)
        assert_close(os_.J @ (qdd1 - qdd0), np.zeros(6), "null space", rtol=1e-8)
