"""Exports carry armdyn's gravity and names: Pinocchio and MuJoCo load each export with THEIR
default gravity (9.81 m/s² along their world's −z) and get armdyn's g(q) and RNEA (issue 9.5).

Cases: ITECH (gravity +x0: the export must turn the base), the bundled UR5 and Panda, URDF
round trips of public arms (names kept), and random chains with random gravity directions and
random base poses (armdyn.model.random)."""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_urdf import PUBLIC_ARMS, pin_configuration, robots_dir  # noqa: E402

import armdyn  # noqa: E402
from armdyn.errors import ModelError  # noqa: E402
from armdyn.model.mjcf import mujoco_model, to_mjcf  # noqa: E402
from armdyn.model.model import Model  # noqa: E402
from armdyn.model.random import random_dh_model  # noqa: E402
from armdyn.model.urdf import load_urdf  # noqa: E402
from armdyn.model.urdf_export import save_urdf, to_urdf  # noqa: E402

RTOL = 1e-9
URDF_ARMS = ["ur5", "panda", "so101", "kinova"]
CASES = ["itech", "ur5", "panda", *[f"urdf_{a}" for a in URDF_ARMS],
         *[f"random{k}" for k in range(6)]]


def case_robot(case: str) -> armdyn.Robot:
    if case.startswith("urdf_"):
        rel, base, tip = PUBLIC_ARMS[case[5:]]
        path = robots_dir() / rel
        if not path.exists():
            pytest.skip(f"{rel} not shipped by this example-robot-data")
        return armdyn.load_robot(path, base_link=base, tip_link=tip)
    if case.startswith("random"):
        k = int(case[6:])
        rng = np.random.default_rng(40 + k)
        model = random_dh_model(rng, 2 + k, "modified_dh" if k % 2 else "standard_dh",
                                prismatic=0.3 if k >= 3 else 0.0)
        return armdyn.Robot(model.with_changes(viscous=np.zeros(model.dof),
                                               coulomb=np.zeros(model.dof)))
    return armdyn.load_robot(case)


def assert_close(a: np.ndarray, b: np.ndarray, what: str) -> None:
    scale = max(1.0, float(np.abs(b).max()))
    np.testing.assert_allclose(a, b, rtol=RTOL, atol=RTOL * scale, err_msg=what)


