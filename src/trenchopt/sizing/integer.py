"""Exact integer choices of m and n: branch-and-bound on Ipopt relaxations, and exhaustive
enumeration (the brute force the tests hold it to).

Both minimise one NLP objective over the integer lattice of the study's bounds; a choice the
study fixes is simply not searched. An integer point is always re-solved with m and n fixed,
so every answer is an integer design, never a rounded relaxation.
"""
from __future__ import annotations

import heapq
import itertools
import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from .problem import NLPSolution, SizingProblem

INTEGRAL = 1e-6  # a relaxed value this close to an integer is that integer


@dataclass
class IntegerOptimum:
    """The best integer design of one objective, and what it took to find it."""

    solution: NLPSolution | None
    integers: dict[str, int]
    solves: int = 0
    nodes: int = 0
    iterations: int = 0
    wall_time: float = 0.0
    evaluated: dict[tuple, NLPSolution] = field(default_factory=dict)  # integer choice -> its optimum (enumeration)
    statuses: Counter = field(default_factory=Counter)  # Ipopt's return status of every solve

    def record(self, sol: NLPSolution) -> NLPSolution:
        self.statuses[sol.status] += 1
        self.solves += 1
        self.iterations += sol.iterations
        self.wall_time += sol.wall_time
        return sol


def integer_names(problem: SizingProblem) -> tuple[str, ...]:
    return tuple(v.name for v in problem.study.variables.values() if v.integer)


def _solve(problem: SizingProblem, record: IntegerOptimum, start, **kw) -> NLPSolution:
    """A solve started from `start`; a failed warm start is retried cold."""
    sol = record.record(problem.solve(start=start, **kw))
    if not sol.success and start is not None:
        cold = record.record(problem.solve(start=None, **kw))
        if cold.success:
            return cold
    return sol


def enumerate_integers(problem: SizingProblem, weights: Mapping[str, float], eps=None, elastic=False,
                       candidates: Mapping[tuple, NLPSolution] | None = None) -> IntegerOptimum:
    """Solve every integer choice in the study's bounds, each from the study's cold start
    (measured: faster here than starting from a neighbouring choice's optimum).

    candidates: only these choices, each hot-started from its own solution (a lexicographic
    stage needs only the choices that met the earlier stages' optimum).
    """
    names = integer_names(problem)
    ranges = [range(int(problem.study.variables[k].lower), int(problem.study.variables[k].upper) + 1)
              for k in names]
    result = IntegerOptimum(None, {})
    best = math.inf
    for choice in (candidates if candidates is not None else itertools.product(*ranges)):
        fixed = dict(zip(names, choice))
        own = candidates[choice] if candidates is not None else None
        sol = _solve(problem, result, own, weights=weights, fixed=fixed, eps=eps, elastic=elastic,
                     hot=own is not None)
        result.nodes += 1
        if not sol.success:
            continue
        result.evaluated[choice] = sol
        if sol.f < best - _tie(best):
            best, result.solution, result.integers = sol.f, sol, fixed
    return result


def branch_and_bound(problem: SizingProblem, weights: Mapping[str, float], eps=None, elastic=False,
                     start: NLPSolution | None = None, extra_starts: Sequence[NLPSolution] = (),
                     incumbent: Mapping[str, int] | None = None) -> IntegerOptimum:
    """Best-first branch-and-bound over m and n, each node an Ipopt solve of the relaxation on its box.

    A node is pruned when its relaxation is infeasible or no better than the incumbent; the
    relaxation bounds its subtree where Ipopt finds the relaxation's global optimum, which the
    tests check against enumeration. Children start from their parent's solution; a warm-started
    root is also solved from `extra_starts` (a front's anchors), or else from the study's cold
    start, and the best kept, so that a warm start carried along a front cannot hold the
    search in a basin that is no longer the best. `incumbent`: an integer choice solved first
    (a front's previous point), whose value prunes from the start.
    """
    names = integer_names(problem)
    result = IntegerOptimum(None, {})
    if not names:
        sol = _solve(problem, result, start, weights=weights, eps=eps, elastic=elastic)
        result.nodes = 1
        result.solution = sol if sol.success else None
        return result
    root = {k: (problem.study.variables[k].lower, problem.study.variables[k].upper) for k in names}
    counter = itertools.count()
    heap = [(-math.inf, next(counter), root, start)]
    best = math.inf
    if incumbent:
        first = _solve(problem, result, start, weights=weights, fixed=dict(incumbent), eps=eps, elastic=elastic)
        if first.success:
            best, result.solution, result.integers = first.f, first, dict(incumbent)
    while heap:
        bound, _, box, parent = heapq.heappop(heap)
        if bound >= best - _tie(best):
            continue
        fixed = {k: lo for k, (lo, hi) in box.items() if lo == hi}
        free = {k: b for k, b in box.items() if b[0] != b[1]}
        sol = _solve(problem, result, parent, weights=weights, fixed=fixed, box=free, eps=eps, elastic=elastic)
        if box is root:  # the root also from the cold start and any other starts: other basins
            for other in (extra_starts or ([None] if start is not None else [])):
                alt = _solve(problem, result, other, weights=weights, fixed=fixed, box=free, eps=eps,
                             elastic=elastic)
                if alt.success and (not sol.success or alt.f < sol.f - _tie(sol.f)):
                    sol = alt
        result.nodes += 1
        if not sol.success or sol.f >= best - _tie(best):
            continue
        values = {k: sol.z[problem.index(k)] * problem.scale[problem.index(k)] for k in names}
        fractional = {k: abs(v - round(v)) for k, v in values.items() if abs(v - round(v)) > INTEGRAL}
        if not fractional:
            choice = {k: int(round(v)) for k, v in values.items()}
            exact = sol if not free else _solve(problem, result, sol, weights=weights, fixed=choice, eps=eps,
                                                elastic=elastic)
            if exact.success and exact.f < best - _tie(best):
                best, result.solution, result.integers = exact.f, exact, choice
            continue
        k = max(fractional, key=fractional.get)
        lo, hi = box[k]
        v = values[k]
        for child in ((lo, math.floor(v)), (math.ceil(v), hi)):
            if child[0] <= child[1]:
                heapq.heappush(heap, (sol.f, next(counter), {**box, k: child}, sol))
    return result


def _tie(best: float) -> float:
    """Objective values closer than this are the same optimum (Ipopt's tolerance)."""
    return 1e-8 * max(1.0, abs(best)) if math.isfinite(best) else 0.0
