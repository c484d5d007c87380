"""The route: one machine for every section (``sizing.robust``) beside each section sized on its
own (``batch``), and the fronts of the route.

- :func:`with_own_optima` attaches each section's own optimum (``batch.size_scenarios``: each
  scenario its own lexicographic, exact-integer optimum) to a robust result, so that it says
  section by section what robustness costs; :func:`size_route` does both.
- :func:`route_front` is the epsilon-constraint front of a route over shared objectives and the
  route time (mass against route time, say): the sweep of ``pareto.compute_front`` (anchors,
  then the epsilon grid between them, each point warm-started from the last one solved, its
  root also from the other anchors, the previous point's integers as incumbent) with every point
  a robust sizing (``sizing.robust.solve_route``: branch-and-bound on the route's NLP, so m and n
  are exact at every point). A front's points are :class:`RobustResult` objects; the front's
  indicators (``pareto.Front``: non-dominated points, knee, hypervolume) read their
  ``success`` and ``outputs``. A route front is not checkpointed.

A front of the route is a ``[[pareto.front]]`` of the study that names ``route_time``
(:func:`route_fronts`); ``trenchopt robust`` computes those, ``trenchopt pareto`` the others.
"""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence

from .batch import size_scenarios
from .errors import InputError
from .pareto import Front, _anchor_order, _grid, _progress, check_anchors
from .sizing.problem import ROUTE_TIME
from .sizing.robust import RobustResult, robust_objectives, robust_optimize, robust_problem, solve_route
from .study import FrontSpec, Study


def with_own_optima(result: RobustResult, study: Study, *, method: str = "branch_and_bound",
                    workers: int | None = None, scheduler=None, progress: bool | None = False) -> RobustResult:
    """`result` with each scenario's own optimum (``RobustResult.own``, ``costs()``)."""
    runs = size_scenarios(study, method=method, workers=workers, scheduler=scheduler, progress=progress)
    notes = [f"section '{run.scenario.name}' sized on its own failed: {run.error}" for run in runs if run.error]
    diagnosis = list(result.diagnosis)
    if not result.success:
        for run in runs:
            if run.result is not None and run.status == "infeasible":
                hints = "; ".join(h.hint for h in run.result.diagnosis) or "; ".join(run.result.notes)
                diagnosis.append(f"section '{run.scenario.name}' is infeasible even on its own: {hints}")
    return dataclasses.replace(result, own=tuple(run.result for run in runs), notes=(*result.notes, *notes),
                               diagnosis=tuple(diagnosis))


def size_route(study: Study, objective: Sequence[str] | None = None, *, method: str = "branch_and_bound",
               workers: int | None = None, scheduler=None, progress: bool | None = False) -> RobustResult:
    """The robust machine of the study's route, with each section's own optimum beside it."""
    result = robust_optimize(study, objective, method=method)
    return with_own_optima(result, study, method=method, workers=workers, scheduler=scheduler, progress=progress)


def route_fronts(study: Study) -> tuple[FrontSpec, ...]:
    """The study's fronts that are fronts of the route (they name route_time)."""
    return tuple(f for f in study.fronts if any(o.lstrip("-") == ROUTE_TIME for o in f.objectives))


class RouteFront(Front):
    """A front of the route: a ``pareto.Front`` whose points are robust results."""

    def to_frame(self):
        """One row per point (SI): kind, status, epsilons, objectives, the machine, the route
        time and the row that binds most (in which section)."""
        import pandas as pd

        optimal, knee = set(self.optimal), self.knee
        rows = []
        for i, (r, kind, eps) in enumerate(zip(self.results, self.kinds, self.eps)):
            row = {"point": i, "kind": kind, "status": r.status, "success": r.success, "pareto_optimal": i in optimal,
                   "knee": i == knee, **{f"eps[{k}]": v for k, v in eps.items()}}
            if r.success:
                row.update(r.outputs)
                row["binding"] = front_binding(r)
            rows.append(row)
        return pd.DataFrame(rows).set_index("point")

    def _repr_html_(self) -> str:
        from .report.robust import route_front_html

        return route_front_html(self)


def route_front(study: Study, objectives: Sequence[str], points: int | None = None, *,
                method: str = "branch_and_bound", progress: bool | None = None) -> RouteFront:
    """The front of the route in `objectives` (2 or 3 shared quantities or route_time)."""
    objectives = tuple(objectives)
    if not 2 <= len(objectives) <= 3:
        raise InputError(f"objectives {list(objectives)}: a front needs 2 or 3")
    points = points or study.front_points
    t0 = time.perf_counter()
    ties = tuple(o for o in study.objective if o not in objectives)  # they set what the front leaves free
    robust_objectives(study, objectives + ties)
    problem = robust_problem(study, objectives + ties)
    results: dict[int, RobustResult] = {}
    solutions = {}
    n_anchor = len(objectives)
    for i in range(n_anchor):
        results[i], sol = solve_route(study, _anchor_order(objectives, i), method=method, problem=problem,
                                      start=solutions.get(i - 1), polish=ties)
        if sol is not None:
            solutions[i] = sol
    check_anchors([results[k] for k in range(n_anchor)], objectives, of="the route")
    grid = _grid([results[k] for k in range(n_anchor)], objectives, points)
    others = [solutions[k] for k in range(1, n_anchor) if k in solutions]
    bar = _progress(len(grid), progress, "route: " + " vs ".join(objectives))
    for j, eps in enumerate(grid):
        i = n_anchor + j
        before = [k for k in range(n_anchor, i) if results[k].success]
        incumbent = ({k: int(round(results[before[-1]].machine[k])) for k in ("m", "n") if k in study.variables}
                     if before else None)
        start = solutions.get(max((k for k in [0, *before] if k in solutions), default=-1))
        results[i], sol = solve_route(study, objectives, method=method, problem=problem, eps=eps, polish=ties,
                                      start=start, extra_starts=others, incumbent=incumbent)
        if sol is not None:
            solutions[i] = sol
        bar.update(1)
    bar.close()
    total = n_anchor + len(grid)
    return RouteFront(study, objectives, [results[i] for i in range(total)],
                      ["anchor"] * n_anchor + ["sweep"] * len(grid), [{}] * n_anchor + list(grid),
                      wall_time=time.perf_counter() - t0)


def front_binding(result: RobustResult) -> str:
    """What binds a front's point most: 'drawbar_pull (weak seabed)', the most sensitive row
    that sizes the machine ('' when none does)."""
    if not result.success:
        return ""
    rows = result.binding()
    return f"{rows[0][1]} ({rows[0][0]})" if rows else ""
