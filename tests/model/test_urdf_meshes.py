"""URDF meshes: recorded at import (metadata only, the dynamics unchanged) and exported to MJCF
as visual-only mesh geoms whose poses MuJoCo's kinematics confirms."""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np
import pytest

import armdyn
from armdyn.model.mjcf import mesh_plan, to_mjcf
from armdyn.model.urdf import load_urdf, model_from_urdf_string, resolve_mesh

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install 'armdyn[mujoco]')")

try:  # example-robot-data's URDFs, installed by pip with pinocchio (cmeel)
    import cmeel  # type: ignore[import-untyped]

    ROBOTS = (Path(cmeel.__file__).resolve().parent.parent / "cmeel.prefix" / "share"
              / "example-robot-data" / "robots")
except ImportError:
    ROBOTS = Path("no-example-robot-data")
UR5 = ROBOTS / "ur_description" / "urdf" / "ur5_robot.urdf"
needs_ur5 = pytest.mark.skipif(not UR5.is_file(), reason=f"example-robot-data's UR5 is not at {UR5}")


def _strip_geometry(text: str) -> str:
    """The URDF without its <visual> and <collision> elements: what the dynamics see."""
    text = re.sub(r"<visual\b.*?</visual>", "", text, flags=re.S)
    return re.sub(r"<collision\b.*?</collision>", "", text, flags=re.S)


def _mesh_frames(robot: armdyn.Robot, m: "mujoco.MjModel", d: "mujoco.MjData"
                 ) -> list[tuple[np.ndarray, np.ndarray]]:
    """(MuJoCo, armdyn) world poses of each mesh geom's file frame, after mj_kinematics."""
    model = robot.model
    plan, _ = mesh_plan(robot)
    J = robot.joint_poses(d.qpos[: robot.dof].copy())
    body_pose = {model.base_link: model.base}
    body_pose.update({name: model.base @ J[i] for i, name in enumerate(model.link_names)})
    seen: dict[str, int] = {}
    out = []
    for g in range(m.ngeom):
        if int(m.geom_type[g]) != int(mujoco.mjtGeom.mjGEOM_MESH):
            continue
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g]))
        body = model.base_link if body == "world" else body
        k = seen.get(body, 0)
        seen[body] = k + 1
        expected = body_pose[body] @ plan[body][k]["pose"]
        T_geom = np.eye(4)
        T_geom[:3, :3] = d.geom_xmat[g].reshape(3, 3)
        T_geom[:3, 3] = d.geom_xpos[g]
        mid = int(m.geom_dataid[g])
        T_mesh = np.eye(4)  # geom frame inside the mesh file's frame (MuJoCo recentres)
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, m.mesh_quat[mid])
        T_mesh[:3, :3] = mat.reshape(3, 3)
        T_mesh[:3, 3] = m.mesh_pos[mid]
        out.append((T_geom @ np.linalg.inv(T_mesh), expected))
    return out



@needs_ur5
def test_ur5_meshes_are_recorded_and_the_dynamics_unchanged() -> None:
    robot = armdyn.load_robot(UR5, tip_link="tool0")
    model = robot.model
    visual = model.metadata["visual_meshes"]
    assert set(visual) == {model.base_link, *model.link_names}
    for link in model.link_names:
        (entry,) = visual[link]
        assert entry["file"] is not None and Path(entry["file"]).is_file()
        assert entry["file"].endswith(".dae") and entry["scale"] == [1.0, 1.0, 1.0]
        assert np.array(entry["pose"]).shape == (4, 4)
    assert model.metadata["collision_meshes"]["forearm_link"][0]["file"].endswith("forearm.stl")
    # the base link "world" carries base_link's mesh through the fixed joint between them
    assert [e["urdf_link"] for e in visual[model.base_link]] == ["base_link"]

    bare = armdyn.Robot(model_from_urdf_string(_strip_geometry(UR5.read_text()),
                                                       tip_link="tool0"))
    assert bare.model.metadata["visual_meshes"] == {k: [] for k in visual}
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, qd, qdd = (rng.uniform(-2, 2, robot.dof) for _ in range(3))
        np.testing.assert_array_equal(robot.inverse_dynamics(q, qd, qdd),
                                      bare.inverse_dynamics(q, qd, qdd))
    for name in ("placement", "axis", "mass", "com", "inertia", "tool", "base", "gravity"):
        np.testing.assert_array_equal(getattr(model, name), getattr(bare.model, name))

    pin = pytest.importorskip("pinocchio", reason="pinocchio is not installed")
    pm = pin.buildModelFromUrdf(str(UR5))
    pd = pm.createData()
    q, qd, qdd = (rng.uniform(-2, 2, robot.dof) for _ in range(3))
    np.testing.assert_allclose(robot.inverse_dynamics(q, qd, qdd),
                               pin.rnea(pm, pd, q, qd, qdd), atol=1e-9)


