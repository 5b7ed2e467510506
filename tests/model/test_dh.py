"""DH front end: standard and modified tables of one arm agree; the two-link planar arm
against the textbook closed forms (Siciliano et al. 2009, §7.3.2)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import assert_close, random_inertia  # noqa: E402

from armdyn.errors import ModelError
from armdyn.model.dh import DHJoint, model_from_dh
from armdyn.model.transforms import rot_x4, trans4
from armdyn.robot import Robot


def _same_arm_both_conventions(rng: np.random.Generator, n: int):
    """A random standard table and the modified table of the same arm.

    Standard frame i = modified frame i · Tx(a_i) Rx(α_i); so a link's CoM and inertia move
    by that offset O_i, modified row i takes (α_{i-1}, a_{i-1}) from standard row i − 1, and
    the last standard Tx(a_n) Rx(α_n) becomes part of the modified tool.
    """
    std, mod = [], []
    prev_a, prev_alpha = 0.0, 0.0
    for i in range(n):
        a, alpha, d, theta = rng.uniform(-0.4, 0.4), rng.uniform(-math.pi, math.pi), \
            rng.uniform(-0.4, 0.4), rng.uniform(-math.pi, math.pi)
        jtype = "prismatic" if i == 2 else "revolute"
        mass = rng.uniform(0.5, 2.0)
        com, inertia = rng.uniform(-0.2, 0.2, 3), random_inertia(rng, mass)
        O = trans4(a, 0, 0) @ rot_x4(alpha)
        std.append(DHJoint(a, alpha, d, theta, type=jtype, mass=mass, com=com, inertia=inertia))
        mod.append(DHJoint(prev_a, prev_alpha, d, theta, type=jtype, mass=mass,
                           com=O[:3, :3] @ com + O[:3, 3],
                           inertia=O[:3, :3] @ inertia @ O[:3, :3].T))
        prev_a, prev_alpha = a, alpha
    tool = trans4(0.05, -0.02, 0.1) @ rot_x4(0.3)
    g = (0.0, 0.0, -9.81)
    s = Robot(model_from_dh(std, convention="standard_dh", tool=tool, gravity=g))
    m = Robot(model_from_dh(mod, convention="modified_dh",
                            tool=trans4(prev_a, 0, 0) @ rot_x4(prev_alpha) @ tool, gravity=g))
    return s, m


@pytest.mark.parametrize("n", [2, 6, 7])
def test_standard_and_modified_tables_of_one_arm_agree(n: int) -> None:
    rng = np.random.default_rng(n)
    s, m = _same_arm_both_conventions(rng, n)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-1, 1, (3, n))
        assert_close(m.forward_kinematics(q), s.forward_kinematics(q), "FK")
        assert_close(m.jacobian(q), s.jacobian(q), "J")
        assert_close(m.mass_matrix(q), s.mass_matrix(q), "B")
        assert_close(m.inverse_dynamics(q, qd, qdd), s.inverse_dynamics(q, qd, qdd), "τ")
        Ls, Lm = s.link_poses(q), m.link_poses(q)
        for i in range(n):  # standard frame i+1 = modified frame i+1 · Tx(a) Rx(α)
            O = s.model.link_offset[i]
            assert_close(Lm[i + 1] @ O, Ls[i + 1], f"frame {i + 1}")


def test_standard_dh_is_the_product_of_elementary_transforms() -> None:
    """^{i-1}A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i) with θ_i = q_i + θ offset (thesis eq. 2.6)."""
    from armdyn.model.transforms import rot_z4

    rows = [(0.1, 0.4, 0.2, 0.3), (0.25, -1.2, 0.0, -0.5), (0.0, math.pi / 2, 0.15, 1.0)]
    robot = Robot(model_from_dh([DHJoint(*r) for r in rows]))
    q = np.array([0.3, -0.7, 1.1])
    T = np.eye(4)
    for (a, alpha, d, theta), qi in zip(rows, q):
        T = T @ rot_z4(qi + theta) @ trans4(0, 0, d) @ trans4(a, 0, 0) @ rot_x4(alpha)
    assert_close(robot.forward_kinematics(q), T, "standard DH product")
    mod = Robot(model_from_dh([DHJoint(*r) for r in rows], convention="modified_dh"))
    T = np.eye(4)
    for (a, alpha, d, theta), qi in zip(rows, q):
        T = T @ rot_x4(alpha) @ trans4(a, 0, 0) @ rot_z4(qi + theta) @ trans4(0, 0, d)
    assert_close(mod.forward_kinematics(q), T, "modified DH product")


def test_prismatic_variable_adds_to_d() -> None:
    robot = Robot(model_from_dh([DHJoint(0.1, 0.0, 0.2, 0.0, type="prismatic")]))
    T = robot.forward_kinematics([0.35])
    assert_close(T[:3, 3], [0.1, 0.0, 0.55], "d = q + d0")


# --------------------------------------------------------------- two-link planar arm


A1, A2, L1, L2, M1, M2, I1, I2, G = 0.5, 0.4, 0.22, 0.17, 2.3, 1.4, 0.031, 0.017, 9.81


def _planar_two_link() -> Robot:
    """Siciliano §7.3.2 without motors: links of length a_i, CoM at l_i from joint i on the
    link's axis, inertia I_i about the CoM's z axis; gravity −g along y_0."""
    def link(a, l, m, Izz):
        # CoM in DH frame i (at the far end of link i): x = l − a
        return DHJoint(a, 0.0, 0.0, 0.0, mass=m, com=(l - a, 0.0, 0.0),
                       inertia=np.diag([0.25 * Izz, 0.9 * Izz, Izz]))
    return Robot(model_from_dh([link(A1, L1, M1, I1), link(A2, L2, M2, I2)],
                               gravity=(0.0, -G, 0.0)))


@pytest.mark.parametrize("q1,q2", [(0.3, -0.8), (-1.2, 2.0), (0.0, 0.0), (2.5, 1.1)])
def test_two_link_planar_arm_against_closed_forms(q1: float, q2: float) -> None:
    robot = _planar_two_link()
    q = np.array([q1, q2])
    qd = np.array([0.7, -1.3])
    qdd = np.array([-0.4, 2.2])
    c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
    c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
    # kinematics (Siciliano eq. 2.63, 3.35)
    T = robot.forward_kinematics(q)
    assert_close(T[:3, 3], [A1 * c1 + A2 * c12, A1 * s1 + A2 * s12, 0.0], "FK position")
    assert_close(T[:3, :3], [[c12, -s12, 0], [s12, c12, 0], [0, 0, 1]], "FK rotation")
    J = np.array([[-A1 * s1 - A2 * s12, -A2 * s12], [A1 * c1 + A2 * c12, A2 * c12],
                  [0, 0], [0, 0], [0, 0], [1, 1]])
    assert_close(robot.jacobian(q), J, "J")
    # dynamics (Siciliano eq. 7.82 with motor terms zero)
    b11 = I1 + M1 * L1**2 + I2 + M2 * (A1**2 + L2**2 + 2 * A1 * L2 * c2)
    b12 = I2 + M2 * (L2**2 + A1 * L2 * c2)
    b22 = I2 + M2 * L2**2
    B = np.array([[b11, b12], [b12, b22]])
    h = -M2 * A1 * L2 * s2
    C = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
    g = np.array([(M1 * L1 + M2 * A1) * G * c1 + M2 * L2 * G * c12, M2 * L2 * G * c12])
    assert_close(robot.mass_matrix(q), B, "B")
    assert_close(robot.coriolis_matrix(q, qd), C, "C")
    assert_close(robot.gravity_torques(q), g, "g")
    assert_close(robot.inverse_dynamics(q, qd, qdd), B @ qdd + C @ qd + g, "τ")
    Jd = robot.jacobian_dot_qdot(q, qd)
    w1, w12 = qd[0], qd[0] + qd[1]
    acc = [-A1 * c1 * w1**2 - A2 * c12 * w12**2, -A1 * s1 * w1**2 - A2 * s12 * w12**2, 0]
    assert_close(Jd, np.r_[acc, 0, 0, 0], "J̇q̇ (centripetal)")


def test_unknown_convention_and_bad_rows_are_refused() -> None:
    with pytest.raises(ModelError, match="convention"):
        model_from_dh([DHJoint(0, 0, 0, 0)], convention="craig")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="joint 'j1'.*alpha"):
        model_from_dh([DHJoint(0, float("nan"), 0, 0, name="j1")])
    with pytest.raises(ModelError, match="type"):
        model_from_dh([DHJoint(0, 0, 0, 0, type="spherical")])
    with pytest.raises(ModelError, match="no rows"):
        model_from_dh([])
