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


def test_tune_rejects_an_unknown_criterion(tmp_path):
    with pytest.raises(ScenarioError, match="criterion"):
        tune("circle", criterion="speed_of_light", trials=2, out_dir=tmp_path, workers=1)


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
