"""Pareto fronts of two or three objectives by epsilon-constraint sweeps over exact integers.

The first objective is minimised; the others are bounded by epsilons swept between their
values at the anchors (each objective's own lexicographic optimum). Each point is a
lexicographic sub-problem (the first objective, then the bounded ones), so it is Pareto
optimal and a KKT point of its sub-problem, with m and n exact. Points are warm-started along
the front, checkpointed one JSON line each, and a failed point is a recorded row.
"""
from __future__ import annotations

import itertools
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import InfeasibleError, InputError, SolverError
from .execution import CaseRunner, serial, start_server
from .interrupts import check as check_interrupted
from .indicators import DEFAULT_REFERENCE, Normalisation, hypervolume, knee, non_dominated

REFINE_RESOLUTION = 0.05  # a wider gap between neighbouring front points (normalised) gets a point
JUMP = 1e-3  # a gap narrower than this (of the bounded objective's span) that stays wide is a jump
NON_DOMINANCE_RTOL = 1e-7  # objectives closer than this (relative) are equal: the solver's tolerance
DEGENERATE_SPAN = 0.02  # an objective that changes less than this (relative) along the front: no knee
from .sizing.integer import AnchorRoot, RootBound
from .sizing.problem import NLPSolution, built
from .sizing.result import SizingResult
from .sizing.solve import restated, solve_lexicographic
from .storage.checkpoint import Checkpoint, EntryError
from .study import Study


def objective_value(result: SizingResult, name: str) -> float:
    return -result.outputs[name[1:]] if name.startswith("-") else result.outputs[name]


