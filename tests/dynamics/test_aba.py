"""Articulated-body algorithm against Pinocchio's ABA, the Cholesky forward dynamics and RNEA."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import (CHAIN_IDS, assert_close, pin_for, random_dh_model, random_q,  # noqa: E402
                         robot_for, states)
from peers import to_pinocchio  # noqa: E402

from armdyn.dynamics import aba as _aba
from armdyn.dynamics import forward as _fd
from armdyn.dynamics import rnea as _rnea
from armdyn.model.dh import DHJoint, model_from_dh
from armdyn.model.packed import pack_extended
from armdyn.robot import Robot

# chains with rotor inertias: (n, convention, prismatic fraction, seed)
ARMATURE_CHAINS = [(2, "standard_dh", 0.0, 1), (3, "modified_dh", 0.35, 2),
                   (6, "standard_dh", 0.35, 3), (7, "modified_dh", 0.0, 4),
                   (12, "standard_dh", 0.35, 5), (12, "modified_dh", 0.35, 6)]


def _aba_qdd(packed: np.ndarray, q, qd, tau) -> np.ndarray:
    qdd = np.empty(packed.shape[0] - 1)
    assert _aba.aba(packed, q, qd, tau, qdd)
    return qdd


def _chol_qdd(packed: np.ndarray, q, qd, tau) -> np.ndarray:
    qdd = np.empty(packed.shape[0] - 1)
    assert _fd.forward_dynamics(packed, q, qd, tau, qdd)
    return qdd


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_aba_matches_pinocchio_and_cholesky(cid: str) -> None:
    robot = robot_for(cid)
    pk = pack_extended(robot.model)
    pm, pd, _ = pin_for(cid)
    for q, qd, _, tau in states(cid):
        qdd = _aba_qdd(pk, q, qd, tau)
        assert_close(qdd, pin.aba(pm, pd, q, qd, tau), f"{cid} ABA vs pin.aba")
        assert_close(qdd, _chol_qdd(pk, q, qd, tau), f"{cid} ABA vs Cholesky")


@pytest.mark.parametrize("n,convention,prismatic,seed", ARMATURE_CHAINS)
def test_aba_with_armature(n: int, convention: str, prismatic: float, seed: int) -> None:
    """The armature on the pivots d_i equals the armature on B's diagonal (Cholesky path) and
    Pinocchio's ``model.armature``; switched off, both paths drop it alike."""
    rng = np.random.default_rng(seed)
    model = random_dh_model(rng, n, convention, prismatic=prismatic, armature=True)
    assert np.all(model.armature > 0)
    robot = Robot(model)
    pm, _ = to_pinocchio(model)
    pd = pm.createData()
    pk = pack_extended(model)
    pk_off = pack_extended(model, armature=False)
    for _ in range(5):
        q, qd, tau = random_q(robot, rng), rng.uniform(-2, 2, n), rng.uniform(-10, 10, n)
        qdd = _aba_qdd(pk, q, qd, tau)
        assert_close(qdd, pin.aba(pm, pd, q, qd, tau), "ABA vs pin.aba, armature")
        assert_close(qdd, _chol_qdd(pk, q, qd, tau), "ABA vs Cholesky, armature")
        assert_close(_aba_qdd(pk_off, q, qd, tau), _chol_qdd(pk_off, q, qd, tau),
                     "ABA vs Cholesky, armature off")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_rnea_of_aba_is_tau(cid: str) -> None:
    robot = robot_for(cid)
    for gravity in (True, False):
        pk = pack_extended(robot.model, gravity=gravity)
        for q, qd, _, tau in states(cid):
            qdd = _aba_qdd(pk, q, qd, tau)
            back = np.empty(robot.dof)
            _rnea.rnea(pk, q, qd, qdd, back)
            assert_close(back, tau, f"{cid} RNEA(ABA(τ)) = τ, gravity={gravity}")


@pytest.mark.parametrize("cid", ["itech", "std7p", "mdh12r"])
def test_aba_batch_equals_loop(cid: str) -> None:
    robot = robot_for(cid)
    pk = pack_extended(robot.model)
    rows = states(cid, count=16)
    q = np.array([s[0] for s in rows])
    qd = np.array([s[1] for s in rows])
    tau = np.array([s[3] for s in rows])
    qdd, ok = _aba.aba_batch(pk, q, qd, tau)
    assert ok
    loop = np.array([_aba_qdd(pk, q[b], qd[b], tau[b]) for b in range(len(rows))])
    np.testing.assert_array_equal(qdd, loop)


def test_aba_rejects_bad_input() -> None:
    robot = robot_for("itech")
    pk = pack_extended(robot.model)
    n = robot.dof
    z = np.zeros(n)
    out = np.empty(n)
    bad = z.copy()
    bad[2] = np.nan
    with pytest.raises(ValueError):
        _aba.aba(pk, bad, z, z, out)
    with pytest.raises(ValueError):
        _aba.aba(pk, z, z, np.zeros(n + 1), out)
    with pytest.raises(ValueError):
        _aba.aba(pk, z, z, z, np.empty(n - 1))
    with pytest.raises(ValueError):
        _aba.aba_batch(pk, np.zeros((3, n)), np.zeros((2, n)), np.zeros((3, n)))
    Z = np.zeros((3, n))
    Z[1, 0] = np.inf
    with pytest.raises(ValueError):
        _aba.aba_batch(pk, np.zeros((3, n)), Z, np.zeros((3, n)))


def test_aba_reports_a_singular_chain() -> None:
    """A last joint that moves no mass gives a zero pivot: False, as the Cholesky path."""
    model = model_from_dh([DHJoint(0.3, 0.0, 0.0, 0.0, mass=1.0, com=(-0.15, 0, 0),
                                   inertia=np.diag([0.001, 0.01, 0.01])),
                           DHJoint(0.3, 0.0, 0.0, 0.0, mass=0.0)])
    pk = pack_extended(model)
    q, qd, tau = np.array([0.1, 0.2]), np.zeros(2), np.ones(2)
    out = np.empty(2)
    assert not _aba.aba(pk, q, qd, tau, out)
    assert not _fd.forward_dynamics(pk, q, qd, tau, out)
    _, ok = _aba.aba_batch(pk, np.tile(q, (3, 1)), np.zeros((3, 2)), np.ones((3, 2)))
    assert not ok
