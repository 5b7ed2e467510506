"""Experiments (thesis §5): scenario files, building and running them, the thesis's criteria
(eq. 5.1–5.3), a terminal report, the figure set, and the circle placement search.

    from armdyn.experiments import load_scenario, run_scenario
    result = run_scenario(load_scenario("circle", {"rates.control_hz": 100}))
    print(result.summary()["max_position_error_mm"])
"""

from armdyn.experiments.metrics import Metrics, compute_metrics, error_series
from armdyn.experiments.run import JSON_KEYS, RunResult, run_scenario
from armdyn.experiments.scenario import Scenario, bundled_scenarios, load_scenario

__all__ = ["JSON_KEYS", "Metrics", "RunResult", "Scenario", "bundled_scenarios",
           "compute_metrics", "error_series", "load_scenario", "run_scenario"]
