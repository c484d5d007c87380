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
decides that a problem is infeasible: only Ipopt does, or the elastic problem's least relaxation
(whose optimum may be Newton's, problem.py), as a node's check.

The method is compiled by numba (kkt_kernels.solve), one call a re-solve; for each evaluation of
the model it calls the compiled model's C function itself (compiled.py), or calls back into
CasADi's interpreter where the model is not compiled.
"""
from __future__ import annotations

import ctypes
import functools
import sys
import threading
import time
import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import interior_kernels
from . import kkt_kernels as kernels

MAX_CHANGES = 4
INTERIOR_ITERATIONS = 60  # of an interior-point solve (interior_kernels): Ipopt's warm ones here take 10-30
MIN_STEP = 1 / 16  # of a path of bounds (follow): the shortest step tried
MAX_STEPS = 8  # the solves a path may take
RISE = 1e-9  # a path's value this much above the step's before (relative) has left the path

# the compiled kernels ready when this module is (from numba's cache): a sweep's first re-solve,
# and a Ctrl-C in it, do not wait for the loader
kernels.load()


@dataclass
class NewtonResult:
    z: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    f: float
    iterations: int
    wall_time: float
    on_active_set: bool = True  # False: the interior point's own optimum, which Newton did not verify


class ActiveSetNewton:
    """Newton on the KKT system of an NLP {x, p, f, g} (CasADi SX), built once."""

    def __init__(self, nlp: dict):
        z, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
        lam = ca.SX.sym("lam", g.shape[0])
        hessian, _ = ca.hessian(f + ca.dot(lam, g), z)
        n, m = z.shape[0], g.shape[0]
        # f, g, J (row by row), grad f and the Hessian, each written into an array of its own
        # through CasADi's buffer interface: no conversion of arguments or results (converting
        # numpy arrays to CasADi matrices costs several times the evaluation)
        parts = [f, g, ca.vec(ca.densify(ca.jacobian(g, z)).T), ca.densify(ca.gradient(f, z)),
                 ca.vec(ca.densify(hessian))]
        inputs = ca.vertcat(z, p, lam)
        self.n, self.m, self._n_p = n, m, p.shape[0]
        self._in = np.zeros(inputs.shape[0])
        self._out = (np.zeros(1), np.zeros(m), np.zeros((m, n)), np.zeros(n), np.zeros((n, n)))
        self._valid = np.zeros(1, np.int64)  # 1: the output arrays hold the evaluation at self._in
        self._callback = _callback_of(self)  # the compiled solve calls it back for each evaluation
        self._address = ctypes.c_void_p.from_buffer(self._callback).value  # (a cast keeps a cycle)
        self._seconds = 0.0  # spent evaluating the model before the kernels' own count (_model_call)
        self._model_call, self._kept = kernels.callback_call(self._address), ()
        self.use(ca.Function("kkt_parts", [inputs], parts))

    def use(self, parts: ca.Function, library: str | None = None) -> None:
        """Evaluate the KKT parts by `parts` from now on: the same function compiled (compiled.py)
        where `library` is the shared library that holds it, whose C function the compiled
        solves then call themselves (kkt_kernels.direct_call), else through the callback."""
        self.parts = parts
        self._buffer, self._call = parts.buffer()
        self._buffer.set_arg(0, memoryview(self._in))
        for i, array in enumerate(self._out):
            self._buffer.set_res(i, memoryview(array.reshape(-1)))
        self._seconds += self._model_call.item(kernels.NANOSECONDS) * 1e-9
        direct = _direct_call(library, parts.name(), self._in, self._out) if library is not None else None
        self._model_call, self._kept = direct if direct is not None else (kernels.callback_call(self._address), ())
        self._valid[0] = 0

    @property
    def eval_time(self) -> float:
        """Seconds spent evaluating the NLP's functions, in all solves (the model's own cost: a
        benchmark reads it), through the callback and by the compiled solves' own calls."""
        return self._seconds + self._model_call.item(kernels.NANOSECONDS) * 1e-9  # (a Python int: 4x as fast)

    def _evaluate_parts(self) -> None:
        """Evaluate the KKT parts at self._in into the output arrays, and say so (self._valid)."""
        t0 = time.perf_counter()
        self._call()
        self._seconds += time.perf_counter() - t0
        self._valid[0] = 1

    def evaluate(self, z, p, lam):
        """f, g, J, grad f and the Hessian of the Lagrangian at (z, p, lam), copies: the
        compiled solve's own evaluation (kkt_kernels.evaluate), the last one kept where its
        inputs are the same. The function is pure: the memory changes no result."""
        _failure.error = None
        _raise_kept(not kernels.evaluate(self._model_call, self._in, self._valid, *_arrays(z, p, lam)), self._valid)
        f, g, J, grad, H = self._out
        return float(f[0]), g.copy(), J.copy(), grad.copy(), H.copy()

    def solve(self, z0, lam_g0, lam_x0, lbx, ubx, lbg, ubg, p) -> NewtonResult | None:
        """The verified KKT point near (z0, lam_g0, lam_x0) for these bounds and parameters, or
        None (then solve with Ipopt). The method is compiled (kkt_kernels.solve)."""
        t0 = time.perf_counter()
        n, m = self.n, self.m
        if len(lam_g0) != m or len(lam_x0) != n or len(p) != self._n_p:
            return None
        return self._solve(*_arrays(z0, lam_g0, lam_x0, lbx, ubx, lbg, ubg), p, t0)

    def follow(self, z0, lam_g0, lam_x0, lbx0, ubx0, lbx, ubx, lbg, ubg, p) -> NewtonResult | None:
        """`solve` for the variable bounds (lbx, ubx), along a path from (lbx0, ubx0), the
        bounds under which (z0, lam_g0, lam_x0) is the solution: the finite bounds that differ
        move in steps (the first half the way, each next one twice the last that verified,
        halved after a failure), each step solved from the one before; a bound that is or
        becomes infinite takes its target at once (a bound gone: its multiplier too). A point
        held on a bound that widens follows it while its multiplier keeps its sign, and leaves
        it where the sign turns (a local minimum beyond the old bound), which Newton from the
        start, at once on the wide bounds, does not reach. A step whose verified point is higher
        than the step's before has left that path (as bounds widen, the value along a path of
        minima cannot rise): where a step lands past the minimum beyond the edge and past the
        hump after it, the bound's multiplier has its sign again and Newton holds the point on
        the moved bound, in the next basin; such a step fails, as one that does not verify.
        None where a step of MIN_STEP fails or MAX_STEPS are spent (then solve with Ipopt). Its
        iterations are those of the steps that verified."""
        t0 = time.perf_counter()
        if len(lam_g0) != self.m or len(lam_x0) != self.n or len(p) != self._n_p:
            return None
        z, lam_g, lam_x, lbx0, ubx0, lbx, ubx, lbg, ubg = _arrays(z0, lam_g0, lam_x0, lbx0, ubx0, lbx, ubx, lbg, ubg)
        lower = np.flatnonzero((lbx0 != lbx) & np.isfinite(lbx0) & np.isfinite(lbx))
        upper = np.flatnonzero((ubx0 != ubx) & np.isfinite(ubx0) & np.isfinite(ubx))
        lam_x = np.where(((ubx0 != ubx) & ~np.isfinite(ubx) & (lam_x > 0))
                         | ((lbx0 != lbx) & ~np.isfinite(lbx) & (lam_x < 0)), 0.0, lam_x)  # a bound gone
        if not (len(lower) or len(upper)):
            return self._solve(z, lam_g, lam_x, lbx, ubx, lbg, ubg, p, t0)
        value = self.evaluate(z, p, lam_g)[0]  # the start's, each verified step's after
        t, step, iterations = 0.0, 0.5, 0
        for _ in range(MAX_STEPS):
            s = min(1.0, t + step)
            step = s - t  # the step taken (halved below on a failure)
            lo, hi = lbx.copy(), ubx.copy()
            lo[lower] = lbx0[lower] + s * (lbx[lower] - lbx0[lower])
            hi[upper] = ubx0[upper] + s * (ubx[upper] - ubx0[upper])
            found = self._solve(z, lam_g, lam_x, lo, hi, lbg, ubg, p, t0)
            if found is not None and found.f > value + RISE * max(1.0, abs(value)):
                found = None  # off the path of minima: into another basin
            if found is None:
                if step <= MIN_STEP:
                    return None
                step *= 0.5
                continue
            t, step, iterations, value = s, 2.0 * step, iterations + found.iterations, found.f
            if t == 1.0:
                found.iterations, found.wall_time = iterations, time.perf_counter() - t0
                return found
            z, lam_g, lam_x = found.z, found.lam_g, found.lam_x
        return None

    def interior(self, z0, lbx, ubx, lbg, ubg, p) -> NewtonResult | None:
        """The KKT point that the interior-point method (interior_kernels.solve) finds from the
        primal point z0, put exactly on its active set by Newton where that verifies; else the
        interior point's own optimum (on_active_set False: the caller checks it, as
        SizingProblem._interior_from does its first- and second-order conditions); None where
        it does not converge (then solve with Ipopt). Where it stalls short of its tolerance
        within CLOSE_TOL (interior_kernels.CLOSE), Newton's verified point from its best one, or
        None: its own is not taken then."""
        t0 = time.perf_counter()
        if len(z0) != self.n or len(lbg) != self.m or len(p) != self._n_p:
            return None
        f, g, J, grad, H = self._out
        z, lam_g, lam_x = np.empty(self.n), np.empty(self.m), np.empty(self.n)
        arrays = _arrays(lbx, ubx, lbg, ubg, p)
        if _crossed(*arrays[:4]):
            return None
        _failure.error = None
        found, _, iterations = interior_kernels.solve(
            self._model_call, self._in, self._valid, f, g, J, grad, H, *_arrays(z0), *arrays, INTERIOR_ITERATIONS,
            z, lam_g, lam_x)
        _raise_kept(found == kernels.EVALUATION_FAILED, self._valid)
        if found not in (kernels.FOUND, interior_kernels.CLOSE):
            return None
        exact = self._solve(z, lam_g, lam_x, *arrays, t0)
        if exact is None:
            if found == interior_kernels.CLOSE:
                return None  # stalled short of its tolerance: only Newton's verified point is taken
            return NewtonResult(z, lam_g, lam_x, self.evaluate(z, arrays[-1], lam_g)[0], iterations,
                                time.perf_counter() - t0, on_active_set=False)
        exact.iterations += iterations
        return exact

    def _solve(self, z0, lam_g0, lam_x0, lbx, ubx, lbg, ubg, p, t0) -> NewtonResult | None:
        """`solve` on arrays already checked and converted; t0: when the solve began. None where
        bounds cross (Ipopt reports such a problem invalid; no point would verify)."""
        if _crossed(lbx, ubx, lbg, ubg):
            return None
        f, g, J, grad, H = self._out
        z, lam_g, lam_x = np.empty(self.n), np.empty(self.m), np.empty(self.n)
        _failure.error = None
        found, value, iterations = kernels.solve(
            self._model_call, self._in, self._valid, f, g, J, grad, H, z0, lam_g0, lam_x0, lbx, ubx, lbg, ubg,
            *_arrays(p), MAX_CHANGES, z, lam_g, lam_x)
        _raise_kept(found == kernels.EVALUATION_FAILED, self._valid)
        if found != kernels.FOUND:
            return None
        return NewtonResult(z, lam_g, lam_x, value, iterations, time.perf_counter() - t0)


