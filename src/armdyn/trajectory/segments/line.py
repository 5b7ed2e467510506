"""``line``: a straight line with orientation interpolation (thesis §4.1.2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from armdyn._fields import Fields
from armdyn.errors import TrajectoryError
from armdyn.trajectory.segments.base import (FRAMES, RotationSpec, SegmentContext, SegmentKind,
                                             law_of, make_law, register_segment)

_TIMING = ("duration", "v_max", "a_max", "omega_max", "alpha_max")


@register_segment
@dataclass(frozen=True)
class LineSpec(SegmentKind):
    """Straight line from the previous segment's end pose to ``to``.

    ``to`` is ``"next"`` (the next segment's start pose, e.g. a circle's, with only holds
    between), ``"start"`` (the initial pose FK(q0)), or a position [m] in ``frame`` with an
    optional ``rotation`` (default: keep the current orientation). Timing: ``duration`` [s], or
    ``v_max`` [m/s] and ``a_max`` [m/s²] (and optionally ``omega_max`` [rad/s], ``alpha_max``
    [rad/s²]) for the minimum time under ``law``.

    YAML: ``{type: line, name: approach, to: [0.05, 0.1, 0], frame: start, v_max: 0.2,
    a_max: 0.5}``.
    """

    name: str
    to: Any
    rotation: RotationSpec | None = None
    law: str = "quintic"
    blend: float | None = None
    duration: float | None = None
    v_max: float | None = None
    a_max: float | None = None
    omega_max: float | None = None
    alpha_max: float | None = None
    orientation: str = "slerp"
    frame: str = "base"
    type: str = "line"

    kind = "line"
    space = "task"

    @classmethod
    def parse(cls, m: dict[str, Any], f: Fields, where: str, name: str) -> LineSpec:
        f.mapping(m, where, ("type", "name", "to", "rotation", "law", "blend", "frame",
                             "orientation") + _TIMING, ("to",))
        to_raw = m["to"]
        if isinstance(to_raw, str):
            to: Any = f.choice(to_raw, f"{where}.to", ("next", "start"))
        else:
            p = f.vector(to_raw, f"{where}.to")
            to = (p[0], p[1], p[2])
        rotation = None if m.get("rotation") is None else RotationSpec.parse(m["rotation"], f, f"{where}.rotation")
        if isinstance(to, str) and rotation is not None:
            raise f.fail(f"{where}.rotation", f"not used with to: {to} (the target pose is given)")
        law, blend = law_of(m, f, where)
        timing = {k: f.optional_number(m.get(k), f"{where}.{k}", positive=True) for k in _TIMING}
        if timing["duration"] is None and (timing["v_max"] is None or timing["a_max"] is None):
            raise f.fail(where, "give duration, or v_max and a_max")
        if timing["duration"] is not None and any(timing[k] is not None for k in _TIMING[1:]):
            raise f.fail(where, "give duration or limits (v_max, a_max, ...), not both")
        orientation = f.choice(m.get("orientation", "slerp"), f"{where}.orientation", ("slerp", "euler"))
        return cls(name=name, to=to, rotation=rotation, law=law, blend=blend,
                   orientation=orientation, frame=f.choice(m.get("frame", "base"), f"{where}.frame", FRAMES),
                   **timing)  # type: ignore[arg-type]

    def check(self, specs: tuple[SegmentKind, ...], index: int, f: Fields, where: str) -> None:
        if self.to == "next" and _next_fixed(specs, index) is None:
            raise f.fail(f"{where}.to", "'next' needs a circle segment after the line (with "
                                        "only holds between them)")

    def build(self, ctx: SegmentContext, space: str) -> Any:
        from armdyn.trajectory.task import LineSegment

        p0, R0 = ctx.p, ctx.R
        if self.to == "next":
            j = _next_fixed(ctx.specs, ctx.index)
            assert j is not None
            saved = ctx.index
            ctx.index = j
            try:
                target = ctx.specs[j].start_position(ctx)
            except ValueError as exc:
                raise TrajectoryError(f"trajectory.segments[{j}] ({ctx.specs[j].name}): "
                                      f"{' '.join(str(exc).split())}") from None
            finally:
                ctx.index = saved
            if target is None:  # pragma: no cover - check() refuses it
                raise TrajectoryError("to: next: the next segment has no fixed start pose")
            p1, R1 = np.asarray(target[0]), np.asarray(target[1])
        elif self.to == "start":
            p1, R1 = ctx.p_start, ctx.R_start
        else:
            p1 = ctx.position(self.to, self.frame)
            R1 = ctx.rotation(self.rotation, self.frame)
        if self.duration is not None:
            return LineSegment(p0, R0, p1, R1, law=make_law(self.law, self.blend, self.duration),
                               orientation=self.orientation)  # type: ignore[arg-type]
        law_kind = self.law if self.law != "trapezoidal" or self.blend is None else make_law(self.law, self.blend)
        return LineSegment(p0, R0, p1, R1, v_max=self.v_max, a_max=self.a_max,
                           omega_max=self.omega_max, alpha_max=self.alpha_max, law=law_kind,  # type: ignore[arg-type]
                           orientation=self.orientation)  # type: ignore[arg-type]


def _next_fixed(specs: tuple[SegmentKind, ...], i: int) -> int | None:
    """Index of the segment with a fixed start pose (a circle) that follows segment ``i`` with
    only rests (holds) between, else None."""
    for j in range(i + 1, len(specs)):
        if specs[j].fixed_start:
            return j
        if specs[j].moves:
            return None
    return None
