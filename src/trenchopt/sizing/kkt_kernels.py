"""The active-set Newton re-solve (kkt.py), compiled by numba.

A warm re-solve of the sizing NLP is a few Newton steps and active-set changes on a system of
some thirty unknowns: each step is tiny, so what a plain numpy version costs is numpy's own
per-call overhead (about 200 calls a re-solve, 1-2 us each), and a Python loop around compiled
steps the loop's own (a dispatch of 1 us and more a call, a dozen calls a Newton iteration, a
copy of each evaluation). Here the whole re-solve (``solve``) is one compiled call: it
evaluates the model by calling a C function at an address, which writes the evaluation into
arrays the call was given.

Where the model is compiled (compiled.py), the kernel calls CasADi's generated C function
itself (``evaluate``'s DIRECT mode, an address and its argument, result and work arrays in
`call`), timing each call with clock_gettime: no Python runs inside a re-solve, where the
callback into Python and back cost about 2 us an evaluation, five times the compiled model's
own. The interpreter (no compiler) is evaluated through the callback (CALLBACK mode).

The conventions are kkt.py's: an active set is a vector of +1 (at the upper bound), -1 (at
the lower one) and 0 (inactive), over the rows (``rows``) and over the variables' bounds
(``bounds``); a change of the active set is (kind, index, side) with kind ROW or BOUND, and
NONE where there is none. Compiled once per machine and cached beside this file (numba's
cache), so that a later process loads it in a fraction of a second.
"""
from __future__ import annotations

import ctypes
import signal
import threading
import time

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

# numba caches a kernel by its own file: a change to dense.py alone leaves these kernels on the old
# functions (remove this package's __pycache__)
from .dense import cholesky, congruence, lstsq, lu_solve, mat_t_vec, mat_vec, svd

TOL = 1e-10  # stationarity and active rows (scaled), as Ipopt's tol
ACTIVE = 1e-6  # |multiplier| above this (relative to the largest): the row of a start is active
SIGN_TOL = 1e-9  # a multiplier this far on the wrong side is still zero
MAX_NEWTON = 8
SINGULAR = 1e-14  # an LU pivot this small against the largest entry: the Newton system is singular
ROUNDOFF = 1e-12  # a derivative this small against the largest of its kind is rounding (newton_setup)
NONE, ROW, BOUND, INVALID = -1, 0, 1, -2
CONVERGED, STEPPED, FAILED, ERROR = 1, 0, -1, -2  # of Newton's steps; ERROR: an evaluation failed
FOUND, NOT_FOUND, EVALUATION_FAILED = 1, 0, -1  # of solve: verified, not (then Ipopt), an error
# `call` (an int64 array) says how the model is evaluated: its MODE, the FUNCTION's address,
# in DIRECT mode the addresses of its argument (ARG) and result (RES) pointer arrays and its
# integer (IW) and real (W) work, clock_gettime's (CLOCK) and its clock (CLOCK_ID); the
# NANOSECONDS spent in its calls add up there
MODE, FUNCTION, ARG, RES, IW, W, CLOCK, CLOCK_ID, NANOSECONDS = range(9)
CALL_SIZE = 9
CALLBACK_MODE, DIRECT = 0, 1  # int f(void) that evaluates and marks `valid` itself; CasADi's C function
FAILED_DIRECT = -1  # valid[0] after a DIRECT call that returned an error


