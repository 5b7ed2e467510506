"""`roslaunch armdyn circle.launch` from a ROS installation, with ROS_PACKAGE_PATH set."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

import armdyn
from armdyn.ros import package_path
from armdyn.ros.wire import free_port
from armdyn.sim.log import SimLog

from _ros_helpers import needs_ros

pytestmark = needs_ros

SRC = Path(armdyn.__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("roslaunch") is None, reason="roslaunch is not installed "
                    "(scripts/install_ros.sh installs python3-roslaunch)")
def test_roslaunch_runs_a_bundled_scenario(tmp_path):
    port = free_port()
    env = dict(os.environ, ROS_IP="127.0.0.1", ROS_HOSTNAME="127.0.0.1",
               ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_HOME=str(tmp_path / "home"),
               ROS_PACKAGE_PATH=str(package_path().parent),
               PYTHONPATH=os.pathsep.join([str(SRC)] + [p for p in
                                           os.environ.get("PYTHONPATH", "").split(os.pathsep)
                                           if p]))
    result = tmp_path / "result"
    proc = subprocess.run(
        ["roslaunch", "-p", str(port), "armdyn", "circle.launch", f"result:={result}",
         'overrides:={"duration.total_s": 1.0}', "command_form:=joint"],
        env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=240,
        start_new_session=True)
    # roslaunch exits 0 even when a node fails: the result file is what tells
    assert (result / "result.json").is_file(), proc.stdout[-2000:] + proc.stderr[-2000:]
    log = SimLog.load(result / "log.npz")
    assert log.stable and abs(log.duration - 1.0) < 1e-9
    assert log.control_times.size == 250
