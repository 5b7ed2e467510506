"""A run folder reproduces itself: scenario.yaml (the resolved scenario) and run.json (the
overrides, options, versions, robot file); `armdyn run RUN/scenario.yaml` gives the same log."""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import numpy as np

import armdyn
from armdyn.cli import main
from armdyn.experiments.reproduce import resolved_mapping
from armdyn.experiments.scenario import load_scenario, parse_scenario
from armdyn.sim import SimLog
from armdyn.sim.log import ARRAY_FIELDS

ROBOTS = Path(armdyn.__file__).resolve().parent / "model" / "robots"


def cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def _same_logs(a: Path, b: Path) -> None:
    la, lb = SimLog.load(a), SimLog.load(b)
    for name in ARRAY_FIELDS:
        assert np.array_equal(getattr(la, name), getattr(lb, name)), name
    assert la.equals(lb)


def test_rerun_from_the_folders_scenario_yaml_gives_the_same_log(tmp_path):
    robot = tmp_path / "arms" / "my-panda.yaml"        # a robot file (not a bundled name)
    robot.parent.mkdir()
    shutil.copy(ROBOTS / "panda.yaml", robot)
    first = tmp_path / "first"
    code, _, err = cli("run", "circle", "--robot", str(robot), "--set", "seed=3",
                       "--set", "sensors.position_noise_std=1e-4", "--rate", "125",
                       "--duration", "0.3", "--no-plots", "--out", str(first))
    assert code == 0, err
    assert {"scenario.yaml", "run.json", "log.npz", "log.csv", "summary.json"} <= {
        p.name for p in first.iterdir()}
    meta = json.loads((first / "run.json").read_text())
    assert meta["overrides"]["seed"] == 3
    assert meta["overrides"]["sensors.position_noise_std"] == 1e-4
    assert meta["overrides"]["rates.control_hz"] == 125
    assert meta["options"]["rate"] == 125 and meta["options"]["set"] == [
        "seed=3", "sensors.position_noise_std=1e-4"]
    assert meta["versions"]["armdyn"] == armdyn.__version__
    assert meta["robot_file"]["path"] == str(robot.resolve())
    assert len(meta["robot_file"]["sha256"]) == 64
    assert meta["scenario_yaml_checked"] is True
    # the folder reads the same from anywhere: move it, then run its scenario.yaml
    moved = tmp_path / "elsewhere" / "run"
    moved.parent.mkdir()
    shutil.move(str(first), moved)
    second = tmp_path / "second"
    code, _, err = cli("run", str(moved / "scenario.yaml"), "--no-plots", "--out", str(second))
    assert code == 0, err
    _same_logs(moved / "log.npz", second / "log.npz")
    summary_a = json.loads((moved / "summary.json").read_text())
    summary_b = json.loads((second / "summary.json").read_text())
    assert summary_a["q0_rad"] == summary_b["q0_rad"] and summary_a["scenario"] == summary_b["scenario"]


def test_resolved_mapping_gives_the_same_scenario_for_a_bundled_run():
    overrides = {"controller.kp": 900, "latency.delay_s": 0.004, "initial.q": "search"}
    s = load_scenario("pick-place", overrides)
    again = parse_scenario(resolved_mapping("pick-place", overrides, s), source="x")
    assert again.name == s.name and again.q0 == s.q0 and again.home == s.home
    assert again.segments == s.segments and again.controller == s.controller
    assert again.settings == s.settings and again.plant == s.plant


def test_no_save_writes_no_record(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = cli("run", "circle", "--duration", "0.1", "--no-save")
    assert code == 0, err
    assert not any(tmp_path.iterdir())