@intrinsic
def _call(typingctx, address):
    """Call the C function ``int f(void)`` at `address` (an integer): its result (which
    ``evaluate`` does not read: see there)."""
    if not isinstance(address, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        function = ir.FunctionType(ir.IntType(32), [])
        return builder.call(builder.inttoptr(args[0], function.as_pointer()), [])
    return types.int32(address), codegen


@intrinsic
def _call_function(typingctx, address, arg, res, iw, w):
    """Call CasADi's generated ``int f(const double** arg, double** res, long long* iw, double* w,
    int mem)`` at `address` with these addresses (integers) and memory 0: its result, 0 where
    it succeeded."""
    if not all(isinstance(a, types.Integer) for a in (address, arg, res, iw, w)):
        return None

    def codegen(context, builder, signature, args):
        pointer = ir.IntType(8).as_pointer()
        function = ir.FunctionType(ir.IntType(32), [pointer, pointer, pointer, pointer, ir.IntType(32)])
        arguments = [builder.inttoptr(a, pointer) for a in args[1:]] + [ir.Constant(ir.IntType(32), 0)]
        return builder.call(builder.inttoptr(args[0], function.as_pointer()), arguments)
    return types.int32(address, arg, res, iw, w), codegen


@intrinsic
def _now(typingctx, address, clock_id):
    """The time in nanoseconds of clock `clock_id` by ``int clock_gettime(int, struct timespec*)``
    at `address` (a timespec: two 64-bit integers, seconds and nanoseconds)."""
    if not (isinstance(address, types.Integer) and isinstance(clock_id, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        i32, i64 = ir.IntType(32), ir.IntType(64)
        spec = cgutils.alloca_once(builder, ir.ArrayType(i64, 2))
        function = ir.FunctionType(i32, [i32, spec.type])
        builder.call(builder.inttoptr(args[0], function.as_pointer()), [builder.trunc(args[1], i32), spec])
        zero, one = ir.Constant(i32, 0), ir.Constant(i32, 1)
        seconds, nanoseconds = builder.load(builder.gep(spec, [zero, zero])), builder.load(builder.gep(spec, [zero, one]))
        return builder.add(builder.mul(seconds, ir.Constant(i64, 1_000_000_000)), nanoseconds)
    return types.int64(address, clock_id), codegen


@njit(cache=True)
def evaluate(call, inputs, valid, z, p, lam) -> bool:
    """The model evaluated at (z, p, lam) into its arrays as `call` says (its inputs `inputs`):
    False where the evaluation failed. In CALLBACK mode the function sets valid[0] to 1 once
    the evaluation is in the arrays, and nothing else says it succeeded: a Ctrl-C that Python
    delivers as a ctypes callback is entered, before the callback's own code runs, leaves its
    result undefined. In DIRECT mode CasADi's function says so by its result (FAILED_DIRECT in
    valid[0] where it failed). The last evaluation stands where its inputs were these and it
    succeeded."""
    if stage(inputs, z, p, lam) and valid[0] == 1:
        return True
    valid[0] = 0
    if call[MODE] == DIRECT:
        t0 = _now(call[CLOCK], call[CLOCK_ID])
        status = _call_function(call[FUNCTION], call[ARG], call[RES], call[IW], call[W])
        call[NANOSECONDS] += _now(call[CLOCK], call[CLOCK_ID]) - t0
        valid[0] = 1 if status == 0 else FAILED_DIRECT
    else:
        _call(call[FUNCTION])
    return valid[0] == 1


@njit(cache=True)
def solve(call, inputs, valid, f, g, J, grad, H, z0, lam_g0, lam_x0, lbx, ubx, lbg, ubg, p, max_changes,
          z_out, lam_g_out, lam_x_out):
    """The verified KKT point near (z0, lam_g0, lam_x0) for these bounds and parameters, by
    Newton on an active set and up to `max_changes` changes of it (kkt.py's method): (FOUND,
    f, iterations) with the point and its multipliers written into z_out, lam_g_out and
    lam_x_out, or (NOT_FOUND | EVALUATION_FAILED, 0.0, iterations). The model is evaluated into
    the arrays f, g, J, grad and H as `call` says (evaluate). Only numbers come back: no
    array is made into a Python object on the way out, where numba runs Python code (a Ctrl-C
    delivered there became a SystemError)."""
    z, rows, bounds, lam = start_sets(z0, lam_g0, lam_x0, lbx, ubx, lbg, ubg)
    lam_x = np.zeros(len(lam_x0))
    iterations = 0
    if not evaluate(call, inputs, valid, z, p, lam):
        return EVALUATION_FAILED, 0.0, iterations
    for _ in range(max_changes + 1):
        independent(J, lam, lam_x0, rows, bounds, lbg, ubg, lbx, ubx)  # J of the current point
        hold(z, lam, rows, bounds, lbx, ubx)
        done, z, lam, its = _newton(call, inputs, valid, g, J, grad, H, z, lam, rows, bounds, lbg, ubg, p)
        if done != CONVERGED:
            return (EVALUATION_FAILED if done == ERROR else NOT_FOUND), 0.0, iterations
        iterations += its
        lam_x = bound_multipliers(grad, J, lam, bounds)
        kind, index, side = violation(z, lam, lam_x, g, rows, bounds, lbx, ubx, lbg, ubg)
        if kind == INVALID:
            return NOT_FOUND, 0.0, iterations
        if kind == NONE:
            if not is_minimum(H, J, rows, bounds):
                return NOT_FOUND, 0.0, iterations
            z_out[:], lam_g_out[:], lam_x_out[:] = z, lam, lam_x
            return FOUND, f[0], iterations
        if side != 0:  # a constraint to add: if it depends on the active ones, one must go
            found, drop_kind, drop = blocking(J, lam, lam_x, rows, bounds, lbg, ubg, lbx, ubx, kind, index, side)
            if found < 0:
                return NOT_FOUND, 0.0, iterations
            if found > 0:
                if drop_kind == ROW:
                    rows[drop], lam[drop] = 0, 0.0
                else:
                    bounds[drop] = 0
        if kind == ROW:
            rows[index] = side
            if side == 0:
                lam[index] = 0.0
        else:
            bounds[index] = side
    return NOT_FOUND, 0.0, iterations


@njit(cache=True)
def _newton(call, inputs, valid, g, J, grad, H, z, lam, rows, bounds, lbg, ubg, p):
    """Newton's method on the KKT system of this active set from (z, lam): (CONVERGED, z, lam,
    iterations) with the evaluation at that point in the arrays, (FAILED, ...), or (ERROR, ...)
    where an evaluation failed."""
    free = bounds == 0
    z, lam = z.copy(), lam.copy()  # moved in place by the steps
    if not evaluate(call, inputs, valid, z, p, lam):
        return ERROR, z, lam, 0
    act, target, step_vars = newton_setup(free, rows, lbg, ubg, J, grad, H)
    previous = np.inf
    for its in range(MAX_NEWTON + 1):
        if its > 0 and not evaluate(call, inputs, valid, z, p, lam):
            return ERROR, z, lam, its
        done, previous = newton_step(z, lam, g, J, grad, H, act, target, step_vars, free, its, previous)
        if done != STEPPED:
            return done, z, lam, its
    return FAILED, z, lam, MAX_NEWTON


@njit(cache=True)
def start_sets(z0, lam_g0, lam_x0, lbx, ubx, lbg, ubg):
    """The start's point in the bounds, its active sets and multipliers. A start's row is active
    where it carries a multiplier that matters (an interior point leaves tiny multipliers on
    every row): above ACTIVE relative to the largest; an equality always; a variable outside a
    new bound (a child's box) is on it."""
    z = np.minimum(np.maximum(z0, lbx), ubx)
    rows = _signs(lam_g0)
    for i in range(len(rows)):
        if lbg[i] == ubg[i]:
            rows[i] = 1  # equalities (the exit-angle ties)
        if (rows[i] == 1 and not np.isfinite(ubg[i])) or (rows[i] == -1 and not np.isfinite(lbg[i])):
            rows[i] = 0
    bounds = _signs(lam_x0)
    for j in range(len(bounds)):
        if z0[j] >= ubx[j]:
            bounds[j] = 1
        if z0[j] <= lbx[j]:
            bounds[j] = -1
        if lbx[j] == ubx[j]:
            bounds[j] = 1
    lam = np.zeros(len(rows))
    for i in range(len(rows)):
        if rows[i] != 0:
            lam[i] = lam_g0[i]
    return z, rows, bounds, lam


@njit(cache=True)
def _signs(multipliers):
    """+1, -1 or 0 by each multiplier's sign where it exceeds ACTIVE of the largest (at least
    1e-3): the constraint of a start is active where its multiplier matters."""
    big = 1e-3
    for v in multipliers:
        big = max(big, abs(v))
    big *= ACTIVE
    signs = np.zeros(len(multipliers), np.int64)
    for i in range(len(multipliers)):
        if multipliers[i] > big:
            signs[i] = 1
        elif multipliers[i] < -big:
            signs[i] = -1
    return signs


@njit(cache=True)
def stage(inputs, z, p, lam) -> bool:
    """True where the vector `inputs` is z, then p, then lam already (the last evaluation's
    inputs are these); else it is made so, and False."""
    n, n_p = len(z), len(p)
    same = True
    for j in range(n):
        same = same and inputs[j] == z[j]
    for j in range(n_p):
        same = same and inputs[n + j] == p[j]
    for j in range(len(lam)):
        same = same and inputs[n + n_p + j] == lam[j]
    if not same:
        inputs[:n] = z
        inputs[n:n + n_p] = p
        inputs[n + n_p:] = lam
    return same


@njit(cache=True)
def hold(z, lam, rows, bounds, lbx, ubx):
    """In place: no multiplier on an inactive row, every variable of an active bound on it."""
    for i in range(len(rows)):
        if rows[i] == 0:
            lam[i] = 0.0
    for j in range(len(bounds)):
        if bounds[j] == 1:
            z[j] = ubx[j]
        elif bounds[j] == -1:
            z[j] = lbx[j]


@njit(cache=True)
def independent(J, lam, lam_x, rows, bounds, lbg, ubg, lbx, ubx):
    """Make the active constraints' normals linearly independent (in place): a degenerate
    start, e.g. trench_width active while B sits on its own lower bound at the same value,
    keeps the equalities, then rows, then variable bounds, each by the size of its
    multiplier, and lets go of what depends on those kept (a row kept holds its variable)."""
    n = J.shape[1]
    active_rows, active_bounds = np.flatnonzero(rows), np.flatnonzero(bounds)
    a_r, a_b = len(active_rows), len(active_bounds)
    total = a_r + a_b
    if total <= 1:
        return
    kinds = np.zeros(total, np.int64)
    index = np.zeros(total, np.int64)
    rank_key = np.zeros(total, np.int64)
    size = np.zeros(total)
    for c in range(a_r):
        i = active_rows[c]
        index[c], rank_key[c], size[c] = i, 0 if lbg[i] == ubg[i] else 1, abs(lam[i])
    for c in range(a_b):
        j = active_bounds[c]
        kinds[a_r + c], index[a_r + c] = 1, j
        rank_key[a_r + c], size[a_r + c] = 0 if lbx[j] == ubx[j] else 2, abs(lam_x[j])
    by_size = np.argsort(-size, kind="mergesort")  # stable: by rank, then by size, then as listed
    order = by_size[np.argsort(rank_key[by_size], kind="mergesort")]
    normals = np.zeros((n, total))
    for col in range(total):
        k = order[col]
        if kinds[k] == 0:
            normals[:, col] = J[index[k]]
        else:
            normals[index[k], col] = 1.0
    # Gram-Schmidt in that order: a column whose part outside the span of those kept before
    # it is below 1e-10 of its length depends on them
    basis = np.zeros((total, n))
    kept = 0
    for col in range(total):
        k = order[col]
        v = normals[:, col].copy()
        if kept:
            v = v - mat_t_vec(basis[:kept], mat_vec(basis[:kept], v))
        residual = np.sqrt(np.sum(v ** 2))
        if residual <= 1e-10 * max(1.0, np.sqrt(np.sum(normals[:, col] ** 2))):
            if rank_key[k] != 0:
                if kinds[k] == 0:
                    rows[index[k]] = 0
                else:
                    bounds[index[k]] = 0
            continue
        basis[kept] = v / residual
        kept += 1


@njit(cache=True)
def newton_setup(free, rows, lbg, ubg, J, grad, H):
    """The active rows, their targets, and the variables that step: a free variable that
    nothing active, no curvature and no gradient touches (T_act and X1 while mass is
    minimised) makes the system singular, so it keeps its value in the step (stationarity in
    it is checked at the end, every row by the caller). An entry below ROUNDOFF of the
    largest of its kind (gradient, Hessian, or its row of J) touches nothing: at relaxations
    of the exact reference front m's are 1e-18 in the Hessian (largest 0.3) and 1e-16 in
    down_thrust.up's row (largest 2.8), rounding of terms that cancel, and the LU solve of
    the then singular system stepped m by that rounding over a pivot of 1e-16 (0.9 of m's
    range, and 1e15), onto rows it broke: Newton failed there, and with it the interior
    point's optimum, which then went to Ipopt."""
    act = np.flatnonzero(rows != 0)
    target = np.empty(len(act))
    for c in range(len(act)):
        target[c] = ubg[act[c]] if rows[act[c]] == 1 else lbg[act[c]]
    n = len(free)
    slope = ROUNDOFF * np.max(np.abs(grad)) if n else 0.0
    curvature = ROUNDOFF * np.max(np.abs(H)) if n else 0.0
    normal = np.zeros(len(act))
    for c in range(len(act)):
        normal[c] = ROUNDOFF * np.max(np.abs(J[act[c]])) if n else 0.0
    touched = np.zeros(n, np.bool_)
    for j in range(n):
        touched[j] = abs(grad[j]) > slope
        for i in range(n):
            if abs(H[i, j]) > curvature:
                touched[j] = True
        for c in range(len(act)):
            if abs(J[act[c], j]) > normal[c]:
                touched[j] = True
    step_vars = np.flatnonzero(free & touched)
    return act, target, step_vars


@njit(cache=True)
def newton_step(z, lam, g, J, grad, H, act, target, step_vars, free, its, previous):
    """One Newton iteration on the KKT system of the active rows `act` at (z, lam):
    (CONVERGED, size) where it holds (z, lam unchanged), (STEPPED, size) with z, lam moved in
    place, or (FAILED, size): not finite, a held variable not stationary, no longer converging
    quadratically (not this active set's neighbourhood), or no step."""
    a, k = len(act), len(step_vars)
    lam_a = lam[act]
    JA = J[act]  # the active rows, every column
    stationarity = grad + mat_t_vec(JA, lam_a)
    r_d = stationarity[step_vars]
    r_p = g[act] - target
    scale_d = max(1.0, np.sum(np.abs(lam_a)) / (100.0 * a)) if a else 1.0
    size = max(np.max(np.abs(r_d)) / scale_d if k else 0.0, np.max(np.abs(r_p)) if a else 0.0)
    if not (np.isfinite(size) and np.all(np.isfinite(r_d)) and np.all(np.isfinite(r_p))):
        return FAILED, size  # outside the model's domain (max() passes over a NaN)
    if size <= TOL:
        # stationary in every free variable, the ones held still included (their gradient
        # vanished where the step began, not necessarily where it ended)
        for j in range(len(free)):
            if free[j] and abs(stationarity[j]) / scale_d > TOL:
                return FAILED, size
        return CONVERGED, size
    if its == MAX_NEWTON or (its >= 2 and size > 0.5 * previous):
        return FAILED, size
    K = np.zeros((k + a, k + a))
    for p in range(k):
        for q in range(k):
            K[p, q] = H[step_vars[p], step_vars[q]]
        for c in range(a):
            K[p, k + c] = JA[c, step_vars[p]]
            K[k + c, p] = JA[c, step_vars[p]]
    rhs = np.empty(k + a)
    rhs[:k] = -r_d
    rhs[k:] = -r_p
    ok, step = linear_step(K, rhs)
    if not ok:
        return FAILED, size
    for p in range(k):
        z[step_vars[p]] += step[p]
    for c in range(a):
        lam[act[c]] += step[k + c]
    return STEPPED, size


@njit(cache=True)
def linear_step(K, rhs):
    """(True, step) with K step = rhs; least squares where K is singular: the minimum-norm step
    along a direction the optimum does not fix (the point must still verify). False outside
    the model's domain. Singular is to SINGULAR, not only a pivot of exactly zero: there the
    LU solution is finite, passes the residual's check (LU is backward stable) and is rounding
    blown up along the flat direction, a step of 0.1 from a residual of 1e-10 measured, after
    which Newton converged or stalled by chance."""
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(rhs))):
        return False, rhs  # outside the model's domain: Ipopt's business
    scale = max(1.0, np.max(np.abs(rhs))) if len(rhs) else 1.0
    solved, step = lu_solve(K, rhs, SINGULAR)
    if solved and np.all(np.isfinite(step)) and (len(rhs) == 0 or np.max(np.abs(mat_vec(K, step) - rhs)) <= 1e-9 * scale):
        return True, step
    solved, step = lstsq(K, rhs, 1e-12)  # singular: least squares
    return solved and np.all(np.isfinite(step)), step


@njit(cache=True)
def bound_multipliers(grad, J, lam, bounds):
    """The variables' bound multipliers that make the Lagrangian stationary (0 off bound)."""
    stationarity = grad + mat_t_vec(J, lam)
    return np.where(bounds != 0, -stationarity, 0.0)


@njit(cache=True)
def violation(z, lam, lam_x, g, rows, bounds, lbx, ubx, lbg, ubg):
    """The worst departure from the KKT conditions, as the active-set change that mends it:
    (ROW | BOUND, index, new side), (NONE, 0, 0) when the point verifies, or (INVALID, 0, 0)
    where a row, a variable or a multiplier is not a number (outside the model's domain)."""
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(z)) and np.all(np.isfinite(lam))
            and np.all(np.isfinite(lam_x))):
        return INVALID, 0, 0
    worst_row, wrong_row = 0, -np.inf
    for i in range(len(rows)):
        w = -rows[i] * lam[i] if rows[i] != 0 and lbg[i] != ubg[i] else -np.inf
        if w > wrong_row:
            worst_row, wrong_row = i, w
    worst_bound, wrong_bound = 0, -np.inf
    for j in range(len(bounds)):
        w = -bounds[j] * lam_x[j] if bounds[j] != 0 and lbx[j] != ubx[j] else -np.inf
        if w > wrong_bound:
            worst_bound, wrong_bound = j, w
    if max(wrong_row, wrong_bound) > SIGN_TOL:
        if wrong_row >= wrong_bound:
            return ROW, worst_row, 0
        return BOUND, worst_bound, 0
    i_over, over = 0, -np.inf
    for i in range(len(rows)):
        v = max(g[i] - ubg[i], lbg[i] - g[i]) if rows[i] == 0 else -np.inf
        if v > over:
            i_over, over = i, v
    j_out, out = 0, -np.inf
    for j in range(len(bounds)):
        span = max(1.0, max(abs(lbx[j]), abs(ubx[j])))
        v = max(z[j] - ubx[j], lbx[j] - z[j]) / span if bounds[j] == 0 else -np.inf
        if v > out:
            j_out, out = j, v
    if max(over, out) > TOL:
        if over >= out:
            return ROW, i_over, 1 if g[i_over] > ubg[i_over] else -1
        return BOUND, j_out, 1 if z[j_out] > ubx[j_out] else -1
    return NONE, 0, 0


