"""URDF export: Pinocchio's URDF parser reads the exported file to the same dynamics, and
armdyn's importer reads it back to the same model (ITECH arm and random DH chains)."""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from chains import random_dh_model  # noqa: E402
from test_urdf import assert_close, pin_configuration  # noqa: E402

import armdyn  # noqa: E402
from armdyn.model.model import Model  # noqa: E402
from armdyn.model.urdf import load_urdf, model_from_urdf_string  # noqa: E402
from armdyn.model.urdf_export import save_urdf, to_urdf  # noqa: E402
from armdyn.robot import Robot  # noqa: E402

CASES = ["itech", "std3", "std6_prismatic", "mod7", "mod5_prismatic", "std12"]


def case_model(case: str) -> Model:
    if case == "itech":
        return armdyn.load_robot("itech").model
    rng = np.random.default_rng(CASES.index(case))
    n = int("".join(c for c in case if c.isdigit()))
    convention = "standard_dh" if case.startswith("std") else "modified_dh"
    return random_dh_model(rng, n, convention, prismatic=0.4 if "prismatic" in case else 0.0)


def random_state(model: Model, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, model.dof))
    q = np.where(model.joint_types == 1, 0.1 * q, q)
    return q, qd, qdd


@pytest.mark.parametrize("case", CASES)
def test_pinocchio_reads_the_export(case: str) -> None:
    model = case_model(case)
    text = to_urdf(model)
    pm = pin.buildModelFromXML(text)
    assert pm.nv == model.dof
    assert [pm.names[j] for j in range(1, pm.njoints)] == list(model.joint_names)
    # Pinocchio's default gravity, 9.81 m/s² along its world's −z: the export turned the base
    np.testing.assert_allclose(pm.gravity.linear, [0.0, 0.0, -9.81], rtol=1e-12)
    pd = pm.createData()
    fid, bid = pm.getFrameId(model.tip_link), pm.getFrameId(model.base_link)
    robot = Robot(model)
    rng = np.random.default_rng(3)
    for _ in range(4):
        q, qd, qdd = random_state(model, rng)
        qp = pin_configuration(pm, list(model.joint_names), q)
        pin.framesForwardKinematics(pm, pd, qp)
        base = pd.oMf[bid].homogeneous
        assert_close(np.linalg.solve(base, pd.oMf[fid].homogeneous),
                     robot.forward_kinematics(q), "FK in the base frame")
        J = pin.computeFrameJacobian(pm, pd, qp, fid, pin.LOCAL_WORLD_ALIGNED)
        R6 = np.kron(np.eye(2), base[:3, :3])
        assert_close(R6 @ robot.jacobian(q), J, "jacobian")
        # URDF has no armature: compare without it
        assert_close(robot.inverse_dynamics(q, qd, qdd, armature=False),
                     pin.rnea(pm, pd, qp, qd, qdd), "rnea")
        B = pin.crba(pm, pd, qp)
        assert_close(robot.mass_matrix(q, armature=False), np.triu(B) + np.triu(B, 1).T, "crba")
    # limits and friction as Pinocchio reads them
    finite = np.isfinite(model.effort_limit)
    np.testing.assert_allclose(pm.effortLimit[finite], model.effort_limit[finite])
    np.testing.assert_allclose(pm.damping, model.viscous)
    np.testing.assert_allclose(pm.friction, model.coulomb)


