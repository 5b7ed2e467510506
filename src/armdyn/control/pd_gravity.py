"""PD control with gravity compensation, in joint space and in task space (thesis §4.2.1).

Joint space (Siciliano et al. 2009, §8.5.2), with a :class:`~armdyn.trajectory.base.JointSample`
reference:

    τ = K_P (q_d − q) + K_D (q̇_d − q̇) + g(q)

(for a constant set point q̇_d = 0 and this is the classical −K_D q̇ form).

Task space, static-model control (thesis eq. 4.9–4.10), with a
:class:`~armdyn.trajectory.base.TaskSample` reference:

    τ = Jᵀ(q) K_P e − K_D q̇ + g(q),    e = [p_d − p; e_o]

The orientation part of Jᵀ K_P e is, by ``orientation_error``: ``"axis_angle"`` (default,
e_o = log(R_d Rᵀ)) or ``"quaternion"`` (e_o = Δε), with the geometric J_O; or ``"euler"``
(e_o = wrap(φ_d − φ)) with the analytic Jacobian J_A = T(φ)⁻¹ J_O, i.e. J_Oᵀ T(φ)⁻ᵀ K_Po φ̃
(Siciliano eq. 8.110). K_D is a joint damping (n,). Neither law uses the reference's velocity
feed-forward in task space; both hold a constant pose with zero steady-state error when the
gravity model is exact, and both are naturally compliant.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn.control._common import ControllerBase, check_flag, config_from_mapping, solve3, \
    wrap_angle
from armdyn.control._task import (OrientationErrorKind, check_orientation_options,
                                  check_task_mask)
from armdyn.control.gains import GainLike, gain_diagonal
from armdyn.errors import ControlError
from armdyn.kinematics.rotations import (euler_rate_matrix, orientation_error_axis_angle,
                                         orientation_error_quaternion, rotation_to_euler)
from armdyn.model.model import Model
from armdyn.robot import Robot
from armdyn.trajectory.base import JointSample, TaskSample

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class JointPDGravityConfig:
    """Settings of :class:`JointPDGravity`.

    These gains are torques per error, so they should follow each joint's inertia: one scalar
    for every joint over-damps light wrist joints, and a discrete-time loop at rate f is stable
    only for K_D,i / B_ii < 2 f roughly. Give (n,) gains for a real arm.

    Attributes:
        kp: K_P [N·m/rad], scalar, (n,) or diagonal (n, n), ≥ 0.
        kd: K_D [N·m·s/rad], same forms.
        saturate: clip torques at the effort limits.
        effort_limit: limits [N·m] (scalar or (n,)); None = the model's.
    """

    kp: GainLike = 100.0
    kd: GainLike = 5.0
    saturate: bool = True
    effort_limit: ArrayLike | None = None

    def __post_init__(self) -> None:
        check_flag("saturate", self.saturate)

    @classmethod
    def from_dict(cls, options: Mapping[str, Any] | None) -> "JointPDGravityConfig":
        """From a mapping of option names (ControlError on an unknown one, listing the valid)."""
        return config_from_mapping(cls, options)


class JointPDGravity(ControllerBase):
    """Joint-space PD with gravity compensation: τ = K_P q̃ + K_D q̃̇ + g(q).

    Args:
        robot: the robot; its model is what the controller believes unless ``model`` is given.
        config: the settings (default :class:`JointPDGravityConfig`).
        model: a model the controller believes instead (same joints as ``robot``).

    The reference is a JointSample; ``last`` holds joint_error, joint_velocity_error and
    ``extra["gravity"]`` (the compensation g(q)).
    """

    reference_type = JointSample

    def __init__(self, robot: Robot, config: JointPDGravityConfig | None = None, *,
                 model: Model | None = None) -> None:
        cfg = JointPDGravityConfig() if config is None else config
        if not isinstance(cfg, JointPDGravityConfig):
            raise ControlError(f"config: expected a JointPDGravityConfig, "
                               f"got {type(cfg).__name__}")
        super().__init__(robot, model, cfg.saturate, cfg.effort_limit)
        self.config = cfg
        self._kp = gain_diagonal(cfg.kp, self._n, "kp")
        self._kd = gain_diagonal(cfg.kd, self._n, "kd")

    @classmethod
    def from_options(cls, robot: Robot, options: Mapping[str, Any] | None = None, *,
                     model: Model | None = None) -> "JointPDGravity":
        """Build from a mapping of option names."""
        return cls(robot, JointPDGravityConfig.from_dict(options), model=model)

    def torques(self, t: float, q: FloatArray, qd: FloatArray,
                reference: JointSample) -> FloatArray:
        """(n,) joint torques [N·m] for measured ``q``, ``qd`` and the joint reference."""
        self._check_joint_reference(reference)
        g = self._robot.gravity_torques(q)
        e = reference.q - q
        ed = reference.qd - qd
        tau_cmd = self._kp * e + self._kd * ed + g
        return self._finish(t, tau_cmd, joint_error=e, joint_velocity_error=ed,
                            extra={"gravity": g})


@dataclass(frozen=True)
class TaskPDGravityConfig:
    """Settings of :class:`TaskPDGravity`.

    Attributes:
        kp_position: K_Pp [N/m], scalar, 3 numbers or diagonal 3x3, ≥ 0.
        kp_orientation: K_Po [N·m/rad]; None = the same as ``kp_position``.
        kd: joint damping K_D [N·m·s/rad], scalar, (n,) or diagonal (n, n).
        orientation_error: ``"axis_angle"`` | ``"quaternion"`` | ``"euler"``.
        euler_sequence: ``"ZYZ"`` | ``"XYZ"`` | ``"ZYX"`` (for ``"euler"``).
        task_mask: 6 booleans (x, y, z, rx, ry, rz) for the directions to control; None = all.
        saturate: clip torques at the effort limits.
        effort_limit: limits [N·m] (scalar or (n,)); None = the model's.
    """

    kp_position: GainLike = 1000.0
    kp_orientation: GainLike | None = None
    kd: GainLike = 10.0
    orientation_error: OrientationErrorKind = "axis_angle"
    euler_sequence: str = "ZYZ"
    task_mask: Sequence[bool] | None = None
    saturate: bool = True
    effort_limit: ArrayLike | None = None

    def __post_init__(self) -> None:
        check_orientation_options(self.orientation_error, self.euler_sequence)
        check_flag("saturate", self.saturate)

    @classmethod
    def from_dict(cls, options: Mapping[str, Any] | None) -> "TaskPDGravityConfig":
        """From a mapping of option names (ControlError on an unknown one, listing the valid)."""
        return config_from_mapping(cls, options)


class TaskPDGravity(ControllerBase):
    """Task-space PD with gravity compensation (static-model control, thesis eq. 4.10).

    τ = Jᵀ K_P e − K_D q̇ + g(q); see the module docstring. Works for any n (no inverse of J).
    The reference is a TaskSample; ``last`` holds position_error, orientation_error and
    ``extra["wrench"]`` (K_P e as the (6,) wrench [f; μ] applied through Jᵀ, masked
    directions zero) and ``extra["gravity"]``.
    """

    reference_type = TaskSample

    def __init__(self, robot: Robot, config: TaskPDGravityConfig | None = None, *,
                 model: Model | None = None) -> None:
        cfg = TaskPDGravityConfig() if config is None else config
        if not isinstance(cfg, TaskPDGravityConfig):
            raise ControlError(f"config: expected a TaskPDGravityConfig, got {type(cfg).__name__}")
        super().__init__(robot, model, cfg.saturate, cfg.effort_limit)
        self.config = cfg
        self._kpp = gain_diagonal(cfg.kp_position, 3, "kp_position")
        self._kpo = (self._kpp if cfg.kp_orientation is None
                     else gain_diagonal(cfg.kp_orientation, 3, "kp_orientation"))
        self._kd = gain_diagonal(cfg.kd, self._n, "kd")
        self._kind = cfg.orientation_error
        self._seq = cfg.euler_sequence
        idx = check_task_mask(cfg.task_mask, self._n)
        self._mask = None
        if idx is not None:
            m = np.zeros(6)
            m[idx] = 1.0
            m.setflags(write=False)
            self._mask = m

    @classmethod
    def from_options(cls, robot: Robot, options: Mapping[str, Any] | None = None, *,
                     model: Model | None = None) -> "TaskPDGravity":
        """Build from a mapping of option names."""
        return cls(robot, TaskPDGravityConfig.from_dict(options), model=model)

    def torques(self, t: float, q: FloatArray, qd: FloatArray,
                reference: TaskSample) -> FloatArray:
        """(n,) joint torques [N·m] for measured ``q``, ``qd`` and the task reference."""
        if not isinstance(reference, TaskSample):
            self._check_reference(reference)
        robot = self._robot
        T = robot.forward_kinematics(q)
        J = robot.jacobian(q)
        g = robot.gravity_torques(q)
        R = T[:3, :3]
        e_p = reference.position - T[:3, 3]
        w = np.empty(6)
        w[:3] = self._kpp * e_p
        if self._kind == "euler":
            phi = rotation_to_euler(R, self._seq)
            e_o = wrap_angle(rotation_to_euler(reference.rotation, self._seq) - phi)
            # J_Aᵀ K φ̃ with J_A,o = T⁻¹ J_O: the moment is T⁻ᵀ K φ̃
            w[3:] = solve3(euler_rate_matrix(phi, self._seq).T, self._kpo * e_o,
                           "T(φ) of the measured orientation (Euler singularity)")
        else:
            if self._kind == "quaternion":
                e_o = orientation_error_quaternion(reference.rotation, R)
            else:
                e_o = orientation_error_axis_angle(reference.rotation, R)
            w[3:] = self._kpo * e_o
        if self._mask is not None:
            w *= self._mask
        tau_cmd = J.T @ w - self._kd * qd + g
        return self._finish(t, tau_cmd, position_error=e_p, orientation_error=e_o,
                            extra={"wrench": w, "gravity": g})
