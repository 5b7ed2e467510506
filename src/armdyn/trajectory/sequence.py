"""Sequences of task-space segments with dwell times, handed out as one continuous reference."""

from __future__ import annotations

import bisect
from collections.abc import Iterable
from collections.abc import Sequence as SequenceABC
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from armdyn.errors import TrajectoryError
from armdyn.kinematics import rotations as rot
from armdyn.trajectory import _validate
from armdyn.trajectory.base import TaskSample, TaskTrajectory
from armdyn.trajectory.sampling import TaskSamples, sample_task
from armdyn.trajectory.task import Hold, LineSegment, OrientationInterpolation
from armdyn.trajectory.timing import LawLike

__all__ = ["Phase", "PhaseTimeline", "TaskSequence", "Sequence", "pick_and_place"]


@dataclass(frozen=True)
class Phase:
    """One piece of a :class:`TaskSequence`.

    Attributes:
        name: unique name (a dwell after segment ``x`` is called ``"x:dwell"``).
        start: start time [s] within the sequence.
        end: end time [s] within the sequence.
        trajectory: the segment; it is sampled at local time t − start.
        dwell: True for a rest inserted by the ``dwell`` argument.
    """

    name: str
    start: float
    end: float
    trajectory: TaskTrajectory
    dwell: bool = False

    @property
    def duration(self) -> float:
        """end − start [s]."""
        return self.end - self.start


def check_segment_names(names: list[str]) -> None:
    """TrajectoryError unless there is at least one segment and the names are unique."""
    if not names:
        raise TrajectoryError("segments: a sequence needs at least one segment")
    if len(set(names)) != len(names):
        raise TrajectoryError(f"segments: names must be unique, got {names}")


class PhaseTimeline:
    """Phases one after another in time: what :class:`TaskSequence` and
    :class:`~armdyn.trajectory.joint_sequence.JointSequence` share (``phases`` in time order,
    the total ``duration``, the phase running at a time)."""

    _phases: tuple[Phase, ...]
    _starts: list[float]
    _duration: float

    def _set_phases(self, phases: list[Phase]) -> None:
        self._phases = tuple(phases)
        self._starts = [p.start for p in phases]
        self._duration = phases[-1].end if phases else 0.0

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return self._duration

    @property
    def phases(self) -> tuple[Phase, ...]:
        """All phases in time order."""
        return self._phases

    def phase_at(self, t: float) -> Phase:
        """The phase running at ``t`` [s] (the later one at a boundary; clamped to the ends)."""
        t = _validate.time(t)
        k = bisect.bisect_right(self._starts, t) - 1
        return self._phases[min(max(k, 0), len(self._phases) - 1)]


