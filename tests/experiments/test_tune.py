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
