"""Helpers of the controller tests: small DH chains, references built from joint motions, a
fixed-step RK4 closed loop over ``robot.forward_dynamics`` and the linear error ODE's solution.

The closed loop evaluates the controller at every RK4 stage (continuous-time control, no delay,
no zero-order hold), so with the exact model the task error must follow the linear ODE up to the
integrator's error.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import scipy.linalg

import armdyn
from armdyn.model.dh import DHJoint, model_from_dh
from armdyn.robot import Robot
from armdyn.trajectory.base import JointSample, TaskSample

HALF_PI = math.pi / 2


def chain7() -> Robot:
    """A 7-joint anthropomorphic (redundant) arm, standard DH, gravity −z."""
    d = [0.34, 0.0, 0.40, 0.0, 0.40, 0.0, 0.126]
    alpha = [-HALF_PI, HALF_PI, HALF_PI, -HALF_PI, -HALF_PI, HALF_PI, 0.0]
    masses = [3.0, 3.0, 2.5, 2.5, 1.5, 1.0, 0.5]
    joints = [
        DHJoint(a=0.0, alpha=alpha[i], d=d[i], theta=0.0, mass=masses[i],
                com=(0.01, -0.02, 0.03), inertia=np.diag([0.02, 0.025, 0.015]) * masses[i],
                effort_limit=200.0)
        for i in range(7)
    ]
    return Robot(model_from_dh(joints, name="chain7"))


def chain3() -> Robot:
    """A 3-joint spatial elbow arm (base yaw, shoulder, elbow), standard DH, gravity −z."""
    joints = [
        DHJoint(a=0.0, alpha=HALF_PI, d=0.3, theta=0.0, mass=2.0, com=(0.0, -0.05, 0.0),
                inertia=np.diag([0.02, 0.01, 0.02])),
        DHJoint(a=0.4, alpha=0.0, d=0.0, theta=0.0, mass=2.0, com=(-0.2, 0.0, 0.0),
                inertia=np.diag([0.005, 0.03, 0.03])),
        DHJoint(a=0.35, alpha=0.0, d=0.0, theta=0.0, mass=1.5, com=(-0.15, 0.0, 0.0),
                inertia=np.diag([0.004, 0.02, 0.02])),
    ]
    return Robot(model_from_dh(joints, name="chain3"))


def itech() -> Robot:
    return armdyn.load_robot("itech")


class SineJoints:
    """q_r(t) = q0 + A sin(w t + c): a smooth joint motion with analytic derivatives."""

    def __init__(self, q0: np.ndarray, amp: np.ndarray, w: np.ndarray, phase: np.ndarray) -> None:
        self.q0, self.amp, self.w, self.phase = q0, amp, w, phase

    def __call__(self, t: float) -> JointSample:
        s = np.sin(self.w * t + self.phase)
        c = np.cos(self.w * t + self.phase)
        return JointSample(t, self.q0 + self.amp * s, self.amp * self.w * c,
                           -self.amp * self.w ** 2 * s)


def sine_joints(q0: np.ndarray, scale: float = 0.2, seed: int = 0) -> SineJoints:
    rng = np.random.default_rng(seed)
    n = q0.shape[0]
    return SineJoints(q0, scale * rng.uniform(0.5, 1.0, n), rng.uniform(1.0, 3.0, n),
                      rng.uniform(0.0, 2 * math.pi, n))


def task_of(robot: Robot, js: JointSample) -> TaskSample:
    """The end frame's motion when the joints follow ``js`` (an exactly consistent reference)."""
    T = robot.forward_kinematics(js.q)
    J = robot.jacobian(js.q)
    v = J @ js.qd
    acc = J @ js.qdd + robot.jacobian_dot_qdot(js.q, js.qd)
    return TaskSample(js.t, T[:3, 3].copy(), T[:3, :3].copy(), v[:3], v[3:], acc[:3], acc[3:])


def task_reference(robot: Robot, joints: Callable[[float], JointSample]
                   ) -> Callable[[float], TaskSample]:
    return lambda t: task_of(robot, joints(t))


def static_task(robot: Robot, q: np.ndarray) -> TaskSample:
    T = robot.forward_kinematics(q)
    z = np.zeros(3)
    return TaskSample(0.0, T[:3, 3].copy(), T[:3, :3].copy(), z, z, z, z)


def closed_loop(plant: Robot, controller, reference: Callable[[float], object], q0: np.ndarray,
                qd0: np.ndarray, dt: float, steps: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RK4 over plant.forward_dynamics with τ = controller(t, x, reference(t)) at every stage.

    Returns (t (steps+1,), q (steps+1, n), qd (steps+1, n)).
    """
    n = q0.shape[0]

    def f(t: float, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tau = controller.torques(t, q, qd, reference(t))
        return qd, plant.forward_dynamics(q, qd, tau)

    ts = np.arange(steps + 1) * dt
    Q = np.empty((steps + 1, n))
    QD = np.empty((steps + 1, n))
    q, qd = q0.astype(float).copy(), qd0.astype(float).copy()
    Q[0], QD[0] = q, qd
    for k in range(steps):
        t = ts[k]
        k1q, k1v = f(t, q, qd)
        k2q, k2v = f(t + dt / 2, q + dt / 2 * k1q, qd + dt / 2 * k1v)
        k3q, k3v = f(t + dt / 2, q + dt / 2 * k2q, qd + dt / 2 * k2v)
        k4q, k4v = f(t + dt, q + dt * k3q, qd + dt * k3v)
        q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if not (np.isfinite(q).all() and np.isfinite(qd).all()):
            raise AssertionError(f"closed loop diverged at t = {t:.4f}")
        Q[k + 1], QD[k + 1] = q, qd
    return ts, Q, QD


def linear_error(ts: np.ndarray, e0: np.ndarray, ed0: np.ndarray, kp: np.ndarray,
                 kd: np.ndarray) -> np.ndarray:
    """(len(ts), m) solution of ë + kd ė + kp e = 0 per component, by the matrix exponential."""
    out = np.empty((ts.shape[0], e0.shape[0]))
    for i in range(e0.shape[0]):
        A = np.array([[0.0, 1.0], [-kp[i], -kd[i]]])
        x0 = np.array([e0[i], ed0[i]])
        out[:, i] = [(scipy.linalg.expm(A * t) @ x0)[0] for t in ts]
    return out


def wrap(x: np.ndarray) -> np.ndarray:
    return (x + math.pi) % (2 * math.pi) - math.pi