def _crossed(lbx, ubx, lbg, ubg) -> bool:
    """A lower bound above its upper one (or not a number): Ipopt calls such a problem invalid,
    and no point would verify."""
    return not ((lbx <= ubx).all() and (lbg <= ubg).all())


def _arrays(*arrays) -> tuple[np.ndarray, ...]:
    """Each array as the compiled solve takes it (float, contiguous, writable: a read-only array
    would be another type to numba, compiled afresh); one that is so already as it is (what
    np.require returns too, at a fifth of its cost: a front passes some 4,000 a run)."""
    return tuple(a if _as_taken(a) else np.require(a, dtype=float, requirements=("C", "W")) for a in arrays)


def _as_taken(a) -> bool:
    return type(a) is np.ndarray and a.dtype == _FLOAT and a.flags.c_contiguous and a.flags.writeable


_FLOAT = np.dtype(float)


_failure = threading.local()  # .error: the exception of this thread's last callback, until read


def _raise_kept(failed: bool, valid: np.ndarray) -> None:
    """After a compiled call: raise the exception the callback kept, whatever the compiled code
    made of its evaluation; or, where an evaluation `failed` with none kept, the error of the
    compiled model's own C function (`valid` says so) or else the interrupt that Python raised
    as the callback was entered with another sys.unraisablehook in place (nothing else stops it
    before its try)."""
    error, _failure.error = _failure.error, None
    if error is None and failed and valid[0] == kernels.FAILED_DIRECT:
        error = RuntimeError("the compiled model's evaluation failed (its C function returned an error)")
    if error is not None or failed:
        try:
            raise error if error is not None else KeyboardInterrupt
        finally:
            error = None  # no cycle through this frame


