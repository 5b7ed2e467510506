"""`armdyn tune`: seeded Optuna search of KP, KD; repeatable; never picks an unstable trial."""

from __future__ import annotations

import pytest

pytest.importorskip("optuna", reason="Optuna is not installed (armdyn[tune])")

from armdyn.errors import ScenarioError  # noqa: E402
from armdyn.experiments.sweep import read_results  # noqa: E402
from armdyn.experiments.tune import tune  # noqa: E402

# 50 Hz with one period of latency: much of the gain box diverges (thesis Table 5.3)
SET = {"rates.control_hz": 50, "latency.delay_periods": 1, "duration.total_s": 2.0}


def test_tune_is_repeatable_and_returns_the_best_feasible_trial(tmp_path):
    a = tune("circle", trials=8, seed=3, overrides=SET, out_dir=tmp_path / "a", workers=1)
    b = tune("circle", trials=8, seed=3, overrides=SET, out_dir=tmp_path / "b", workers=1)
    assert (a.kp, a.kd, a.value) == (b.kp, b.kd, b.value)
    rows = read_results(a.results)
    assert len(rows) == 8
    ok = [r for r in rows if r["stable"] and not r["error"] and r["saturation_fraction"] == 0.0]
    assert 0 < a.feasible == len(ok) < 8           # some trials diverge, and are not chosen
    assert a.value == min(r["iae_position_mm_s"] for r in ok)
    assert a.row["stable"] is True
    from armdyn.experiments.tune import range_edge

    want = {k: e for k, e in (("kp", range_edge(a.kp, a.kp_range)),
                              ("kd", range_edge(a.kd, a.kd_range))) if e}
    assert a.as_dict()["on_edge"] == want and a.kp_range == (100.0, 3000.0)


def test_tune_rejects_an_unknown_criterion(tmp_path):
    with pytest.raises(ScenarioError, match="criterion"):
        tune("circle", criterion="speed_of_light", trials=2, out_dir=tmp_path, workers=1)


def test_range_edge_on_the_search_scale():
    from armdyn.experiments.tune import range_edge

    assert range_edge(2960.0, (100.0, 3000.0)) == "high"          # the reported KP
    assert range_edge(148.8, (5.0, 150.0)) == "high"              # and KD
    assert range_edge(104.0, (100.0, 3000.0)) == "low"
    assert range_edge(1000.0, (100.0, 3000.0)) is None
    assert range_edge(2900.0, (100.0, 3000.0), log_scale=False) is None   # 3.4 % of the width
    assert range_edge(2960.0, (100.0, 3000.0), log_scale=False) == "high"


def test_a_best_gain_on_an_edge_is_said_in_the_summary_and_json(tmp_path):
    from armdyn.experiments.tune import TuneResult, format_tune

    res = TuneResult("circle", "iae_position_mm_s", 2960.0, 148.8, 1.5, 40, 30,
                     tmp_path / "results.csv", kp_range=(100.0, 3000.0), kd_range=(5.0, 150.0),
                     on_edge={"kp": "high", "kd": "high"})
    d = res.as_dict()
    assert d["on_edge"] == {"kp": "high", "kd": "high"}
    assert d["kp_range"] == [100.0, 3000.0] and d["kd_range"] == [5.0, 150.0]
    text = format_tune(res)
    assert ("note: the best KP=2960 lies at the high edge of the range searched (100 to 3000)"
            in text) and "--kp" in text
    assert "note: the best KD=148.8 lies at the high edge" in text and "--kd" in text


def test_tune_help_names_its_files_and_default_ranges(capsys):
    from armdyn.cli import main

    assert main(["tune", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "trials.csv" not in text and "results.csv" in text
    assert "(default 100,3000)" in text and "(default 5,150)" in text


def test_armdyn_tune_warns_on_stderr_of_a_best_gain_on_an_edge(monkeypatch, tmp_path):
    import io
    import json

    import armdyn.experiments.tune as tune_module
    from armdyn.cli import main

    seen = {}

    def fake_tune(scenario, **kw):            # the search itself is tested above
        seen.update(kw)
        return tune_module.TuneResult(scenario, kw["criterion"], 2960.0, 50.0, 1.0, 2, 2,
                                      tmp_path / "results.csv", kp_range=kw["kp_range"],
                                      kd_range=kw["kd_range"], on_edge={"kp": "high"})

    monkeypatch.setattr(tune_module, "tune", fake_tune)
    out, err = io.StringIO(), io.StringIO()
    assert main(["tune", "circle", "--json"], stdout=out, stderr=err) == 0
    assert seen["kp_range"] == (100.0, 3000.0) and seen["kd_range"] == (5.0, 150.0)
    assert err.getvalue() == ("armdyn tune: warning: the best KP=2960 lies at the high edge of the "
                              "range searched (100 to 3000): the optimum may lie beyond it; try a "
                              "wider --kp\n")
    assert json.loads(out.getvalue())["on_edge"] == {"kp": "high"}
def test_a_tune_into_a_folder_in_use_is_refused_with_one_line(tmp_path):
    import io
    import subprocess
    import sys

    from armdyn.cli import main

    out = tmp_path / "T"
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    try:
        lock = tmp_path / ".T.lock"
        lock.mkdir()
        (lock / "pid").write_text(str(holder.pid))
        o, e = io.StringIO(), io.StringIO()
        code = main(["tune", "circle", "--trials", "2", "--workers", "1", "--set",
                     "duration.total_s=0.25", "--out", str(out)], stdout=o, stderr=e)
        err = e.getvalue()
        assert code == 2, err
        assert err.count("\n") == 1 and "in use" in err and str(out) in err
        assert not out.exists()
    finally:
        holder.kill()
        holder.wait()
