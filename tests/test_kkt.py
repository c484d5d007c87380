"""Warm re-solves by Newton's method on the active set (sizing/kkt.py, its compiled steps in
sizing/kkt_kernels.py) against Ipopt alone, solve by solve."""
from __future__ import annotations

import numpy as np
import pytest

from trenchopt.sizing.kkt_kernels import FUNCTION
from trenchopt.sizing.problem import SizingProblem

from sizing_studies import reference

MASS = {"mass": 1.0}


@pytest.mark.parametrize("fixed, unique", [({"m": 15, "n": 10}, True), ({"m": 10, "n": 8}, False)])
def test_warm_re_solves_equal_ipopt_from_its_cold_start(fixed, unique):
    """C_T, e_c and the trench depth moved by up to 5 % at random, each re-solved warm from
    the unmoved optimum: Newton takes most of them, and every re-solve has the optimum that
    Ipopt alone (no Newton anywhere) finds from the study's cold start, to 1e-8, at the same
    point to 1e-6 where the optimum is a point (at m, n = 10, 8 it is a flat valley: U and f
    trade at equal mass) but in T_act and X1, which mass leaves wherever a solver left them."""
    study = reference()
    warm_problem, ipopt = SizingProblem(study), SizingProblem(study, newton=False)
    base = warm_problem.solve(MASS, fixed=fixed)
    assert base.success
    columns = [warm_problem.param_names.index(k) for k in ("C_T", "e_c")]
    d = warm_problem.study.variables.get("d")
    rng = np.random.default_rng(11)
    by_newton = 0
    kept = [j for j in range(warm_problem.n_vars)
            if j not in (warm_problem.index("T_act"), warm_problem.index("X1"))]
    for _ in range(24):
        p = warm_problem.p0.copy()
        p[columns] *= 1.0 + rng.uniform(-0.05, 0.05, len(columns))
        warm = warm_problem.solve(MASS, fixed=fixed, params=p, start=base)
        cold = ipopt.solve(MASS, fixed=fixed, params=p)
        assert warm.success and cold.success
        assert warm.f == pytest.approx(cold.f, rel=1e-8)
        assert not unique or np.allclose(warm.z[kept], cold.z[kept], rtol=1e-6, atol=1e-6)
        by_newton += warm.method == "newton"
    assert d is None or d.lower == d.upper  # the trench depth is the study's (not a variable here)
    assert by_newton >= 16


def test_an_interrupt_while_the_kernels_load_comes_right_after_the_load(monkeypatch):
    """kkt_kernels.load holds Ctrl-C while numba loads its kernels (an interrupt inside numba's
    loader leaves llvmlite's objects half built) and delivers it to the handler in place once
    the load is done; a handler that Python did not install (a C host's) is left alone."""
    import os
    import signal
    import time

    from trenchopt.sizing import kkt_kernels as kernels

    def load_interrupted():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # the signal arrives while "loading"
        loaded.append(True)

    loaded = []
    monkeypatch.setattr(kernels, "_loaded", False)
    monkeypatch.setattr(kernels, "precompile", load_interrupted)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            kernels.load()
        assert loaded == [True] and kernels._loaded
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler

        monkeypatch.setattr(kernels, "_loaded", False)
        monkeypatch.setattr(kernels, "precompile", lambda: loaded.append(signal.getsignal(signal.SIGINT)))
        monkeypatch.setattr(kernels.signal, "getsignal", lambda signum: None)
        kernels.load()  # no swap of a handler it cannot restore
        assert loaded == [True, None] and kernels._loaded
    finally:
        signal.signal(signal.SIGINT, previous)


# ------------------------------------------------------------------ a start that is already optimal

