"""The documented Python API: loading, names, and input errors that name the argument."""

from __future__ import annotations

import numpy as np
import pytest

import armdyn
from armdyn import errors


@pytest.fixture(scope="module")
def robot() -> armdyn.Robot:
    return armdyn.load_robot("itech")


def test_load_robot_itech(robot: armdyn.Robot) -> None:
    assert isinstance(robot, armdyn.Robot)
    assert robot.dof == 6
    assert robot.joint_names == [f"joint{i}" for i in range(1, 7)]
    assert "itech" in armdyn.bundled_robots()
    assert robot.forward_kinematics(np.zeros(6)).shape == (4, 4)
    assert robot.jacobian(np.zeros(6)).shape == (6, 6)
    assert robot.jacobian_dot_qdot(np.zeros(6), np.ones(6)).shape == (6,)
    assert robot.inverse_dynamics(np.zeros(6), np.zeros(6), np.zeros(6)).shape == (6,)
    assert robot.mass_matrix(np.zeros(6)).shape == (6, 6)
    assert robot.coriolis_matrix(np.zeros(6), np.ones(6)).shape == (6, 6)
    assert robot.gravity_torques(np.zeros(6)).shape == (6,)
    assert robot.forward_dynamics(np.zeros(6), np.zeros(6), np.zeros(6)).shape == (6,)


def test_load_robot_from_a_yaml_path_equals_the_bundled_name(tmp_path) -> None:
    from armdyn.model.loader import bundled_robot_path

    p = tmp_path / "copy.yaml"
    p.write_text(bundled_robot_path("itech").read_text(encoding="utf-8"))
    a, b = armdyn.load_robot(p), armdyn.load_robot("itech")
    q = np.linspace(-1, 1, 6)
    np.testing.assert_array_equal(a.forward_kinematics(q), b.forward_kinematics(q))


def test_lists_are_accepted(robot: armdyn.Robot) -> None:
    np.testing.assert_array_equal(robot.forward_kinematics([0.0] * 6),
                                  robot.forward_kinematics(np.zeros(6)))


CALLS = {
    "forward_kinematics": (lambda r, q, qd, x: r.forward_kinematics(q), "q"),
    "jacobian": (lambda r, q, qd, x: r.jacobian(q), "q"),
    "jacobian_dot_qdot(q)": (lambda r, q, qd, x: r.jacobian_dot_qdot(q, qd), "q"),
    "mass_matrix": (lambda r, q, qd, x: r.mass_matrix(q), "q"),
    "gravity_torques": (lambda r, q, qd, x: r.gravity_torques(q), "q"),
    "inverse_dynamics(q)": (lambda r, q, qd, x: r.inverse_dynamics(q, qd, x), "q"),
}


@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros(7), np.zeros((2, 5)),
                                 np.array([0, 0, np.nan, 0, 0, 0]),
                                 np.array([0, 0, np.inf, 0, 0, 0]), "abc"],
                         ids=["short", "long", "batch-short", "nan", "inf", "string"])
@pytest.mark.parametrize("call", sorted(CALLS))
def test_bad_q_raises_value_error_naming_q(robot: armdyn.Robot, call: str, bad) -> None:
    f, _ = CALLS[call]
    with pytest.raises(ValueError, match=r"^q\b"):
        f(robot, bad, np.zeros(6), np.zeros(6))


@pytest.mark.parametrize("bad", [np.zeros(5), np.array([np.nan] * 6)], ids=["short", "nan"])
def test_each_argument_is_named(robot: armdyn.Robot, bad) -> None:
    z = np.zeros(6)
    cases = [
        (lambda: robot.jacobian_dot_qdot(z, bad), "qd"),
        (lambda: robot.inverse_dynamics(z, bad, z), "qd"),
        (lambda: robot.inverse_dynamics(z, z, bad), "qdd"),
        (lambda: robot.coriolis_matrix(z, bad), "qd"),
        (lambda: robot.nonlinear_effects(z, bad), "qd"),
        (lambda: robot.forward_dynamics(z, bad, z), "qd"),
        (lambda: robot.forward_dynamics(z, z, bad), "tau"),
        (lambda: robot.inverse_dynamics(z, z, z, f_ext=bad), "f_ext"),
        (lambda: robot.kinetic_energy(z, bad), "qd"),
        (lambda: robot.kinetic_energy(bad, z), "q"),
        (lambda: robot.kinetic_energy(np.zeros((2, 5)), z), "q"),  # was a TypeError
        (lambda: robot.kinetic_energy(np.zeros((2, 6)), z), "qd"),  # a batch q, one qd
        (lambda: robot.potential_energy(bad), "q"),
        (lambda: robot.center_of_mass(bad), "q"),
        (lambda: robot.joint_poses(bad), "q"),
        (lambda: robot.friction_torques(bad), "qd"),
        (lambda: robot.jacobian_dot(z, bad), "qd"),
    ]
    for f, name in cases:
        with pytest.raises(ValueError, match=rf"^{name}\b"):
            f()


def test_all_errors_are_value_errors() -> None:
    for cls in (errors.ArmdynError, errors.ModelError, errors.TrajectoryError,
                errors.ControlError, errors.ScenarioError, errors.IKError):
        assert issubclass(cls, ValueError), cls
    assert armdyn.ModelError is errors.ModelError and armdyn.IKError is errors.IKError


def test_unknown_robot_lists_the_bundled_ones() -> None:
    with pytest.raises(armdyn.ModelError, match="itech"):
        armdyn.load_robot("no_such_robot")
    with pytest.raises(ValueError, match="URDF"):
        armdyn.load_robot("itech", tip_link="tool0")
    with pytest.raises(armdyn.ModelError, match="missing.yaml"):
        armdyn.load_robot("missing.yaml")


def test_model_is_immutable(robot: armdyn.Robot) -> None:
    with pytest.raises(ValueError):
        robot.model.mass[0] = 3.0
    with pytest.raises(Exception):
        robot.model.name = "other"  # type: ignore[misc]


def test_the_namespace_exports_only_the_api() -> None:
    import types

    public = {k for k, v in vars(armdyn).items()
              if not k.startswith("_") and not isinstance(v, types.ModuleType)}
    assert public == set(armdyn.__all__) - {"__version__"}
    for name in ("os", "Path", "Mapping", "annotations"):
        assert not hasattr(armdyn, name), name
    for name in armdyn.__all__:
        assert hasattr(armdyn, name), name
