#!/usr/bin/env python
"""Benchmark of trenchopt's Pareto front against pymoo's NSGA-II on the reference study.

Not a test: one run prints wall (and CPU) times and front-quality figures on this machine for

1. trenchopt's front of mass vs production, objectives ("mass", "-vdot"), on studies/kiost_utv.toml
   with vdot_required = 0.01245 m^3/s (the production front of sizing.md): compute_front with exact
   integers (branch-and-bound at every point), a grid of `--points` points (50, refine=0), on one
   core (workers=1); one warm-up run (imports, Ipopt's plugin), then `--repeat` (3) timed runs,
   each point's time recorded as it is solved (compute_front's on_point).
   And the continuous-only variant: the same front with m and n fixed (study.fix) at the integers
   of optimize() on that same study (`--fix-from reference`: of the reference study at its own
   vdot_required = 0.02 m^3/s instead). Informative: the default front (half the points as a
   grid, then adaptive refinement).
2. pymoo NSGA-II (`--pop` 100, `--gens` 200, `--seed` 1) on the same problem: the study's free
   variables and bounds (R, B, m, n, U, f, mass, T_act, X1); m and n integer: every individual is
   repaired by rounding its m and n columns to the nearest integer (a Repair on those two
   indices only, applied to the initial sampling and to every offspring after SBX(eta=15,
   prob=0.9) and PM(eta=20), pymoo's NSGA-II defaults) -- so every evaluated design is an integer
   design; the physics is trenchopt.model.evaluate on numpy arrays, the whole population at once
   (elementwise=False); constraints: every row of the study's enabled groups, g = violation /
   row_scale <= 0 (row_scale of SizingProblem); objectives mass and -vdot. Pymoo's
   feasibility-first constraint handling. One short warm-up run, then the median of `--repeat`
   timed runs at the same seed. The timed cases run in rounds (each front, then NSGA-II, then
   the next round): every ratio is the median over the rounds of the ratio within one round, so
   that a drift of the machine's speed (up to 2x within minutes on a shared machine) cancels.
3. for both: wall time, the number of non-dominated feasible points, the hypervolume computed
   the same way for both (objectives normalised by ONE ideal/nadir: those of trenchopt's
   front's non-dominated points; reference 1.1 in each; trenchopt.indicators.hypervolume), the
   share of NSGA-II's final non-dominated feasible points that a trenchopt front point WEAKLY
   dominates (f_t <= f_N + tol in every normalised objective, tol = 1e-6) -- and the NSGA-II
   points that STRICTLY dominate a trenchopt point (f_N <= f_t + tol in all, f_N < f_t - tol in
   one), which would mean a local optimum in trenchopt's sub-problems; the speed ratio
   t_NSGA-II / t_trenchopt; and each method's hypervolume against wall time (NSGA-II's after each
   generation, trenchopt's after each point), plotted (`--out`/hv_vs_time.png), with the time
   trenchopt's front takes to reach NSGA-II's final hypervolume. Targets (issue 11, ratios in
   one run): exact-integer front >= 5x faster than NSGA-II on one core; m and n fixed >= 15x;
   NSGA-II's final hypervolume reached >= 10x sooner than NSGA-II reaches it.
   Untimed cross-check (--no-check skips it): trenchopt's exact sub-problem at each NSGA-II
   point's own production (least mass at vdot >= vdot_N), which says how far NSGA-II's points
   are from the true front between trenchopt's discrete points too.

    .venv/bin/python studies/bench_pareto.py           # default, < 3 min
    .venv/bin/python studies/bench_pareto.py --quick   # smoke run: 25 points, 40 generations, 1 repeat
"""
from __future__ import annotations

import argparse
import functools
import math
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from trenchopt.execution import default_workers
from trenchopt.indicators import Normalisation, hypervolume, non_dominated
from trenchopt.pareto import compute_front, objective_value
from trenchopt.sizing.problem import SizingProblem, built
from trenchopt.sizing.solve import optimize, solve_lexicographic
from trenchopt.study import Study

sys.path.insert(0, str(Path(__file__).resolve().parent))  # benchkit.py, beside this script
from benchkit import Machine, NumpySizing, Timing, fmt, footer, start_line  # noqa: E402