class TaskSequence(PhaseTimeline):
    """Task-space segments run one after another, with optional rests between them.

    Args:
        segments: TaskTrajectory objects, or (name, TaskTrajectory) pairs; unnamed segments
            are called ``"segment_<i>"``. Each must start where the previous one ends (position
            within ``tolerance`` [m], orientation within ``tolerance`` [rad]).
        dwell: rest [s] at each segment's end pose: a number (after every segment but the
            last), or one number per segment (after each), or one per gap (len − 1).
            Zero means no rest.
        tolerance: allowed pose mismatch at the joints between segments.

    The reference is continuous in position and orientation; velocity and acceleration are as
    continuous as the segments' timing laws make them (laws that start and end at rest give a
    continuous velocity). Sampling at a boundary uses the later phase.

    Raises:
        TrajectoryError: no segments, a non-trajectory, duplicate names, negative or NaN
            dwell, a wrong number of dwells, or a gap between consecutive segments.
    """

    def __init__(
        self,
        segments: Iterable[TaskTrajectory | tuple[str, TaskTrajectory]],
        dwell: float | SequenceABC[float] = 0.0,
        *,
        tolerance: float = 1e-6,
    ) -> None:
        named: list[tuple[str, TaskTrajectory]] = []
        for i, item in enumerate(segments):
            if isinstance(item, tuple):
                if len(item) != 2 or not isinstance(item[0], str):
                    raise TrajectoryError(f"segments[{i}]: expected (name, trajectory), got {item!r}")
                name, seg = item
            else:
                name, seg = f"segment_{i}", item
            if not isinstance(seg, TaskTrajectory) or not isinstance(seg.sample(0.0), TaskSample):
                raise TrajectoryError(f"segments[{i}]: {seg!r} is not a task trajectory (duration, sample)")
            named.append((name, seg))
        check_segment_names([n for n, _ in named])
        tol = _validate.scalar(tolerance, "tolerance", positive=True)
        dwells = self._dwells(dwell, len(named))

        for (n0, s0), (n1, s1) in zip(named[:-1], named[1:]):
            a, b = s0.sample(s0.duration), s1.sample(0.0)
            gap = float(np.linalg.norm(a.position - b.position))
            turn = rot.geodesic_angle(a.rotation, b.rotation)
            if gap > tol or turn > tol:
                raise TrajectoryError(
                    f"segments: {n1!r} does not start where {n0!r} ends "
                    f"(position gap {gap:.3g} m, orientation gap {turn:.3g} rad)"
                )

        phases: list[Phase] = []
        t = 0.0
        for (name, seg), rest in zip(named, dwells):
            phases.append(Phase(name, t, t + seg.duration, seg))
            t += seg.duration
            if rest > 0.0:
                end = seg.sample(seg.duration)
                hold = Hold(end.pose, rest)
                phases.append(Phase(f"{name}:dwell", t, t + rest, hold, dwell=True))
                t += rest
        self._set_phases(phases)
        self._by_name = {p.name: p for p in phases}
        if len(self._by_name) != len(phases):
            raise TrajectoryError(f"segments: names clash with dwell names: {[p.name for p in phases]}")

    @staticmethod
    def _dwells(dwell: float | SequenceABC[float], n: int) -> list[float]:
        if isinstance(dwell, (int, float, np.floating, np.integer)) and not isinstance(dwell, bool):
            d = _validate.scalar(dwell, "dwell", nonnegative=True)
            return [d] * (n - 1) + [0.0]
        values = [_validate.scalar(x, f"dwell[{i}]", nonnegative=True) for i, x in enumerate(dwell)]
        if len(values) == n:
            return values
        if len(values) == n - 1:
            return values + [0.0]
        raise TrajectoryError(f"dwell: expected one number, {n} or {n - 1} numbers, got {len(values)}")

    # -- introspection -------------------------------------------------------------------------

    @property
    def names(self) -> list[str]:
        """Names of all phases in time order."""
        return [p.name for p in self._phases]

    @property
    def start_times(self) -> list[float]:
        """Start time [s] of each phase, in the order of :attr:`names`."""
        return list(self._starts)

    def interval(self, name: str) -> tuple[float, float]:
        """(start, end) [s] of the phase called ``name``."""
        return self._phase(name).start, self._phase(name).end

    def phase(self, name: str) -> Phase:
        """The phase called ``name``."""
        return self._phase(name)

    def _phase(self, name: str) -> Phase:
        try:
            return self._by_name[name]
        except KeyError:
            raise TrajectoryError(f"name: no phase {name!r}; phases are {self.names}") from None

    # -- evaluation ----------------------------------------------------------------------------

    def sample(self, t: float) -> TaskSample:
        """Reference at time ``t`` [s]; before 0 / after the end it rests at the first / last pose."""
        p = self.phase_at(t)
        s = p.trajectory.sample(float(t) - p.start)
        return TaskSample(
            t=float(t), position=s.position, rotation=s.rotation, linear_velocity=s.linear_velocity,
            angular_velocity=s.angular_velocity, linear_acceleration=s.linear_acceleration,
            angular_acceleration=s.angular_acceleration,
        )


    def sample_many(self, times: ArrayLike) -> TaskSamples:
        """The reference at ``times`` (N,) [s], in array arithmetic; row k equals :meth:`sample`.

        The times are grouped by phase (the later phase at a boundary, clamped to the first and
        last phase like :meth:`phase_at`) and each phase is sampled at its local times
        t − start in one call (its ``sample_many`` if it has one, else sample by sample).
        Positions (N, 3) [m], rotations (N, 3, 3), velocities (N, 3) [m/s, rad/s],
        accelerations (N, 3) [m/s², rad/s²].
        """
        t = _validate.times(times)
        n = t.size
        which = np.searchsorted(np.asarray(self._starts), t, side="right") - 1
        np.clip(which, 0, len(self._phases) - 1, out=which)
        p, v, w, a, wd = (np.empty((n, 3)) for _ in range(5))
        R = np.empty((n, 3, 3))
        for k in np.unique(which):
            phase = self._phases[int(k)]
            idx = np.flatnonzero(which == k)
            part = sample_task(phase.trajectory, t[idx] - phase.start)
            p[idx] = part.position
            R[idx] = part.rotation
            v[idx] = part.linear_velocity
            w[idx] = part.angular_velocity
            a[idx] = part.linear_acceleration
            wd[idx] = part.angular_acceleration
        return TaskSamples(
            t=t, position=p, rotation=R, linear_velocity=v, angular_velocity=w,
            linear_acceleration=a, angular_acceleration=wd,
        )


