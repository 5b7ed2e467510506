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
- :class:`AdaptiveTaskSpaceID` — the same with the payload estimated online and fed into its model.
- :class:`TaskImpedance` — task-space impedance (stiffness, damping, optional inertia).

:func:`make_controller` builds any of them by name from a mapping of options (as a scenario
file gives them), with clear errors for unknown names and options. Controllers are found in one
registry: a new controller is one new module whose class carries
``@register_controller("name", config=ItsConfig)`` (see :mod:`armdyn.control.base`); scenario
files (``controller: {type: name, ...}``), ``armdyn run`` and sweeps then reach it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Final

from armdyn.control._common import check_controller, config_from_mapping
from armdyn.control.adaptive_tsid import AdaptiveTaskSpaceID, AdaptiveTSIDConfig
from armdyn.control._task import ORIENTATION_ERRORS, TASK_DIRECTIONS
from armdyn.control.base import (ALIASES, REGISTRY, Controller, ControllerEntry, TickInfo,
                                controller_entry, register_controller, unregister_controller)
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

def _import_controller_modules() -> None:
    """Import every module of this package, so that a new controller module whose class carries
    ``@register_controller`` is registered without being named anywhere else."""
    import importlib
    import pkgutil

    for m in sorted(m.name for m in pkgutil.iter_modules(__path__)):
        if not m.startswith("_"):
            importlib.import_module(f"{__name__}.{m}")


register_controller("task_space_id", config=TaskSpaceIDConfig,
                    aliases=("task_space_inverse_dynamics",))(TaskSpaceInverseDynamics)
register_controller("computed_torque", config=ComputedTorqueConfig)(ComputedTorque)
register_controller("joint_pd_gravity", config=JointPDGravityConfig)(JointPDGravity)
register_controller("task_pd_gravity", config=TaskPDGravityConfig)(TaskPDGravity)


class _Classes(Mapping[str, type]):
    """Read-only view name -> class of the registry (what :data:`CONTROLLERS` was)."""

    def __getitem__(self, key: str) -> type:
        return REGISTRY[key].cls

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter(REGISTRY)

    def __len__(self) -> int:
        return len(REGISTRY)


_import_controller_modules()


#: controller name -> class, a live view of the registry (:func:`register_controller` adds to it)
CONTROLLERS: Final[Mapping[str, type]] = _Classes()


def make_controller(kind: str, robot: Robot, options: Mapping[str, Any] | None = None, *,
                    model: Model | None = None) -> Controller:
    """A controller by name (a registered name or alias) from a mapping of its options.

    Args:
        kind: a name of :data:`CONTROLLERS` (``"task_space_id"``, ``"computed_torque"``,
            ``"joint_pd_gravity"``, ``"task_pd_gravity"``, or one a plug-in registered with
            :func:`register_controller`), or an alias (``"task_space_inverse_dynamics"``).
        robot: the robot whose model the controller believes (unless ``model`` is given).
        options: option names to values, the fields of that controller's config dataclass.
        model: a model the controller believes instead of ``robot.model``.

    Raises:
        ControlError: unknown controller or option (the valid ones are listed), bad values.
    """
    entry = controller_entry(kind)
    cls = entry.cls
    if hasattr(cls, "from_options"):
        return cls.from_options(robot, options, model=model)  # type: ignore[attr-defined,no-any-return]
    if entry.config_type is not None:
        cfg = config_from_mapping(entry.config_type, options)
        return cls(robot, cfg, model=model)  # type: ignore[no-any-return]
    return cls(robot, **dict(options or {}))  # type: ignore[no-any-return]


__all__ = [
    "ALIASES",
    "AdaptiveTSIDConfig",
    "AdaptiveTaskSpaceID",
    "ImpedanceConfig",
    "TaskImpedance",
    "CONTROLLERS",
    "ControllerEntry",
    "REGISTRY",
    "ComputedTorque",
    "ComputedTorqueConfig",
    "Controller",
    "GainLike",
    "INVERSE_METHODS",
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
    "config_from_mapping",
    "controller_entry",
    "dls_damping",
    "gain_diagonal",
    "gain_matrix",
    "make_controller",
    "register_controller",
    "saturate",
    "unregister_controller",
]