STUDY = Path(__file__).resolve().with_name("kiost_utv.toml")
OBJECTIVES = ("mass", "-vdot")
VDOT_FLOOR = 0.01245  # m^3/s: the paper's rate, the floor of the production front
REFERENCE = 1.1  # hypervolume reference point, normalised, in each objective
TOL = 1e-6  # dominance tolerance, normalised objectives
GAP_TOL = 1e-6  # relative mass: an NSGA-II point lighter than trenchopt's exact sub-problem by more
# issue 11's targets: ratios measured in the same run (machines differ by 3x in absolute speed)
TARGET_EXACT = 5.0  # NSGA-II's time / trenchopt's 50-point exact-integer front, one core
TARGET_FIXED = 15.0  # NSGA-II's time / trenchopt's 50-point front with m and n fixed
TARGET_REACH = 10.0  # NSGA-II's time / trenchopt's time to reach NSGA-II's final hypervolume

fmt_s = functools.partial(fmt, ms_digits=1, micro=False)  # 12.3 ms, 1.234 s


# -- pymoo: the numpy problem (benchkit.NumpySizing), population at once -------------------------
def pymoo_problem(np_problem: NumpySizing):
    from pymoo.core.problem import Problem

    class Sizing(Problem):
        def __init__(self):
            super().__init__(n_var=len(np_problem.names), n_obj=len(OBJECTIVES),
                             n_ieq_constr=len(np_problem.rows), xl=np_problem.lower, xu=np_problem.upper,
                             elementwise=False)

        def _evaluate(self, X, out, *args, **kwargs):
            out["F"], out["G"] = np_problem.evaluate(X)

    return Sizing()


def integer_repair(columns: np.ndarray):
    from pymoo.core.repair import Repair

    class RoundIntegers(Repair):
        """pymoo's RoundingRepair, on the integer columns only (m, n); bounds are integers."""

        def _do(self, problem, X, **kwargs):
            X = np.array(X, dtype=float)
            X[:, columns] = np.clip(np.round(X[:, columns]), problem.xl[columns], problem.xu[columns])
            return X

    return RoundIntegers()


