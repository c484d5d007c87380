"""Dense linear algebra for the compiled solves' small systems, in loops (numba).

The Newton re-solve (kkt_kernels) and the interior point (interior_kernels) factor matrices of
ten to forty rows. numba's np.linalg calls LAPACK, and its matrix product BLAS: each call copies
its arguments to Fortran order, asks LAPACK for its work sizes and allocates them, and runs
through OpenBLAS's general code, whose instructions a front's Python in between has pushed out of
the caches. Measured on the 50-point front with m and n fixed: its 313 re-solves took 7 ms
replayed back to back and 21 ms inside the front, 22 ms replayed with the caches flushed before
each. These loops are the textbook algorithms, at the same decisions: LU with partial pivoting
(fails at a pivot at most its caller's threshold of the largest entry, where LAPACK's getrf
fails at an exact zero only: kkt_kernels.linear_step says why), Cholesky (fails at a pivot not above zero, as
potrf), and one-sided Jacobi for the singular value decomposition (Hestenes), whose singular
values are accurate to the last bits where LAPACK's bidiagonal methods are too, and whose
right singular vectors give the null space and the least-squares solutions (lstsq: singular
values at most rcond of the largest count as zero, as LAPACK's gelsd).

numba caches a function by its own file: a change here leaves the kernels that call these
(kkt_kernels, interior_kernels) on the old ones in the cache (remove their __pycache__).
"""
from __future__ import annotations

import numpy as np
from numba import njit

EPS = 2.220446049250313e-16  # the machine's precision (double)
NEGLIGIBLE = 1e-13  # a column this short against the matrix (Frobenius) is zero, not rotated: its
# entries are rounding, which no rotation makes orthogonal to anything (where A has fewer rows
# than columns, n - m of them end so); below every rank threshold the kernels use (1e-12)
JACOBI_SWEEPS = 60  # a sweep rotates every pair of columns; 6-10 sweeps converge these sizes


@njit(cache=True)
def mat_vec(A, x):
    """A @ x."""
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        total = 0.0
        for j in range(A.shape[1]):
            total += A[i, j] * x[j]
        out[i] = total
    return out


@njit(cache=True)
def mat_t_vec(A, x):
    """A.T @ x."""
    out = np.zeros(A.shape[1])
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[j] += A[i, j] * x[i]
    return out


@njit(cache=True)
def dot(a, b) -> float:
    """a . b of two vectors."""
    total = 0.0
    for i in range(len(a)):
        total += a[i] * b[i]
    return total


@njit(cache=True)
def mat_mat(A, B):
    """A @ B (a zero entry of A skips its row of B: Z is mostly the identity's columns)."""
    out = np.zeros((A.shape[0], B.shape[1]))
    for i in range(A.shape[0]):
        for p in range(A.shape[1]):
            a = A[i, p]
            if a != 0.0:
                for j in range(B.shape[1]):
                    out[i, j] += a * B[p, j]
    return out


@njit(cache=True)
def congruence(Z, M):
    """Z.T @ M @ Z."""
    return mat_mat(np.ascontiguousarray(Z.T), mat_mat(M, Z))


