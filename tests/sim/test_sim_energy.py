"""Energy behaviour of the builtin plant (the issue's "Energy" tests)."""

import numpy as np
import pytest
from _sim_helpers import Q0, HoldJoint, ZeroTorque

from armdyn.sim import PlantSpec, SimSettings, simulate

QD0 = np.array([1.0, -0.8, 0.6, 1.0, -0.5, 0.7])


def _energy(robot, log):
    B = robot.mass_matrix(log.q)
    return 0.5 * np.einsum("bi,bij,bj->b", log.qd, B, log.qd)


def _swing(robot, integrator="rk4", plant=PlantSpec(friction="none"), duration=10.0):
    s = SimSettings(duration_s=duration, integrator=integrator, joint_limits=False,
                    max_position_error_m=10.0, max_joint_velocity_factor=100.0)  # free swing
    return simulate(robot, ZeroTorque(6), HoldJoint(Q0), s, plant, q0=Q0, qd0=QD0)


def test_rk4_conserves_energy_without_gravity_friction_or_control(itech_no_gravity):
    log = _swing(itech_no_gravity)
    assert log.stable, log.reason
    assert log.t[-1] == pytest.approx(10.0)
    E = _energy(itech_no_gravity, log)
    drift = np.abs(E - E[0]).max() / E[0]
    assert drift < 1e-6
    # the arm really swings (a frozen arm would pass trivially)
    assert np.ptp(log.q, axis=0).min() > 0.5


def test_semi_implicit_is_worse_than_rk4(itech_no_gravity):
    """The same check distinguishes the schemes: symplectic Euler's energy error is O(dt)."""
    log = _swing(itech_no_gravity, integrator="semi_implicit", duration=2.0)
    E = _energy(itech_no_gravity, log)
    drift = np.abs(E - E[0]).max() / E[0]
    assert 1e-6 < drift < 5e-2


def test_energy_with_gravity_is_conserved_too(itech):
    """Kinetic + potential energy with gravity on (a pendulum swinging under gravity)."""
    log = _swing(itech, duration=3.0)
    assert log.stable
    E = _energy(itech, log)[::10] + np.array([itech.potential_energy(q) for q in log.q[::10]])
    scale = np.abs(E).max()
    assert np.abs(E - E[0]).max() / scale < 1e-6


@pytest.mark.parametrize("integrator", ["rk4", "semi_implicit"])
def test_viscous_friction_only_removes_energy(itech_no_gravity, integrator):
    plant = PlantSpec(friction="smooth", viscous=(0.02,) * 6, coulomb=(0.0,) * 6)
    log = _swing(itech_no_gravity, integrator=integrator, plant=plant, duration=3.0)
    E = _energy(itech_no_gravity, log)
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    assert E[-1] < 0.9 * E[0]


def test_coulomb_friction_only_removes_energy(itech_no_gravity):
    plant = PlantSpec(friction="smooth", viscous=(0.0,) * 6, coulomb=(0.05,) * 6)
    log = _swing(itech_no_gravity, plant=plant, duration=3.0)
    E = _energy(itech_no_gravity, log)
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    assert E[-1] < 0.9 * E[0]