def test_first_order_conditions_at_hand_made_points():
    """min x + y over x >= 0, y >= 0 and x + y >= 1 (g = -(x + y) <= -1), by hand: at (1, 0),
    (0.5, 0.5) and (0, 1) the gradient (1, 1) is the row's multiplier 1 times its outward normal
    (1, 1); at (1, 0) and (0, 1) a variable's bound is active too, and the multipliers are not
    unique there. At (1, 1) nothing is active: not stationary. min x - y at (0, 1) lowers along
    the row (x down is blocked, y up and x up is not): not stationary; nor is (0.5, 0.5) moved
    off the row by 1e-6 (beyond the activity tolerance)."""
    from trenchopt.sizing.kkt import meets_first_order

    J = np.array([[-1.0, -1.0]])
    lbx, ubx = np.zeros(2), np.full(2, np.inf)
    lbg, ubg = np.array([-np.inf]), np.array([-1.0])

    def stationary(grad, z):
        z = np.array(z)
        return meets_first_order(np.array(grad), J, z, J @ z, lbx, ubx, lbg, ubg)

    assert all(stationary([1.0, 1.0], z) for z in ([1.0, 0.0], [0.5, 0.5], [0.0, 1.0]))
    assert not stationary([1.0, 1.0], [1.0, 1.0])
    assert not stationary([1.0, -1.0], [0.0, 1.0])
    assert not stationary([1.0, 1.0], [0.5, 0.500001])


def test_a_polish_skipped_at_a_stationary_start_keeps_ipopts_t_act(monkeypatch):
    """Both reference fronts' tie-breaking polish (T_act at the final integers, mass held within
    its sliver): where the start already meets the polish's first-order conditions it is not
    solved; every point's mass equals that of Ipopt's polish from the same start (monkeypatched
    off) to the sliver's 1e-8 (the polish may spend it), its T_act to 1e-8 relative where both
    report the same m, n, and polishes were skipped (measured: 5 of the exact front's 14, 8 of
    the fixed one's). Where several choices tie in mass, the one a front reports depends on its
    start, and the tie-breaking is a local search (README): measured, 6 of the 14 points of
    the exact front differ since the intervals' cold roots went to the interior point (1 before;
    5 before Newton held what only rounding touches, kkt_kernels.newton_setup), so at least
    half must agree for the T_act check to mean something; the fixed front has no integers."""
    from trenchopt.pareto import compute_front
    from trenchopt.sizing import problem as nlp
    from trenchopt.sizing.problem import STATIONARY_STATUS

    study = reference().with_limits(vdot_required=0.01245)
    for s, least_skipped in ((study, 4), (study.fix("m", 15).fix("n", 6), 6)):
        fast = compute_front(s, ("mass", "-vdot"), 12, progress=False, refine=0)
        with monkeypatch.context() as patched:
            patched.setattr(nlp.SizingProblem, "stationary", lambda self, *a, **k: None)
            slow = compute_front(s, ("mass", "-vdot"), 12, progress=False, refine=0)
        skipped = sum(r.solver["statuses"].get(STATIONARY_STATUS, 0) for r in fast.results)
        assert skipped >= least_skipped and not any(STATIONARY_STATUS in r.solver["statuses"] for r in slow.results)
        same = 0
        for a, b in zip(fast.results, slow.results):
            assert a.outputs["mass"] == pytest.approx(b.outputs["mass"], rel=2e-8)
            if (a.design.get("m"), a.design.get("n")) == (b.design.get("m"), b.design.get("n")):
                same += 1
                assert a.outputs["T_act"] == pytest.approx(b.outputs["T_act"], rel=1e-8)
        assert same >= len(fast.results) // 2


def test_a_root_on_the_studys_upper_bound_of_r_has_no_interval_beyond_it_to_fall_into():
    """With R's upper bound 800.4 mm the last interval's upper edge is computed an ulp below
    it (0.16 * (0.8004 / 0.16) = 0.8003999999999999), so a root on the study's own bound reads
    as held on that interval's edge: the falls (integer._beyond_edges, _falls_past) look for no
    interval past the last one (they raised an IndexError before this test)."""
    from dataclasses import replace

    from trenchopt.sizing import integer
    from trenchopt.study import Study

    from sizing_studies import reference_data

    data = reference_data()
    data["variables"]["R"]["upper"] = "800.4 mm"
    problem = SizingProblem(Study.from_dict(data).fix("m", 15).fix("n", 6))
    regions = integer.r_regions(problem)
    assert regions[-1][1] < 0.8004  # the premise: the edge an ulp below the bound
    cold = problem.solve(MASS)
    z = cold.z.copy()
    z[problem.index("R")] = problem.scaled("R", 0.8004)
    on_bound = replace(cold, z=z)
    assert integer._edge_held(problem, on_bound, regions[-1]) == 1
    at = {regions[-1]: on_bound}
    assert not integer._falls_past(problem, at, regions, len(regions) - 1)

    def no_fall(*args, **kw):
        raise AssertionError("no interval lies beyond the last one")
    assert integer._beyond_edges(problem, no_fall, [(on_bound, {"R": regions[-1]})], {}) == []


