"""The shared rotation maths (armdyn.kinematics.so3) against SciPy's Rotation and exact
arithmetic, and its compiled and Python forms against each other (bit for bit)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit
from scipy.spatial.transform import Rotation

from armdyn.kinematics import so3


@njit(cache=False)
def _wrap_compiled(x, out):  # the inlined scalar, as the fused tick uses it
    for k in range(x.shape[0]):
        out[k] = so3.wrap_angle(x[k])


def test_wrap_angle_is_one_formula_compiled_and_in_numpy() -> None:
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-50, 50, 2000), rng.uniform(-math.pi, math.pi, 2000),
                        [math.pi, -math.pi, 0.0, -0.0, 3 * math.pi, -3 * math.pi, 1e-300]])
    compiled = np.empty_like(x)
    _wrap_compiled(x, compiled)
    np.testing.assert_array_equal(compiled, so3.wrap_angles(x))
    assert ((compiled > -math.pi) & (compiled <= math.pi)).all()
    # the same angle: x − wrapped is a whole number of turns (to rounding)
    turns = (x - compiled) / (2 * math.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)
    inside = np.abs(x) < math.pi
    np.testing.assert_array_equal(compiled[inside], x[inside])   # in range: unchanged
    assert so3.wrap_angles(-math.pi) == math.pi


@pytest.mark.parametrize("seq", ["ZYZ", "XYZ", "ZYX"])
def test_euler_angles_match_scipy_and_the_compiled_form(seq: str) -> None:
    Rs = Rotation.random(300, random_state=5).as_matrix()
    code = so3.EULER_CODES[seq]
    for R in Rs:
        py = np.empty(3)
        so3.euler_from_rotation.py_func(R, code, py)
        cp = np.empty(3)
        so3.euler_from_rotation(R, code, cp)
        np.testing.assert_allclose(cp, py, rtol=0, atol=1e-15)
        ref = Rotation.from_matrix(R).as_euler(seq)
        # same rotation, same standard branch
        np.testing.assert_allclose(Rotation.from_euler(seq, py).as_matrix(), R, atol=1e-12)
        np.testing.assert_allclose(py, ref, atol=1e-9)


@pytest.mark.parametrize("seq", ["ZYZ", "XYZ", "ZYX"])
def test_euler_singularity_uses_the_one_tolerance(seq: str) -> None:
    code = so3.EULER_CODES[seq]
    middle = 0.0 if seq == "ZYZ" else math.pi / 2
    for offset in (0.0, 0.5 * so3.EULER_SINGULAR_TOL):
        R = Rotation.from_euler(seq, [0.4, middle + offset, 0.3]).as_matrix()
        phi = np.empty(3)
        so3.euler_from_rotation(R, code, phi)
        assert phi[2] == 0.0
        np.testing.assert_allclose(Rotation.from_euler(seq, phi).as_matrix(), R, atol=1e-9)


def test_quaternion_matches_scipy_for_every_branch() -> None:
    Rs = list(Rotation.random(300, random_state=9).as_matrix())
    Rs += [np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]),
           np.diag([-1.0, -1.0, 1.0]), Rotation.from_rotvec([0, 0, math.pi - 1e-9]).as_matrix()]
    for R in Rs:
        q = np.empty(4)
        so3.quaternion_from_rotation(R, q)
        qp = np.empty(4)
        so3.quaternion_from_rotation.py_func(R, qp)
        np.testing.assert_array_equal(q, qp)
        assert q[0] >= 0.0
        x, y, z, w = Rotation.from_matrix(R).as_quat()
        ref = np.array([w, x, y, z])
        if ref[0] < 0 or (ref[0] == 0 and np.dot(ref, q) < 0):
            ref = -ref
        np.testing.assert_allclose(q, ref, atol=1e-12)


def test_dls_damping_rule() -> None:
    assert so3.dls_damping(0.2, 0.1, 0.05) == 0.0
    assert so3.dls_damping(0.1, 0.1, 0.05) == 0.0
    assert so3.dls_damping(0.0, 0.1, 0.05) == pytest.approx(0.05 ** 2, rel=1e-15)
    assert so3.dls_damping(0.05, 0.1, 0.05) == pytest.approx(0.05 ** 2 * 0.75, rel=1e-15)
