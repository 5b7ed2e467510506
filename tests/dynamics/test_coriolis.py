"""Coriolis matrix C(q, q̇) against Pinocchio, RNEA, Christoffel symbols of B, Ḃ − 2C skew."""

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

H = 1e-5
FD_RTOL = 1e-7


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_coriolis_matches_pinocchio(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, _ = pin_for(cid)
    for q, qd, *_ in states(cid):
        assert_close(robot.coriolis_matrix(q, qd), pin.computeCoriolisMatrix(pm, pd, q, qd),
                     f"{cid} C")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_c_qdot_is_rnea_velocity_products(cid: str) -> None:
    robot = robot_for(cid)
    n = robot.dof
    for q, qd, *_ in states(cid):
        rnea = robot.inverse_dynamics(q, qd, np.zeros(n))
        assert_close(robot.coriolis_matrix(q, qd) @ qd, rnea - robot.gravity_torques(q),
                     f"{cid} C q̇ = RNEA(q, q̇, 0) − g")
        assert_close(robot.nonlinear_effects(q, qd), rnea, f"{cid} N = C q̇ + g")


def _christoffel_fd(robot, q: np.ndarray) -> np.ndarray:
    """Γ[i, j, k] = ½(∂B_ij/∂q_k + ∂B_ik/∂q_j − ∂B_jk/∂q_i) by central differences."""
    n = robot.dof
    dB = np.empty((n, n, n))  # dB[:, :, k] = ∂B/∂q_k
    for k in range(n):
        e = np.zeros(n)
        e[k] = H
        dB[:, :, k] = (robot.mass_matrix(q + e) - robot.mass_matrix(q - e)) / (2 * H)
    return 0.5 * (dB + dB.transpose(0, 2, 1) - np.einsum("jki->ijk", dB))


@pytest.mark.parametrize("cid", ["itech", "std3p", "mdh6p", "std7r"])
def test_coriolis_is_the_christoffel_factorisation(cid: str) -> None:
    robot = robot_for(cid)
    n = robot.dof
    for q, qd, *_ in states(cid, count=2):
        G = _christoffel_fd(robot, q)
        # C is linear in q̇, so its Christoffel symbols are C(q, e_k)[i, j]
        Gc = np.stack([robot.coriolis_matrix(q, e) for e in np.eye(n)], axis=2)
        assert_close(Gc, Gc.transpose(0, 2, 1), f"{cid} Γ_ijk = Γ_ikj", rtol=1e-12)
        assert_close(Gc, G, f"{cid} Γ from C vs from ∂B", rtol=FD_RTOL)
        assert_close(robot.coriolis_matrix(q, qd), np.einsum("ijk,k->ij", G, qd),
                     f"{cid} C = Σ Γ q̇", rtol=FD_RTOL)


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_bdot_minus_2c_is_skew_symmetric(cid: str) -> None:
    robot = robot_for(cid)
    for q, qd, *_ in states(cid, count=3):
        Bdot = (robot.mass_matrix(q + H * qd) - robot.mass_matrix(q - H * qd)) / (2 * H)
        C = robot.coriolis_matrix(q, qd)
        N = Bdot - 2 * C
        scale = max(1.0, float(np.abs(Bdot).max()))
        assert np.abs(N + N.T).max() <= FD_RTOL * scale, f"{cid} Ḃ − 2C not skew"
        assert_close(C + C.T, Bdot, f"{cid} C + Cᵀ = Ḃ", rtol=FD_RTOL)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), cid=st.sampled_from(["itech", "std7p", "mdh12r"]))
def test_skew_property_holds_for_any_state(seed: int, cid: str) -> None:
    """Property: xᵀ(Ḃ − 2C)x = 0 for every x (Ḃ by finite differences along q̇)."""
    robot = robot_for(cid)
    rng = np.random.default_rng(seed)
    n = robot.dof
    q, qd, x = random_q(robot, rng), rng.uniform(-3, 3, n), rng.normal(size=n)
    Bdot = (robot.mass_matrix(q + H * qd) - robot.mass_matrix(q - H * qd)) / (2 * H)
    N = Bdot - 2 * robot.coriolis_matrix(q, qd)
    scale = max(1.0, float(np.abs(Bdot).max())) * float(x @ x)
    assert abs(x @ N @ x) <= FD_RTOL * scale


def test_coriolis_is_linear_in_qdot() -> None:
    robot = robot_for("mdh7p")
    q, qd, qdd, _ = states("mdh7p", count=1)[0]
    C = robot.coriolis_matrix
    assert_close(C(q, 2.0 * qd - 3.0 * qdd), 2.0 * C(q, qd) - 3.0 * C(q, qdd), "C linear in q̇")
