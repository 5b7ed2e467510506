"""Velocity limits in the plant (``SimSettings.velocity_limits``): ``clip`` holds every |q̇ᵢ|
at its limit, ``fail`` ends the run naming the joint, in the compiled loop and the Python loop
alike; ``report`` (the default) changes nothing. The bundled circle on ITECH passes joint 1's
3.74 rad/s limit (3.85 rad/s at t ≈ 1.85 s), so it is the case."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from armdyn.errors import ScenarioError
from armdyn.experiments.build import build
from armdyn.experiments.scenario import load_scenario
from armdyn.sim import SimSettings, loop, simulate

DURATION_S = 2.2     # past joint 1's peak speed


def _log(mode: str | None, compiled: bool, monkeypatch, backend: str = "builtin"):
    b = build(load_scenario("circle", {"backend": backend}))
    changes: dict = {"duration_s": DURATION_S}
    if mode is not None:
        changes["velocity_limits"] = mode
    settings = dataclasses.replace(b.settings, **changes)
    used = []
    real = loop.run_compiled

    def spy(run, refs):
        result = real(run, refs)
        used.append(result is not None)
        return result

    with monkeypatch.context() as mp:
        mp.setattr(loop, "run_compiled", spy)
        if not compiled:
            mp.setattr(loop, "compiled_loop_applies", lambda *a: False)
        log = simulate(b.robot, b.controller, b.reference, settings, b.plant, backend=backend,
                       q0=b.q0)
    assert used == ([True] if compiled else [])
    return b.robot.model.velocity_limit, log


@pytest.mark.parametrize("compiled", [True, False])
def test_clip_keeps_every_joint_speed_within_its_limit(compiled, monkeypatch):
    limit, free = _log(None, compiled, monkeypatch)
    assert free.stable and np.abs(free.qd[:, 0]).max() > 1.02 * limit[0]   # the case passes it
    _, clipped = _log("clip", compiled, monkeypatch)
    assert clipped.stable, clipped.reason
    assert clipped.t.size == free.t.size
    assert (np.abs(clipped.qd) <= limit).all()
    assert np.abs(clipped.qd[:, 0]).max() == limit[0]                     # it was clipped
    # the same run until the first clipped step
    first = int(np.argmax(np.abs(free.qd[:, 0]) > limit[0]))
    np.testing.assert_array_equal(clipped.qd[:first], free.qd[:first])


@pytest.mark.parametrize("compiled", [True, False])
def test_fail_ends_the_run_as_a_result_naming_the_joint(compiled, monkeypatch):
    limit, log = _log("fail", compiled, monkeypatch)
    assert not log.stable
    assert "joint 'joint1' passed its velocity limit" in log.reason
    assert "3.74 rad/s" in log.reason
    assert 1.7 < log.t[-1] < 1.9
    assert (np.abs(log.qd) <= limit).all()


def test_report_is_the_default_and_the_mode_is_checked():
    assert SimSettings(duration_s=1.0).velocity_limits == "report"
    with pytest.raises(ScenarioError, match="velocity_limits"):
        SimSettings(duration_s=1.0, velocity_limits="slow")
    with pytest.raises(ScenarioError, match="stability.velocity_limits"):
        load_scenario("circle", {"stability.velocity_limits": "slow"})
    s = load_scenario("circle", {"stability.velocity_limits": "clip"})
    assert build(s).settings.velocity_limits == "clip"


def test_clip_on_mujoco_is_refused_naming_the_option(monkeypatch):
    pytest.importorskip("mujoco")
    with pytest.raises(ScenarioError, match="velocity_limits: clip"):
        _log("clip", True, monkeypatch, backend="mujoco")


def test_fail_on_mujoco_names_the_joint_too(monkeypatch):
    pytest.importorskip("mujoco")
    limit, log = _log("fail", True, monkeypatch, backend="mujoco")
    assert not log.stable and "joint 'joint1' passed its velocity limit" in log.reason
    assert (np.abs(log.qd) <= limit).all()
