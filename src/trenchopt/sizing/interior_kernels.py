"""A primal-dual interior-point solve of the sizing NLP, dense and compiled by numba.

Where Newton on the known active set cannot take a warm re-solve (kkt.py: the active set
changes beyond what its few changes mend), or a node's elastic check from a solution nearby
(problem.py says where it is used: at integer choices, on relaxations and on the elastic NLP),
the solve went to Ipopt, whose own work on a problem of ten variables and twenty rows (its
vectors, MUMPS's factorisation, the allocations: about 180 us an iteration, 15-20 iterations
from a warm point) is most of a front's time. This is Ipopt's method on the same formulation,
written for a problem this small: the rows as equalities with slacks, a log barrier on every
finite bound of a variable or slack, the monotone (Fiacco-McCormick) decrease of the barrier
parameter from Ipopt's default, Newton's step on the primal-dual equations condensed to the
variables (the equalities by their null space), the Hessian regularised until its reduced part
is positive definite (Ipopt's inertia correction), the fraction-to-the-boundary rule, and
Ipopt's filter line search with its second-order corrections (not its restoration phase: where
the line search fails, Ipopt solves). Other departures from Ipopt: the rows' multipliers start
at zero (not at their least-squares values: measured, they did not bring the interior point's
answers closer to Ipopt's), no damping of variables bounded on one side only (the sizing
problem's are bounded on both), and the bound multipliers take their Newton step after a
second-order correction. Compiled with numpy's error model: a division by zero gives inf or
nan, which the checks turn into NOT_FOUND, never an exception out of the kernel.

Its answer is not taken as it is: it finds the active set and the basin, and kkt.py puts the
point exactly on that active set by Newton and verifies it (stationarity, every row, the
multipliers' signs, the second-order condition), as it does Ipopt's own solutions. Where Newton
does not verify it (a degenerate vertex: problem.py's _interior_from), a regular solve's optimum
is taken only where its rows, bounds, first-order and second-order conditions are checked at it;
where the interior point does not converge, or neither verifies, Ipopt solves as before. Its end
game at TOL is bound by rounding (the barrier's curvature 1e10 and more): where the line search
fails there, or the iterations run out, with its best point within CLOSE_TOL, Newton from that
point decides, and only its verified point is taken (24 of 765 solves on the 36 fixed fronts of
the reference study had failed so with LAPACK, 133 of 754 with dense.py's loops; 14 of 750 fail
now, 83 of them CLOSE). It never
decides that a problem is infeasible itself: on the elastic NLP its verified optimum is the
least relaxation of the rows, which decides a node's feasibility as Ipopt's would (problem.py).

The model is evaluated by kkt_kernels.evaluate (CasADi's compiled function called directly,
or the callback into its interpreter), the evaluation's arrays holding f, g, J, grad f and
the Hessian of f + lam'g.
"""
from __future__ import annotations

import numpy as np
from numba import njit

# numba caches a kernel by its own file: a change to dense.py or to kkt_kernels' evaluate alone
# leaves this module's cached kernels on the old ones (remove its __pycache__)
from .dense import cholesky, cholesky_solve, congruence, dot, lstsq, mat_t_vec, mat_vec, svd
from .kkt_kernels import EVALUATION_FAILED, FOUND, NOT_FOUND, evaluate

