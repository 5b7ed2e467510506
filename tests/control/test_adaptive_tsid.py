"""The adaptive task-space inverse dynamics controller: with the estimate in place its torque
equals the plain task-space law over ``model.with_payload`` (the model it says it believes —
built by a different path: the payload merged into the last link, then RNEA), ``adapt: false``
is the plain law, and the registry and options."""

from __future__ import annotations

import numpy as np
import pytest

import armdyn
from armdyn.control import (CONTROLLERS, AdaptiveTaskSpaceID, AdaptiveTSIDConfig,
                            TaskSpaceIDConfig, TaskSpaceInverseDynamics)
from armdyn.errors import ControlError
from armdyn.trajectory.base import TaskSample

Q0 = np.array([-2.382643, 0.178019, -0.252621, -1.871798, 0.218550, -1.957085])
MASS, COM = 1.6, np.array([0.02, 0.01, 0.04])


def _sample(robot, q):
    T = robot.forward_kinematics(q)
    return TaskSample(t=0.0, position=T[:3, 3] + [0.01, -0.02, 0.005], rotation=T[:3, :3],
                      linear_velocity=np.array([0.1, 0.0, -0.2]),
                      angular_velocity=np.array([0.0, 0.1, 0.0]),
                      linear_acceleration=np.array([1.0, -0.5, 0.3]),
                      angular_acceleration=np.zeros(3))


def test_registered_and_options() -> None:
    robot = armdyn.load_robot("itech")
    assert CONTROLLERS["adaptive_task_space_id"] is AdaptiveTaskSpaceID
    c = AdaptiveTaskSpaceID.from_options(robot, {"kp_position": 900, "source": "wrench"})
    assert c.config.source == "wrench"
    with pytest.raises(ControlError, match="source"):
        AdaptiveTSIDConfig(source="vision")
    with pytest.raises(ControlError, match="forgetting"):
        AdaptiveTSIDConfig(forgetting=1.5)
    with pytest.raises(ControlError):
        AdaptiveTaskSpaceID.from_options(robot, {"kp": 1})


def test_torque_equals_the_law_over_the_model_with_the_payload() -> None:
    robot = armdyn.load_robot("itech")
    loaded = robot.model.with_payload(MASS, COM)
    ctrl = AdaptiveTaskSpaceID(robot, AdaptiveTSIDConfig(inverse="inverse", saturate=False))
    # exact data (torques of the merged model) give the estimator the payload exactly
    rng = np.random.default_rng(0)
    lr = robot.with_model(loaded)
    for _ in range(30):
        q, qd, qdd = rng.uniform(-1.5, 1.5, 6), rng.uniform(-2, 2, 6), rng.uniform(-5, 5, 6)
        ctrl.estimator.update(ctrl.estimator.payload_regressor(q, qd, qdd),
                              lr.inverse_dynamics(q, qd, qdd) - robot.inverse_dynamics(q, qd, qdd))
    ctrl._pi = ctrl.estimator.model_parameters()       # what a tick after an update sets
    ref = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(inverse="inverse", saturate=False),
                                   model=loaded)
    for _ in range(3):
        q, qd = Q0 + rng.uniform(-0.1, 0.1, 6), rng.uniform(-0.5, 0.5, 6)
        s = _sample(robot, q)
        np.testing.assert_allclose(ctrl.torques(0.0, q, qd, s), ref.torques(0.0, q, qd, s),
                                   rtol=1e-9, atol=1e-9)


def test_without_adaptation_it_is_the_plain_law() -> None:
    robot = armdyn.load_robot("itech")
    ctrl = AdaptiveTaskSpaceID(robot, AdaptiveTSIDConfig(adapt=False))
    plain = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig())
    rng = np.random.default_rng(1)
    for k in range(4):
        q, qd = Q0 + rng.uniform(-0.1, 0.1, 6), rng.uniform(-0.5, 0.5, 6)
        s = _sample(robot, q)
        np.testing.assert_allclose(ctrl.torques(0.004 * k, q, qd, s),
                                   plain.torques(0.004 * k, q, qd, s), rtol=1e-12, atol=1e-12)
    t, m = ctrl.estimate_history()
    assert t.size == 3                                 # one update per interval
    ctrl.reset()
    assert ctrl.estimate_history()[0].size == 0 and np.isnan(ctrl.payload_estimate_kg)