def states(model: Model, seed: int, count: int = 4):
    """States with q strictly inside the limits (no limit constraint forces in MuJoCo)."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    hi = np.where(np.isfinite(model.upper), model.upper, np.pi)
    lo = np.where(model.joint_types == 1, np.maximum(lo, -0.2), lo)
    hi = np.where(model.joint_types == 1, np.minimum(hi, 0.2), hi)
    for _ in range(count):
        q = lo + (hi - lo) * rng.uniform(0.1, 0.9, model.dof)
        qd, qdd = rng.uniform(-2.0, 2.0, (2, model.dof))
        yield q, qd, qdd


def _mj_inverse(mm: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray,
                qacc: np.ndarray) -> np.ndarray:
    d = mujoco.MjData(mm)
    d.qpos[:], d.qvel[:], d.qacc[:] = qpos, qvel, qacc
    mujoco.mj_inverse(mm, d)
    return d.qfrc_inverse.copy()


@pytest.mark.parametrize("case", CASES)
def test_pinocchio_reads_the_urdf_export_with_its_default_gravity(case: str,
                                                                  tmp_path: Path) -> None:
    robot = case_robot(case)
    m = robot.model
    path = save_urdf(robot, tmp_path / f"{case}.urdf")       # a Robot is accepted
    pm = pin.buildModelFromUrdf(str(path))
    np.testing.assert_allclose(pm.gravity.linear, [0.0, 0.0, -9.81], rtol=1e-12)  # Pinocchio's default
    assert [pm.names[j] for j in range(1, pm.njoints)] == list(m.joint_names)
    pd = pm.createData()
    for q, qd, qdd in states(m, seed=len(case)):
        qp = pin_configuration(pm, list(m.joint_names), q)
        assert_close(robot.gravity_torques(q), pin.computeGeneralizedGravity(pm, pd, qp),
                     f"{case}: g(q)")
        assert_close(robot.inverse_dynamics(q, qd, qdd, armature=False),
                     pin.rnea(pm, pd, qp, qd, qdd), f"{case}: RNEA")


@pytest.mark.parametrize("case", CASES)
def test_mujoco_reads_both_exports_with_its_default_gravity(case: str) -> None:
    robot = case_robot(case)
    m = robot.model
    if np.any(m.viscous) or np.any(m.coulomb):
        m = m.with_changes(viscous=np.zeros(m.dof), coulomb=np.zeros(m.dof))
        robot = armdyn.Robot(m)
    from_urdf = mujoco.MjModel.from_xml_string(to_urdf(robot, geometry=False))
    from_mjcf = mujoco.MjModel.from_xml_string(to_mjcf(robot, geometry=False))
    default_gravity = mujoco.MjModel.from_xml_string("<mujoco/>").opt.gravity
    for mm in (from_urdf, from_mjcf):
        np.testing.assert_array_equal(mm.opt.gravity, default_gravity)
        assert [mm.joint(i).name for i in range(mm.njnt)] == list(m.joint_names)
    for q, qd, qdd in states(m, seed=2 * len(case)):
        assert_close(_mj_inverse(from_urdf, q, np.zeros(m.dof), np.zeros(m.dof)),
                     robot.gravity_torques(q), f"{case}: URDF in MuJoCo, g(q)")
        assert_close(_mj_inverse(from_urdf, q, qd, qdd),
                     robot.inverse_dynamics(q, qd, qdd, armature=False),
                     f"{case}: URDF in MuJoCo, RNEA")
        assert_close(_mj_inverse(from_mjcf, q, np.zeros(m.dof), np.zeros(m.dof)),
                     robot.gravity_torques(q), f"{case}: MJCF, g(q)")
        assert_close(_mj_inverse(from_mjcf, q, qd, qdd), robot.inverse_dynamics(q, qd, qdd),
                     f"{case}: MJCF, RNEA")


def test_itech_export_turns_the_base_so_that_x0_points_down() -> None:
    itech = armdyn.load_robot("itech")
    root = ET.fromstring(to_urdf(itech))
    joint = root.find("joint[@name='base_link_joint']")
    assert joint.find("parent").get("link") == "world"
    assert joint.find("child").get("link") == "base_link"
    rpy = [float(v) for v in joint.find("origin").get("rpy").split()]
    R = pin.rpy.rpyToMatrix(*rpy)
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 0.0, -1.0], atol=1e-15)
    # the 8.4 N·m of issue 9.5: without the turn, Pinocchio's −z gravity gives other torques
    q = np.array([0.3, 0.5, -0.2, 0.8, 0.4, 0.1])
    pm = pin.buildModelFromXML(to_urdf(itech))
    unturned = itech.model.with_changes(gravity=[0.0, 0.0, -9.81])
    assert np.abs(armdyn.Robot(unturned).gravity_torques(q)
                  - pin.computeGeneralizedGravity(pm, pm.createData(), q)).max() > 1.0


@pytest.mark.parametrize("arm", URDF_ARMS)
def test_urdf_round_trip_keeps_the_names(arm: str, tmp_path: Path) -> None:
    robot = case_robot(f"urdf_{arm}")
    m = robot.model
    text = to_urdf(robot)
    root = ET.fromstring(text)
    links = [link.get("name") for link in root.findall("link")]
    assert m.base_link in links and m.tip_link in links
    assert set(m.link_names) <= set(links)
    assert "tool" not in links or m.tip_link == "tool"
    back = load_urdf(save_urdf(m, tmp_path / "back.urdf"), base_link=m.base_link,
                     tip_link=m.tip_link)
    assert (back.base_link, back.tip_link) == (m.base_link, m.tip_link)
    assert back.joint_names == m.joint_names and back.link_names == m.link_names
    np.testing.assert_allclose(back.gravity, m.gravity, atol=1e-12)
    q = np.linspace(-0.5, 0.5, m.dof)
    assert_close(armdyn.Robot(back).gravity_torques(q), robot.gravity_torques(q), "g(q) back")
    mm = mujoco_model(robot, geometry=False)             # a Robot is accepted here too
    bodies = [mm.body(i).name for i in range(mm.nbody)]
    assert [b for b in bodies if b != "world"][:m.dof + 1] == \
        [b for b in [m.base_link, *m.link_names] if b != "world"]
    sites = [mm.site(i).name for i in range(mm.nsite)]
    assert sites == [m.tip_link, "end_effector"]


def test_dh_robots_get_sensible_names() -> None:
    itech = armdyn.load_robot("itech").model
    root = ET.fromstring(to_urdf(itech, geometry=False))
    assert [link.get("name") for link in root.findall("link")] == \
        ["world", "base_link", "link1", "link2", "link3", "link4", "link5", "link6", "tool"]
    ur5 = armdyn.load_robot("ur5").model
    root = ET.fromstring(to_urdf(ur5, geometry=False))
    names = [link.get("name") for link in root.findall("link")]
    assert names[0] == "base" and names[-1] == "tool0"    # as in ur_description


def test_exports_refuse_other_objects() -> None:
    with pytest.raises(ModelError, match="expected an armdyn Robot or Model, got str"):
        to_urdf("itech")
    with pytest.raises(ModelError, match="expected an armdyn Robot or Model"):
        to_mjcf(None)