def _direct_call(library: str, name: str, inputs: np.ndarray, outputs) -> tuple | None:
    """kkt_kernels.direct_call for the C function `name` of the shared library at `library`
    (CasADi's generated code, with its work sizes from `name`_work), the library kept loaded
    with it; None where it cannot be (then the callback)."""
    try:
        loaded = ctypes.CDLL(library)
        function, work = getattr(loaded, name), getattr(loaded, f"{name}_work")
    except (OSError, AttributeError):
        return None
    sizes = [ctypes.c_longlong() for _ in range(4)]  # casadi_int: long long in the generated code
    work.argtypes, work.restype = [ctypes.POINTER(ctypes.c_longlong)] * 4, ctypes.c_int
    if work(*sizes) != 0:
        return None
    direct = kernels.direct_call(ctypes.cast(function, ctypes.c_void_p).value, inputs, outputs,
                                 *(size.value for size in sizes))
    return None if direct is None else (direct[0], (*direct[1], loaded))


def _callback_of(newton: ActiveSetNewton):
    """The C callback through which the compiled solve evaluates `newton`'s KKT parts
    (_evaluate_through), holding `newton` weakly: no reference cycle keeps a problem no longer
    used for the garbage collector."""
    return kernels.CALLBACK(functools.partial(_evaluate_through, weakref.ref(newton)))


