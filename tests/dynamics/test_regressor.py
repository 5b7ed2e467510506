"""The dynamics regressor: Y π = RNEA τ (armature off) on ITECH and random chains, Y against
Pinocchio's computeJointTorqueRegressor (same parameter order and frames), the payload
regressor against RNEA of the model with the payload merged into its last link, and the base
parameters (QR with pivoting) reproducing τ on states they were not computed from."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import CHAIN_IDS, assert_close, pin_for, random_q, robot_for, states  # noqa: E402

import armdyn
from armdyn.dynamics import regressor as rg


@pytest.mark.parametrize("chain", CHAIN_IDS)
def test_regressor_times_parameters_is_rnea(chain: str) -> None:
    robot = robot_for(chain)
    pi = rg.inertial_parameters(robot.model)
    for q, qd, qdd, _ in states(chain):
        Y = rg.joint_torque_regressor(robot.model, q, qd, qdd)
        tau = robot.inverse_dynamics(q, qd, qdd, armature=False)
        assert np.max(np.abs(Y @ pi - tau)) <= 1e-10 * max(1.0, np.max(np.abs(tau)))


@pytest.mark.parametrize("chain", CHAIN_IDS)
def test_regressor_matches_pinocchio(chain: str) -> None:
    robot = robot_for(chain)
    pm, pd, _ = pin_for(chain)
    for q, qd, qdd, _ in states(chain, seed=3):
        Y = rg.joint_torque_regressor(robot.model, q, qd, qdd)
        Yp = pin.computeJointTorqueRegressor(pm, pd, q, qd, qdd)
        assert_close(Y, Yp, f"{chain} regressor")
    # and the parameter vectors agree with Pinocchio's dynamic parameters
    pi_pin = np.concatenate([pm.inertias[j].toDynamicParameters() for j in range(1, pm.njoints)])
    assert_close(rg.inertial_parameters(robot.model), pi_pin, f"{chain} parameters")


def test_batch_equals_single() -> None:
    robot = robot_for("std7p")
    S = states("std7p", count=4)
    q, qd, qdd = (np.array([s[k] for s in S]) for k in range(3))
    Yb = rg.joint_torque_regressor_batch(robot.model, q, qd, qdd)
    for b in range(4):
        np.testing.assert_array_equal(Yb[b], rg.joint_torque_regressor(robot.model, q[b], qd[b],
                                                                        qdd[b]))


@pytest.mark.parametrize("chain", ["itech", "std6p", "mdh7r"])
def test_payload_regressor_against_merged_model(chain: str) -> None:
    robot = robot_for(chain)
    rng = np.random.default_rng(5)
    mass, com = 1.7, rng.uniform(-0.1, 0.1, 3)
    a, b, c = 0.1, 0.2, 0.15                     # a solid box, turned
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Ic = R @ np.diag(mass / 12 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])) @ R.T
    loaded = robot.with_model(robot.model.with_payload(mass, com, Ic))
    pi_p = rg.parameters_from(mass, com, Ic)
    for q, qd, qdd, _ in states(chain, seed=11):
        Yp = rg.payload_regressor(robot.model, q, qd, qdd)
        d = (loaded.inverse_dynamics(q, qd, qdd, armature=False)
             - robot.inverse_dynamics(q, qd, qdd, armature=False))
        assert np.max(np.abs(Yp @ pi_p - d)) <= 1e-10 * max(1.0, np.max(np.abs(d)))


def test_shift_parameters_roundtrip_and_end_frame() -> None:
    robot = armdyn.load_robot("itech")
    pi6 = rg.inertial_parameters(robot.model)[-10:]
    pe = rg.end_frame_parameters(robot.model)
    from armdyn.model.packed import end_offset
    E = end_offset(robot.model)
    assert_close(rg.shift_parameters(pe, E[:3, :3], E[:3, 3]), pi6, "shift back")
    assert pe[0] == pytest.approx(robot.model.mass[-1])


def test_bad_input_is_value_error() -> None:
    robot = armdyn.load_robot("itech")
    with pytest.raises(ValueError, match="qd"):
        rg.joint_torque_regressor(robot.model, np.zeros(6), np.zeros(5), np.zeros(6))
    with pytest.raises(ValueError):
        rg.joint_torque_regressor(robot.model, np.zeros(6), np.zeros(6), np.full(6, np.nan))


@pytest.mark.parametrize("chain", ["itech", "std6p", "mdh12r"])
def test_base_parameters(chain: str) -> None:
    robot = robot_for(chain)
    n = robot.dof
    rng = np.random.default_rng(1)
    rows = []
    for _ in range(30 * n):
        q = random_q(robot, rng)
        rows.append(rg.joint_torque_regressor(robot.model, q, rng.uniform(-2, 2, n),
                                              rng.uniform(-5, 5, n)))
    bp = rg.base_parameters(np.vstack(rows))
    assert 0 < bp.rank < 10 * n
    # the regressor of a state not in the stack: Y π = Y_b π_b
    pi = rg.inertial_parameters(robot.model)
    Yb_rank = np.linalg.matrix_rank(bp.regressor(np.vstack(rows)))
    assert Yb_rank == bp.rank
    for q, qd, qdd, _ in states(chain, seed=99):
        Y = rg.joint_torque_regressor(robot.model, q, qd, qdd)
        assert_close(bp.regressor(Y) @ bp.of(pi), Y @ pi, "base parameters", rtol=1e-8)
    if chain == "itech":
        # joint 1's axis is fixed in the base: its link's m, mc and all inertia but one are
        # unidentifiable; the classical count for a 6R arm is 36 base parameters with a
        # gravity direction ... rank must at least lose the 9 of link 1
        assert bp.rank <= 10 * n - 9
