"""Sample trajectories over a time grid into arrays (for plots, logs and tests)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from itertools import repeat
from typing import Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn.trajectory import _validate
from armdyn.trajectory.base import (FloatArray, JointSample, JointTrajectory, TaskSample,
                                    TaskTrajectory)

__all__ = ["TaskSamples", "JointSamples", "time_grid", "sample_task", "sample_joint"]


@dataclass(frozen=True)
class TaskSamples:
    """A task-space reference sampled at N times (base frame, SI units).

    Attributes:
        t: (N,) [s].
        position: (N, 3) [m].
        rotation: (N, 3, 3).
        linear_velocity: (N, 3) [m/s].
        angular_velocity: (N, 3) [rad/s].
        linear_acceleration: (N, 3) [m/s²].
        angular_acceleration: (N, 3) [rad/s²].
    """

    t: FloatArray
    position: FloatArray
    rotation: FloatArray
    linear_velocity: FloatArray
    angular_velocity: FloatArray
    linear_acceleration: FloatArray
    angular_acceleration: FloatArray

    def at(self, k: int) -> TaskSample:
        """Row ``k`` as one :class:`TaskSample` (views into these arrays, no copies), with
        ``packed`` = row ``k`` of :attr:`packed`."""
        return TaskSample(float(self.t[k]), self.position[k], self.rotation[k],
                          self.linear_velocity[k], self.angular_velocity[k],
                          self.linear_acceleration[k], self.angular_acceleration[k],
                          None if self.packed is None else self.packed[k])

    def rows(self, index: slice | NDArray[np.integer]) -> "TaskSamples":
        """The samples at ``index`` (a slice or an index array) as a new TaskSamples."""
        return TaskSamples(self.t[index], self.position[index], self.rotation[index],
                           self.linear_velocity[index], self.angular_velocity[index],
                           self.linear_acceleration[index], self.angular_acceleration[index])

    def iter_samples(self, start: int = 0) -> Iterator[TaskSample]:
        """Rows ``start``, ``start + 1``, ... as :class:`TaskSample`, each equal to
        ``at(k)`` (same views, same ``packed`` row), made one at a time as the iterator is
        consumed and at a lower cost per row than ``at(k)`` (for a loop over every row)."""
        P = self.packed
        return map(TaskSample, self.t[start:].tolist(), self.position[start:],
                   self.rotation[start:], self.linear_velocity[start:],
                   self.angular_velocity[start:], self.linear_acceleration[start:],
                   self.angular_acceleration[start:], repeat(None) if P is None else P[start:])

    @cached_property
    def packed(self) -> FloatArray | None:
        """(N, 24) C-contiguous float64: each row position (3) | rotation (9, row-major) |
        linear_velocity (3) | angular_velocity (3) | linear_acceleration (3) |
        angular_acceleration (3) (the layout of :attr:`TaskSample.packed`); None if the
        arrays do not have the shapes documented above. A copy made on first use and kept:
        change the sample arrays in place after that and it is stale."""
        N = np.shape(self.t)[0] if np.ndim(self.t) == 1 else -1
        parts = (self.position, self.rotation, self.linear_velocity, self.angular_velocity,
                 self.linear_acceleration, self.angular_acceleration)
        shapes = ((N, 3), (N, 3, 3), (N, 3), (N, 3), (N, 3), (N, 3))
        try:
            arrays = [np.asarray(a, dtype=np.float64) for a in parts]
        except (TypeError, ValueError):
            return None
        if N < 0 or any(a.shape != sh for a, sh in zip(arrays, shapes)):
            return None
        return np.ascontiguousarray(np.concatenate([a.reshape(N, -1) for a in arrays], axis=1))

    @property
    def speed(self) -> FloatArray:
        """(N,) ‖linear velocity‖ [m/s]."""
        return np.linalg.norm(self.linear_velocity, axis=1)

    @property
    def acceleration_norm(self) -> FloatArray:
        """(N,) ‖linear acceleration‖ [m/s²]."""
        return np.linalg.norm(self.linear_acceleration, axis=1)


@dataclass(frozen=True)
class JointSamples:
    """A joint-space reference sampled at N times: t (N,) [s]; q, qd, qdd (N, n)."""

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray

    def at(self, k: int) -> JointSample:
        """Row ``k`` as one :class:`JointSample` (views into these arrays, no copies)."""
        return JointSample(float(self.t[k]), self.q[k], self.qd[k], self.qdd[k])

    def rows(self, index: slice | NDArray[np.integer]) -> "JointSamples":
        """The samples at ``index`` (a slice or an index array) as a new JointSamples."""
        return JointSamples(self.t[index], self.q[index], self.qd[index], self.qdd[index])


def time_grid(duration: float, dt: float, *, start: float = 0.0) -> FloatArray:
    """(N,) times start, start + dt, ..., up to and including start + duration [s].

    The last point is exactly start + duration (the step before it may be shorter than dt).
    """
    d = _validate.scalar(duration, "duration", nonnegative=True)
    h = _validate.scalar(dt, "dt", positive=True)
    t0 = _validate.scalar(start, "start")
    n = int(np.floor(d / h + 1e-9))
    t = t0 + h * np.arange(n + 1)
    if d - n * h > 1e-9 * max(1.0, d):
        t = np.append(t, t0 + d)
    else:
        t[-1] = t0 + d
    return t


def sample_task(trajectory: TaskTrajectory, times: ArrayLike) -> TaskSamples:
    """Sample a task-space ``trajectory`` at ``times`` (N,) [s] into arrays.

    Uses the trajectory's vectorised ``sample_many(times) -> TaskSamples`` when it has one,
    otherwise calls ``sample(t)`` once per time.
    """
    t = _validate.times(times)
    many = getattr(trajectory, "sample_many", None)
    if callable(many):
        return many(t)  # type: ignore[no-any-return]
    n = t.size
    out = {k: np.empty((n, 3)) for k in ("p", "v", "w", "a", "wd")}
    R = np.empty((n, 3, 3))
    for i, ti in enumerate(t):
        s = trajectory.sample(float(ti))
        out["p"][i] = s.position
        R[i] = s.rotation
        out["v"][i] = s.linear_velocity
        out["w"][i] = s.angular_velocity
        out["a"][i] = s.linear_acceleration
        out["wd"][i] = s.angular_acceleration
    return TaskSamples(
        t=t, position=out["p"], rotation=R, linear_velocity=out["v"], angular_velocity=out["w"],
        linear_acceleration=out["a"], angular_acceleration=out["wd"],
    )


def sample_joint(trajectory: JointTrajectory, times: ArrayLike) -> JointSamples:
    """Sample a joint-space ``trajectory`` at ``times`` (N,) [s] into arrays.

    Uses the trajectory's vectorised ``sample_many(times) -> JointSamples`` when it has one,
    otherwise calls ``sample(t)`` once per time.
    """
    t = _validate.times(times)
    many = getattr(trajectory, "sample_many", None)
    if callable(many):
        return many(t)  # type: ignore[no-any-return]
    first = trajectory.sample(float(t[0]))
    n = first.q.shape[0]
    q, qd, qdd = (np.empty((t.size, n)) for _ in range(3))
    for i, ti in enumerate(t):
        s = first if i == 0 else trajectory.sample(float(ti))
        q[i], qd[i], qdd[i] = s.q, s.qd, s.qdd
    return JointSamples(t=t, q=q, qd=qd, qdd=qdd)
