#!/usr/bin/env python
"""Benchmark of the sizing solver on the reference study (studies/kiost_utv.toml).

Not a test: it prints medians (and inter-quartile ranges) of wall time on this machine for

1. a warm continuous solve: the NLP at the optimum's integer choice (m, n), re-solved hot-started
   from the previous solution after C_T changes by 1e-3 (alternating up and back);
2. a cold solve including the build: SizingProblem(study) + one solve from the default start;
3. the exact integer optimum, optimize(study) (branch-and-bound, both lexicographic stages),
   with the study's NLP built (optimize keeps it: sizing.problem.built) and from nothing (the
   NLP built in the call), each against a cold solve timed just before it (the built NLP's, or
   with its build: a ratio within the pair, as this machine's speed drifts), and once
   method="enumerate" (brute force) for the ratio and a cross-check;
4. scipy's SLSQP with finite-difference gradients on the same continuous problem (same variables,
   bounds, scaling and scaled rows g_i = violation/row_scale <= 0, evaluated on numpy floats by
   trenchopt.model.evaluate), minimising mass at the same fixed m, n, from Ipopt's cold start and
   from Ipopt's optimum perturbed; side by side with Ipopt from the same starts.

CPU time (time.process_time) is shown next to wall time: on a loaded machine the wall medians
are inflated and the CPU medians are the steadier figure. Pass/fail is judged on wall time.

    .venv/bin/python studies/bench_sizing.py            # default repeats, < 60 s
    .venv/bin/python studies/bench_sizing.py --quick    # a few repeats
    .venv/bin/python studies/bench_sizing.py --repeat 60
"""
from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import minimize


from trenchopt.sizing.problem import NLPSolution, SizingProblem, clear_built
from trenchopt.sizing.solve import optimize
from trenchopt.study import Study

sys.path.insert(0, str(Path(__file__).resolve().parent))  # benchkit.py, beside this script
from benchkit import Machine, NumpySizing, Timing, clock, fmt, footer, since, start_line  # noqa: E402

STUDY = Path(__file__).resolve().with_name("kiost_utv.toml")
MASS = {"mass": 1.0}
DC_T = 1e-3  # relative parameter change between warm solves
PERTURB = 1e-3  # warm start for the side by side: optimum + PERTURB*(ub - lb)*(+-1)
AGREE_RTOL = 1e-6  # optima closer than this agree (the lexicographic tolerance of solve.py)
TARGET_WARM = 3.0  # issue 11: a warm re-solve's time / its NLP callbacks' own time
TARGET_OPT = 6.0  # issue 11: optimize(study) / one cold solve


def rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def median_int(values) -> str:
    return f"{np.median(values):g}" if len(values) else "-"


# -- SLSQP (finite differences) on the numpy problem -------------------------------------------
def slsqp(npp: NumpySizing, z0: np.ndarray, ftol: float, maxiter: int):
    npp.n_model = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # e.g. values outside bounds in the FD steps
        res = minimize(npp.objective, npp.reduce(z0), method="SLSQP", bounds=npp.bounds,
                       constraints=[{"type": "ineq", "fun": npp.ineq}],
                       options={"ftol": ftol, "maxiter": maxiter})
    return res, npp.n_model


def start_at(problem: SizingProblem, z: np.ndarray, like: NLPSolution | None = None) -> NLPSolution:
    """A start for problem.solve at decision vector z, with `like`'s multipliers (or none)."""
    z = np.asarray(z[: problem.n_vars], dtype=float)
    ng = problem.n_rows + problem.n_ties + len(problem.objectives)
    lam_g = like.lam_g if like is not None else np.zeros(ng)
    lam_x = like.lam_x[: problem.n_vars] if like is not None else np.zeros(z.size)
    return NLPSolution(z=z, lam_g=lam_g, lam_x=lam_x, f=math.nan, status="start", success=True,
                       iterations=0, wall_time=0.0)


