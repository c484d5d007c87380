"""Robust sizing: one machine for every section of a route.

The study's scenarios (``[[scenario]]`` or a CSV, ``trenchopt.scenarios``) become the contexts
of one NLP (``SizingProblem`` with contexts): the machine, the study's free variables other than
the operating ones (R, B, m, n, mass, T_act, X1), is shared; each section has its own operating
point (U, f, and d when d is free), its own parameters and limits (the scenario's overrides) and
every enabled row. The optimum is ``solve_lexicographic`` on that NLP: exact integers m, n by
branch-and-bound (every node an Ipopt solve of the whole route), lexicographic objectives.

Objectives are shared quantities (the machine's variables: its mass is the same in every
section) or ``route_time``, the route's cutting time sum_s length_s/U_s (the scenarios must then
be given by length). A route-time limit, ``route_time = { route_time_max = "40 h" }`` under
[constraints], bounds that sum in every solve (the epsilon bound of the route-time objective row).

The operating point reported in each section is the fastest advance the machine allows there:
with the machine fixed at the optimum the route time is minimised (one NLP; once the machine is
fixed the sections are independent, so each U_s is that section's largest feasible speed, what
the operating envelope finds at the section's depth; f is not always unique). When route_time is
an objective the optimum already fixes the speeds, and no such stage is run.

Multipliers and elasticities are those of the first objective at the final integer choice (as
``sizing.solve`` reports them for one context): each row belongs to one section
(``problem.row_contexts``); its multiplier is d J/d limit, its elasticity d ln J/d ln p for the
row's limit parameter p *of its own section* (``C_T@weak seabed`` in the NLP's parameters), by
the envelope theorem. A row "sizes the machine" when its multiplier is non-zero (above the
solver's noise); a row can be on its limit in a section at the reported operating point (the
machine driven as fast as it goes) without sizing anything.

What sizes what (:class:`Sizing`). At a lexicographic stage's optimum (objective J, at the final
integer choice), KKT stationarity in each shared quantity x reads

    dJ/dx + sum_e mu_e dJ_e/dx + sum_(s,i) lam_si dg_si/dx + lam_x = 0,

with g_si <= 0 row i of section s (its exit angle eliminated through the section's tie
R(1 - cos theta_m) = d, so dg/dx is the row's total derivative at the section's fixed operating
point), lam_si >= 0 its multiplier, mu_e the multipliers of earlier objectives held at their
optimum (a later stage) and lam_x the multiplier of x's bound or, for m and n, of the integer
choice. Each term is a force on x: a row term lam dg/dx < 0 holds x from below (the row would
fail were x smaller), > 0 from above; the objective terms are the pull. The rule: x is *sized
by* the largest holding term on the side the objectives pull against (from below when they pull
x down, as they pull the mass); its share is that term over the sum of the terms on its side. When
the objectives do not act on x (R, B with the mass objective: the mass is its own variable), x
sits where the rows in tension balance, and both sides' largest holders are given. The terms are
read at the first stage in which any of them is significant (|term| times x's scale above 1e-6
of the stage's objective): T_act, free at the least mass, is read at the stage that minimises it.
The terms sum to zero at a KKT point; the residual is kept (``Sizing.residual``) as a check.

The check: every section's design (the machine and the section's operating point) is also
re-evaluated on its own, ``sizing.solve.check`` on the scenario's study (``model.evaluate`` on
floats and every constraint row), and the result says whether it passes.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace

import casadi as ca
import numpy as np

from ..constraints import GROUPS
from ..errors import InputError
from ..model import evaluate
from ..scenarios import Scenario, route_length, scenario_study
from ..study import Study
from .integer import INFEASIBLE, IntegerOptimum, integer_names, solve_node
from .problem import OPERATING, ROUTE_TIME, Context, NLPSolution, SizingProblem
from .relax import FEASIBLE_SLACK, elastic_search
from .result import SizingResult
from .solve import ACTIVE_TOL, LEXICOGRAPHIC_RTOL, SENSITIVE, check, constraint_table, solve_lexicographic

ROUTE_LIMIT = "route_time_max"
NEGLIGIBLE = 1e-6  # a force on a shared quantity below this share of the objective is solver noise
RESIDUAL_TOL = 1e-3  # stationarity of a shared quantity met to this share of its largest force


# -- the problem ---------------------------------------------------------------------------------
def shared_variables(study: Study) -> tuple[str, ...]:
    """The machine: the study's free variables that every section shares (not U, f, d)."""
    return tuple(k for k in study.variables if k not in OPERATING)


