"""The YAML front end: the bundled ITECH file and broken files (each a named ModelError)."""

from __future__ import annotations

import copy
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import assert_close  # noqa: E402

import armdyn
from armdyn.errors import ModelError
from armdyn.model.description import load_yaml, model_from_dict
from armdyn.model.loader import bundled_robot_path

ITECH = bundled_robot_path("itech")


def _itech_data() -> dict:
    return yaml.safe_load(ITECH.read_text(encoding="utf-8"))


def test_itech_file_holds_the_thesis_data() -> None:
    m = load_yaml(ITECH)
    assert m.dof == 6 and m.name == "itech"
    assert m.joint_names == tuple(f"joint{i}" for i in range(1, 7))
    assert_close(m.mass, [1.7621, 1.3727, 1.2878, 1.2701, 1.2878, 0.5465], "masses")
    assert_close(m.gravity, [9.81, 0.0, 0.0], "gravity: x_0 points down")
    assert_close(m.effort_limit, [71.3, 71.3, 34.8, 34.8, 34.8, 34.8], "Table 1.1 torques")
    r = 2 * math.pi / 3
    assert_close(m.upper, [math.pi, r, r, math.pi, r, math.pi], "position ranges")
    assert_close(m.lower, -m.upper, "symmetric ranges")
    assert_close(m.gear_ratio, np.full(6, 140.0), "harmonic drives 1:140")
    np.testing.assert_array_equal(m.armature, 0.0)
    np.testing.assert_array_equal(m.joint_types, 0)
    # CoM and inertia given in DH frame i: recover them through the link offset
    com_mm = np.array([[0, 12.20, 0.30], [0.37, -2.26, 84.80], [-0.40, 8.97, -2.26],
                       [0.35, 3.40, 83.38], [0.40, 8.97, 2.26], [-154.06, 0, -7.36]])
    for i in range(6):
        O = m.link_offset[i]
        c_link = O[:3, :3].T @ (m.com[i] - O[:3, 3])
        assert_close(c_link, com_mm[i] * 1e-3, f"CoM of link {i + 1}", rtol=1e-12)
    I1 = m.link_offset[0][:3, :3].T @ m.inertia[0] @ m.link_offset[0][:3, :3]
    assert I1[1, 2] == pytest.approx(4861e-9) and I1[2, 1] == pytest.approx(4861e-9)
    I6 = m.link_offset[5][:3, :3].T @ m.inertia[5] @ m.link_offset[5][:3, :3]
    assert_close(np.diag(I6), [810649e-9, 2392078e-9, 2015807e-9], "I_6 (printed as I_5)")
    text = ITECH.read_text(encoding="utf-8")
    assert "4861" in text and "-48461" in text and "I_6" in text  # typo decisions recorded


def test_itech_dh_table() -> None:
    data = _itech_data()
    a = [j["a"] for j in data["joints"]]
    d = [j["d"] for j in data["joints"]]
    assert a == [0.0, 0.0, 0.0, 0.0, 0.0, 0.21718]
    assert d == [0.16496, 0.0, 0.219, 0.0, 0.213, 0.0]
    assert [j["alpha"] for j in data["joints"]] == ["-pi/2", "pi/2", "-pi/2", "pi/2", "-pi/2", 0.0]
    assert [j["theta"] for j in data["joints"]] == [0.0, "pi/2", 0.0, 0.0, 0.0, "-pi/2"]


def test_itech_zero_pose_hangs_along_x0() -> None:
    """By hand from Table 2.1 at q = 0: A1 lifts by d1 along z_0 and turns z_1 = y_0; A2
    (θ = π/2) turns z_2 = x_0; d3 = 0.219 and d5 = 0.213 then run along x_0, and A6
    (θ = −π/2, a6 = 0.21718) ends along x_0 too: p = (0.219 + 0.213 + 0.21718, 0, 0.16496),
    with x_6 = x_0, y_6 = −z_0, z_6 = y_0."""
    robot = armdyn.load_robot("itech")
    T = robot.forward_kinematics(np.zeros(6))
    assert_close(T[:3, 3], [0.64918, 0.0, 0.16496], "end position at q = 0", rtol=1e-12)
    assert_close(T[:3, :3], [[1, 0, 0], [0, 0, 1], [0, -1, 0]], "end rotation at q = 0",
                 rtol=1e-12)
    # gravity pulls along +x_0, along the hanging arm: only the small CoM offsets give torque;
    # swinging the arm out by 1 rad at joint 2 loads that joint heavily
    assert np.abs(robot.gravity_torques(np.zeros(6))).max() < 0.05
    assert abs(robot.gravity_torques([0, 1.0, 0, 0, 0, 0])[1]) > 5.0


