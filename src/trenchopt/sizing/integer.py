"""Exact integer choices of m and n: branch-and-bound on Ipopt relaxations, and exhaustive
enumeration (the brute force the tests hold it to).

Both minimise one NLP objective over the integer lattice of the study's bounds; a choice the
study fixes is simply not searched. An integer point is always re-solved with m and n fixed,
so every answer is an integer design, never a rounded relaxation.

A solve that fails without Ipopt finding the problem infeasible (an iteration limit, a failed
restoration, an invalid number) proves nothing about its node: it is retried from the study's
cold start and from drums across the radius range; a node that still fails is never pruned as
if it were infeasible: its box is split and searched further (a relaxation), or counted as
unresolved (an integer choice), and the result says how many there were.
"""
from __future__ import annotations

import functools
import hashlib
import heapq
import itertools
import math
from collections import Counter
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .problem import NLPSolution, SizingProblem

INTEGRAL = 1e-6  # a relaxed value this close to an integer is that integer
R_REGIONS = 4  # intervals of the drum radius (log-spaced) whose roots branch-and-bound also searches
INFEASIBLE = "Infeasible_Problem_Detected"
ITERATION_LIMIT = "Maximum_Iterations_Exceeded"
EDGE = 1e-8  # a drum radius this close (relative) to an interval's edge may be held by it
WARM_ITERATIONS = 50  # Ipopt's iteration limit for a solve from a start (see solve_node)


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
    retried: int = 0  # nodes that needed another start after a failed solve
    unresolved: list[dict] = field(default_factory=list)  # integer choices no start could solve
    elastic: IntegerOptimum | None = None  # the elastic search that checked a failed search (if one did)
    roots: dict = field(default_factory=dict)  # region of R (lo, hi), None (the cold start) or an
    # AnchorRoot -> its root's solution
    empty_regions: set = field(default_factory=set)  # regions of R whose root is infeasible (branch-and-bound)

    def record(self, sol: NLPSolution) -> NLPSolution:
        self.statuses[sol.status] += 1
        self.solves += 1
        self.iterations += sol.iterations
        self.wall_time += sol.wall_time
        return sol

    def add_to(self, solver: dict) -> None:
        """Count this search's solves (their iterations, Ipopt's time and statuses) into a
        result's solver statistics."""
        for key, value in (("solves", self.solves), ("iterations", self.iterations), ("ipopt_time", self.wall_time)):
            solver[key] = solver.get(key, 0) + value
        statuses = solver.setdefault("statuses", {})
        for status, count in self.statuses.items():
            statuses[status] = statuses.get(status, 0) + count

    @property
    def infeasible(self) -> bool:
        """No solution, and every choice proven infeasible (none unresolved)."""
        return self.solution is None and not self.unresolved


def integer_names(problem: SizingProblem) -> tuple[str, ...]:
    return tuple(v.name for v in problem.study.variables.values() if v.integer)


def solve_node(problem: SizingProblem, record: IntegerOptimum, start: NLPSolution | None, thorough: bool = False,
               limit: bool = False, elastic_first: bool = False, **kw) -> NLPSolution:
    """A solve started from `start`.

    Infeasible: checked by the elastic problem from the same start (the least total relaxation
    of the rows; a regular solve, several times cheaper than a second detection of
    infeasibility): a relaxation is needed, so the node is infeasible; or none is, and the
    point it found starts the solve again. Any other failure, or any failure when `thorough`
    (a root on the whole range, whose infeasibility would end the search), is also retried from the cold
    start and from the problem's other starts (drums across the radius range). Returns the first
    success, else the failure that says most: infeasible only if nothing contradicts it.

    A solve from a start (a parent's solution, a front's previous point), or with `limit` (a
    region's root, from the cold start too), is limited to WARM_ITERATIONS: one that long is
    nearly always proving its node infeasible (from a start nearby, a feasible node mostly
    takes 10 to 40; a region's cold root 12 to 28 along the reference fronts, while an empty one
    took 105 to prove so), and the elastic problem decides that sooner. Where the elastic problem
    finds the node feasible after all, the solve runs again from the same start without the
    limit: the same solve, and the same result, as had it not been limited. Other cold solves
    (enumeration's, the last resort) are not limited. A region's cold root goes to the compiled
    interior point first (SizingProblem.solve's `interior`), then to that limited Ipopt solve.

    elastic_first (a child of branch-and-bound, from its parent; with Newton on): where Newton
    does not verify the child's optimum from the parent's, the elastic problem is solved first:
    a relaxation is needed, so the child is infeasible; or none is, and the child is solved as
    it would have been (Ipopt from the parent's point), the check kept for the steps above. The
    verdict is the limited solve's above (the elastic problem from the same start), now taken
    without an Ipopt solve failing first (12 ms of the 17 each infeasible child cost; nearly
    every child Newton could not take was infeasible along the exact reference front), where
    before it was consulted only after Ipopt had failed: a local verdict either way. On 40
    random-family members (m, n <= 8) all 139 such children had the old path's verdict (32
    infeasible, 107 feasible with the same value).

    The same for an interval's root from a solution nearby (`limit`, a start: a front's
    previous point's root there), after the interior point too (``SizingProblem.quick_solve``):
    where neither takes it, the interval is mostly one the front has left, which Ipopt's
    limited solve then failed to prove in 50 iterations before the elastic problem did (the
    50-point front with m and n fixed, 12 ms of its 134). The 105 reference fronts and 130 of
    the random family's with m and n fixed are the same with it as without."""
    check = None  # the elastic problem from the same start, solved once
    tried = False  # the fast paths were tried from `start` and did not verify: not again below
    if ((elastic_first or limit) and problem.newton and start is not None and not thorough
            and not kw.get("elastic") and not kw.get("sliver")):
        quick = (problem.newton_solve if elastic_first else problem.quick_solve)(
            kw["weights"], start, fixed=kw.get("fixed"), box=kw.get("box"), eps=kw.get("eps"))
        if quick is not None:
            return record.record(quick)
        check = record.record(problem.solve(start=start, hot=False, **{**kw, "elastic": True}))
        if _relaxation_needed(problem, check):
            return replace(check, success=False, status=INFEASIBLE)
        tried = True
    limited = (start is not None or limit) and not kw.get("elastic")
    sol = record.record(problem.solve(start=start, hot=not tried, max_iter=WARM_ITERATIONS if limited else None,
                                      interior=limit and start is None, **kw))
    if limited and sol.status == ITERATION_LIMIT:
        check = check or record.record(problem.solve(start=start, hot=False, **{**kw, "elastic": True}))
        if not thorough and _relaxation_needed(problem, check):
            return replace(sol, status=INFEASIBLE)  # infeasible: this verdict, sooner
        sol = record.record(problem.solve(start=start, hot=not tried, **kw))  # as though never limited
    if sol.success:
        return sol
    if sol.status == INFEASIBLE:
        if check is None:
            check = record.record(problem.solve(start=start, hot=False, **{**kw, "elastic": True}))
        if check.success and not problem.needs_relaxation(check):
            alt = record.record(problem.solve(start=check, hot=False, **kw))
            if alt.success:
                record.retried += 1
                return alt
        elif not thorough and _relaxation_needed(problem, check):
            return sol  # infeasible: the least relaxation is not zero
    cold = [None] if start is not None else []
    for other in cold + list(problem.alternative_starts()):
        alt = record.record(problem.solve(start=other, hot=False, **kw))
        if alt.success:
            record.retried += 1
            return alt
        if alt.status != INFEASIBLE:
            sol = alt  # a failure that proves nothing outweighs a finding of infeasibility
    return sol