@dataclass
class Front:
    """A computed front: every point (failed ones too) as a result, and its indicators."""

    study: Study
    objectives: tuple[str, ...]
    results: list[SizingResult]  # anchors first, then the sweep, in order
    kinds: list[str]  # "anchor" or "sweep"
    eps: list[dict]
    wall_time: float = 0.0
    resumed: int = 0  # points read back from a checkpoint
    reference: float = DEFAULT_REFERENCE
    _frame: object = field(default=None, repr=False)

    # -- indicators ------------------------------------------------------------------------
    def _F(self, rows) -> np.ndarray:
        return np.array([[objective_value(self.results[i], k) for k in self.objectives] for i in rows])

    @property
    def solved(self) -> list[int]:
        return [i for i, r in enumerate(self.results) if r.success]

    @property
    def optimal(self) -> list[int]:
        """Indices of the non-dominated solved points, equal points (an anchor and a sweep end,
        two epsilons on one design) once; equal and dominated within the solver's tolerance."""
        rows = self.solved
        if not rows:
            return []
        F = self._F(rows)
        mask = non_dominated(F, rtol=NON_DOMINANCE_RTOL)
        tol = NON_DOMINANCE_RTOL * np.maximum(np.abs(F).max(axis=0), 1e-300)
        keep, kept = [], []
        for i, ok, f in zip(rows, mask, F):
            if ok and not any(np.all(np.abs(f - g) <= tol) for g in kept):
                kept.append(f)
                keep.append(i)
        return keep

    @property
    def normalisation(self) -> Normalisation:
        return Normalisation.of(self._F(self.optimal))

    @property
    def hypervolume(self) -> float:
        """Hypervolume of the non-dominated points in normalised objectives (ideal 0, nadir 1 of
        this front), reference point `reference` (1.1) in each."""
        rows = self.optimal
        if not rows:
            return math.nan
        Z = self.normalisation(self._F(rows))
        return hypervolume(Z, np.full(len(self.objectives), self.reference))

    @property
    def knee(self) -> int | None:
        """The knee point (None on a degenerate front: see `knee_note`)."""
        rows = self.optimal
        return rows[knee(self._F(rows))] if rows and not self.knee_note else None

    @property
    def knee_note(self) -> str:
        """Why the front has no knee, or ''. A front along which an objective barely changes
        (less than DEGENERATE_SPAN of its value) has no trade-off to balance: its 'knee' would
        be an artefact of the normalisation, not a design to recommend."""
        rows = self.optimal
        if len(rows) < 3:
            return "fewer than three Pareto-optimal points: no knee"
        F = self._F(rows)
        span = (F.max(axis=0) - F.min(axis=0)) / np.maximum(np.abs(F).max(axis=0), 1e-300)
        flat = [f"{o.lstrip('-')} spans {100 * v:.2g} % of its value" for o, v in zip(self.objectives, span)
                if v < DEGENERATE_SPAN]
        if flat:
            return (f"degenerate front ({'; '.join(flat)}): no knee, the trade-off is all in the other "
                    "objective")
        return ""

    @property
    def knee_result(self) -> SizingResult | None:
        return None if self.knee is None else self.results[self.knee]

    def _repr_html_(self) -> str:
        """Jupyter: the Pareto report's summary, front figure and tables, inline (fast);
        ``front.report()`` is the full report."""
        from .report.inline import front_summary_html

        return front_summary_html(self)

    def report(self, **options):
        """The full Pareto report (``report.front.pareto_report``): inline in Jupyter, and
        ``trenchopt.write_report(report, out_dir)`` writes it."""
        from .report.front import pareto_report

        return pareto_report(self, **options)

    def __repr__(self) -> str:
        knee = self.knee
        return (f"Front({self.study.name!r}: {' vs '.join(self.objectives)}, {len(self.optimal)} Pareto-optimal of "
                f"{len(self.results)} points, {len(self.results) - len(self.solved)} failed, knee point {knee})")

    # -- data ------------------------------------------------------------------------------
    def to_frame(self):
        """One row per point: status, epsilons, objectives, every variable and output, the
        active constraints, the binding one (most sensitive) and the multipliers."""
        import pandas as pd

        optimal, knee_index = set(self.optimal), self.knee
        rows = []
        for i, (r, kind, eps) in enumerate(zip(self.results, self.kinds, self.eps)):
            row = {"point": i, "kind": kind, "status": r.status, "success": r.success,
                   "pareto_optimal": i in optimal, "knee": i == knee_index}
            row.update({f"eps[{k}]": v for k, v in eps.items()})
            if r.success:
                row.update({k: objective_value(r, k) for k in self.objectives if k.startswith("-")})
                row.update(r.outputs)
                active = [c for c in r.by_sensitivity() if c.active]
                row["active"] = ",".join(c.name for c in active)
                row["binding"] = active[0].name if active else ""
                row.update({f"multiplier[{c.name}]": c.multiplier for c in r.constraints})
            rows.append(row)
        return pd.DataFrame(rows).set_index("point")

    def summary(self) -> dict:
        norm = self.normalisation if self.optimal else None
        return {
            "study": self.study.name, "study_hash": self.study.hash, "objectives": list(self.objectives),
            "points": len(self.results), "solved": len(self.solved), "pareto_optimal": len(self.optimal),
            "failed": len(self.results) - len(self.solved), "knee": self.knee, "knee_note": self.knee_note,
            "refined": self.kinds.count("refine"),
            "hypervolume": self.hypervolume,
            "hypervolume_reference": [self.reference] * len(self.objectives),
            "normalisation": None if norm is None else {
                "ideal": dict(zip(self.objectives, map(float, norm.ideal))),
                "nadir": dict(zip(self.objectives, map(float, norm.nadir))),
                "rule": "z = (f - ideal)/(nadir - ideal) over the front's non-dominated points"},
            "wall_time": self.wall_time, "resumed": self.resumed,
        }

    def __str__(self) -> str:
        s = self.summary()
        knee = f"knee point {s['knee']}" if s["knee"] is not None else s["knee_note"]
        refined = f", {s['refined']} of them refining the grid" if s["refined"] else ""
        head = (f"{s['study']}: front of {' vs '.join(self.objectives)}: {s['pareto_optimal']} Pareto-optimal "
                f"of {s['points']} points ({s['failed']} failed{refined}), {knee}, hypervolume "
                f"{s['hypervolume']:.4f} (normalised, reference {self.reference} in each)")
        solving = sum(float(r.solver.get("wall_time", 0.0) or 0.0) for r in self.results)
        if self.resumed == len(self.results):
            head += f"; read back from its checkpoint (its points took {solving:.2f} s to solve)"
        elif self.resumed:
            head += f"; {s['wall_time']:.2f} s, {self.resumed} points read back from its checkpoint"
        else:
            head += f"; {s['wall_time']:.2f} s"
        return head


def front_name(objectives: Sequence[str]) -> str:
    """A file-system name for a front: front_mass_vs_vdot."""
    return "front_" + "_vs_".join(o.lstrip("-") for o in objectives)


def _anchor_order(objectives: Sequence[str], k: int) -> list[str]:
    return [objectives[k]] + [o for j, o in enumerate(objectives) if j != k]


