"""`armdyn report`: the thesis's tables beside armdyn's figures, in Markdown and in one
self-contained HTML page."""

from __future__ import annotations

import re

import pytest

from armdyn.errors import ScenarioError
from armdyn.experiments.report_html import write_report
from armdyn.experiments.sweep import Cell, SweepSpec, load_sweep, run_sweep
from armdyn.experiments.thesis import TABLES


@pytest.fixture(scope="module")
def thesis_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("thesis")
    spec = load_sweep("thesis")
    short = SweepSpec(spec.name, tuple(Cell(c.run_id, c.base,
                                            (*c.overrides, ("duration.total_s", 0.3)), c.meta)
                                       for c in spec.cells))
    run_sweep(short, d, workers=2)
    return d


def test_report_holds_every_thesis_table_beside_the_thesis(thesis_dir):
    paths = write_report(thesis_dir, runs=["t5.1-kp1000-kd50"])
    md = paths["markdown"].read_text(encoding="utf-8")
    page = paths["html"].read_text(encoding="utf-8")
    for t in TABLES:
        assert f"Table {t.id}: {t.caption}" in md
        assert f"Table {t.id}: {t.caption}" in page
    # every criterion has armdyn's column and the thesis's, and the thesis's own figures appear
    assert md.count("IAE position [mm·s] thesis") == len(TABLES)
    for figure in ("4.9997", "248.7201", "618.6905", "7.156", "81.01961"):
        assert figure in md
    assert md.count("Unstable") >= 4
    # self-contained: every image is embedded, nothing is fetched
    srcs = re.findall(r'src="([^"]*)"', page)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert "href=" not in page
    assert len(srcs) >= 9 + 1                        # a figure set and a stability map
    table = paths["thesis_table"].read_text(encoding="utf-8")
    assert table.count("\n") == 2 + 27


def test_report_of_a_plain_grid_and_of_a_missing_dir(tmp_path):
    spec = SweepSpec("g", (Cell("a", "circle", (("duration.total_s", 0.2),)),
                           Cell("b", "circle", (("duration.total_s", 0.2), ("controller.kp", 5e5))),
                           Cell("c", "circle", (("controller.inverse", "bad"),))))
    run_sweep(spec, tmp_path, workers=1)
    paths = write_report(tmp_path, figures=False)
    md = paths["markdown"].read_text(encoding="utf-8")
    assert "Table 5.1" not in md and "| a |" in md and "controller.inverse" in md
    with pytest.raises(ScenarioError, match="not a sweep directory"):
        write_report(tmp_path / "nothing")
