"""Tiny controllers and references for the simulator tests (the real ones live elsewhere)."""

from __future__ import annotations

import numpy as np

from armdyn.control.base import TickInfo
from armdyn.trajectory.base import JointSample, TaskSample

#: a start configuration of ITECH away from singularities and limits [rad]
Q0 = np.array([0.3, 0.5, -0.2, 1.2, 0.4, 0.3])


class ZeroTorque:
    """τ = 0."""

    def __init__(self, dof: int) -> None:
        self._n = dof
        self.last: TickInfo | None = None

    @property
    def dof(self) -> int:
        return self._n

    def reset(self) -> None:
        self.last = None

    def torques(self, t, q, qd, reference):  # noqa: ANN001
        return np.zeros(self._n)


class ConstantTorque(ZeroTorque):
    def __init__(self, tau) -> None:  # noqa: ANN001
        super().__init__(len(tau))
        self._tau = np.asarray(tau, dtype=float)

    def torques(self, t, q, qd, reference):  # noqa: ANN001
        return self._tau.copy()


class Recorder(ZeroTorque):
    """Records what it is given; returns τ_i = tick index + 1 on every joint (small torques)."""

    def __init__(self, dof: int, scale: float = 1e-3) -> None:
        super().__init__(dof)
        self.scale = scale
        self.reset()

    def reset(self) -> None:
        self.t: list[float] = []
        self.q: list[np.ndarray] = []
        self.qd: list[np.ndarray] = []
        self.refs: list[object] = []
        self.last = None

    def torques(self, t, q, qd, reference):  # noqa: ANN001
        self.t.append(t)
        self.q.append(np.array(q))
        self.qd.append(np.array(qd))
        self.refs.append(reference)
        return np.full(self._n, self.scale * len(self.t))


class JointPDGravity(ZeroTorque):
    """τ = K_P (q_d − q) + K_D (q̇_d − q̇) + g(q) with the controller's own robot model."""

    def __init__(self, robot, kp: float, kd: float) -> None:  # noqa: ANN001
        super().__init__(robot.dof)
        self.robot, self.kp, self.kd = robot, kp, kd

    def torques(self, t, q, qd, reference):  # noqa: ANN001
        return (self.kp * (reference.q - q) + self.kd * (reference.qd - qd)
                + self.robot.gravity_torques(q))


class ComputedTorqueJoint(JointPDGravity):
    """τ = B(q)(q̈_d + K_D ė + K_P e) + n(q, q̇)."""

    def torques(self, t, q, qd, reference):  # noqa: ANN001
        y = reference.qdd + self.kd * (reference.qd - qd) + self.kp * (reference.q - q)
        return self.robot.mass_matrix(q) @ y + self.robot.nonlinear_effects(q, qd)


class TaskInverseDynamics(ZeroTorque):
    """Resolved-acceleration control on the position and orientation of the end frame
    (thesis §4.3): y = J⁺(a_d + K_D ė + K_P e − J̇q̇), τ = B y + n."""

    def __init__(self, robot, kp: float, kd: float) -> None:  # noqa: ANN001
        super().__init__(robot.dof)
        self.robot, self.kp, self.kd = robot, kp, kd

    def torques(self, t, q, qd, ref):  # noqa: ANN001
        r = self.robot
        T = r.forward_kinematics(q)
        J = r.jacobian(q)
        v = J @ qd
        R = T[:3, :3]
        Re = ref.rotation @ R.T
        eo = 0.5 * np.array([Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1]])
        ep = ref.position - T[:3, 3]
        a = np.concatenate([ref.linear_acceleration, ref.angular_acceleration])
        a += self.kd * (np.concatenate([ref.linear_velocity, ref.angular_velocity]) - v)
        a += self.kp * np.concatenate([ep, eo])
        a -= r.jacobian_dot_qdot(q, qd)
        y = np.linalg.solve(J, a)
        return r.mass_matrix(q) @ y + r.nonlinear_effects(q, qd)


class HoldJoint:
    """A joint reference at rest at q."""

    def __init__(self, q, duration: float = 100.0) -> None:  # noqa: ANN001
        self.q = np.asarray(q, dtype=float)
        self.duration = duration

    def sample(self, t: float) -> JointSample:
        z = np.zeros_like(self.q)
        return JointSample(t=t, q=self.q.copy(), qd=z, qdd=z.copy())


class SineJoint:
    """q_d(t) = q0 + A sin(ω t) (smooth, with analytic derivatives)."""

    def __init__(self, q0, amp, omega: float, duration: float = 100.0) -> None:  # noqa: ANN001
        self.q0 = np.asarray(q0, dtype=float)
        self.amp = np.asarray(amp, dtype=float)
        self.omega = omega
        self.duration = duration

    def sample(self, t: float) -> JointSample:
        s, c = np.sin(self.omega * t), np.cos(self.omega * t)
        w = self.omega
        return JointSample(t=t, q=self.q0 + self.amp * s, qd=self.amp * w * c,
                           qdd=-self.amp * w * w * s)


class HoldPose:
    """A task reference at rest at a pose."""

    def __init__(self, T, duration: float = 100.0) -> None:  # noqa: ANN001
        self.T = np.asarray(T, dtype=float)
        self.duration = duration

    def sample(self, t: float) -> TaskSample:
        z = np.zeros(3)
        return TaskSample(t=t, position=self.T[:3, 3].copy(), rotation=self.T[:3, :3].copy(),
                          linear_velocity=z, angular_velocity=z, linear_acceleration=z,
                          angular_acceleration=z)