@njit(cache=True)
def lu_solve(K, rhs, singular):
    """(True, x) with K x = rhs, by Gaussian elimination with partial pivoting; (False, rhs)
    where a pivot is at most `singular` of K's largest entry (K singular to that precision)."""
    n = len(rhs)
    A, x = K.copy(), rhs.copy()
    largest = np.max(np.abs(K)) if n else 0.0
    for k in range(n):
        p, big = k, abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                p, big = i, abs(A[i, k])
        if big == 0.0 or big <= singular * largest:
            return False, rhs
        if p != k:
            for j in range(k, n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            x[k], x[p] = x[p], x[k]
        pivot = A[k, k]
        for i in range(k + 1, n):
            factor = A[i, k] / pivot
            if factor != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= factor * A[k, j]
                x[i] -= factor * x[k]
    for k in range(n - 1, -1, -1):
        total = x[k]
        for j in range(k + 1, n):
            total -= A[k, j] * x[j]
        x[k] = total / A[k, k]
    return True, x


@njit(cache=True)
def cholesky(A):
    """(True, L) with L L' = A, L lower triangular, from A's lower triangle; (False, L) where A
    is not positive definite (a pivot not above zero, or not a number)."""
    n = A.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False, L
        L[j, j] = np.sqrt(d)
        for i in range(j + 1, n):
            total = A[i, j]
            for k in range(j):
                total -= L[i, k] * L[j, k]
            L[i, j] = total / L[j, j]
    return True, L


@njit(cache=True)
def cholesky_solve(L, b):
    """x with L L' x = b (L from cholesky)."""
    n = len(b)
    y = b.copy()
    for i in range(n):
        total = y[i]
        for k in range(i):
            total -= L[i, k] * y[k]
        y[i] = total / L[i, i]
    for i in range(n - 1, -1, -1):
        total = y[i]
        for k in range(i + 1, n):
            total -= L[k, i] * y[k]
        y[i] = total / L[i, i]
    return y


@njit(cache=True)
def svd(A):
    """(U, s, V) with A = U diag(s) V[:, :k]', k = min(m, n) of A's m rows and n columns: s
    largest first, U's k columns and V's n orthonormal (V square: its last n - rank columns span
    A's null space); s not a number where the decomposition does not converge. One-sided Jacobi
    on A, or on A' where A is wide; there V's last n - m columns complete A's right singular
    vectors by Householder reflections, so that A V is rounding of A's size in them (the columns
    that Jacobi leaves short are rounding only to NEGLIGIBLE of A). Singular values below
    NEGLIGIBLE of A's Frobenius norm are resolved no further: their columns of U (tall A) or V
    (wide A) are not singular vectors, which no caller's rank threshold reaches."""
    m, n = A.shape
    if m >= n:
        W, s, V = _jacobi(A)
        U = np.zeros((m, n))
        for j in range(n):
            if s[j] > 0.0:
                U[:, j] = W[:, j] / s[j]
        return U, s, V
    W, s, U = _jacobi(np.ascontiguousarray(A.T))  # A' U = W: A = U W', V's first columns W / s
    rank, floor = 0, _negligible(A)  # Jacobi left the columns below it as they were
    while rank < m and s[rank] > floor:
        rank += 1
    V = np.zeros((n, n))
    for j in range(rank):
        V[:, j] = W[:, j] / s[j]
    V[:, rank:] = _complement(V[:, :rank])
    return U, s, V


@njit(cache=True)
def _jacobi(A):
    """(W, s, V): A V = W, V orthogonal, W's columns orthogonal (to rounding) with lengths s,
    largest first; s not a number where the sweeps do not converge."""
    m, n = A.shape
    W, V = A.copy(), np.eye(n)
    floor = _negligible(A) ** 2  # a negligible column's squared length
    orthogonal = np.sqrt(m) * EPS  # |a.b| below this of |a| |b|: orthogonal (LAPACK's gesvj)
    for _ in range(JACOBI_SWEEPS):
        rotated = False
        for i in range(n - 1):
            for j in range(i + 1, n):
                alpha, beta, gamma = 0.0, 0.0, 0.0
                for k in range(m):
                    alpha += W[k, i] * W[k, i]
                    beta += W[k, j] * W[k, j]
                    gamma += W[k, i] * W[k, j]
                if gamma == 0.0 or abs(gamma) <= orthogonal * np.sqrt(alpha * beta) or min(alpha, beta) <= floor:
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                c = 1.0 / np.sqrt(1.0 + t * t)
                s = c * t
                for k in range(m):
                    wi, wj = W[k, i], W[k, j]
                    W[k, i], W[k, j] = c * wi - s * wj, s * wi + c * wj
                for k in range(n):
                    vi, vj = V[k, i], V[k, j]
                    V[k, i], V[k, j] = c * vi - s * vj, s * vi + c * vj
        if not rotated:
            lengths = np.zeros(n)
            for j in range(n):
                lengths[j] = np.sqrt(dot(W[:, j], W[:, j]))
            order = np.argsort(-lengths, kind="mergesort")
            return np.ascontiguousarray(W[:, order]), lengths[order], np.ascontiguousarray(V[:, order])
    return W, np.full(n, np.nan), V


@njit(cache=True)
def _negligible(A) -> float:
    """A column's length below which it is rounding: NEGLIGIBLE of A's Frobenius norm."""
    total = 0.0
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            total += A[i, j] * A[i, j]
    return NEGLIGIBLE * np.sqrt(total)


@njit(cache=True)
def _complement(Y):
    """An orthonormal basis (n x (n - r)) of the complement of the span of Y's r orthonormal
    columns: the last columns of Q in Y = Q R (Householder)."""
    n, r = Y.shape
    R, Q = Y.copy(), np.eye(n)
    for k in range(r):
        v = R[k:, k].copy()
        length = np.sqrt(dot(v, v))
        if length == 0.0:
            continue
        v[0] += length if v[0] >= 0.0 else -length
        vv = dot(v, v)
        for j in range(k, r):  # R = H R on rows k..
            t = 2.0 * dot(v, R[k:, j]) / vv
            for i in range(n - k):
                R[k + i, j] -= t * v[i]
        for i in range(n):  # Q = Q H on columns k..
            t = 2.0 * dot(Q[i, k:], v) / vv
            for j in range(n - k):
                Q[i, k + j] -= t * v[j]
    return np.ascontiguousarray(Q[:, r:])


@njit(cache=True)
def lstsq(A, b, rcond):
    """(True, x): the least-squares solution of A x = b of least norm, singular values at most
    `rcond` of the largest taken as zero (LAPACK's gelsd's rule); (False, x) where A or b is not
    finite or the decomposition does not converge. rcond must be above svd's resolution,
    NEGLIGIBLE of A's Frobenius norm against the largest singular value (the callers' 1e-12 is,
    below some 100 columns): singular values under it are rounding, their vectors not singular
    vectors."""
    n = A.shape[1]
    x = np.zeros(n)
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
        return False, x
    U, s, V = svd(A)
    if not np.all(np.isfinite(s)):
        return False, x
    cut = rcond * s[0] if len(s) else 0.0
    for j in range(len(s)):
        if s[j] > cut and s[j] > 0.0:
            coefficient = dot(U[:, j], b) / s[j]
            for k in range(n):
                x[k] += coefficient * V[k, j]
    return True, x
