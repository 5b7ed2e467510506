"""The thesis's qualitative findings (§5.2-5.4) on the builtin backend.

Each run takes well under a second; the results are shared within this module.
"""

from __future__ import annotations

import math

import pytest

from armdyn.experiments import load_scenario, run_scenario
from armdyn.experiments.run import RunResult

_CACHE: dict[tuple, RunResult] = {}


def run(name: str = "circle", **overrides) -> RunResult:
    key = (name, tuple(sorted(overrides.items())))
    if key not in _CACHE:
        ov = {k.replace("__", "."): v for k, v in overrides.items()}
        _CACHE[key] = run_scenario(load_scenario(name, ov))
    return _CACHE[key]


def fig(result: RunResult, key: str) -> float:
    v = result.summary()[key]
    assert v is not None and math.isfinite(v)
    return v


def test_250hz_kp1000_kd50_tracks_within_a_few_mm():
    r = run()
    assert r.stable, r.log.reason
    assert 0.0 < fig(r, "max_position_error_mm") < 10.0
    assert fig(r, "max_orientation_error_deg") < 2.0
    assert fig(r, "iae_position_mm_s") > 0.0
    # the run reaches the thesis's 0.86 m/s; its total acceleration includes the circle's
    # centripetal 0.86²/0.1 = 7.4 m/s²
    assert fig(r, "peak_speed_m_s") == pytest.approx(0.86, abs=0.03)
    assert 7.4 < fig(r, "peak_acceleration_m_s2") < 12.0
    assert r.summary()["saturation_fraction"] == 0.0


def test_lower_controller_rates_give_larger_errors():
    e250 = run()
    e100 = run(rates__control_hz=100.0)
    e50 = run(rates__control_hz=50.0)
    assert e100.stable and e50.stable
    for key in ("iae_position_mm_s", "max_position_error_mm", "iae_orientation_deg_s"):
        assert fig(e250, key) < fig(e100, key) < fig(e50, key), key


def test_an_unknown_2kg_payload_makes_the_errors_much_larger():
    base = run()
    heavy = run(payload__mass_kg=2.0)
    assert heavy.stable, heavy.log.reason          # the thesis: the arm handles 2 kg at 250 Hz
    assert fig(heavy, "iae_position_mm_s") > 5.0 * fig(base, "iae_position_mm_s")
    assert fig(heavy, "max_position_error_mm") > 5.0 * fig(base, "max_position_error_mm")
    assert fig(heavy, "iae_orientation_deg_s") > 5.0 * fig(base, "iae_orientation_deg_s")


def test_with_a_payload_a_higher_kp_does_better():
    # thesis Table 5.4: KP=1200 beats KP=900 with 2 kg
    low = run(payload__mass_kg=2.0, controller__kp=900.0)
    high = run(payload__mass_kg=2.0, controller__kp=1200.0)
    assert low.stable and high.stable
    assert fig(high, "iae_position_mm_s") < fig(low, "iae_position_mm_s")


@pytest.mark.parametrize("kp, kd", [(200.0, 50.0), (300.0, 10.0)])
def test_gains_the_thesis_reports_unstable_at_50hz_are_unstable_with_one_period_delay(kp, kd):
    r = run(rates__control_hz=50.0, controller__kp=kp, controller__kd=kd, latency__delay_s=0.02)
    assert not r.stable
    s = r.summary()
    assert s["stable"] is False and s["reason"]
    for key in ("iae_position_mm_s", "max_position_error_mm", "iae_orientation_deg_s",
                "max_orientation_error_deg", "peak_speed_m_s", "peak_acceleration_m_s2"):
        assert s[key] is None


def test_the_delay_is_what_destabilises_them():
    # the same gains without the delay, and a set the thesis reports stable at 50 Hz with it
    assert run(rates__control_hz=50.0, controller__kp=200.0, controller__kd=50.0).stable
    ok = run(rates__control_hz=50.0, controller__kp=200.0, controller__kd=25.0, latency__delay_s=0.02)
    assert ok.stable and fig(ok, "max_position_error_mm") < 50.0


def test_pick_place_without_the_object_is_more_accurate_than_the_circle():
    # thesis §5.4.1: lower speed and acceleration, lower errors
    r = run("pick-place", payload__mass_kg=0.0)
    assert r.stable
    assert fig(r, "max_position_error_mm") < fig(run(), "max_position_error_mm")
    assert fig(r, "peak_speed_m_s") < 0.25


def test_pick_place_with_its_object_is_stable_and_the_object_shows():
    r = run("pick-place")
    assert r.stable, r.log.reason
    bare = run("pick-place", payload__mass_kg=0.0)
    assert fig(r, "iae_position_mm_s") > 5.0 * fig(bare, "iae_position_mm_s")
    attached = r.log.payload_attached
    assert attached.any() and not attached[0] and not attached[-1]