@pytest.mark.parametrize("k", [2, 3])
def test_newton_follows_an_intervals_edge_out_to_the_local_minimum_beyond_it(k):
    """The m, n fixed study at the 10-point front's point 6 (vdot >= 0.018630 m^3/s): the root
    of the k-th interval of R stops on its lower edge (integer._off_region_edge solves it on
    over the whole range). Newton at once on the whole range from that point does not verify;
    following the edge as it widens (ActiveSetNewton.follow) it does, at a point lighter than
    the edge's, which Ipopt alone, from the cold start with R boxed to 1 % around it, confirms
    as a local minimum (the same mass to 1e-8, the same R to 1e-6)."""
    from dataclasses import replace

    from trenchopt.sizing import integer

    study = reference().with_limits(vdot_required=0.0186297850977821).fix("m", 15).fix("n", 6)
    problem = SizingProblem(study)
    region = integer.r_regions(problem)[k]
    edge = problem.solve(MASS, box={"R": region})
    assert edge.success and problem.value(edge.z, "R") == pytest.approx(region[0], rel=1e-9)
    j = problem.index("R")
    lam_x = edge.lam_x.copy()
    lam_x[j] = 0.0
    assert problem.newton_solve(MASS, replace(edge, lam_x=lam_x)) is None  # at once: no
    whole = integer._off_region_edge(lambda start, **kw: problem.solve(MASS, start=start, **kw), problem, edge, region)
    assert whole.method == "newton" and whole.f < edge.f
    R = problem.value(whole.z, "R")
    assert R < region[0] * 0.99
    boxed = SizingProblem(study, newton=False).solve(MASS, box={"R": (0.99 * R, 1.01 * R)})
    assert boxed.success and boxed.f == pytest.approx(whole.f, rel=1e-8)
    assert problem.value(boxed.z, "R") == pytest.approx(R, rel=1e-6)


def _interrupting(callback: int):
    """A C function that makes a SIGINT pending (PyErr_SetInterrupt) and then calls the callback
    at `callback`: an interrupt that lands in compiled code just before it calls back (Python
    delivers it as the callback is entered). Keep it while its address is in use."""
    import ctypes

    from numba import cfunc, types

    from trenchopt.sizing import kkt_kernels as kernels

    set_interrupt = ctypes.cast(ctypes.pythonapi.PyErr_SetInterrupt, ctypes.c_void_p).value

    @cfunc(types.int32())
    def interrupted_then_called_back():
        kernels._call(set_interrupt)  # void PyErr_SetInterrupt(void), its undefined result not read
        return kernels._call(callback)
    return interrupted_then_called_back


def _toy_newton():
    """Newton on min (x0 - 2)^2 + (x1 - 1)^2, x0 + x1 <= 1 (its minimum (1, 0)), and a solve's
    arguments from (0, 0)."""
    import casadi as ca

    from trenchopt.sizing.kkt import ActiveSetNewton

    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    newton = ActiveSetNewton({"x": x, "p": p, "f": (x[0] - 2) ** 2 + (x[1] - 1) ** 2, "g": x[0] + x[1]})
    return newton, (np.zeros(2), np.zeros(1), np.zeros(2), np.full(2, -5.0), np.full(2, 5.0), np.array([-np.inf]),
                    np.array([1.0]), np.zeros(1))


def _interrupted_at(newton, k: int) -> list:
    """Make `newton`'s k-th evaluation of the model (CasADi's call) raise KeyboardInterrupt, the
    others evaluate; returns the list of calls made (one entry each)."""
    evaluate, calls = newton._call, []

    def interrupted():
        calls.append(1)
        if len(calls) == k:
            raise KeyboardInterrupt
        evaluate()
    newton._call = interrupted
    return calls


@pytest.mark.parametrize("upper, expected", [(3.0, [2.0, 1.0]), (np.inf, [2.0, 1.0]), (1.5, [1.5, 1.0]),
                                             (1.0, [1.0, 1.0])])
