"""``circle``: a circle or arc at constant orientation (thesis §4.1.2, §5.2)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from armdyn._fields import Fields
from armdyn.kinematics import rotations as rot
from armdyn.trajectory.segments.base import (FRAMES, RotationSpec, SegmentContext, SegmentKind,
                                             law_of, make_law, register_segment)


@register_segment
@dataclass(frozen=True)
class CircleSpec(SegmentKind):
    """Circle (or arc) at constant orientation; ``rotation`` None keeps the current one.

    Geometry: ``center`` [m] (in ``frame``), ``radius`` [m], plane ``normal`` (base frame),
    ``start_angle`` [rad] from the plane's u axis (see :func:`armdyn.trajectory.plane_basis`),
    ``direction`` (ccw | cw), ``arc`` [rad]. Timing: ``duration`` [s] or ``peak_speed`` [m/s]
    with ``law`` (and ``blend`` β for the trapezoidal law).

    YAML: ``{type: circle, center: [0, 0, 0], frame: start, radius: 0.1, normal: [1, 0, 0],
    law: trapezoidal, blend: 0.228, peak_speed: 0.86}``.
    """

    name: str
    center: tuple[float, float, float]
    radius: float
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    start_angle: float = 0.0
    direction: str = "ccw"
    arc: float = 2.0 * math.pi
    law: str = "quintic"
    blend: float | None = None
    duration: float | None = None
    peak_speed: float | None = None
    rotation: RotationSpec | None = None
    frame: str = "base"
    type: str = "circle"

    kind = "circle"
    space = "task"
    fixed_start = True

    @classmethod
    def parse(cls, m: dict[str, Any], f: Fields, where: str, name: str) -> CircleSpec:
        f.mapping(m, where, ("type", "name", "center", "radius", "normal", "start_angle",
                             "direction", "arc", "law", "blend", "duration", "peak_speed",
                             "rotation", "frame"), ("center", "radius"))
        law, blend = law_of(m, f, where)
        duration = f.optional_number(m.get("duration"), f"{where}.duration", positive=True)
        peak = f.optional_number(m.get("peak_speed"), f"{where}.peak_speed", positive=True)
        if (duration is None) == (peak is None):
            raise f.fail(where, "give exactly one of duration [s] and peak_speed [m/s]")
        normal = f.vector(m.get("normal", [0.0, 0.0, 1.0]), f"{where}.normal")
        if math.hypot(*normal) < 1e-9:
            raise f.fail(f"{where}.normal", "a zero vector gives no plane")
        c = f.vector(m["center"], f"{where}.center")
        rotation = None if m.get("rotation") is None else RotationSpec.parse(m["rotation"], f, f"{where}.rotation")
        return cls(
            name=name, center=(c[0], c[1], c[2]),
            radius=f.number(m["radius"], f"{where}.radius", positive=True),
            normal=(normal[0], normal[1], normal[2]),
            start_angle=f.number(m.get("start_angle", 0.0), f"{where}.start_angle"),
            direction=f.choice(m.get("direction", "ccw"), f"{where}.direction", ("ccw", "cw")),
            arc=f.number(m.get("arc", 2.0 * math.pi), f"{where}.arc", positive=True),
            law=law, blend=blend, duration=duration, peak_speed=peak, rotation=rotation,
            frame=f.choice(m.get("frame", "base"), f"{where}.frame", FRAMES),
        )

    def check(self, specs: tuple[SegmentKind, ...], index: int, f: Fields, where: str) -> None:
        if index == 0:
            raise f.fail(where, "the first segment must be a line or a hold (the robot starts "
                                "at FK(q0))")

    def circle(self, ctx: SegmentContext, R_now: Any) -> Any:
        """The :class:`~armdyn.trajectory.Circle` of this spec."""
        from armdyn.trajectory.circle import Circle

        R = R_now if self.rotation is None else ctx.rotation(self.rotation, self.frame)
        center = ctx.position(self.center, self.frame)
        kw: dict[str, Any] = dict(normal=self.normal, start_angle=self.start_angle,
                                  direction=self.direction, arc=self.arc, rotation=R)
        if self.peak_speed is not None:
            if self.law == "trapezoidal":
                template = make_law(self.law, self.blend)
                L = self.radius * self.arc
                from armdyn.trajectory.circle import MIN_LENGTH

                if not L >= MIN_LENGTH:
                    from armdyn.errors import TrajectoryError

                    raise TrajectoryError(f"radius, arc: the path is radius * arc = "
                                          f"{self.radius:.3g} m * {self.arc:.3g} rad = {L:.3g} m "
                                          f"long; at least {MIN_LENGTH:g} m")
                tf = L * template.velocity_factor / self.peak_speed
                from armdyn.trajectory.timing import MAX_DURATION, MIN_DURATION

                if not MIN_DURATION <= tf <= MAX_DURATION:
                    from armdyn.errors import TrajectoryError

                    raise TrajectoryError(f"peak_speed: {self.peak_speed:.3g} m/s on a {L:.3g} m "
                                          f"path takes {tf:.3g} s; the duration must be within "
                                          f"[{MIN_DURATION:g}, {MAX_DURATION:g}] s")
                return Circle(center, self.radius, law=template.with_duration(tf), **kw)
            return Circle(center, self.radius, law=self.law, peak_speed=self.peak_speed, **kw)
        assert self.duration is not None
        return Circle(center, self.radius, law=make_law(self.law, self.blend, self.duration), **kw)

    def start_position(self, ctx: SegmentContext) -> tuple[Any, Any] | None:
        c = self.circle(ctx, ctx.R)
        ctx.prebuilt[ctx.specs.index(self)] = c
        return c.start_position, c.sample(0.0).rotation

    def build(self, ctx: SegmentContext, space: str) -> Any:
        from armdyn.errors import TrajectoryError

        c = ctx.prebuilt.pop(ctx.index, None) or self.circle(ctx, ctx.R)
        gap = float(np.linalg.norm(c.start_position - ctx.p))
        turn = rot.geodesic_angle(ctx.R, c.sample(0.0).rotation)
        if gap > 1e-6 or turn > 1e-6:
            raise TrajectoryError(
                f"the circle starts {gap * 1e3:.3g} mm / {math.degrees(turn):.3g} deg away from "
                f"where the previous segment ends; put a line with to: next before it")
        return c
