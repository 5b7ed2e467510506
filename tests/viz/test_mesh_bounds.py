"""The views draw only meshes of bounded size: a huge (sparse) OBJ, a device behind a mesh name
are dropped with one line naming them, their links drawn as primitives."""

from __future__ import annotations

import copy
import dataclasses
import io
import os
from pathlib import Path

import pytest

import armdyn
from armdyn.viz import meshes
from armdyn.viz.meshes import MAX_MESH_BYTES, bounded_meshes, mesh_notice

_OBJ = "v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"

_URDF = """<robot name="two">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.01"
    iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="{arm}"/></geometry></visual></link>
  <link name="tip"><inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.01"
    iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="{tip}"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="arm"/><child link="tip"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100"
    velocity="2"/></joint>
</robot>
"""


def _robot(tmp_path: Path, arm: str, tip: str) -> armdyn.Robot:
    path = tmp_path / "two.urdf"
    path.write_text(_URDF.format(arm=arm, tip=tip))
    return armdyn.load_robot(str(path))


def _huge_obj(path: Path, size: int) -> None:
    """A valid OBJ start, then zeros up to ``size`` bytes (sparse: nothing is written)."""
    path.write_text(_OBJ)
    os.truncate(path, size)


def test_a_huge_mesh_is_not_handed_to_mujoco(tmp_path):
    mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed")
    import numpy as np

    from armdyn.viz.video import _compiled

    (tmp_path / "small.obj").write_text(_OBJ)
    _huge_obj(tmp_path / "huge.obj", 75_000_000)
    robot = _robot(tmp_path, "small.obj", "huge.obj")
    err = io.StringIO()
    m = _compiled(mujoco, robot.model, 0.0, np.zeros(3), err)
    assert m.nmesh == 1 and m.nmeshvert == 4                 # the small mesh only
    line, = err.getvalue().splitlines()
    assert "huge.obj" in line and "75.0 MB" in line and "primitives" in line
    assert "small.obj" not in line


def test_bounded_meshes_refuses_devices_sizes_and_the_total(tmp_path, monkeypatch):
    (tmp_path / "small.obj").write_text(_OBJ)
    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs here")
    os.mkfifo(tmp_path / "pipe.obj")                          # a read that never ends
    robot = _robot(tmp_path, "small.obj", "small.obj")
    meta = copy.deepcopy(robot.model.metadata)                # (the URDF reader skips it)
    meta["visual_meshes"]["tip"][0]["file"] = str(tmp_path / "pipe.obj")
    model, refused = bounded_meshes(dataclasses.replace(robot.model, metadata=meta))
    assert list(refused.values()) == ["not a regular file"]
    assert "pipe.obj (not a regular file)" in mesh_notice(refused, [])
    files = [e["file"] for es in model.metadata["visual_meshes"].values() for e in es]
    assert [Path(f).name for f in files] == ["small.obj"]

    _huge_obj(tmp_path / "edge.obj", MAX_MESH_BYTES)          # at the limit: drawn
    ok = _robot(tmp_path, "small.obj", "edge.obj")
    assert bounded_meshes(ok.model) == (ok.model, {}) and mesh_notice({}, []) is None
    monkeypatch.setattr(meshes, "MAX_TOTAL_BYTES", MAX_MESH_BYTES)   # both together: too much
    _, refused = bounded_meshes(ok.model)
    assert "edge.obj (the meshes together pass" in mesh_notice(refused, [])
