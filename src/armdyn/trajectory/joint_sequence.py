"""Joint-space segments run one after another, handed out as one continuous joint reference."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike

from armdyn.errors import TrajectoryError
from armdyn.trajectory import _validate
from armdyn.trajectory.base import JointSample, JointTrajectory
from armdyn.trajectory.sampling import JointSamples
from armdyn.trajectory.sequence import Phase, PhaseTimeline, check_segment_names

__all__ = ["JointSequence"]


class JointSequence(PhaseTimeline):
    """Named joint-space segments, each starting where the previous one ends.

    Args:
        segments: (name, JointTrajectory) pairs (names unique).
        tolerance: allowed joint mismatch between consecutive segments [rad or m].

    ``phases`` are as :class:`~armdyn.trajectory.TaskSequence`'s; sampling at a boundary uses
    the later phase; before 0 / after the end the reference rests at its first / last point.

    Raises:
        TrajectoryError: no segments, duplicate names, segments with other joint counts, or a
            gap between consecutive segments.
    """

    def __init__(self, segments: Iterable[tuple[str, JointTrajectory]], *,
                 tolerance: float = 1e-9) -> None:
        named = list(segments)
        check_segment_names([n for n, _ in named])
        tol = _validate.scalar(tolerance, "tolerance", positive=True)
        first = named[0][1].sample(0.0)
        if not isinstance(first, JointSample):
            raise TrajectoryError(f"segments[0]: {named[0][0]!r} is not a joint trajectory")
        self._dof = int(first.q.shape[0])
        for (n0, s0), (n1, s1) in zip(named[:-1], named[1:]):
            a, b = s0.sample(s0.duration), s1.sample(0.0)
            if not isinstance(b, JointSample) or b.q.shape != (self._dof,):
                raise TrajectoryError(f"segments: {n1!r} is not a joint trajectory of {self._dof} joints")
            gap = float(np.max(np.abs(a.q - b.q)))
            if gap > tol:
                raise TrajectoryError(f"segments: {n1!r} does not start where {n0!r} ends "
                                      f"(joint gap {gap:.3g})")
        phases, t = [], 0.0
        for name, seg in named:
            phases.append(Phase(name, t, t + seg.duration, seg))  # type: ignore[arg-type]
            t += seg.duration
        self._set_phases(phases)

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return self._dof

    def sample(self, t: float) -> JointSample:
        """Joint reference at ``t`` [s]."""
        p = self.phase_at(t)
        s = p.trajectory.sample(float(t) - p.start)
        return JointSample(float(t), s.q, s.qd, s.qdd)  # type: ignore[attr-defined]

    def sample_many(self, times: ArrayLike) -> JointSamples:
        """Joint reference at ``times`` (N,) [s]: q, q̇, q̈ (N, n); row k equals :meth:`sample`."""
        t = _validate.times(times)
        n = self._dof
        q, qd, qdd = np.empty((t.size, n)), np.empty((t.size, n)), np.empty((t.size, n))
        which = np.searchsorted(np.asarray(self._starts), t, side="right") - 1
        which = np.clip(which, 0, len(self._phases) - 1)
        for k, ph in enumerate(self._phases):
            idx = np.flatnonzero(which == k)
            if idx.size == 0:
                continue
            local = t[idx] - ph.start
            many = getattr(ph.trajectory, "sample_many", None)
            if many is not None:
                b = many(local)
                q[idx], qd[idx], qdd[idx] = b.q, b.qd, b.qdd
            else:
                for j, tl in zip(idx, local):
                    s = ph.trajectory.sample(float(tl))
                    q[j], qd[j], qdd[j] = s.q, s.qd, s.qdd  # type: ignore[attr-defined]
        return JointSamples(t=t, q=q, qd=qd, qdd=qdd)