TOL = 1e-10  # the scaled optimality error at which the point goes to Newton (kkt.py) to be made exact
CLOSE_TOL = 1e-6  # where the iterations stall (the line search fails) with a point this close, only
# Newton's verified point from it is taken (kkt.py), never the interior point's own
CLOSE = 2  # solve's result then
MU_INIT = 0.1  # Ipopt's defaults, as its fallback solves from a point alone use them
BOUND_PUSH = 1e-2  # bound_push and bound_frac: how far inside its bounds the start is put
KAPPA_EPS, KAPPA_MU, THETA_MU = 10.0, 0.2, 1.5  # the barrier's decrease (Ipopt's)
KAPPA_SIGMA = 1e10  # the bound multipliers kept within this factor of mu / slack (Ipopt's)
S_MAX = 100.0  # the scaling of the dual and complementarity errors (Ipopt's s_max)
ETA_PHI, GAMMA_THETA, GAMMA_PHI, GAMMA_ALPHA = 1e-4, 1e-5, 1e-8, 0.05  # the filter's (Ipopt's)
DELTA_SWITCH, S_THETA, S_PHI = 1.0, 1.1, 2.3  # its switching condition (Ipopt's)
MAX_SOC = 4  # second-order corrections a step may try (Ipopt's)
MIN_STEP = 1e-16  # a line search shorter than this fails (at theta = 0 Ipopt's alpha_min is 0)
REJECTED, F_TYPE, H_TYPE = 0, 1, 2  # a trial point: rejected, accepted by the objective, by the filter
DELTA_FIRST, DELTA_MIN, DELTA_MAX = 1e-4, 1e-20, 1e40  # the Hessian's regularisation (Ipopt's)


