"""PD with gravity compensation holds a pose against gravity with zero steady-state error; with
a wrong gravity model its steady state is the one statics predicts."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from armdyn.control import (Controller, JointPDGravity, JointPDGravityConfig, TaskPDGravity,
                            TaskPDGravityConfig)
from armdyn.kinematics.rotations import geodesic_angle
from armdyn.trajectory.base import JointSample
from control_testing import chain3, chain7, closed_loop, itech, static_task

Q_ITECH = np.array([0.3, 0.5, -0.4, 1.0, 0.6, -0.3])
# joint gains scaled to the ITECH arm's joint inertias (its wrist is light)
KP_J = np.array([200.0, 200.0, 40.0, 40.0, 10.0, 10.0])
KD_J = np.array([20.0, 20.0, 3.0, 3.0, 0.5, 0.5])


def hold(q):
    z = np.zeros(q.shape[0])
    return JointSample(0.0, q, z, z)


def test_joint_pd_gravity_holds_a_pose_with_zero_error():
    robot = itech()
    ctrl = JointPDGravity(robot, JointPDGravityConfig(kp=KP_J, kd=KD_J))
    assert isinstance(ctrl, Controller)
    ref = hold(Q_ITECH)
    assert np.abs(robot.gravity_torques(Q_ITECH)).max() > 1.0     # gravity does matter here
    q0 = Q_ITECH + np.array([0.1, -0.1, 0.1, -0.1, 0.1, -0.1])
    ts, Q, QD = closed_loop(robot, ctrl, lambda t: ref, q0, np.zeros(6), 1e-3, 4000)
    np.testing.assert_allclose(Q[-1], Q_ITECH, atol=1e-6)
    np.testing.assert_allclose(QD[-1], 0.0, atol=1e-5)
    np.testing.assert_allclose(ctrl.last.extra["gravity"], robot.gravity_torques(Q[-1]))


def test_joint_pd_law_and_statics_with_a_wrong_gravity_model():
    """Plant with a payload, controller without: at rest K_P (q_d − q) = g_p(q) − g_m(q)."""
    robot = itech()
    plant = robot.with_model(robot.model.with_payload(1.0))
    ctrl = JointPDGravity(plant, JointPDGravityConfig(kp=KP_J, kd=KD_J, saturate=False),
                          model=robot.model)
    rng = np.random.default_rng(1)
    q, qd = Q_ITECH + rng.uniform(-0.1, 0.1, 6), rng.normal(size=6)
    ref = JointSample(0.0, Q_ITECH, rng.normal(size=6), np.zeros(6))
    tau = ctrl.torques(0.0, q, qd, ref)
    np.testing.assert_allclose(
        tau, KP_J * (Q_ITECH - q) + KD_J * (ref.qd - qd) + robot.gravity_torques(q), atol=1e-12)
    ts, Q, QD = closed_loop(plant, ctrl, lambda t: hold(Q_ITECH), Q_ITECH, np.zeros(6),
                            1e-3, 6000)
    q_ss = scipy.optimize.fsolve(
        lambda x: KP_J * (Q_ITECH - x) + robot.gravity_torques(x) - plant.gravity_torques(x),
        Q_ITECH, xtol=1e-13)
    assert np.abs(q_ss - Q_ITECH).max() > 1e-3
    np.testing.assert_allclose(Q[-1], q_ss, atol=1e-6)


@pytest.mark.parametrize("kind", ["axis_angle", "quaternion", "euler"])
def test_task_pd_gravity_holds_a_pose_with_zero_error(kind):
    robot = itech()
    kd = np.array([4.0, 4.0, 1.0, 1.0, 0.1, 0.1])
    ctrl = TaskPDGravity(robot, TaskPDGravityConfig(kp_position=2000.0, kp_orientation=200.0,
                                                    kd=kd, orientation_error=kind))
    ref = static_task(robot, Q_ITECH)
    q0 = Q_ITECH + np.array([0.05, -0.05, 0.05, -0.05, 0.05, -0.05])
    ts, Q, QD = closed_loop(robot, ctrl, lambda t: ref, q0, np.zeros(6), 1e-3, 3500)
    T = robot.forward_kinematics(Q[-1])
    assert np.linalg.norm(robot.forward_kinematics(q0)[:3, 3] - ref.position) > 1e-2
    np.testing.assert_allclose(T[:3, 3], ref.position, atol=1e-6)
    assert geodesic_angle(T[:3, :3], ref.rotation) < 1e-5
    np.testing.assert_allclose(QD[-1], 0.0, atol=1e-4)


def test_task_pd_law_is_JT_K_e_minus_KD_qd_plus_g():
    robot = chain7()
    n = robot.dof
    ctrl = TaskPDGravity(robot, TaskPDGravityConfig(kp_position=[100.0, 200.0, 300.0],
                                                    kp_orientation=5.0, kd=2.0,
                                                    saturate=False))
    rng = np.random.default_rng(3)
    q, qd = rng.uniform(-1, 1, n), rng.normal(size=n)
    ref = static_task(robot, q + 0.1)
    tau = ctrl.torques(0.0, q, qd, ref)
    T = robot.forward_kinematics(q)
    from armdyn.kinematics.rotations import orientation_error_axis_angle
    w = np.r_[np.array([100.0, 200.0, 300.0]) * (ref.position - T[:3, 3]),
              5.0 * orientation_error_axis_angle(ref.rotation, T[:3, :3])]
    np.testing.assert_allclose(tau, robot.jacobian(q).T @ w - 2.0 * qd + robot.gravity_torques(q),
                               atol=1e-10)


def test_task_pd_position_only_on_a_three_joint_arm():
    robot = chain3()
    ctrl = TaskPDGravity(robot, TaskPDGravityConfig(
        kp_position=500.0, kd=3.0, task_mask=[True, True, True, False, False, False]))
    qt = np.array([0.4, 0.5, -1.1])
    ref = static_task(robot, qt)
    ts, Q, QD = closed_loop(robot, ctrl, lambda t: ref, qt + 0.1, np.zeros(3), 1e-3, 4000)
    np.testing.assert_allclose(robot.forward_kinematics(Q[-1])[:3, 3], ref.position, atol=1e-6)
    np.testing.assert_allclose(ctrl.last.extra["wrench"][3:], 0.0)
