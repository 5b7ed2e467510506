"""Lockstep over ROS is `armdyn run` with the controller in another process: the same figures
(to 1e-9) and the same log, on both physics backends and both command forms."""

from __future__ import annotations

import json

import numpy as np
import pytest

from armdyn.sim.log import ARRAY_FIELDS, SimLog

from _ros_helpers import cli, needs_ros

pytestmark = needs_ros

FIGURES = ("iae_position_mm_s", "max_position_error_mm", "iae_orientation_deg_s",
           "max_orientation_error_deg", "peak_speed_m_s", "peak_acceleration_m_s2",
           "iae_geodesic_deg_s", "max_geodesic_error_deg", "rms_position_error_mm",
           "final_position_error_mm", "saturation_fraction")


def _run(tmp_path, *argv):
    code, out, err = cli(*argv, "--json", "--no-plots", "--out", str(tmp_path))
    assert code == 0, err
    return json.loads(out), SimLog.load(tmp_path / "log.npz")


@pytest.mark.parametrize("backend", ["builtin", "mujoco"])
def test_lockstep_circle_gives_the_in_process_figures(tmp_path, backend):
    if backend == "mujoco":
        pytest.importorskip("mujoco")
    ref, ref_log = _run(tmp_path / "in", "run", "circle", "--backend", backend)
    ros, ros_log = _run(tmp_path / "ros", "ros", "run", "circle", "--backend", backend)
    assert ros["transport"] == "ros" and ros["clock"] == "sim" and ros["backend"] == backend
    assert ros["stable"] and ref["stable"]
    assert ros["messages_lost"] == 0 and ros["commands_refused"] == 0
    assert ros["ticks"] == ref_log.control_times.size
    for k in FIGURES:
        assert ros[k] == pytest.approx(ref[k], rel=1e-9, abs=1e-9), k
    # stronger than the figures: the logs are the same, sample for sample
    for k in ARRAY_FIELDS:
        np.testing.assert_array_equal(getattr(ros_log, k), getattr(ref_log, k), err_msg=k)
    assert ros_log.info["transport"] == "ros"


def test_lockstep_with_delay_and_per_joint_commands_is_the_in_process_run(tmp_path):
    args = ("circle", "--duration", "1.5", "--delay", "0.008", "--rate", "125")
    ref, ref_log = _run(tmp_path / "in", "run", *args)
    ros, ros_log = _run(tmp_path / "ros", "ros", "run", *args, "--command-form", "joint")
    assert ros["command_form"] == "joint" and ros["messages_lost"] == 0
    assert ros["delay_s"] == 0.008
    for k in FIGURES:
        assert ros[k] == pytest.approx(ref[k], rel=1e-9, abs=1e-9), k
    np.testing.assert_array_equal(ros_log.tau, ref_log.tau)
    # the transport adds no latency beyond the scenario's own
    np.testing.assert_array_equal(ros_log.tick_latency, ref_log.tick_latency)


def test_any_registered_controller_runs_in_the_controller_node(tmp_path):
    from armdyn.control import make_controller
    from armdyn.experiments.build import build
    from armdyn.experiments.scenario import load_scenario
    from armdyn.ros.session import RosSession
    from armdyn.sim import simulate

    overrides = {"duration.total_s": 1.0}
    options = {"kp_position": 200.0, "kd": 5.0}
    b = build(load_scenario("circle", overrides))
    ref_log = simulate(b.robot, make_controller("task_pd_gravity", b.robot, options),
                       b.reference, b.settings, b.plant, q0=b.q0)
    with RosSession(tmp_path) as ros:
        ros.start_controller("circle", overrides=overrides,
                             extra=["--controller", "task_pd_gravity", "--controller-options",
                                    json.dumps(options)])
        ros.start_simulator("circle", overrides=overrides, result=tmp_path / "sim")
        assert ros.wait("sim", 120, watch=("controller",)) == 0, ros.output("sim")
    log = SimLog.load(tmp_path / "sim" / "log.npz")
    np.testing.assert_array_equal(log.tau, ref_log.tau)
    np.testing.assert_array_equal(log.q, ref_log.q)
    # and it is not the scenario's own controller
    assert not np.array_equal(log.tau, simulate(b.robot, b.controller, b.reference,
                                                b.settings, b.plant, q0=b.q0).tau)


def test_ros_run_writes_its_log_as_a_bag_too(tmp_path):
    pytest.importorskip("rosbags")
    from armdyn.records import load

    code, _, err = cli("ros", "run", "circle", "--duration", "0.3", "--no-plots",
                       "--log-format", "npz,mcap", "--out", str(tmp_path / "ros"))
    assert code == 0, err
    assert not (tmp_path / "ros" / "log.csv").exists()
    log = SimLog.load(tmp_path / "ros" / "log.npz")
    rec = load(tmp_path / "ros" / "log.mcap")
    np.testing.assert_array_equal(rec.q, log.q)
    np.testing.assert_array_equal(rec.tau, log.tau)