def test_following_a_widening_bound_ends_at_the_analytic_minimum(upper, expected):
    """min (x0 - 2)^2 + (x1 - 1)^2, x0 + x1 <= 10, from its solution with x0 <= 1 (held there,
    multiplier 2) to x0 <= `upper`: the minimum beyond the old bound (2, 1) where the new one
    allows it, else on it; a bound that becomes infinite (its multiplier dropped with it), or
    none that moves, as well."""
    newton, _ = _toy_newton()
    lower = np.array([-5.0, -5.0])
    found = newton.follow(np.array([1.0, 1.0]), np.zeros(1), np.array([2.0, 0.0]), lower, np.array([1.0, 5.0]),
                          lower, np.array([upper, 5.0]), np.array([-np.inf]), np.array([10.0]), np.zeros(1))
    assert found is not None and np.allclose(found.z, expected, rtol=0, atol=1e-12)


def test_following_a_widening_bound_stops_at_the_minimum_past_the_edge_not_in_the_basin_past_the_hump():
    """min F(x0) + (x1 - 1)^2, F = (x0 - 1.9)^2 (x0 - 1.2)^2 + 0.02 (2 - x0): a double well
    tilted so that the well at 1.92 lies below F(2) and the one at 1.22 above it, with a hump at
    1.55 between. From x0 held on the bound x0 >= 2 to x0 >= 1: the path's first step (x0 >= 1.5)
    lands past the hump, where F rises to the left again and the bound's multiplier has its
    sign, so Newton holds x0 on the bound, at a value above the start's. The follow must not go
    on from there into the far well (the code before returned x0 = 1.2225, F = 0.0158 > 0.0064);
    it ends at the well past the edge (scipy's bounded minimisation of F on [1.6, 2])."""
    import casadi as ca
    from scipy.optimize import minimize_scalar

    from trenchopt.sizing.kkt import ActiveSetNewton

    def F(x0):
        return (x0 - 1.9) ** 2 * (x0 - 1.2) ** 2 + 0.02 * (2 - x0)

    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    newton = ActiveSetNewton({"x": x, "p": p, "f": F(x[0]) + (x[1] - 1) ** 2, "g": x[0] + x[1]})
    slope = 2 * (2 - 1.9) * (2 - 1.2) * (2 * 2 - 3.1) - 0.02  # F'(2) > 0: the bound holds x0 at the start
    found = newton.follow(np.array([2.0, 1.0]), np.zeros(1), np.array([-slope, 0.0]), np.array([2.0, -5.0]),
                          np.full(2, 5.0), np.array([1.0, -5.0]), np.full(2, 5.0), np.array([-np.inf]),
                          np.array([10.0]), np.zeros(1))
    well = minimize_scalar(F, bounds=(1.6, 2.0), method="bounded", options={"xatol": 1e-12}).x
    assert found is not None and found.z == pytest.approx([well, 1.0], abs=1e-8)
    assert found.f < F(2.0)


def test_an_interrupt_inside_an_evaluation_leaves_the_compiled_re_solve_and_the_next_one_solves(capfd):
    """The compiled re-solve evaluates the model through a C callback, which no exception can
    pass: a KeyboardInterrupt raised in the model's evaluation (CasADi's call) ends the solve
    with that KeyboardInterrupt, prints nothing (no 'Exception ignored' traceback of ctypes),
    and the next solve starts afresh and reaches the analytic minimum (1, 0) of
    min (x0 - 2)^2 + (x1 - 1)^2, x0 + x1 <= 1."""
    newton, args = _toy_newton()
    calls = _interrupted_at(newton, 2)
    with pytest.raises(KeyboardInterrupt):
        newton.solve(*args)
    assert len(calls) == 2
    found = newton.solve(*args)
    assert found is not None and np.allclose(found.z, [1.0, 0.0], rtol=0, atol=1e-12)
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == ""


