"""7-joint arms run the bundled scenarios as they are: `armdyn run circle --robot panda` (and
pick-place, and the circle on two public 7-joint URDFs in tests/data/robots) is stable with no
option, the null space holds still during the final hold (the start pose as posture), and the
run takes the compiled loop. Hints for settings that cannot work name the `--set` that fixes
them."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

from armdyn.cli import main
from armdyn.sim import SimLog

ROBOTS = Path(__file__).resolve().parents[1] / "data" / "robots"


def cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def _hold_start(log: SimLog) -> int:
    """First row of the final hold: the reference is still from there on."""
    moving = np.flatnonzero(np.any(np.abs(log.position_ref - log.position_ref[-1]) > 0.0, axis=1))
    return int(moving[-1]) + 1 if moving.size else 0


@pytest.mark.parametrize("scenario, robot", [
    ("circle", "panda"),
    ("pick-place", "panda"),
    ("circle", str(ROBOTS / "iiwa14.urdf")),
    ("circle", str(ROBOTS / "gen3.urdf")),
])
def test_seven_joint_arms_run_the_bundled_scenarios_still_and_compiled(scenario, robot,
                                                                       tmp_path):
    code, out, err = cli("run", scenario, "--robot", robot, "--json", "--no-plots",
                         "--out", str(tmp_path / "run"))
    assert code == 0, err
    data = json.loads(out)
    assert data["stable"] is True, data["reason"]
    assert data["loop"] == "compiled"
    assert data["max_position_error_mm"] < 5.0
    log = SimLog.load(tmp_path / "run" / "log.npz")
    assert log.info["loop"] == "compiled" and log.q.shape[1] == 7
    i0 = _hold_start(log)
    assert log.t[-1] - log.t[i0] > 0.9            # the hold: the last 1.2 s (pick-place) or 4.5 s
    drift = float(np.max(np.abs(log.q[i0:] - log.q[i0])))
    assert drift < 0.01, drift                    # rad, every joint over the hold
    assert float(np.max(np.abs(log.qd[-1]))) < 1e-3
    if scenario == "pick-place":
        # back at the start pose, the posture (the start configuration) is reached again
        np.testing.assert_allclose(log.q[-1], data["q0_rad"], atol=1e-3)


def test_the_exact_inverse_on_a_redundant_arm_says_what_to_set():
    code, _, err = cli("run", "circle", "--robot", "panda", "--set", "controller.inverse=inverse",
                       "--no-save")
    assert code == 2 and err.count("\n") == 1
    assert "controller.inverse" in err and "6 directions are controlled with 7 joints" in err
    assert "--set controller.inverse=auto" in err
    # the hint, followed, runs
    code, out, err = cli("run", "circle", "--robot", "panda", "--set", "controller.inverse=auto",
                         "--duration", "0.2", "--no-save", "--json")
    assert code == 0, err
    assert json.loads(out)["stable"] is True


def test_a_task_mask_has_the_task_s_size_for_any_arm():
    code, _, err = cli("run", "circle", "--robot", "panda", "--no-save",
                       "--set", "controller.task_mask=[true,true,true,true,true,true,true]")
    assert code == 2 and err.count("\n") == 1
    assert "task_mask: expected 6 booleans" in err and "whatever the number of joints" in err


def test_every_bundled_task_space_scenario_gives_a_redundant_arm_its_posture():
    from armdyn.experiments.build import DEFAULT_POSTURE_STIFFNESS, build
    from armdyn.experiments.scenario import load_scenario
    from armdyn.control.task_space_id import DEFAULT_POSTURE_GAIN

    for name, gain, value in (("circle", "nullspace_gain", DEFAULT_POSTURE_GAIN),
                              ("pick-place", "nullspace_gain", DEFAULT_POSTURE_GAIN),
                              ("circle-adaptive", "nullspace_gain", DEFAULT_POSTURE_GAIN),
                              ("push", "nullspace_stiffness", DEFAULT_POSTURE_STIFFNESS)):
        b = build(load_scenario(name, {"robot": "panda"}))
        assert getattr(b.controller.config, gain) == value, name
        np.testing.assert_array_equal(b.controller.config.q_posture, b.q0)
        # the thesis's 6-joint arm: no posture term
        assert getattr(build(load_scenario(name)).controller.config, gain) == 0.0, name


def test_the_adaptive_circle_on_a_seven_joint_arm_holds_still(tmp_path):
    code, out, err = cli("run", "circle-adaptive", "--robot", "panda", "--json", "--no-plots",
                         "--out", str(tmp_path / "run"))
    assert code == 0, err
    assert json.loads(out)["stable"] is True
    log = SimLog.load(tmp_path / "run" / "log.npz")
    i0 = _hold_start(log)
    assert float(np.max(np.abs(log.q[i0:] - log.q[i0]))) < 0.01
    assert float(np.max(np.abs(log.qd[-1]))) < 1e-3


def test_the_gen3_circle_reports_its_passed_velocity_limits(tmp_path):
    """The public Gen3's joints are rated far slower than the circle asks: the run is stable
    and says so, per joint, in the JSON, in summary.json and on stderr."""
    code, out, err = cli("run", "circle", "--robot", str(ROBOTS / "gen3.urdf"), "--json",
                         "--no-plots", "--out", str(tmp_path / "run"))
    assert code == 0, err
    data = json.loads(out)
    assert data["stable"] is True
    passed = data["velocity_limit_passed"]
    assert passed, data
    warned = [line for line in err.splitlines() if "above its velocity limit" in line]
    assert len(warned) == len(passed)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["velocity_limit_passed"] == passed
