"""`armdyn ros run` and its processes: an existing master is used, Ctrl-C stops everything."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import xmlrpc.client
from pathlib import Path

import pytest

import armdyn

from armdyn.ros.session import RosSession

from _ros_helpers import cli, needs_ros

pytestmark = needs_ros

psutil = pytest.importorskip("psutil")


def test_ros_run_uses_the_master_ros_master_uri_names(tmp_path, monkeypatch):
    with RosSession(tmp_path) as ros:
        assert ros.started_master
        monkeypatch.setenv("ROS_MASTER_URI", ros.master_uri)
        code, out, err = cli("ros", "run", "circle", "--duration", "0.5", "--json",
                             "--no-save")
        assert code == 0, err
        assert json.loads(out)["stable"]
        # the run's simulator wrote the URDF to this master
        code, _, urdf = xmlrpc.client.ServerProxy(ros.master_uri).getParam(
            "/test", "/robot_description")
        assert code == 1 and urdf.lstrip().startswith("<")
        assert "<robot" in urdf and "joint1" in urdf
        assert ros.procs["master"].poll() is None, "the run left the master it found running"


def test_ctrl_c_stops_every_process_the_run_started(tmp_path):
    env = dict(os.environ)
    env.pop("ROS_MASTER_URI", None)
    src = str(Path(armdyn.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([src] + [str(Path(q).resolve()) for q in
                                                 env.get("PYTHONPATH", "").split(os.pathsep)
                                                 if q])
    p = subprocess.Popen([sys.executable, "-m", "armdyn", "ros", "run", "circle", "--clock",
                          "wall", "--duration", "30", "--no-save"], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         cwd=tmp_path)
    try:
        me = psutil.Process(p.pid)
        end = time.monotonic() + 90
        children: list = []
        while time.monotonic() < end:
            children = me.children(recursive=True)
            names = " ".join(" ".join(c.cmdline()) for c in children if c.is_running())
            if "rosmaster" in names and "sim_node" in names and "controller_node" in names:
                break
            time.sleep(0.2)
        else:
            pytest.fail("the run did not start its master and nodes in 90 s")
        time.sleep(3.0)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    assert "interrupted" in err
    time.sleep(0.5)
    alive = [c.pid for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]
    assert not alive, f"left running: {alive}"