def _grid(anchors: list[SizingResult], objectives: Sequence[str], points: int) -> list[dict]:
    """Epsilon bounds on objectives 2.. between their best (own anchor) and their value at the
    first objective's anchor; a square grid for three objectives."""
    ranges = []
    for j in range(1, len(objectives)):
        name = objectives[j]
        hi = objective_value(anchors[0], name)
        lo = objective_value(anchors[j], name)
        ranges.append((name, lo, hi))
    per_axis = points if len(ranges) == 1 else max(2, int(round(math.sqrt(points))))
    axes = [[(name, v) for v in np.linspace(hi, lo, per_axis)] for name, lo, hi in ranges]
    return [dict(combo) for combo in itertools.product(*axes)]


def compute_front(study: Study, objectives: Sequence[str], points: int | None = None, *,
                  checkpoint: str | os.PathLike | None = None, resume: bool = False, restart: bool = False,
                  progress: bool | None = None, method: str = "branch_and_bound",
                  order: Sequence[int] | None = None, refine: int | None = None,
                  resolution: float = REFINE_RESOLUTION, workers: int | None = 1, scheduler=None,
                  on_point=None) -> Front:
    """The front of `objectives` (2 or 3; '-x' maximises x) over `points` epsilon values.

    checkpoint: a file recording each point as it is solved; `resume` continues the sweep it
    records, `restart` discards it (without either, an unfinished checkpoint is not overwritten:
    an InputError says so; a finished one of the same front is read back, not recomputed).
    order: the sweep points' indices (0 .. points-1) in the order to compute them (default: in
    order). Each point is solved from the nearest point solved before it, and on a front of two
    objectives with a root from its solved neighbour on the other side too, where there is one
    (``_run_chains``): a point's objective values are the same whatever the order where its
    starts reach the same basins of the drum radius, which the default order does best (its
    fronts of 6 to 40 points on the reference study equal those of twice the intervals of R
    everywhere; by bisection, 33 of those 35 fronts do, and one point of each of the other two
    is up to 0.52 % heavier: the README, "Benchmarks"). Where several integer
    choices tie in the front's objectives (the least mass set by a floor such as the
    carrier's), which of them a point reports, and so the tie-breaking objectives' values at it
    (T_act), can depend on the order; the default order, a resumed run and any number of
    workers give the same points.
    refine: after the grid, at most this many more points (default: the study's [pareto] refine,
    else `points`), each halving a gap wider than `resolution` between neighbours in normalised
    objectives (a bend the grid cut short); two-objective fronts only. 0 turns refinement off.
    workers / scheduler: the sweep's segments (SEGMENT points in a row) and each round of
    refinement points on a local process pool or a Dask cluster (``execution.run_cases``);
    the segments and their starts are the same whatever the number of workers, so the front
    is the serial one, point for point. on_point(index, result): called as each point is
    solved or read back (in this process; a progress display, a benchmark's clock)."""
    objectives = tuple(objectives)
    if not 2 <= len(objectives) <= 3:
        raise InputError(f"objectives {list(objectives)}: a front needs 2 or 3")
    points = points or study.front_points
    if refine is None:
        refine = points if study.front_refine is None else study.front_refine
    t0 = time.perf_counter()
    # the study's own objectives break ties: they set the continuous variables (T_act, say) that
    # the front's objectives leave free, at each point's integer choice
    ties = tuple(o for o in study.objective if o not in objectives)
    problem = built(study, objectives + ties)
    record = _Checkpoint(checkpoint, study, objectives, points, resume, restart, refine=(refine, resolution))
    if not record.finished:  # points to solve (else the checkpoint is read back whole)
        # its functions compiled (sizing/compiled.py): loaded where the cache has them, else,
        # where this process solves the points, compiled beside the first ones (a pool's
        # workers, which take what the cache has as they start, would not see them)
        problem.compile(wait=False, start=serial(workers, scheduler))
        # chains of the sweep, or rounds of refinement, that a pool may take: its server
        # started now, importing the model beside the anchors' solves
        if (order is None and points > SEGMENT) or (refine > 1 and len(objectives) == 2):
            start_server(_chain_case, workers, scheduler)
    results: dict[int, SizingResult] = {}
    solutions: dict[int, NLPSolution] = {}  # point -> its final NLP solution (of this run or the checkpoint)
    n_anchor = len(objectives)
    # anchors: each objective's own lexicographic optimum, each started from the one before
    for i in range(n_anchor):
        r, sol = record.get(i)
        if r is None:
            r, sol = solve_lexicographic(study, _anchor_order(objectives, i), method=method, polish=ties,
                                         problem=problem, start=solutions.get(i - 1), diagnose_failure=False)
            record.put(i, "anchor", {}, r, sol)
        results[i] = r
        if sol is not None:
            solutions[i] = sol
        if on_point is not None:
            on_point(i, r)
    check_anchors([results[k] for k in range(n_anchor)], objectives)
    grid = _grid([results[k] for k in range(n_anchor)], objectives, points)
    epss: dict[int, dict] = {n_anchor + j: e for j, e in enumerate(grid)}
    kinds = {i: "anchor" for i in range(n_anchor)}
    kinds.update({i: "sweep" for i in epss})
    sweep = [n_anchor + j for j in (order if order is not None else range(len(grid)))]
    if sorted(sweep) != list(range(n_anchor, n_anchor + len(grid))):
        raise InputError(f"order: expected a permutation of the {len(grid)} sweep points")
    first = objective_value(results[0], objectives[1])  # the walk starts at anchor 0's value

    def walk(e: dict) -> float:  # how far along the walk an epsilon lies
        return abs(first - e[objectives[1]])

    def place(j: int) -> float:  # where a solved point (an anchor too) lies on the walk
        return walk(epss[j]) if j in epss else abs(first - objective_value(results[j], objectives[1]))

    def nearest(i: int, away: int | None = None) -> int | None:
        """The solved point nearest to point i on the walk, an anchor too; only on the other
        side of i from point `away`, where one is given."""
        at = walk(epss[i])
        side = 0.0 if away is None else math.copysign(1.0, at - place(away))
        solved = [(abs(place(j) - at), j) for j in results if results[j].success and j in solutions
                  and (away is None or (place(j) - at) * side > 0)]
        return min(solved)[1] if solved else None

    def neighbour_of(i: int, away: int):
        """The solution of the solved point nearest to point i on the other side from point
        `away` (where i's start came from): a root of i's search from there too. None on a front
        of three objectives (its walk is not a line: a grid row shares the walk's coordinate),
        and where that point is another anchor than the first, or a grid end whose epsilons are
        such an anchor's values: every point has those anchors' roots already (``shared``)."""
        j = nearest(i, away) if len(objectives) == 2 else None
        if j is None:
            return None
        anchor = j if j < n_anchor else _anchor_at(epss[j], [results[k] for k in range(n_anchor)])
        return None if anchor is not None and anchor > 0 else solutions[j]

    def seed(i: int):
        """Where point i starts: the solved point nearest to it on the walk, on either side, an
        anchor too (its NLP solution, multipliers too, and a sweep point's integers as the first
        incumbent: an anchor's were measured slower); and its neighbour on the other side."""
        near = nearest(i)
        if near is None:
            return None, None, None
        return (_integers(study, results[near]) if near >= n_anchor else None), solutions[near], neighbour_of(i, near)

    # the sweep starts at the first objective's anchor and walks towards the others, in chains of
    # SEGMENT points: a chain's first point starts from the nearest point solved before the chain
    # began, each other point from the chain's previous one; the root of every point also from
    # the other anchors (the basins at the far end), and of a chain's last point from the next
    # chain's first, solved before it (the neighbour on its other side: a basin the walk has not
    # come through; _run_chains says which other points have one). A resumed sweep starts every
    # point exactly as the uninterrupted one did (the checkpoint keeps each point's NLP solution).
    if order is not None:
        chains = [sweep]  # a given order: one chain, each point from the nearest solved before it
    else:
        chains = [sweep[k:k + SEGMENT] for k in range(0, len(sweep), SEGMENT)]
    shared = (study, objectives, ties, method, tuple(solutions[k] for k in range(1, n_anchor) if k in solutions))
    bar = _progress(len(grid), progress, " vs ".join(objectives))
    done = {i: record.get(i) for i in epss if record.get(i)[0] is not None}
    # a grid point that bounds every other objective by an anchor's own value (the grid's ends
    # on a front of two objectives) has that anchor's optimum: restated, not searched again
    # (the far end was the dearest point of both reference fronts: 100 ms of branch-and-bound)
    for i, e in epss.items():
        k = _anchor_at(e, [results[k] for k in range(n_anchor)])
        if i not in done and k is not None and k in solutions:
            point = restated(study, objectives, solutions[k], _integers(study, results[k]) or {}, problem=problem,
                             eps=e, method=method, of=f"anchor {k} ({objectives[k]})")
            if point is not None:
                record.put(i, "sweep", e, *point)
                done[i] = point
    with CaseRunner(shared, workers=workers, scheduler=scheduler) as runner:  # one pool for the sweep and every round
        _run_chains(shared, [[(i, kinds[i], epss[i], done.get(i)) for i in chain] for chain in chains], seed,
                    neighbour_of, "live" if order is not None else "skeleton", record, results, solutions, bar, runner,
                    on_point)
        bar.close()
        # adaptive refinement (two objectives): rounds of points, one in every gap wider than the
        # resolution, each from the nearest point solved before its round
        while refine and len(objectives) == 2:
            added = _refinement(results, epss, objectives, refine, resolution)
            if not added:
                break
            chain_points = []
            for e in added:
                i = max(epss) + 1
                epss[i], kinds[i] = e, "refine"
                chain_points.append([(i, "refine", e, record.get(i) if record.get(i)[0] is not None else None)])
            _run_chains(shared, chain_points, seed, neighbour_of, "round", record, results, solutions, None, runner,
                        on_point)
            refine -= len(added)
    record.complete()
    # anchors first, then every other point along the walk (refinement points in their gaps)
    total = list(range(n_anchor)) + sorted(epss, key=lambda i: (walk(epss[i]), i))
    return Front(study, objectives, [results[i] for i in total], [kinds[i] for i in total],
                 [epss.get(i, {}) for i in total], wall_time=time.perf_counter() - t0, resumed=record.resumed)


