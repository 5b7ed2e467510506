"""The thesis's Tables 5.1–5.7: their layout, and the thesis's own figures for each cell.

The figures themselves live in one place, the bundled sweep ``sweeps/thesis.yaml`` (each cell's
``meta``: its table and the thesis's four criteria, or ``"unstable"``); this module gives the
tables' captions and the order of their columns, and reads the cells back typed.

Criteria, in the thesis's column order (eq. 5.1–5.3): integral absolute Cartesian error
[mm·s], maximum absolute Cartesian error [mm], integral absolute orientation error [deg·s],
maximum orientation error [deg]. The thesis prints no units; armdyn reads them as these.
"""

from __future__ import annotations

from dataclasses import dataclass

from armdyn.errors import ScenarioError

__all__ = ["CRITERIA", "TABLES", "ThesisCell", "ThesisTable", "thesis_cells"]

#: (results.csv column, header in the thesis, unit)
CRITERIA = (
    ("iae_position_mm_s", "Integral Absolute Cartesian Error", "mm·s"),
    ("max_position_error_mm", "Maximum Absolute Cartesian Error", "mm"),
    ("iae_orientation_deg_s", "Integral Absolute Orientation Error", "deg·s"),
    ("max_orientation_error_deg", "Maximum Orientation Error", "deg"),
)


@dataclass(frozen=True)
class ThesisTable:
    """One of the thesis's result tables."""

    id: str
    caption: str


TABLES = (
    ThesisTable("5.1", "Errors of ITECH Arm, 250 Hz controller frequency"),
    ThesisTable("5.2", "Errors of ITECH manipulator, 100 Hz controller frequency"),
    ThesisTable("5.3", "Errors of ITECH manipulator, 50 Hz controller frequency"),
    ThesisTable("5.4", "Errors of ITECH Arm, 250 Hz controller frequency, 2 kg payload"),
    ThesisTable("5.5", "Errors of ITECH Arm, 100 Hz controller frequency, 2 kg payload"),
    ThesisTable("5.6", "Errors of ITECH Arm, 50 Hz controller frequency, 2 and 1 kg payload"),
    ThesisTable("5.7", "Errors of ITECH Arm, 250 Hz controller frequency, pick and place"),
)


@dataclass(frozen=True)
class ThesisCell:
    """One row of a thesis table.

    Attributes:
        run_id: the row's id in the ``thesis`` sweep.
        table: "5.1" ... "5.7".
        rate_hz, kp, kd, payload_kg: the row's settings.
        values: the thesis's four criteria (:data:`CRITERIA` order), or None where the thesis
            reports "Unstable".
    """

    run_id: str
    table: str
    rate_hz: float
    kp: float
    kd: float
    payload_kg: float
    values: tuple[float, float, float, float] | None

    @property
    def label(self) -> str:
        """The row's label as the thesis prints it."""
        s = f"KP={self.kp:.1f}, KD={self.kd:.1f}"
        if self.payload_kg > 0:
            s += f" with {self.payload_kg * 1000:.0f} gr Payload"
        return s


def thesis_cells(cells: list[dict] | None = None) -> list[ThesisCell]:
    """The thesis's cells, from the bundled ``thesis`` sweep or from ``cells`` (the ``cells`` of
    a ``sweep.json``: dicts with ``run_id``, ``overrides`` and ``meta``). Cells without
    ``meta.table`` are skipped."""
    if cells is None:
        from armdyn.experiments.sweep import load_sweep

        spec = load_sweep("thesis")
        cells = [{"run_id": c.run_id, "overrides": dict(c.overrides), "meta": dict(c.meta)}
                 for c in spec.cells]
    out = []
    for c in cells:
        meta = c.get("meta") or {}
        if "table" not in meta:
            continue
        ov = c.get("overrides") or {}
        th = meta.get("thesis")
        if th == "unstable":
            values = None
        elif isinstance(th, list) and len(th) == 4:
            values = tuple(float(x) for x in th)
        else:
            raise ScenarioError(f"thesis cell {c.get('run_id')}: meta.thesis must be four "
                                f"numbers or 'unstable', got {th!r}")
        out.append(ThesisCell(run_id=str(c["run_id"]), table=str(meta["table"]),
                              rate_hz=float(ov.get("rates.control_hz", 250.0)),
                              kp=float(ov.get("controller.kp", 1000.0)),
                              kd=float(ov.get("controller.kd", 50.0)),
                              payload_kg=float(ov.get("payload.mass_kg", 0.0) or 0.0),
                              values=values))  # type: ignore[arg-type]
    return out
