"""``hold``: rest where the previous segment ended, in task or joint space."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from armdyn._fields import Fields
from armdyn.trajectory.segments.base import SegmentContext, SegmentKind, register_segment


@register_segment
@dataclass(frozen=True)
class HoldSpec(SegmentKind):
    """Rest at the previous segment's end for ``duration`` [s].

    YAML: ``{type: hold, name: settle, duration: 0.2}``.
    """

    name: str
    duration: float
    type: str = "hold"

    kind = "hold"
    space = "any"
    moves = False

    @classmethod
    def parse(cls, m: dict[str, Any], f: Fields, where: str, name: str) -> HoldSpec:
        f.mapping(m, where, ("type", "name", "duration", "frame"), ("duration",))
        return cls(name=name, duration=f.number(m["duration"], f"{where}.duration", positive=True))

    def build(self, ctx: SegmentContext, space: str) -> Any:
        if space == "joint":
            from armdyn.trajectory.joint import JointSegment

            return JointSegment(ctx.q, ctx.q, "cubic", self.duration)
        from armdyn.trajectory.task import Hold

        return Hold.at(ctx.p, ctx.R, self.duration)
