"""Joint-space point-to-point segments (thesis eq. 4.1–4.2)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from armdyn.errors import TrajectoryError
from armdyn.trajectory import _validate
from armdyn.trajectory.base import FloatArray, JointSample
from armdyn.trajectory.sampling import JointSamples
from armdyn.trajectory.timing import LawLike, TimingLaw, fastest_timing_law, resolve_law

__all__ = ["JointSegment", "synchronized"]


class JointSegment:
    """q(t) = q_i + r(t) (q_f − q_i) for all joints along one timing law r(t).

    Args:
        q_start: (n,) initial joint positions q_i [rad or m].
        q_end: (n,) final joint positions q_f.
        law: a TimingLaw (its duration is used unless ``duration`` is given), or a law name
            such as ``"cubic"`` together with ``duration``.
        duration: t_f [s], optional (see ``law``).

    ``sample(t)`` returns q, q̇ = ṙ D, q̈ = r̈ D (D = q_f − q_i); outside [0, t_f] the
    segment rests at q_i or q_f.
    """

    def __init__(
        self, q_start: ArrayLike, q_end: ArrayLike, law: LawLike = "cubic", duration: float | None = None
    ) -> None:
        qi = np.atleast_1d(np.asarray(q_start, dtype=np.float64))
        n = qi.shape[0] if qi.ndim == 1 else -1
        if n <= 0:
            raise TrajectoryError(f"q_start: expected a non-empty 1-D array, got shape {qi.shape}")
        self._q_start = _validate.vector(qi, n, "q_start")
        self._q_end = _validate.vector(q_end, n, "q_end")
        self._delta = self._q_end - self._q_start
        self._law = resolve_law(law, duration)

    @property
    def duration(self) -> float:
        """t_f [s]."""
        return self._law.duration

    @property
    def law(self) -> TimingLaw:
        """The timing law r(t)."""
        return self._law

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return int(self._q_start.shape[0])

    @property
    def q_start(self) -> FloatArray:
        """(n,) q_i."""
        return self._q_start.copy()

    @property
    def q_end(self) -> FloatArray:
        """(n,) q_f."""
        return self._q_end.copy()

    @property
    def peak_velocity(self) -> FloatArray:
        """(n,) max |q̇_j| over the segment."""
        return np.abs(self._delta) * self._law.peak_velocity

    @property
    def peak_acceleration(self) -> FloatArray:
        """(n,) max |q̈_j| over the segment (0 for a Linear law, whose accelerations are impulses)."""
        return np.abs(self._delta) * self._law.peak_acceleration

    def sample(self, t: float) -> JointSample:
        """Joint reference at time ``t`` [s] (clamped to [0, duration])."""
        r, rd, rdd = self._law.evaluate(t)
        return JointSample(
            t=float(t), q=self._q_start + r * self._delta, qd=rd * self._delta, qdd=rdd * self._delta
        )

    def sample_many(self, times: ArrayLike) -> JointSamples:
        """Joint reference at ``times`` (N,) [s] (clamped to [0, duration]): q, q̇, q̈ (N, n).

        Row k equals :meth:`sample` at ``times[k]``.
        """
        t = _validate.times(times)
        r, rd, rdd = self._law.evaluate_many(t)
        D = self._delta
        return JointSamples(
            t=t, q=self._q_start + r[:, None] * D, qd=rd[:, None] * D, qdd=rdd[:, None] * D
        )


def synchronized(
    q_start: ArrayLike,
    q_end: ArrayLike,
    v_max: ArrayLike,
    a_max: ArrayLike,
    law: LawLike = "cubic",
) -> JointSegment:
    """Minimum-time segment in which all joints start and stop together.

    Every joint follows the same r(t), so joint j moves with |D_j| ṙ and |D_j| r̈. t_f is the
    smallest for which every joint respects ``v_max[j]`` and ``a_max[j]``: the slowest joint
    sets t_f and meets one of its limits exactly (thesis eq. 4.5 for one joint); the others
    stay under theirs. Joints with D_j = 0 do not constrain t_f.

    Args:
        q_start, q_end: (n,) joint positions.
        v_max: (n,) or scalar joint velocity limits (> 0).
        a_max: (n,) or scalar joint acceleration limits (> 0).
        law: kind of timing law (name, class or template instance).

    Raises:
        TrajectoryError: non-positive or NaN limits, or q_start == q_end for every joint.
    """
    qi = np.atleast_1d(np.asarray(q_start, dtype=np.float64))
    if qi.ndim != 1 or qi.shape[0] == 0:
        raise TrajectoryError(f"q_start: expected a non-empty 1-D array, got shape {qi.shape}")
    n = qi.shape[0]
    qi = _validate.vector(qi, n, "q_start")
    qf = _validate.vector(q_end, n, "q_end")
    fitted = fastest_timing_law(law, qf - qi, v_max, a_max)
    return JointSegment(qi, qf, fitted)