def _relaxation_needed(problem: SizingProblem, check: NLPSolution) -> bool:
    """The elastic solve `check` finds that the rows need a relaxation (or finds the elastic
    problem itself infeasible: the variables' own bounds and ties admit no point)."""
    return (check.success and problem.needs_relaxation(check)) or (not check.success and check.status == INFEASIBLE)


def enumerate_integers(problem: SizingProblem, weights: Mapping[str, float], eps=None, elastic=False,
                       candidates: Mapping[tuple, NLPSolution] | None = None) -> IntegerOptimum:
    """Solve every integer choice in the study's bounds, each from the study's cold start, from
    drums across the radius range and in each of the R_REGIONS intervals of R (the continuous
    problem at one choice has more than one basin: one start alone can miss the better one;
    member 20 of the random family on m, n <= 8 weighs 17.10 t from those starts alone against
    16.75 t in the small drums' basin), the best kept.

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
        sol = solve_node(problem, result, own, weights=weights, fixed=fixed, eps=eps, elastic=elastic)
        if own is None and sol.success:
            kw = dict(weights=weights, fixed=fixed, eps=eps, elastic=elastic)
            for other in problem.alternative_starts():
                alt = result.record(problem.solve(start=other, hot=False, **kw))
                if alt.success and alt.f < sol.f - _tie(sol.f):
                    sol = alt
            for region in r_regions(problem):  # each basin in R, as branch-and-bound's roots
                alt = result.record(problem.solve(box={"R": region}, **kw))
                if alt.success and alt.f < sol.f - _tie(sol.f):
                    sol = _off_region_edge(lambda start, **k: result.record(problem.solve(start=start, **k)),
                                           problem, alt, region, **kw)
        result.nodes += 1
        if not sol.success:
            if sol.status != INFEASIBLE:
                result.unresolved.append(fixed)
            continue
        result.evaluated[choice] = sol
        if sol.f < best - _tie(best):
            best, result.solution, result.integers = sol.f, sol, fixed
    return result


def root_starts(problem: SizingProblem, start: NLPSolution | None, extra_starts: Sequence[NLPSolution] = (),
                empty_regions: Collection[tuple] = (), sliver: bool = False,
                neighbour: NLPSolution | None = None) -> list[tuple[NLPSolution | None, dict, object]]:
    """Where the root of a search is solved from, each with its region of the drum radius (a
    box on R, or {} for the whole range) and the key its solution is kept under in
    IntegerOptimum.roots (False: not kept): the given start and a front's other anchors on the
    whole range, then each of R_REGIONS log-spaced intervals of R (key: the interval), from the
    cold start or, where the start carries roots (``start.roots``: the previous point of a
    front, or the stage before in a lexicographic search), from where that root ended. The
    physics has more than one basin in R (two on the reference study, R near 0.17 m and
    0.25 m) and a start can land in the worse one at the root and in every node below it: in
    the random family (studies/random_family.py), branch-and-bound without the regions missed
    3 of 120 optima by up to 2 % (16.97 t against 16.75 t), each in the basin of the small
    drums. A region's tree keeps its R interval, so its relaxations stay in its basin; the
    optimum is the best over the regions. The regions cover R's whole range, so the cold start
    on the whole range (key None) is a start only where R has no regions (R fixed); elsewhere
    it is the search's last resort when no other start succeeds (``_last_resort``). Without
    it, the random family's 120 optima equal the brute force as before, both lexicographic
    stages equal enumeration (80 members), the reference fronts' masses are unchanged (to
    1.2e-10), and every search (each stage, each point of a front) is one Ipopt solve shorter.

    sliver: a later lexicographic stage, whose start is the earlier stage's optimum and carries
    the roots within the bound that stage now has. Where that optimum lies inside an interval
    of R whose root is carried, that root starts the interval's tree, which holds the optimum:
    the optimum and the anchors are no roots of their own (each was one more sliver solve;
    optimize on the reference study 27 -> 24 ms; both stages equal enumeration as before). An
    interval whose earlier root failed without proof is solved from the cold start, as always.

    neighbour: a front's solved point on the other side of this one from `start` (for the last
    point of a chain of the sweep, the next chain's first point; which other points have one:
    pareto._run_chains): a root on the whole range from its solution, not kept. Where two
    basins of R share an interval, it is what brings a basin the walk has not come through.

    A front's other anchors start the whole range from where their root ended at the previous
    point (key AnchorRoot(k), carried as the regions' are), else from the anchor itself: from
    the far end of the front each was 17 Ipopt iterations at every point of the reference
    fronts, from the point before mostly one Newton solve (the front with m and n fixed 0.87 ->
    0.52 s, the exact one 1.39 -> 1.18 s; both fronts' masses unchanged, to 1e-15).
    """
    before = (start.roots if start is not None else None) or {}
    regions = r_regions(problem)
    in_regions = [(before.get(region), {"R": region}, region) for region in regions if region not in empty_regions]
    if sliver and start is not None and _in_carried_region(problem, start, before):
        return in_regions
    if start is None:
        starts: list[tuple[NLPSolution | None, dict, object]] = [] if regions else [(None, {}, None)]
    else:
        starts = [(start, {}, False),
                  *((before.get(AnchorRoot(k), s), {}, AnchorRoot(k)) for k, s in enumerate(extra_starts)),
                  *([(neighbour, {}, False)] if neighbour is not None else [])]
        if not regions:
            starts.append((before.get(None), {}, None))
    return starts + in_regions


def _in_carried_region(problem: SizingProblem, sol: NLPSolution, roots: Mapping) -> bool:
    """The drum radius of `sol` lies strictly inside an interval of R whose root `roots` carries."""
    if "R" not in problem.var_names:
        return False
    R = problem.value(sol.z, "R")
    return any(isinstance(region, tuple) and region[0] < R < region[1] for region in roots)


@dataclass(frozen=True)
class AnchorRoot:
    """The key in IntegerOptimum.roots of the root started from the k-th of a front's other
    anchors (the k-th extra start: anchor k + 1 of a front)."""

    k: int


@dataclass(frozen=True)
class RootBound:
    """What a root of a front's continuous search bounds at a later point of the front: `value`,
    the root's own value of the search's objective under the epsilons `eps`, a minimum over its
    range of R (an interval's, or the whole range), in the search `search` (its problem, with
    its parameters, and its objective: ``_search_key``). Where a later search of the same key
    bounds every objective `eps` bounds, at most as high (a front's walk tightens its epsilon
    from point to point), its feasible set lies inside this one's: the least value over the
    root's range is no lower there, nor at any point of it, and the root's basin, followed
    there, lands no lower than `value`. A heuristic as the multi-start over R's intervals is:
    the root's own solve could have left its basin for a lower one that another root does not
    reach. Not what a fall from the root, on the whole range of R, reaches there: a basin can
    appear on the way (``_roots``)."""

    search: str
    eps: tuple  # (name, epsilon), sorted
    value: float

    def holds(self, search: str, eps: Mapping[str, float] | None) -> bool:
        """This bound holds in the search `search` with epsilons `eps`: the same problem and
        objective, and a feasible set inside this one's."""
        eps = eps or {}
        return self.search == search and all(name in eps and eps[name] <= bound for name, bound in self.eps)


def _search_key(problem: SizingProblem, weights: Mapping[str, float]) -> str:
    """What a RootBound holds in: the problem (its study's content, objectives and parameters, which
    a reliability-based sizing shifts between its iterations) and the weights of its objective."""
    text = repr((problem.study.hash, problem.objectives, sorted(weights.items())))
    return hashlib.blake2b(text.encode() + problem.p0.tobytes(), digest_size=12).hexdigest()


def r_regions(problem: SizingProblem) -> tuple[tuple[float, float], ...]:
    """The R_REGIONS log-spaced intervals (lo, hi) of the drum radius's range (none if R is not free)."""
    var = problem.study.variables.get("R")
    if var is None or not var.upper > var.lower > 0:
        return ()
    return _log_intervals(var.lower, var.upper, R_REGIONS)


@functools.lru_cache(maxsize=256)
def _log_intervals(lower: float, upper: float, count: int) -> tuple[tuple[float, float], ...]:
    """`count` log-spaced intervals (lo, hi) from `lower` to `upper` (asked for at every node of
    every search: made once)."""
    edges = lower * (upper / lower) ** (np.arange(count + 1) / count)
    return tuple((float(lo), float(hi)) for lo, hi in zip(edges, edges[1:]))


def branch_and_bound(problem: SizingProblem, weights: Mapping[str, float], eps=None, elastic=False,
                     start: NLPSolution | None = None, extra_starts: Sequence[NLPSolution] = (),
                     incumbent: Mapping[str, int] | None = None, empty_regions: Collection[tuple] = (),
                     sliver: bool = False, earlier: tuple | None = None,
                     neighbour: NLPSolution | None = None) -> IntegerOptimum:
    """Best-first branch-and-bound over m and n, each node an Ipopt solve of the relaxation on its box.

    A node is pruned when its relaxation is infeasible or no better than the incumbent; the
    relaxation bounds its subtree where Ipopt finds the relaxation's global optimum, which the
    tests check against enumeration. Children start from their parent's solution; the root is
    solved from every one of ``root_starts`` (the given start, a front's anchors, and each
    interval of R from the cold start or from where the earlier root there ended), so that
    neither the cold start nor a warm start carried along a front holds the search in a basin
    that is not the best. `incumbent`: an integer choice solved first
    (a front's previous point, from `start` and from the root's solution), whose value prunes
    from the start. A node whose solve fails
    from every start (not as infeasible) is split without a bound, down to its integer
    choices, which are counted as unresolved if they fail too.

    empty_regions: intervals of R that an earlier lexicographic stage found empty under the
    bounds `eps` now puts on its objective (its root there infeasible, or its relaxation's
    optimum above the bound): not searched. sliver: the search is such a later stage, held
    by an epsilon a hair above the earlier optimum; a warm solve goes to the interior point,
    then to Ipopt with its warm start, not to Newton (see SizingProblem.solve). earlier:
    (name, eps, limit) of that earlier stage: its objective, the bounds it was minimised under
    and the bound it now has (scaled as its objective): a child whose least value of it exceeds the limit (or which is infeasible
    under the earlier bounds) is pruned before the regular solve, which would have to prove
    the child infeasible.
    """
    names = integer_names(problem)
    result = IntegerOptimum(None, {})
    node = _Nodes(problem, result, weights=weights, eps=eps, elastic=elastic, sliver=sliver)
    root = {k: (problem.study.variables[k].lower, problem.study.variables[k].upper) for k in names}
    # a continuous search's first stage (a front's point): its roots bounded for the next point
    search = _search_key(problem, weights) if not (names or sliver or elastic) else None
    solved, failure, carried = _roots(
        problem, node, result, root_starts(problem, start, extra_starts, empty_regions, sliver, neighbour), root,
        search)
    if not names:  # one continuous problem: the best of its basins
        return _best_basin(problem, node, result, solved, failure, carried)
    counter = itertools.count()
    best = math.inf
    # each distinct basin the roots land in is searched as a tree of its own, children starting
    # from their parent: a start carried along a front must not hold the search in a basin that
    # is no longer the best, and the integer optimum may lie in a basin whose relaxation is not
    # the lowest
    basins: list[tuple[NLPSolution, dict]] = []  # (root solution, its region of R)
    for sol, region in solved + _beyond_edges(problem, node, solved, root):
        if not any(_same_basin(problem, sol, b) for b, _ in basins):
            basins.append((sol, region))
    if incumbent:  # a front's previous choice, from its own start and from the best root's basin
        firsts = [start] + [b for b, _ in sorted(basins, key=lambda b: b[0].f)[:1]]
        for first_start in firsts:
            first = node(first_start, fixed=dict(incumbent))
            if first.success and first.f < best - _tie(best):
                best, result.solution, result.integers = first.f, first, dict(incumbent)
    # with Newton on, a child's check against the earlier stage (`earlier`) starts where its
    # parent's check ended, a root's children's from the earlier stage's optimum (`start`)
    # where it lies in the root's interval of R: a solve of the same objective, which Newton
    # mostly takes, where from the parent's solution of this stage's objective it mostly could
    # not (anchor 0 of the exact reference front 106 -> 60 ms); Ipopt alone as it always did
    def check_start(region):
        inside = start is not None and (not region or _in_region(problem, start, region["R"]))
        return start if inside and problem.newton else None

    heap = ([(b.f, next(counter), root, None, b, region, check_start(region)) for b, region in basins]
            or [(-math.inf, next(counter), root, None, failure, {}, check_start({}))])
    while heap:
        bound, _, box, parent, presolved, region, checked = heapq.heappop(heap)
        if bound >= best - _tie(best):
            continue
        fixed = {k: lo for k, (lo, hi) in box.items() if lo == hi}
        free = {k: b for k, b in box.items() if b[0] != b[1]}
        if earlier is not None and presolved is None:
            exceeds, check = _exceeds_earlier(problem, result, earlier, checked or parent, elastic, fixed=fixed,
                                              box={**free, **region})
            checked = check if problem.newton else None
            if exceeds:
                result.nodes += 1
                continue  # pruned: infeasible (nothing in the box meets the earlier stage's optimum)
        sol = presolved if presolved is not None else node(parent, fixed=fixed, box={**free, **region}, child=True)
        result.nodes += 1
        if not sol.success:
            if sol.status == INFEASIBLE:
                continue  # pruned: infeasible
            if not free:
                result.unresolved.append(dict(fixed))
                continue
            k = max(free, key=lambda name: free[name][1] - free[name][0])  # unresolved: split, no bound
            lo, hi = free[k]
            mid = math.floor(0.5 * (lo + hi))
            for child in ((lo, mid), (mid + 1, hi)):
                heapq.heappush(heap, (bound, next(counter), {**box, k: child}, parent, None, region, checked))
            continue
        if sol.f >= best - _tie(best):
            continue
        values = {k: problem.value(sol.z, k) for k in names}
        fractional = {k: abs(v - round(v)) for k, v in values.items() if abs(v - round(v)) > INTEGRAL}
        if not fractional:
            choice = {k: int(round(v)) for k, v in values.items()}
            exact = sol if not free or _on_choice(problem, sol, choice) else (
                (None if elastic else _stationary_at(problem, node, result, sol, choice, weights, eps))
                or node(sol, fixed=choice, box=region))
            if region and exact.success:
                exact = _off_region_edge(node, problem, exact, region["R"], fixed=choice)
            if exact.success and exact.f < best - _tie(best):
                best, result.solution, result.integers = exact.f, exact, choice
            elif not exact.success and exact.status != INFEASIBLE:
                result.unresolved.append(choice)
            continue
        k = max(fractional, key=fractional.get)
        lo, hi = box[k]
        v = values[k]
        for child in ((lo, math.floor(v)), (math.ceil(v), hi)):
            if child[0] <= child[1]:
                heapq.heappush(heap, (sol.f, next(counter), {**box, k: child}, sol, None, region, checked))
    return result


def _best_basin(problem: SizingProblem, node, result: IntegerOptimum, solved, failure, carried) -> IntegerOptimum:
    """A continuous search (no integer to choose): the best of its roots (``_roots``), each
    interval's root held on an edge solved on over the whole range of R from its point, as a
    tree's leaves are, but not where that fall goes on past the next interval's root, as that
    root's own does (``_falls_past``, with the roots `carried` from the previous point where
    their intervals were not solved)."""
    sol = None
    regions, at = r_regions(problem), {**_roots_by_region(solved), **carried}
    for alt, region in solved:
        if region and not _falls_past(problem, at, regions, regions.index(region["R"])):
            alt = _off_region_edge(node, problem, alt, region["R"])
        if sol is None or alt.f < sol.f - _tie(sol.f):
            sol = alt
    sol = sol if sol is not None else failure
    result.nodes = 1
    result.solution = sol if sol.success else None
    if not sol.success and sol.status != INFEASIBLE:
        result.unresolved.append({})
    return result


class _Nodes:
    """The node solves of one branch-and-bound search (``solve_node`` with its weights, epsilons
    and kind), and the boxes its nodes found infeasible: a node whose box (its integers' ranges
    and interval of R) lies inside one of them is infeasible too, and is not solved. The
    search's trees overlap (one per basin: the whole range of R from the start and the anchors,
    and each interval of R), and each would otherwise prove again what another proved: 18 of the
    34 infeasible nodes along the exact reference front lay inside a box the same search had
    found infeasible when this was written, at 12 ms each (an Ipopt solve that failed, and the
    elastic check; a child now mostly costs the elastic check alone, ``solve_node``); 3 of 17
    since the trees of roots that differ only where the objective is flat are one
    (``_same_basin``).

    A verdict is a local one (Ipopt's, and the elastic problem's from the same start), so it is
    not kept where the search has found a feasible point inside its box, and it is dropped when
    the search finds one later; roots are always solved and their verdicts never kept (a root's
    box holds every other)."""

    def __init__(self, problem: SizingProblem, record: IntegerOptimum, **kw):
        self.problem, self.record, self.kw = problem, record, kw
        self.infeasible: list[tuple[dict, NLPSolution]] = []
        self.feasible: list[NLPSolution] = []

    def __call__(self, start: NLPSolution | None, thorough: bool = False, fixed=None, box=None, root: bool = False,
                 limit: bool = False, child: bool = False) -> NLPSolution:
        where = {**{k: (v, v) for k, v in (fixed or {}).items()}, **(box or {})}
        if not root:
            for known, verdict in self.infeasible:
                if self._inside(where, known):
                    return verdict
        sol = solve_node(self.problem, self.record, start, thorough, limit, elastic_first=child, fixed=fixed,
                         box=box, **self.kw)
        if sol.success:
            self.found(sol)
        elif sol.status == INFEASIBLE and not root and not any(self._holds(where, f) for f in self.feasible):
            self.infeasible.append((where, sol))
        return sol

    def found(self, sol: NLPSolution) -> None:
        """A feasible point of this search: no box that holds it is kept as infeasible."""
        self.feasible.append(sol)
        self.infeasible = [(b, v) for b, v in self.infeasible if not self._holds(b, sol)]

    def _range(self, box: Mapping[str, tuple], name: str) -> tuple:
        var = self.problem.study.variables[name]
        return box.get(name, (var.lower, var.upper))

    def _inside(self, a: Mapping[str, tuple], b: Mapping[str, tuple]) -> bool:
        """Box `a` lies inside box `b` (a variable either leaves out spans its whole range)."""
        for name in a.keys() | b.keys():
            (lo_a, hi_a), (lo_b, hi_b) = self._range(a, name), self._range(b, name)
            if lo_a < lo_b or hi_a > hi_b:
                return False
        return True

    def _holds(self, box: Mapping[str, tuple], sol: NLPSolution) -> bool:
        """`sol` lies in `box`."""
        return all(lo <= self.problem.value(sol.z, name) <= hi for name, (lo, hi) in box.items())


def _stationary_at(problem: SizingProblem, node, result: IntegerOptimum, sol: NLPSolution,
                   choice: Mapping[str, int], weights: Mapping[str, float], eps) -> NLPSolution | None:
    """A relaxation's solution whose integers lie within INTEGRAL of `choice`, put on them
    exactly, where it then meets the first-order conditions of the choice's own problem
    (``SizingProblem.stationary``, as a lexicographic polish is checked): the solve at the
    choice would return it, a point as near its active set as Ipopt's. In a later stage that
    solve is Ipopt's, whose start is such a degenerate point that Newton's multipliers there
    come out of the wrong sign; the check is what takes it. Counted as a solve; a feasible
    point of the search (``_Nodes.found``)."""
    z = sol.z.copy()
    for k, v in choice.items():
        z[problem.index(k)] = problem.scaled(k, v)
    found = problem.stationary(weights, replace(sol, z=z), fixed=dict(choice), eps=eps)
    if found is None:
        return None
    node.found(found)
    return result.record(found)


def _in_region(problem: SizingProblem, sol: NLPSolution, region: tuple) -> bool:
    """The drum radius of `sol` lies in the interval `region` (lo, hi) of R."""
    return region[0] <= problem.value(sol.z, "R") <= region[1]


def _on_choice(problem: SizingProblem, sol: NLPSolution, choice: Mapping[str, int]) -> bool:
    """Every integer variable of `sol` exactly at its value in `choice` (each on a bound of its
    box, as after branching): the relaxation's KKT point is then the choice's own, the same
    rows and the same stationarity in the continuous variables, and its solve would return it."""
    return all(sol.z[problem.index(k)] == problem.scaled(k, v) for k, v in choice.items())


def _roots(problem: SizingProblem, node, result: IntegerOptimum, starts, box: dict, search: str | None = None):
    """Every root of a search (``root_starts``: each on `box` and its interval of R), each kept
    under its key, then the last resort where none succeeded or an interval's root failed
    without proving it empty. Returns the roots that succeeded, in order, each with its
    interval ({} for the whole range), and the failure that says most (None if none failed):
    a failure that proves nothing outweighs a finding of infeasibility.

    search (a continuous search's first stage, ``_search_key``): each root kept carries its
    RootBound, and a root carried from a front's previous point whose bound holds here and is
    no lower than the best root solved (``_bounded_above``) is not solved where nothing but its
    own value would come of it: a root on the whole range (an anchor's), or an interval's root
    inside its interval or held on an edge whose fall, on the whole range, goes on past the next
    interval
    (``_falls_past``, on the roots solved here and those carried). It is kept as it was, its
    bound holding at the next point too; the third value returned maps each interval so
    carried to its root. An interval's root whose fall would be solved is solved, however high
    its bound: its fall can land in a basin that was not there before, between the edge and
    the optimum (R near 0.21 m on the 10-point front with m and n fixed, 0.4 % lighter than
    the optimum's basin followed on from 0.17 m). Along the 50-point front with m and n fixed
    the intervals above the optimum's, held on their lower edges, are so carried. Where such a
    root lay inside its interval when it was solved, whether its basin has since come onto an
    edge (whose fall would then be solved) is not known: it is carried as long as its bound
    holds (none of the 129 carried along the 10- and 50-point fixed fronts would be held now).
    A root whose start lies in the basin of the search's start takes the start's root where
    that lies inside its interval (``_followed``)."""
    solved, failure, unproven = [], None, False
    bounded, best, deferred, first = search is not None, math.inf, {}, None
    eps = node.kw.get("eps")

    def root(k, start, region, key):
        nonlocal best, failure, unproven, first
        retried = result.retried
        sol = ((_followed(problem, first, start, region) if bounded else None)
               or node(start, thorough=k == 0 and not region, box={**box, **region} or None, root=True,
                       limit=bool(region)))
        _record_root(result, key, sol, (search, eps) if bounded else None)
        if sol.success:
            if k == 0 and key is False and not region and result.retried == retried:
                first = (start, sol)  # from the search's start itself, not from a start tried after it failed
            solved.append((k, sol, region))
            best = min(best, sol.f)
            return
        unproven |= bool(region) and sol.status != INFEASIBLE
        failure = failure if failure is not None and sol.status == INFEASIBLE else sol

    for k, (start, region, key) in enumerate(starts):
        if bounded and key is not False and _bounded_above(start, best, search, eps):
            deferred[k] = (start, region, key)
        else:
            root(k, start, region, key)
    carried = _carried(problem, result, solved, deferred, root)
    solved = [(sol, region) for _, sol, region in sorted(solved, key=lambda entry: entry[0])]
    if r_regions(problem) and (not solved or unproven):  # an interval of R no tree covers
        sol = _last_resort(result, node, box)
        if sol.success:
            solved.append((sol, {}))
        elif failure is None or sol.status != INFEASIBLE:
            failure = sol
    return solved, failure, carried


def _followed(problem: SizingProblem, first, start: NLPSolution | None, region: dict) -> NLPSolution | None:
    """The solution of the search's first root (`first`: its start, a front's previous point,
    and its solution, on the whole range of R) as the root from `start` on `region`, where
    `start` lies in the same basin as that point (the same drum radius and mass, the same
    integers) and the solution inside `region` (on none of its edges that are not the study's
    own bounds): a minimum of the root's problem too (what the region adds is inactive there),
    where the root's own solve follows the same basin from the same place. Else None."""
    if first is None or start is None:
        return None
    origin, sol = first
    if not _same_place(problem, start, origin, ("R", "mass")):
        return None
    if region and (not _in_region(problem, sol, region["R"]) or _edge_held(problem, sol, region["R"])):
        return None
    return sol


def _carried(problem: SizingProblem, result: IntegerOptimum, solved: list, deferred: dict, root) -> dict:
    """Of the roots `deferred` by ``_roots`` (k -> (start, region, key): carried from the
    previous point, bounded above the best), those kept as they were (returned: interval ->
    root), and the others solved (`root(k, start, region, key)`, into `solved`: (k, solution,
    region)): an interval's root held on an edge whose fall would not go on past the next
    interval, by the roots solved and those carried (each solved changes what the others see:
    until none is left to solve)."""
    regions = r_regions(problem)
    while True:
        at = {**_roots_by_region((sol, region) for _, sol, region in solved),
              **_roots_by_region((start, region) for start, region, _ in deferred.values())}
        late = [k for k, (start, region, _) in deferred.items()
                if region and _edge_held(problem, start, region["R"])
                and not _falls_past(problem, at, regions, regions.index(region["R"]))]
        if not late:
            break
        for k in late:
            root(k, *deferred.pop(k))
    for start, _, key in deferred.values():
        result.roots[key] = start
    return _roots_by_region((start, region) for start, region, _ in deferred.values())


def _last_resort(result: IntegerOptimum, node, box: dict) -> NLPSolution:
    """The root on the whole range of R from the cold start, thorough (a failure retried from
    the problem's other starts), where R has regions and no start of ``root_starts``
    succeeded, or an interval's root failed without proving it empty (its tree covers that
    interval); if no root succeeds, its verdict ends the search."""
    sol = node(None, thorough=True, box=box or None, root=True)
    _record_root(result, None, sol)
    return sol


def _beyond_edges(problem: SizingProblem, node, solved, box: dict) -> list[tuple[NLPSolution, dict]]:
    """Roots on the whole range of R from each interval's root held on an edge it shares with
    the next interval (``_edge_held``): the relaxation falls on beyond that edge, to a minimum
    in the next interval or further on. Not where the next interval's own root is held on its
    far edge the same way (the fall goes on past it, as that root's own does), nor where the
    next interval has no root. Each is its own tree's root where it lands in a basin no other
    root did (``_same_basin``), and is not kept: it is solved from its interval's root at
    every point.

    Two basins share an interval of R (R near 0.17 and 0.21 m in the first of the reference
    study's four): the interval's root lies in one, and the interval above falls towards the
    other, where its root is held on their shared edge. Its tree is bounded at that edge's
    value, above the optimum, and pruned, though its leaves, freed of the edge, would fall to
    the optimum: the exact 50-point front's point 23 weighed 27,564.62 kg (R 0.171 m) where the
    brute force finds 27,507.35 kg (R 0.213 m) once Newton no longer stepped along rounding
    errors (kkt_kernels.newton_setup) and the interval's root stopped landing in the other
    basin by chance. The falls also reach the point for which a root carried on from the start
    had been added (the 34-point front's point 16): with the slivers on the interior point too
    (SizingProblem.solve), that root changed no point of the 105 reference fronts, and cost the
    exact 50-point front 6 % (README, "Benchmarks"); it is gone."""
    regions, at = r_regions(problem), _roots_by_region(solved)
    found = []
    for k, region in enumerate(regions):
        sol = at.get(region)
        side = _edge_held(problem, sol, region) if sol is not None else 0
        if not side or _next_root(at, regions, k, side) is None or _falls_past(problem, at, regions, k):
            continue
        fall = node(_held(problem, sol, region), box=box or None, root=True)
        if fall.success:
            found.append((fall, {}))
    return found


def _roots_by_region(solved) -> dict[tuple, NLPSolution]:
    """The roots of `solved` (``_roots``) solved on an interval of R, by their interval."""
    return {region["R"]: sol for sol, region in solved if region}


def _falls_past(problem: SizingProblem, at: Mapping[tuple, NLPSolution], regions: list[tuple], k: int) -> bool:
    """The root of interval `k` of R (`at`: the roots by interval of `regions`) is held on an
    edge it shares with the next interval (``_edge_held``), whose own root is held on its far
    edge the same way: a fall on the whole range of R from the first root goes on past the
    next interval, as that root's own fall does, and is not solved. A heuristic (the
    relaxation could hold a minimum inside the next interval that its root's solve did not
    land in): the 36 reference fronts with m and n fixed are the same with it as without, to
    the bit, and 130 fronts of m and n fixed in 45 members of the random family to 4e-13 in
    mass (README, "Benchmarks"); it saves 78 of the 50-point fixed front's 130 falls."""
    side = _edge_held(problem, at[regions[k]], regions[k]) if regions[k] in at else 0
    after = _next_root(at, regions, k, side) if side else None
    return after is not None and _edge_held(problem, after, regions[k + side]) == side


def _next_root(at: Mapping[tuple, NLPSolution], regions: Sequence[tuple], k: int, side: int) -> NLPSolution | None:
    """The root (`at`: by interval) of the interval next to interval `k` on `side` (-1, 1), where
    there is such an interval and it has a root (the last interval's upper edge can round an ulp
    below the study's bound of R: a root on that bound reads as held on it, with no interval past)."""
    return at.get(regions[k + side]) if 0 <= k + side < len(regions) else None


def _held(problem: SizingProblem, sol: NLPSolution, region: tuple) -> NLPSolution:
    """`sol` as a start that its interval `region` of R held (NLPSolution.held): a solve on a wider
    range from it follows the edge out (ActiveSetNewton.follow)."""
    return replace(sol, held=(problem.index("R"), problem.scaled("R", region[0]), problem.scaled("R", region[1])))


def _edge_held(problem: SizingProblem, sol: NLPSolution, region: tuple) -> int:
    """-1 or 1 where `sol` is held on the lower or upper edge of its interval `region` of R that
    is not the study's own bound of R, else 0."""
    R = problem.value(sol.z, "R")
    var = problem.study.variables["R"]
    if R <= region[0] * (1 + EDGE) and region[0] > var.lower:
        return -1
    if R >= region[1] * (1 - EDGE) and region[1] < var.upper:
        return 1
    return 0


def _off_region_edge(solve, problem: SizingProblem, sol: NLPSolution, region: tuple, **kw) -> NLPSolution:
    """A solution found with R held in its interval `region` (lo, hi), solved again on the whole
    range of R from its point (`solve(start, **kw)`): a point held by the interval's edge, which
    is not a bound of the study, moves on to the study's optimum; kept where that is no worse.
    A point with R inside the interval (its bounds inactive), or on an edge that is the study's
    own bound, is already a KKT point on the whole range, and is kept as it is.

    Newton follows the edge as it widens to the whole range (``ActiveSetNewton.follow``: R stays
    on it while its multiplier keeps its sign, and leaves it at the local minimum beyond); where
    that does not verify, the compiled interior point and then Ipopt solve from the point
    (SizingProblem.solve; Ipopt with its multipliers only where it is warm-started: a sliver's
    solve, or with Newton off; without the edge's). Newton at once on
    the whole range takes R's bound as still active and holds R on the study's own bound, and
    goes from there to another basin (R 0.239 -> 0.171 m at a point of the front with m and n
    fixed, 27,641 kg kept against the optimum's 27,521 kg at R 0.216 m, which the re-solve now
    finds). Each root of a continuous search held on an edge is solved so; from its point alone
    on the whole range, Newton left 159 Ipopt solves to the 50-point reference front with m, n
    fixed, following the edge 33 (as many as without these re-solves)."""
    if not _edge_held(problem, sol, region):
        return sol
    whole = solve(_held(problem, sol, region), **kw)
    return whole if whole.success and whole.f <= sol.f + _tie(sol.f) else sol


def _exceeds_earlier(problem, result, earlier, start, elastic, **box) -> tuple[bool, NLPSolution | None]:
    """Whether the box holds no point within an earlier stage's limit (that stage's objective,
    minimised on it under that stage's bounds, stays above the limit, or is infeasible), and
    that minimum's solution (None where it failed): where the checks of the box's children start."""
    name, eps, limit = earlier
    check = solve_node(problem, result, start, weights={name: 1.0}, eps=eps, elastic=elastic, **box)
    if check.success:
        return check.f > limit + _tie(limit), check
    return check.status == INFEASIBLE, None


def _bounded_above(start: NLPSolution | None, best: float, search: str, eps) -> bool:
    """`start`, a root carried from a front's previous point, bounds this search (``RootBound.holds``:
    its key `search`, its epsilons `eps`) at no less than `best` (within the tie): solved here,
    it lands no lower."""
    bound = start.bound if start is not None else None
    return bound is not None and bound.holds(search, eps) and bound.value >= best - _tie(best)


def _record_root(result: IntegerOptimum, key, sol: NLPSolution, bounded: tuple | None = None) -> None:
    """Keep a root under its key (a region of R, None for the cold start on the whole range, an
    AnchorRoot; False: not kept): its solution, where the next stage of a lexicographic search
    starts it (and the next point of a front each region and anchor), or that its region is
    empty (its relaxation infeasible: so is any later, tighter stage's). bounded: (search key,
    epsilons) of a search whose roots carry their RootBound."""
    if key is False:
        return
    if sol.success:
        if bounded is not None:
            search, eps = bounded
            sol = replace(sol, bound=RootBound(search, tuple(sorted((eps or {}).items())), float(sol.f)))
        result.roots[key] = sol
    elif sol.status == INFEASIBLE and isinstance(key, tuple):
        result.empty_regions.add(key)


def _same_basin(problem: SizingProblem, a: NLPSolution, b: NLPSolution) -> bool:
    """Two root solutions of one relaxation start the same tree: the same value, the same drum
    radius and the same relaxed integers (what a tree branches on and is bounded by). They may
    differ where the objective is flat (T_act above what the drive needs, X1): along the exact
    reference front 17 pairs of roots differed only there, and their trees were searched twice
    (127 -> 93 nodes; the front unchanged, its T_act to 3e-11)."""
    if not abs(a.f - b.f) <= _tie(a.f):  # a value that is not a number matches none
        return False
    return _same_place(problem, a, b)


def _same_place(problem: SizingProblem, a: NLPSolution, b: NLPSolution, names: Sequence[str] = ("R",)) -> bool:
    """Two solutions have the same values of `names` and of the integers (relaxed), to
    np.allclose's tolerance."""
    columns = [problem.index(k) for k in (*names, *integer_names(problem)) if k in problem.var_names]
    x, y = a.z[columns], b.z[columns]
    return bool(np.all(np.abs(x - y) <= 1e-7 + 1e-5 * np.abs(y)))  # np.allclose's test, at a tenth of its cost


def _tie(best: float) -> float:
    """Objective values closer than this are the same optimum (Ipopt's tolerance)."""
    return 1e-8 * max(1.0, abs(best)) if math.isfinite(best) else 0.0
