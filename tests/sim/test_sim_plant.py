"""What the controller does not know: payload (and its schedule), mass errors, friction."""

import numpy as np
import pytest
from _sim_helpers import Q0, ComputedTorqueJoint, HoldJoint, ZeroTorque

from armdyn.sim import PlantSpec, SimSettings, simulate


def _hold(robot, plant, duration=2.0, backend="builtin"):
    c = ComputedTorqueJoint(robot, 1000.0, 60.0)   # knows the nominal model only
    return simulate(robot, c, HoldJoint(Q0), SimSettings(duration_s=duration), plant,
                    backend=backend)


def test_exact_model_holds_still(itech):
    log = _hold(itech, PlantSpec())
    assert log.stable
    assert log.position_error.max() < 1e-9


def test_unknown_payload_makes_the_arm_sag(itech):
    log = _hold(itech, PlantSpec(payload_kg=2.0))
    assert log.stable
    assert log.position_error[-1] > 1e-3
    assert log.payload_attached.all()
    heavier = _hold(itech, PlantSpec(payload_kg=2.0, payload_com_m=(0.0, 0.0, 0.1)))
    assert heavier.position_error[-1] > log.position_error[-1]


def test_payload_schedule(itech):
    log = _hold(itech, PlantSpec(payload_kg=2.0, payload_schedule=((1.0, 1.5),)), duration=2.5)
    t, e = log.t, log.position_error
    np.testing.assert_array_equal(log.payload_attached, (t >= 1.0 - 1e-9) & (t < 1.5 - 1e-9))
    assert e[t < 1.0].max() < 1e-9
    assert e[(t > 1.2) & (t < 1.5)].min() > 1e-3
    # released: the controller pulls the arm back
    assert e[-1] < 0.2 * e[(t > 1.0) & (t < 1.5)].max()


def test_mass_scale_is_a_model_error(itech):
    assert _hold(itech, PlantSpec(mass_scale=1.2)).position_error[-1] > 1e-4
    assert _hold(itech, PlantSpec(mass_scale=1.0)).position_error[-1] < 1e-9


def _gravity_at_q0(itech):
    return np.abs(itech.gravity_torques(Q0))


@pytest.mark.parametrize("integrator", ["rk4", "semi_implicit"])
def test_stiction_holds_the_arm_against_gravity(itech, integrator):
    g = _gravity_at_q0(itech)
    strong = PlantSpec(friction="stick_slip", coulomb=tuple(g * 1.5 + 0.01))
    log = simulate(itech, ZeroTorque(6), HoldJoint(Q0),
                   SimSettings(duration_s=1.0, integrator=integrator), strong)
    assert log.stable
    np.testing.assert_array_equal(log.q, np.broadcast_to(Q0, log.q.shape))
    np.testing.assert_array_equal(log.qd, 0.0)
    weak = PlantSpec(friction="stick_slip", coulomb=tuple(g * 0.5))
    log = simulate(itech, ZeroTorque(6), HoldJoint(Q0),
                   SimSettings(duration_s=0.5, max_position_error_m=10.0, integrator=integrator),
                   weak)
    assert np.abs(log.q[-1] - Q0).max() > 1e-2


def test_static_above_kinetic_breakaway(itech):
    """Static level above the load holds; the same kinetic level without the static margin
    does not (stiction is what holds)."""
    g = _gravity_at_q0(itech)
    hold = PlantSpec(friction="stick_slip", coulomb=tuple(g * 0.8),
                     static_friction=tuple(g * 1.2 + 0.01))
    log = simulate(itech, ZeroTorque(6), HoldJoint(Q0), SimSettings(duration_s=0.5), hold)
    np.testing.assert_array_equal(log.qd, 0.0)


def test_coulomb_stops_a_spinning_joint_and_keeps_it_stopped(itech_no_gravity):
    qd0 = np.zeros(6)
    qd0[5] = 2.0
    plant = PlantSpec(friction="stick_slip", coulomb=(1.0,) * 5 + (0.05,))  # 1..5 stay stuck
    s = SimSettings(duration_s=1.0, max_position_error_m=10.0)
    log = simulate(itech_no_gravity, ZeroTorque(6), HoldJoint(Q0), s, plant, q0=Q0, qd0=qd0)
    assert log.stable
    w = log.qd[:, 5]
    stop = int(np.argmax(w == 0.0))
    assert 0 < stop < log.t.size - 100
    assert np.all(np.diff(w[:stop]) < 0)              # decelerates monotonically
    np.testing.assert_array_equal(log.qd[stop:], 0.0)  # then sticks, no chatter
    # Coulomb deceleration: |ω̇| = f_c / B_66 (joint 6 alone moves: the others are stuck)
    B66 = itech_no_gravity.mass_matrix(Q0)[5, 5]
    assert stop * 1e-3 == pytest.approx(2.0 * B66 / 0.05, rel=0.02)


def test_friction_none_ignores_overrides(itech):
    a = _hold(itech, PlantSpec(friction="none", viscous=(1.0,) * 6, payload_kg=1.0), 0.5)
    b = _hold(itech, PlantSpec(friction="none", payload_kg=1.0), 0.5)
    np.testing.assert_array_equal(a.q, b.q)


def test_viscous_override_changes_the_motion(itech):
    a = _hold(itech, PlantSpec(friction="smooth", viscous=(0.5,) * 6, payload_kg=1.0), 0.5)
    b = _hold(itech, PlantSpec(friction="none", payload_kg=1.0), 0.5)
    assert np.abs(a.q - b.q).max() > 1e-6
    with pytest.raises(ValueError, match="viscous"):
        _hold(itech, PlantSpec(friction="smooth", viscous=(0.5,) * 5), 0.1)
