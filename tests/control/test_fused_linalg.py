"""The fused tick's small linear algebra against numpy's LAPACK: symmetric eigenpairs by
Jacobi rotations, and the LU solve."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.control.fused import lu_solve, symmetric_eigen


@pytest.mark.parametrize("m", [1, 2, 3, 6])
def test_symmetric_eigen_matches_lapack(m: int) -> None:
    rng = np.random.default_rng(m)
    for k in range(20):
        J = rng.normal(size=(m, m + 1))
        if k % 5 == 0 and m > 1:
            J[-1] = J[0]                       # rank-deficient J Jᵀ: a zero eigenvalue
        A = J @ J.T
        lam = np.empty(m)
        U = np.empty((m, m))
        symmetric_eigen(A, lam, U)
        ref = np.linalg.eigvalsh(A)
        scale = max(1.0, float(np.abs(ref).max()))
        np.testing.assert_allclose(lam, ref, rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(U.T @ U, np.eye(m), atol=1e-13)
        np.testing.assert_allclose(U @ np.diag(lam) @ U.T, A, atol=1e-13 * scale)


def test_lu_solve_matches_lapack() -> None:
    rng = np.random.default_rng(4)
    for _ in range(20):
        A = rng.normal(size=(6, 6))
        b = rng.normal(size=6)
        np.testing.assert_allclose(lu_solve(A, b), np.linalg.solve(A, b), rtol=1e-10, atol=1e-12)