@njit(cache=True)
def blocking(J, lam, lam_x, rows, bounds, lbg, ubg, lbx, ubx, kind, index, side):
    """The active constraint that must leave when constraint (kind, index) enters on `side`
    and its normal depends linearly on the active ones' (the dual ratio test of an active-set
    method): (1, kind, index) of the one to leave, (0, ., .) if the entering one is
    independent, (-1, ., .) if no inequality can leave."""
    n = J.shape[1]
    act_rows, act_bounds = np.flatnonzero(rows), np.flatnonzero(bounds)
    a_r, a_b = len(act_rows), len(act_bounds)
    if a_r + a_b == 0:
        return 0, NONE, 0
    N = np.zeros((n, a_r + a_b))
    multipliers = np.zeros(a_r + a_b)
    inequality = np.zeros(a_r + a_b, np.bool_)
    for c in range(a_r):
        i = act_rows[c]
        N[:, c] = rows[i] * J[i]
        multipliers[c], inequality[c] = rows[i] * lam[i], lbg[i] != ubg[i]
    for c in range(a_b):
        j = act_bounds[c]
        N[j, a_r + c] = bounds[j]
        multipliers[a_r + c], inequality[a_r + c] = bounds[j] * lam_x[j], lbx[j] != ubx[j]
    entering = np.zeros(n)
    if kind == ROW:
        entering[:] = side * J[index]
    else:
        entering[index] = side
    solved, alpha = lstsq(N, entering, 1e-12)
    if not (solved and np.all(np.isfinite(alpha))):
        return -1, NONE, 0
    if np.sqrt(np.sum((mat_vec(N, alpha) - entering) ** 2)) > 1e-9 * max(1.0, np.sqrt(np.sum(entering ** 2))):
        return 0, NONE, 0  # independent: it can simply join
    best, leave = np.inf, -1
    for c in range(a_r + a_b):
        if inequality[c] and alpha[c] > 1e-12 and multipliers[c] / alpha[c] < best:
            best, leave = multipliers[c] / alpha[c], c
    if leave < 0:
        return -1, NONE, 0
    if leave < a_r:
        return 1, ROW, act_rows[leave]
    return 1, BOUND, act_bounds[leave - a_r]


