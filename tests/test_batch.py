"""Every batched call (leading axis N) equals the loop of single calls."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from chains_core import robot_for, states  # noqa: E402


def _stack(cid: str, count: int = 6):
    s = states(cid, count=count)
    return [np.array([x[k] for x in s]) for k in range(4)]


def _same(batched: np.ndarray, singles: list[np.ndarray], what: str) -> None:
    expected = np.array(singles)
    assert batched.shape == expected.shape, f"{what}: {batched.shape} != {expected.shape}"
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(batched, expected, rtol=0, atol=1e-13 * scale, err_msg=what)


@pytest.mark.parametrize("cid", ["itech", "std7p", "mdh12p", "std2r"])
def test_batched_calls_equal_loops(cid: str) -> None:
    robot = robot_for(cid)
    Q, QD, QDD, TAU = _stack(cid)
    W = np.random.default_rng(0).normal(size=(len(Q), 6))
    loops = {
        "forward_kinematics": (robot.forward_kinematics(Q),
                               [robot.forward_kinematics(q) for q in Q]),
        "jacobian": (robot.jacobian(Q), [robot.jacobian(q) for q in Q]),
        "jacobian_dot_qdot": (robot.jacobian_dot_qdot(Q, QD),
                              [robot.jacobian_dot_qdot(q, v) for q, v in zip(Q, QD)]),
        "inverse_dynamics": (robot.inverse_dynamics(Q, QD, QDD),
                             [robot.inverse_dynamics(q, v, a) for q, v, a in zip(Q, QD, QDD)]),
        "inverse_dynamics(no gravity, no armature)": (
            robot.inverse_dynamics(Q, QD, QDD, gravity=False, armature=False),
            [robot.inverse_dynamics(q, v, a, gravity=False, armature=False)
             for q, v, a in zip(Q, QD, QDD)]),
        "inverse_dynamics(f_ext)": (
            robot.inverse_dynamics(Q, QD, QDD, f_ext=W),
            [robot.inverse_dynamics(q, v, a, f_ext=w) for q, v, a, w in zip(Q, QD, QDD, W)]),
        "mass_matrix": (robot.mass_matrix(Q), [robot.mass_matrix(q) for q in Q]),
        "gravity_torques": (robot.gravity_torques(Q), [robot.gravity_torques(q) for q in Q]),
        "nonlinear_effects": (robot.nonlinear_effects(Q, QD),
                              [robot.nonlinear_effects(q, v) for q, v in zip(Q, QD)]),
        "coriolis_matrix": (robot.coriolis_matrix(Q, QD),
                            [robot.coriolis_matrix(q, v) for q, v in zip(Q, QD)]),
        "forward_dynamics": (robot.forward_dynamics(Q, QD, TAU),
                             [robot.forward_dynamics(q, v, t) for q, v, t in zip(Q, QD, TAU)]),
        "friction_torques": (robot.friction_torques(QD), [robot.friction_torques(v) for v in QD]),
    }
    batch_terms = robot.task_terms(Q, QD)
    single_terms = [robot.task_terms(q, v) for q, v in zip(Q, QD)]
    for k, what in enumerate(("pose", "jacobian", "jdqd")):
        loops[f"task_terms {what}"] = (batch_terms[k], [t[k] for t in single_terms])
    for what, (batched, singles) in loops.items():
        _same(batched, singles, f"{cid} {what}")


def test_batch_of_one_and_empty_batch() -> None:
    robot = robot_for("itech")
    Q, QD, QDD, _ = _stack("itech", 1)
    assert robot.inverse_dynamics(Q, QD, QDD).shape == (1, 6)
    _same(robot.inverse_dynamics(Q, QD, QDD), [robot.inverse_dynamics(Q[0], QD[0], QDD[0])], "N=1")
    assert robot.mass_matrix(np.zeros((0, 6))).shape == (0, 6, 6)


def test_mismatched_batch_shapes_are_refused_naming_the_argument() -> None:
    robot = robot_for("itech")
    Q, QD, QDD, _ = _stack("itech", 4)
    with pytest.raises(ValueError, match="qd"):
        robot.inverse_dynamics(Q, QD[:3], QDD)
    with pytest.raises(ValueError, match="qdd"):
        robot.inverse_dynamics(Q, QD, QDD[0])
    with pytest.raises(ValueError, match="f_ext"):
        robot.inverse_dynamics(Q, QD, QDD, f_ext=np.zeros((3, 6)))
    with pytest.raises(ValueError, match="q"):
        robot.mass_matrix(np.zeros((2, 3, 6)))
