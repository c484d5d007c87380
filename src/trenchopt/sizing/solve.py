"""Sizing a study: the lexicographic, exact-integer optimum, its constraint table and
sensitivities; and ``check``, which evaluates a given design against the same constraints.
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..model import evaluate
from ..study import Study
from ..constraints import Row, rows_of
from ..expressions import defined_values
from .integer import IntegerOptimum, branch_and_bound, enumerate_integers
from .problem import NLPSolution, SizingProblem, built
from .margins import fails, relative_of
from .relax import diagnose, elastic_search, feasible_choices, is_feasible
from .result import ConstraintResult, SizingResult

METHODS = {"branch_and_bound": branch_and_bound, "enumerate": enumerate_integers}
# A later lexicographic stage keeps the earlier objectives within this of their optimum.
LEXICOGRAPHIC_RTOL = 1e-8
ACTIVE_TOL = 1e-5  # a row within this (scaled) of its limit is active
SENSITIVE = 1e-6  # ... and so is a row whose (scaled) multiplier exceeds this


def optimize(study: Study, method: str = "branch_and_bound", problem: SizingProblem | None = None) -> SizingResult:
    """The least-`study.objective` integer design (lexicographic over its objectives)."""
    return solve_lexicographic(study, study.objective, method=method, problem=problem)[0]


def solve_lexicographic(study: Study, objective: Sequence[str], *, method: str = "branch_and_bound",
                        problem: SizingProblem | None = None, eps: Mapping[str, float] | None = None,
                        start: NLPSolution | None = None, extra_starts: Sequence[NLPSolution] = (),
                        incumbent: Mapping[str, int] | None = None, polish: Sequence[str] = (),
                        diagnose_failure: bool = True, neighbour: NLPSolution | None = None):
    """Minimise `objective` lexicographically over exact integers, with J_k <= eps[k] for the
    bounded objectives (a Pareto sub-problem); then minimise each of `polish` in turn at the
    final integer choice (one NLP each: a cheap tie-break of the continuous variables).
    neighbour: a front's solved point on the other side of this one from `start`: a root of
    each stage's branch-and-bound from it too, but of a later stage whose start lies in an
    interval of R with a carried root, which searches those intervals only
    (integer.root_starts); enumeration has no roots.
    Returns (result, final NLP solution or None)."""
    if method not in METHODS:
        raise InputError(f"method={method!r}: valid are {', '.join(METHODS)}")
    t0 = time.perf_counter()
    problem = problem or built(study, objective)
    search = METHODS[method]
    bounds: dict[str, float] = dict(eps or {})
    stages: list[IntegerOptimum] = []
    names: list[str] = []
    candidates = None
    empty: set[tuple] = set()  # regions of R an earlier stage found empty under the bounds it set
    earlier = None  # (objective, its eps, its limit scaled) of the stage before
    for name in objective:
        if stages and _bound_tight(problem, stages[-1].solution, name, eps):
            continue  # on its epsilon with a positive multiplier: this stage would return the same point
        options = ({"candidates": candidates} if method == "enumerate"
                   else {"start": start, "extra_starts": extra_starts, "incumbent": incumbent, "neighbour": neighbour,
                         "empty_regions": frozenset(empty), "sliver": bool(stages), "earlier": earlier})
        stage = search(problem, {name: 1.0}, eps=dict(bounds) or None, **options)
        if stage.solution is None and not stages:  # nothing found: is the study feasible after all?
            elastic = elastic_search(problem, method, dict(bounds) or None)
            if is_feasible(problem, elastic):  # yes: search again from the feasible points it found
                again = search(problem, {name: 1.0}, eps=dict(bounds) or None,
                               **({"candidates": feasible_choices(problem, elastic)} if method == "enumerate"
                                  else {"start": elastic.solution, "extra_starts": extra_starts}))
                stage = _merged(stage, elastic, again)
            else:
                stage = _merged(stage, elastic, None)
        stages.append(stage)
        names.append(name)
        if stage.solution is None:
            break
        scale = problem.objective_scale[problem.objectives.index(name)]
        value = stage.solution.f * scale
        eps_before = dict(bounds) or None
        bounds[name] = min(bounds.get(name, math.inf), value + LEXICOGRAPHIC_RTOL * max(abs(value), 1e-12))
        earlier = (name, eps_before, bounds[name] / scale)
        # a region whose relaxation was infeasible, or whose optimum exceeds the bound now set on
        # this objective, holds no point of the later stages (as a subtree whose bound exceeds
        # the incumbent holds no better point)
        empty |= stage.empty_regions | {r for r, root in stage.roots.items()
                                        if isinstance(r, tuple) and root.f * scale > bounds[name]}
        # the next stage starts each root where this one's ended, if that is within the bound
        # now set (a region's root at the optimum, say: the next stage starts in the thin set
        # of this one's optima instead of from cold)
        roots = {r: root for r, root in stage.roots.items() if root.f * scale <= bounds[name]}
        start = dataclasses.replace(stage.solution, roots=roots)
        # exhaustive: the next stage need only visit the choices that met this optimum
        candidates = {c: s for c, s in stage.evaluated.items() if s.f * scale <= bounds[name]}
    solver = _solver_stats(problem, method, stages)
    if stages[0].solution is None:
        if diagnose_failure and stages[0].infeasible:
            result = diagnose(problem, study, method, solver, stages[0], stages[0].elastic)
        else:
            result = _failure(study, objective, solver, stages[0])
        result.solver["wall_time"] = time.perf_counter() - t0
        return result, None
    notes = []
    unresolved = [u for s in stages for u in s.unresolved]
    if unresolved:
        notes.append(f"{len(unresolved)} integer choice(s) could not be solved from any start "
                     f"({', '.join(_choice_text(u) for u in unresolved[:5])}): the optimum is over the others")
    final_stage = stages[-1] if stages[-1].solution is not None else stages[-2]
    if stages[-1].solution is None:
        notes.append(f"stage '{names[-1]}' failed ({dict(stages[-1].statuses)}); "
                     "the result is the previous stage's optimum")
    final, integers = final_stage.solution, final_stage.integers
    for name in polish:  # each from the point before, unless that point is already its optimum
        polished = _counted(solver, problem.stationary({name: 1.0}, final, fixed=integers, eps=bounds)
                            or problem.solve({name: 1.0}, fixed=integers, eps=bounds, start=final, sliver=True))
        if not polished.success:  # from the same point, feasible: Ipopt's warm start can fail in
            # the thin set (152 iterations to "infeasible" at a point of the 29-point m, n
            # fixed front, whose cold start from there found T_act 18.7 kN m, not the 203 kN m
            # the earlier stage had left)
            polished = _counted(solver, problem.solve({name: 1.0}, fixed=integers, eps=bounds, start=final, hot=False))
        if polished.success:
            final = polished
            value = polished.f * problem.objective_scale[problem.objectives.index(name)]
            bounds[name] = value + LEXICOGRAPHIC_RTOL * max(abs(value), 1e-12)
        else:
            notes.append(f"the tie-break of {name} failed ({polished.status}): {name} is where the earlier "
                         "stages left it")
    # multipliers of the first objective at the final integer choice: the first stage's own
    # solve when it chose the same integers (its optimum value is the same), else a re-solve
    primary = stages[0].solution
    if stages[0].integers != integers:
        primary = _counted(solver, problem.solve({objective[0]: 1.0}, fixed=integers, eps=eps, start=final))
    if not primary.success:
        primary = stages[0].solution
        notes.append("multipliers from the first stage's integer choice")
    result = _result(problem, study, objective, final, primary, solver, notes)
    result.solver["wall_time"] = time.perf_counter() - t0
    carried = {r: root for r, root in stages[0].roots.items() if r is not None}
    if carried:  # where the next search along a front starts its regions of R and its anchors
        # (the cold start stays cold)
        final = dataclasses.replace(final, roots=carried)
    return result, final


def restated(study: Study, objective: Sequence[str], optimum: NLPSolution, integers: Mapping[str, int], *,
             problem: SizingProblem, eps: Mapping[str, float], method: str = "branch_and_bound",
             of: str = "an anchor"):
    """A known lexicographic optimum (`optimum`, at `integers`) as the result of the
    sub-problem `objective` with epsilons `eps` under which it is that sub-problem's optimum
    too (a front's anchor, at the grid point that bounds each objective by the anchor's own
    value): the same design, with the multipliers and sensitivities of this sub-problem's first
    objective (one solve at its integers). (result, optimum), or None where that solve fails."""
    t0 = time.perf_counter()
    solver = _solver_stats(problem, method, ())
    primary = _counted(solver, problem.solve({objective[0]: 1.0}, fixed=dict(integers), eps=eps, start=optimum))
    if not primary.success:
        return None
    result = _result(problem, study, objective, optimum, primary, solver,
                     [f"the optimum of {of}: this point's epsilons are its objective values"])
    result.solver["wall_time"] = time.perf_counter() - t0
    return result, optimum


def _bound_tight(problem: SizingProblem, sol: NLPSolution, name: str, eps) -> bool:
    """True when objective `name` sits on its epsilon bound with a positive multiplier at `sol`:
    it cannot improve without worsening an earlier objective (the point is Pareto optimal in it)."""
    if not eps or name not in eps:
        return False
    return bool(sol.lam_g[problem.n_rows + problem.n_ties + problem.objectives.index(name)] > 1e-6)


def _merged(first: IntegerOptimum, elastic: IntegerOptimum, again: IntegerOptimum | None) -> IntegerOptimum:
    """The account of a search, its elastic check and the search repeated from its feasible points."""
    final = again if again is not None else first
    merged = IntegerOptimum(final.solution, final.integers, evaluated=final.evaluated,
                            unresolved=final.unresolved if again is not None else first.unresolved)
    for part in (first, elastic, again):
        if part is not None:
            merged.solves += part.solves
            merged.nodes += part.nodes
            merged.iterations += part.iterations
            merged.wall_time += part.wall_time
            merged.retried += part.retried
            merged.statuses.update(part.statuses)
    merged.elastic = elastic
    return merged


def _choice_text(choice: Mapping[str, int]) -> str:
    return ", ".join(f"{k} = {v}" for k, v in choice.items()) or "the continuous problem"


def _failure(study: Study, objective, solver: dict, failed: IntegerOptimum) -> SizingResult:
    infeasible = failed.infeasible
    why = (f"Ipopt: {dict(failed.statuses)}" if infeasible else
           f"no start solved {len(failed.unresolved)} integer choice(s) and none of the others is feasible "
           f"(Ipopt: {dict(failed.statuses)})")
    return SizingResult(study=study.name, study_hash=study.hash, law=study.law, objective=tuple(objective),
                        status="infeasible" if infeasible else "solver_failure", success=False,
                        objective_values={}, design={}, outputs={}, constraints=(), solver=solver,
                        notes=(why,))


def _counted(solver: dict, sol: NLPSolution) -> NLPSolution:
    """`sol`, a solve after the searches (a polish, a re-solve), counted in their statistics."""
    after = IntegerOptimum(None, {})
    after.record(sol)
    after.add_to(solver)
    return sol


def _solver_stats(problem: SizingProblem, method: str, stages: Sequence[IntegerOptimum]) -> dict:
    solver = {"method": method, "solves": 0, "nodes": sum(s.nodes for s in stages),
              "retried_nodes": sum(s.retried for s in stages),
              "unresolved_choices": sum(len(s.unresolved) for s in stages),
              "iterations": 0, "ipopt_time": 0.0, "build_time": problem.build_time, "statuses": {}}
    for s in stages:
        s.add_to(solver)
    return solver


def _result(problem: SizingProblem, study: Study, objective, final: NLPSolution, primary: NLPSolution,
            solver: dict, notes: list[str]) -> SizingResult:
    outputs = problem.design(final.z)
    values, limits = problem.row_table(final.z)
    primary_name = objective[0]
    k0 = problem.objectives.index(primary_name)
    J0 = primary.f * problem.objective_scale[k0]
    lam = primary.lam_g[: problem.n_rows]
    multipliers = lam * problem.objective_scale[k0] / problem.row_scale
    dJ_dp = problem.parameter_gradient(primary, {primary_name: 1.0}) * problem.objective_scale[k0]
    p = problem.p0
    elasticity_of = dict.fromkeys(problem.param_names, math.nan)
    row_elasticity = [math.nan] * len(problem.rows)
    if J0 != 0:
        elasticity_of = dict(zip(problem.param_names, (dJ_dp * p / J0).tolist()))
        terms = problem.row_elasticity_terms(primary) * problem.objective_scale[k0]
        index = {name: i for i, name in enumerate(problem.param_names)}
        own = {r.row.name for r in study.rows}  # a study's own row with a constant limit: d ln J / d ln limit
        own_elasticity = (multipliers * limits / J0).tolist()
        for i, r in enumerate(problem.rows):
            if r.name in own and r.limit_param is None:
                row_elasticity[i] = (-1.0 if r.sense == "<=" else 1.0) * own_elasticity[i]
            elif r.limit_param in index:
                k = index[r.limit_param]
                row_elasticity[i] = float(terms[i, k] * p[k] / J0)
    rows = constraint_table(problem.rows, values, limits, problem.row_scale, multipliers, row_elasticity,
                            scaled_multipliers=lam, outputs=outputs)
    objective_values = {k: outputs[k.lstrip("-")] * (-1 if k.startswith("-") else 1) for k in objective}
    return SizingResult(
        study=study.name, study_hash=study.hash, law=study.law, objective=tuple(objective), status="optimal",
        success=True, objective_values=objective_values,
        design={k: outputs[k] for k in problem.var_names}, outputs=outputs, constraints=rows, solver=solver,
        sensitivities=dict(sorted(((k, v) for k, v in elasticity_of.items() if k in study.parameters and v != 0.0),
                                  key=lambda kv: -abs(kv[1]))),
        notes=tuple(notes))


def constraint_table(rows: Sequence[Row], values, limits, scales, multipliers, elasticities,
                     scaled_multipliers=None, outputs=None) -> tuple:
    """The rows as ConstraintResults. A row is active when it sits on its limit (to ACTIVE_TOL,
    scaled) or carries a multiplier that matters (SENSITIVE, scaled); elasticities below 1e-9
    are solver noise and shown as 0. Relative margins as ``sizing.margins`` defines them for
    every table (a zero limit referred to W or the total mass of `outputs`)."""
    table = []
    scaled = scaled_multipliers if scaled_multipliers is not None else np.zeros(len(rows))
    # on Python floats (the same IEEE numbers as numpy's, at a fraction of the cost of its scalars)
    values, limits, scales, multipliers, scaled = (np.asarray(a, dtype=float).tolist()
                                                   for a in (values, limits, scales, multipliers, scaled))
    for row, v, l, s, mult, e, lam in zip(rows, values, limits, scales, multipliers, elasticities, scaled):
        margin = (l - v) if row.sense == "<=" else (v - l)
        rel = relative_of(margin, l, row.quantity, outputs or {})
        e = 0.0 if math.isfinite(e) and abs(e) < 1e-9 else e
        table.append(ConstraintResult(
            name=row.name, quantity=row.quantity, sense=row.sense, value=v, limit=l, margin=margin,
            rel_margin=float(rel), active=abs(margin) / s <= ACTIVE_TOL or lam > SENSITIVE,
            multiplier=max(mult, 0.0), elasticity=float(e), limit_param=row.limit_param, meaning=row.meaning))
    return tuple(table)


def check(study: Study, design: Mapping[str, float | str]) -> SizingResult:
    """Evaluate a given design (every free variable set) against every constraint of `study`."""
    fixed = study
    for name, value in design.items():
        fixed = fixed.fix(name, value)
    missing = [k for k in fixed.variables]
    if missing:
        raise InputError(f"{missing[0]}: not set; a design to check sets every variable of the study "
                         f"({', '.join(missing)})")
    ns = {**fixed.parameters, **fixed.limits}
    rows = list(rows_of(study))
    # as analyze does: an output that overflows (a drawbar coefficient of 1e-310 is within its
    # range, H / C_T is not a number there) is inf in the table, and its row fails; no numpy
    # warning on the user's terminal beside the one-line verdict
    with np.errstate(all="ignore"):
        ns.update({k: float(v) for k, v in evaluate(ns, study.law, "mass_model").items()})
        ns.update({k: float(v) for k, v in defined_values(study, ns).items()})
        values = np.array([float(r.value(ns)) for r in rows])
        limits = np.array([float(r.limit(ns)) for r in rows])
    scales = np.maximum(np.maximum(abs(values), abs(limits)), 1e-12)
    nan = np.full(len(rows), math.nan)
    outputs = {k: float(v) for k, v in ns.items() if isinstance(v, (int, float))}
    table = constraint_table(rows, values, limits, scales, np.zeros(len(rows)), nan, outputs=outputs)
    failing = [c.name for c in table if fails(c, outputs)]  # the one definition (sizing.margins)
    ok = not failing
    return SizingResult(
        study=study.name, study_hash=study.hash, law=study.law, objective=study.objective,
        status="feasible" if ok else "infeasible", success=ok, objective_values={},
        design={k: outputs[k] for k in study.variables}, outputs=outputs, constraints=table,
        solver={"method": "check", "solves": 0, "nodes": 0, "iterations": 0, "wall_time": 0.0, "build_time": 0.0},
        notes=(f"fails: {', '.join(failing)}",) if failing else ())