@njit(cache=True)
def is_minimum(H, J, rows, bounds) -> bool:
    """The Hessian of the Lagrangian is positive semidefinite on the null space of the active
    rows, in the free variables (a flat direction is a set of equal optima, not a saddle)."""
    free = np.flatnonzero(bounds == 0)
    nf = len(free)
    if nf == 0:
        return True
    Hf = np.empty((nf, nf))
    for p in range(nf):
        for q in range(nf):
            Hf[p, q] = H[free[p], free[q]]
    act = np.flatnonzero(rows != 0)
    if len(act):
        JA = np.empty((len(act), nf))
        for c in range(len(act)):
            for q in range(nf):
                JA[c, q] = J[act[c], free[q]]
        if not np.all(np.isfinite(JA)):
            return False
        _, s, V = svd(JA)
        if not np.all(np.isfinite(s)):
            return False
        rank = 0
        for v in s:
            if v > 1e-10 * max(1.0, s[0]):
                rank += 1
        Z = np.ascontiguousarray(V[:, rank:])
    else:
        Z = np.eye(nf)
    if Z.shape[1] == 0:
        return True
    if not np.all(np.isfinite(Hf)):
        return False
    reduced = congruence(Z, Hf)
    # the smallest eigenvalue above -c: reduced + c I is positive definite (Cholesky)
    c = 1e-8 * max(1.0, np.max(np.abs(Hf)))
    return cholesky(0.5 * (reduced + reduced.T) + c * np.eye(reduced.shape[0]))[0]


