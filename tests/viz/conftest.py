"""Fixtures of the 3D-view tests: a short run, and the same saved as a run folder."""

from __future__ import annotations

import json

import pytest


@pytest.fixture(scope="session")
def short_run():
    from armdyn.experiments import load_scenario, run_scenario

    # the approach and the start of the circle: the arm moves about 10 cm
    return run_scenario(load_scenario("circle", {"duration.total_s": 1.6}))


@pytest.fixture(scope="session")
def run_dir(short_run, tmp_path_factory):
    d = tmp_path_factory.mktemp("runs") / "circle"
    short_run.save_log(d)
    (d / "summary.json").write_text(json.dumps(short_run.summary()))
    return d
