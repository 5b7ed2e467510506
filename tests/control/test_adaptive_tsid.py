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


class _CountingSent(list):
    """The command list, counting the entries the controller reads (indexing and iteration)."""

    reads = 0

    def __getitem__(self, i):
        got = super().__getitem__(i)
        self.reads += len(got) if isinstance(i, slice) else 1
        return got

    def __iter__(self):
        for x in super().__iter__():
            self.reads += 1
            yield x

    def popleft(self):
        return self.pop(0)


def _ticks(ctrl, robot, n_ticks, dt=0.004):
    rng = np.random.default_rng(3)
    for k in range(n_ticks):
        q, qd = Q0 + rng.uniform(-0.05, 0.05, 6), rng.uniform(-0.3, 0.3, 6)
        yield k, ctrl.torques(k * dt, q, qd, _sample(robot, q))


def test_delay_bookkeeping_is_bounded_work_per_tick() -> None:
    """A latency much longer than the run: each tick reads a bounded number of sent commands
    (not all of them, which made a long run quadratic); a normal latency keeps at most its
    delay in ticks (+ 2) commands."""
    robot = armdyn.load_robot("itech")
    ticks = 400
    ctrl = AdaptiveTaskSpaceID(robot, AdaptiveTSIDConfig(latency_s=100.0))
    ctrl._sent = _CountingSent()
    for k, _ in _ticks(ctrl, robot, ticks):
        assert ctrl._sent.reads <= 10 * (k + 1), (k, ctrl._sent.reads)
    dt, delay_ticks = 0.004, 5
    ctrl = AdaptiveTaskSpaceID(robot, AdaptiveTSIDConfig(latency_s=delay_ticks * dt + 0.001))
    ctrl._sent = _CountingSent()
    for k, _ in _ticks(ctrl, robot, ticks, dt):
        assert len(ctrl._sent) <= delay_ticks + 2
    assert ctrl._sent.reads <= 10 * ticks


class _AllCommands(AdaptiveTaskSpaceID):
    """The applied torque from every command ever sent (the definition, O(k) a tick)."""

    def _applied(self, a, b):
        lat = float(self.config.latency_s)
        every = getattr(self, "_every", [])
        self._every = every
        every.append(self._sent[-1])
        if lat == 0.0:
            return every[-1][1]
        total = np.zeros(self._n)
        for j, (tj, tau) in enumerate(every):
            lo = -np.inf if j == 0 else tj + lat
            hi = every[j + 1][0] + lat if j + 1 < len(every) else np.inf
            w = min(hi, b) - max(lo, a)
            if w > 0:
                total += w * tau
        return total / (b - a)


@pytest.mark.parametrize("latency_s", [0.0, 0.004, 0.0137, 0.02, 5.0])
def test_delayed_torque_route_matches_the_definition(latency_s) -> None:
    """The pruned bookkeeping gives bit-identical torques to the sum over every command sent."""
    robot = armdyn.load_robot("itech")
    cfg = AdaptiveTSIDConfig(latency_s=latency_s, inverse="inverse")
    fast, ref = AdaptiveTaskSpaceID(robot, cfg), _AllCommands(robot, cfg)
    for (_, a), (_, b) in zip(_ticks(fast, robot, 120), _ticks(ref, robot, 120)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(fast.parameter_history()[1], ref.parameter_history()[1])