Sequence = TaskSequence
"""Alias of :class:`TaskSequence`."""


def pick_and_place(
    start: ArrayLike,
    object_pose: ArrayLike,
    target_pose: ArrayLike,
    *,
    approach_offset: ArrayLike,
    v_max: float,
    a_max: float,
    omega_max: float | None = None,
    alpha_max: float | None = None,
    grasp_time: float = 0.5,
    release_time: float = 0.5,
    law: LawLike = "quintic",
    orientation: OrientationInterpolation = "slerp",
    euler_sequence: str = "ZYZ",
) -> TaskSequence:
    """A pick-and-place reference (thesis §5.4) built from minimum-time straight segments.

    Phases, in order: ``approach`` (start → above the object), ``descend`` (→ object),
    ``grasp`` (rest ``grasp_time`` s), ``lift`` (→ above the object), ``carry`` (→ above the
    target), ``lower`` (→ target), ``release`` (rest ``release_time`` s), ``retreat`` (→ above
    the target), ``return`` (→ start). "Above" is the pose shifted by ``approach_offset`` (3,) [m]
    in the base frame (e.g. against gravity); with a zero offset the descend / lift / lower /
    retreat phases are left out. The payload is held from the end of ``grasp`` to the start of
    ``release``: ``seq.interval("grasp")[1]`` to ``seq.interval("release")[0]``.

    Args:
        start, object_pose, target_pose: (4, 4) poses of the end frame in the base frame.
        v_max, a_max, omega_max, alpha_max: limits of every straight segment (see
            :class:`~armdyn.trajectory.task.LineSegment`).
        grasp_time, release_time: rests [s] (0 leaves the phase out).
        law, orientation, euler_sequence: as for LineSegment.
    """
    T0 = _validate.matrix(start, (4, 4), "start")
    To = _validate.matrix(object_pose, (4, 4), "object_pose")
    Tt = _validate.matrix(target_pose, (4, 4), "target_pose")
    off = _validate.vector(approach_offset, 3, "approach_offset")
    above_o, above_t = To.copy(), Tt.copy()
    above_o[:3, 3] += off
    above_t[:3, 3] += off
    use_offset = bool(np.linalg.norm(off) > 0.0)
    grasp_time = _validate.scalar(grasp_time, "grasp_time", nonnegative=True)
    release_time = _validate.scalar(release_time, "release_time", nonnegative=True)

    def line(a: np.ndarray, b: np.ndarray) -> LineSegment:
        return LineSegment(
            a[:3, 3], a[:3, :3], b[:3, 3], b[:3, :3], v_max=v_max, a_max=a_max, omega_max=omega_max,
            alpha_max=alpha_max, law=law, orientation=orientation, euler_sequence=euler_sequence,
        )

    segments: list[tuple[str, TaskTrajectory]] = []
    if use_offset:
        segments += [("approach", line(T0, above_o)), ("descend", line(above_o, To))]
    else:
        segments += [("approach", line(T0, To))]
    if grasp_time > 0.0:
        segments.append(("grasp", Hold(To, grasp_time)))
    if use_offset:
        segments += [("lift", line(To, above_o)), ("carry", line(above_o, above_t)), ("lower", line(above_t, Tt))]
    else:
        segments.append(("carry", line(To, Tt)))
    if release_time > 0.0:
        segments.append(("release", Hold(Tt, release_time)))
    if use_offset:
        segments += [("retreat", line(Tt, above_t)), ("return", line(above_t, T0))]
    else:
        segments.append(("return", line(Tt, T0)))
    return TaskSequence(segments)
