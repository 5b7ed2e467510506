"""The controller protocol: how the simulator, the ROS nodes and user code call controllers.

A controller is configured once (robot model, gains, options), then asked at each tick for
joint torques from the time, the measured joint positions and velocities and the reference of
that instant. It keeps what it computed at its last tick in ``last`` (for logging).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from armdyn.trajectory.base import JointSample, TaskSample

FloatArray = NDArray[np.float64]


@dataclass
class TickInfo:
    """What a controller computed at its last tick.

    Attributes:
        t: time of the tick [s].
        tau_command: (n,) torques before saturation [N·m].
        tau: (n,) torques sent (after saturation, if enabled) [N·m].
        saturated: (n,) True where the torque was clipped at the effort limit.
        position_error: (3,) p_d − p in the base frame [m] (task-space controllers), else None.
        orientation_error: (3,) orientation error vector used by the law [rad], else None.
        joint_error: (n,) q_d − q (joint-space controllers), else None.
        commanded_acceleration: (n,) y = q̈ the law asked for, where it has one.
        extra: anything else a controller wants logged.
        task_acceleration: (6,) resolved task acceleration a = [a_p; a_o] (task-space inverse
            dynamics), else None.
        task_velocity_error: (6,) [ṗ_d − ṗ; orientation-rate error] of a task-space law: the
            Euler-angle rate error φ̇_d − φ̇ with Euler angles, else ω_d − ω [m/s; rad/s].
        joint_velocity_error: (n,) q̇_d − q̇ (joint-space controllers), else None.
    """

    t: float
    tau_command: FloatArray
    tau: FloatArray
    saturated: NDArray[np.bool_]
    position_error: FloatArray | None = None
    orientation_error: FloatArray | None = None
    joint_error: FloatArray | None = None
    commanded_acceleration: FloatArray | None = None
    extra: dict[str, object] = field(default_factory=dict)
    task_acceleration: FloatArray | None = None
    task_velocity_error: FloatArray | None = None
    joint_velocity_error: FloatArray | None = None


@runtime_checkable
class Controller(Protocol):
    """Anything that turns (t, q, q̇, reference) into joint torques."""

    @property
    def dof(self) -> int: ...

    @property
    def last(self) -> TickInfo | None: ...

    def reset(self) -> None:
        """Forget any internal state (integrators, filters, last tick)."""

    def torques(self, t: float, q: FloatArray, qd: FloatArray,
                reference: TaskSample | JointSample) -> FloatArray:
        """(n,) joint torques [N·m] for this tick."""
