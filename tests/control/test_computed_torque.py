"""Joint-space computed torque: the inverse dynamics of the reference on the reference, and the
linear joint-error dynamics in closed loop on the exact model."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.control import ComputedTorque, ComputedTorqueConfig, Controller
from armdyn.trajectory.base import JointSample
from control_testing import chain7, closed_loop, itech, linear_error, sine_joints

Q_ITECH = np.array([0.3, 0.5, -0.4, 1.0, 0.6, -0.3])


@pytest.mark.parametrize("make", [itech, chain7])
def test_torque_on_the_reference_is_its_inverse_dynamics(make):
    robot = make()
    n = robot.dof
    ctrl = ComputedTorque(robot, ComputedTorqueConfig(kp=400.0, kd=40.0, saturate=False))
    assert isinstance(ctrl, Controller)
    joints = sine_joints(np.linspace(-0.5, 0.5, n), 0.3, seed=1)
    for t in (0.0, 0.4, 1.3):
        js = joints(t)
        tau = ctrl.torques(t, js.q, js.qd, js)
        np.testing.assert_allclose(tau, robot.inverse_dynamics(js.q, js.qd, js.qdd), atol=1e-10)
        np.testing.assert_allclose(ctrl.last.commanded_acceleration, js.qdd, atol=1e-12)
        np.testing.assert_allclose(ctrl.last.joint_error, 0.0, atol=1e-15)


def test_law_is_B_y_plus_N():
    robot = itech()
    kp, kd = np.array([100, 200, 300, 400, 500, 600.0]), np.array([20, 28, 35, 40, 45, 49.0])
    ctrl = ComputedTorque(robot, ComputedTorqueConfig(kp=kp, kd=np.diag(kd), saturate=False))
    rng = np.random.default_rng(2)
    ref = JointSample(0.0, Q_ITECH, rng.normal(size=6), rng.normal(size=6))
    q, qd = Q_ITECH + rng.uniform(-0.1, 0.1, 6), rng.normal(size=6)
    tau = ctrl.torques(0.0, q, qd, ref)
    y = ref.qdd + kd * (ref.qd - qd) + kp * (ref.q - q)
    np.testing.assert_allclose(tau, robot.mass_matrix(q) @ y + robot.nonlinear_effects(q, qd),
                               atol=1e-10)


def test_closed_loop_joint_error_obeys_linear_ode():
    robot = itech()
    kp = np.array([400.0, 400.0, 900.0, 900.0, 1600.0, 1600.0])
    kd = 2.0 * np.sqrt(kp) * np.array([1.0, 0.7, 1.0, 0.7, 1.0, 1.3])
    ctrl = ComputedTorque(robot, ComputedTorqueConfig(kp=kp, kd=kd, saturate=False))
    joints = sine_joints(Q_ITECH, 0.3, seed=3)
    rng = np.random.default_rng(4)
    j0 = joints(0.0)
    ts, Q, QD = closed_loop(robot, ctrl, joints, j0.q + rng.uniform(-0.1, 0.1, 6),
                            j0.qd + rng.uniform(-0.5, 0.5, 6), 1e-3, 300)
    E = np.array([joints(t).q for t in ts]) - Q
    ED = np.array([joints(t).qd for t in ts]) - QD
    np.testing.assert_allclose(E, linear_error(ts, E[0], ED[0], kp, kd), atol=1e-6)
    assert np.abs(E[-1]).max() < 0.05 * np.abs(E[0]).max()