@njit(cache=True, error_model="numpy")
def solve(call, inputs, valid, f, g, J, grad, H, z0, lbx, ubx, lbg, ubg, p, max_iter,
          z_out, lam_g_out, lam_x_out):
    """The interior point's approximate optimum from the primal point z0: (FOUND, f,
    iterations) with the point and its multipliers (CasADi's signs: lam_g > 0 where a row is
    at its upper limit, lam_x > 0 at an upper bound) written into z_out, lam_g_out and
    lam_x_out; where it does not converge in `max_iter` iterations (or a step fails),
    (CLOSE, f, iterations) with the best point it reached in those arrays, if that is within
    CLOSE_TOL, else (NOT_FOUND, 0.0, iterations); or (EVALUATION_FAILED, ...) where an
    evaluation failed (kkt_kernels.evaluate). Only numbers come back (kkt_kernels.solve says
    why)."""
    n, m = len(z0), len(lbg)
    free = lbx < ubx
    has_lx, has_ux = free & np.isfinite(lbx), free & np.isfinite(ubx)
    equal = (lbg == ubg) & np.isfinite(lbg)
    slack = ~equal & (np.isfinite(lbg) | np.isfinite(ubg))
    has_ls, has_us = slack & np.isfinite(lbg), slack & np.isfinite(ubg)
    fv, rows_e, rows_i = np.flatnonzero(free), np.flatnonzero(equal), np.flatnonzero(slack)
    x = np.minimum(np.maximum(z0, lbx), ubx)
    _push(x, lbx, ubx, has_lx, has_ux)
    y = np.zeros(m)
    if not evaluate(call, inputs, valid, x, p, y):
        return EVALUATION_FAILED, 0.0, 0
    s = np.where(slack, g, 0.0)
    _push(s, lbg, ubg, has_ls, has_us)
    if not (_inside(x - lbx, has_lx) and _inside(ubx - x, has_ux) and _inside(s - lbg, has_ls)
            and _inside(ubg - s, has_us)):
        return NOT_FOUND, 0.0, 0  # an interval too narrow to start inside (a few ulps): Ipopt's business
    zl, zu = np.where(has_lx, 1.0, 0.0), np.where(has_ux, 1.0, 0.0)
    vl, vu = np.where(has_ls, 1.0, 0.0), np.where(has_us, 1.0, 0.0)
    mu, delta_last = MU_INIT, 0.0
    filter_theta, filter_phi = np.zeros(max_iter + 1), np.zeros(max_iter + 1)
    kept, filter_mu, theta_max, theta_min = 0, -1.0, np.inf, 0.0
    best, best_f = np.inf, 0.0  # the least optimality error so far, its point in the outputs
    for iteration in range(max_iter + 1):
        if not (np.isfinite(f[0]) and np.all(np.isfinite(g)) and np.all(np.isfinite(J))
                and np.all(np.isfinite(grad)) and np.all(np.isfinite(H))):
            return _stalled(best, best_f, iteration)
        xl, xu, sl, su = x - lbx, ubx - x, s - lbg, ubg - s
        c = _residual(g, s, lbg, equal, slack)
        Jy = mat_t_vec(J, y)
        dual_x = grad + Jy - zl + zu
        dual_s = np.where(slack, -y - vl + vu, 0.0)
        scales = _scales(y, zl, zu, vl, vu, equal | slack, has_lx, has_ux, has_ls, has_us)
        error = _error(0.0, scales, dual_x, dual_s, c, xl, xu, sl, su, zl, zu, vl, vu, free, has_lx, has_ux,
                       has_ls, has_us)
        if error < best:
            best, best_f = error, f[0]
            z_out[:] = x
            lam_g_out[:] = np.where(equal | slack, y, 0.0)
            stationarity = grad + mat_t_vec(J, lam_g_out)
            lam_x_out[:] = np.where(free, zu - zl, -stationarity)
        if error <= TOL:
            return FOUND, f[0], iteration
        if iteration == max_iter:
            break
        while mu > TOL / 10 and _error(mu, scales, dual_x, dual_s, c, xl, xu, sl, su, zl, zu, vl, vu, free,
                                       has_lx, has_ux, has_ls, has_us) <= KAPPA_EPS * mu:
            mu = max(TOL / 10, min(KAPPA_MU * mu, mu ** THETA_MU))
        # the barrier's gradient (r_x, r_s) and curvature (sigma_x, sigma_s) in x and the slacks
        sigma_x, r_x = np.zeros(n), grad + Jy
        _barrier_terms(xl, xu, zl, zu, has_lx, has_ux, mu, sigma_x, r_x)
        sigma_s, r_s = np.zeros(m), np.where(slack, -y, 0.0)
        _barrier_terms(sl, su, vl, vu, has_ls, has_us, mu, sigma_s, r_s)
        ok, dx, dy, ds, delta_used, delta_last = _step(H, J, sigma_x, sigma_s, r_x, r_s, c, fv, rows_e, rows_i,
                                                       delta_last, False)
        if not ok:
            return _stalled(best, best_f, iteration)
        dzl = np.where(has_lx, mu / xl - zl - zl / xl * dx, 0.0)
        dzu = np.where(has_ux, mu / xu - zu + zu / xu * dx, 0.0)
        dvl = np.where(has_ls, mu / sl - vl - vl / sl * ds, 0.0)
        dvu = np.where(has_us, mu / su - vu + vu / su * ds, 0.0)
        tau = max(0.99, 1.0 - mu)
        alpha = _primal_step(xl, xu, sl, su, dx, ds, has_lx, has_ux, has_ls, has_us, tau)
        alpha_z = min(_to_boundary(zl, dzl, has_lx, tau), _to_boundary(zu, dzu, has_ux, tau),
                      _to_boundary(vl, dvl, has_ls, tau), _to_boundary(vu, dvu, has_us, tau))
        # Ipopt's filter line search, with its second-order corrections
        theta = np.sum(np.abs(c))
        phi = _barrier(f[0], mu, xl, xu, sl, su, has_lx, has_ux, has_ls, has_us)
        slope = dot(r_x - Jy, dx) + dot(r_s + np.where(slack, y, 0.0), ds)
        if iteration == 0:
            theta_max, theta_min = 1e4 * max(1.0, theta), 1e-4 * max(1.0, theta)
        if mu != filter_mu:
            kept, filter_mu = 0, mu  # a new barrier problem: its filter starts empty
        alpha_min = _alpha_min(theta, slope, theta_min)
        J0, H0 = J.copy(), H.copy()  # the trials' evaluations overwrite the arrays
        x0, s0, y0 = x, s, y
        trial_alpha, soc, soc_c, soc_theta = alpha, 0, c.copy(), theta
        sx, ss, sy = dx, ds, dy  # the step tried: Newton's, or a second-order correction
        while True:
            x, s, y = x0 + trial_alpha * sx, s0 + trial_alpha * ss, y0 + trial_alpha * sy
            if not evaluate(call, inputs, valid, x, p, y):
                return EVALUATION_FAILED, 0.0, iteration
            verdict, theta_t, augment = _acceptable(f[0], g, x, s, mu, alpha, theta, phi, slope, theta_max,
                                                    theta_min, filter_theta, filter_phi, kept, lbx, ubx, lbg, ubg,
                                                    equal, slack, has_lx, has_ux, has_ls, has_us)
            if verdict != REJECTED:
                break
            if soc < MAX_SOC and (soc > 0 or theta_t >= theta) and (soc == 0 or theta_t <= 0.99 * soc_theta):
                # a second-order correction: the step again, for the rows' values at the trial
                soc_c = trial_alpha * soc_c + _residual(g, s, lbg, equal, slack)
                soc, soc_theta = soc + 1, theta_t
                ok, sx, sy, ss, _, _ = _step(H0, J0, sigma_x, sigma_s, r_x, r_s, soc_c, fv, rows_e, rows_i,
                                             delta_used, True)
                if ok:
                    trial_alpha = _primal_step(xl, xu, sl, su, sx, ss, has_lx, has_ux, has_ls, has_us, tau)
                    continue
            soc = MAX_SOC  # back to Newton's step, shorter
            sx, ss, sy = dx, ds, dy
            alpha *= 0.5
            trial_alpha = alpha
            if alpha < alpha_min:
                return _stalled(best, best_f, iteration)  # Ipopt would restore feasibility
        if augment and kept < len(filter_theta):
            filter_theta[kept], filter_phi[kept] = (1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta
            kept += 1
        zl, zu = zl + alpha_z * dzl, zu + alpha_z * dzu
        vl, vu = vl + alpha_z * dvl, vu + alpha_z * dvu
        _safeguard(zl, x - lbx, has_lx, mu)
        _safeguard(zu, ubx - x, has_ux, mu)
        _safeguard(vl, s - lbg, has_ls, mu)
        _safeguard(vu, ubg - s, has_us, mu)
    return _stalled(best, best_f, max_iter)


@njit(cache=True, error_model="numpy")
def _stalled(best, best_f, iterations):
    """Where the iterations stop short of TOL: (CLOSE, its value, iterations) where the best
    point so far (in the outputs) is within CLOSE_TOL, else (NOT_FOUND, 0.0, iterations)."""
    if best <= CLOSE_TOL:
        return CLOSE, best_f, iterations
    return NOT_FOUND, 0.0, iterations


@njit(cache=True, error_model="numpy")
def _residual(g, s, lbg, equal, slack):
    """Each row's departure from its equation: g - s for a row with a slack, g - lbg for an
    equality, 0 for a row without limits."""
    return np.where(slack, g - s, np.where(equal, g - lbg, 0.0))


@njit(cache=True, error_model="numpy")
def _primal_step(xl, xu, sl, su, dx, ds, has_lx, has_ux, has_ls, has_us, tau) -> float:
    """The longest step (at most 1) along (dx, ds) that the fraction to the boundary allows."""
    return min(_to_boundary(xl, dx, has_lx, tau), _to_boundary(xu, -dx, has_ux, tau),
               _to_boundary(sl, ds, has_ls, tau), _to_boundary(su, -ds, has_us, tau))


@njit(cache=True, error_model="numpy")
def _push(v, lower, upper, has_lower, has_upper):
    """In place: each value at least BOUND_PUSH (relative, and of the interval) inside its
    finite bounds (Ipopt's bound_push and bound_frac)."""
    for j in range(len(v)):
        width = upper[j] - lower[j] if has_lower[j] and has_upper[j] else np.inf
        if has_lower[j]:
            v[j] = max(v[j], lower[j] + min(BOUND_PUSH * max(1.0, abs(lower[j])), BOUND_PUSH * width))
        if has_upper[j]:
            v[j] = min(v[j], upper[j] - min(BOUND_PUSH * max(1.0, abs(upper[j])), BOUND_PUSH * width))


@njit(cache=True, error_model="numpy")
def _barrier_terms(lower, upper, z_lower, z_upper, has_lower, has_upper, mu, sigma, r):
    """In place: the barrier's primal-dual curvature (z / distance) into sigma, and its gradient
    (-mu / distance to a lower bound, +mu / distance to an upper one) into r."""
    for j in range(len(sigma)):
        if has_lower[j]:
            sigma[j] += z_lower[j] / lower[j]
            r[j] -= mu / lower[j]
        if has_upper[j]:
            sigma[j] += z_upper[j] / upper[j]
            r[j] += mu / upper[j]


@njit(cache=True, error_model="numpy")
def _scales(y, zl, zu, vl, vu, rows, has_lx, has_ux, has_ls, has_us):
    """Ipopt's scaling of the dual error (s_d) and of the complementarity (s_c): the mean size
    of the multipliers, against S_MAX."""
    bounds = np.sum(np.abs(zl)) + np.sum(np.abs(zu)) + np.sum(np.abs(vl)) + np.sum(np.abs(vu))
    n_bounds = np.sum(has_lx) + np.sum(has_ux) + np.sum(has_ls) + np.sum(has_us)
    n_rows = np.sum(rows)
    s_d = max(S_MAX, (np.sum(np.abs(y)) + bounds) / max(1, n_rows + n_bounds)) / S_MAX
    s_c = max(S_MAX, bounds / max(1, n_bounds)) / S_MAX
    return np.array([s_d, s_c])


@njit(cache=True, error_model="numpy")
def _error(mu, scales, dual_x, dual_s, c, xl, xu, sl, su, zl, zu, vl, vu, free, has_lx, has_ux, has_ls, has_us):
    """The optimality error of the barrier problem for `mu` (0: of the NLP), scaled as Ipopt's."""
    dual = 0.0
    for j in range(len(dual_x)):
        if free[j]:
            dual = max(dual, abs(dual_x[j]))
    dual = max(dual, np.max(np.abs(dual_s)) if len(dual_s) else 0.0)
    complementarity = 0.0
    for j in range(len(xl)):
        if has_lx[j]:
            complementarity = max(complementarity, abs(xl[j] * zl[j] - mu))
        if has_ux[j]:
            complementarity = max(complementarity, abs(xu[j] * zu[j] - mu))
    for i in range(len(sl)):
        if has_ls[i]:
            complementarity = max(complementarity, abs(sl[i] * vl[i] - mu))
        if has_us[i]:
            complementarity = max(complementarity, abs(su[i] * vu[i] - mu))
    primal = np.max(np.abs(c)) if len(c) else 0.0
    return max(dual / scales[0], primal, complementarity / scales[1])


@njit(cache=True, error_model="numpy")
def _step(H, J, sigma_x, sigma_s, r_x, r_s, c, fv, rows_e, rows_i, delta_last, fixed):
    """Newton's step on the primal-dual equations, the slacks and their multipliers eliminated:
    (W + Sx + Ji' Ss Ji + delta I) dx + Je' dy_e = -r_x - Ji' (Ss c_i + r_s), Je dx = -c_e, in the
    free variables, the equalities by their null space; delta the least of Ipopt's sequence
    that makes the reduced matrix positive definite, or delta_last itself where `fixed` (a
    second-order correction, on the matrix of its step). (ok, dx, dy, ds, delta, delta_last)."""
    n, m = J.shape[1], J.shape[0]
    nf, me = len(fv), len(rows_e)
    dx, dy, ds = np.zeros(n), np.zeros(m), np.zeros(m)
    M = np.zeros((nf, nf))
    rhs = np.zeros(nf)
    for a in range(nf):
        rhs[a] = -r_x[fv[a]]
        for b in range(nf):
            M[a, b] = H[fv[a], fv[b]]
        M[a, a] += sigma_x[fv[a]]
    for i in rows_i:
        w = sigma_s[i] * c[i] + r_s[i]
        for a in range(nf):
            Ja = J[i, fv[a]]
            rhs[a] -= Ja * w
            for b in range(nf):
                M[a, b] += Ja * sigma_s[i] * J[i, fv[b]]
    if nf == 0:
        return me == 0, dx, dy, ds, 0.0, delta_last
    if not (np.all(np.isfinite(M)) and np.all(np.isfinite(rhs)) and np.all(np.isfinite(c))):
        return False, dx, dy, ds, 0.0, delta_last
    particular = np.zeros(nf)
    if me:
        A = np.zeros((me, nf))
        for e in range(me):
            for a in range(nf):
                A[e, a] = J[rows_e[e], fv[a]]
        if not np.all(np.isfinite(A)):
            return False, dx, dy, ds, 0.0, delta_last
        if me > nf:
            return False, dx, dy, ds, 0.0, delta_last  # more equalities than variables: Ipopt's business
        U, sv, V = svd(A)
        if not sv[me - 1] > 1e-12 * max(1.0, sv[0]):
            return False, dx, dy, ds, 0.0, delta_last  # dependent equalities: Ipopt's business
        for e in range(me):  # the least-norm solution of A particular = -c_e
            coefficient = -dot(U[:, e], c[rows_e]) / sv[e]
            for a in range(nf):
                particular[a] += coefficient * V[a, e]
        Z = np.ascontiguousarray(V[:, me:])
    else:
        Z = np.eye(nf)
    reduced = congruence(Z, M)
    reduced_rhs = mat_t_vec(Z, rhs - mat_vec(M, particular))
    if not (np.all(np.isfinite(reduced)) and np.all(np.isfinite(reduced_rhs))):
        return False, dx, dy, ds, 0.0, delta_last  # (overflow: every linear-algebra call below needs finite input)
    delta = delta_last if fixed else 0.0
    while True:
        definite, L = cholesky(0.5 * (reduced + reduced.T) + delta * np.eye(reduced.shape[0]))
        if definite:
            break
        # not positive definite: a larger shift (Ipopt's inertia correction)
        if fixed:
            return False, dx, dy, ds, delta, delta_last
        if delta == 0.0:
            delta = DELTA_FIRST if delta_last == 0.0 else max(DELTA_MIN, delta_last / 3.0)
        else:
            delta *= 100.0 if delta_last == 0.0 else 8.0
        if delta > DELTA_MAX:
            return False, dx, dy, ds, delta, delta_last
    if delta > 0.0 and not fixed:
        delta_last = delta
    w = cholesky_solve(L, reduced_rhs)
    step = particular + mat_vec(Z, w)
    if not np.all(np.isfinite(step)):
        return False, dx, dy, ds, delta, delta_last
    for a in range(nf):
        M[a, a] += delta
    if me:
        residual = rhs - mat_vec(M, step)
        if not np.all(np.isfinite(residual)):
            return False, dx, dy, ds, delta, delta_last
        solved, multipliers = lstsq(np.ascontiguousarray(A.T), residual, 1e-12)
        if not solved:
            return False, dx, dy, ds, delta, delta_last
        for e in range(me):
            dy[rows_e[e]] = multipliers[e]
    for a in range(nf):
        dx[fv[a]] = step[a]
    for i in rows_i:
        ds[i] = dot(J[i], dx) + c[i]
        dy[i] = sigma_s[i] * ds[i] + r_s[i]
    ok = np.all(np.isfinite(dx)) and np.all(np.isfinite(dy)) and np.all(np.isfinite(ds))
    return ok, dx, dy, ds, delta, delta_last


@njit(cache=True, error_model="numpy")
def _alpha_min(theta, slope, theta_min) -> float:
    """The shortest step the line search tries (Ipopt's alpha_min)."""
    if slope >= 0.0:
        return GAMMA_ALPHA * GAMMA_THETA
    smallest = min(GAMMA_THETA, GAMMA_PHI * theta / -slope)
    if theta <= theta_min:
        smallest = min(smallest, DELTA_SWITCH * theta ** S_THETA / (-slope) ** S_PHI)
    return max(GAMMA_ALPHA * smallest, MIN_STEP)


@njit(cache=True, error_model="numpy")
def _acceptable(f, g, x, s, mu, alpha, theta, phi, slope, theta_max, theta_min, filter_theta, filter_phi, kept,
                lbx, ubx, lbg, ubg, equal, slack, has_lx, has_ux, has_ls, has_us):
    """The trial point's verdict (REJECTED, F_TYPE: enough decrease of the barrier objective
    where the switching condition holds, H_TYPE: enough decrease of either measure otherwise),
    its infeasibility, and whether an accepted point augments the filter (unless both the
    switching condition and the Armijo condition hold), by Ipopt's filter rules."""
    theta_t = np.sum(np.abs(_residual(g, s, lbg, equal, slack)))
    phi_t = _barrier(f, mu, x - lbx, ubx - x, s - lbg, ubg - s, has_lx, has_ux, has_ls, has_us)
    if not (np.isfinite(phi_t) and np.isfinite(theta_t)) or theta_t > theta_max:
        return REJECTED, theta_t, False
    for k in range(kept):
        if theta_t >= filter_theta[k] and phi_t >= filter_phi[k]:
            return REJECTED, theta_t, False
    margin = 10.0 * np.finfo(np.float64).eps * max(1.0, abs(phi))
    switching = slope < 0.0 and alpha * (-slope) ** S_PHI > DELTA_SWITCH * theta ** S_THETA
    armijo = phi_t - phi - margin <= ETA_PHI * alpha * slope
    if theta <= theta_min and switching:
        return (F_TYPE if armijo else REJECTED), theta_t, False
    if theta_t <= (1.0 - GAMMA_THETA) * theta or phi_t <= phi - GAMMA_PHI * theta + margin:
        return H_TYPE, theta_t, not (switching and armijo)
    return REJECTED, theta_t, False


@njit(cache=True, error_model="numpy")
def _inside(distance, has) -> bool:
    """Every finite bound's distance positive."""
    for j in range(len(distance)):
        if has[j] and not distance[j] > 0.0:
            return False
    return True


@njit(cache=True, error_model="numpy")
def _to_boundary(distance, step, has, tau) -> float:
    """The longest step (at most 1) that leaves each of `distance` at least (1 - tau) of itself."""
    alpha = 1.0
    for j in range(len(distance)):
        if has[j] and step[j] < 0.0:
            alpha = min(alpha, -tau * distance[j] / step[j])
    return alpha


@njit(cache=True, error_model="numpy")
def _barrier(f, mu, xl, xu, sl, su, has_lx, has_ux, has_ls, has_us) -> float:
    """The barrier objective f - mu sum(log(distance to each finite bound)); inf outside."""
    logs = _log_sum(xl, has_lx) + _log_sum(xu, has_ux) + _log_sum(sl, has_ls) + _log_sum(su, has_us)
    return f - mu * logs


@njit(cache=True, error_model="numpy")
def _log_sum(distance, has) -> float:
    """sum(log(distance)) over the finite bounds; -inf where one is not inside."""
    total = 0.0
    for j in range(len(distance)):
        if has[j]:
            if not distance[j] > 0.0:
                return -np.inf
            total += np.log(distance[j])
    return total


@njit(cache=True, error_model="numpy")
def _safeguard(z, distance, has, mu):
    """In place: each bound multiplier within KAPPA_SIGMA of mu / distance (Ipopt's)."""
    for j in range(len(z)):
        if has[j]:
            z[j] = max(min(z[j], KAPPA_SIGMA * mu / distance[j]), mu / (KAPPA_SIGMA * distance[j]))
