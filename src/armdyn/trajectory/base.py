"""What a trajectory hands out: one sample of a reference at a time t.

Every trajectory in armdyn (joint-space or task-space) is an object with a ``duration`` [s]
and a ``sample(t)`` method returning one of the dataclasses below, with analytic first and
second derivatives. Times outside [0, duration] are clamped (the reference rests at its ends).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TaskSample:
    """End-frame reference at time ``t``, all expressed in the robot's base frame.

    Attributes:
        t: time [s].
        position: (3,) origin of the end frame [m].
        rotation: (3, 3) orientation of the end frame (columns are its axes in the base frame).
        linear_velocity: (3,) [m/s].
        angular_velocity: (3,) ω [rad/s].
        linear_acceleration: (3,) classical acceleration of the origin [m/s²].
        angular_acceleration: (3,) ω̇ [rad/s²].
        packed: optional (24,) C-contiguous float64 copy of the fields above, laid out
            position (3) | rotation (9, row-major) | linear_velocity (3) | angular_velocity
            (3) | linear_acceleration (3) | angular_acceleration (3), for compiled consumers
            (the fused task-space controller reads it instead of packing the fields itself).
            None (the default) when the producer did not provide it; a producer that sets it
            must keep it equal to the fields. Not part of equality or repr.
    """

    t: float
    position: FloatArray
    rotation: FloatArray
    linear_velocity: FloatArray
    angular_velocity: FloatArray
    linear_acceleration: FloatArray
    angular_acceleration: FloatArray
    packed: FloatArray | None = field(default=None, compare=False, repr=False)

    @property
    def pose(self) -> FloatArray:
        """(4, 4) homogeneous transform base <- end frame."""
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.position
        return T

    @property
    def twist(self) -> FloatArray:
        """(6,) [v; ω] in the base frame."""
        return np.concatenate([self.linear_velocity, self.angular_velocity])

    @property
    def acceleration(self) -> FloatArray:
        """(6,) [a; ω̇] in the base frame (classical linear acceleration)."""
        return np.concatenate([self.linear_acceleration, self.angular_acceleration])


@dataclass(frozen=True)
class JointSample:
    """Joint-space reference at time ``t``: q [rad or m], q̇, q̈, each (n,)."""

    t: float
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


@runtime_checkable
class TaskTrajectory(Protocol):
    """A reference for the end frame."""

    @property
    def duration(self) -> float: ...

    def sample(self, t: float) -> TaskSample: ...


@runtime_checkable
class JointTrajectory(Protocol):
    """A reference for the joints."""

    @property
    def duration(self) -> float: ...

    def sample(self, t: float) -> JointSample: ...
