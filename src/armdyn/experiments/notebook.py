"""Short summaries of a :class:`~armdyn.experiments.scenario.Scenario` and a
:class:`~armdyn.experiments.run.RunResult`: one line for ``repr`` and a small HTML table for
Jupyter (``_repr_html_``), instead of the dataclasses' full dumps. Both read the objects'
attributes only (no import of their classes)."""

from __future__ import annotations

import html
import math
from typing import Any

__all__ = ["result_html", "result_repr", "result_rows", "scenario_html", "scenario_repr",
           "scenario_rows"]


def _fmt(x: Any, digits: int = 4) -> str:
    if x is None:
        return "–"
    if isinstance(x, float):
        return f"{x:.{digits}g}" if math.isfinite(x) else str(x)
    return str(x)


def _controller(s: Any) -> str:
    c = s.controller
    return f"{c.type} KP={c.kp_position:g} KD={c.kd_position:g}"


def _segments(s: Any) -> str:
    kinds = [getattr(seg, "kind", type(seg).__name__) for seg in s.segments]
    return f"{len(kinds)} ({', '.join(kinds)})" if kinds else "0"


def scenario_rows(s: Any) -> list[tuple[str, str]]:
    """(label, value) rows of a scenario's summary."""
    rows = [("robot", s.robot.label), ("controller", _controller(s)),
            ("rates", f"control {s.control_hz:g} Hz, physics {s.physics_hz:g} Hz, {s.integrator}"),
            ("segments", _segments(s)), ("backend", s.backend)]
    if s.total_s is not None:
        rows.append(("duration", f"{s.total_s:g} s"))
    else:
        rows.append(("duration", f"the trajectory + {s.settle_s:g} s"))
    if s.payload.mass_kg > 0:
        rows.append(("payload", f"{s.payload.mass_kg:g} kg"))
    if s.delay_s > 0 or s.jitter_s > 0:
        rows.append(("latency", f"delay {s.delay_s:g} s, jitter {s.jitter_s:g} s"))
    rows.append(("seed", str(s.seed)))
    if s.source:
        rows.append(("file", str(s.source)))
    return rows


def scenario_repr(s: Any) -> str:
    """One line: name, robot, controller, rates, segments."""
    return (f"Scenario({s.name!r}: {s.robot.label}, {_controller(s)}, {s.control_hz:g} Hz / "
            f"{s.physics_hz:g} Hz, {len(s.segments)} segments, {s.backend})")


def _table(title: str, rows: list[tuple[str, str]]) -> str:
    body = "".join(f'<tr><th style="text-align:left">{html.escape(k)}</th>'
                   f'<td style="text-align:left">{html.escape(v)}</td></tr>' for k, v in rows)
    caption = f'<caption style="text-align:left"><b>{html.escape(title)}</b></caption>'
    return f"<table>{caption}{body}</table>"


def scenario_html(s: Any) -> str:
    """A small HTML table of :func:`scenario_rows`."""
    return _table(f"Scenario {s.name}", scenario_rows(s))


_CRITERIA = (("IAE position", "iae_position_mm_s", "mm·s"),
             ("max position error", "max_position_error_mm", "mm"),
             ("IAE orientation", "iae_orientation_deg_s", "deg·s"),
             ("max orientation error", "max_orientation_error_deg", "deg"),
             ("peak speed", "peak_speed_m_s", "m/s"))


def result_rows(r: Any) -> list[tuple[str, str]]:
    """(label, value) rows of a run's summary: stability, the criteria, the limits passed."""
    s = r.scenario
    log = r.log
    rows = [("robot", s.robot.label), ("controller", _controller(s)),
            ("rates", f"control {s.control_hz:g} Hz, physics {s.physics_hz:g} Hz"),
            ("stable", "yes" if r.stable else f"no: {log.reason}"),
            ("simulated", f"{float(log.duration):.4g} s in {r.wall_time_s:.3g} s")]
    m = r.metrics.as_dict() if (r.metrics is not None and r.stable) else {}
    for label, key, unit in _CRITERIA:
        if key in m:
            rows.append((label, f"{_fmt(m[key])} {unit}"))
    warnings = r.limit_warnings()
    rows.append(("limits passed", "; ".join(warnings) if warnings else "none"))
    return rows


def result_repr(r: Any) -> str:
    """One line: scenario, robot, stable or why not, the max position error."""
    s = r.scenario
    if r.stable and r.metrics is not None:
        how = f"stable, max position error {r.metrics.max_position_error_mm:.4g} mm"
    else:
        how = f"unstable: {r.log.reason}"
    return f"RunResult({s.name!r} on {s.robot.label}: {how})"


def result_html(r: Any) -> str:
    """A small HTML table of :func:`result_rows`."""
    return _table(f"Run of {r.scenario.name}", result_rows(r))
