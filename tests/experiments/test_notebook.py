"""Jupyter: a Scenario and a RunResult show a one-line repr and a small HTML table (not their
dataclass dumps); run_figures' figures display inline (PNG and HTML representations, nothing
closed)."""

from __future__ import annotations

import pytest

from armdyn.experiments import load_scenario, run_scenario
from armdyn.experiments.plots import run_figures

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def result():
    return run_scenario(load_scenario("circle", {"duration.total_s": 0.3}))


def test_a_scenario_shows_a_short_summary():
    s = load_scenario("circle")
    text = repr(s)
    assert len(text) < 200 and "\n" not in text
    assert text.startswith("Scenario('circle'") and "itech" in text and "250 Hz" in text
    page = s._repr_html_()
    assert page.startswith("<table>") and "task_space_id KP=1000 KD=50" in page
    assert "RobotSpec(" not in page and "ControllerSpec(" not in page and len(page) < 4000


def test_a_run_result_shows_a_short_summary(result):
    text = repr(result)
    assert len(text) < 200 and "\n" not in text
    assert text.startswith("RunResult('circle' on itech: stable, max position error")
    page = result._repr_html_()
    assert page.startswith("<table>") and "IAE position" in page and "mm·s" in page
    assert "limits passed" in page and "SimLog(" not in page and len(page) < 4000


def test_a_diverged_run_says_why():
    r = run_scenario(load_scenario("circle", {"duration.total_s": 0.3,
                                              "stability.max_position_error_m": 1e-6}))
    assert not r.stable
    assert "unstable: position error" in repr(r)
    assert "no: position error" in r._repr_html_()


def test_run_figures_display_inline(result):
    figs = run_figures(result)
    assert isinstance(figs, dict) and len(figs) == 9
    assert repr(figs).startswith("FigureSet(9 figures: fig_5_1_path")
    first = figs["fig_5_1_path"]
    assert first._repr_png_().startswith(PNG)
    assert first.axes                       # not closed: still drawable, editable, savable
    page = figs._repr_html_()
    assert page.count("<img src=\"data:image/png;base64,") == 9
    assert "fig_5_9_torques_b" in page
