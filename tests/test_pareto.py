"""Pareto fronts: non-dominated integer points, each equal to brute force at its epsilon,
failures recorded, checkpoints that survive kill -9."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from trenchopt.pareto import compute_front, objective_value
from trenchopt.sizing.problem import built
from trenchopt.sizing.solve import solve_lexicographic

from sizing_studies import REFERENCE, reference, reference_front


@pytest.fixture(scope="module")
def production_front():
    study = reference().with_limits(vdot_required=0.01245)
    return study, compute_front(study, ("mass", "-vdot"), 8, progress=False, refine=0)


def test_front_points_are_integer_kkt_points_and_non_dominated(production_front):
    study, front = production_front
    assert len(front.results) == 2 + 8 and all(r.success for r in front.results)
    opt = [front.results[i] for i in front.optimal]
    assert len(opt) >= 6
    for r in opt:
        assert r.design["m"] == int(r.design["m"]) and r.design["n"] == int(r.design["n"])
        assert all(c.rel_margin >= -1e-6 for c in r.constraints)
    pts = sorted((objective_value(r, "mass"), objective_value(r, "-vdot")) for r in opt)
    for (m1, v1), (m2, v2) in zip(pts, pts[1:]):  # more mass buys more production, strictly
        assert m2 > m1 and v2 < v1
    frame = front.to_frame()
    assert {"status", "mass", "vdot", "active", "binding", "pareto_optimal", "knee"} <= set(frame.columns)
    assert frame["knee"].sum() == 1 and frame.loc[front.knee, "pareto_optimal"]


@pytest.mark.parametrize("k", [3, 6])
def test_front_point_equals_brute_force_at_its_epsilon(production_front, k):
    study, front = production_front
    i = 2 + k
    brute, _ = solve_lexicographic(study, ("mass", "-vdot"), method="enumerate", eps=front.eps[i])
    assert objective_value(front.results[i], "mass") == pytest.approx(objective_value(brute, "mass"), rel=2e-6)


@pytest.mark.parametrize("points, i, reference_mass", [(50, 24, 27521.04), (10, 6, 27514.93)])
def test_a_front_point_is_no_heavier_than_brute_force_over_the_drum_radius(points, i, reference_mass):
    """The production front with m and n fixed (15 x 6, the benchmark's), at its 23rd of 50 points: its
    drum radius is where two basins meet (R 0.216 m; a local optimum at 0.239 m, the edge of an
    interval of R, weighs 27,641 kg against 27,521). At the 5th of 10 points (index 6: two
    anchors first), the root of the interval of R that holds the lighter basin (R 0.214 m) ends
    in the other (0.171 m: 27,627.78 kg, what the front gave before every interval's root held
    on an edge was solved on from it), and the next interval's root stops on its edge (0.239 m).
    The reference is independent of the search's starts: the least mass over a grid of drum
    radii, each R fixed (with m and n fixed too, one cold solve each, enumeration's), then
    refined by a bounded scalar search around the best; the front's point is feasible, so it can
    only be as light or lighter."""
    from scipy.optimize import minimize_scalar

    study = reference().with_limits(vdot_required=0.01245).fix("m", 15).fix("n", 6)
    front = compute_front(study, ("mass", "-vdot"), points, progress=False, refine=0)
    eps = front.eps[i]

    def least_mass(R: float) -> float:
        r, _ = solve_lexicographic(study.fix("R", float(R)), ("mass", "-vdot"), method="enumerate", eps=eps)
        return objective_value(r, "mass") if r.success else np.inf

    grid = np.geomspace(study.variables["R"].lower, study.variables["R"].upper, 41)
    values = [least_mass(R) for R in grid]
    k = int(np.argmin(values))
    best = minimize_scalar(least_mass, bounds=(grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]),
                           method="bounded", options={"xatol": 1e-7})
    assert best.fun == pytest.approx(reference_mass, rel=1e-5)  # the reference finds the lighter basin
    assert objective_value(front.results[i], "mass") <= best.fun * (1 + 1e-7)


def test_the_grid_ends_are_the_anchors_restated_and_equal_their_sub_problems_searched(production_front):
    """The grid's ends bound the production by each anchor's own value: their optimum is the
    anchor's, restated with one solve (its multipliers those of mass, this front's first
    objective); the sub-problem searched from nothing agrees: mass, production and each row's
    multiplier."""
    study, front = production_front
    for i in (2, len(front.results) - 1):
        point = front.results[i]
        assert point.solver["solves"] == 1 and "the optimum of anchor" in point.notes[0]
        searched, _ = solve_lexicographic(study, ("mass", "-vdot"), eps=front.eps[i], polish=("T_act",),
                                          problem=built(study, ("mass", "-vdot", "T_act")))
        for k in ("mass", "-vdot"):
            assert objective_value(point, k) == pytest.approx(objective_value(searched, k), rel=1e-7)
        assert point.objective == searched.objective == ("mass", "-vdot")
        mine = {c.name: c.multiplier for c in point.constraints}
        theirs = {c.name: c.multiplier for c in searched.constraints}
        assert mine.keys() == theirs.keys()
        for name in mine:
            assert mine[name] == pytest.approx(theirs[name], rel=1e-4, abs=1e-6 * max(theirs.values())), name


def test_hypervolume_is_stated_with_its_reference_and_normalisation(production_front):
    _, front = production_front
    s = front.summary()
    assert s["hypervolume_reference"] == [1.1, 1.1]
    assert set(s["normalisation"]["ideal"]) == {"mass", "-vdot"}
    assert 0.0 < s["hypervolume"] < 1.1**2


def test_failed_points_are_recorded_rows():
    study = reference().with_limits(vdot_required=0.01245)
    front = compute_front(study, ("mass", "-vdot", "T_act"), 9, progress=False, refine=0)
    frame = front.to_frame()
    assert len(frame) == 3 + 9
    failed = frame[~frame["success"]]
    assert len(failed) >= 1 and set(failed["status"]) <= {"infeasible", "solver_failure"}
    assert failed.filter(like="eps[").notna().all(axis=None)


def test_checkpoint_resume_after_a_partial_last_line(tmp_path, production_front):
    study, full = production_front
    path = tmp_path / "front.jsonl"
    compute_front(study, ("mass", "-vdot"), 8, checkpoint=path, progress=False, refine=0)
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:5]) + "\n" + lines[5][: len(lines[5]) // 2])  # killed mid-write
    resumed = compute_front(study, ("mass", "-vdot"), 8, checkpoint=path, resume=True, progress=False, refine=0)
    assert resumed.resumed == 4
    assert [objective_value(r, "mass") for r in resumed.results] == pytest.approx(
        [objective_value(r, "mass") for r in full.results], rel=1e-6)
    with pytest.raises(Exception, match="another study or front"):
        compute_front(study, ("mass", "T_act"), 8, checkpoint=path, resume=True, progress=False)


def test_cli_pareto_survives_kill_9_and_resumes(tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "trenchopt.cli", "pareto", str(REFERENCE), "--out", str(out), "--points", "12",
           "--format", "md"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    checkpoint = out / "front_mass_vs_vdot" / "checkpoint.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline:
        if checkpoint.exists() and len(checkpoint.read_text().splitlines()) >= 5:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = len(checkpoint.read_text().splitlines()) - 1
    rerun = subprocess.run(cmd + ["--resume"], capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    summary = json.loads((out / "front_mass_vs_vdot" / "pareto.json").read_text())["summary"]
    assert summary["resumed"] >= done_before - 1 >= 3  # at most the point in flight is lost
    assert summary["points"] == 2 + 12 + summary["refined"]  # anchors, the grid, its refinement
    assert rerun.stderr.strip() == ""  # no progress bar when stderr is not a terminal


def test_unfinished_checkpoint_is_not_overwritten_without_resume_or_restart(tmp_path):
    from trenchopt.errors import InputError

    study = reference().with_limits(vdot_required=0.01245)
    path = tmp_path / "front.jsonl"
    compute_front(study, ("mass", "-vdot"), 4, checkpoint=path, progress=False, refine=0)
    lines = path.read_text().splitlines()
    assert json.loads(lines[-1]) == {"complete": True}
    again = compute_front(study, ("mass", "-vdot"), 4, checkpoint=path, progress=False, refine=0)
    assert again.resumed == len(again.results) == 6  # finished, same front: read back, not recomputed
    assert path.read_text().splitlines() == lines
    path.write_text("\n".join(path.read_text().splitlines()[:3]) + "\n")  # interrupted after two points
    with pytest.raises(InputError, match="unfinished sweep"):
        compute_front(study, ("mass", "-vdot"), 4, checkpoint=path, progress=False, refine=0)
    fresh = compute_front(study, ("mass", "-vdot"), 4, checkpoint=path, restart=True, progress=False, refine=0)
    assert fresh.resumed == 0 and len(fresh.results) == 6


# ---------------------------------------------------------------- fronts that show the true shape

@pytest.fixture(scope="module")
def refined_front():
    study = reference().with_limits(vdot_required=0.01245)
    return study, compute_front(study, ("mass", "-vdot"), 8, progress=False, refine=12)


def test_refinement_closes_the_gaps_the_grid_left(refined_front):
    """An 8-point grid leaves the bend before the largest production (sizing.md: the power limit)
    as one straight segment; refinement halves every gap wider than the resolution."""
    from trenchopt.indicators import Normalisation
    from trenchopt.pareto import REFINE_RESOLUTION

    _, front = refined_front
    refined = [i for i, k in enumerate(front.kinds) if k == "refine"]
    assert refined
    rows = front.optimal
    F = np.array([[objective_value(front.results[i], o) for o in front.objectives] for i in rows])
    Z = Normalisation.of(F)(F)
    Z = Z[np.argsort(F[:, 1])]
    widest = float(np.max(np.linalg.norm(np.diff(Z, axis=0), axis=1)))
    assert widest <= REFINE_RESOLUTION or len(refined) == 12
    # the refinement points lie on the front: brute force at their own epsilon
    study = refined_front[0]
    for i in refined[-2:]:
        brute, _ = solve_lexicographic(study, ("mass", "-vdot"), method="enumerate", eps=front.eps[i])
        assert objective_value(front.results[i], "mass") == pytest.approx(objective_value(brute, "mass"), rel=2e-6)


def test_points_are_listed_along_the_front(refined_front):
    _, front = refined_front
    vdot = [-objective_value(r, "-vdot") for r, k in zip(front.results, front.kinds) if k != "anchor"]
    assert vdot == sorted(vdot)  # the walk from the least mass towards the largest production


def test_a_degenerate_front_reports_no_knee_and_says_why():
    """Mass against rated torque spans about 1 % of T_act (the README): no knee to recommend."""
    front = compute_front(reference(), ("mass", "T_act"), 6, progress=False, refine=0)
    assert front.knee is None and "T_act spans" in front.knee_note and "no knee" in str(front)


def test_equal_points_are_one_point(production_front):
    _, front = production_front
    F = [tuple(objective_value(front.results[i], o) for o in front.objectives) for i in front.optimal]
    for a, b in zip(F, F[1:]):
        assert not all(abs(x - y) <= 1e-7 * abs(x) for x, y in zip(a, b))


# ------------------------------------------------------------------------- every core, the same front

def test_a_front_on_two_worker_processes_is_the_serial_front(pools_started):
    """The sweep's segments on a 2-process pool: the segments and their starts do not depend on
    the workers, so every point equals the serial run's, to the last digit. One pool serves the
    sweep and every round of refinement (a pool each cost 1.1 to 1.7 s to start)."""
    study = reference_front(("mass", "-vdot"))
    serial = compute_front(study, ("mass", "-vdot"), 12, progress=False)
    pooled = compute_front(study, ("mass", "-vdot"), 12, progress=False, workers=2)
    assert [r.to_dict()["design"] for r in pooled.results] == [r.to_dict()["design"] for r in serial.results]
    assert pooled.kinds == serial.kinds and pooled.eps == serial.eps
    assert pooled.kinds.count("refine") >= 2 and len(pools_started) == 1


def test_each_chain_starts_from_the_nearest_point_solved_before_it_not_from_an_anchor(monkeypatch):
    """The skeleton: the first point of each chain of the sweep (SEGMENT points) is solved
    first, in order, from the nearest point solved before it -- the chain before's first
    point, where that is nearer than an anchor (whose solution the grid ends share) -- then
    the rest of each chain walks on from its first point, each point from the one before, its
    integers the first incumbent; a chain's last point has a root from the next chain's first
    point too (its neighbour, solved before it), and so has the last chain's first point, which
    starts from the grid's far end (the anchor restated), from the chain's first point before
    it; no other point has one (an anchor's root every point has)."""
    import trenchopt.pareto as pareto

    study = reference().with_limits(vdot_required=0.01245)
    calls, made = [], {}  # (eps, incumbent, start, neighbour) of each point solved; the point each solution is of
    solve_point, restate = pareto._solve_point, pareto.restated

    def spied_point(problem, shared, eps, incumbent, start, neighbour=None):
        r, sol = solve_point(problem, shared, eps, incumbent, start, neighbour)
        calls.append((eps, incumbent, start, neighbour))
        made[id(sol)] = eps
        return r, sol

    def spied_restated(*args, eps, **kw):  # a grid end: its anchor's own solution
        point = restate(*args, eps=eps, **kw)
        made[id(point[1])] = eps
        return point

    monkeypatch.setattr(pareto, "_solve_point", spied_point)
    monkeypatch.setattr(pareto, "restated", spied_restated)
    front = compute_front(study, ("mass", "-vdot"), 34, progress=False, refine=0)
    grid = [e["-vdot"] for e in front.eps[2:]]  # the 34 grid points, as walked
    assert len(grid) == 34 and pareto.SEGMENT == 8
    solved = [grid.index(eps["-vdot"]) for eps, _, _, _ in calls]
    started = [grid.index(made[id(start)]["-vdot"]) for _, _, start, _ in calls]  # where each began
    neighbours = {j: None if n is None else grid.index(made[id(n)]["-vdot"]) for j, (*_, n) in zip(solved, calls)}
    # chains 0..7, 8..15, 16..23, 24..31, 32..33; 0 and 33 are the anchors restated
    assert solved[:4] == [8, 16, 24, 32] and started[:4] == [0, 8, 16, 33]
    assert sorted(solved[4:]) == [j for j in range(1, 32) if j % 8]
    assert all(s == j - 1 for j, s in zip(solved[4:], started[4:]))  # the rest: each from the one before
    for j, (_, incumbent, _, _) in zip(solved[4:], calls[4:]):  # with its integers (chain 0's second too)
        assert incumbent == pareto._integers(study, front.results[2 + j - 1]) is not None
    assert neighbours == {j: {7: 8, 15: 16, 23: 24, 31: 32, 32: 24}.get(j) for j in solved}


@pytest.mark.slow
def test_a_chains_last_point_finds_the_basin_its_next_neighbour_holds(monkeypatch):
    """The 36-point exact production front: its point 17 (grid point 15, vdot >= 0.018586
    m^3/s) is the last of a chain walked in the small drums' basin (R 0.171 m), and its
    neighbour, the next chain's first point, solved before it, lies in the basin of R 0.21 m,
    in the same interval of R. The point equals the brute force (`method="enumerate"`:
    27,507.35 kg, R 0.2115 m, at this same epsilon, 3/7 of the grid: the 50-point front's point
    23, where test_pareto_resume enumerates it). The falls from the intervals' edges (integer.
    _beyond_edges) reach that basin here too; without them the neighbour's root alone does, and
    without both the point is 27,564.62 kg at R 0.171 m. (Over the 105 reference fronts, without
    the neighbours' roots and with the falls, 2 points are 0.50 % heavier: README, "Benchmarks".)"""
    import trenchopt.pareto as pareto
    from trenchopt.sizing import integer

    study = reference().with_limits(vdot_required=0.01245)
    front = compute_front(study, ("mass", "-vdot"), 36, progress=False, refine=0)
    assert front.eps[17]["-vdot"] == pytest.approx(-0.018586061707055276, rel=1e-12)
    assert objective_value(front.results[17], "mass") == pytest.approx(27507.35, rel=1e-6)
    monkeypatch.setattr(integer, "_beyond_edges", lambda *args: [])
    by_the_neighbour = compute_front(study, ("mass", "-vdot"), 36, progress=False, refine=0)
    assert objective_value(by_the_neighbour.results[17], "mass") == pytest.approx(27507.35, rel=1e-6)
    solve_point = pareto._solve_point  # (problem, shared, eps, incumbent, start, neighbour)
    monkeypatch.setattr(pareto, "_solve_point", lambda *args, neighbour=None: solve_point(*args[:5]))
    alone = compute_front(study, ("mass", "-vdot"), 36, progress=False, refine=0)
    assert objective_value(alone.results[17], "mass") == pytest.approx(27564.62, rel=1e-6)


@pytest.mark.slow
def test_an_intervals_root_held_on_its_edge_falls_on_to_the_basin_beyond(monkeypatch):
    """Two basins of the relaxation share the first interval of R (R near 0.17 and 0.21 m), and
    the second interval's root is held on their shared edge (R 0.239 m). The interval's root
    lies in the basin of 0.17 m; the fall from the edge (integer._beyond_edges) brings the other.
    The 34-point exact front's point 16 then equals the brute force at its epsilon
    (`method="enumerate"`, 27,501.05 kg), and the 50-point front's point 23 the 27,507.35 kg that
    test_pareto_resume enumerates; without the falls they were 27,513.50 and 27,564.62 kg (R
    0.171 m), the neighbours' roots in place."""
    from trenchopt.sizing import integer
    from trenchopt.sizing.solve import solve_lexicographic

    study = reference().with_limits(vdot_required=0.01245)
    front = compute_front(study, ("mass", "-vdot"), 34, progress=False, refine=0)
    brute, _ = solve_lexicographic(study, ("mass", "-vdot"), method="enumerate", eps=front.eps[16])
    assert brute.objective_values["mass"] == pytest.approx(27501.05, rel=1e-6)
    assert objective_value(front.results[16], "mass") == pytest.approx(brute.objective_values["mass"], rel=1e-6)
    fifty = compute_front(study, ("mass", "-vdot"), 50, progress=False, refine=0)
    assert objective_value(fifty.results[23], "mass") == pytest.approx(27507.35, rel=1e-6)
    monkeypatch.setattr(integer, "_beyond_edges", lambda *args: [])
    alone = compute_front(study, ("mass", "-vdot"), 34, progress=False, refine=0)
    assert objective_value(alone.results[16], "mass") == pytest.approx(27513.50, rel=1e-6)
    alone = compute_front(study, ("mass", "-vdot"), 50, progress=False, refine=0)
    assert objective_value(alone.results[23], "mass") == pytest.approx(27564.62, rel=1e-6)


@pytest.mark.slow
def test_a_front_on_a_dask_cluster_is_the_serial_front():
    from dask.distributed import Client, LocalCluster

    study = reference_front(("mass", "T_act"))
    serial = compute_front(study, ("mass", "T_act"), 10, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        clustered = compute_front(study, ("mass", "T_act"), 10, progress=False, scheduler=client)
    assert [r.to_dict()["design"] for r in clustered.results] == [r.to_dict()["design"] for r in serial.results]


# ------------------------------------------------------------------------- the fast path is exact

@pytest.mark.parametrize("objectives", [("mass", "-vdot"), ("mass", "T_act")])
def test_the_newton_path_front_is_the_ipopt_front(monkeypatch, objectives):
    """Warm re-solves by Newton on the active set (sizing/kkt.py) against Ipopt alone: both
    reference fronts, point by point, the same mass to 1e-6 relative (measured: 6.5e-7 at the
    ill-conditioned maximum-production anchor, about 1e-8 elsewhere)."""
    from trenchopt.sizing import problem as nlp
    from trenchopt.sizing.problem import NEWTON_STATUS, SizingProblem

    study = reference_front(objectives)
    fast = compute_front(study, objectives, 12, progress=False, refine=0)
    nlp.clear_built()
    monkeypatch.setattr(nlp, "SizingProblem", lambda *a, **k: SizingProblem(*a, newton=False, **k))
    slow = compute_front(study, objectives, 12, progress=False, refine=0)
    nlp.clear_built()
    assert len(fast.results) == len(slow.results) == 14  # two anchors, twelve grid points
    for a, b in zip(fast.eps, slow.eps):  # the grid between the anchors, which agree to 1e-6
        assert a.keys() == b.keys() and all(a[k] == pytest.approx(b[k], rel=1e-6) for k in a)
    newton = sum(r.solver["statuses"].get(NEWTON_STATUS, 0) for r in fast.results)
    assert newton >= len(fast.results) // 2  # the fast path did take most points
    assert not any(NEWTON_STATUS in r.solver["statuses"] for r in slow.results)
    for a, b, eps in zip(fast.results, slow.results, fast.eps):
        assert a.success and b.success
        # where the least mass is set by a floor (ballast, the carrier), several (m, n) tie: the
        # front is a set of objective values, each point within its epsilon
        assert all(a.objective_values[k] <= v + 1e-7 * abs(v) for k, v in eps.items())
        assert a.objective_values["mass"] == pytest.approx(b.objective_values["mass"], rel=1e-6)


# ------------------------------------------------ a continuous front's roots carried, not solved

def _fixed_front_study():
    return reference().with_limits(vdot_required=0.01245).fix("m", 15).fix("n", 6)


def test_a_root_bound_holds_for_the_same_search_on_a_feasible_set_inside_its_own():
    """integer.RootBound: a root's value bounds a later search of the same problem, parameters
    and objective whose epsilons are each at most the root's (a smaller feasible set), and no
    other: not another objective's, nor the problem with other parameters (a reliability-based
    sizing's shifted inputs, from one of its iterations to the next)."""
    from trenchopt.sizing.integer import RootBound, _search_key

    problem = built(_fixed_front_study(), ("mass", "-vdot", "T_act"))
    mass = _search_key(problem, {"mass": 1.0})
    bound = RootBound(mass, (("-vdot", -0.018),), 0.4)
    assert bound.holds(mass, {"-vdot": -0.018})
    assert bound.holds(mass, {"-vdot": -0.019})  # tighter
    assert bound.holds(mass, {"-vdot": -0.019, "T_act": 5e3})  # one bound more
    assert not bound.holds(mass, {"-vdot": -0.017})  # looser: more points
    assert not bound.holds(mass, None)
    assert not bound.holds(_search_key(problem, {"-vdot": 1.0}), {"-vdot": -0.019})  # another objective
    C_T = problem.p0[problem.param_names.index("C_T")]
    shifted = problem.with_parameters({"C_T": 1.01 * C_T})
    assert not bound.holds(_search_key(shifted, {"mass": 1.0}), {"-vdot": -0.019})  # other parameters
    assert _search_key(problem.with_parameters({"C_T": C_T}), {"mass": 1.0}) == mass
    assert RootBound(mass, (), 0.4).holds(mass, {"-vdot": -0.019})  # no epsilon: every feasible set inside


def test_a_continuous_fronts_roots_carried_or_followed_leave_every_point_as_solving_them_does(monkeypatch):
    """Along the 50-point front with m and n fixed, the roots carried from the point before
    under a bound above the best (integer._bounded_above) and those taken from the start's root
    in the same basin (integer._followed) are not solved: the front is the one where every
    root is solved, point for point to the bit (mass, R, T_act), with fewer solves (232 against
    411 when this was written)."""
    from trenchopt.sizing import integer

    study = _fixed_front_study()

    def points(front):
        return [(r.objective_values["mass"], r.design["R"], r.design["T_act"]) for r in front.results]

    def solves(front):
        return sum(r.solver["solves"] for r in front.results)

    fast = compute_front(study, ("mass", "-vdot"), 50, progress=False, refine=0)
    monkeypatch.setattr(integer, "_bounded_above", lambda *args: False)
    monkeypatch.setattr(integer, "_followed", lambda *args: None)
    every = compute_front(study, ("mass", "-vdot"), 50, progress=False, refine=0)
    assert all(r.success for r in fast.results)
    assert points(fast) == points(every)
    assert solves(fast) < 0.75 * solves(every)


def test_a_continuous_front_resumed_carries_the_same_roots_and_bounds(tmp_path):
    """The roots a point carries, with their bounds (the checkpoint records them), are read back
    as they were written: a front with m and n fixed, cut after k points and resumed, is the
    uninterrupted front to the bit."""
    study = _fixed_front_study()
    path = tmp_path / "front.jsonl"
    full = compute_front(study, ("mass", "-vdot"), 12, checkpoint=path, progress=False, refine=0)
    lines = path.read_text().splitlines()
    assert '"bound"' in lines[-2]
    for k in (3, 6, 9):
        path.write_text("\n".join(lines[: k + 1]) + "\n")
        resumed = compute_front(study, ("mass", "-vdot"), 12, checkpoint=path, resume=True, progress=False,
                                refine=0)
        assert [r.to_dict()["design"] for r in resumed.results] == [r.to_dict()["design"] for r in full.results]
        # the same roots skipped as in one go: a point solved again takes the same solves
        assert [r.solver["solves"] for r in resumed.results] == [r.solver["solves"] for r in full.results]


def test_a_checkpoints_root_bound_is_read_back_exactly_and_a_broken_one_refused():
    from trenchopt import pareto
    from trenchopt.sizing.integer import RootBound, r_regions

    study = _fixed_front_study()
    problem = built(study, ("mass", "-vdot", "T_act"))
    _, sol = solve_lexicographic(study, ("mass", "-vdot"), problem=problem, eps={"-vdot": -0.018}, polish=("T_act",))
    assert sol.roots and all(isinstance(root.bound, RootBound) for root in sol.roots.values())
    data = json.loads(json.dumps(pareto._solution_data(sol)))
    back = pareto._solution_from(data)
    assert {key: root.bound for key, root in back.roots.items()} == {key: root.bound for key, root in sol.roots.items()}
    assert set(back.roots) >= set(r_regions(problem))
    assert pareto._whole_solution(data)
    for broken in ({"value": None}, {"eps": [["-vdot"]]}, {"search": 3}, {"extra": 1}):
        bad = json.loads(json.dumps(data))
        bad["roots"][0]["bound"].update(broken)
        assert not pareto._whole_solution(bad)
    bad = json.loads(json.dumps(data))
    bad["roots"][0]["bound"] = {}
    assert not pareto._whole_solution(bad)
    bad = json.loads(json.dumps(data))
    bad["bound"] = data["roots"][0]["bound"]  # a point's own solution carries none
    assert not pareto._whole_solution(bad)