@pytest.mark.parametrize("case", CASES)
def test_round_trip(case: str, tmp_path: Path) -> None:
    model = case_model(case)
    path = save_urdf(model, tmp_path / f"{case}.urdf")
    back = load_urdf(path, base_link="base_link")
    assert back.joint_names == model.joint_names and back.link_names == model.link_names
    assert back.metadata["tip_link"] == "tool" and back.tip_link == model.tip_link
    # the base sits under a world whose −z is the model's gravity direction
    np.testing.assert_allclose(back.base[:3, :3] @ model.gravity, [0.0, 0.0, -9.81],
                               atol=1e-12)
    for field in ("joint_types", "lower", "upper", "velocity_limit", "effort_limit",
                  "viscous", "coulomb", "mass"):
        np.testing.assert_array_equal(getattr(back, field), getattr(model, field), field)
    # the gravity direction comes back (9.81 m/s²); armature does not (URDF has none)
    np.testing.assert_allclose(back.gravity, model.gravity, atol=1e-12)
    ours, theirs = Robot(model), Robot(back)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, qd, qdd = random_state(model, rng)
        assert_close(theirs.forward_kinematics(q), ours.forward_kinematics(q), "FK")
        assert_close(theirs.jacobian(q), ours.jacobian(q), "jacobian")
        assert_close(theirs.inverse_dynamics(q, qd, qdd),
                     ours.inverse_dynamics(q, qd, qdd, armature=False), "RNEA")
        assert_close(theirs.mass_matrix(q), ours.mass_matrix(q, armature=False), "mass matrix")


def test_export_layout_and_geometry() -> None:
    model = armdyn.load_robot("itech").model
    root = ET.fromstring(to_urdf(model))
    links = [link.get("name") for link in root.findall("link")]
    # ITECH's x0 points down: a world link holds the base turned
    assert links == ["world", "base_link", *model.link_names, "tool"]
    types = [j.get("type") for j in root.findall("joint")]
    assert types == ["fixed"] + ["revolute"] * 6 + ["fixed"]
    for link in root.findall("link")[1:-1]:
        assert link.find("visual/geometry/sphere") is not None
    # the arm's 0.16 + 0.219 + 0.213 + 0.217 m of links are drawn as cylinders
    lengths = [float(c.get("length")) for c in root.iter("cylinder")]
    assert sum(lengths) == pytest.approx(0.16496 + 0.219 + 0.213 + 0.21718)
    bare = ET.fromstring(to_urdf(model, geometry=False))
    assert not list(bare.iter("visual"))


def test_continuous_and_massless_and_world_link() -> None:
    model = random_dh_model(np.random.default_rng(11), 4)
    model = model.with_changes(lower=np.full(4, -np.inf), upper=np.full(4, np.inf),
                               effort_limit=np.full(4, np.inf),
                               velocity_limit=np.full(4, np.inf),
                               mass=np.array([0.0, 1.0, 1.0, 1.0]),
                               inertia=np.concatenate([np.zeros((1, 3, 3)), model.inertia[1:]]))
    text = to_urdf(model)
    root = ET.fromstring(text)
    joints = {j.get("name"): j for j in root.findall("joint")}
    assert joints["j1"].get("type") == "continuous" and joints["j1"].find("limit") is None
    assert root.find("link[@name='link1']/inertial") is None
    assert joints["base_link_joint"].find("parent").get("link") == "world"
    default = model_from_urdf_string(text)  # root link "world" is the base frame then
    assert default.metadata["base_link"] == "world"
    np.testing.assert_allclose(default.gravity, [0.0, 0.0, -9.81])
    B = model_from_urdf_string(text, base_link="base_link").base
    np.testing.assert_allclose(default.placement[0], B @ model.placement[0], atol=1e-12)
    np.testing.assert_allclose(B[:3, :3] @ model.gravity, [0.0, 0.0, -9.81], atol=1e-12)
    back = model_from_urdf_string(text, base_link="base_link")
    np.testing.assert_array_equal(back.effort_limit, model.effort_limit)
    assert back.mass[0] == 0.0


def test_names_are_made_unique() -> None:
    model = random_dh_model(np.random.default_rng(2), 3)
    model = model.with_changes(link_names=("base_link", "tool", "tool"))
    root = ET.fromstring(to_urdf(model, geometry=False))
    names = [link.get("name") for link in root.findall("link")]
    assert len(set(names)) == len(names)
    assert load_urdf(to_urdf(model), base_link="base_link").dof == 3


def test_mujoco_reads_the_exported_urdf() -> None:
    mujoco = pytest.importorskip("mujoco")
    model = armdyn.load_robot("itech").model
    mm = mujoco.MjModel.from_xml_string(to_urdf(model))
    assert mm.nq == model.dof and mm.ngeom > 0  # visuals kept (<mujoco> discardvisual)
    np.testing.assert_allclose(mm.body_mass[1:], model.mass)