SEGMENT = 8  # sweep points walked in a row: the unit of parallel work (fixed, so the starts do not depend on workers)


def check_anchors(anchors: Sequence, objectives: Sequence[str], of: str = "the study") -> None:
    """An InfeasibleError (or SolverError) if an anchor optimum failed: then there is no front."""
    failed = [k for k, r in enumerate(anchors) if not r.success]
    if failed:
        r = anchors[failed[0]]
        error = InfeasibleError if r.status == "infeasible" else SolverError
        # a route's diagnosis is its lines; a study's is its Relaxations, which its notes word
        why = "; ".join((*(d for d in getattr(r, "diagnosis", ()) if isinstance(d, str)), *r.notes))
        where = "" if of == "the study" else f" of {of.removeprefix('the ')}"
        raise error(f"front {list(objectives)}{where}: the anchor optimum of {objectives[failed[0]]} is "
                    f"{r.status} ({why}); {of} has no front")


def _anchor_at(eps: dict, anchors: Sequence[SizingResult]) -> int | None:
    """The anchor whose objective values are exactly the epsilons `eps`, if one is."""
    for k, anchor in enumerate(anchors):
        if anchor.success and all(objective_value(anchor, name) == v for name, v in eps.items()):
            return k
    return None


def _integers(study: Study, result: SizingResult) -> dict | None:
    return {k: int(round(result.design[k])) for k in ("m", "n") if k in study.variables} or None


