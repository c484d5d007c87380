"""When no design meets the requirement: the elastic solve (a slack on every constraint, the
least total relaxation over the integer choices), and what each violated constraint needs."""
from __future__ import annotations

import math

from ..quantities import quantity
from ..units import to_display
from .integer import IntegerOptimum, branch_and_bound, enumerate_integers
from .problem import SizingProblem
from .result import Relaxation, SizingResult

FEASIBLE_SLACK = 1e-7  # total scaled slack below this: the study is feasible after all


def diagnose(problem: SizingProblem, study, method: str, solver: dict, failed: IntegerOptimum) -> SizingResult:
    """A result with status "infeasible" and the least relaxation, or "solver_failure"."""
    search = branch_and_bound if method == "branch_and_bound" else enumerate_integers
    elastic = search(problem, {}, elastic=True)
    solver = {**solver, "solves": solver["solves"] + elastic.solves, "nodes": solver["nodes"] + elastic.nodes,
              "iterations": solver["iterations"] + elastic.iterations,
              "wall_time": solver["wall_time"] + elastic.wall_time, "elastic_statuses": dict(elastic.statuses)}
    base = dict(study=study.name, study_hash=study.hash, law=study.law, objective=study.objective,
                success=False, objective_values={}, constraints=(), solver=solver)
    statuses = ", ".join(f"{k} x{v}" for k, v in failed.statuses.items())
    if elastic.solution is None:
        return SizingResult(status="solver_failure", design={}, outputs={},
                            notes=(f"Ipopt failed on every integer choice ({statuses}), "
                                   "and on the elastic problem too",), **base)
    sol = elastic.solution
    slacks = problem.slacks(sol)
    if sum(slacks / problem.row_scale) < FEASIBLE_SLACK:
        return SizingResult(status="solver_failure", design={}, outputs={},
                            notes=(f"the study is feasible (the elastic solve needs no relaxation) but Ipopt "
                                   f"failed to solve it ({statuses})",), **base)
    outputs = problem.design(sol.z)
    values, limits = problem.row_table(sol.z)
    relaxations = tuple(_relaxation(problem, row, v, l, s, outputs)
                        for row, v, l, s in zip(problem.rows, values, limits, slacks)
                        if s > FEASIBLE_SLACK * problem.row_scale[problem.rows.index(row)])
    relaxations = tuple(sorted(relaxations, key=lambda r: -abs(r.violation) / max(abs(r.needed), 1e-30)
                               if math.isfinite(r.needed) else 0.0))
    return SizingResult(status="infeasible", design={k: outputs[k] for k in problem.var_names}, outputs=outputs,
                        diagnosis=relaxations,
                        notes=(f"every integer choice is infeasible ({statuses}); the design shown is the "
                               "least-relaxation (elastic) design",), **base)


def _relaxation(problem: SizingProblem, row, value: float, limit: float, slack: float, outputs) -> Relaxation:
    unit = quantity(row.quantity).display_unit
    short = to_display(row.quantity, slack)
    param = row.limit_param
    needed = math.nan
    if param in problem.param_names and limit != 0:
        current = problem.p0[problem.param_names.index(param)]
        new_limit = limit + slack if row.sense == "<=" else limit - slack
        needed = current * new_limit / limit
        relation = ">=" if needed > current else "<="
        cure = f"needs {param} {relation} {_param_text(param, needed)} (now {_param_text(param, current)})"
    elif param in problem.var_names:
        cure = f"needs {param} beyond its bound"
    else:
        cure = "cannot be met within the variables' bounds"
    hint = f"{row.name}: off by {short:.4g} {unit} ({row.meaning}); {cure}"
    if row.name == "drawbar_pull":
        p = dict(zip(problem.param_names, problem.p0))
        beta_b = p["rho_water"] / p["rho_ballast"]
        extra = slack / (p["C_T"] * p["g"] * (1.0 - beta_b))
        hint += f", or {to_display('mass', extra):.3g} t more ballast"
    return Relaxation(row.name, float(slack), param, float(needed), hint)


def _param_text(name: str, value: float) -> str:
    q = quantity(name)
    return f"{to_display(name, value):.4g} {q.display_unit}".rstrip()
