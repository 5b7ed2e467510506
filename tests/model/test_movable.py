"""Models that cannot move are refused at load (a URDF without inertials: the mass matrix is
singular), naming the link; ``kinematics_only=True`` keeps them for kinematics, and their
dynamics are refused with the reason. ``armdyn info`` shows such a file, ``armdyn run``
refuses it with one line."""

from __future__ import annotations

import io

import numpy as np
import pytest

import armdyn
from armdyn.cli import main
from armdyn.control import make_controller
from armdyn.errors import ControlError, ModelError
from armdyn.model.movable import immovable_joint

_INERTIAL = ('<inertial><mass value="{m}"/><origin xyz="0.1 0 0"/>'
             '<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>')


def _urdf(tmp_path, masses, last="revolute", name="kr6like"):
    """A 3-joint arm; link k has an <inertial> of mass masses[k] (None: no <inertial>)."""
    links = ['<link name="base_link"/>']
    for k, m in enumerate(masses):
        body = "" if m is None else _INERTIAL.format(m=m, i=0.01 if m else 0.0)
        links.append(f'<link name="link_{k + 1}">{body}</link>')
    joints = []
    for k in range(3):
        kind = last if k == 2 else "revolute"
        axis = "0 0 1" if k == 0 else "0 1 0"
        joints.append(
            f'<joint name="joint_{k + 1}" type="{kind}"><parent link="'
            f'{"base_link" if k == 0 else f"link_{k}"}"/><child link="link_{k + 1}"/>'
            f'<origin xyz="0 0 0.4"/><axis xyz="{axis}"/>'
            f'<limit lower="-2" upper="2" effort="100" velocity="2"/></joint>')
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<robot name="{name}">{"".join(links)}{"".join(joints)}</robot>')
    return path


def test_a_urdf_without_inertials_is_refused_naming_the_link(tmp_path):
    path = _urdf(tmp_path, [None, None, None])
    with pytest.raises(ModelError) as exc:
        armdyn.load_robot(path)
    msg = str(exc.value)
    assert str(path) in msg and "link 'link_3'" in msg and "joint 'joint_3'" in msg
    assert "singular" in msg and "kinematics_only=True" in msg
    assert "'link_1', 'link_2', 'link_3'" in msg


@pytest.mark.parametrize("masses, last, link", [
    ([1.0, 1.0, None], "revolute", "link_3"),      # the tip link without an <inertial>
    ([1.0, 1.0, 0.0], "prismatic", "link_3"),      # a massless slider at the tip
    ([1.0, None, None], "revolute", "link_3"),
])
def test_the_link_that_cannot_move_is_named(tmp_path, masses, last, link):
    with pytest.raises(ModelError, match=f"link '{link}'"):
        armdyn.load_robot(_urdf(tmp_path, masses, last))


def test_a_massless_middle_link_with_mass_beyond_it_loads(tmp_path):
    robot = armdyn.load_robot(_urdf(tmp_path, [1.0, None, 1.0]))
    assert robot.kinematics_only == ""
    B = robot.mass_matrix(np.array([0.1, 0.2, 0.3]))
    assert np.all(np.linalg.eigvalsh(B) > 0)


def test_kinematics_only_keeps_the_kinematics_and_refuses_the_dynamics(tmp_path):
    path = _urdf(tmp_path, [None, None, None])
    robot = armdyn.load_robot(path, kinematics_only=True)
    assert "link 'link_3'" in robot.kinematics_only and "kinematics_only=True" in repr(robot)
    q = np.array([0.1, -0.2, 0.3])
    assert robot.forward_kinematics(q).shape == (4, 4)
    assert robot.jacobian(q).shape == (6, 3)
    for call in (lambda: robot.mass_matrix(q), lambda: robot.inverse_dynamics(q, q, q),
                 lambda: robot.forward_dynamics(q, q, q), lambda: robot.gravity_torques(q)):
        with pytest.raises(ModelError, match="loaded for kinematics only"):
            call()
    with pytest.raises(ControlError, match="kinematics only"):
        make_controller("task_space_id", robot)
    # a model that can move is the same with or without the option
    full = armdyn.load_robot("itech", kinematics_only=True)
    assert full.kinematics_only == "" and full.mass_matrix(np.zeros(6)).shape == (6, 6)


@pytest.mark.parametrize("name", armdyn.bundled_robots())
def test_the_bundled_robots_can_move(name):
    assert immovable_joint(armdyn.load_model(name)) == -1


def _cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    return main(list(argv), stdout=out, stderr=err), out.getvalue(), err.getvalue()


def test_info_shows_a_kinematics_only_file_and_run_refuses_it(tmp_path):
    path = _urdf(tmp_path, [None, None, None])
    code, out, err = _cli("info", str(path))
    assert code == 0, err
    assert "kinematics only" in out and "link 'link_3'" in out and "position [m]" in out
    assert "gravity torques" not in out
    code, out, err = _cli("run", "circle", "--robot", str(path), "--no-save")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "link 'link_3'" in err