def _run_chains(shared, chains, seed, neighbour_of, seeds: str, record, results, solutions, bar, runner: CaseRunner,
                on_point) -> None:
    """Solve chains of points; each chain's points in turn, the first from `seed`, evaluated
    where `seeds` says: "round", when the chains are handed out, before any of them runs (a
    round of refinement points); "skeleton", each chain's first point solved first, in this
    process and in the chains' order, each from the nearest point solved before it (the chain
    before's first point, not an anchor half the front away), then the rest of every chain from
    its first point; "live", a single chain in a given order, where every point takes the
    nearest point solved so far. `neighbour_of(i, j)`: the solution of the solved point nearest
    to i on the other side from j, a root of i's search: of a chain's last point, from the next
    chain's first (two neighbours of the walk with different histories, where different basins
    meet); of a chain's first point, from the first point of the chain before where it starts
    from the far end instead (the last chain's, next to the far anchor's restated grid end); of
    each point of a round or a given order, from its other side.
    Points read back from the checkpoint are not solved again but still seed the rest of their
    chain. The starts depend neither on the workers nor on a resume."""
    def finished(i, kind, eps, r, sol, fresh):
        if fresh:
            record.put(i, kind, eps, r, sol)
        results[i] = r
        if sol is not None:
            solutions[i] = sol
        if bar is not None:
            bar.update(1)
        if on_point is not None:
            on_point(i, r)

    if seeds != "round":
        problem = built(shared[0], shared[1] + shared[2])
        walked = chains[0] if seeds == "live" else [points[0] for points in chains]
        for i, kind, eps, stored in walked:
            if stored is not None:
                finished(i, kind, eps, *stored, fresh=False)
                continue
            r, sol = _solve_point(problem, shared, eps, *seed(i))
            finished(i, kind, eps, r, sol, fresh=True)
        if seeds == "live":
            return
        cases = [(points[1:], (*_walked_on(shared[0], points[0][0], results, solutions, seed, points[1][0]),
                               neighbour_of(points[-1][0], points[0][0])))
                 for points in chains if len(points) > 1]
    else:
        cases = [(points, seed(points[0][0])) for points in chains]
    # a chain read back whole from the checkpoint has nothing to solve: in this process, not on a
    # pool (the sweep's chains and each round of refinement started one to read their points
    # back: 4 s on two cores, on top of the 0.1 s that reading the reference front back takes)
    pending = [any(stored is None for *_, stored in points) for points, _ in cases]
    for (points, first), solve in zip(cases, pending):
        if not solve:
            _walk_chain(shared, points, first, finished)
    cases = [case for case, solve in zip(cases, pending) if solve]
    if runner.in_process(len(cases)):  # each point recorded as it is solved
        for points, first in cases:
            _walk_chain(shared, points, first, finished)
        return
    def recorded(outcome):
        if not outcome.ok:
            raise SolverError(f"a segment of the front failed in its worker: {outcome.error}")
        for (i, kind, eps, stored), (r, sol) in zip(cases[outcome.index][0], outcome.value):
            finished(i, kind, eps, r, sol, fresh=stored is None)

    runner.run(_chain_case, cases, on_outcome=recorded)


