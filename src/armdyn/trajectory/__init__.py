"""Trajectory generation (thesis §4.1): timing laws, joint and task-space segments, circles,
sequences, and sampling helpers.

Every trajectory has a ``duration`` [s] and ``sample(t)`` returning a
:class:`~armdyn.trajectory.base.TaskSample` or :class:`~armdyn.trajectory.base.JointSample`
with analytic first and second derivatives; times outside [0, duration] are clamped.
Each also has a vectorised ``sample_many(times)`` returning
:class:`~armdyn.trajectory.sampling.TaskSamples` / :class:`~armdyn.trajectory.sampling.JointSamples`
(equal to ``sample`` row by row), built on the timing laws' ``evaluate_many``.
"""

from armdyn.trajectory.base import JointSample, JointTrajectory, TaskSample, TaskTrajectory
from armdyn.trajectory.circle import Circle, plane_basis
from armdyn.trajectory.joint import JointSegment, synchronized
from armdyn.trajectory.joint_sequence import JointSequence
from armdyn.trajectory.sampling import JointSamples, TaskSamples, sample_joint, sample_task, time_grid
from armdyn.trajectory.sequence import Phase, Sequence, TaskSequence, pick_and_place
from armdyn.trajectory.task import Hold, LineSegment, euler_reference
from armdyn.trajectory.timing import (
    TIMING_LAWS,
    Cubic,
    Linear,
    Quintic,
    TimingLaw,
    Trapezoidal,
    fastest_timing_law,
    timing_law,
)

__all__ = [
    "TIMING_LAWS",
    "Circle",
    "Cubic",
    "Hold",
    "JointSample",
    "JointSamples",
    "JointSegment",
    "JointSequence",
    "JointTrajectory",
    "Linear",
    "LineSegment",
    "Phase",
    "Quintic",
    "Sequence",
    "TaskSample",
    "TaskSamples",
    "TaskSequence",
    "TaskTrajectory",
    "TimingLaw",
    "Trapezoidal",
    "euler_reference",
    "fastest_timing_law",
    "pick_and_place",
    "plane_basis",
    "sample_joint",
    "sample_task",
    "synchronized",
    "time_grid",
    "timing_law",
]
