"""The compiled interior-point solve (sizing/interior_kernels.py, through kkt.ActiveSetNewton.interior)
against analytic minima and against Ipopt alone."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from trenchopt.sizing.kkt import ActiveSetNewton
from trenchopt.sizing.kkt_kernels import FUNCTION
from trenchopt.sizing.problem import INTERIOR_STATUS, SizingProblem

from sizing_studies import reference
from test_kkt import _interrupted_at, _interrupting, _toy_newton

INF = np.inf


def _newton(f, g, n: int = 2) -> tuple[ActiveSetNewton, ca.SX]:
    x, p = ca.SX.sym("x", n), ca.SX.sym("p", 1)
    return ActiveSetNewton({"x": x, "p": p, "f": f(x), "g": g(x)})


@pytest.mark.parametrize("f, g, lbx, ubx, lbg, ubg, z0, expected, lam_g, lam_x", [
    # min (x0 - 2)^2 + (x1 - 1)^2, x0 + x1 <= 1: (1, 0), lam_g = 2
    (lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2, lambda x: x[0] + x[1], [-5, -5], [5, 5], [-INF], [1.0],
     [0.0, 0.0], [1.0, 0.0], [2.0], [0.0, 0.0]),
    # min x0^2 + x1^2, x0 + x1 = 1, x0 >= 0.7: (0.7, 0.3), lam_g = -0.6, lam_x0 = -0.8 (a lower bound)
    (lambda x: x[0] ** 2 + x[1] ** 2, lambda x: x[0] + x[1], [0.7, -5], [5, 5], [1.0], [1.0],
     [3.0, -2.0], [0.7, 0.3], [-0.6], [-0.8, 0.0]),
    # min -(x0 + x1), x0^2 + x1^2 <= 2: (1, 1), lam_g = 0.5 (a curved row)
    (lambda x: -(x[0] + x[1]), lambda x: x[0] ** 2 + x[1] ** 2, [-5, -5], [5, 5], [-INF], [2.0],
     [0.0, -1.0], [1.0, 1.0], [0.5], [0.0, 0.0]),
    # min -x0^2 + x1^2, x0 + x1 >= -10, -1 <= x0 <= 2: concave in x0 (the Hessian regularised), (2, 0),
    # lam_x0 = 4 (an upper bound)
    (lambda x: -x[0] ** 2 + x[1] ** 2, lambda x: x[0] + x[1], [-1, -5], [2, 5], [-10.0], [INF],
     [1.0, 3.0], [2.0, 0.0], [0.0], [4.0, 0.0]),
])
def test_the_interior_point_reaches_analytic_minima(f, g, lbx, ubx, lbg, ubg, z0, expected, lam_g, lam_x):
    """The kernel alone ends within 1e-7 of the analytic point with the analytic multipliers
    (CasADi's signs) to 1e-6; put on its active set by Newton (at most two iterations more), the
    point and its multipliers are the analytic ones to 1e-10."""
    from trenchopt.sizing import interior_kernels

    newton = _newton(f, g)
    bounds = [np.array(v, float) for v in (lbx, ubx, lbg, ubg)]
    status, z, lg, lx, iterations = _kernel(newton, np.array(z0, float), *bounds)
    assert status == interior_kernels.FOUND and iterations >= 3
    assert np.allclose(z, expected, rtol=0, atol=1e-7)
    assert np.allclose(lg, lam_g, rtol=0, atol=1e-6) and np.allclose(lx, lam_x, rtol=0, atol=1e-6)
    found = newton.interior(np.array(z0, float), *bounds, np.zeros(1))
    assert found is not None
    assert np.allclose(found.z, expected, rtol=0, atol=1e-10)
    assert np.allclose(found.lam_g, lam_g, rtol=0, atol=1e-9)
    assert np.allclose(found.lam_x, lam_x, rtol=0, atol=1e-9)
    assert iterations <= found.iterations <= iterations + 2


def test_the_interior_point_gives_up_on_an_infeasible_problem():
    """x0 + x1 >= 3 in the box [0, 1]^2: no point, no answer (Ipopt's business: it proves it),
    the kernel's own verdict too (not only Newton's, which no point could pass)."""
    from trenchopt.sizing import interior_kernels

    newton = _newton(lambda x: x[0] ** 2 + x[1], lambda x: x[0] + x[1])
    bounds = (np.zeros(2), np.ones(2), np.array([3.0]), np.array([INF]))
    assert _kernel(newton, np.array([0.5, 0.5]), *bounds)[0] == interior_kernels.NOT_FOUND
    assert newton.interior(np.array([0.5, 0.5]), *bounds, np.zeros(1)) is None


def test_a_stalled_interior_point_close_to_the_optimum_is_taken_only_as_newton_verifies_it(monkeypatch):
    """Stopped short of its tolerance (its iterations cut) within CLOSE_TOL of the optimum, the
    kernel says CLOSE with its best point, which Newton puts on the analytic optimum to 1e-10;
    where Newton cannot verify it, no answer (Ipopt's business), though a converged interior
    point's own optimum is then still returned for its caller to check; cut earlier, farther
    than CLOSE_TOL, no answer at all."""
    from trenchopt.sizing import interior_kernels, kkt

    newton = _newton(lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2, lambda x: x[0] + x[1])
    bounds = [np.array(v, float) for v in ([-5, -5], [5, 5], [-INF], [1.0])]
    z0 = np.zeros(2)
    statuses = []
    for cut in range(1, 12):
        monkeypatch.setattr(kkt, "INTERIOR_ITERATIONS", cut)
        statuses.append(_kernel(newton, z0, *bounds)[0])
    close = statuses.index(interior_kernels.CLOSE) + 1  # the first cut that ends CLOSE
    assert statuses[:close - 1] == [interior_kernels.NOT_FOUND] * (close - 1)
    assert interior_kernels.FOUND in statuses[close:]
    monkeypatch.setattr(kkt, "INTERIOR_ITERATIONS", close)
    _, z, _, _, _ = _kernel(newton, z0, *bounds)
    assert 1e-12 < np.abs(z - [1.0, 0.0]).max() <= 1e-5
    found = newton.interior(z0, *bounds, np.zeros(1))
    assert found is not None and found.on_active_set
    assert np.allclose(found.z, [1.0, 0.0], rtol=0, atol=1e-10) and np.allclose(found.lam_g, [2.0], atol=1e-9)
    monkeypatch.setattr(kkt, "INTERIOR_ITERATIONS", close - 1)
    assert newton.interior(z0, *bounds, np.zeros(1)) is None
    monkeypatch.setattr(newton, "_solve", lambda *args: None)  # Newton verifies nothing
    monkeypatch.setattr(kkt, "INTERIOR_ITERATIONS", close)
    assert newton.interior(z0, *bounds, np.zeros(1)) is None
    monkeypatch.setattr(kkt, "INTERIOR_ITERATIONS", 60)
    found = newton.interior(z0, *bounds, np.zeros(1))
    assert found is not None and not found.on_active_set


def _kernel(newton: ActiveSetNewton, z0, lbx, ubx, lbg, ubg):
    """interior_kernels.solve alone (no Newton after it) on `newton`'s NLP, p = 0: (status, z,
    lam_g, lam_x, iterations)."""
    from trenchopt.sizing import interior_kernels, kkt

    z, lam_g, lam_x = np.empty(newton.n), np.empty(newton.m), np.empty(newton.n)
    status, _, iterations = interior_kernels.solve(newton._model_call, newton._in, newton._valid, *newton._out, z0,
                                                   lbx, ubx, lbg, ubg, np.zeros(1), kkt.INTERIOR_ITERATIONS, z, lam_g,
                                                   lam_x)
    return status, z, lam_g, lam_x, iterations


def _moved_cases(problem: SizingProblem, count: int):
    """`count` cases (p, box) of the reference study: C_T and e_c moved by up to 10 % at random,
    the drum radius boxed to a random lower part of its range (the same cases every run)."""
    columns = [problem.param_names.index(k) for k in ("C_T", "e_c")]
    rng = np.random.default_rng(5)
    R = problem.study.variables["R"]
    for _ in range(count):
        p = problem.p0.copy()
        p[columns] *= 1.0 + rng.uniform(-0.1, 0.1, len(columns))
        yield p, {"R": (R.lower, R.lower + rng.uniform(0.5, 1.0) * (R.upper - R.lower))}


@pytest.mark.parametrize("f, g, lbx, ubx, lbg, ubg", [
    # an interval a few ulps wide: no start inside it
    (lambda x: x[0] ** 2 + x[1] ** 2, lambda x: x[0] + x[1], [1.0, -5.0], [np.nextafter(1.0, 2.0), 5.0], [1.0],
     [1.0]),
    # values that overflow: the step is not finite
    (lambda x: 1e300 * x[0] ** 2 + x[1] ** 2, lambda x: x[0] + x[1], [-1e12, -1e12], [1e12, 1e12], [1e10], [1e10]),
    # crossed bounds (Ipopt calls the problem invalid)
    (lambda x: x[0] ** 2 + x[1] ** 2, lambda x: x[0] + x[1], [1.0, -5.0], [0.0, 5.0], [-INF], [INF]),
])
def test_degenerate_problems_give_no_answer_and_raise_nothing(f, g, lbx, ubx, lbg, ubg):
    """Where the interior point cannot work (Ipopt's business), it answers None; no division by
    zero or linear-algebra error leaves the compiled kernel."""
    newton = _newton(f, g)
    assert newton.interior(np.array([0.5, 0.5]), *(np.array(v, float) for v in (lbx, ubx, lbg, ubg)),
                           np.zeros(1)) is None


def test_an_interrupt_inside_an_interior_evaluation_is_raised_and_the_next_solve_solves(capfd):
    """A KeyboardInterrupt raised in the model's evaluation during the interior point ends it with
    that KeyboardInterrupt, nothing printed; the next solve reaches the analytic minimum (1, 0)."""
    newton, args = _toy_newton()
    z0, _, _, lbx, ubx, lbg, ubg, p = args
    calls = _interrupted_at(newton, 5)
    with pytest.raises(KeyboardInterrupt):
        newton.interior(z0, lbx, ubx, lbg, ubg, p)
    assert len(calls) == 5
    found = newton.interior(z0, lbx, ubx, lbg, ubg, p)
    assert found is not None and np.allclose(found.z, [1.0, 0.0], rtol=0, atol=1e-10)
    assert capfd.readouterr().err == ""


def test_a_ctrl_c_pending_as_the_interior_point_calls_back_is_raised(python_sigint):
    """A SIGINT delivered as the compiled interior point calls back (simulated with
    PyErr_SetInterrupt from compiled code just before the callback) is raised, not lost."""
    newton, args = _toy_newton()
    z0, _, _, lbx, ubx, lbg, ubg, p = args
    callback = newton._address
    interrupting = _interrupting(callback)
    newton._model_call[FUNCTION] = interrupting.address
    with pytest.raises(KeyboardInterrupt):
        newton.interior(z0, lbx, ubx, lbg, ubg, p)
    newton._model_call[FUNCTION] = callback
    found = newton.interior(z0, lbx, ubx, lbg, ubg, p)
    assert found is not None and np.allclose(found.z, [1.0, 0.0], rtol=0, atol=1e-10)


@pytest.mark.parametrize("fixed", [{"m": 15, "n": 10}, {"m": 12, "n": 6}, {"m": 8, "n": 4}])
def test_interior_solves_of_the_sizing_problem_equal_ipopt_alone(fixed):
    """The reference study at an integer choice, from the optimum of another choice (as a front's
    next point or a branch-and-bound leaf starts) with C_T and e_c moved by up to 10 % and the
    drum radius boxed: every interior solve of a feasible choice verifies and has the optimum Ipopt alone (no Newton,
    no interior point) finds from the study's cold start, to 1e-8 in mass;
    where Ipopt proves a choice infeasible, none verifies."""
    study = reference()
    problem, ipopt = SizingProblem(study), SizingProblem(study, newton=False)
    other = problem.solve({"mass": 1.0}, fixed={"m": 10, "n": 8})
    assert other.success
    solved = 0
    for p, box in _moved_cases(problem, 10):
        p_full = np.concatenate([p, problem._weights({"mass": 1.0})])
        lbz, ubz = problem.bounds(fixed, box, p)
        lbg, ubg = problem._row_bounds(None)
        found = problem._interior_from(np.clip(other.z, lbz, ubz), lbz, ubz, lbg, ubg, p_full, 0.0, 0.0)
        cold = ipopt.solve({"mass": 1.0}, fixed=fixed, box=box, params=p)
        if not cold.success:  # Ipopt proves the choice infeasible there: no point verifies
            assert cold.status == "Infeasible_Problem_Detected" and found is None
            continue
        solved += 1
        assert found is not None
        assert found.status == INTERIOR_STATUS and found.method == "interior+newton"
        assert found.f == pytest.approx(cold.f, rel=1e-8)
    assert solved >= 5


def test_solve_takes_a_warm_solve_newton_cannot_to_the_interior_point():
    """SizingProblem.solve from the optimum of (m, n) = (10, 8), C_T and e_c moved by up to 10 %
    and R boxed, at (12, 6) and on the relaxation m in [11, 13], n in [5, 7]: Newton's active set
    does not settle, and the interior point (not Ipopt) solves each to Ipopt alone's optimum
    (cold, to 1e-8). In the relaxation m is flat (measured: Ipopt leaves it at 12.12-12.14, the
    interior point anywhere from 11 to 13), so only the value is compared. In a sliver (a later
    lexicographic stage, held by an epsilon on the earlier objective) too, with Ipopt alone's
    value in the same sliver; not from a start alone (a multi-start's drums: another basin),
    which goes to Ipopt."""
    study = reference()
    problem, ipopt = SizingProblem(study), SizingProblem(study, newton=False)
    other = problem.solve({"mass": 1.0}, fixed={"m": 10, "n": 8})
    methods = []
    for p, box in _moved_cases(problem, 6):
        for where in ({"fixed": {"m": 12, "n": 6}, "box": box}, {"box": {**box, "m": (11, 13), "n": (5, 7)}}):
            found = problem.solve({"mass": 1.0}, params=p, start=other, **where)
            cold = ipopt.solve({"mass": 1.0}, params=p, **where)
            assert found.success and cold.success and found.f == pytest.approx(cold.f, rel=1e-8)
            methods.append(found.method)
        choice = {"fixed": {"m": 12, "n": 6}, "box": box, "params": p}
        at_choice = ipopt.solve({"mass": 1.0}, **choice)  # the earlier stage's optimum
        alone = problem.solve({"mass": 1.0}, start=other, hot=False, **choice)
        assert alone.method in ("ipopt", "ipopt+newton")
        sliver = {"start": at_choice, "sliver": True, "eps": {"mass": 1.01 * at_choice.f * problem.objective_scale[0]}}
        found, by_ipopt = problem.solve({"-vdot": 1.0}, **choice, **sliver), ipopt.solve({"-vdot": 1.0}, **choice, **sliver)
        assert found.success and by_ipopt.success and found.f == pytest.approx(by_ipopt.f, rel=1e-8)
        methods.append(found.method)
    assert methods.count("interior+newton") >= 15  # measured: 17 of 18


def test_an_elastic_check_from_a_nearby_solution_is_the_interior_points_with_ipopts_verdict():
    """The elastic problem (the least total relaxation of the rows) from the optimum of (m, n) =
    (10, 8), C_T and e_c moved by up to 10 %, at boxes a branch-and-bound child has: m <= 9
    (feasible, the relaxation zero) and production raised beyond what the box allows (a
    relaxation needed). SizingProblem.solve takes it to the interior point on the elastic NLP
    (not Ipopt), with Ipopt alone's verdict and least relaxation (1e-8); an elastic start (the
    diagnosis's search) goes to Ipopt."""
    study = reference()
    problem, ipopt = SizingProblem(study), SizingProblem(study, newton=False)
    other = problem.solve({"mass": 1.0}, fixed={"m": 10, "n": 8})
    methods, verdicts = [], []
    for p, _ in _moved_cases(problem, 4):
        for where in ({"box": {"m": (1, 9)}}, {"box": {"m": (1, 4), "n": (1, 3)}, "eps": {"-vdot": -0.03}}):
            found = problem.solve({"mass": 1.0}, params=p, start=other, hot=False, elastic=True, **where)
            alone = ipopt.solve({"mass": 1.0}, params=p, start=other, hot=False, elastic=True, **where)
            assert found.success and alone.success and found.elastic
            assert problem.needs_relaxation(found) == ipopt.needs_relaxation(alone)
            assert found.f == pytest.approx(alone.f, rel=1e-8, abs=1e-9)
            methods.append(found.method)
            verdicts.append(problem.needs_relaxation(found))
        again = problem.solve({"mass": 1.0}, params=p, start=found, elastic=True, **where)
        assert again.method in ("ipopt", "ipopt+newton")
    assert methods.count("interior+newton") >= 6 and verdicts.count(True) >= 2 and verdicts.count(False) >= 2


def test_a_slivers_degenerate_optimum_is_the_interior_points_where_newton_cannot_verify_it():
    """optimize on the reference study: its later stage (production at the least mass, held by
    an epsilon a hair above it) solves two slivers whose optimum is a degenerate vertex (more
    constraints active than hold it: Newton's multipliers come out of the wrong sign, on the
    interior point's optimum as on Ipopt's). The interior point's own optimum is taken on its
    rows and first-order conditions (Interior_Point_First_Order_Verified), and the optimum is
    Ipopt alone's (Newton off: 56 Ipopt solves): the same m, n, mass to 1e-9, T_act to 1e-8."""
    from trenchopt.sizing.problem import INTERIOR_FIRST_ORDER_STATUS
    from trenchopt.sizing.solve import optimize

    study = reference()
    fast = optimize(study, problem=SizingProblem(study))
    alone = optimize(study, problem=SizingProblem(study, newton=False))
    assert fast.solver["statuses"].get(INTERIOR_FIRST_ORDER_STATUS, 0) == 2
    assert set(alone.solver["statuses"]) <= {"Solve_Succeeded", "Infeasible_Problem_Detected"}
    assert (fast.design["m"], fast.design["n"]) == (alone.design["m"], alone.design["n"]) == (15, 10)
    assert fast.outputs["mass"] == pytest.approx(alone.outputs["mass"], rel=1e-9)
    assert fast.outputs["T_act"] == pytest.approx(alone.outputs["T_act"], rel=1e-8)