def load() -> None:
    """Every kernel ready (from numba's cache, or compiled into it) before a solve uses one,
    with Ctrl-C held meanwhile: an interrupt inside numba's loader leaves llvmlite's objects
    half built (their destructors then print tracebacks at exit), so an interrupt that comes
    during the load is delivered right after it, to the handler that was in place."""
    global _loaded
    if _loaded:
        return
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is None:
        precompile()  # Python's handler is the main thread's (None: one a C host installed, kept)
        _loaded = True
        return
    came = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: came.append(frame))
    try:
        precompile()
    finally:
        signal.signal(signal.SIGINT, previous)
    _loaded = True
    if came:
        if callable(previous):
            previous(signal.SIGINT, came[0])
        elif previous == signal.SIG_DFL:
            signal.raise_signal(signal.SIGINT)


_loaded = False


def precompile() -> None:
    """Compile the kernels (this module's and interior_kernels') for the argument types kkt.py
    passes (and so fill numba's cache), on a problem of two variables and one row: `make
    install` runs it, so that no first sizing waits 50 s for the compiler."""
    inputs, valid = np.zeros(5), np.zeros(1, np.int64)  # z (2), p (2), lam (1)
    f, g, J, grad, H = np.zeros(1), np.zeros(1), np.zeros((1, 2)), np.zeros(2), np.zeros((2, 2))

    def parts() -> int:  # min (z0 - p0)^2 + (z1 - p1)^2 s.t. z0 + z1 <= 1
        z, p = inputs[:2], inputs[2:4]
        f[0] = np.sum((z - p) ** 2)
        g[0], J[0], grad[:] = z.sum(), 1.0, 2.0 * (z - p)
        H[:] = 2.0 * np.eye(2)
        valid[0] = 1
        return 0
    def generated(arg, res, iw, w, mem) -> int:  # the same, as CasADi's generated C function
        inputs[:] = np.ctypeslib.as_array(arg[0], (5,))
        parts()
        for result, array in zip(res[:5], (f, g, J, grad, H)):
            np.ctypeslib.as_array(result, (array.size,))[:] = array.reshape(-1)
        return 0
    from . import interior_kernels  # (it imports this module's evaluate)

    callback, function = CALLBACK(parts), GENERATED(generated)
    written = (np.zeros(1), np.zeros(1), np.zeros((1, 2)), np.zeros(2), np.zeros((2, 2)))  # by `generated`
    kept = direct_call(ctypes.cast(function, ctypes.c_void_p).value, inputs, written, 1, 5, 0, 0)
    calls = [(callback_call(ctypes.cast(callback, ctypes.c_void_p).value), (f, g, J, grad, H))]
    for call, outputs in calls + ([] if kept is None else [(kept[0], written)]):
        valid[0] = 0
        evaluate(call, inputs, valid, np.zeros(2), np.zeros(2), np.zeros(1))
        lbx, ubx, lbg, ubg = np.full(2, -10.0), np.full(2, 10.0), np.array([-np.inf]), np.array([1.0])
        z, lam_g, lam_x = np.zeros(2), np.zeros(1), np.zeros(2)
        found = solve(call, inputs, valid, *outputs, np.zeros(2), np.zeros(1), np.zeros(2),
                      lbx, ubx, lbg, ubg, np.array([2.0, 1.0]), 4, z, lam_g, lam_x)
        if found[0] != FOUND or not np.allclose(z, [1.0, 0.0]):  # a broken build
            raise RuntimeError(f"the compiled Newton re-solve failed its check: {found}, z = {z}")
        found = interior_kernels.solve(call, inputs, valid, *outputs, np.zeros(2), lbx, ubx, lbg, ubg,
                                       np.array([2.0, 1.0]), 60, z, lam_g, lam_x)
        if found[0] != FOUND or not np.allclose(z, [1.0, 0.0], atol=1e-8):
            raise RuntimeError(f"the compiled interior-point solve failed its check: {found}, z = {z}")
    global _CLOCK_GETTIME
    if kept is not None and not 0 < kept[0][NANOSECONDS] < 10**9:  # the clock counted nothing, or nonsense
        _CLOCK_GETTIME = None  # then the model is called back, compiled or not, and timed there


CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int)  # the model's evaluation in CALLBACK mode
_REALS = ctypes.POINTER(ctypes.POINTER(ctypes.c_double))
GENERATED = ctypes.CFUNCTYPE(ctypes.c_int, _REALS, _REALS, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int)


def _clock() -> tuple[int, int] | None:
    """clock_gettime's address and the monotonic clock's id, or None: no such C function here,
    or not an LP64 machine, whose struct timespec is the two 64-bit integers ``_now`` reads."""
    if ctypes.sizeof(ctypes.c_long) != 8:
        return None
    try:
        return ctypes.cast(ctypes.CDLL(None).clock_gettime, ctypes.c_void_p).value, time.CLOCK_MONOTONIC
    except (AttributeError, OSError, TypeError):
        return None


_CLOCK_GETTIME = _clock()


def callback_call(address: int) -> np.ndarray:
    """`call` (evaluate) for the callback ``int f(void)`` at `address`."""
    call = np.zeros(CALL_SIZE, np.int64)
    call[MODE], call[FUNCTION] = CALLBACK_MODE, address
    return call


def direct_call(address: int, inputs: np.ndarray, outputs, sz_arg: int, sz_res: int, sz_iw: int,
                sz_w: int) -> tuple[np.ndarray, tuple] | None:
    """`call` (evaluate) for CasADi's generated C function at `address`, of one input (`inputs`)
    and the results `outputs` (arrays, each written whole, column-major), with its work sizes;
    with what it points into, to be kept alive while it is used. None where this machine has
    no clock_gettime (then the callback: callback_call)."""
    if _CLOCK_GETTIME is None:
        return None
    arg, res = np.zeros(max(sz_arg, 1), np.uint64), np.zeros(max(sz_res, len(outputs)), np.uint64)
    arg[0] = inputs.ctypes.data
    for i, array in enumerate(outputs):
        res[i] = array.ctypes.data
    iw, w = np.zeros(max(sz_iw, 1), np.int64), np.zeros(max(sz_w, 1))
    call = np.zeros(CALL_SIZE, np.int64)
    call[MODE], call[FUNCTION], call[CLOCK], call[CLOCK_ID] = DIRECT, address, *_CLOCK_GETTIME
    call[ARG], call[RES], call[IW], call[W] = arg.ctypes.data, res.ctypes.data, iw.ctypes.data, w.ctypes.data
    return call, (arg, res, iw, w, inputs, outputs)
