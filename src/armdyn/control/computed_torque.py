"""Joint-space computed-torque control (inverse dynamics in joint space).

Siciliano et al. 2009, §8.5.3 (the joint-space form of thesis eq. 4.11–4.13):

    y = q̈_d + K_D (q̇_d − q̇) + K_P (q_d − q)
    τ = B(q) y + N(q, q̇),   N = C(q, q̇) q̇ + g(q)

computed as one RNEA pass τ = RNEA(q, q̇, y) (equal to B y + N, armature included). On the exact
model the joint error obeys ë + K_D ė + K_P e = 0; at q = q_d, q̇ = q̇_d the torque is the
inverse dynamics of the reference.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn.control._common import ControllerBase, check_flag, config_from_mapping
from armdyn.control.gains import GainLike, gain_diagonal
from armdyn.errors import ControlError
from armdyn.model.model import Model
from armdyn.robot import Robot
from armdyn.trajectory.base import JointSample

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ComputedTorqueConfig:
    """Settings of :class:`ComputedTorque`.

    Attributes:
        kp: K_P [1/s²], scalar, (n,) or diagonal (n, n), ≥ 0.
        kd: K_D [1/s], same forms.
        saturate: clip torques at the effort limits.
        effort_limit: limits [N·m] (scalar or (n,)); None = the model's.
    """

    kp: GainLike = 400.0
    kd: GainLike = 40.0
    saturate: bool = True
    effort_limit: ArrayLike | None = None

    def __post_init__(self) -> None:
        check_flag("saturate", self.saturate)

    @classmethod
    def from_dict(cls, options: Mapping[str, Any] | None) -> "ComputedTorqueConfig":
        """From a mapping of option names (ControlError on an unknown one, listing the valid)."""
        return config_from_mapping(cls, options)


class ComputedTorque(ControllerBase):
    """Joint-space computed torque; see the module docstring.

    Args:
        robot: the robot; its model is what the controller believes unless ``model`` is given.
        config: the settings (default :class:`ComputedTorqueConfig`).
        model: a model the controller believes instead (same joints as ``robot``).

    The reference is a JointSample; ``last`` holds joint_error, joint_velocity_error and
    commanded_acceleration y.
    """

    reference_type = JointSample

    def __init__(self, robot: Robot, config: ComputedTorqueConfig | None = None, *,
                 model: Model | None = None) -> None:
        cfg = ComputedTorqueConfig() if config is None else config
        if not isinstance(cfg, ComputedTorqueConfig):
            raise ControlError(f"config: expected a ComputedTorqueConfig, "
                               f"got {type(cfg).__name__}")
        super().__init__(robot, model, cfg.saturate, cfg.effort_limit)
        self.config = cfg
        self._kp = gain_diagonal(cfg.kp, self._n, "kp")
        self._kd = gain_diagonal(cfg.kd, self._n, "kd")

    @classmethod
    def from_options(cls, robot: Robot, options: Mapping[str, Any] | None = None, *,
                     model: Model | None = None) -> "ComputedTorque":
        """Build from a mapping of option names."""
        return cls(robot, ComputedTorqueConfig.from_dict(options), model=model)

    def torques(self, t: float, q: FloatArray, qd: FloatArray,
                reference: JointSample) -> FloatArray:
        """(n,) joint torques [N·m] for measured ``q``, ``qd`` and the joint reference."""
        self._check_joint_reference(reference)
        e = reference.q - q
        ed = reference.qd - qd
        y = reference.qdd + self._kd * ed + self._kp * e
        tau_cmd = self._robot.inverse_dynamics(q, qd, y)
        return self._finish(t, tau_cmd, joint_error=e, joint_velocity_error=ed,
                            commanded_acceleration=y)