def _walked_on(study: Study, first: int, results, solutions, seed, nxt: int):
    """Where the rest of a chain starts: from its first point (its solution, and its integers
    as the first incumbent), as every later point starts from the one before; from the nearest
    solved point where the first failed."""
    if results[first].success and first in solutions:
        return _integers(study, results[first]), solutions[first]
    return seed(nxt)[:2]


def _chain_case(shared, case) -> list:
    """A worker's chain: (result, solution) of each point (execution.run_cases calls it)."""
    points, first = case
    out = []
    _walk_chain(shared, points, first, lambda i, kind, eps, r, sol, fresh: out.append((r, sol)))
    return out


def _walk_chain(shared, points, first, finished) -> None:
    study, objectives, ties, method, others = shared
    problem = built(study, objectives + ties)
    problem.compile(wait=False, start=False)  # a pool's worker: the libraries the cache has
    incumbent, start, last_neighbour = first  # the chain's last point's neighbour (the next chain's first)
    for k, (i, kind, eps, stored) in enumerate(points):
        if stored is not None:
            r, sol = stored
            finished(i, kind, eps, r, sol, False)
        else:
            r, sol = _solve_point(problem, shared, eps, incumbent, start,
                                  last_neighbour if k == len(points) - 1 else None)
            finished(i, kind, eps, r, sol, True)
        if r.success:
            incumbent, start = _integers(study, r), sol or start


def _solve_point(problem, shared, eps, incumbent, start, neighbour=None):
    study, objectives, ties, method, others = shared
    neighbour = neighbour if neighbour is not start else None  # a chain whose first point failed starts there
    return solve_lexicographic(study, objectives, method=method, problem=problem, eps=eps, polish=ties,
                               start=start, extra_starts=list(others), incumbent=incumbent,
                               diagnose_failure=False, neighbour=neighbour)


def _refinement(results, epss, objectives, budget: int, resolution: float) -> list[dict]:
    """Epsilons that halve every gap between neighbouring Pareto-optimal points wider than
    `resolution` in normalised objectives (the front's ideal 0, nadir 1), widest first, at most
    `budget`; none where the gap is narrower than JUMP in the bounded objective (a jump of the
    front, not a bend: halving it again would not close it)."""
    name = objectives[1]
    solved = [i for i, r in results.items() if r.success]
    F = np.array([[objective_value(results[i], o) for o in objectives] for i in solved])
    keep = non_dominated(F, rtol=NON_DOMINANCE_RTOL)
    if keep.sum() < 2:
        return []
    F = F[keep]
    Z = Normalisation.of(F)(F)
    order = np.argsort(F[:, 1])
    span = float(F[:, 1].max() - F[:, 1].min())
    gaps = []
    for a, b in zip(order, order[1:]):
        width = float(np.linalg.norm(Z[a] - Z[b]))
        if width > resolution and F[b, 1] - F[a, 1] > JUMP * span:
            gaps.append((-width, 0.5 * (F[a, 1] + F[b, 1])))
    taken = {round(e[name], 12) for e in epss.values() if e}
    new = [{name: mid} for _, mid in sorted(gaps) if round(mid, 12) not in taken]
    return new[:budget]


