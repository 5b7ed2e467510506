"""Trajectory segment kinds as scenario files write them, one class per kind, in a registry.

A scenario's ``trajectory.segments`` is a list of mappings with a ``type``; each type is a
:class:`SegmentKind` subclass registered with :func:`register_segment`: it holds the segment's
spec (a frozen dataclass), parses it from the mapping (:meth:`SegmentKind.parse`) and builds the
trajectory object from where the previous segment ended (:meth:`SegmentKind.build`). A new
segment kind is one new module here (every module of the package is imported, and registers its
kind) plus its test.

Kinds: ``line``, ``hold``, ``circle`` (task space, thesis §4.1.2) and ``joint`` (a joint-space
point-to-point move, thesis eq. 4.1–4.2). A trajectory is in one space: task segments make a
:class:`~armdyn.trajectory.TaskSequence`, joint segments a
:class:`~armdyn.trajectory.JointSequence`; ``hold`` rests in either.

Frames: positions and rotations are given in the base frame (``frame: base``, the default) or
relative to the start pose FK(q0) (``frame: start``: a position is an offset from the start
position, in base-frame axes; a rotation is applied after the start orientation, R0 · R). A
scenario written in the base frame for one arm runs on another: the builder moves its base-frame
motions by the difference of the two start poses (:class:`SegmentContext`).
"""

import importlib as _importlib
import pkgutil as _pkgutil

from armdyn.trajectory.segments.base import (SEGMENTS, RotationSpec, SegmentContext, SegmentKind,
                                             build_segments, parse_segments, register_segment,
                                             segment_kind)

# every module of this package registers its kind on import: a new kind is one new file
for _m in sorted(m.name for m in _pkgutil.iter_modules(__path__)):
    if _m != "base" and not _m.startswith("_"):
        _importlib.import_module(f"{__name__}.{_m}")

__all__ = ["SEGMENTS", "RotationSpec", "SegmentContext", "SegmentKind", "build_segments",
           "parse_segments", "register_segment", "segment_kind"]