@needs_ur5
def test_ur5_mjcf_mesh_geoms_sit_at_the_link_pose_times_the_mesh_origin() -> None:
    robot = armdyn.load_robot(UR5, tip_link="tool0")
    assert to_mjcf(robot) == to_mjcf(robot, meshes=False)
    assert "<mesh" not in to_mjcf(robot)
    xml = to_mjcf(robot, meshes=True, world="base")
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    # .dae visuals: the collision STLs stand in, one per body
    assert m.nmesh == 1 + robot.dof
    assert all("collision" in f for f in re.findall(r'file="([^"]+)"', xml))
    mesh = [g for g in range(m.ngeom) if int(m.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_MESH)]
    assert len(mesh) == m.ngeom == 1 + robot.dof                # no primitives left
    assert all(m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0 for g in mesh)
    # the meshes add no mass: MuJoCo's inverse dynamics is that of the model without them
    rng = np.random.default_rng(3)
    bare = mujoco.MjModel.from_xml_string(to_mjcf(robot, world="base"))
    np.testing.assert_array_equal(m.body_mass, bare.body_mass)
    for _ in range(4):
        d.qpos[:] = rng.uniform(-np.pi, np.pi, robot.dof)
        mujoco.mj_kinematics(m, d)
        pairs = _mesh_frames(robot, m, d)
        assert len(pairs) == 1 + robot.dof
        for got, want in pairs:
            np.testing.assert_allclose(got, want, atol=1e-9)


def _write_stl(path: Path, triangles: np.ndarray) -> None:
    """A binary STL of (k, 3, 3) triangles [mesh units]."""
    with open(path, "wb") as f:
        f.write(b"armdyn test mesh".ljust(80, b" "))
        f.write(struct.pack("<I", len(triangles)))
        for tri in triangles:
            n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            n = n / np.linalg.norm(n)
            f.write(struct.pack("<12fH", *n, *tri.ravel(), 0))


TETRA = np.array([[0.0, 0.0, 0.0], [0.06, 0.0, 0.0], [0.0, 0.04, 0.0], [0.0, 0.0, 0.09]])
FACES = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]

URDF = """<robot name="meshy">
  <link name="base"><visual><origin xyz="0 0 0.01"/><geometry>
    <mesh filename="package://meshy_pkg/meshes/tetra.stl"/></geometry></visual></link>
  <link name="l1">
    <inertial><mass value="1.2"/><origin xyz="0 0 0.1"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.01 0.02 0.1" rpy="0.3 -0.2 0.5"/><geometry>
      <mesh filename="../meshes/tetra.stl" scale="2 1 0.5"/></geometry></visual>
    <visual><geometry><mesh filename="missing.stl"/></geometry></visual></link>
  <link name="l1_cover">
    <visual><origin xyz="0 0 0.05" rpy="0 1.0 0"/><geometry>
      <mesh filename="file://{abs}"/></geometry></visual></link>
  <link name="l2">
    <inertial><mass value="0.7"/><origin xyz="0.1 0 0"/>
      <inertia ixx="0.001" iyy="0.004" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="../meshes/arm.dae"/></geometry></visual></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="cover" type="fixed"><parent link="l1"/><child link="l1_cover"/>
    <origin xyz="0 0.03 0.2" rpy="0.4 0 0"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3" rpy="0 0.2 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="tipj" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.25 0 0"/></joint>
</robot>
"""


def _self_made(tmp_path: Path) -> Path:
    pkg = tmp_path / "meshy_pkg"  # tmp_path: any folder
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "urdf").mkdir()
    stl = pkg / "meshes" / "tetra.stl"
    _write_stl(stl, TETRA[np.array(FACES)])
    (pkg / "meshes" / "arm.dae").write_text("<COLLADA/>")
    urdf = pkg / "urdf" / "meshy.urdf"
    urdf.write_text(URDF.format(abs=stl))
    return urdf