def _progress(total: int, enabled: bool | None, label: str):
    """A tqdm bar that appears only after a second, and only on a terminal."""
    from tqdm import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, desc=label, unit="point", delay=1.0, disable=not enabled, leave=False)


class _Checkpoint:
    """A front's record (``storage.checkpoint``): a header that says which front it is (study
    hash, objectives, points, refinement, trenchopt version), then each finished point as one
    line with its result and its final NLP solution (multipliers too: a resumed sweep starts
    every later point exactly as the uninterrupted one did). Every point read back is checked:
    a result of this study (its study hash is the header's), whole (``SizingResult.from_dict``),
    its NLP solution numbers, recorded once. ``report`` and ``pareto`` share a finished one.
    """

    def __init__(self, path, study: Study, objectives, points: int, resume: bool, restart: bool,
                 refine: tuple = (0, REFINE_RESOLUTION)):
        from . import __version__

        self.header = {"trenchopt_front": FORMAT, "study_hash": study.hash, "objectives": list(objectives),
                       "points": points, "refine": list(refine), "version": __version__}
        self._record = Checkpoint(path if path else None, self.header, kind="trenchopt_front", run="sweep",
                                  others="another study or front", entry=self._point, resume=resume,
                                  restart=restart, item="point")
        self.resumed = self._record.resumed
        self.finished = self._record.finished  # read back whole: nothing to solve

    def _point(self, entry) -> tuple[int, tuple[SizingResult, NLPSolution | None]]:
        from .sizing.result_schema import VERSION_KEY, ResultError

        if not (isinstance(entry, dict) and {"index", "result"} <= set(entry) <= _ENTRY_KEYS
                and isinstance(entry["result"], dict)):
            raise EntryError("not a point of a front (expected index, kind, eps, result)")
        index = entry["index"]
        if not isinstance(index, int) or isinstance(index, bool) or index < 0:
            raise EntryError(f"index {index!r} is not a point number")
        if not _whole_solution(entry.get("nlp")):
            raise EntryError("its NLP solution (nlp) is not numbers where numbers belong")
        try:
            result = SizingResult.from_dict({VERSION_KEY: self.header["version"], **entry["result"]})
        except ResultError as err:
            raise EntryError(f"result {err}") from None
        if result.study_hash != self.header["study_hash"]:
            raise EntryError(f"a point of another study (hash {result.study_hash}) in the checkpoint "
                             f"of study {self.header['study_hash']}")
        return index, (result, _solution_from(entry["nlp"]) if entry.get("nlp") else None)

    def complete(self) -> None:
        self._record.complete()

    def get(self, index: int) -> tuple[SizingResult | None, NLPSolution | None]:
        """A finished point read back: its result and its final NLP solution (or Nones)."""
        return self._record.get(index) or (None, None)

    def put(self, index: int, kind: str, eps: dict, result: SizingResult, solution: NLPSolution | None) -> None:
        check_interrupted()  # a Ctrl-C that CasADi swallowed records nothing
        self._record.put(lambda: {"index": index, "kind": kind, "eps": eps, "result": result.to_dict(),
                                  "nlp": _solution_data(solution)})


def _solution_data(sol: NLPSolution | None) -> dict | None:
    """The NLP solution a later point starts from, exactly (JSON keeps every float's digits),
    with the roots of its search in each region of R and from each other anchor (where the
    next point starts them)."""
    if sol is None:
        return None
    data = {"z": sol.z.tolist(), "lam_g": sol.lam_g.tolist(), "lam_x": sol.lam_x.tolist(), "f": sol.f,
            "status": sol.status, "success": sol.success, "iterations": sol.iterations}
    if sol.roots:
        data["roots"] = [{**_root_key_data(key), **_solution_data(root), **_bound_data(root.bound)}
                         for key, root in sol.roots.items()]
    return data


def _bound_data(bound: RootBound | None) -> dict:
    """A root's RootBound in a checkpoint (none where it has none), so that a resumed sweep
    skips the roots the uninterrupted one did."""
    if bound is None:
        return {}
    return {"bound": {"search": bound.search, "eps": [list(e) for e in bound.eps], "value": bound.value}}


