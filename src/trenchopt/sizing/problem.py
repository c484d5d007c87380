"""The sizing problem as one parametric CasADi NLP, built once and solved many times by Ipopt.

Decision vector z: the study's free variables (m and n included: an integer choice is a bound
lbx = ubx, a relaxation a box), each scaled to O(1); then, per context, the exit angle theta_m.
Parameter vector p: every fixed input and limit of every context, then one weight per objective.
Rows g: the enabled constraints of every context, scaled, feasible at g <= 0; then per context
the tie R*(1 - cos(theta_m)) = d; then one row per objective, bounded above by its epsilon
(infinite unless a Pareto sweep or a lexicographic stage sets it). New parameter values, integer
choices, epsilons and warm starts never rebuild the NLP.

The exit angle is a variable, bounded to its domain 0 < theta_m <= pi, and the model is
evaluated at it (``model.evaluate`` with ``theta_m`` given): every output is then a smooth
function of the variables up to slot milling (d = 2R), where theta_m(d/R) itself has an infinite
slope, and no iterate ever leaves the model's domain (an iterate with R < d/2 only violates the
tie, which is an ordinary smooth equality).

A context is one evaluation of the model: the study's own (one context, the usual case), or
several (the sections of a route, sized by one machine), each with its parameter overrides and,
optionally, its own operating point (copies of U, f and a free d).

The elastic problem that diagnoses an infeasible study (a slack on every row, their sum
minimised) is a second NLP, built on first use, so that ordinary solves carry no slacks.
"""
from __future__ import annotations

import copy
import functools
import json
import math
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..constraints import Row, rows_of
from ..expressions import defined_names, defined_values
from ..errors import InputError
from ..model import evaluate
from ..physics import kinematics as kin
from ..quantities import OUTPUTS
from ..study import Study
from ..interrupts import call_solver
from ..interrupts import check as check_interrupted
from .compiled import Build
from .compiled import forget as forget_libraries
from .buffered import BufferedFunction
from .kkt import ActiveSetNewton, curved_upwards, meets_first_order

IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
         "ipopt.bound_relax_factor": 0.0,  # constraints met exactly (to tol), as Newton's re-solves meet them
         "ipopt.acceptable_tol": 1e-7, "ipopt.max_iter": 1000, "expand": True}
WARM = {"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-9,
        "ipopt.warm_start_bound_frac": 1e-9, "ipopt.warm_start_slack_bound_push": 1e-9,
        "ipopt.warm_start_mult_bound_push": 1e-9, "ipopt.mu_init": 1e-9}
OPERATING = ("U", "f", "d")  # the variables a context with its own operating point copies
TIE = "theta_m"  # the exit-angle variable of each context
FEASIBLE_SLACK = 1e-7  # total scaled slack of an elastic solution below this: no relaxation needed
NEWTON_STATUS = "Newton_KKT_Verified"  # a warm re-solve that Newton's method found and verified
INTERIOR_STATUS = "Interior_Point_KKT_Verified"  # the compiled interior point's optimum, Newton-verified
INTERIOR_FIRST_ORDER_STATUS = "Interior_Point_First_Order_Verified"  # ... where Newton did not verify it: its
# rows and first-order conditions checked (a degenerate vertex)
STATIONARY_STATUS = "Start_First_Order_Verified"  # a solve whose start already meets its first-order conditions
ROW_TOL = 1e-9  # a start within this (scaled, relative) of every row's limit meets it (SizingProblem.stationary)
NLP_LIBRARY, ELASTIC_LIBRARY = "trenchopt_nlp", "trenchopt_elastic"  # the compiled libraries' names
ALTERNATIVE_R = (0.1, 0.4, 0.8)  # other starts: R at these fractions of its range, in log scale


def objective_expression(name: str, ns: Mapping):
    """The value of objective `name` ('-x' maximises x) in the namespace of a design."""
    return -ns[name[1:]] if name.startswith("-") else ns[name]


@dataclass(frozen=True)
class Context:
    """One evaluation of the model inside the NLP: parameter overrides (SI), whether it has its
    own operating point (U, f and a free d) or shares the first context's, the rows it imposes
    (None: every enabled row) and the route length it stands for (the route-time objective)."""

    name: str
    overrides: Mapping[str, float] = field(default_factory=dict)
    own_operating: bool = True
    rows: tuple[str, ...] | None = None
    length: float = 0.0  # [m]


ROUTE_TIME = "route_time"  # sum over the contexts of length/U [s]: the route's cutting time


@dataclass
class NLPSolution:
    """One Ipopt solve: the raw decision vector and multipliers, with Ipopt's own account."""

    z: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    f: float
    status: str
    success: bool
    iterations: int
    wall_time: float
    elastic: bool = False
    method: str = "ipopt"  # "newton": a warm re-solve on the active set, verified (sizing/kkt.py);
    # "ipopt+newton": Ipopt's solution put exactly on its active set by Newton; "interior+newton":
    # the compiled interior point's (sizing/interior_kernels.py) so put; "interior": its own
    # optimum, where Newton did not verify it, checked (SizingProblem._interior_from);
    # "stationary": the start, which met the problem's first-order conditions (SizingProblem.stationary)
    callback_time: float = 0.0  # of wall_time, the time spent evaluating the NLP's functions (the model)
    # the roots of the search that found it, by region of R ((lo, hi) -> NLPSolution) and by
    # front anchor (integer.AnchorRoot(k) -> the root started from anchor k): where the next
    # search along a front starts them (branch_and_bound); between the stages of
    # one lexicographic search also None -> the cold start's root, where R has no regions
    # (never along a front)
    roots: dict | None = field(default=None, repr=False)
    # a start held on an edge of an interval of one variable that a re-solve widens (integer.
    # _off_region_edge): (its column, the interval's scaled lo and hi); its multipliers are the
    # held problem's. Newton follows the widening edge from it (ActiveSetNewton.follow); Ipopt,
    # warm-started, without that bound's multiplier (the bound is gone)
    held: tuple | None = field(default=None, repr=False)
    # a root of a continuous search, carried along a front: what it bounds at the next point
    # (integer.RootBound: its value, of which objective, under which epsilons)
    bound: object | None = field(default=None, repr=False)