def robust_objectives(study: Study, objective: Sequence[str] | None = None) -> tuple[str, ...]:
    """`objective` (default the study's), checked: shared quantities or route_time."""
    objective = tuple(objective or study.objective)
    shared = shared_variables(study)
    for name in objective:
        base = name[1:] if name.startswith("-") else name
        if base == ROUTE_TIME and not name.startswith("-"):
            continue
        if base not in shared:
            raise InputError(f"objective {name}: not a quantity the sections share; a robust objective is one of "
                             f"the machine's variables ({', '.join(shared)}) or route_time")
    return objective


def _scenarios(study: Study) -> tuple[Scenario, ...]:
    if not study.scenarios:
        raise InputError(f"study {study.name!r}: no scenarios to size for (give [[scenario]] tables or "
                         "--scenarios FILE.csv)")
    return tuple(study.scenarios)


def _needs_lengths(study: Study, why: str) -> None:
    if route_length(study.scenarios) is None:
        raise InputError(f"{why}: the scenarios are given by share; give each a length (the route time needs "
                         "the route's length)")


class RouteProblem(SizingProblem):
    """The NLP of the route: one context per scenario (the machine shared, each section its own
    operating point). ``design`` also reads the route's cutting time, as an output."""

    def __init__(self, study: Study, objectives: Sequence[str]):
        scenarios = _scenarios(study)
        self.scenarios = scenarios
        self.route_known = route_length(scenarios) is not None
        # without lengths the sections' shares stand in for them: the route-time row then only
        # serves the fastest-advance stage (any positive weights give the same speeds), never a result
        contexts = [Context(sc.name, dict(sc.overrides), own_operating=True, rows=None,
                            length=sc.length if self.route_known else sc.share) for sc in scenarios]
        super().__init__(study, tuple(dict.fromkeys((*objectives, ROUTE_TIME))), contexts)
        self._section_rows = None

    def design(self, z: np.ndarray, params: np.ndarray | None = None, context: int = 0) -> dict[str, float]:
        out = super().design(z, params, context)
        if self.route_known:
            out[ROUTE_TIME] = self.route_time(z, params)
        return out

    def route_time(self, z: np.ndarray, params: np.ndarray | None = None) -> float:
        """sum over the sections of length/U [s]."""
        return math.fsum(c.length / SizingProblem.design(self, z, params, ci)["U"]
                         for ci, c in enumerate(self.contexts))

    def section_parameters(self, ci: int) -> np.ndarray:
        """The parameter and limit values of section `ci` (the study's names, in its order)."""
        n = len(self.param_names) // len(self.contexts)
        return self.p0[ci * n:(ci + 1) * n]

    def section_rows(self):
        """A CasADi function (every study variable, section parameters) -> the violations of the
        rows of one section, in the NLP's order, with the exit angle computed from d/R (so its
        Jacobian is the rows' total derivative, the tie eliminated); and its Jacobian in the
        shared variables. Built once."""
        if self._section_rows is None:
            study = self.study
            names = tuple(study.variables)
            base = self.param_names[: len(self.param_names) // len(self.contexts)]
            x = ca.SX.sym("x", len(names))
            p = ca.SX.sym("p", len(base))
            ns = {k: p[i] for i, k in enumerate(base)}
            ns.update({k: x[i] for i, k in enumerate(names)})
            ns.update(evaluate(ns, study.law, "mass_model"))
            g = ca.vertcat(*(r.violation(ns) for grp in study.constraints for r in GROUPS[grp]))
            shared = [names.index(k) for k in shared_variables(study)]
            jac = ca.jacobian(g, ca.vertcat(*(x[j] for j in shared)))
            self._section_rows = ca.Function("section_rows", [x, p], [g, jac])
        return self._section_rows


def robust_problem(study: Study, objective: Sequence[str] | None = None) -> RouteProblem:
    """The route's NLP for these objectives (checked), built once, solved many times."""
    objective = robust_objectives(study, objective)
    if ROUTE_TIME in objective:
        _needs_lengths(study, "objective route_time")
    if ROUTE_LIMIT in study.limits:
        _needs_lengths(study, "constraints.route_time")
    return RouteProblem(study, objective)


# -- the result ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Holder:
    """A force on a shared quantity at an optimum: a row of a section, a bound or an integer
    choice (holding it), or an objective (pulling it). term: lam*dg/dx in objective units per
    SI unit of the quantity (< 0 holds it from below)."""

    by: str  # the row's name, "lower bound", "upper bound", "integer choice" or "objective NAME"
    section: str  # the scenario a row belongs to ("" for the others)
    side: str  # a holder: "below" or "above" (the side it holds); an objective: "down" or "up" (its pull)
    term: float
    share: float  # of the total of its side's holders (of the pull, for an objective)


@dataclass(frozen=True)
class Sizing:
    """What sizes one shared quantity (the rule is in the module's docstring)."""

    quantity: str
    value: float
    stage: str  # the objective whose optimum the forces are read at
    pull: str  # "down", "up" (where the objectives push it) or "" (they do not act on it)
    holders: tuple[Holder, ...]  # the holding forces above the noise, largest first
    pulls: tuple[Holder, ...]  # the objectives' forces
    residual: float  # |sum of every force| / largest force (0 at an exact KKT point)

    @property
    def sized_by(self) -> tuple[Holder, ...]:
        """The largest holder on the side the objectives pull against; both sides' largest when
        they do not pull."""
        sides = {"down": ("below",), "up": ("above",), "": ("below", "above")}[self.pull]
        out = []
        for side in sides:
            on_side = [h for h in self.holders if h.side == side]
            if on_side:
                out.append(on_side[0])
        return tuple(out)


@dataclass(frozen=True)
class RouteSection:
    """The robust machine in one section: its result there (the section's operating point, every
    row with the robust NLP's multiplier and elasticity), and the same design checked on its own."""

    scenario: Scenario
    result: SizingResult
    check: SizingResult
    binding: tuple[str, ...]  # rows whose multiplier is non-zero: they size the machine
    at_limit: tuple[str, ...]  # rows on their limit at this operating point

    @property
    def passes(self) -> bool:
        return self.check.success


@dataclass(frozen=True)
class RobustResult:
    """One machine for the route: the shared design, each section's operating point, margins,
    multipliers and elasticities, what sizes what, and (``route.with_own_optima``) each
    section's own optimum."""

    study: str
    study_hash: str
    law: str
    objective: tuple[str, ...]
    status: str  # "optimal", "infeasible", "solver_failure"
    success: bool
    objective_values: dict[str, float]
    machine: dict[str, float]  # the shared variables, SI
    scenarios: tuple[Scenario, ...]
    sections: tuple[RouteSection, ...]  # one per scenario (empty when no design was found)
    sizes: tuple[Sizing, ...]  # what sizes each shared quantity
    route_time: float  # [s] at the reported operating points (nan: the route has no lengths)
    route_time_max: float | None  # the route-time limit [s], if the study sets one
    # d J/d route_time_max of each objective's stage [its SI unit per s] (0: the limit does not bind it)
    route_time_multipliers: dict[str, float]
    solver: dict
    notes: tuple[str, ...] = ()
    diagnosis: tuple[str, ...] = ()  # an infeasible route: the least relaxation, row by row
    own: tuple[SizingResult | None, ...] = ()  # each scenario's own optimum (batch), when attached

    # what a front (pareto.Front) reads of a point
    @property
    def design(self) -> dict[str, float]:
        return self.machine

    @property
    def outputs(self) -> dict[str, float]:
        """The machine, the objectives' values (unsigned names) and the route time."""
        out = dict(self.machine)
        out.update({k.lstrip("-"): (-v if k.startswith("-") else v) for k, v in self.objective_values.items()})
        if math.isfinite(self.route_time):
            out[ROUTE_TIME] = self.route_time
        return out

    @property
    def passes(self) -> bool:
        """Every section's design, re-evaluated on its own, passes every row."""
        return bool(self.sections) and all(s.passes for s in self.sections)

    def section(self, name: str) -> RouteSection:
        for s in self.sections:
            if s.scenario.name == name:
                return s
        raise KeyError(name)

    def binding(self) -> list[tuple[str, str, float]]:
        """(section, row, elasticity) of every row that sizes the machine, most sensitive first."""
        rows = []
        for s in self.sections:
            for c in s.result.constraints:
                if c.name in s.binding:
                    rows.append((s.scenario.name, c.name, c.elasticity))
        return sorted(rows, key=lambda r: -abs(r[2]) if math.isfinite(r[2]) else 0.0)

    def costs(self) -> list[dict]:
        """Per section: its own optimum's shared objectives against the robust machine's (what
        robustness costs there). Needs the own optima attached."""
        rows = []
        shared = [o for o in self.objective if o.lstrip("-") != ROUTE_TIME]
        for sc, own in zip(self.scenarios, self.own):
            row = {"scenario": sc.name, "status": own.status if own is not None else "not sized"}
            for o in shared:
                base = o.lstrip("-")
                robust = self.outputs.get(base, math.nan)
                alone = own.outputs.get(base, math.nan) if own is not None and own.success else math.nan
                row.update({f"{base} own": alone, f"{base} robust": robust, f"{base} cost": robust - alone})
            if own is not None and own.success:
                row.update({f"{k} own": own.design[k] for k in self.machine if k in own.design})
            rows.append(row)
        return rows

    # -- data ---------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        from .. import __version__
        from ..jsonable import plain

        return plain({
            "trenchopt_robust": 1, "trenchopt_version": __version__, "study": self.study,
            "study_hash": self.study_hash, "law": self.law, "objective": list(self.objective),
            "status": self.status, "success": self.success, "objective_values": self.objective_values,
            "machine": self.machine, "scenarios": [s.to_dict() for s in self.scenarios],
            "sections": [{"scenario": s.scenario.name, "result": s.result.to_dict(), "check": s.check.to_dict(),
                          "binding": list(s.binding), "at_limit": list(s.at_limit)} for s in self.sections],
            "sizes": [asdict(s) for s in self.sizes], "route_time": self.route_time,
            "route_time_max": self.route_time_max, "route_time_multipliers": self.route_time_multipliers,
            "solver": self.solver, "notes": list(self.notes), "diagnosis": list(self.diagnosis),
            "own": [None if o is None else o.to_dict() for o in self.own]})

    def to_json(self, indent: int = 2) -> str:
        from ..jsonable import dumps

        return dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_dict(cls, data: Mapping) -> RobustResult:
        """The inverse of ``to_dict``; a file that is not one is an InputError naming the field."""
        from .result_schema import ResultError

        if not isinstance(data, Mapping) or data.get("trenchopt_robust") != 1:
            raise InputError("not a trenchopt robust result (no trenchopt_robust: 1)")
        try:
            scenarios = tuple(Scenario(s["name"], s["share"], s["overrides"], s.get("length"))
                              for s in data["scenarios"])
            sections = tuple(RouteSection(sc, SizingResult.from_dict(s["result"]), SizingResult.from_dict(s["check"]),
                                          tuple(s["binding"]), tuple(s["at_limit"]))
                             for sc, s in zip(scenarios, data["sections"]))
            sizes = tuple(Sizing(**{**s, "holders": tuple(Holder(**h) for h in s["holders"]),
                                    "pulls": tuple(Holder(**h) for h in s["pulls"])}) for s in data["sizes"])
            nan = lambda v: math.nan if v is None else float(v)  # noqa: E731 (JSON null is nan)
            return cls(study=data["study"], study_hash=data["study_hash"], law=data["law"],
                       objective=tuple(data["objective"]), status=data["status"], success=bool(data["success"]),
                       objective_values=dict(data["objective_values"]), machine=dict(data["machine"]),
                       scenarios=scenarios, sections=sections, sizes=sizes, route_time=nan(data["route_time"]),
                       route_time_max=data["route_time_max"],
                       route_time_multipliers={k: nan(v) for k, v in data["route_time_multipliers"].items()},
                       solver=dict(data["solver"]),
                       notes=tuple(data["notes"]), diagnosis=tuple(data["diagnosis"]),
                       own=tuple(None if o is None else SizingResult.from_dict(o) for o in data["own"]))
        except ResultError as err:
            raise InputError(f"robust result: {err}") from None
        except (KeyError, TypeError, ValueError) as err:
            raise InputError(f"robust result: missing or malformed field ({err})") from None

    @classmethod
    def read(cls, path) -> RobustResult:
        """A robust result saved as JSON (``trenchopt robust`` writes result.json)."""
        from ..jsonable import read_json

        data = read_json(path, "a trenchopt robust result")
        try:
            return cls.from_dict(data)
        except InputError as err:
            raise InputError(f"{path}: {err}") from None

    def __str__(self) -> str:
        from .robust_text import robust_text

        return robust_text(self)

    def _repr_html_(self) -> str:
        """Jupyter: the robust design review, inline."""
        from ..report.html import report_fragment
        from ..report.robust import robust_report

        return report_fragment(robust_report(self))


# -- solving -------------------------------------------------------------------------------------
def robust_optimize(study: Study, objective: Sequence[str] | None = None, *, method: str = "branch_and_bound",
                    problem: RouteProblem | None = None) -> RobustResult:
    """One machine that meets every constraint in every section of the study's route, each
    section at its own operating point: the lexicographic, exact-integer optimum of `objective`
    (default the study's; shared quantities or route_time), within the study's route-time limit."""
    return solve_route(study, objective, method=method, problem=problem)[0]


def solve_route(study: Study, objective: Sequence[str] | None = None, *, method: str = "branch_and_bound",
                problem: RouteProblem | None = None, eps: Mapping[str, float] | None = None,
                start: NLPSolution | None = None, extra_starts: Sequence[NLPSolution] = (),
                incumbent: Mapping[str, int] | None = None, polish: Sequence[str] = ()):
    """:func:`robust_optimize` with the options of a front's point (``solve_lexicographic``'s):
    epsilon bounds, starts, an incumbent, tie-breaking objectives. Returns (result, the NLP
    solution of the last lexicographic stage, or None)."""
    t0 = time.perf_counter()
    objective = robust_objectives(study, objective)
    problem = problem or robust_problem(study, (*objective, *polish))
    bounds = dict(eps or {})
    if ROUTE_LIMIT in study.limits:
        _needs_lengths(study, "constraints.route_time")
        bounds[ROUTE_TIME] = min(bounds.get(ROUTE_TIME, math.inf), study.limits[ROUTE_LIMIT])
    sized, final = solve_lexicographic(study, objective, method=method, problem=problem, eps=bounds or None,
                                       start=start, extra_starts=extra_starts, incumbent=incumbent, polish=polish,
                                       diagnose_failure=False)
    solver = dict(sized.solver)
    if final is None:
        result = _failure(problem, study, objective, sized, method, bounds, solver)
        result.solver["wall_time"] = time.perf_counter() - t0
        return result, None
    record = IntegerOptimum(None, {})
    integers = {k: int(round(problem.value(final.z, k))) for k in integer_names(problem)}
    stages, held = _stages(problem, record, (*objective, *polish), bounds, integers, final)
    point, notes = _operating_point(problem, record, objective, stages, final)
    solver["statuses"] = dict(solver.get("statuses", {}))  # sized's own stay as they were
    record.add_to(solver)
    result = _result(problem, study, objective, stages, held, point, solver, [*sized.notes, *notes])
    result.solver["wall_time"] = time.perf_counter() - t0
    return result, final


def _stages(problem: RouteProblem, record: IntegerOptimum, names: Sequence[str], eps: Mapping[str, float],
            integers: Mapping[str, int], final: NLPSolution):
    """Each lexicographic stage re-solved at the final integer choice (its multipliers are what
    sizes what): [(objective, solution)], and the bounds the stages leave (each objective at
    its optimum)."""
    bounds = dict(eps)
    stages: list[tuple[str, NLPSolution]] = []
    start = final
    for name in names:
        sol = solve_node(problem, record, start, weights={name: 1.0}, fixed=dict(integers), eps=dict(bounds) or None)
        if not sol.success:
            if not stages:  # cannot happen at a choice the search solved; keep the search's own solution
                sol = final
            else:
                break
        value = sol.f * problem.objective_scale[problem.objectives.index(name)]
        bounds[name] = min(bounds.get(name, math.inf), value + LEXICOGRAPHIC_RTOL * max(abs(value), 1e-12))
        stages.append((name, sol))
        start = sol
    return stages, bounds


def _operating_point(problem: RouteProblem, record: IntegerOptimum, objective, stages, final):
    """The reported point: the last stage's machine, each section at its fastest advance."""
    last = stages[-1][1]
    if ROUTE_TIME in objective:
        return last, []
    machine = {k: problem.value(last.z, k) for k in shared_variables(problem.study)}
    fast = solve_node(problem, record, last, weights={ROUTE_TIME: 1.0}, fixed=machine)
    if fast.success:
        return fast, []
    return last, [f"the fastest advance with the machine fixed failed ({fast.status}); the operating points "
                  "shown are the optimum's own (not unique where a section does not size the machine)"]


def _result(problem: RouteProblem, study: Study, objective, stages, bounds, point: NLPSolution, solver: dict,
            notes) -> RobustResult:
    primary = stages[0][1]
    k0 = problem.objectives.index(objective[0])
    scale0 = problem.objective_scale[k0]
    J0 = primary.f * scale0
    lam = primary.lam_g[: problem.n_rows]
    multipliers = lam * scale0 / problem.row_scale
    dJ_dp = problem.parameter_gradient(primary, {objective[0]: 1.0}) * scale0
    terms = problem.row_elasticity_terms(primary) * scale0
    values, limits = problem.row_table(point.z)
    p = problem.p0
    sections = []
    first = problem.design(point.z)
    objective_values = {k: (-first[k[1:]] if k.startswith("-") else first[k]) for k in objective}
    for ci, (sc, ctx) in enumerate(zip(problem.scenarios, problem.contexts)):
        own = scenario_study(study, sc)

        def at(name: str, ci=ci, ctx=ctx) -> int | None:
            key = name if ci == 0 else f"{name}@{ctx.name}"
            return problem.param_names.index(key) if name and key in problem.param_names else None

        rows = [i for i, c in enumerate(problem.row_contexts) if c == ci]
        elasticities = []
        for i in rows:
            j = at(problem.rows[i].limit_param)
            elasticities.append(float(terms[i, j] * p[j] / J0) if j is not None and J0 != 0 else math.nan)
        table = constraint_table([problem.rows[i] for i in rows], values[rows], limits[rows], problem.row_scale[rows],
                                 multipliers[rows], elasticities, scaled_multipliers=lam[rows],
                                 outputs=problem.design(point.z, context=ci))
        # in a section, "active" is what sizes the machine (a multiplier of the route's optimum); a row
        # merely on its limit at the section's fastest advance is listed in RouteSection.at_limit
        at_limit = tuple(c.name for c, s in zip(table, problem.row_scale[rows]) if abs(c.margin) / s <= ACTIVE_TOL)
        table = tuple(replace(c, active=bool(lam[i] > SENSITIVE)) for c, i in zip(table, rows))
        sensitivities = {}
        for name in study.parameters:
            j = at(name)
            e = float(dJ_dp[j] * p[j] / J0) if j is not None and J0 != 0 else 0.0
            if abs(e) >= 1e-9:  # below: solver noise (as constraint_table treats elasticities)
                sensitivities[name] = e
        outputs = problem.design(point.z, context=ci)
        design = {k: outputs[k] for k in study.variables}
        result = SizingResult(
            study=own.name, study_hash=own.hash, law=study.law, objective=tuple(objective), status="optimal",
            success=True, objective_values=dict(objective_values), design=design, outputs=outputs,
            constraints=table, solver=solver,
            sensitivities=dict(sorted(sensitivities.items(), key=lambda kv: -abs(kv[1]))),
            notes=(f"section '{sc.name}' of a route of {len(problem.contexts)}: the machine is sized for the whole "
                   "route; the operating point is this section's",))
        binding = tuple(c.name for c in table if c.active)
        sections.append(RouteSection(sc, result, check(own, design), binding, at_limit))
    failing = [s.scenario.name for s in sections if not s.passes]
    if failing:
        notes = [*notes, f"re-evaluated on its own, the design fails in {', '.join(failing)} (see the checks)"]
    limit = study.limits.get(ROUTE_LIMIT)
    machine = {k: first[k] for k in shared_variables(study)}
    return RobustResult(
        study=study.name, study_hash=study.hash, law=study.law, objective=tuple(objective), status="optimal",
        success=True, objective_values=objective_values, machine=machine, scenarios=problem.scenarios,
        sections=tuple(sections), sizes=_what_sizes_what(problem, stages, point), route_time=first.get(ROUTE_TIME,
                                                                                                      math.nan),
        route_time_max=limit, route_time_multipliers=_limit_multipliers(problem, stages, limit),
        solver=solver, notes=tuple(notes))


def _limit_multipliers(problem: RouteProblem, stages, limit: float | None) -> dict[str, float]:
    """d J/d route_time_max at each stage's optimum (each objective in turn, the earlier ones held),
    up to a stage that minimises the route time itself (whose own optimum then bounds it)."""
    if limit is None:
        return {}
    k_rt = problem.objectives.index(ROUTE_TIME)
    out = {}
    for name, sol in stages:
        if name == ROUTE_TIME:
            break
        mu = max(float(sol.lam_g[problem.n_rows + problem.n_ties + k_rt]), 0.0)
        out[name] = float(mu * problem.objective_scale[problem.objectives.index(name)] / problem.objective_scale[k_rt])
    return out


def _failure(problem: RouteProblem, study: Study, objective, sized: SizingResult, method: str, eps, solver: dict):
    """No machine meets the route: what the least relaxation needs, row by row and section by section."""
    diagnosis = []
    if sized.status == "infeasible":
        elastic = elastic_search(problem, method, eps or None)
        elastic.add_to(solver)
        if elastic.solution is not None:
            slacks = problem.slacks(elastic.solution)
            from ..quantities import quantity
            from ..units import to_display

            for i, s in enumerate(slacks):
                if s > FEASIBLE_SLACK * problem.row_scale[i]:
                    row, section = problem.rows[i], problem.contexts[problem.row_contexts[i]].name
                    q = quantity(row.quantity)
                    diagnosis.append(f"{row.name} in '{section}': off by {to_display(row.quantity, s):.4g} "
                                     f"{q.display_unit} ({row.meaning})")
        elif elastic.statuses.get(INFEASIBLE):
            diagnosis.append("the elastic problem is infeasible too: a bound, not a constraint, stands in the way")
    return RobustResult(
        study=study.name, study_hash=study.hash, law=study.law, objective=tuple(objective), status=sized.status,
        success=False, objective_values={}, machine={}, scenarios=problem.scenarios, sections=(), sizes=(),
        route_time=math.nan, route_time_max=study.limits.get(ROUTE_LIMIT), route_time_multipliers={},
        solver=solver, notes=tuple(sized.notes), diagnosis=tuple(diagnosis))


# -- what sizes what -----------------------------------------------------------------------------
def _what_sizes_what(problem: RouteProblem, stages, point: NLPSolution) -> tuple[Sizing, ...]:
    names = shared_variables(problem.study)
    reported = problem.design(point.z)
    forces = [(stage, _forces(problem, stage, sol)) for stage, sol in stages]
    out = []
    for j, name in enumerate(names):
        col = problem.index(name)
        chosen = None
        for stage, (F, J) in forces:
            significant = [f for f in F[j] if abs(f[3]) * problem.scale[col] > NEGLIGIBLE * max(abs(J), 1e-12)]
            if significant:
                chosen = (stage, F[j], J)
                break
        if chosen is None:
            out.append(Sizing(name, reported[name], forces[-1][0], "", (), (), 0.0))
            continue
        stage, terms, J = chosen
        floor = NEGLIGIBLE * max(abs(J), 1e-12) / problem.scale[col]
        terms = [t for t in terms if abs(t[3]) > floor]
        pulls = [t for t in terms if t[0].startswith("objective ")]
        holds = [t for t in terms if not t[0].startswith("objective ")]
        net = sum(t[3] for t in pulls)
        pull = "down" if net > floor else "up" if net < -floor else ""
        total = {side: sum(abs(t[3]) for t in holds if t[2] == side) for side in ("below", "above")}
        pull_total = sum(abs(t[3]) for t in pulls) or 1.0
        holders = tuple(Holder(by, sec, side, float(v), float(abs(v) / total[side]))
                        for by, sec, side, v in sorted(holds, key=lambda t: -abs(t[3])))
        pullers = tuple(Holder(by, sec, "down" if v > 0 else "up", float(v), float(abs(v) / pull_total))
                        for by, sec, _, v in sorted(pulls, key=lambda t: -abs(t[3])))
        largest = max(abs(t[3]) for t in terms)
        residual = abs(math.fsum(t[3] for t in terms)) / largest
        out.append(Sizing(name, reported[name], stage, pull, holders, pullers, float(residual)))
    return tuple(out)


def _forces(problem: RouteProblem, stage: str, sol: NLPSolution):
    """Per shared variable, every force on it at `sol` (the optimum of objective `stage`):
    (by, section, side, term), term in scaled objective per SI unit; and the scaled objective."""
    study = problem.study
    names = shared_variables(study)
    F: list[list[tuple]] = [[] for _ in names]
    function = problem.section_rows()
    rows_of = {ci: [i for i, c in enumerate(problem.row_contexts) if c == ci] for ci in range(len(problem.contexts))}
    for ci, ctx in enumerate(problem.contexts):
        values = problem.design(sol.z, context=ci)
        x = np.array([values[k] for k in study.variables])
        _, jac = function(x, problem.section_parameters(ci))
        jac = np.array(jac)
        for local, i in enumerate(rows_of[ci]):
            weight = sol.lam_g[i] / problem.row_scale[i]
            if weight <= 0.0:
                continue
            for j in range(len(names)):
                term = weight * jac[local, j]
                if term != 0.0:
                    F[j].append((problem.rows[i].name, ctx.name, "below" if term < 0 else "above", term))
    offset = problem.n_rows + problem.n_ties
    for k, objective in enumerate(problem.objectives):
        # the stage's own objective (weight 1), and earlier objectives held at their optimum (mu)
        weight = 1.0 if objective == stage else max(sol.lam_g[offset + k], 0.0)
        base = objective.lstrip("-")
        if weight == 0.0 or base not in names:
            continue
        sign = -1.0 if objective.startswith("-") else 1.0
        term = weight * sign / problem.objective_scale[k]
        F[names.index(base)].append((f"objective {objective}", "", "below" if term < 0 else "above", term))
    for j, name in enumerate(names):
        col = problem.index(name)
        term = sol.lam_x[col] / problem.scale[col]
        if term != 0.0:
            F[j].append((_bound_name(study.variables[name], sol.z[col] * problem.scale[col], term), "",
                         "below" if term < 0 else "above", float(term)))
    return F, sol.f


def _bound_name(var, value: float, term: float) -> str:
    """'lower bound', 'upper bound', or for m and n 'integer choice' (', its upper bound')."""
    side = "lower" if term < 0 else "upper"
    if not var.integer:
        return f"{side} bound"
    at = var.lower if side == "lower" else var.upper
    return "integer choice" + (f", its {side} bound" if abs(value - at) < 0.5 else "")
