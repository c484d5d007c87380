"""Warm re-solves by Newton's method on the KKT conditions of an active set, verified.

Along a sweep, down a branch-and-bound tree or after a small change of a parameter, the solution
of the sizing NLP moves smoothly while its active set stays the same. Then the optimum solves a
square system: stationarity of the Lagrangian in the free variables, and every active row (and
tie) at its bound. Newton's method on that system, started from the previous solution with its
multipliers, converges in two or three iterations, each one evaluation of the NLP's derivatives
and one small dense linear solve: a fraction of what an interior-point solve costs on a problem
of this size.

A Newton solution is accepted only when it verifies, to the tolerance Ipopt is asked for:
stationarity and the active rows to 1e-10 (scaled, as Ipopt's dual and primal infeasibility),
every inactive row and variable bound satisfied, every multiplier of the right sign, and the
Hessian of the Lagrangian positive definite on the active constraints' null space (a minimum,
not a saddle). A row that the move violates is added to the active set, a multiplier of the wrong
sign drops its row: a few such changes are tried (a primal-dual active-set method), and when
they do not settle, or Newton does not converge, the caller falls back to Ipopt. Newton never
decides that a problem is infeasible: only Ipopt does.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import lapack  # LAPACK directly: numpy.linalg's checks cost more than the solves

TOL = 1e-10  # stationarity and active rows (scaled), as Ipopt's tol
ACTIVE = 1e-6  # |multiplier| above this (relative to the largest): the row of a start is active
SIGN_TOL = 1e-9  # a multiplier this far on the wrong side is still zero
MAX_NEWTON = 8
MAX_CHANGES = 4


@dataclass
class NewtonResult:
    z: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    f: float
    iterations: int
    wall_time: float


class ActiveSetNewton:
    """Newton on the KKT system of an NLP {x, p, f, g} (CasADi SX), built once."""

    def __init__(self, nlp: dict):
        z, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
        lam = ca.SX.sym("lam", g.shape[0])
        hessian, _ = ca.hessian(f + ca.dot(lam, g), z)
        n, m = z.shape[0], g.shape[0]
        # one dense output vector (column-major blocks): one conversion to numpy per evaluation
        parts = [f, g, ca.vec(ca.densify(ca.jacobian(g, z))), ca.densify(ca.gradient(f, z)),
                 ca.vec(ca.densify(hessian))]
        inputs = ca.vertcat(z, p, lam)
        self._parts = ca.Function("kkt_parts", [inputs], [ca.vertcat(*parts)])
        self.n, self.m = n, m
        self._cuts = np.cumsum([1, m, m * n, n, n * n])
        # evaluated through CasADi's buffer interface: no conversion of arguments or results
        # (converting numpy arrays to CasADi matrices costs several times the evaluation)
        self._in = np.zeros(inputs.shape[0])
        self._out = np.zeros(int(self._cuts[-1]))
        self._buffer, self._call = self._parts.buffer()
        self._buffer.set_arg(0, memoryview(self._in))
        self._buffer.set_res(0, memoryview(self._out))
        self._n_p = p.shape[0]
        self.eval_time = 0.0  # seconds spent evaluating the NLP's functions, in all solves
        self._last = None  # the last evaluation's (f, g, J, grad, H), for the inputs in self._in

    def _eval(self, z, p, lam):
        """f, g, J, grad f and the Hessian of the Lagrangian at (z, p, lam); the last evaluation
        again where its inputs are the same (a Newton run that starts where the one before
        ended, with no multiplier changed). The function is pure: the memory changes no result."""
        n, m, n_p = self.n, self.m, self._n_p
        if (self._last is not None and np.array_equal(self._in[:n], z) and np.array_equal(self._in[n + n_p:], lam)
                and np.array_equal(self._in[n:n + n_p], p)):
            return self._last
        self._last = None  # until this evaluation has succeeded (a Ctrl-C inside it, say)
        self._in[:n], self._in[n:n + n_p], self._in[n + n_p:] = z, p, lam
        t0 = time.perf_counter()
        self._call()
        self.eval_time += time.perf_counter() - t0  # the model's own cost (a benchmark reads it)
        out = self._out.copy()
        a, b, c, d, _ = self._cuts
        self._last = float(out[0]), out[a:b], out[b:c].reshape(n, m).T, out[c:d], out[d:].reshape(n, n)
        return self._last

    def solve(self, z0, lam_g0, lam_x0, lbx, ubx, lbg, ubg, p) -> NewtonResult | None:
        """The verified KKT point near (z0, lam_g0, lam_x0) for these bounds and parameters, or
        None (then solve with Ipopt)."""
        t0 = time.perf_counter()
        n, m = self.n, self.m
        if len(lam_g0) != m or len(lam_x0) != n:
            return None
        z = np.clip(z0, lbx, ubx)
        # active sets: +1 at the upper bound, -1 at the lower one, 0 inactive. A start's row is
        # active where it carries a multiplier that matters (an interior point leaves tiny
        # multipliers on every row): above ACTIVE relative to the largest
        big = ACTIVE * max(1e-3, float(np.max(np.abs(lam_g0), initial=0.0)))
        rows = np.where(lam_g0 > big, 1, np.where(lam_g0 < -big, -1, 0))
        rows[(lbg == ubg)] = 1  # equalities (the exit-angle ties): always active
        rows[((rows == 1) & ~np.isfinite(ubg)) | ((rows == -1) & ~np.isfinite(lbg))] = 0
        big_x = ACTIVE * max(1e-3, float(np.max(np.abs(lam_x0), initial=0.0)))
        bounds = np.where(lam_x0 > big_x, 1, np.where(lam_x0 < -big_x, -1, 0))
        bounds[z0 >= ubx] = 1
        bounds[z0 <= lbx] = -1  # outside a new bound (a child's box): on it
        bounds[lbx == ubx] = 1
        lam = np.where(rows != 0, lam_g0, 0.0)
        iterations = 0
        J = self._eval(z, p, lam)[2]
        for _ in range(MAX_CHANGES + 1):
            self._independent(J, lam, lam_x0, rows, bounds, lbg, ubg, lbx, ubx)  # J of the current point
            lam[rows == 0] = 0.0
            z[bounds == 1] = ubx[bounds == 1]
            z[bounds == -1] = lbx[bounds == -1]
            state = self._newton(z, lam, rows, bounds, lbg, ubg, p)
            if state is None:
                return None
            z, lam, f, g, J, grad, H, its = state
            iterations += its
            lam_x = np.where(bounds != 0, -(grad + J.T @ lam), 0.0)
            change = self._violation(z, lam, lam_x, g, rows, bounds, lbx, ubx, lbg, ubg)
            if change is None:
                if not self._is_minimum(H, J, rows, bounds):
                    return None
                return NewtonResult(z, lam, lam_x, f, iterations, time.perf_counter() - t0)
            kind, index, side = change
            if side != 0:  # a constraint to add: if it depends on the active ones, one must go
                blocking = self._blocking(J, lam, lam_x, rows, bounds, lbg, ubg, lbx, ubx, kind, index, side)
                if blocking is False:
                    return None
                if blocking is not None:
                    drop_kind, drop = blocking
                    if drop_kind == "row":
                        rows[drop], lam[drop] = 0, 0.0
                    else:
                        bounds[drop] = 0
            if kind == "row":
                rows[index] = side
                if side == 0:
                    lam[index] = 0.0
            else:
                bounds[index] = side
        return None

    @staticmethod
    def _independent(J, lam, lam_x, rows, bounds, lbg, ubg, lbx, ubx) -> None:
        """Make the active constraints' normals linearly independent (in place): a degenerate
        start, e.g. trench_width active while B sits on its own lower bound at the same value,
        keeps the equalities, then rows, then variable bounds, each by the size of its
        multiplier, and lets go of what depends on those kept (a row kept holds its variable).
        One QR factorisation of the normals in that order tells the usual case, independent
        normals, in one call."""
        n = J.shape[1]
        active_rows, active_bounds = np.flatnonzero(rows), np.flatnonzero(bounds)
        if len(active_rows) + len(active_bounds) <= 1:
            return
        eq_r = lbg[active_rows] == ubg[active_rows]
        eq_b = lbx[active_bounds] == ubx[active_bounds]
        kinds = np.concatenate([np.zeros(len(active_rows), int), np.ones(len(active_bounds), int)])
        index = np.concatenate([active_rows, active_bounds])
        rank_key = np.concatenate([np.where(eq_r, 0, 1), np.where(eq_b, 0, 2)])
        size = np.concatenate([np.abs(lam[active_rows]), np.abs(lam_x[active_bounds])])
        order = np.lexsort((-size, rank_key))
        normals = np.zeros((n, len(order)))
        is_row = kinds[order] == 0
        normals[:, is_row] = J[index[order[is_row]]].T
        bound_cols = np.flatnonzero(~is_row)
        normals[index[order[bound_cols]], bound_cols] = 1.0
        tiny = 1e-10 * np.maximum(1.0, np.sqrt(np.einsum("ij,ij->j", normals, normals)))
        if len(order) <= n and np.all(np.abs(np.diagonal(lapack.dgeqrf(normals)[0])) > tiny):
            return  # independent already (the usual case): one Householder QR says so
        # Gram-Schmidt in that order (after a dependent column, QR's later diagonal entries are
        # only lower bounds of the residuals)
        basis = np.zeros((0, n))
        for col, k in enumerate(order):
            v = normals[:, col]
            if basis.shape[0]:
                v = v - basis.T @ (basis @ v)
            residual = np.linalg.norm(v)
            if residual <= tiny[col]:
                if rank_key[k] != 0:
                    (rows if kinds[k] == 0 else bounds)[index[k]] = 0
                continue
            basis = np.vstack([basis, v / residual])

    @staticmethod
    def _blocking(J, lam, lam_x, rows, bounds, lbg, ubg, lbx, ubx, kind, index, side):
        """The active constraint that must leave when constraint (kind, index) enters on `side`
        and its normal depends linearly on the active ones' (the dual ratio test of an active-set
        method): None if it is independent, False if no inequality can leave."""
        n = J.shape[1]
        act_rows, act_bounds = np.flatnonzero(rows), np.flatnonzero(bounds)
        if not len(act_rows) + len(act_bounds):
            return None
        N = np.zeros((n, len(act_rows) + len(act_bounds)))
        N[:, :len(act_rows)] = (rows[act_rows, None] * J[act_rows]).T
        N[act_bounds, len(act_rows) + np.arange(len(act_bounds))] = bounds[act_bounds]
        multipliers = np.concatenate([rows[act_rows] * lam[act_rows], bounds[act_bounds] * lam_x[act_bounds]])
        inequality = np.concatenate([lbg[act_rows] != ubg[act_rows], lbx[act_bounds] != ubx[act_bounds]])
        names = [("row", int(i)) for i in act_rows] + [("bound", int(j)) for j in act_bounds]
        if kind == "row":
            entering = side * J[index]
        else:
            entering = np.zeros(n)
            entering[index] = side
        if N.shape[1] <= N.shape[0]:  # independent columns (see _independent): QR least squares
            _, solution, info = lapack.dgels(N, entering[:, None])
            alpha = solution[: N.shape[1], 0] if info == 0 else np.full(N.shape[1], np.nan)
        else:
            alpha = np.linalg.lstsq(N, entering, rcond=1e-12)[0]
        if not np.all(np.isfinite(alpha)):
            return False
        if np.linalg.norm(N @ alpha - entering) > 1e-9 * max(1.0, np.linalg.norm(entering)):
            return None  # independent: it can simply join
        leaving = inequality & (alpha > 1e-12)
        if not leaving.any():
            return False
        ratio = np.where(leaving, multipliers / np.where(leaving, alpha, 1.0), np.inf)
        return names[int(np.argmin(ratio))]

    def _newton(self, z, lam, rows, bounds, lbg, ubg, p):
        free = bounds == 0
        act = np.flatnonzero(rows != 0)
        target = np.where(rows == 1, ubg, lbg)[act]
        a = len(act)
        previous = np.inf
        for its in range(MAX_NEWTON + 1):
            f, g, J, grad, H = self._eval(z, p, lam)
            if its == 0:
                # a free variable that nothing active, no curvature and no gradient touches (T_act
                # and X1 while mass is minimised) makes the system singular: it keeps its value
                # in the step (stationarity in it is checked at the end, every row by the caller)
                touched = (H != 0.0).any(axis=0) | (grad != 0.0) | (J[act] != 0.0).any(axis=0)
                step_vars = np.flatnonzero(free & touched)
                k = len(step_vars)
                K = np.zeros((k + a, k + a))
            JA = J[act]  # the active rows, every column
            lam_a = lam[act]
            JA_free = JA[:, step_vars]
            r_d = grad[step_vars] + JA_free.T @ lam_a
            r_p = g[act] - target
            scale_d = max(1.0, float(np.abs(lam_a).sum()) / (100.0 * a)) if a else 1.0
            size = max(np.abs(r_d).max(initial=0.0) / scale_d, np.abs(r_p).max(initial=0.0))
            if not np.isfinite(size):
                return None
            if size <= TOL:
                # stationary in every free variable, the ones held still included (their gradient
                # vanished where the step began, not necessarily where it ended)
                held = grad[free] + JA[:, free].T @ lam_a
                if np.abs(held).max(initial=0.0) / scale_d > TOL:
                    return None
                return z, lam, f, g, J, grad, H, its
            if its == MAX_NEWTON or (its >= 2 and size > 0.5 * previous):
                return None  # not converging quadratically: not this active set's neighbourhood
            previous = size
            K[:k, :k] = H[np.ix_(step_vars, step_vars)]
            K[:k, k:] = JA_free.T
            K[k:, :k] = JA_free
            rhs = -np.concatenate([r_d, r_p])
            step = self._step(K, rhs)
            if step is None:
                return None
            z = z.copy()
            z[step_vars] += step[:k]
            lam = lam.copy()
            lam[act] += step[k:]
        return None

    @staticmethod
    def _step(K, rhs):
        """The Newton step K step = rhs; least squares where K is singular: the minimum-norm step
        along a direction the optimum does not fix (the point must still verify). None outside
        the model's domain."""
        _, _, step, info = lapack.dgesv(K, rhs)
        if info == 0 and np.all(np.isfinite(step)) and \
                np.abs(K @ step - rhs).max(initial=0.0) <= 1e-9 * max(1.0, np.abs(rhs).max(initial=0.0)):
            return step
        if not (np.all(np.isfinite(K)) and np.all(np.isfinite(rhs))):
            return None  # outside the model's domain: Ipopt's business
        try:
            step = np.linalg.lstsq(K, rhs, rcond=1e-12)[0]
        except np.linalg.LinAlgError:
            return None
        return step if np.all(np.isfinite(step)) else None

    @staticmethod
    def _violation(z, lam, lam_x, g, rows, bounds, lbx, ubx, lbg, ubg):
        """The worst departure from the KKT conditions, as the active-set change that mends it:
        ("row" | "bound", index, new side), or None when the point verifies."""
        inequality = (rows != 0) & (lbg != ubg)
        wrong = np.where(inequality, -rows * lam, -np.inf)  # > 0: on the wrong side
        bound_wrong = np.where((bounds != 0) & (lbx != ubx), -bounds * lam_x, -np.inf)
        worst_row, worst_bound = int(np.argmax(wrong)), int(np.argmax(bound_wrong))
        if max(wrong[worst_row], bound_wrong[worst_bound]) > SIGN_TOL:
            if wrong[worst_row] >= bound_wrong[worst_bound]:
                return "row", worst_row, 0
            return "bound", worst_bound, 0
        over = np.where(rows == 0, np.maximum(g - ubg, lbg - g), -np.inf)
        span = np.maximum(1.0, np.maximum(np.abs(lbx), np.abs(ubx)))
        out = np.where(bounds == 0, np.maximum(z - ubx, lbx - z) / span, -np.inf)
        i, j = int(np.argmax(over)), int(np.argmax(out))
        if max(over[i], out[j]) > TOL:
            if over[i] >= out[j]:
                return "row", i, 1 if g[i] > ubg[i] else -1
            return "bound", j, 1 if z[j] > ubx[j] else -1
        return None

    @staticmethod
    def _is_minimum(H, J, rows, bounds) -> bool:
        """The Hessian of the Lagrangian is positive semidefinite on the null space of the active
        rows, in the free variables (a flat direction is a set of equal optima, not a saddle)."""
        free = bounds == 0
        Hf = H[free][:, free]
        if Hf.size == 0:
            return True
        JA = J[rows != 0][:, free]
        if JA.size:
            _, s, vt, info = lapack.dgesdd(JA, full_matrices=1)
            if info != 0:
                return False
            rank = int(np.sum(s > 1e-10 * max(1.0, s[0])))
            Z = vt[rank:].T
        else:
            Z = np.eye(Hf.shape[0])
        if Z.shape[1] == 0:
            return True
        reduced = Z.T @ Hf @ Z
        # the smallest eigenvalue above -c: reduced + c I is positive definite (Cholesky)
        c = 1e-8 * max(1.0, float(np.abs(Hf).max()))
        _, info = lapack.dpotrf(0.5 * (reduced + reduced.T) + c * np.eye(reduced.shape[0]))
        return info == 0 and bool(np.all(np.isfinite(reduced)))  # LAPACK factors NaN without a word
