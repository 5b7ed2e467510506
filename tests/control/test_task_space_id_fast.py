"""The fused task-space tick's shortcuts: the packed reference row, the kernel's non-finite
report and the TickInfo built on first access of ``last``."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.control import TaskSpaceIDConfig, TaskSpaceInverseDynamics
from armdyn.control import fused
from armdyn.errors import ControlError
from armdyn.trajectory.base import TaskSample
from control_testing import itech, sine_joints, task_of

Q_ITECH = np.array([0.3, 0.5, -0.4, 1.0, 0.6, -0.3])
FIELDS = ("tau", "tau_command", "saturated", "position_error", "orientation_error",
          "commanded_acceleration", "task_acceleration", "task_velocity_error")


def _packed(s: TaskSample) -> np.ndarray:
    return np.concatenate([s.position, np.ravel(s.rotation), s.linear_velocity,
                           s.angular_velocity, s.linear_acceleration, s.angular_acceleration])


def _with_packed(s: TaskSample, packed) -> TaskSample:  # noqa: ANN001
    return TaskSample(s.t, s.position, s.rotation, s.linear_velocity, s.angular_velocity,
                      s.linear_acceleration, s.angular_acceleration, packed)


@pytest.mark.parametrize("kind", ["euler", "quaternion"])
def test_packed_reference_gives_the_same_tick_bit_for_bit(kind):
    robot = itech()
    cfg = TaskSpaceIDConfig(orientation_error=kind, inverse="inverse")
    a = TaskSpaceInverseDynamics(robot, cfg)
    b = TaskSpaceInverseDynamics(robot, cfg)
    joints = sine_joints(Q_ITECH, 0.3, seed=5)
    rng = np.random.default_rng(6)
    for k in range(6):
        ref = task_of(robot, joints(0.1 * k))
        q = ref_q = joints(0.1 * k).q + rng.uniform(-0.1, 0.1, 6)
        qd = rng.uniform(-0.5, 0.5, 6)
        for packed in (_packed(ref), list(_packed(ref)), np.repeat(_packed(ref), 2)[::2]):
            ta = a.torques(0.1 * k, q, qd, ref)
            tb = b.torques(0.1 * k, ref_q, qd, _with_packed(ref, packed))
            np.testing.assert_array_equal(ta, tb)
            assert a.last.extra["fused"] and b.last.extra["fused"]
            for name in FIELDS:
                np.testing.assert_array_equal(getattr(a.last, name), getattr(b.last, name),
                                              err_msg=name)


def test_kernel_reports_a_non_finite_command():
    robot = itech()
    ctrl = TaskSpaceInverseDynamics(robot)
    T = robot.forward_kinematics(Q_ITECH)
    z = np.zeros(3)
    ref = TaskSample(0.0, T[:3, 3].copy(), T[:3, :3].copy(), z, z, z, z)
    out = np.empty(3 * 6 + 19)
    args = (ctrl._opts, ctrl._params, ctrl._effort, out)
    qd = np.full(6, 10.0)
    assert fused.tsid_tick(ctrl._pk, Q_ITECH, qd, _packed(ref), ctrl._gains24, *args) >= 0
    huge = np.full(12, 1e308)                       # K_D (ṗ_d − ṗ) overflows to ±inf
    assert fused.tsid_tick(ctrl._pk, Q_ITECH, qd, _packed(ref), huge, *args) == -1
    assert not np.isfinite(out[6:12]).all()


def test_last_is_built_lazily_and_survives_a_failed_tick():
    robot = itech()
    ctrl = TaskSpaceInverseDynamics(robot)
    T = robot.forward_kinematics(Q_ITECH + 0.05)
    z = np.zeros(3)
    good = TaskSample(0.0, T[:3, 3].copy(), T[:3, :3].copy(), z, z, z, z)
    tau = ctrl.torques(0.25, Q_ITECH, np.zeros(6), good)
    np.testing.assert_array_equal(tau, ctrl.last.tau)
    assert ctrl.last.t == 0.25 and ctrl.last is ctrl.last
    tau2 = ctrl.torques(0.5, Q_ITECH, np.zeros(6), good)
    before = ctrl.last                      # not read between this tick and the failing one
    ctrl.torques(0.75, Q_ITECH, np.zeros(6), good)
    # R_d = I is the ZYZ Euler singularity; a list q takes the composed path, which raises
    singular = TaskSample(0.0, T[:3, 3].copy(), np.eye(3), z, z, z, z)
    with pytest.raises(ControlError):
        ctrl.torques(1.0, Q_ITECH.tolist(), np.zeros(6), singular)
    assert ctrl.last.t == 0.75 and ctrl.last.extra["fused"]    # the last good tick
    assert before.t == 0.5
    np.testing.assert_array_equal(before.tau, tau2)
    ctrl.torques(1.25, Q_ITECH, np.zeros(6), good)
    ctrl.reset()
    assert ctrl.last is None
