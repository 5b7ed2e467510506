"""The builtin and MuJoCo backends agree on the same scenario (the issue's acceptance test):
no friction, no payload -> end-effector paths within 0.1 mm over the circle, metrics within 5 %."""

import numpy as np
import pytest
from _sim_helpers import (Q0, ComputedTorqueJoint, HoldJoint, SineJoint, TaskInverseDynamics,
                          ZeroTorque)

from armdyn.sim import PlantSpec, SimSettings, simulate
from armdyn.trajectory import Circle

mujoco = pytest.importorskip("mujoco")


def _circle(robot):
    """Thesis §5.2-like: a 10 cm circle at 0.86 m/s peak, in the base x-y plane, starting at
    the start pose, orientation held."""
    T0 = robot.forward_kinematics(Q0)
    u = np.array([1.0, 0.0, 0.0])
    return Circle(center=T0[:3, 3] - 0.1 * u, radius=0.1, basis=(u, [0.0, 1.0, 0.0]),
                  peak_speed=0.86, rotation=T0[:3, :3])


def _metrics(log):
    e = log.position_error
    return np.array([e.sum() * log.settings.dt, e.max()])


def _both(robot, controller, ref, settings, plant=PlantSpec(friction="none")):
    a = simulate(robot, controller, ref, settings, plant, backend="builtin", q0=Q0)
    b = simulate(robot, controller, ref, settings, plant, backend="mujoco", q0=Q0)
    assert a.backend == "builtin" and b.backend == "mujoco"
    assert a.stable and b.stable, (a.reason, b.reason)
    return a, b


def test_backends_agree_on_the_circle(itech):
    ref = _circle(itech)
    s = SimSettings(duration_s=ref.duration + 0.5)
    a, b = _both(itech, TaskInverseDynamics(itech, 1000.0, 50.0), ref, s)
    assert a.t.size == b.t.size
    # the circle is really drawn (peak speed about 0.86 m/s)
    assert np.linalg.norm(a.linear_velocity, axis=1).max() == pytest.approx(0.86, rel=0.05)
    gap = np.linalg.norm(a.position - b.position, axis=1).max()
    assert gap < 1e-4
    np.testing.assert_allclose(_metrics(a), _metrics(b), rtol=0.05)


@pytest.mark.parametrize("rate", [250.0, 100.0])
def test_backends_agree_with_delay_and_payload(itech, rate):
    ref = SineJoint(Q0, [0.3, 0.3, 0.3, 0.4, 0.4, 0.4], 3.0)
    s = SimSettings(duration_s=2.0, control_rate_hz=rate, delay_s=0.004)
    plant = PlantSpec(friction="none", payload_kg=1.5, payload_com_m=(0.02, 0.0, 0.05),
                      payload_schedule=((0.5, 1.5),), mass_scale=1.1)
    a, b = _both(itech, ComputedTorqueJoint(itech, 400.0, 40.0), ref, s, plant)
    assert np.linalg.norm(a.position - b.position, axis=1).max() < 1e-4
    # the payload did something, in both
    nominal = simulate(itech, ComputedTorqueJoint(itech, 400.0, 40.0), ref, s,
                       PlantSpec(friction="none"))
    assert np.abs(nominal.q - a.q).max() > 1e-3


def test_semi_implicit_euler_matches_mujoco_euler(itech):
    """MuJoCo's Euler is semi-implicit (q̇ first) and implicit only in joint damping: without
    damping it is the same scheme."""
    s = SimSettings(duration_s=1.0, integrator="semi_implicit")
    a, b = _both(itech, ComputedTorqueJoint(itech, 400.0, 40.0),
                 SineJoint(Q0, [0.2] * 6, 3.0), s)
    assert np.linalg.norm(a.position - b.position, axis=1).max() < 1e-6


def test_viscous_friction_agrees(itech):
    plant = PlantSpec(friction="smooth", viscous=(0.2,) * 6, coulomb=(0.0,) * 6)
    a, b = _both(itech, ComputedTorqueJoint(itech, 400.0, 40.0),
                 SineJoint(Q0, [0.2] * 6, 3.0), SimSettings(duration_s=1.0), plant)
    assert np.linalg.norm(a.position - b.position, axis=1).max() < 1e-6


def test_mujoco_end_effector_site_is_the_end_frame(itech):
    from armdyn.sim.backends.mujoco import build_mujoco_model
    from armdyn.sim.plant import build_plant

    s = SimSettings(duration_s=0.1)
    P = build_plant(itech, PlantSpec(), s, Q0)
    m, _ = build_mujoco_model(P, s)
    d = mujoco.MjData(m)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    for q in (Q0, np.zeros(6), -0.5 * Q0):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        T = itech.forward_kinematics(q)
        np.testing.assert_allclose(d.site_xpos[sid], T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(d.site_xmat[sid].reshape(3, 3), T[:3, :3], atol=1e-12)


def test_mujoco_divergence_is_reported(itech):
    c = ComputedTorqueJoint(itech, 2.0e4, 300.0)
    s = SimSettings(duration_s=3.0, control_rate_hz=50.0)
    log = simulate(itech, c, SineJoint(Q0, [0.2] * 6, 2.0), s, backend="mujoco")
    assert not log.stable and log.reason
    assert np.isfinite(log.q).all() and np.isfinite(log.position).all()


def test_mujoco_joint_limits(itech_no_gravity):
    q0 = Q0.copy()
    q0[1] = 1.9
    qd0 = np.zeros(6)
    qd0[1] = 2.0
    up = itech_no_gravity.model.upper[1]
    s = SimSettings(duration_s=0.5, max_position_error_m=10.0, max_joint_velocity_factor=100.0)
    log = simulate(itech_no_gravity, ZeroTorque(6), HoldJoint(q0), s, backend="mujoco",
                   q0=q0, qd0=qd0)
    assert log.q[:, 1].max() < up + 0.02          # soft limit: a small penetration
    free = simulate(itech_no_gravity, ZeroTorque(6), HoldJoint(q0),
                    SimSettings(**{**s.to_dict(), "joint_limits": False}), backend="mujoco",
                    q0=q0, qd0=qd0)
    assert free.q[:, 1].max() > up + 0.05


def test_mujoco_dry_friction_holds_the_arm(itech):
    g = np.abs(itech.gravity_torques(Q0))
    s = SimSettings(duration_s=1.0, max_position_error_m=10.0)
    strong = PlantSpec(friction="stick_slip", coulomb=tuple(g * 1.5 + 0.01))
    log = simulate(itech, ZeroTorque(6), HoldJoint(Q0), s, strong, backend="mujoco")
    assert np.abs(log.q - Q0).max() < 1e-3          # soft constraint: a small creep
    weak = PlantSpec(friction="stick_slip", coulomb=tuple(g * 0.5))
    log = simulate(itech, ZeroTorque(6), HoldJoint(Q0), s, weak, backend="mujoco")
    assert np.abs(log.q[-1] - Q0).max() > 1e-2


def test_logged_accelerations_agree(itech):
    """The builtin plant logs q̈ from its integrator, the MuJoCo backend from the model."""
    a, b = _both(itech, ComputedTorqueJoint(itech, 400.0, 40.0),
                 SineJoint(Q0, [0.2] * 6, 3.0), SimSettings(duration_s=0.5))
    np.testing.assert_allclose(a.linear_acceleration, b.linear_acceleration, atol=1e-6)