def test_self_made_stl_round_trips(tmp_path: Path) -> None:
    urdf = _self_made(tmp_path)
    stl = str(urdf.parent.parent / "meshes" / "tetra.stl")
    robot = armdyn.Robot(load_urdf(urdf, tip_link="tip"))
    visual = robot.model.metadata["visual_meshes"]
    assert [e["file"] for e in visual["base"]] == [stl]                 # package://, upward
    assert [e["file"] for e in visual["l1"]] == [stl, None, stl]       # relative, missing, file://
    assert [e["urdf_link"] for e in visual["l1"]] == ["l1", "l1", "l1_cover"]
    assert visual["l1"][0]["scale"] == [2.0, 1.0, 0.5]
    # the fixed link's mesh, expressed in l1's frame: the joint origin times the visual origin
    from armdyn.model.transforms import xyz_rpy

    np.testing.assert_allclose(visual["l1"][2]["pose"],
                               xyz_rpy([0, 0.03, 0.2], [0.4, 0, 0]) @ xyz_rpy([0, 0, 0.05],
                                                                               [0, 1.0, 0]),
                               atol=1e-15)
    plan, unused = mesh_plan(robot)
    assert len(plan["l1"]) == 2 and plan["l2"] == []      # the .dae has no STL stand-in
    assert sorted(unused) == ["../meshes/arm.dae", "missing.stl"]

    xml = to_mjcf(robot, meshes=True, world="base")
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    types = [int(t) for t in m.geom_type]
    l2 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "l2")
    assert any(m.geom_bodyid[g] == l2 and types[g] == int(mujoco.mjtGeom.mjGEOM_CAPSULE)
               for g in range(m.ngeom))                     # primitives where no mesh is usable
    rng = np.random.default_rng(11)
    for _ in range(3):
        d.qpos[:] = rng.uniform(-3, 3, 2)
        mujoco.mj_kinematics(m, d)
        pairs = _mesh_frames(robot, m, d)
        assert len(pairs) == 3
        for got, want in pairs:
            np.testing.assert_allclose(got, want, atol=1e-9)
        # and every vertex MuJoCo draws is a vertex of the file, scaled and placed by armdyn
        plan_all = [(b, e) for b in ("base", "l1") for e in plan[b]]
        mesh_geoms = [g for g in range(m.ngeom) if types[g] == int(mujoco.mjtGeom.mjGEOM_MESH)]
        for g, ((got, want), (_, entry)) in zip(mesh_geoms, zip(pairs, plan_all)):
            mid = int(m.geom_dataid[g])
            v = m.mesh_vert[m.mesh_vertadr[mid]: m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
            world = v.astype(float) @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
            ref = (TETRA * entry["scale"]) @ want[:3, :3].T + want[:3, 3]
            dist = np.linalg.norm(world[:, None, :] - ref[None, :, :], axis=-1)
            assert dist.min(axis=1).max() < 1e-6 and dist.min(axis=0).max() < 1e-6


def test_meshes_need_a_file_to_resolve_against(tmp_path: Path) -> None:
    urdf = _self_made(tmp_path)
    # from a string: relative and package:// names are not looked for (nothing is guessed)
    model = model_from_urdf_string(urdf.read_text(), tip_link="tip")
    assert [e["file"] for e in model.metadata["visual_meshes"]["l1"]][:2] == [None, None]
    assert model.metadata["visual_meshes"]["base"][0]["file"] is None
    assert resolve_mesh("package://", urdf.parent) is None
    assert resolve_mesh("package://meshy_pkg/meshes/tetra.stl", None) is None
    # a MuJoCo model still compiles with every mesh missing: primitives instead
    robot = armdyn.Robot(model_from_urdf_string(URDF.format(abs=tmp_path / "nope.stl"),
                                                tip_link="tip"))
    m = mujoco.MjModel.from_xml_string(to_mjcf(robot, meshes=True))
    assert m.nmesh == 0


def test_ros_package_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    urdf = _self_made(tmp_path / "ros")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    moved = elsewhere / "meshy.urdf"
    moved.write_text(urdf.read_text())
    assert load_urdf(moved, tip_link="tip").metadata["visual_meshes"]["base"][0]["file"] is None
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"{tmp_path / 'nothing'}:{tmp_path / 'ros'}")
    found = load_urdf(moved, tip_link="tip").metadata["visual_meshes"]["base"][0]["file"]
    assert found == str(tmp_path / "ros" / "meshy_pkg" / "meshes" / "tetra.stl")
