"""Pieces of armdyn.ros that need no ROS: the command inbox, the safe-state law, the launch
files, the CLI's errors."""

from __future__ import annotations

import types

import numpy as np
import pytest

import armdyn
from armdyn.ros import package_path, safety, wire
from armdyn.ros.launchfiles import launch_text
from armdyn.experiments.scenario import bundled_scenarios

from _ros_helpers import cli


def _msg(data):
    return types.SimpleNamespace(data=data)


def test_inbox_takes_an_array_as_one_command_and_refuses_nan_and_wrong_sizes():
    box = wire.CommandInbox(3)
    m0 = box.marker()
    box.on_array(_msg([1.0, float("nan"), 3.0]))
    box.on_array(_msg([1.0, 2.0]))
    assert box.newer(m0) is None and box.refused == 2
    box.on_array(_msg([1.0, 2.0, 3.0]))
    got, m1 = box.take(m0)
    assert got is not None and got.form == "array"
    np.testing.assert_array_equal(got.tau, [1.0, 2.0, 3.0])
    assert box.take(m1)[0] is None          # taken once


def test_inbox_assembles_per_joint_commands_only_when_every_joint_is_new():
    box = wire.CommandInbox(3)
    m0 = box.marker()
    box.on_joint(0, _msg(1.0))
    box.on_joint(2, _msg(3.0))
    assert box.newer(m0) is None
    assert box.wait(m0, 0.01) is None
    box.on_joint(1, _msg(float("inf")))     # refused: joint 1 is still not new
    assert box.newer(m0) is None and box.refused == 1
    box.on_joint(1, _msg(2.0))
    got, _ = box.take(m0)
    assert got is not None and got.form == "joint"
    np.testing.assert_array_equal(got.tau, [1.0, 2.0, 3.0])


def test_hold_torque_at_rest_is_the_gravity_torque_pinocchio_computes():
    pin = pytest.importorskip("pinocchio")
    from peers import to_pinocchio

    robot = armdyn.load_robot("itech")
    pm, _ = to_pinocchio(robot.model)
    data = pm.createData()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(robot.model.lower, robot.model.upper)
        g = pin.computeGeneralizedGravity(pm, data, q)
        lim = robot.model.effort_limit
        np.testing.assert_allclose(safety.hold_torques(robot, q, np.zeros(robot.dof)),
                                   np.clip(g, -lim, lim), rtol=1e-9, atol=1e-9)


def test_hold_torque_damps_each_joint_by_its_inertia_and_never_returns_nan():
    pin = pytest.importorskip("pinocchio")
    from peers import to_pinocchio

    robot = armdyn.load_robot("itech")
    pm, _ = to_pinocchio(robot.model)
    data = pm.createData()
    q = 0.5 * (robot.model.lower + robot.model.upper) + 0.1
    qd = np.linspace(-0.2, 0.3, robot.dof)
    M = pin.crba(pm, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(pm, data, q)
    expected = np.clip(g - 7.0 * np.diag(M) * qd, -robot.model.effort_limit,
                       robot.model.effort_limit)
    np.testing.assert_allclose(safety.hold_torques(robot, q, qd, 7.0), expected,
                               rtol=1e-9, atol=1e-9)
    bad = q.copy()
    bad[2] = np.nan
    np.testing.assert_array_equal(safety.hold_torques(robot, bad, qd), np.zeros(robot.dof))


def test_every_bundled_scenario_has_its_launch_file_in_the_ros_package():
    pkg = package_path()
    assert (pkg / "package.xml").is_file()
    assert "<name>armdyn</name>" in (pkg / "package.xml").read_text()
    for node in ("armdyn_sim", "armdyn_controller"):
        p = pkg / "nodes" / node
        assert p.is_file() and p.stat().st_mode & 0o111, f"{p} is not executable"
    names = bundled_scenarios()
    assert names
    for name in names:
        f = pkg / "launch" / f"{name}.launch"
        assert f.is_file(), f"no launch file for the bundled scenario {name}"
        assert f.read_text() == launch_text(name), \
            f"{f} is stale: python3 -m armdyn.ros.launchfiles writes it"


def test_ros_run_of_an_unknown_scenario_is_one_line_and_exit_2():
    code, out, err = cli("ros", "run", "no-such-scenario", "--json")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "no-such-scenario" in err


def test_ros_run_without_rospy_names_the_install_script(monkeypatch):
    import armdyn.ros as ros

    def missing():
        raise ImportError(ros.INSTALL_HINT)

    monkeypatch.setattr(ros, "require_rospy", missing)
    code, out, err = cli("ros", "run", "circle")
    assert code == 2 and out == ""
    assert "scripts/install_ros.sh" in err and err.count("\n") == 1


def test_importing_armdyn_does_not_import_rospy():
    import subprocess
    import sys

    code = ("import sys, armdyn, armdyn.ros, armdyn.cli; "
            "sys.exit(1 if 'rospy' in sys.modules else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