def run_nsga2(problem, repair, pop: int, gens: int, seed: int, trace: list | None = None):
    """NSGA-II; `trace` gets (seconds since the start, population F, G) after each generation
    (copies only: the hypervolume is computed afterwards, off the clock)."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.callback import Callback
    from pymoo.optimize import minimize

    class Trace(Callback):
        def __init__(self):
            super().__init__()
            self.t0 = time.perf_counter()

        def notify(self, algorithm):
            if trace is not None:
                trace.append((time.perf_counter() - self.t0, algorithm.pop.get("F").copy(),
                              algorithm.pop.get("G").copy()))

    algorithm = NSGA2(pop_size=pop, repair=repair)  # SBX(eta=15, prob=0.9), PM(eta=20): defaults
    return minimize(problem, algorithm, ("n_gen", gens), seed=seed, verbose=False, callback=Trace())


def timed_front(study, points: int, trace: list | None = None, **options):
    """compute_front on one core (workers=1, unless given), a 50-point grid (refine=0: the
    targets' front); `trace` gets (seconds since the start, point index) as each point is solved."""
    t0 = time.perf_counter()

    def clock(i, r):
        if trace is not None:
            trace.append((time.perf_counter() - t0, i))

    return compute_front(study, OBJECTIVES, points, progress=False, refine=options.pop("refine", 0),
                         workers=options.pop("workers", 1), on_point=clock, **options)


def coarse_to_fine(n: int) -> list[int]:
    """The sweep points 0 .. n-1 by bisection: both ends, the middle, the quarters, ... (each
    solved from the nearest point solved before it: the same front, point for point, whose
    hypervolume grows fastest)."""
    order, level = [0, n - 1], 1
    while len(order) < n:
        level *= 2
        for k in range(1, level, 2):
            i = round(k * (n - 1) / level)
            if i not in order:
                order.append(i)
        if level > 2 * n:
            order += [i for i in range(n) if i not in order]
    return order


def hv_trace_trenchopt(front, trace, norm) -> list[tuple[float, float]]:
    """(time, hypervolume of the points solved so far), on the common normalisation. With
    refine=0 and no order, a point's index is its place in the front (anchors, then the grid)."""
    F_all = np.array([[objective_value(r, k) for k in OBJECTIVES] if r.success else [np.inf, np.inf]
                      for r in front.results])
    out, done = [], []
    for t, i in trace:
        done.append(i)
        F = F_all[done]
        F = F[np.all(np.isfinite(F), axis=1)]
        out.append((t, hv(F[non_dominated(F)], norm) if len(F) else 0.0))
    return out


def hv_trace_nsga2(trace, norm) -> list[tuple[float, float]]:
    out = []
    for t, F, G in trace:
        feasible = np.all(G <= 0.0, axis=1)
        Ff = F[feasible]
        out.append((t, hv(Ff[non_dominated(Ff)], norm) if len(Ff) else 0.0))
    return out


def time_to_reach(curve, level: float) -> float:
    for t, v in curve:
        if v >= level - 1e-12:
            return t
    return math.inf


def plot_traces(path: Path, curves, level: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    for label, curve in curves:
        t, v = zip(*curve)
        ax.step(t, v, where="post", label=label)
    ax.axhline(level, color="0.5", lw=0.8, ls="--", label="NSGA-II's final hypervolume")
    ax.set_xscale("log")
    ax.set_xlabel("wall time [s] (log scale)")
    ax.set_ylabel("hypervolume (common normalisation, reference 1.1)")
    ax.set_title("Front quality against time, reference study (mass against production)")
    ax.legend(loc="lower right", fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=200)
    plt.close(fig)


def final_front(res, np_problem: NumpySizing):
    """The final population's feasible, non-dominated points: (X, F), duplicates kept once."""
    X = res.pop.get("X").astype(float)
    F, G = np_problem.evaluate(X)  # re-evaluated: the same numbers pymoo saw
    feasible = np.all(G <= 0.0, axis=1)
    X, F = X[feasible], F[feasible]
    if len(F) == 0:
        return X, F, int(feasible.sum())
    keep = non_dominated(F)
    X, F = X[keep], F[keep]
    _, first = np.unique(np.round(F, 10), axis=0, return_index=True)
    first = np.sort(first)
    return X[first], F[first], int(feasible.sum())


# -- trenchopt's fronts ----------------------------------------------------------------------
def front_arrays(front):
    rows = front.optimal
    F = np.array([[objective_value(front.results[i], k) for k in OBJECTIVES] for i in rows])
    return rows, F


def hv(F: np.ndarray, norm: Normalisation) -> float:
    if len(F) == 0:
        return 0.0
    return hypervolume(norm(F), np.full(F.shape[1], REFERENCE))


def dominance(Ft: np.ndarray, Fn: np.ndarray, norm: Normalisation):
    """weak[j]: some trenchopt point weakly dominates NSGA-II point j; strict[j]: the trenchopt
    points NSGA-II point j strictly dominates (normalised objectives, tolerance TOL)."""
    Zt, Zn = norm(Ft), norm(Fn)
    weak = np.array([bool(np.any(np.all(Zt <= z + TOL, axis=1))) for z in Zn], dtype=bool)
    strict = [np.flatnonzero(np.all(z <= Zt + TOL, axis=1) & np.any(z < Zt - TOL, axis=1)) for z in Zn]
    return weak, strict


def design_text(names, x) -> str:
    parts = []
    for k, v in zip(names, x):
        if k in ("m", "n"):
            parts.append(f"{k}={int(round(v))}")
        elif k == "f":
            parts.append(f"f={v * 60:.2f}rpm")
        elif k in ("mass", "T_act"):
            parts.append(f"{k}={v:.1f}")
        else:
            parts.append(f"{k}={v:.5g}")
    return " ".join(parts)


def exact_check(study: Study, Fn: np.ndarray):
    """trenchopt's least mass at vdot >= vdot_N for each NSGA-II point (one exact-integer
    lexicographic sub-problem each, warm-started in order of production): (masses, designs, ok)."""
    ties = tuple(o for o in study.objective if o not in OBJECTIVES)
    problem = SizingProblem(study, OBJECTIVES + ties)
    order = np.argsort(Fn[:, 1])[::-1]  # lowest production first
    masses = np.full(len(Fn), math.nan)
    designs: list = [None] * len(Fn)
    start, incumbent = None, None
    for j in order:
        r, sol = solve_lexicographic(study, OBJECTIVES, problem=problem, eps={"-vdot": float(Fn[j, 1])},
                                     polish=ties, start=start, incumbent=incumbent, diagnose_failure=False)
        if r.success:
            masses[j] = objective_value(r, "mass")
            designs[j] = r.design
            start = sol or start
            incumbent = {k: int(round(r.design[k])) for k in ("m", "n") if k in study.variables}
    return masses, designs


def integers_of(front) -> str:
    pairs = sorted({(int(round(front.results[i].design["m"])), int(round(front.results[i].design["n"])))
                    for i in front.optimal if "m" in front.results[i].design})
    return ", ".join(f"{m}x{n}" for m, n in pairs) if pairs else "fixed"


# -- the benchmark ---------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smoke run: 25 points, 40 generations, 1 repeat")
    ap.add_argument("--points", type=int, default=None, help="front points (default 50; quick 25)")
    ap.add_argument("--pop", type=int, default=100, help="NSGA-II population (default 100)")
    ap.add_argument("--gens", type=int, default=None, help="NSGA-II generations (default 200; quick 40)")
    ap.add_argument("--seed", type=int, default=1, help="NSGA-II seed (default 1)")
    ap.add_argument("--repeat", type=int, default=None, help="timed repeats after the warm-up (default 3; quick 1)")
    ap.add_argument("--fix-from", choices=("front", "reference"), default="front",
                    help="integers of the continuous variant: optimize() of the front's study "
                         "(vdot >= 0.01245, default) or of the reference study (vdot >= 0.02)")
    ap.add_argument("--no-check", action="store_true",
                    help="skip the exact sub-problem at each NSGA-II point's production")
    ap.add_argument("--study", type=Path, default=STUDY)
    ap.add_argument("--out", type=Path, default=Path("out/bench"), help="where the hypervolume plot goes")
    args = ap.parse_args(argv)
    points = args.points or (25 if args.quick else 50)
    gens = args.gens or (40 if args.quick else 200)
    repeat = max(1, args.repeat or (1 if args.quick else 3))

    t_start = time.perf_counter()
    machine0 = Machine.now()
    print(start_line("bench_pareto", args.study, machine0))
    base = Study.from_toml(args.study)
    study = base.with_limits(vdot_required=VDOT_FLOOR)
    problems: list[str] = []

    # every timed case once per round, the rounds one after the other: a ratio is taken within
    # a round (this machine's speed drifts by up to 2x within minutes) and its median reported
    ref = optimize(study if args.fix_from == "front" else base)
    m_ref, n_ref = int(round(ref.design["m"])), int(round(ref.design["n"]))
    cont_study = study.fix("m", m_ref).fix("n", n_ref)
    npp = NumpySizing(SizingProblem(study), OBJECTIVES)
    pproblem = pymoo_problem(npp)
    repair = integer_repair(np.flatnonzero(npp.integer))
    timed_front(study, points)  # warm-ups: imports, Ipopt's plugin, pymoo's imports
    timed_front(cont_study, points)
    cores = min(2, default_workers())  # informative: the same fronts on the machine's cores (two at most)
    if cores > 1:
        timed_front(study, points, workers=cores)  # the pool's server, which imports the model once
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run_nsga2(pproblem, repair, args.pop, 3, args.seed)
    t_front, t_coarse, t_cont, t_ga = Timing(), Timing(), Timing(), Timing()
    t_front2, t_cont2 = Timing(), Timing()
    traces2: list[list] = []
    fronts2, conts2 = [], []
    traces: list[list] = []
    coarse_traces: list[list] = []
    ga_traces: list[list] = []
    fronts, coarse, conts, results = [], [], [], []
    for _ in range(repeat):
        traces.append([])
        fronts.append(t_front.run(timed_front, study, points, traces[-1]))
        coarse_traces.append([])
        coarse.append(t_coarse.run(timed_front, study, points, coarse_traces[-1], order=coarse_to_fine(points)))
        conts.append(t_cont.run(timed_front, cont_study, points))
        if cores > 1:
            traces2.append([])
            fronts2.append(t_front2.run(timed_front, study, points, traces2[-1], workers=cores))
            conts2.append(t_cont2.run(timed_front, cont_study, points, workers=cores))
        ga_traces.append([])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            results.append(t_ga.run(run_nsga2, pproblem, repair, args.pop, gens, args.seed, ga_traces[-1]))
    front, cont = fronts[-1], conts[-1]
    hvs = [f.hypervolume for f in fronts]
    if max(hvs) - min(hvs) > 1e-9:
        problems.append(f"trenchopt's front is not repeatable: hypervolume {min(hvs):.6f} .. {max(hvs):.6f}")
    failed = len(front.results) - len(front.solved)
    if failed:
        problems.append(f"trenchopt's front: {failed} of {len(front.results)} points failed")
    rows_t, Ft = front_arrays(front)
    norm = front.normalisation  # THE common normalisation of every hypervolume below
    # informative: the front as a study computes it by default (the grid, then adaptive refinement)
    t_adapt = Timing()
    adaptive = t_adapt.run(timed_front, study, points // 2, refine=points - points // 2)
    _, Fc = front_arrays(cont)

    # -- the numpy problem agrees with trenchopt's at trenchopt's own points --------------------
    Xt = np.array([[front.results[i].design[k] for k in npp.names] for i in rows_t])
    Ft_np, Gt_np = npp.evaluate(Xt)
    d_obj = float(np.max(np.abs(norm(Ft_np) - norm(Ft))))
    g_max = float(np.max(Gt_np))
    if d_obj > 1e-8 or g_max > 1e-6:
        problems.append(f"numpy problem vs trenchopt at trenchopt's points: objectives differ by {d_obj:.1e} "
                        f"(normalised), largest scaled row {g_max:.1e}")
    res = results[-1]
    t_eval = Timing()
    Xpop = res.pop.get("X").astype(float)
    for _ in range(20):
        t_eval.run(npp.evaluate, Xpop)
    Xn, Fn, n_feasible = final_front(res, npp)
    n_evals = res.algorithm.evaluator.n_eval
    if len(Fn) == 0:
        problems.append("NSGA-II found no feasible point")

    # -- 3. indicators ---------------------------------------------------------------------------
    hv_t, hv_n, hv_c = hv(Ft, norm), hv(Fn, norm), hv(Fc, norm)
    # time to quality: each method's hypervolume against wall time, on the same normalisation;
    # the medians over the repeats of the time trenchopt's front takes to reach NSGA-II's final
    # hypervolume, and of NSGA-II's own time
    curves_t = [hv_trace_trenchopt(f, tr, norm) for f, tr in zip(fronts, traces)]
    curves_c = [hv_trace_trenchopt(f, tr, norm) for f, tr in zip(coarse, coarse_traces)]
    curves_n = [hv_trace_nsga2(tr, norm) for tr in ga_traces]
    reach_walk = float(np.median([time_to_reach(c, hv_n) for c in curves_t]))
    reaches = [time_to_reach(c, hv_n) for c in curves_c]
    reach = float(np.median(reaches))
    ratio_reach = float(np.median([g / r if r > 0 else math.inf for g, r in zip(t_ga.wall, reaches)]))
    same = max(abs(a.objective_values["mass"] - b.objective_values["mass"]) / b.objective_values["mass"]
               for a, b in zip(coarse[-1].results, front.results))
    if same > 1e-6:
        problems.append(f"the coarse-to-fine front differs from the walked one by {same:.1e} in mass")
    plot_traces(args.out / "hv_vs_time.png", [("trenchopt, exact integers, along the front", curves_t[-1]),
                                               ("trenchopt, exact integers, coarse to fine", curves_c[-1]),
                                               ("pymoo NSGA-II", curves_n[-1])], hv_n)
    weak, strict = dominance(Ft, Fn, norm) if len(Fn) else (np.zeros(0, bool), [])
    beats = [j for j, s in enumerate(strict) if len(s)]
    ratio, ratio_cpu = t_ga.ratio(t_front), t_ga.ratio(t_front, cpu=True)
    ratio_c, ratio_c_cpu = t_ga.ratio(t_cont), t_ga.ratio(t_cont, cpu=True)
    # NSGA-II's reach: inside trenchopt's range of production?
    vdot_t = -Ft[:, 1]
    outside = int(np.sum(-Fn[:, 1] > vdot_t.max() * (1 + 1e-9))) if len(Fn) else 0
    if outside:
        problems.append(f"{outside} NSGA-II points produce more than trenchopt's max-production anchor "
                        f"({vdot_t.max():.6g} m^3/s): the anchor is not the global maximum")

    check = None
    if not args.no_check and len(Fn):
        t_chk = Timing()
        masses, designs = t_chk.run(exact_check, study, Fn)
        gap = (Fn[:, 0] - masses) / masses
        check = (masses, designs, gap, t_chk.median)

    # -- the table -------------------------------------------------------------------------------
    machine1 = Machine.now()
    print(f"problem: {len(npp.names)} variables ({', '.join(npp.names)}; m, n integer), {len(npp.rows)} rows "
          f"({len(base.constraints)} groups), objectives {OBJECTIVES}, vdot_required = {VDOT_FLOOR} m^3/s")
    print(f"common normalisation (trenchopt's exact front, its {len(Ft)} non-dominated points): "
          f"ideal mass = {norm.ideal[0]:.3f} kg, -vdot = {norm.ideal[1]:.6g} m^3/s; nadir mass = "
          f"{norm.nadir[0]:.3f} kg, -vdot = {norm.nadir[1]:.6g} m^3/s; z = (f - ideal)/(nadir - ideal), "
          f"hypervolume reference ({REFERENCE}, {REFERENCE}) -> at most {REFERENCE ** 2:.2f}")
    print(f"continuous variant: m = {m_ref}, n = {n_ref} (optimize() of the "
          f"{'front' if args.fix_from == 'front' else 'reference'} study, vdot >= "
          f"{VDOT_FLOOR if args.fix_from == 'front' else base.limits['vdot_required']} m^3/s)")
    print(f"NSGA-II: pop {args.pop}, {gens} generations, seed {args.seed}, {n_evals} evaluations; m, n rounded "
          f"by a Repair on their columns after sampling, SBX(15, 0.9) and PM(20); final population "
          f"{len(Xpop)}, feasible {n_feasible}; numpy evaluation of the population "
          f"{fmt_s(t_eval.median)} (so {fmt_s(t_eval.median * n_evals / len(Xpop))} of model time in the run)")
    print(f"numpy problem at trenchopt's points: objectives agree to {d_obj:.1e} (normalised), "
          f"largest scaled row {g_max:+.1e}")
    print(f"the NLP's functions compiled (sizing/compiled.py): "
          f"{'yes' if built(study, OBJECTIVES + tuple(o for o in study.objective if o not in OBJECTIVES)).compiled else 'no, the interpreter'}"
          f"{' (TRENCHOPT_COMPILE=0)' if os.environ.get('TRENCHOPT_COMPILE') == '0' else ''}")
    for label, fr in (("exact", front), ("m, n fixed", cont)):
        st = [r.solver for r in fr.results]
        print(f"trenchopt {label}: {len(fr.results)} points, {sum(x.get('solves', 0) for x in st)} Ipopt solves, "
              f"{sum(x.get('nodes', 0) for x in st)} nodes, {sum(x.get('iterations', 0) for x in st)} iterations; "
              f"Ipopt time of the integer searches {fmt_s(sum(x.get('ipopt_time', 0.0) for x in st))}, "
              f"problem build {fmt_s(st[0].get('build_time', math.nan))} (once); front wall {fmt_s(fr.wall_time)}")
    print()

    name_w = 34
    head = (f"{'':<{name_w}} {'wall med':>9} {'CPU med':>9} {'spread':>15} {'ND feas':>7} {'HV':>8}  "
            f"{'integers on the front'}")
    print(head)
    print("-" * max(len(head), 100))
    print(f"{'trenchopt, exact integers':<{name_w}} {fmt_s(t_front.median):>9} {fmt_s(t_front.cpu_median):>9} "
          f"{t_front.spread():>15} {len(Ft):>7} {hv_t:>8.5f}  {integers_of(front)}")
    print(f"{'trenchopt, m, n fixed (continuous)':<{name_w}} {fmt_s(t_cont.median):>9} {fmt_s(t_cont.cpu_median):>9} "
          f"{t_cont.spread():>15} {len(Fc):>7} {hv_c:>8.5f}  {m_ref}x{n_ref}")
    if len(Fn):
        pairs = sorted({(int(round(x[npp.names.index('m')])), int(round(x[npp.names.index('n')]))) for x in Xn})
        ga_ints = ", ".join(f"{m}x{n}" for m, n in pairs)
    else:
        ga_ints = "-"
    print(f"{'pymoo NSGA-II':<{name_w}} {fmt_s(t_ga.median):>9} {fmt_s(t_ga.cpu_median):>9} "
          f"{t_ga.spread():>15} {len(Fn):>7} {hv_n:>8.5f}  {ga_ints}")
    print()
    print(f"points on each front: trenchopt {len(front.results)} solved points ({len(front.solved)} ok) -> "
          f"{len(Ft)} non-dominated; production {vdot_t.min():.6g} .. {vdot_t.max():.6g} m^3/s, "
          f"mass {Ft[:, 0].min():.1f} .. {Ft[:, 0].max():.1f} kg")
    if len(Fn):
        print(f"                      NSGA-II {len(Fn)} non-dominated feasible; production "
              f"{-Fn[:, 1].max():.6g} .. {-Fn[:, 1].min():.6g} m^3/s, mass {Fn[:, 0].min():.1f} .. "
              f"{Fn[:, 0].max():.1f} kg")
    share = float(np.mean(weak)) if len(weak) else math.nan
    print(f"NSGA-II's non-dominated feasible points WEAKLY dominated by a trenchopt front point "
          f"(f_t <= f_N + {TOL:g} in every normalised objective): {int(weak.sum())} of {len(weak)} = {share:.1%}")
    print(f"NSGA-II points that STRICTLY dominate a trenchopt front point (f_N <= f_t + {TOL:g} in all, "
          f"< f_t - {TOL:g} in one): {len(beats)}")
    for j in beats:
        print(f"  NSGA-II mass {Fn[j, 0]:.3f} kg, vdot {-Fn[j, 1]:.6g} m^3/s: {design_text(npp.names, Xn[j])}")
        for i in strict[j]:
            r = front.results[rows_t[i]]
            print(f"    dominates trenchopt point {rows_t[i]}: mass {Ft[i, 0]:.3f} kg, vdot {-Ft[i, 1]:.6g} m^3/s: "
                  f"{design_text(npp.names, [r.design[k] for k in npp.names])}")
    if check is not None:
        masses, designs, gap, t_chk = check
        ok = np.isfinite(gap)
        lighter = np.flatnonzero(ok & (gap < -GAP_TOL))
        print(f"exact check ({fmt_s(t_chk)}, untimed in the table): trenchopt's least mass at each NSGA-II point's "
              f"own production (vdot >= vdot_N): NSGA-II's excess mass median {np.median(gap[ok]):.2e}, "
              f"max {np.max(gap[ok]):.2e}, min {np.min(gap[ok]):.2e} (relative); "
              f"{int((~ok).sum())} sub-problems failed; "
              f"{len(lighter)} NSGA-II points lighter than trenchopt's exact sub-problem by > {GAP_TOL:g}")
        for j in lighter:
            print(f"  NSGA-II mass {Fn[j, 0]:.3f} kg at vdot {-Fn[j, 1]:.6g}: {design_text(npp.names, Xn[j])}")
            print(f"    trenchopt {masses[j]:.3f} kg: {design_text(npp.names, [designs[j][k] for k in npp.names])}")
        if len(lighter):
            problems.append(f"{len(lighter)} NSGA-II points beat trenchopt's exact sub-problem at their production "
                            "(local optima in trenchopt's sub-problems)")
        if (~ok).any():
            problems.append(f"{int((~ok).sum())} exact sub-problems at NSGA-II's productions failed")
    if beats:
        problems.append(f"{len(beats)} NSGA-II points strictly dominate trenchopt front points")
    print()

    quick = f" ({points} points)" if points != 50 else ""
    hv_ok = hv_t >= hv_n - 1e-12
    verdict = lambda ok: "pass" if ok else "FAIL"  # noqa: E731
    targets = [  # (target, value on wall, value on CPU, pass on wall, pass on CPU)
        (f"exact-integer front{quick}, one core: t_NSGA-II / t_trenchopt >= {TARGET_EXACT:g}", f"{ratio:.2f}x",
         f"{ratio_cpu:.2f}x", ratio >= TARGET_EXACT, ratio_cpu >= TARGET_EXACT),
        (f"front with m, n fixed{quick}: t_NSGA-II / t_trenchopt >= {TARGET_FIXED:g}", f"{ratio_c:.2f}x",
         f"{ratio_c_cpu:.2f}x", ratio_c >= TARGET_FIXED, ratio_c_cpu >= TARGET_FIXED),
        (f"to NSGA-II's final HV (coarse to fine): t_NSGA-II / t_trenchopt(HV) >= {TARGET_REACH:g}",
         f"{ratio_reach:.2f}x ({fmt_s(reach)})", "", ratio_reach >= TARGET_REACH, ratio_reach >= TARGET_REACH),
        ("hypervolume trenchopt >= NSGA-II", f"{hv_t:.5f} vs {hv_n:.5f}", "", hv_ok, hv_ok),
    ]
    w = max(len(t[0]) for t in targets)
    print(f"{'target':<{w}}  {'wall':>20}  {'CPU':>9}  {'wall':4}  {'CPU':4}")
    print("-" * (w + 45))
    for name, v_wall, v_cpu, ok_wall, ok_cpu in targets:
        print(f"{name:<{w}}  {v_wall:>20}  {v_cpu:>9}  {verdict(ok_wall):4}  {verdict(ok_cpu):4}")
    print("each ratio: the median over the rounds of the ratio within a round; pass/fail on wall time (the "
          "target), and for reference on CPU time")
    print(f"(time to NSGA-II's final hypervolume: coarse to fine {fmt_s(reach)} (whole front "
          f"{fmt_s(t_coarse.median)}, the walked front's points to 1e-6 in mass: largest difference "
          f"{same:.1e}); walking along the front {fmt_s(reach_walk)})")
    if cores > 1:
        reaches2 = [time_to_reach(hv_trace_trenchopt(f, tr, norm), hv_n) for f, tr in zip(fronts2, traces2)]
        print(f"(informative, the same fronts on {cores} worker processes, one pool each, its server started "
              f"once per process: exact {fmt_s(t_front2.median)}, {t_ga.ratio(t_front2):.2f}x NSGA-II; "
              f"m, n fixed {fmt_s(t_cont2.median)}, {t_ga.ratio(t_cont2):.2f}x; walking along the exact front to "
              f"NSGA-II's final hypervolume {fmt_s(float(np.median(reaches2)))}, "
              f"{float(np.median([g / r for g, r in zip(t_ga.wall, reaches2)])):.2f}x)")
        for label, one, many in (("exact", front, fronts2[-1]), ("m, n fixed", cont, conts2[-1])):
            if [r.design for r in one.results] != [r.design for r in many.results]:
                problems.append(f"the {label} front on {cores} workers is not the one-core front")
    print(f"(informative: the default front, {points // 2} grid points then up to {points - points // 2} "
          f"adaptive ones: {len(adaptive.results)} points, {fmt_s(t_adapt.median)}, hypervolume "
          f"{hv(front_arrays(adaptive)[1], norm):.5f}; the curves: {args.out / 'hv_vs_time.png'})")
    print()
    footer(machine0, machine1, t_start, problems, detail=f"repeats {repeat} after one warm-up")
    return 0


if __name__ == "__main__":
    sys.exit(main())