def _evaluate_through(newton_ref: weakref.ref) -> int:
    """The callback's body (`newton_ref`: a weak reference to its ActiveSetNewton). An
    exception cannot pass through compiled code: it is kept (_failure) for ``_solve`` to raise,
    and the evaluation is left unmarked (the solve stops). Python may also deliver a pending
    Ctrl-C as this function is entered, before its `try`: ctypes then hands the
    KeyboardInterrupt to sys.unraisablehook, where _unraisable keeps it the same way (nothing
    printed, the interrupt not lost)."""
    try:
        newton_ref()._evaluate_parts()
    except BaseException as error:  # noqa: BLE001 - raised again by ActiveSetNewton._solve
        _failure.error = error
    return 0


def _unraisable(report) -> None:
    """sys.unraisablehook: an exception that left the callback (raised as it was entered: its
    traceback begins in _evaluate_through) is kept for ``_solve``; any other goes to the hook
    that was in place. (Python 3.13 and later report a callback's function in the message,
    not as the report's object: the traceback says it on every version.)"""
    tb = report.exc_traceback
    if tb is not None and tb.tb_frame.f_code is _evaluate_through.__code__:
        _failure.error = report.exc_value
        return
    _hook_before(report)


_hook_before = sys.unraisablehook
sys.unraisablehook = _unraisable


def _near_limits(values, lower, upper, active: float):
    """(at the upper limit, at the lower one): each value within `active` of a finite limit,
    relative (both for an equality)."""
    values, lower, upper = (np.asarray(a, dtype=float) for a in (values, lower, upper))
    with np.errstate(invalid="ignore"):  # inf - inf where a limit is infinite: not near it
        near_upper = np.isfinite(upper) & (upper - values <= active * np.maximum(1.0, np.abs(upper)))
        near_lower = np.isfinite(lower) & (values - lower <= active * np.maximum(1.0, np.abs(lower)))
    return near_upper, near_lower


def curved_upwards(H, J, z, g, lbx, ubx, lbg, ubg, active: float = 1e-7) -> bool:
    """The Hessian of the Lagrangian H is positive semidefinite on the null space of the
    constraints active at z (each row, tie and variable bound within `active` of its limit,
    relative, as meets_first_order takes them): kkt_kernels.is_minimum, the second-order
    condition Newton's points are held to, on the active set a point's own values say."""
    def sides(values, lower, upper):  # is_minimum reads only which are active
        near_upper, near_lower = _near_limits(values, lower, upper, active)
        return (near_upper | near_lower).astype(np.int64)
    return bool(kernels.is_minimum(*_arrays(H, J), sides(g, lbg, ubg), sides(z, lbx, ubx)))


def meets_first_order(grad, J, z, g, lbx, ubx, lbg, ubg, active: float = 1e-7, tol: float = 1e-9) -> bool:
    """z meets the first-order optimality conditions: the gradient of the objective is a
    non-negative combination of the outward gradients of the constraints active at z (each row,
    tie and variable bound within `active` of its limit, relative), with a residual of
    stationarity below `tol` relative to the gradient (scipy's non-negative least squares: at a
    degenerate vertex the multipliers need not be unique, and any will do)."""
    from scipy.optimize import nnls

    normals = []  # the outward normal of each active limit: +gradient at an upper one, - at a lower
    for values, lower, upper, gradients in ((g, lbg, ubg, J), (z, lbx, ubx, np.eye(len(z)))):
        near_upper, near_lower = _near_limits(values, lower, upper, active)
        normals += [*gradients[near_upper], *-gradients[near_lower]]
    scale = tol * max(1.0, float(np.linalg.norm(grad)))
    if not normals:
        return float(np.linalg.norm(grad)) <= scale
    return nnls(np.array(normals).T, -np.asarray(grad))[1] <= scale