def _root_key_data(key) -> dict:
    """A root's key (integer.root_starts) in a checkpoint: the other anchor's index, or the
    interval of R."""
    if isinstance(key, AnchorRoot):
        return {"other_anchor": key.k}
    return {"R": list(key)}


def _root_key_from(data: dict):
    if "other_anchor" in data:
        return AnchorRoot(data["other_anchor"])
    return tuple(data["R"])


def _solution_from(data: dict) -> NLPSolution:
    def array(values):
        return np.array([math.nan if v is None else v for v in values], dtype=float)

    roots = {_root_key_from(r): _solution_from(r) for r in data.get("roots", ())} or None
    bound = data.get("bound")  # a root's (_whole_solution: a root's only)
    return NLPSolution(z=array(data["z"]), lam_g=array(data["lam_g"]), lam_x=array(data["lam_x"]),
                       f=math.nan if data["f"] is None else float(data["f"]), status=data["status"],
                       success=data["success"], iterations=data["iterations"], wall_time=0.0, roots=roots,
                       bound=None if bound is None else RootBound(bound["search"], tuple(map(tuple, bound["eps"])),
                                                                  float(bound["value"])))


FORMAT = 10  # of a front's checkpoint: 2 records each point's roots from the other anchors too; 3 the
# skeleton's order (its points start from others than before: an earlier record would mix histories);
# 4 a root from the neighbour on the other side (a chain's last point, and others: _run_chains); 5 every
# interval's root held on an edge solved on from it (lighter points of a continuous front: the same);
# 6 relaxations solved by the interior point too (another (m, n) among choices of equal mass, another
# T_act at many points: the same), and the start's root carried to the next point (integer.StartRoot);
# 7 roots from the intervals' roots held on an edge (integer._beyond_edges), and Newton holding what only
# rounding touches (kkt_kernels.newton_setup): other relaxations, so other roots carried; 8 the slivers
# on the interior point too, and no root carried from the start (a record of 6 or 7 may hold one); 9 the
# interior point's optimum at a degenerate vertex taken on its first-order conditions (other points);
# 10 a continuous search's roots with their bounds (integer.RootBound: roots a bound holds are skipped)
_ENTRY_KEYS = {"index", "kind", "eps", "result", "nlp"}  # nlp: the point's NLP solution (warm starts)


def _whole_solution(nlp, root: bool = False) -> bool:
    """A recorded NLP solution (or none) has numbers (null for nan) where a sweep reads them; a
    bound only where it is a `root`, and then a whole one."""
    if nlp is None:
        return True
    if isinstance(nlp, dict) and "bound" in nlp and not (root and _whole_bound(nlp["bound"])):
        return False
    roots = nlp.get("roots", []) if isinstance(nlp, dict) else None
    return (isinstance(nlp, dict) and all(isinstance(nlp.get(k), list) and all(map(_number, nlp[k]))
                                          for k in ("z", "lam_g", "lam_x"))
            and _number(nlp.get("f")) and isinstance(nlp.get("status"), str) and isinstance(nlp.get("success"), bool)
            and isinstance(nlp.get("iterations"), int)
            and isinstance(roots, list) and all(isinstance(r, dict) and _root_key(r) and "roots" not in r
                                                and _whole_solution(r, root=True) for r in roots))


def _whole_bound(bound) -> bool:
    """A recorded root's bound has the fields of a RootBound, each of its kind."""
    return (isinstance(bound, dict) and set(bound) == {"search", "eps", "value"} and isinstance(bound["search"], str)
            and isinstance(bound["eps"], list)
            and all(isinstance(e, list) and len(e) == 2 and isinstance(e[0], str) and e[1] is not None
                    and _number(e[1]) for e in bound["eps"])
            and bound["value"] is not None and _number(bound["value"]))


def _number(v) -> bool:
    """A recorded number: a JSON number, or null for nan."""
    return v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))


def _root_key(root: dict) -> bool:
    """A recorded root says where it is kept: its interval of R (two numbers), or the place of
    its anchor among the other anchors (a count), one of these."""
    if sum(k in root for k in ("other_anchor", "R")) != 1:
        return False
    if "other_anchor" in root:
        k = root["other_anchor"]
        return isinstance(k, int) and not isinstance(k, bool) and k >= 0
    R = root.get("R")
    return isinstance(R, list) and len(R) == 2 and all(v is not None and _number(v) for v in R)
