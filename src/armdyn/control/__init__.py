"""Controllers: configured once (robot model, gains, options), then asked at each tick for
joint torques from (t, q, q̇, reference).

Every controller follows :class:`~armdyn.control.base.Controller`::

    from armdyn.control import TaskSpaceInverseDynamics, TaskSpaceIDConfig
    ctrl = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(kp_position=900, kd_position=50,
                                                            kp_orientation=1200,
                                                            kd_orientation=75))
    tau = ctrl.torques(t, q, qd, trajectory.sample(t))   # (n,) N·m, saturated at the limits
    ctrl.last                                            # TickInfo of that tick

- :class:`JointPDGravity`, :class:`TaskPDGravity` — PD with gravity compensation (thesis §4.2.1).
- :class:`ComputedTorque` — joint-space inverse dynamics.
- :class:`TaskSpaceInverseDynamics` — task-space inverse dynamics (thesis §4.2.2–4.2.4).

:func:`make_controller` builds any of them by name from a mapping of options (as a scenario
file gives them), with clear errors for unknown names and options.
"""

from __future__ import annotations

from typing import Any, Final, Mapping

from armdyn.control._common import check_controller
from armdyn.control.adaptive_tsid import AdaptiveTaskSpaceID, AdaptiveTSIDConfig
from armdyn.control._task import ORIENTATION_ERRORS, TASK_DIRECTIONS
from armdyn.control.base import Controller, TickInfo
from armdyn.control.computed_torque import ComputedTorque, ComputedTorqueConfig
from armdyn.control.gains import GainLike, gain_diagonal, gain_matrix
from armdyn.control.impedance import ImpedanceConfig, TaskImpedance
from armdyn.control.inverse import INVERSE_METHODS, JacobianInverse, dls_damping
from armdyn.control.pd_gravity import (JointPDGravity, JointPDGravityConfig, TaskPDGravity,
                                       TaskPDGravityConfig)
from armdyn.control.saturation import saturate
from armdyn.control.task_space_id import TaskSpaceIDConfig, TaskSpaceInverseDynamics
from armdyn.errors import ControlError
from armdyn.model.model import Model
from armdyn.robot import Robot

#: controller name -> class (each has ``from_options(robot, options, model=...)``)
CONTROLLERS: Final[dict[str, type]] = {
    "task_space_id": TaskSpaceInverseDynamics,
    "computed_torque": ComputedTorque,
    "joint_pd_gravity": JointPDGravity,
    "task_pd_gravity": TaskPDGravity,
    "impedance": TaskImpedance,
    "adaptive_task_space_id": AdaptiveTaskSpaceID,
}


def make_controller(kind: str, robot: Robot, options: Mapping[str, Any] | None = None, *,
                    model: Model | None = None) -> Controller:
    """A controller by name (a key of :data:`CONTROLLERS`) from a mapping of its options.

    Args:
        kind: ``"task_space_id"``, ``"computed_torque"``, ``"joint_pd_gravity"`` or
            ``"task_pd_gravity"``.
        robot: the robot whose model the controller believes (unless ``model`` is given).
        options: option names to values, the fields of that controller's config dataclass.
        model: a model the controller believes instead of ``robot.model``.

    Raises:
        ControlError: unknown controller or option (the valid ones are listed), bad values.
    """
    cls = CONTROLLERS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        valid = ", ".join(repr(k) for k in CONTROLLERS)
        raise ControlError(f"controller: unknown controller {kind!r}; valid controllers are "
                           f"{valid}")
    return cls.from_options(robot, options, model=model)  # type: ignore[attr-defined,no-any-return]


__all__ = [
    "AdaptiveTSIDConfig",
    "AdaptiveTaskSpaceID",
    "CONTROLLERS",
    "ComputedTorque",
    "ComputedTorqueConfig",
    "Controller",
    "GainLike",
    "INVERSE_METHODS",
    "ImpedanceConfig",
    "TaskImpedance",
    "JacobianInverse",
    "JointPDGravity",
    "JointPDGravityConfig",
    "ORIENTATION_ERRORS",
    "TASK_DIRECTIONS",
    "TaskPDGravity",
    "TaskPDGravityConfig",
    "TaskSpaceIDConfig",
    "TaskSpaceInverseDynamics",
    "TickInfo",
    "check_controller",
    "dls_damping",
    "gain_diagonal",
    "gain_matrix",
    "make_controller",
    "saturate",
]