class SizingProblem:
    """The study's NLP. ``objectives`` lists every objective a solve may weight or bound.

    One thread at a time: its solves share their memory (Ipopt's and Newton's buffers);
    ``built`` keeps one per thread."""

    def __init__(self, study: Study, objectives: Sequence[str] | None = None,
                 contexts: Sequence[Context] | None = None, newton: bool = True):
        t0 = time.perf_counter()
        self.study = study
        self.objectives = tuple(dict.fromkeys(objectives or study.objective))
        self.contexts = tuple(contexts) if contexts else (Context(study.name),)
        self.var_names = tuple(study.variables)  # the study's free variables (context 0's copy)
        base_names = tuple(study.parameters) + tuple(study.limits)
        for c in self.contexts:
            unknown = [k for k in c.overrides if k not in base_names]
            if unknown:
                raise KeyError(f"context {c.name}: {unknown[0]} is not a parameter or limit of the study")
        self.param_names = base_names + tuple(f"{k}@{c.name}" for c in self.contexts[1:] for k in base_names)

        # decision variables: the study's, the operating copies of later contexts, one exit angle per context
        variables = list(study.variables.values())
        self._columns: list[tuple[str, int]] = [(v.name, 0) for v in variables]
        for ci, c in enumerate(self.contexts[1:], start=1):
            if c.own_operating:
                for v in tuple(study.variables.values()):
                    if v.name in OPERATING:
                        self._columns.append((v.name, ci))
                        variables.append(v)
        lower = [v.lower for v in variables]
        upper = [v.upper for v in variables]
        start = [v.start if v.start is not None else 0.5 * (v.lower + v.upper) for v in variables]
        self._tie_columns = []
        for ci in range(len(self.contexts)):
            self._tie_columns.append(len(self._columns))
            self._columns.append((TIE, ci))
            lower.append(0.0)
            upper.append(math.pi)
            start.append(0.0)  # set below, from R and d at the start
        self.scale = np.array([_scale(lo, hi) for lo, hi in zip(lower, upper)])
        self.lbz = np.array(lower) / self.scale
        self.ubz = np.array(upper) / self.scale
        self.p0 = np.concatenate([self._context_values(c) for c in self.contexts])
        # each context's exit-angle column, and where its d and R bounds are (_tie_bounds)
        self._tie_sources = [(self._tie_columns[ci], self._source_of("d", ci), self._source_of("R", ci))
                             for ci in range(len(self.contexts))]
        self.n_vars = len(self._columns)

        z = ca.SX.sym("z", self.n_vars)
        p = ca.SX.sym("p", len(self.param_names))
        w = ca.SX.sym("w", len(self.objectives))
        self._namespaces = [self._namespace(ci, z, p) for ci in range(len(self.contexts))]
        ns = self._namespaces[0]
        self._ns_names = tuple(self.var_names) + tuple(k for k in OUTPUTS if k in ns and k not in self.var_names)
        self._ns_names += defined_names(study, self.objectives)  # the study's own expressions (expressions.py)
        if "T_act" not in self._ns_names:
            self._ns_names += ("T_act",)
        self._outputs = [_reading(f"outputs_{ci}", [z, p], [ca.vertcat(*(n[k] for k in self._ns_names))])
                         for ci, n in enumerate(self._namespaces)]

        # start: the variables' starts, the exit angle that fits their R and d
        self._geometry = _reading("geometry", [z, p], [ca.vertcat(*(ca.vertcat(n["R"], n["d"])
                                                                     for n in self._namespaces))])
        self.z0 = self._tied(np.array(start) / self.scale, self.p0)
        Rd = self._geometry.values(self.z0, self.p0)[0].reshape(-1, 2)

        # rows: the enabled constraints of every context, then the ties
        self.rows: tuple[Row, ...] = ()
        self.row_contexts: tuple[int, ...] = ()
        raw, values, limits = [], [], []
        for ci, n in enumerate(self._namespaces):
            imposed = self.contexts[ci].rows
            for r in rows_of(study):  # the enabled groups' rows, then the study's own (constraints.py)
                if imposed is not None and r.name not in imposed:
                    continue
                self.rows += (r,)
                self.row_contexts += (ci,)
                raw.append(r.violation(n))
                values.append(r.value(n))
                limits.append(r.limit(n))
        self._row_values = _reading("row_values", [z, p], [ca.vertcat(*values), ca.vertcat(*limits)])
        v0, l0 = self._row_values.values(self.z0, self.p0)
        self.row_scale = np.array([_magnitude(a, b) for a, b in zip(v0, l0)])
        ties = [n["R"] * kin.depth_ratio_at(n[TIE]) - n["d"] for n in self._namespaces]
        self.tie_scale = np.array([_magnitude(d, 0.0) for _, d in Rd])
        J = [self._route_time() if k == ROUTE_TIME else objective_expression(k, ns) for k in self.objectives]
        J0 = np.array(ca.Function("J0", [z, p], [ca.vertcat(*J)])(self.z0, self.p0)).ravel()
        self.objective_scale = np.array([_magnitude(j, 0.0) for j in J0])

        nr = len(self.rows)
        scaled_rows = [raw[i] / self.row_scale[i] for i in range(nr)]
        scaled_ties = [ties[c] / self.tie_scale[c] for c in range(len(ties))]
        scaled_J = [J[k] / self.objective_scale[k] for k in range(len(J))]
        f = ca.dot(w, ca.vertcat(*scaled_J))
        g = ca.vertcat(*scaled_rows, *scaled_ties, *scaled_J)
        self._nlp = {"x": z, "p": ca.vertcat(p, w), "f": f, "g": g}
        slack = ca.SX.sym("slack", nr)
        g_elastic = ca.vertcat(*(scaled_rows[i] - slack[i] for i in range(nr)), *scaled_ties, *scaled_J)
        self._elastic_nlp = {"x": ca.vertcat(z, slack), "p": ca.vertcat(p, w), "f": ca.sum1(slack), "g": g_elastic}
        lam = ca.SX.sym("lam", g.shape[0])
        self._lagrangian_grad_p = _reading("dL_dp", [z, ca.vertcat(p, w), lam], [ca.gradient(f + ca.dot(lam, g), p)])
        self._row_parameter_jacobian = _reading("dg_dp", [z, p], [ca.jacobian(g[:nr], p)])
        self._solvers: dict[tuple, BufferedFunction] = {}
        self._libraries: dict[str, str] | None = None  # the compiled functions' libraries (compile)
        self._compile_attempt = 0  # 1: its libraries looked for in the cache, 2: their compile started too
        self._build: Build | None = None  # the libraries' build, while it runs
        self._solver(False, False)
        self._newton: ActiveSetNewton | None = None
        self._elastic_newton: ActiveSetNewton | None = None  # on the elastic NLP (its checks: solve)
        self.newton = newton  # warm re-solves try Newton on the active set first
        self.build_time = time.perf_counter() - t0

    # -- construction --------------------------------------------------------------------------
    def _context_values(self, c: Context) -> np.ndarray:
        values = {k: self.study.value(k) for k in tuple(self.study.parameters) + tuple(self.study.limits)}
        values.update(c.overrides)
        return np.array(list(values.values()), dtype=float)

    def _route_time(self):
        if not any(c.length > 0 for c in self.contexts):
            raise InputError(f"objective {ROUTE_TIME}: no context has a route length (the route's cutting time is "
                             "an objective of `trenchopt robust`, over [[scenario]] tables given by length)")
        return sum(c.length / n["U"] for c, n in zip(self.contexts, self._namespaces) if c.length > 0)

    def _tied(self, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """`z` with each context's exit angle set to fit its R and d."""
        z = z.copy()
        for ci, (R, d) in enumerate(self._geometry.values(z, p)[0].reshape(-1, 2)):
            j = self._tie_columns[ci]
            z[j] = float(kin.exit_angle(min(d / R, 2.0))) / self.scale[j]
        return z

    def start_from(self, values: Mapping[str, float], params: np.ndarray | None = None) -> NLPSolution:
        """A start (no multipliers) at the study's start with `values` (SI) set, exit angles tied."""
        z = self.z0.copy()
        for name, v in values.items():
            z[self.index(name)] = self.scaled(name, v)
        z = self._tied(z, self.p0 if params is None else params)
        return NLPSolution(z, np.array([]), np.array([]), math.nan, "start", False, 0, 0.0)

    def with_study(self, study: Study) -> SizingProblem:
        """This NLP (its functions and solvers, not rebuilt) for another study of the same shape:
        the same variables with the same bounds, the same parameters and limits, other values
        (a scenario of a route, a batch case). Scaling stays this study's, so a result does not
        depend on which study the NLP was built for first."""
        same = (tuple(study.variables) == self.var_names and
                all(study.variables[k] == v for k, v in self.study.variables.items()) and
                tuple(study.parameters) + tuple(study.limits) == self.param_names[: len(self.param_names)
                                                                                  // len(self.contexts)] and
                study.constraints == self.study.constraints and study.law == self.study.law and
                len(self.contexts) == 1)
        if not same:
            raise ValueError(f"with_study: {study.name!r} is not of the shape of {self.study.name!r}")
        view = copy.copy(self)
        view.study = study
        view.p0 = np.array([study.value(k) for k in self.param_names], dtype=float)
        view.z0 = view._tied(self.z0, view.p0)
        view.__dict__.pop("_alternatives", None)
        return view

    def with_parameters(self, values: Mapping[str, float]) -> SizingProblem:
        """This NLP (not rebuilt) with some parameters set (SI; a later context's as
        'name@context', as in ``param_names``): e.g. a reliability-based sizing's shifted inputs,
        which change between its iterations."""
        view = copy.copy(self)
        view.p0 = self.p0.copy()
        for name, value in values.items():
            view.p0[self.param_names.index(name)] = value
        view.z0 = view._tied(self.z0, view.p0)
        view.__dict__.pop("_alternatives", None)
        return view

    def alternative_starts(self) -> tuple[NLPSolution, ...]:
        """Starts other than the study's own, for a solve that failed from it: drums across the
        radius range (the radius is what separates the problem's basins), cached."""
        if not hasattr(self, "_alternatives"):
            starts = []
            var = self.study.variables.get("R")
            if var is not None and var.upper > var.lower:
                for q in ALTERNATIVE_R:
                    starts.append(self.start_from({"R": var.lower * (var.upper / var.lower) ** q}))
            self._alternatives = tuple(starts)
        return self._alternatives

    def _namespace(self, ci: int, z, p) -> dict:
        """The model's namespace in context `ci`: its parameters, the variables (its own operating
        copies where it has them), its exit angle, and every output evaluated there."""
        n_base = len(self.param_names) // len(self.contexts)
        ns = {k: p[ci * n_base + i] for i, k in enumerate(self.param_names[:n_base])}
        for j, (name, owner) in enumerate(self._columns):
            if owner == 0 and name != TIE:
                ns[name] = z[j] * self.scale[j]
        for j, (name, owner) in enumerate(self._columns):
            if owner == ci and (ci > 0 or name == TIE):
                ns[name] = z[j] * self.scale[j]
        ns.update(evaluate(ns, self.study.law, "mass_model"))
        ns.update(defined_values(self.study, ns, self.objectives))  # the study's own expressions
        return ns

    # -- solving ---------------------------------------------------------------------------
    def _kkt(self, elastic: bool = False) -> ActiveSetNewton:
        """Newton on the KKT conditions of the NLP (warm re-solves), or of the elastic NLP (its
        checks from a solution nearby: ``solve``), each built on first use."""
        if elastic and self._elastic_newton is None:
            self._elastic_newton = ActiveSetNewton(self._elastic_nlp)
        if not elastic and self._newton is None:
            self._newton = ActiveSetNewton(self._nlp)
        if self._build is not None:
            self._take_libraries()
        return self._elastic_newton if elastic else self._newton

    def _solver(self, warm: bool, elastic: bool, max_iter: int | None = None) -> BufferedFunction:
        """Ipopt with cold or warm-start settings, on the NLP or the elastic NLP, with its default
        or another iteration limit, each built once (called through CasADi's buffer interface:
        buffered.py)."""
        if self._build is not None:
            self._take_libraries()
        key = (warm, elastic, max_iter)
        if key not in self._solvers:
            self._solvers[key] = self._ipopt(*key, self._libraries)
        return self._solvers[key]

    def _ipopt(self, warm: bool, elastic: bool, max_iter: int | None, libraries) -> BufferedFunction:
        """A new Ipopt solver of ``_solver``'s kind, on the NLP's expressions or, given
        `libraries`, on their compiled functions."""
        options = {**IPOPT, **(WARM if warm else {}), **({"ipopt.max_iter": max_iter} if max_iter else {})}
        if libraries is None:
            nlp = self._elastic_nlp if elastic else self._nlp
        else:
            nlp = libraries[ELASTIC_LIBRARY if elastic else NLP_LIBRARY]
            options.pop("expand")  # no expression left to expand
        return BufferedFunction(ca.nlpsol("sizing", "ipopt", nlp, options))

    def compile(self, wait: bool = True, start: bool = True) -> bool:
        """Evaluate the NLP's functions as machine code, where a C compiler is found
        (compiled.py): Ipopt's callbacks, Newton's evaluations and the readings of a result. The
        results are the same to the bit; what changes is their cost. The cache holds the
        libraries where this study's NLP was compiled before (35 ms to load); else `start`
        compiles them (about 1.7 s of CPU at the lowest priority), where not `start` the
        interpreter stays (a pool's worker: what the cache has as it starts). `wait` for them,
        or not: the interpreter meanwhile, the libraries taken at the first solve after they
        are ready. True where the functions are compiled now."""
        attempt = 2 if start else 1  # compiling asked for, or loading only
        if attempt > self._compile_attempt and not self.compiled:
            units = {NLP_LIBRARY: [*_oracle(self._solver(False, False)), self._kkt().parts,
                                   *(r.function for r in (*self._outputs, *self._readings().values()))],
                     ELASTIC_LIBRARY: [*_oracle(self._solver(False, True)), self._kkt(elastic=True).parts]}
            self._build = Build(units, start)  # an interrupt before this: tried again next time
            self._compile_attempt = attempt
        self._take_libraries(wait)
        return self.compiled

    def _readings(self) -> dict[str, BufferedFunction]:
        """The readings of a result (each context's outputs aside), by attribute."""
        return {name: getattr(self, name) for name in ("_geometry", "_row_values", "_lagrangian_grad_p",
                                                       "_row_parameter_jacobian")}

    def _take_libraries(self, wait: bool = False) -> None:
        """Use the compiled libraries from now on if their build has ended well: the readings,
        Newton's evaluations and Ipopt's solvers at once, at the next call for one of them (the
        same numbers either side of it)."""
        build = self._build
        if build is None or self._libraries is not None:
            return
        libraries = build.poll(wait)
        if libraries is None and build.pending:
            return
        self._build = None
        if libraries is None:
            return  # the interpreter, as before
        library = libraries[NLP_LIBRARY]
        try:  # everything loaded before anything is replaced: a library that does not load is not used
            loads = {name: BufferedFunction(ca.external(reading.function.name(), library))
                     for name, reading in self._readings().items()}
            outputs = [BufferedFunction(ca.external(r.function.name(), library)) for r in self._outputs]
            parts = ca.external("kkt_parts", library)
            elastic_parts = ca.external("kkt_parts", libraries[ELASTIC_LIBRARY])
            solvers = {(False, elastic, None): self._ipopt(False, elastic, None, libraries) for elastic in (False, True)}
        except RuntimeError:  # not a library that loads: the next build compiles it again
            forget_libraries(libraries)
            return
        for name, reading in loads.items():
            setattr(self, name, reading)
        self._outputs = outputs
        self._libraries = libraries
        self._kkt().use(parts, library)
        self._kkt(elastic=True).use(elastic_parts, libraries[ELASTIC_LIBRARY])
        self._solvers.clear()  # the others built again, on the libraries, as they are asked for
        self._solvers.update(solvers)

    @property
    def compiled(self) -> bool:
        return self._libraries is not None

    @property
    def n_rows(self) -> int:
        return len(self.rows)

    @property
    def n_ties(self) -> int:
        return len(self.contexts)

    def index(self, name: str) -> int:
        """The column of the study's variable `name` (the first context's copy)."""
        return self._columns.index((name, 0))

    def value(self, z: np.ndarray, name: str) -> float:
        """The SI value of the study's variable `name` in decision vector `z` (scaled)."""
        j = self.index(name)
        return float(z[j] * self.scale[j])

    def scaled(self, name: str, value: float) -> float:
        """The SI `value` of the study's variable `name` as its entry of a decision vector."""
        return value / self.scale[self.index(name)]

    def bounds(self, fixed: Mapping[str, float] | None = None, box: Mapping[str, tuple] | None = None,
               params: np.ndarray | None = None):
        """Scaled (lbz, ubz) with some variables fixed (integer choices) or boxed (relaxations).

        The exit angle of each context is bounded to what its d and R bounds admit:
        acos(1 - d_min/R_max) <= theta_m <= pi."""
        lbz, ubz = self.lbz.copy(), self.ubz.copy()
        for name, value in (fixed or {}).items():
            i = self.index(name)
            lbz[i] = ubz[i] = value / self.scale[i]
        for name, (lo, hi) in (box or {}).items():
            i = self.index(name)
            lbz[i], ubz[i] = lo / self.scale[i], hi / self.scale[i]
        self._tie_bounds(lbz, ubz, self.p0 if params is None else params)
        return lbz, ubz

    def _tie_bounds(self, lbz: np.ndarray, ubz: np.ndarray, p: np.ndarray) -> None:
        """In place: each context's exit angle bounded below by what its d and R bounds admit."""
        for j, (d_column, d_param), (R_column, R_param) in self._tie_sources:
            d_lo = lbz[d_column] * self.scale[d_column] if d_column is not None else p[d_param]
            R_hi = ubz[R_column] * self.scale[R_column] if R_column is not None else p[R_param]
            lbz[j] = _exit_angle(min(float(d_lo) / float(R_hi), 2.0)) / self.scale[j]

    def _source_of(self, name: str, ci: int) -> tuple[int | None, int | None]:
        """Where the bound of `name` in context `ci` is: (its column, None) for a variable (its
        context's own copy, else the shared one), (None, its index in p) for a parameter."""
        for owner in (ci, 0):
            if (name, owner) in self._columns:
                return self._columns.index((name, owner)), None
        n_base = len(self.param_names) // len(self.contexts)
        return None, ci * n_base + self.param_names.index(name)

    def solve(self, weights: Mapping[str, float], *, fixed=None, box=None, eps: Mapping[str, float] | None = None,
              params: np.ndarray | None = None, start: NLPSolution | None = None,
              elastic: bool | Sequence[int] = False, hot: bool = True, sliver: bool = False,
              max_iter: int | None = None, interior: bool = False) -> NLPSolution:
        """Minimise sum(weights[k]*J_k/scale_k) subject to the rows and J_k <= eps[k].

        elastic: minimise instead the sum of the scaled violations of the rows (all, or the rows
        listed: the least relaxation that makes the study feasible). start: a previous solution
        to start from; hot also reuses its multipliers with Ipopt's warm-start settings (for a
        nearby problem). sliver: the start is the optimum of the stage before, held by an
        epsilon bound a hair above it (a lexicographic polish): the compiled interior point, then
        Ipopt with the warm-start settings (about 10 iterations instead of 30 in the thin
        feasible set), not Newton first.
        max_iter: Ipopt's iteration limit for this solve, if not its default (IPOPT's).
        interior: a cold solve (no start) goes to the compiled interior point first, from the
        study's start in the bounds (an interval of R's root in branch-and-bound), then Ipopt
        as before where it does not verify."""
        p = self.p0 if params is None else params
        lbz, ubz = self.bounds(fixed, box, p)
        is_elastic = elastic is not False
        w = np.zeros(len(self.objectives)) if is_elastic else self._weights(weights)
        lbg, ubg = self._row_bounds(eps)
        x0 = np.clip(start.z[: self.n_vars] if start is not None else self.z0, lbz, ubz)
        if is_elastic:
            slack_ub = np.zeros(self.n_rows)
            slack_ub[:] = np.inf if elastic is True else 0.0
            if elastic is not True:
                slack_ub[list(elastic)] = np.inf
            slack0 = start.z[self.n_vars:] if start is not None and start.elastic else np.zeros(self.n_rows)
            lbz = np.concatenate([lbz, np.zeros(self.n_rows)])
            ubz = np.concatenate([ubz, slack_ub])
            x0 = np.concatenate([x0, np.clip(slack0, 0.0, slack_ub)])
        args = dict(lbx=lbz, ubx=ubz, lbg=lbg, ubg=ubg, p=np.concatenate([p, w]), x0=x0)
        warm = start is not None and hot and start.elastic == is_elastic
        t0 = time.perf_counter()
        evaluated = self._newton.eval_time if self._newton is not None else 0.0
        evaluated_elastic = self._elastic_newton.eval_time if self._elastic_newton is not None else 0.0
        # in a sliver Newton is not tried first: it starts on the earlier stage's optimum, a
        # degenerate vertex, and ended there on multipliers of the wrong sign in 61 of 66
        # slivers along the exact reference front and in all of optimize's (0.8 ms each)
        if warm and not is_elastic and self.newton:
            # where the active set changed beyond what Newton mends: the compiled interior point from
            # the point alone, then Ipopt so (with its default barrier: measured 1.5 times as
            # fast here as a start with the multipliers; a sliver keeps the warm start: 1.8
            # times slower without it). Only from a solution nearby (a warm solve), as Newton:
            # from a made-up start (hot=False, the drums across R of a multi-start) it may end
            # in another basin than Ipopt's, and did (member 20 of the random family). On a
            # relaxation too, where m and n are flat and the two methods leave them at
            # different points (the branching and the later stage's starts differ, and so may
            # the tie-breaking T_act: README, Benchmarks). In a sliver too: 1,634 of the 105
            # reference fronts' 2,348 such solves, no point heavier; a sliver Ipopt solves
            # keeps its warm start
            quick = self._fast_paths(start, x0, lbz, ubz, lbg, ubg, args["p"], t0, evaluated, sliver)
            if quick is not None:
                return quick
            warm = sliver
        # the elastic problem from a solution nearby (a node's check from its start, which decides
        # whether the node is infeasible): the compiled interior point on the elastic NLP first,
        # its point put on its active set and verified by Newton (nothing less), then Ipopt so. Over the 105
        # reference fronts it took 552 of 577 such checks, and every point was the same (mass,
        # m, n and T_act) as with Ipopt's. Not in a sliver, nor on rows listed (their slacks
        # fixed at zero), nor from an elastic start (the diagnosis's search: Ipopt warm), nor
        # from a made-up one (the drums across R: no solution, as for a regular solve)
        if (is_elastic and elastic is True and start is not None and start.success and not start.elastic
                and self.newton and not sliver):
            found = self._interior_from(x0, lbz, ubz, lbg, ubg, args["p"], t0, evaluated_elastic, elastic=True)
            if found is not None:
                return found
        # an interval of R's cold root (branch-and-bound's, `interior`): the compiled interior
        # point from the study's start in the interval, as Ipopt's cold solve starts. On 120
        # random-family members optimize's optima were the same to 5e-9 in mass, at the same
        # (m, n) each, in 4.9 s against 11.2 s; the 105 reference fronts' masses the same to
        # 1e-8 (Ipopt solves 743 -> 413), and the random family's 88 fronts with m and n fixed
        # too, but one point 7.5e-8 lighter. Not for enumeration's roots, the reference that
        # branch-and-bound is tested against, which stay Ipopt's
        if interior and start is None and not is_elastic and self.newton and not sliver:
            found = self._interior_from(x0, lbz, ubz, lbg, ubg, args["p"], t0, evaluated)
            if found is not None:
                return found
        if warm:
            lam_x0 = start.lam_x
            if start.held is not None:
                lam_x0 = lam_x0.copy()
                lam_x0[start.held[0]] = 0.0
            args.update(lam_g0=start.lam_g, lam_x0=lam_x0)
        solver = self._solver(warm, is_elastic, max_iter)
        sol, stats = call_solver(solver, args)  # Ctrl-C stops here; CasADi's messages go into stats
        result = NLPSolution(z=sol["x"], lam_g=sol["lam_g"], lam_x=sol["lam_x"], f=float(sol["f"][0]),
                             status=stats["return_status"], success=bool(stats["success"]),
                             iterations=int(stats["iter_count"]), wall_time=0.0, elastic=is_elastic,
                             callback_time=sum(v for k, v in stats.items() if k.startswith("t_wall_nlp_")))
        if result.success and not is_elastic and self.newton:
            # an interior point stops a little inside its active bounds (by about mu/multiplier:
            # 1e-7 of B where trench_width holds B on its own bound): Newton on the active set it
            # found puts them on their bounds, so that a solution does not depend on the path to it
            exact = self._kkt().solve(result.z, result.lam_g, result.lam_x, lbz, ubz, lbg, ubg, args["p"])
            check_interrupted()
            if exact is not None and exact.f <= result.f + 1e-9 * max(1.0, abs(result.f)):
                result.z, result.lam_g, result.lam_x, result.f = exact.z, exact.lam_g, exact.lam_x, exact.f
                result.method = "ipopt+newton"
        result.wall_time = time.perf_counter() - t0
        if self._newton is not None:
            result.callback_time += self._newton.eval_time - evaluated
        if self._elastic_newton is not None:  # an elastic check's interior point, before Ipopt
            result.callback_time += self._elastic_newton.eval_time - evaluated_elastic
        return result

    def newton_solve(self, weights: Mapping[str, float], start: NLPSolution, *, fixed=None, box=None,
                     eps: Mapping[str, float] | None = None) -> NLPSolution | None:
        """The warm re-solve of ``solve`` by Newton alone (no Ipopt after it): its verified KKT
        point near `start`, or None where Newton does not verify one (or is off)."""
        return self._newton_from(start, *self._limits(weights, fixed, box, eps))

    def quick_solve(self, weights: Mapping[str, float], start: NLPSolution, *, fixed=None, box=None,
                    eps: Mapping[str, float] | None = None) -> NLPSolution | None:
        """The warm re-solve of ``solve`` by its fast paths alone: Newton from `start`, then the
        compiled interior point from its point; None where neither verifies one (or Newton is
        off): then Ipopt."""
        if not self.newton or start.elastic:
            return None
        lbz, ubz, lbg, ubg, p = self._limits(weights, fixed, box, eps)
        t0, evaluated = time.perf_counter(), self._kkt().eval_time
        return self._fast_paths(start, np.clip(start.z[: self.n_vars], lbz, ubz), lbz, ubz, lbg, ubg, p, t0, evaluated)

    def _fast_paths(self, start: NLPSolution, x0, lbz, ubz, lbg, ubg, p, t0: float, evaluated: float,
                    sliver: bool = False) -> NLPSolution | None:
        """A warm regular solve's fast paths: Newton from `start` (not in a sliver), then the
        compiled interior point from x0; the first that verifies, or None (then Ipopt)."""
        return ((None if sliver else self._newton_from(start, lbz, ubz, lbg, ubg, p))
                or self._interior_from(x0, lbz, ubz, lbg, ubg, p, t0, evaluated))

    def _newton_from(self, start: NLPSolution, lbz, ubz, lbg, ubg, p) -> NLPSolution | None:
        if not self.newton or start.elastic:
            return None
        t0, evaluated = time.perf_counter(), self._kkt().eval_time
        if start.held is None:
            kkt = self._kkt().solve(start.z[: self.n_vars], start.lam_g, start.lam_x, lbz, ubz, lbg, ubg, p)
        else:
            j, lo, hi = start.held
            lbz0, ubz0 = lbz.copy(), ubz.copy()
            lbz0[j], ubz0[j] = max(lbz[j], lo), min(ubz[j], hi)
            self._tie_bounds(lbz0, ubz0, p)  # the bounds under which the start is the solution
            kkt = self._kkt().follow(start.z[: self.n_vars], start.lam_g, start.lam_x, lbz0, ubz0,
                                     lbz, ubz, lbg, ubg, p)
        check_interrupted()  # CasADi's function calls swallow a Ctrl-C too
        return self._verified(kkt, NEWTON_STATUS, "newton", t0, evaluated)

    def _interior_from(self, x0: np.ndarray, lbz, ubz, lbg, ubg, p, t0: float, evaluated: float,
                       elastic: bool = False) -> NLPSolution | None:
        """The compiled interior point's optimum from x0 (on the elastic NLP where `elastic`),
        put exactly on its active set by Newton and verified (ActiveSetNewton.interior), or None
        (then Ipopt). Where Newton does not verify a regular solve's optimum, the interior point's
        own is taken where it meets every row and bound, the first-order conditions (as a start
        is in ``stationary``) and the second-order one on the constraints active at it
        (kkt.curved_upwards: no saddle): at a degenerate vertex, where more constraints are
        active than hold the point and the multipliers are not unique, Newton's ended of the
        wrong sign (the slivers of a lexicographic stage: 636 of the 105 reference fronts'
        interior-point optima were taken so; Ipopt's own solution there does not verify either,
        and is taken as it is). Not on the elastic NLP, whose optimum
        decides a node's feasibility: there Ipopt solves, as before. t0, evaluated: when the
        solve began and the model's time until then (its times include the Newton tried
        before, as an Ipopt solve's do)."""
        found = self._kkt(elastic).interior(x0, lbz, ubz, lbg, ubg, p)
        check_interrupted()
        if found is not None and not found.on_active_set:
            if elastic or self._first_order(found.z, found.lam_g, lbz, ubz, lbg, ubg, p, second_order=True) is None:
                return None
            return self._verified(found, INTERIOR_FIRST_ORDER_STATUS, "interior", t0, evaluated)
        return self._verified(found, INTERIOR_STATUS, "interior+newton", t0, evaluated, elastic)

    def _verified(self, found, status: str, method: str, t0: float, evaluated: float,
                  elastic: bool = False) -> NLPSolution | None:
        """A verified point of ActiveSetNewton (None: none; of the elastic NLP where `elastic`) as a
        solution with this status: its times since t0, the model's since it had taken
        `evaluated` seconds."""
        if found is None:
            return None
        return NLPSolution(found.z, found.lam_g, found.lam_x, found.f, status, True, found.iterations,
                           time.perf_counter() - t0, elastic=elastic, method=method,
                           callback_time=self._kkt(elastic).eval_time - evaluated)

    def stationary(self, weights: Mapping[str, float], start: NLPSolution, *, fixed=None,
                   eps: Mapping[str, float] | None = None) -> NLPSolution | None:
        """`start` as the solution of this problem where it is feasible and already meets its
        first-order conditions (kkt.meets_first_order: no direction that the active
        constraints allow lowers the objective), else None. Its value is this objective's; its
        point and multipliers are the start's (where the next point of a front starts: the
        multipliers that meet these conditions need not be unique at such a degenerate point,
        and starting from a choice of them lost two points of the exact reference front).

        A lexicographic polish (SizingProblem.solve, sliver) starts on the earlier stage's
        optimum, where the tie-breaking objective (T_act) is mostly as low as the sliver allows
        already: at 82 of the 100 polishes of the two 50-point reference fronts, where Ipopt
        had ended 9 iterations (3.6 ms) later within 2e-9 (relative) of the start's T_act."""
        if not self.newton:  # Ipopt alone, the reference of the fast paths
            return None
        lbz, ubz, lbg, ubg, p = self._limits(weights, fixed, None, eps)
        z = start.z[: self.n_vars]
        t0, evaluated = time.perf_counter(), self._kkt().eval_time
        f = self._first_order(z, start.lam_g, lbz, ubz, lbg, ubg, p)
        if f is None:
            return None
        return replace(start, f=f, status=STATIONARY_STATUS, success=True, iterations=0, held=None,
                       bound=None, wall_time=time.perf_counter() - t0, method="stationary",
                       callback_time=self._kkt().eval_time - evaluated)

    def _first_order(self, z, lam_g, lbz, ubz, lbg, ubg, p, second_order: bool = False) -> float | None:
        """The objective's value at z where z meets every bound, every row to ROW_TOL and the
        first-order conditions (kkt.meets_first_order) of the problem with these limits, and
        where `second_order` the second-order one with the multipliers lam_g
        (kkt.curved_upwards); else None."""
        f, g, J, grad, H = self._kkt().evaluate(z, p, lam_g)
        inside = ((z >= lbz).all() and (z <= ubz).all() and (g <= ubg + ROW_TOL * np.maximum(1.0, np.abs(ubg))).all()
                  and (g >= lbg - ROW_TOL * np.maximum(1.0, np.abs(lbg))).all())
        ok = (inside and meets_first_order(grad, J, z, g, lbz, ubz, lbg, ubg)
              and (not second_order or curved_upwards(H, J, z, g, lbz, ubz, lbg, ubg)))
        return f if ok else None

    def _limits(self, weights: Mapping[str, float], fixed, box, eps):
        """(lbz, ubz, lbg, ubg, p) of a solve at the study's parameters (``solve``'s, without
        elastic slacks): where Newton alone and the first-order check look."""
        return (*self.bounds(fixed, box, self.p0), *self._row_bounds(eps),
                np.concatenate([self.p0, self._weights(weights)]))

    def _weights(self, weights: Mapping[str, float]) -> np.ndarray:
        return np.array([weights.get(k, 0.0) for k in self.objectives])

    def _row_bounds(self, eps: Mapping[str, float] | None):
        """(lbg, ubg) of the rows (<= 0), the ties (= 0) and the objectives (<= eps, scaled)."""
        n = self.n_rows + self.n_ties
        lbg = np.full(n + len(self.objectives), -np.inf)
        lbg[self.n_rows:n] = 0.0
        ubg = np.full(n + len(self.objectives), np.inf)
        ubg[:n] = 0.0
        for i, k in enumerate(self.objectives):
            if eps and k in eps:
                ubg[n + i] = eps[k] / self.objective_scale[i]
        return lbg, ubg

    # -- reading a solution ----------------------------------------------------------------
    def design(self, z: np.ndarray, params: np.ndarray | None = None, context: int = 0) -> dict[str, float]:
        """Every variable and model output of decision vector z in a context (SI)."""
        p = self.p0 if params is None else params
        values = self._outputs[context].values(z[: self.n_vars], p)[0]
        out = dict(zip(self._ns_names, map(float, values)))
        n_base = len(self.param_names) // len(self.contexts)
        for i, k in enumerate(self.param_names[:n_base]):
            out.setdefault(k, float(p[context * n_base + i]))
        return out

    def row_table(self, z: np.ndarray, params: np.ndarray | None = None):
        """(value, limit) of every row, SI."""
        p = self.p0 if params is None else params
        return self._row_values.values(z[: self.n_vars], p)

    def parameter_gradient(self, sol: NLPSolution, weights: Mapping[str, float],
                           params: np.ndarray | None = None) -> np.ndarray:
        """d f*/d p by the envelope theorem (gradient of the Lagrangian at the optimum),
        in units of the weighted, scaled objective."""
        p = self.p0 if params is None else params
        w = np.array([weights.get(k, 0.0) for k in self.objectives])
        return self._lagrangian_grad_p.values(sol.z[: self.n_vars], np.concatenate([p, w]), sol.lam_g)[0]

    def row_elasticity_terms(self, sol: NLPSolution, params: np.ndarray | None = None) -> np.ndarray:
        """lam_i * d g_i / d p_k (rows x parameters): each row's share of d f*/d p_k
        (scaled objective), so that rows sharing a parameter are told apart."""
        p = self.p0 if params is None else params
        jac = self._row_parameter_jacobian.values(sol.z[: self.n_vars], p)[0].reshape(self.n_rows, len(p), order="F")
        return sol.lam_g[: self.n_rows, None] * jac

    def needs_relaxation(self, sol: NLPSolution) -> bool:
        """An elastic solution whose rows need a relaxation (total scaled slack above
        FEASIBLE_SLACK): the problem it relaxes is infeasible, as far as a local solve tells."""
        return float(np.sum(self.slacks(sol) / self.row_scale)) >= FEASIBLE_SLACK

    def slacks(self, sol: NLPSolution) -> np.ndarray:
        """Each row's violation at an elastic solution, SI (0 where the row holds)."""
        if not sol.elastic:
            return np.zeros(self.n_rows)
        return np.maximum(sol.z[self.n_vars:], 0.0) * self.row_scale


def _oracle(solver: BufferedFunction) -> list:
    """The functions an Ipopt solver calls (its NLP and each derivative it built), under the
    names by which a solver built on a library looks them up."""
    function = solver.function
    return [function.oracle(), *(function.get_function(name) for name in function.get_function())]


def _reading(name: str, inputs, outputs) -> BufferedFunction:
    """A function of the model on numpy arrays (dense results, through the buffer interface)."""
    return BufferedFunction(ca.Function(name, inputs, [ca.densify(o) for o in outputs]))


@functools.lru_cache(maxsize=4096)
def _exit_angle(x: float) -> float:
    """The exit angle at depth ratio x (a float), kept: a front's bounds ask the same few."""
    return float(kin.exit_angle(x))


def _scale(lower: float, upper: float) -> float:
    m = max(abs(lower), abs(upper))
    return m if math.isfinite(m) and m > 0 else 1.0


def _magnitude(a: float, b: float) -> float:
    m = max(abs(a), abs(b))
    return m if math.isfinite(m) and m > 1e-12 else 1.0


_BUILT = threading.local()  # per thread: the NLPs of the last studies sized (see built)
KEEP_BUILT = 8


def built(study: Study, objectives: Sequence[str] | None = None) -> SizingProblem:
    """The NLP of `study` over `objectives` (default: the study's), built once per thread and
    kept for KEEP_BUILT studies (the oldest built goes first): a notebook that sizes a study
    again, a front's points, a batch's cases. Keyed by the study's whole content (its
    parameters, variables, limits, rows and objective, as written by to_dict), so a study that
    differs in any value gets an NLP of its own; built on a copy of the study, so that editing
    the study's mappings in place afterwards changes no NLP kept here: a result never depends
    on what was sized before it. Per thread, because an NLP's solves share their memory (a
    Dask worker with several threads runs several cases of one study at once)."""
    objectives = tuple(dict.fromkeys(objectives or study.objective))
    key = (study.name, json.dumps(study.to_dict(), sort_keys=True, default=str), objectives)
    kept = _kept()
    problem = kept.get(key)
    if problem is None:
        while len(kept) >= KEEP_BUILT:
            kept.pop(next(iter(kept)))
        problem = kept[key] = SizingProblem(copy.deepcopy(study), objectives)
    return problem


def _kept() -> dict[tuple, SizingProblem]:
    if not hasattr(_BUILT, "problems"):
        _BUILT.problems = {}
    return _BUILT.problems


def clear_built() -> None:
    """Forget the NLPs `built` keeps in this thread (a benchmark timing a study's first optimum,
    a test)."""
    _kept().clear()
