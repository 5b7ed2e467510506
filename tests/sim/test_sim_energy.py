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
    """The same check distinguishes the schemes: semi-implicit Euler's energy error is O(dt)."""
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


def _passive_energy_drift(robot, integrator, rate):
    """Relative change of kinetic + potential energy of the unactuated arm released at rest
    at Q0 under gravity, after 10 s."""
    s = SimSettings(duration_s=10.0, physics_rate_hz=rate, control_rate_hz=rate,
                    integrator=integrator, joint_limits=False, max_position_error_m=10.0,
                    max_joint_velocity_factor=100.0)
    log = simulate(robot, ZeroTorque(6), HoldJoint(Q0), s, PlantSpec(friction="none"), q0=Q0)
    assert log.stable, log.reason
    ends = log.q[[0, -1]], log.qd[[0, -1]]
    B = robot.mass_matrix(ends[0])
    E = (0.5 * np.einsum("bi,bij,bj->b", ends[1], B, ends[1])
         + np.array([robot.potential_energy(q) for q in ends[0]]))
    return (E[1] - E[0]) / abs(E[0])


def test_semi_implicit_gains_energy_on_a_passive_arm_as_documented(itech):
    """What SimSettings documents for ``semi_implicit`` (velocity-form semi-implicit Euler, not
    symplectic when B depends on q): on the passive ITECH arm swinging under gravity it gains
    energy steadily, +42 % of |E0| in 10 s at 1 kHz, and the gain shrinks with the step
    (first order or better: +5 % at 4 kHz); RK4 stays within 1e-7."""
    drift_1k = _passive_energy_drift(itech, "semi_implicit", 1000.0)
    drift_4k = _passive_energy_drift(itech, "semi_implicit", 4000.0)
    assert 0.35 < drift_1k < 0.5
    assert 0.03 < drift_4k < 0.08
    assert drift_4k < drift_1k / 4.0
    assert abs(_passive_energy_drift(itech, "rk4", 1000.0)) < 1e-7