@pytest.mark.parametrize("hook", ["trenchopt's", "another"])
def test_a_ctrl_c_pending_as_the_compiled_re_solve_calls_back_is_raised_not_lost(monkeypatch, capfd, hook,
                                                                                  python_sigint):
    """A SIGINT that lands while the compiled re-solve computes is delivered by Python as the
    kernel next calls back into Python, before the callback's own code runs: ctypes hands that
    KeyboardInterrupt to sys.unraisablehook and returns no result. The re-solve must raise it,
    not fall back to Ipopt with the interrupt lost: with trenchopt's hook in place (the
    interrupt kept, nothing printed, nothing handed on) and with another one (a notebook's,
    pytest's: the interrupt raised all the same). The next solve then reaches the analytic
    minimum (1, 0) of min (x0 - 2)^2 + (x1 - 1)^2, x0 + x1 <= 1. The interrupt is simulated
    with PyErr_SetInterrupt called from compiled code just before the callback."""
    import sys

    from trenchopt.sizing import kkt

    newton, args = _toy_newton()
    callback = newton._address
    interrupting = _interrupting(callback)
    handed_on = []
    if hook == "trenchopt's":
        monkeypatch.setattr(kkt, "_hook_before", handed_on.append)
        monkeypatch.setattr(sys, "unraisablehook", kkt._unraisable)
    else:
        monkeypatch.setattr(sys, "unraisablehook", handed_on.append)
    newton._model_call[FUNCTION] = interrupting.address
    with pytest.raises(KeyboardInterrupt):
        newton.solve(*args)
    assert len(handed_on) == (0 if hook == "trenchopt's" else 1)
    newton._model_call[FUNCTION] = callback
    found = newton.solve(*args)
    assert found is not None and np.allclose(found.z, [1.0, 0.0], rtol=0, atol=1e-12)
    assert capfd.readouterr().err == ""


def test_an_interrupt_as_an_evaluation_begins_leaves_no_stale_values(python_sigint):
    """A Ctrl-C delivered as an evaluation at new inputs calls back, before the model runs,
    must not leave the previous point's values standing for the new inputs: evaluated again
    there, f is (1 - 2)^2 + (1 - 1)^2 = 1, not the 5 of (0, 0). The interrupt is simulated with
    PyErr_SetInterrupt called from compiled code just before the callback."""
    newton, _ = _toy_newton()
    assert newton.evaluate(np.zeros(2), np.zeros(1), np.zeros(1))[0] == 5.0
    callback = newton._address
    interrupting = _interrupting(callback)
    newton._model_call[FUNCTION] = interrupting.address
    with pytest.raises(KeyboardInterrupt):
        newton.evaluate(np.ones(2), np.zeros(1), np.zeros(1))
    newton._model_call[FUNCTION] = callback
    assert newton.evaluate(np.ones(2), np.zeros(1), np.zeros(1))[0] == 1.0


def test_an_interrupt_after_an_evaluation_finished_inside_the_callback_is_raised():
    """An exception raised in the callback after its evaluation is marked done (a trace
    function's event, say: pdb, a coverage tool) is still raised by the re-solve, whatever the
    compiled code made of the evaluation, and the next solve reaches the minimum (1, 0)."""
    newton, args = _toy_newton()
    evaluate, calls = newton._evaluate_parts, []

    def evaluated_then_interrupted():
        evaluate()
        calls.append(1)
        if len(calls) == 1:
            raise KeyboardInterrupt
    newton._evaluate_parts = evaluated_then_interrupted
    with pytest.raises(KeyboardInterrupt):
        newton.solve(*args)
    found = newton.solve(*args)
    assert found is not None and np.allclose(found.z, [1.0, 0.0], rtol=0, atol=1e-12)


def test_a_compiled_model_whose_c_function_fails_raises_an_error_not_an_interrupt():
    """A model evaluated by the kernels' own call of its C function (DIRECT mode: a compiled
    library) that returns an error: the re-solve raises a RuntimeError that says so, not the
    KeyboardInterrupt that a failed callback means."""
    import ctypes

    from trenchopt.sizing import kkt_kernels as kernels

    newton, args = _toy_newton()
    failing = kernels.GENERATED(lambda arg, res, iw, w, mem: 1)
    direct = kernels.direct_call(ctypes.cast(failing, ctypes.c_void_p).value, newton._in, newton._out, 1, 5, 0, 0)
    if direct is None:
        pytest.skip("no clock_gettime here: the kernels call the model back instead")
    newton._model_call, newton._kept = direct
    with pytest.raises(RuntimeError, match="compiled model's evaluation failed"):
        newton.solve(*args)


def test_crossed_bounds_give_no_verified_point():
    """A variable's lower bound above its upper one (Ipopt: an invalid problem): Newton verifies
    no point (it had returned (0, 1), below x0's lower bound 1)."""
    newton, (z0, lam_g0, lam_x0, _, _, lbg, ubg, p) = _toy_newton()
    assert newton.solve(z0, lam_g0, lam_x0, np.array([1.0, -5.0]), np.array([0.0, 5.0]), lbg, ubg, p) is None