# -- the benchmark ---------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=30,
                    help="base repeat count N (default 30): warm solves 5N, cold builds N, "
                         "SLSQP and cold Ipopt max(3, N//3), Ipopt from the perturbed start N, optimize() max(3, N//5)")
    ap.add_argument("--quick", action="store_true", help="a few repeats (N = 5)")
    ap.add_argument("--no-enumerate", action="store_true", help="skip the brute-force optimize(method='enumerate')")
    ap.add_argument("--ftol", type=float, default=1e-10, help="SLSQP ftol (default 1e-10, Ipopt's tol)")
    ap.add_argument("--maxiter", type=int, default=500, help="SLSQP maxiter")
    ap.add_argument("--study", type=Path, default=STUDY, help="study file (default: the reference study)")
    args = ap.parse_args(argv)
    N = 5 if args.quick else max(1, args.repeat)
    n_warm, n_cold, n_slsqp, n_opt = 5 * N, N, max(3, N // 3), max(3, N // 5)

    t_start = time.perf_counter()
    machine0 = Machine.now()
    print(start_line("bench_sizing", args.study, machine0))
    print(f"repeats: warm {n_warm}, cold {n_cold}, SLSQP {n_slsqp}, optimize {n_opt}, enumerate "
          f"{0 if args.no_enumerate else 1}")
    study = Study.from_toml(args.study)
    problems: list[str] = []
    cases: list[Timing] = []
    ratios: list[tuple[str, str]] = []
    targets: list[tuple[str, float, bool]] = []  # issue 11's rows: (target, ratio, met)

    # the reference optimum (untimed for the table: its first call also loads Ipopt's plugin)
    t = clock()
    ref = optimize(study)
    first_call = since(t)[0]
    fixed = {k: int(round(ref.design[k])) for k in ("m", "n") if k in study.variables}
    print(f"reference optimum (first call, {fmt(first_call)}): {fixed}, "
          f"mass={ref.objective_values['mass']:.6f} kg, T_act={ref.objective_values['T_act']:.6f} N*m")

    # -- 1. warm continuous solve ------------------------------------------------------------
    problem = SizingProblem(study)
    base = problem.solve(MASS, fixed=fixed)
    if not base.success:
        problems.append(f"the solve at m, n = {fixed} failed: {base.status}")
    i_CT = problem.param_names.index("C_T")
    params = [problem.p0.copy(), problem.p0.copy()]
    params[1][i_CT] *= 1.0 + DC_T

    def warm_solves(problem: SizingProblem, label: str) -> tuple[Timing, np.ndarray]:
        """n_warm re-solves alternating C_T, each from the one before: the timing, and each
        re-solve's own time against the time its NLP functions take in it (Ipopt's t_wall_nlp_*
        counters; Newton's evaluations of f, g, J and H)."""
        state = problem.solve(MASS, fixed=fixed)
        for k in range(4):  # untimed: creates the warm-start solver, settles the alternation
            state = problem.solve(MASS, fixed=fixed, params=params[(k + 1) % 2], start=state)
        warm = Timing(label)
        warm_ipopt, warm_iters, warm_fail, warm_model, warm_methods = [], [], 0, [], []
        for k in range(n_warm):
            t = clock()
            sol = problem.solve(MASS, fixed=fixed, params=params[k % 2], start=state)
            warm.add(*since(t))
            warm_ipopt.append(sol.wall_time)
            warm_model.append(sol.callback_time)
            warm_methods.append(sol.method)
            warm_iters.append(sol.iterations)
            warm_fail += not sol.success
            state = sol if sol.success else state
        warm.note = (f"solve call {fmt(float(np.median(warm_ipopt)))}, of which the model "
                     f"{fmt(float(np.median(warm_model)))}; methods "
                     f"{', '.join(f'{k} {warm_methods.count(k)}' for k in dict.fromkeys(warm_methods))}; "
                     f"iterations median {median_int(warm_iters)}")
        if warm_fail:
            problems.append(f"{label}: {warm_fail} of {n_warm} failed")
        return warm, np.array(warm_ipopt) / np.maximum(np.array(warm_model), 1e-12)

    # issue 11, row 1: the re-solve against its NLP callbacks, the model interpreted (optimize's NLP)
    warm, overhead = warm_solves(problem, "1 warm continuous solve (hot start, C_T +-1e-3)")
    targets.append((f"warm re-solve / its NLP callbacks' time <= {TARGET_WARM:g}x",
                    float(np.median(overhead)), float(np.median(overhead)) <= TARGET_WARM))
    cases.append(warm)
    # informative: the same with the model compiled (a front's and a batch's NLP: sizing/compiled.py)
    fast = SizingProblem(study)
    if fast.compile():
        warm_fast, overhead_fast = warm_solves(fast, "  the same, the model compiled")
        warm_fast.note += f"; against its (compiled) callbacks {float(np.median(overhead_fast)):.1f}x"
        cases.append(warm_fast)

    # informative: the same re-solve started from the previous primal point only (no multipliers,
    # Ipopt's cold options), and a plain cold solve on the built problem
    primal = Timing("  warm, primal start only (no multipliers)")
    primal_iters = []
    state2 = base
    for k in range(n_warm // 2 or 1):
        t = clock()
        sol = problem.solve(MASS, fixed=fixed, params=params[(k + 1) % 2], start=state2, hot=False)
        primal.add(*since(t))
        primal_iters.append(sol.iterations)
        state2 = sol if sol.success else state2
    primal.note = f"iterations median {median_int(primal_iters)}"
    cases.append(primal)
    solve_only = Timing("  cold solve only (problem built)")
    cold_iters = []
    for _ in range(n_cold):
        t = clock()
        sol = problem.solve(MASS, fixed=fixed)
        solve_only.add(*since(t))
        cold_iters.append(sol.iterations)
    solve_only.note = f"iterations {median_int(cold_iters)}"
    cases.append(solve_only)

    # -- 2. cold solve including the build -----------------------------------------------------
    cold = Timing("2 cold: SizingProblem(study) + one solve")
    builds, cold_mass = [], []
    for _ in range(n_cold):
        t = clock()
        prob = SizingProblem(study)
        sol = prob.solve(MASS, fixed=fixed)
        cold.add(*since(t))
        builds.append(prob.build_time)
        cold_mass.append(prob.design(sol.z)["mass"])
        if not sol.success:
            problems.append(f"a cold solve failed: {sol.status}")
    cold.note = f"of which build {fmt(float(np.median(builds)))}"
    if max(cold_mass) - min(cold_mass) > 1e-6 * cold_mass[0]:
        problems.append(f"cold solves disagree: mass {min(cold_mass)} .. {max(cold_mass)}")
    cases.append(cold)

    # -- 3. the exact integer optimum -------------------------------------------------------------
    # optimize(study) builds the study's NLP once per process (sizing.problem.built): timed with
    # the NLP built, as the cold solve it is compared with, and from nothing (the cache emptied
    # before each call: a study's first optimum in a process), against the cold solve with its build
    bb = Timing("3 optimize(study), branch_and_bound (NLP built)")
    first = Timing("  optimize(study), the study's first call (NLP built in it)")
    bb_stats = []
    # each optimize paired with a cold solve timed just before it (the ratio is taken within
    # the pair: this machine's speed drifts by up to 2x within minutes), on the built NLP and
    # from nothing
    paired_cold, paired_build = Timing(), Timing()
    for _ in range(n_opt):
        paired_cold.run(problem.solve, MASS, fixed=fixed)
        t = clock()
        res = optimize(study)
        bb.add(*since(t))
        bb_stats.append(res.solver)
        if rel(res.objective_values["mass"], ref.objective_values["mass"]) > AGREE_RTOL:
            problems.append(f"optimize() not repeatable: mass {res.objective_values['mass']}")
        paired_build.run(lambda: SizingProblem(study).solve(MASS, fixed=fixed))
        clear_built()
        t = clock()
        res = optimize(study)
        first.add(*since(t))
        if rel(res.objective_values["mass"], ref.objective_values["mass"]) > AGREE_RTOL:
            problems.append(f"optimize() with a new NLP differs: mass {res.objective_values['mass']}")
    s = bb_stats[-1]
    bb.note = (f"{s['solves']} solves, {s['nodes']} nodes, {s['iterations']} it; Ipopt "
               f"{fmt(float(np.median([x['ipopt_time'] for x in bb_stats])))}")
    first.note = f"the NLP's build {fmt(float(np.median([x['build_time'] for x in bb_stats])))}"
    cases += [bb, first]
    # issue 11, row 2: the exact integer optimum (both stages) against one cold solve, both of
    # the built NLP; and both from nothing (the build included on both sides), for information
    targets.append((f"optimize() / one cold solve <= {TARGET_OPT:g}x", bb.ratio(paired_cold),
                    bb.ratio(paired_cold) <= TARGET_OPT))
    ratios.append(("optimize() first call / cold solve with its build (wall)", f"{first.ratio(paired_build):.1f}"))
    if not args.no_enumerate:
        en = Timing("  optimize(study, method='enumerate'), once")
        t = clock()
        res_en = optimize(study, method="enumerate")
        en.add(*since(t))
        s = res_en.solver
        en.note = f"{s['solves']} solves, {s['iterations']} it; Ipopt {fmt(s['ipopt_time'])}"
        cases.append(en)
        ratios.append(("enumerate / branch_and_bound (wall)", f"{en.median / bb.median:.1f}"))
        same_int = all(int(round(res_en.design[k])) == fixed[k] for k in fixed)
        d_mass = rel(res_en.objective_values["mass"], ref.objective_values["mass"])
        d_T = rel(res_en.objective_values["T_act"], ref.objective_values["T_act"])
        agree = same_int and d_mass <= AGREE_RTOL and d_T <= AGREE_RTOL
        print(f"enumerate vs branch_and_bound: m, n {'same' if same_int else 'DIFFERENT'}; "
              f"mass {res_en.objective_values['mass']:.6f} (rel diff {d_mass:.1e}), "
              f"T_act {res_en.objective_values['T_act']:.6f} (rel diff {d_T:.1e}): "
              f"{'agree' if agree else 'DISAGREE'}")
        if not agree:
            problems.append("enumerate and branch_and_bound disagree on the optimum")

    # -- 4. SLSQP (finite differences) against Ipopt on the same continuous problem -------------
    npp = NumpySizing(problem, fixed=fixed)
    z_opt = base.z[: problem.n_vars]
    v_np = np.array([float(r.value(npp.namespace_z(z_opt))) for r in problem.rows])
    v_ca, _ = problem.row_table(base.z)
    d_rows = float(np.max(np.abs(v_np - v_ca) / problem.row_scale))
    if d_rows > 1e-9:
        problems.append(f"numpy rows differ from CasADi's at the optimum by {d_rows:.1e} (scaled)")
    t = clock()
    n_eval = 50
    for _ in range(n_eval):
        npp.g(z_opt)
    t_model = since(t)[0] / n_eval
    ipopt_mass = npp.mass(base.z)
    ipopt_row, ipopt_bound = npp.violations(base.z)
    print(f"SLSQP problem: {len(npp.free)} free variables "
          f"({', '.join(problem.var_names[i] for i in npp.free)}), {problem.n_rows} rows; "
          f"numpy model + rows {fmt(t_model)} per evaluation; numpy vs CasADi rows {d_rows:.1e}")

    rng = np.random.default_rng(0)
    nv = len(npp.names)  # the study's variables; the NLP's exit angles follow them
    signs = rng.choice([-1.0, 1.0], size=nv)
    z_warm = z_opt.copy()  # the exit angles stay at the optimum's (the tie rows mend them)
    z_warm[:nv] = np.clip(z_opt[:nv] + PERTURB * (npp.ubz - npp.lbz) * signs, npp.lbz, npp.ubz)
    z_cold = np.clip(problem.z0[:nv], npp.lbz, npp.ubz)  # = Ipopt's default start
    details = []
    for label, z0, ipopt_starts in (
            ("cold", z_cold, [("Ipopt (default start)", None, True)]),
            ("warm", z_warm, [("Ipopt (same start, primal)", start_at(problem, z_warm), False),
                              ("Ipopt (same start + optimum's multipliers, hot)",
                               start_at(problem, z_warm, base), True)])):
        sl = Timing(f"4 SLSQP-FD, {label} start")
        fevs, mevs, its = [], [], []
        for _ in range(n_slsqp):
            t = clock()
            res, n_model = slsqp(npp, z0, args.ftol, args.maxiter)
            sl.add(*since(t))
            fevs.append(res.nfev)
            mevs.append(n_model)
            its.append(res.nit)
        z_sl = npp.full(res.x)
        m_sl = npp.mass(z_sl)
        row_sl, bound_sl = npp.violations(z_sl)
        d = (m_sl - ipopt_mass) / ipopt_mass
        sl.note = (f"nfev {median_int(fevs)} (+{median_int(mevs)} constraint evals), nit {median_int(its)}; "
                   f"mass {m_sl:.4f}, rel diff vs Ipopt {d:+.1e}")
        cases.append(sl)
        details.append(f"SLSQP {label}: {res.message} (status {res.status}); mass {m_sl:.6f} kg vs Ipopt "
                       f"{ipopt_mass:.6f} kg (rel {d:+.2e}); max scaled row violation {row_sl:.1e}, "
                       f"bound {bound_sl:.1e}; Ipopt's: row {ipopt_row:.1e}, bound {ipopt_bound:.1e}")
        if not res.success:
            problems.append(f"SLSQP from the {label} start did not converge: {res.message}")
        if abs(d) > AGREE_RTOL or row_sl > 1e-6:
            problems.append(f"SLSQP ({label} start) disagrees with Ipopt: mass rel diff {d:+.1e}, "
                            f"row violation {row_sl:.1e}")
        for name, start, hot in ipopt_starts:
            ip = Timing(f"  {name}, {label}")
            ip_iters, ip_mass = [], []
            for _ in range(n_slsqp if label == "cold" else n_warm // 5 or 1):
                t = clock()
                sol = problem.solve(MASS, fixed=fixed, start=start, hot=hot)
                ip.add(*since(t))
                ip_iters.append(sol.iterations)
                ip_mass.append(npp.mass(sol.z))
                if not sol.success:
                    problems.append(f"{name} ({label}) failed: {sol.status}")
            ip.note = f"iterations {median_int(ip_iters)}; mass rel diff {(ip_mass[-1] - ipopt_mass) / ipopt_mass:+.1e}"
            cases.append(ip)
            ratios.append((f"SLSQP / {name}, {label} (wall)", f"{sl.median / ip.median:.1f}"))
            ratios.append((f"SLSQP / {name}, {label} (CPU)", f"{sl.cpu_median / ip.cpu_median:.1f}"))

    # -- the table -----------------------------------------------------------------------------
    machine1 = Machine.now()
    print()
    w = max(len(c.name) for c in cases)
    head = (f"{'case':<{w}}  {'n':>4}  {'median':>10}  {'IQR':>10}  {'CPU med':>10}  {'target':>9}  "
            f"{'wall':4}  {'CPU':4}  notes")
    print(head)
    print("-" * len(head))
    for c in cases:
        target = fmt(c.target) if c.target is not None else "-"
        iqr = fmt(c.iqr) if len(c.wall) > 1 else "-"
        print(f"{c.name:<{w}}  {len(c.wall):>4}  {fmt(c.median):>10}  {iqr:>10}  "
              f"{fmt(c.cpu_median):>10}  {target:>9}  {c.verdict():4}  {c.verdict(True):4}  {c.note}")
    print()
    print("targets (issue 11, in this run: row 1 the median of each re-solve's own ratio; row 2 the median "
          "of optimize() over the cold solve timed just before it)")
    for name, value, met in targets:
        print(f"  {name:<52} {value:7.2f}x  {'pass' if met else 'FAIL'}")
    print()
    print("ratios (t_SLSQP / t_Ipopt > 1: Ipopt faster)")
    for k, v in ratios:
        print(f"  {k:<70} {v}")
    print()
    for line in details:
        print(line)
    print("(T_act and X1 do not affect mass: at a stage-1 optimum they are wherever each solver left them.)")
    print()
    footer(machine0, machine1, t_start, problems, busy_why=" (load average near or above the CPU count)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
