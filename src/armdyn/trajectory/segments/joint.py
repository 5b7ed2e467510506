"""``joint``: a joint-space point-to-point move (thesis eq. 4.1–4.2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from armdyn._fields import Fields
from armdyn.errors import TrajectoryError
from armdyn.trajectory.segments.base import (FRAMES, SegmentContext, SegmentKind, law_of,
                                             make_law, register_segment)


@register_segment
@dataclass(frozen=True)
class JointMoveSpec(SegmentKind):
    """All joints from where the previous segment ended to ``to`` along one timing law.

    ``to``: (n,) joint positions [rad or m] (``frame: start``: offsets from q0), or ``"start"``
    (back to q0). Timing: ``duration`` [s], or ``v_max`` [rad/s] and ``a_max`` [rad/s²] (a
    number for every joint or one per joint) for the minimum time in which all joints start and
    stop together (:func:`armdyn.trajectory.synchronized`).

    YAML: ``{type: joint, to: [0.3, -0.2, 0.4, 0, 0.5, 0], law: quintic, duration: 2.0}``.
    """

    name: str
    to: Any
    law: str = "quintic"
    blend: float | None = None
    duration: float | None = None
    v_max: tuple[float, ...] | float | None = None
    a_max: tuple[float, ...] | float | None = None
    frame: str = "base"
    type: str = "joint"

    kind = "joint"
    space = "joint"

    @classmethod
    def parse(cls, m: dict[str, Any], f: Fields, where: str, name: str) -> JointMoveSpec:
        f.mapping(m, where, ("type", "name", "to", "law", "blend", "duration", "v_max", "a_max",
                             "frame"), ("to",))
        to_raw = m["to"]
        to: Any
        if isinstance(to_raw, str):
            to = f.choice(to_raw, f"{where}.to", ("start",))
        else:
            to = f.vector(to_raw, f"{where}.to", size=None)
            if not to:
                raise f.fail(f"{where}.to", "expected one number per joint")
        law, blend = law_of(m, f, where)
        duration = f.optional_number(m.get("duration"), f"{where}.duration", positive=True)

        def limit(key: str) -> tuple[float, ...] | float | None:
            v = m.get(key)
            if v is None:
                return None
            if isinstance(v, list):
                vals = f.vector(v, f"{where}.{key}", size=None)
                for i, x in enumerate(vals):
                    if x <= 0:
                        raise f.fail(f"{where}.{key}[{i}]", f"must be > 0, got {x:g}")
                return vals
            return f.number(v, f"{where}.{key}", positive=True)

        v_max, a_max = limit("v_max"), limit("a_max")
        if duration is None and (v_max is None or a_max is None):
            raise f.fail(where, "give duration, or v_max and a_max")
        if duration is not None and (v_max is not None or a_max is not None):
            raise f.fail(where, "give duration or limits (v_max, a_max), not both")
        return cls(name=name, to=to, law=law, blend=blend, duration=duration, v_max=v_max,
                   a_max=a_max, frame=f.choice(m.get("frame", "base"), f"{where}.frame", FRAMES))

    def build(self, ctx: SegmentContext, space: str) -> Any:
        from armdyn.trajectory.joint import JointSegment, synchronized

        n = ctx.q_start.shape[0]
        if self.to == "start":
            q1 = ctx.q_start.copy()
        else:
            if len(self.to) != n:
                raise TrajectoryError(f"to: expected {n} joint positions for {n} joints, got {len(self.to)}")
            q1 = np.array(self.to, dtype=np.float64)
            if self.frame == "start":
                q1 = ctx.q_start + q1
        for key in ("v_max", "a_max"):
            v = getattr(self, key)
            if isinstance(v, tuple) and len(v) != n:
                raise TrajectoryError(f"{key}: expected {n} numbers (one per joint), got {len(v)}")
        if self.duration is not None:
            return JointSegment(ctx.q, q1, make_law(self.law, self.blend, self.duration))
        law = self.law if self.law != "trapezoidal" or self.blend is None else make_law(self.law, self.blend)
        return synchronized(ctx.q, q1, np.broadcast_to(np.asarray(self.v_max, dtype=float), (n,)),
                            np.broadcast_to(np.asarray(self.a_max, dtype=float), (n,)), law)
