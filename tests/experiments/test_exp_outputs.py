"""What a run leaves behind: the log (numpy / CSV) and the figure set."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.experiments import load_scenario, run_scenario
from armdyn.experiments.plots import FIGURES, plot_run
from armdyn.experiments.report import format_report
from armdyn.sim import SimLog


@pytest.fixture(scope="module")
def result():
    # a short circle run (the approach and part of the circle) keeps this fast
    return run_scenario(load_scenario("circle", {"duration.total_s": 1.6}))


@pytest.fixture(scope="module")
def saved(result, tmp_path_factory):
    d = tmp_path_factory.mktemp("run")
    return d, result.save_log(d)


def test_log_npz_loads_with_numpy_and_as_a_simlog(result, saved):
    d, paths = saved
    assert [p.name for p in paths] == ["log.npz", "log.csv"]
    with np.load(d / "log.npz") as data:
        assert data["t"].shape == result.log.t.shape
        assert np.array_equal(data["q"], result.log.q)
        assert data["position_ref"].shape == (result.log.t.size, 3)
    back = SimLog.load(d / "log.npz")
    assert back.equals(result.log)


def test_log_csv_has_named_si_columns_and_the_errors(result, saved):
    d, _ = saved
    table = np.genfromtxt(d / "log.csv", delimiter=",", names=True)
    names = table.dtype.names
    for col in ("t_s", "q1_rad", "qd6_rad_s", "tau3_Nm", "p_x_m", "p_ref_z_m", "eul_1_rad",
                "eul_ref_3_rad", "v_y_m_s", "e_p_m", "e_o_rad", "e_geodesic_rad"):
        assert col in names, col
    assert len(table) == result.log.t.size
    assert np.allclose(table["t_s"], result.log.t)
    assert np.allclose(table["e_p_m"], np.linalg.norm(result.log.position_ref - result.log.position, axis=1),
                       atol=1e-12)
    m = result.metrics
    assert 1e3 * table["e_p_m"].max() == pytest.approx(m.max_position_error_mm, rel=1e-6)


def test_the_figure_set_is_written(result, tmp_path):
    paths = plot_run(result, tmp_path / "figs")
    assert [p.name for p in paths] == list(FIGURES)
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, p


def test_report_has_units_in_its_headers(result):
    text = format_report(result.summary())
    for piece in ("mm·s", "deg·s", "mm", "deg", "m/s", "m/s²", "250 Hz", "KP=1000", "KD=50"):
        assert piece in text
    unstable = dict(result.summary(), stable=False, reason="joint velocity too high")
    assert "UNSTABLE: joint velocity too high" in format_report(unstable)