def _write(tmp_path: Path, data: object, name: str = "broken.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False) if not isinstance(data, str) else data)
    return p


def _set(path: tuple, value):
    def mutate(data: dict) -> None:
        node = data
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    return mutate


def _delete(path: tuple):
    def mutate(data: dict) -> None:
        node = data
        for k in path[:-1]:
            node = node[k]
        del node[path[-1]]
    return mutate


J2 = ("joints", 1)
BAD = {
    # case: (mutation, words the message must contain besides the file name)
    "negative mass": (_set(J2 + ("link", "mass"), -1.0), ["joint2", "mass"]),
    "not positive definite": (_set(J2 + ("link", "inertia"), [-0.01, 0.02, 0.02, 0, 0, 0]),
                              ["joint2", "inertia", "positive"]),
    "triangle inequality": (_set(J2 + ("link", "inertia"), [0.01, 0.01, 0.05, 0, 0, 0]),
                            ["joint2", "inertia", "triangle"]),
    "nan mass": (_set(J2 + ("link", "mass"), float("nan")), ["joint2", "mass"]),
    "nan com": (_set(J2 + ("link", "com"), [0.0, float("nan"), 0.0]), ["joint2", "com"]),
    "wrong type mass": (_set(J2 + ("link", "mass"), "heavy"), ["joint2", "mass"]),
    "wrong type com": (_set(J2 + ("link", "com"), 3.0), ["joint2", "com"]),
    "wrong length inertia": (_set(J2 + ("link", "inertia"), [1, 2, 3]), ["joint2", "inertia"]),
    "missing a": (_delete(J2 + ("a",)), ["joint2", "'a'"]),
    "missing mass": (_delete(J2 + ("link", "mass")), ["joint2", "mass"]),
    "unknown joint field": (_set(J2 + ("mas",), 1.0), ["joint2", "mas"]),
    "unknown link field": (_set(J2 + ("link", "masss"), 1.0), ["joint2", "masss"]),
    "unknown top field": (_set(("gravty",), [0, 0, -9.81]), ["gravty"]),
    "unknown convention": (_set(("convention",), "craig_dh"), ["convention", "craig_dh"]),
    "bad joint type": (_set(J2 + ("type",), "ball"), ["joint2", "type"]),
    "code in angle": (_set(J2 + ("alpha",), "__import__('os').getcwd()"), ["joint2", "alpha"]),
    "name in angle": (_set(J2 + ("theta",), "pie/2"), ["joint2", "theta"]),
    "bad limits": (_set(J2 + ("limits", "position"), [1.0, -1.0]), ["joint2", "limits"]),
    "negative velocity limit": (_set(J2 + ("limits", "velocity"), -2.0), ["joint2", "velocity"]),
    "negative friction": (_set(J2 + ("friction",), {"viscous": -1.0}), ["joint2", "viscous"]),
    "bad gravity": (_set(("gravity",), [0.0, 9.81]), ["gravity"]),
    "no joints": (_set(("joints",), []), ["joints"]),
    "duplicate joint name": (_set(("joints", 2, "name"), "joint2"), ["joint2", "unique"]),
    "bool as number": (_set(J2 + ("d",), True), ["joint2", "d"]),
    "zero effort limit": (_set(J2 + ("limits", "effort"), 0.0), ["joint2", "effort"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_broken_file_gets_one_error_naming_file_joint_and_field(tmp_path: Path, case: str) -> None:
    mutate, words = BAD[case]
    data = copy.deepcopy(_itech_data())
    mutate(data)
    path = _write(tmp_path, data)
    with pytest.raises(ModelError) as info:
        load_yaml(path)
    msg = str(info.value)
    assert str(path) in msg, msg
    for w in words:
        assert w in msg, f"{case}: {w!r} not in {msg!r}"
    assert isinstance(info.value, ValueError)


def test_not_yaml_and_missing_file(tmp_path: Path) -> None:
    p = _write(tmp_path, "joints: [ {a: 1\n", "garbled.yaml")
    with pytest.raises(ModelError, match="garbled.yaml.*YAML"):
        load_yaml(p)
    with pytest.raises(ModelError, match="nope.yaml"):
        load_yaml(tmp_path / "nope.yaml")
    with pytest.raises(ModelError, match="mapping"):
        load_yaml(_write(tmp_path, "- 1\n- 2\n", "list.yaml"))


@pytest.mark.parametrize("text,value", [("-pi/2", -math.pi / 2), ("2*pi/3", 2 * math.pi / 3),
                                        ("pi", math.pi), ("0.5", 0.5), ("-(pi/4)", -math.pi / 4)])
def test_angle_strings(text: str, value: float) -> None:
    data = _itech_data()
    data["joints"][2]["theta"] = text
    m = model_from_dict(data, "mem.yaml")
    ref = model_from_dict(dict(_itech_data(), joints=[
        dict(j, theta=value) if k == 2 else j for k, j in enumerate(_itech_data()["joints"])]))
    assert_close(m.placement, ref.placement, f"angle {text}", rtol=1e-15)


def test_massless_link_is_valid(tmp_path: Path) -> None:
    data = _itech_data()
    data["joints"][3]["link"] = {"mass": 0.0, "com": [0, 0, 0], "inertia": [0, 0, 0, 0, 0, 0]}
    del data["joints"][4]["link"]
    m = load_yaml(_write(tmp_path, data, "light.yaml"))
    assert m.mass[3] == 0.0 and m.mass[4] == 0.0
    robot = armdyn.Robot(m)
    assert np.isfinite(robot.inverse_dynamics(np.ones(6), np.ones(6), np.ones(6))).all()


def test_optional_base_tool_friction_motor(tmp_path: Path) -> None:
    data = _itech_data()
    data["tool"] = {"xyz": [0.0, 0.0, 0.1], "rpy": [0.0, 0.0, 0.0]}
    data["joints"][0]["friction"] = {"viscous": 0.5, "coulomb": 0.2}
    data["joints"][0]["motor"] = {"gear_ratio": 100.0, "rotor_inertia": 1e-5}
    m = load_yaml(_write(tmp_path, data, "tooled.yaml"))
    assert m.viscous[0] == 0.5 and m.coulomb[0] == 0.2
    assert m.armature[0] == pytest.approx(100.0**2 * 1e-5)
    T0 = armdyn.load_robot("itech").forward_kinematics(np.zeros(6))
    T1 = armdyn.Robot(m).forward_kinematics(np.zeros(6))
    assert_close(T1[:3, 3], T0[:3, 3] + 0.1 * T0[:3, 2], "tool along z_6")
