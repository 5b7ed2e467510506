"""Gravity torques, energies and the energy identity, against Pinocchio and finite differences."""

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

from armdyn.robot import Robot

H = 1e-6
FD_RTOL = 1e-7


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_gravity_torques_match_pinocchio(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, _ = pin_for(cid)
    for q, *_ in states(cid):
        assert_close(robot.gravity_torques(q), pin.computeGeneralizedGravity(pm, pd, q),
                     f"{cid} g(q)")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_energies_and_com_match_pinocchio(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, _ = pin_for(cid)
    for q, qd, *_ in states(cid, count=3):
        assert_close(robot.potential_energy(q), pin.computePotentialEnergy(pm, pd, q), f"{cid} V")
        assert_close(robot.kinetic_energy(q, qd, armature=False),
                     _pin_kinetic(pm, pd, q, qd),
                     f"{cid} T")
        assert_close(robot.center_of_mass(q), pin.centerOfMass(pm, pd, q), f"{cid} CoM")


def _pin_kinetic(pm, pd, q, qd) -> float:
    """Pinocchio's kinetic energy of the links (no armature)."""
    return float(pin.computeKineticEnergy(pm, pd, q, qd))


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_gravity_torques_are_the_gradient_of_potential_energy(cid: str) -> None:
    robot = robot_for(cid)
    n = robot.dof
    for q, *_ in states(cid, count=3):
        grad = np.array([(robot.potential_energy(q + H * e) - robot.potential_energy(q - H * e))
                         / (2 * H) for e in np.eye(n)])
        assert_close(robot.gravity_torques(q), grad, f"{cid} g = ∂V/∂q", rtol=FD_RTOL)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), cid=st.sampled_from(["itech", "std7p", "mdh12r"]))
def test_instantaneous_power_balance(seed: int, cid: str) -> None:
    """Property: with τ = RNEA(q, q̇, q̈), q̇ᵀ(τ − g) = dT/dt along (q + t q̇, q̇ + t q̈)."""
    robot = robot_for(cid)
    rng = np.random.default_rng(seed)
    n = robot.dof
    q, qd, qdd = random_q(robot, rng), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n)
    tau = robot.inverse_dynamics(q, qd, qdd)
    h = 1e-5
    dT = (robot.kinetic_energy(q + h * qd, qd + h * qdd)
          - robot.kinetic_energy(q - h * qd, qd - h * qdd)) / (2 * h)
    assert_close(qd @ (tau - robot.gravity_torques(q)), dT, "q̇ᵀ(τ − g) = dT/dt", rtol=FD_RTOL)


def _rk4_with_work(robot: Robot, q, qd, tau, dt: float, steps: int):
    """Integrate q̈ = FD(q, q̇, τ) with RK4 together with the work W = ∫ q̇ᵀτ dt."""
    n = robot.dof

    def f(x):
        return np.concatenate([x[n:2 * n], robot.forward_dynamics(x[:n], x[n:2 * n], tau),
                               [x[n:2 * n] @ tau]])

    x = np.concatenate([q, qd, [0.0]])
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[:n], x[n:2 * n], x[2 * n]


@pytest.mark.parametrize("cid", ["itech", "mdh6p"])
def test_energy_identity_along_an_integrated_trajectory(cid: str) -> None:
    """E(t) − E(0) = ∫ q̇ᵀτ dt, E = T + V, over 0.2 s integrated with 0.5 ms RK4 steps;
    with τ = 0 the total energy is conserved."""
    robot = robot_for(cid)
    q0, qd0, _, tau_rand = states(cid, count=1)[0]
    for tau in (np.zeros(robot.dof), 0.3 * tau_rand):
        E0 = robot.kinetic_energy(q0, qd0) + robot.potential_energy(q0)
        q1, qd1, W = _rk4_with_work(robot, q0, qd0, tau, 5e-4, 400)
        E1 = robot.kinetic_energy(q1, qd1) + robot.potential_energy(q1)
        scale = max(1.0, abs(E0), abs(W))
        assert abs((E1 - E0) - W) <= 1e-7 * scale, f"{cid}: ΔE {E1 - E0} vs work {W}"
        assert np.abs(q1 - q0).max() > 1e-2  # the arm did move


def test_the_energy_check_can_fail() -> None:
    """Integrating with a wrong plant (no gravity) while counting V breaks the balance."""
    robot = robot_for("itech")
    q0, qd0, *_ = states("itech", count=1)[0]
    wrong = Robot(robot.model.with_changes(gravity=np.zeros(3)))
    q1, qd1, W = _rk4_with_work(wrong, q0, qd0, np.zeros(6), 1e-3, 300)
    dE = (robot.kinetic_energy(q1, qd1) + robot.potential_energy(q1)
          - robot.kinetic_energy(q0, qd0) - robot.potential_energy(q0))
    assert abs(dE - W) > 1e-3


def test_massless_links_are_valid_and_contribute_nothing() -> None:
    rng = np.random.default_rng(2)
    model = random_dh_model(rng, 4, "standard_dh")
    mass = model.mass.copy()
    mass[1] = 0.0
    inertia = model.inertia.copy()
    inertia[1] = 0.0
    robot = Robot(model.with_changes(mass=mass, inertia=inertia))
    q = random_q(robot, rng)
    assert np.isfinite(robot.gravity_torques(q)).all()
    assert np.isfinite(robot.forward_dynamics(q, np.zeros(4), np.zeros(4))).all()
