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


def _state_msg(names, k, rate=250.0):
    stamp = types.SimpleNamespace(to_sec=lambda: k / rate)
    n = len(names)
    return types.SimpleNamespace(header=types.SimpleNamespace(stamp=stamp), name=list(names),
                                 position=[0.0] * n, velocity=[0.0] * n, effort=[0.0] * n)


def test_wrong_named_joint_states_are_counted_with_bounded_events_and_stderr(capsys):
    import json

    from armdyn.experiments.build import build
    from armdyn.experiments.scenario import load_scenario
    from armdyn.ros.controller_node import ControllerNode

    node = ControllerNode(build(load_scenario("circle", {"duration.total_s": 0.1})))
    capsys.readouterr()
    bad = [f"wrong{j}" for j in range(node.n)]
    for k in range(3301):
        node.on_state(_state_msg(bad, k))
    # a stream of names that are each new and long: one kind all the same
    for k in range(200):
        node.on_state(_state_msg([f"x{k}_{j}" * 50 for j in range(200)], k))
    err = capsys.readouterr().err
    report = node.report()
    assert report["counts"]["states_refused"] == 3501
    assert report["counts"]["commands"] == 0
    events = report["events"]
    first = safety.Events.FIRST_OF_KIND
    assert len(events) == first + 1
    assert events[-1]["repeats"] == 3501 - first and "counted, not listed" in events[-1]["event"]
    assert len(json.dumps(events)) < (first + 1) * (safety.Events.MAX_TEXT + 200)
    assert err.count("\n") == first + 1 and len(err) < (first + 1) * (safety.Events.MAX_TEXT + 150)


def test_events_of_many_kinds_stop_at_the_bound_and_count_the_rest(capsys):
    ev = safety.Events("armdyn_sim")
    for i in range(5000):
        ev.add(i * 0.004, i * 0.004, f"event number {i}")
    assert len(ev.items) == safety.Events.MAX_ENTRIES
    assert sum(ev.counts.values()) == 5000
    listed = [e for e in ev.items if "repeats" not in e]
    assert len(listed) + ev.items[-1]["repeats"] == 5000
    assert capsys.readouterr().err.count("\n") == safety.Events.MAX_ENTRIES
    # repeated kinds each keep their first events and one summary
    ev = safety.Events("armdyn_controller")
    for i in range(300):
        assert ev.add(i, i, "no /joint_states", key="lost") == (i < safety.Events.FIRST_OF_KIND)
        ev.add(i, i, f"controller failed ({i})", key="failed")
    assert [e.get("repeats") for e in ev.items].count(None) == 2 * safety.Events.FIRST_OF_KIND
    assert sorted(e["repeats"] for e in ev.items if "repeats" in e) == \
        [300 - safety.Events.FIRST_OF_KIND] * 2
    assert ev.items[-1]["t_last"] == 299
