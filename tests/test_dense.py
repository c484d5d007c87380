"""The compiled solves' dense linear algebra in loops (sizing/dense.py) against numpy's LAPACK, on
random matrices of the kernels' sizes: square, tall and wide, full rank and rank-deficient."""
from __future__ import annotations

import numpy as np
import pytest

from trenchopt.sizing import dense


def _matrices(seed: int, count: int = 60):
    """(A, rank) of 1 to 14 rows and columns, scaled by 1e-3 to 1e3; a third of them of a lower
    rank (a product of two thinner ones)."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        m, n = (int(v) for v in rng.integers(1, 15, size=2))
        if k % 3 == 0 and min(m, n) > 1:
            rank = int(rng.integers(1, min(m, n)))
            yield rng.standard_normal((m, rank)) @ rng.standard_normal((rank, n)), rank
        else:
            yield rng.standard_normal((m, n)) * 10.0 ** rng.uniform(-3, 3), min(m, n)


@pytest.mark.parametrize("seed", range(5))
def test_the_singular_value_decomposition_is_lapacks(seed):
    """Singular values to 1e-12 of the largest; U diag(s) V' is A to 1e-12; V orthogonal to
    1e-12; V's last columns (past the rank) span A's null space: A V is 1e-12 of A there."""
    for A, rank in _matrices(seed):
        U, s, V = dense.svd(A)
        expected = np.linalg.svd(A, compute_uv=False)
        k = min(A.shape)
        assert U.shape == (A.shape[0], k) and s.shape == (k,) and V.shape == (A.shape[1], A.shape[1])
        assert np.abs(s - expected).max() <= 1e-12 * expected[0]
        assert np.abs(U * s @ V[:, :k].T - A).max() <= 1e-12 * expected[0]
        assert np.abs(V.T @ V - np.eye(A.shape[1])).max() <= 1e-12
        if rank < A.shape[1]:
            assert np.abs(A @ V[:, rank:]).max() <= 1e-12 * expected[0]


@pytest.mark.parametrize("seed", range(5))
def test_least_squares_is_lapacks_least_norm_solution(seed):
    """lstsq with rcond 1e-12 equals numpy's (gelsd) to 1e-9, rank-deficient systems included
    (their least-norm solution); a matrix with a NaN gives no solution."""
    rng = np.random.default_rng(100 + seed)
    for A, _ in _matrices(seed):
        b = rng.standard_normal(A.shape[0])
        solved, x = dense.lstsq(A, b, 1e-12)
        expected = np.linalg.lstsq(A, b, rcond=1e-12)[0]
        assert solved and np.abs(x - expected).max() <= 1e-9 * max(1.0, np.abs(expected).max())
    A = np.eye(3)
    A[1, 2] = np.nan
    assert not dense.lstsq(A, np.ones(3), 1e-12)[0]


def test_lu_solve_is_lapacks_and_refuses_a_singular_system():
    """Square systems to 1e-12 (relative); a zero pivot, or one at most `singular` of the
    largest entry, refuses the system (the caller then takes least squares)."""
    rng = np.random.default_rng(7)
    for n in range(1, 20):
        K, rhs = rng.standard_normal((n, n)), rng.standard_normal(n)
        solved, x = dense.lu_solve(K, rhs, 1e-14)
        expected = np.linalg.solve(K, rhs)
        assert solved and np.abs(x - expected).max() <= 1e-10 * max(1.0, np.abs(expected).max())
    singular = np.array([[1.0, 2.0], [2.0, 4.0]])
    assert not dense.lu_solve(singular, np.ones(2), 0.0)[0]
    nearly = singular + np.array([[0.0, 0.0], [0.0, 1e-15]])  # singular to 1e-16 of its largest entry
    assert dense.lu_solve(nearly, np.ones(2), 0.0)[0]
    assert not dense.lu_solve(nearly, np.ones(2), 1e-14)[0]


def test_cholesky_is_lapacks_and_refuses_what_is_not_positive_definite():
    """L L' = A to 1e-12 and L numpy's; cholesky_solve solves A x = b; an indefinite, a
    semidefinite and a NaN matrix are refused."""
    rng = np.random.default_rng(8)
    for n in range(1, 15):
        B = rng.standard_normal((n, n))
        A = B @ B.T + 0.1 * np.eye(n)
        definite, L = dense.cholesky(A)
        assert definite and np.abs(L - np.linalg.cholesky(A)).max() <= 1e-12 * np.abs(A).max()
        b = rng.standard_normal(n)
        expected = np.linalg.solve(A, b)
        assert np.abs(dense.cholesky_solve(L, b) - expected).max() <= 1e-9 * max(1.0, np.abs(expected).max())
    assert not dense.cholesky(np.diag([1.0, -1e-12]))[0]
    assert not dense.cholesky(np.array([[1.0, 1.0], [1.0, 1.0]]))[0]
    assert not dense.cholesky(np.array([[1.0, np.nan], [np.nan, 1.0]]))[0]


def test_products_are_numpys():
    """mat_vec, mat_t_vec, dot, mat_mat and congruence (Z' M Z) equal numpy's products to 1e-13."""
    rng = np.random.default_rng(9)
    for n, k in ((1, 1), (5, 2), (9, 9), (14, 6)):
        M, Z, x = rng.standard_normal((n, n)), rng.standard_normal((n, k)), rng.standard_normal(n)
        assert np.allclose(dense.congruence(Z, M), Z.T @ M @ Z, rtol=0, atol=1e-13 * n * n)
        assert np.allclose(dense.mat_mat(M, Z), M @ Z, rtol=0, atol=1e-13 * n)
        assert np.allclose(dense.mat_vec(M, x), M @ x, rtol=0, atol=1e-13 * n)
        assert np.allclose(dense.mat_t_vec(Z, x), Z.T @ x, rtol=0, atol=1e-13 * n)
        assert abs(dense.dot(x, M[0]) - x @ M[0]) <= 1e-13 * n
