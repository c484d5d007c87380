"""Every feasible study is solved: optima at slot milling (d = 2R) against brute force, finite
derivatives of every output up to d/R = 2 in the NLP's own variables, and branch-and-bound that
never prunes a node whose solve failed without finding it infeasible."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from trenchopt.derivatives import assert_partials, check_partials
from trenchopt.model import evaluate
from trenchopt.quantities import OUTPUTS
from trenchopt.sizing.integer import branch_and_bound
from trenchopt.sizing.problem import SizingProblem
from trenchopt.sizing.solve import optimize

from random_family import brute_force, member

from .conftest import params

# members of the random family (m <= 8, n <= 8) whose least-mass drum mills a slot, d = 2R:
# two with the paper's law, one with the specific-energy law
SLOT_MILLING = [9, 44, 60]


@pytest.mark.parametrize("seed", SLOT_MILLING)
def test_slot_milling_optimum_equals_brute_force(seed):
    study = member(seed, m_max=8, n_max=8)
    result = optimize(study)
    assert result.status == "optimal", result.notes
    assert result.outputs["d_over_R"] == pytest.approx(2.0, abs=1e-7)
    assert result.design["R"] == pytest.approx(study.parameters["d"] / 2, rel=1e-7)
    reference = brute_force(study)
    assert result.objective_values["mass"] == pytest.approx(reference.value, rel=2e-6)
    assert {"m": result.design["m"], "n": result.design["n"]} == reference.integers or \
        result.objective_values["mass"] <= reference.value * (1 + 2e-6)
    assert all(c.rel_margin >= -1e-6 for c in result.constraints)


# members whose optimum lies only in the basin of the small drums: from the cold start (and from
# every node below a root in the other basin) branch-and-bound found 16.97 t and 34.54 t
SMALL_DRUM_BASIN = [(20, 10, 5), (30, 8, 8)]


@pytest.mark.parametrize("seed, m_max, n_max", SMALL_DRUM_BASIN)
def test_an_optimum_in_the_other_basin_equals_brute_force(seed, m_max, n_max):
    study = member(seed, m_max=m_max, n_max=n_max)
    result = optimize(study)
    reference = brute_force(study)
    assert result.status == "optimal", result.notes
    assert result.objective_values["mass"] == pytest.approx(reference.value, rel=2e-6)


def test_both_lexicographic_stages_equal_enumeration_in_the_other_basin():
    """Member 20 on m, n <= 8: its least mass lies in the small drums' basin (16.75 t), which
    the enumeration missed from the cold start and three drums alone (17.10 t, R = 0.244 m).
    Enumeration now equals the independent brute force, and branch-and-bound equals
    enumeration in both stages: the least mass, then the least drive torque at that mass (the
    stage that prunes by the first stage's optimum and starts from its roots)."""
    study = member(20, m_max=8, n_max=8)
    reference = brute_force(study)
    exhaustive = optimize(study, method="enumerate")
    result = optimize(study)
    assert exhaustive.objective_values["mass"] == pytest.approx(reference.value, rel=2e-6)
    assert exhaustive.design["R"] < 0.2  # the small drums
    assert result.objective_values["mass"] == pytest.approx(exhaustive.objective_values["mass"], rel=2e-6)
    assert result.objective_values["T_act"] == pytest.approx(exhaustive.objective_values["T_act"], rel=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12))
def test_random_family_member_equals_brute_force(seed):
    """Members of the whole family (m <= 15, n <= 20, as the reference study): the least mass of
    branch-and-bound equals every-choice, multi-start enumeration; an infeasible member is
    reported infeasible by both."""
    study = member(seed)
    result = optimize(study)
    reference = brute_force(study)
    if math.isinf(reference.value):
        assert result.status == "infeasible"
    else:
        assert result.status == "optimal", result.notes
        assert result.objective_values["mass"] == pytest.approx(reference.value, rel=2e-6)


# ------------------------------------------------------------ derivatives at slot milling

ANGLE_WRT = ["theta_m", "R", "d", "U", "f", "B", "K"]


@pytest.mark.parametrize("law", ["given", "specific_energy"])
@pytest.mark.parametrize("intercepts", [False, True])
def test_every_output_has_finite_exact_derivatives_at_slot_milling(law, intercepts):
    """With the exit angle as the variable (the NLP's formulation), every output is smooth up to
    theta_m = pi: the exact partials are finite and equal one-sided finite differences."""
    p = params(law, "mass_model")
    if intercepts:
        p.update(A_theta=300.0, A_R=500.0)
    p.update(theta_m=math.pi, d=2 * p["R"])
    fun = lambda q: evaluate(q, law, "mass_model")  # noqa: E731
    values = fun(p)
    names = [k for k in OUTPUTS if k in values]
    for wrt in ANGLE_WRT:
        scheme = "backward" if wrt == "theta_m" else "central"
        checks = check_partials(fun, p, [wrt], names, rel_step=1e-7, scheme=scheme)
        for c in checks:
            assert math.isfinite(c.exact), c
            scale = abs(float(values[c.output])) / abs(p[wrt])
            assert_partials([c], rtol=2e-4, atol=1e-6 * scale)


def test_the_nlp_is_finite_where_its_iterates_can_go():
    """Jacobian of the NLP's rows over its whole box, including R below d/2 (where the tie, not
    the model, is violated) and theta_m at pi: finite everywhere."""
    study = member(SLOT_MILLING[0], m_max=8, n_max=8)
    problem = SizingProblem(study)
    nlp = problem._nlp
    jac = ca.Function("nlp_jacobian", [nlp["x"], nlp["p"]], [ca.jacobian(nlp["g"], nlp["x"]), ca.gradient(nlp["f"], nlp["x"])])
    rng = np.random.default_rng(1)
    lbz, ubz = problem.bounds()
    w = np.ones(len(problem.objectives))
    for _ in range(200):
        z = lbz + rng.random(len(lbz)) * (ubz - lbz)
        if rng.random() < 0.3:
            z[problem._tie_columns[0]] = ubz[problem._tie_columns[0]]  # slot milling
        J, grad = jac(z, np.concatenate([problem.p0, w]))
        assert np.all(np.isfinite(np.array(J))) and np.all(np.isfinite(np.array(grad)))


# ---------------------------------------------------------- failed solves are not infeasible

class _Failing:
    """Wraps SizingProblem.solve: solves matching `when(kw, solution)` end as an iteration limit
    (and a Newton-alone re-solve matching it does not verify, so the solve after it fails)."""

    def __init__(self, problem, when):
        self.problem, self.when, self.real, self.real_newton = problem, when, problem.solve, problem.newton_solve
        self.failed = 0

    def __call__(self, weights, **kw):
        sol = self.real(weights, **kw)
        if self.when(kw, sol):
            self.failed += 1
            sol.success, sol.status = False, "Maximum_Iterations_Exceeded"
        return sol

    def newton(self, weights, start, **kw):
        sol = self.real_newton(weights, start, **kw)
        return None if sol is not None and self.when({**kw, "start": start}, sol) else sol


def _fail(monkeypatch, problem, when) -> _Failing:
    failing = _Failing(problem, when)
    monkeypatch.setattr(problem, "solve", failing)
    monkeypatch.setattr(problem, "newton_solve", failing.newton)
    return failing


def _relaxations(kw, sol):
    return bool(kw.get("box"))


def test_a_node_that_fails_is_split_not_pruned(monkeypatch):
    """Every relaxation fails (not as infeasible): branch-and-bound must still reach the optimum
    by splitting down to the integer choices, which solve."""
    study = member(SLOT_MILLING[1], m_max=6, n_max=6)
    expected = brute_force(study).value
    problem = SizingProblem(study, study.objective[:1])
    failing = _fail(monkeypatch, problem, _relaxations)
    result = branch_and_bound(problem, {"mass": 1.0})
    assert failing.failed > 0 and result.solution is not None and not result.unresolved
    scale = problem.objective_scale[0]
    assert result.solution.f * scale == pytest.approx(expected, rel=2e-6)


def test_an_integer_choice_no_start_solves_is_counted(monkeypatch):
    study = member(SLOT_MILLING[1], m_max=6, n_max=6)
    reference = brute_force(study)
    problem = SizingProblem(study, study.objective[:1])
    best = reference.integers
    def at_best(kw, sol):  # the choice's own solve, or a relaxation that lands on it exactly
        on = all(abs(problem.value(sol.z, k) - v) < 1e-9 for k, v in best.items())
        return kw.get("fixed") == best or on

    _fail(monkeypatch, problem, at_best)
    result = branch_and_bound(problem, {"mass": 1.0})
    assert best in result.unresolved
    assert result.solution is not None and result.integers != best


def test_a_failed_cold_start_is_retried_from_other_drums(monkeypatch):
    study = member(SLOT_MILLING[1], m_max=6, n_max=6)
    problem = SizingProblem(study, study.objective[:1])
    failing = _fail(monkeypatch, problem, lambda kw, sol: kw.get("start") is None)
    result = branch_and_bound(problem, {"mass": 1.0})
    assert failing.failed >= 1 and result.retried >= 1 and result.solution is not None
    assert result.solution.f * problem.objective_scale[0] == pytest.approx(brute_force(study).value, rel=2e-6)


def test_a_node_inside_a_box_found_infeasible_is_not_solved_again():
    """A search's trees overlap; a box inside one the search found infeasible is infeasible
    (each of these boxes is, by a solve of its own), and is not solved again."""
    from trenchopt.sizing.integer import INFEASIBLE, IntegerOptimum, _Nodes

    from sizing_studies import reference

    problem = SizingProblem(reference(), ("mass",))
    inner = [{"m": (1, 2), "n": (1, 3)}, {"m": (2, 3), "n": (1, 1), "R": (0.2, 0.3)}]
    for box in inner:  # the reference: each is infeasible on its own
        assert problem.solve({"mass": 1.0}, box=box).status == INFEASIBLE
    record = IntegerOptimum(None, {})
    node = _Nodes(problem, record, weights={"mass": 1.0})
    assert node(None, box={"m": (1, 3), "n": (1, 3)}).status == INFEASIBLE
    solves = record.solves
    for box in inner:
        assert node(None, box=box).status == INFEASIBLE
    assert node(None, fixed={"m": 3, "n": 2}).status == INFEASIBLE
    assert record.solves == solves  # none solved again
    assert node(None, box={"m": (1, 15), "n": (2, 20)}).success  # not inside: solved (and feasible)
    assert record.solves > solves


def test_a_child_newton_cannot_take_is_proven_infeasible_by_the_elastic_problem_alone():
    """A child of branch-and-bound that Newton does not verify from its parent's solution is
    checked by the elastic problem first (by the compiled interior point, from the parent's
    point): an infeasible child costs that one solve (no Ipopt solve that fails first); a
    feasible one then the solve it always had, Ipopt from the parent's point, to its optimum (a
    cold solve's, to 1e-8)."""
    from trenchopt.sizing.integer import INFEASIBLE, IntegerOptimum, solve_node
    from trenchopt.sizing.problem import INTERIOR_STATUS

    from sizing_studies import reference

    problem = SizingProblem(reference(), ("mass",))
    parent = problem.solve({"mass": 1.0})
    infeasible, feasible = {"m": (1, 2), "n": (1, 3)}, {"m": (1, 9), "n": (12, 20)}
    assert problem.solve({"mass": 1.0}, box=infeasible).status == INFEASIBLE  # the reference, cold
    record = IntegerOptimum(None, {})
    child = solve_node(problem, record, parent, elastic_first=True, weights={"mass": 1.0}, box=infeasible)
    assert child.status == INFEASIBLE and not child.success
    assert record.solves == 1 and INFEASIBLE not in record.statuses  # the elastic solve alone
    assert problem.newton_solve({"mass": 1.0}, parent, box=feasible) is None  # the path under test
    cold = problem.solve({"mass": 1.0}, box=feasible)
    record = IntegerOptimum(None, {})
    child = solve_node(problem, record, parent, elastic_first=True, weights={"mass": 1.0}, box=feasible)
    assert cold.success and child.success and child.f == pytest.approx(cold.f, rel=1e-8)
    assert record.solves == 2 and record.statuses == {INTERIOR_STATUS: 1, "Solve_Succeeded": 1}  # check, Ipopt


def test_a_relaxation_on_an_integer_choice_is_its_optimum_where_it_meets_its_first_order_conditions():
    """A relaxation whose integers lie within INTEGRAL of a choice, put on them exactly, is the
    choice's optimum where it meets the choice's first-order conditions (no solve at the
    choice). The case of the reference optimum's second stage: the least T_act within a sliver
    of the least mass, relaxed on a box whose corner is the choice, lands 5e-8 off it; against
    Ipopt's own solve of that stage at the choice. A point that does not meet them is refused."""
    from dataclasses import replace

    from trenchopt.sizing.integer import IntegerOptimum, _Nodes, _stationary_at

    from sizing_studies import reference

    problem = SizingProblem(reference(), ("mass", "T_act"))
    choice = {"m": 15, "n": 10}
    least = problem.solve({"mass": 1.0}, fixed=choice)
    eps = {"mass": least.f * problem.objective_scale[0] * (1 + 1e-8)}
    relaxed = problem.solve({"T_act": 1.0}, box={"m": (1, 15), "n": (1, 10)}, eps=eps, start=least, sliver=True)
    off = [abs(problem.value(relaxed.z, k) - v) for k, v in choice.items()]
    assert relaxed.success and all(0 < d <= 1e-6 for d in off)  # within INTEGRAL, not on the choice
    own = problem.solve({"T_act": 1.0}, fixed=choice, eps=eps, start=relaxed, sliver=True)
    record = IntegerOptimum(None, {})
    node = _Nodes(problem, record, weights={"T_act": 1.0})
    found = _stationary_at(problem, node, record, relaxed, choice, {"T_act": 1.0}, eps)
    assert found is not None and record.solves == 1 and node.feasible == [found]
    assert own.success and found.f == pytest.approx(own.f, rel=1e-8)
    assert all(problem.value(found.z, k) == v for k, v in choice.items())
    cold = replace(own, z=problem.start_from(choice).z)
    assert _stationary_at(problem, node, IntegerOptimum(None, {}), cold, choice, {"T_act": 1.0}, eps) is None


@pytest.mark.parametrize("seed", [3, 9])
def test_an_interval_of_r_whose_root_fails_is_still_searched(monkeypatch, seed):
    """The root in the interval of R that holds the optimum fails without proving anything: the
    search still finds the brute force's optimum (the cold start on the whole range covers the
    interval), and counts nothing as unresolved."""
    from trenchopt.sizing.integer import r_regions

    study = member(seed, m_max=6, n_max=6)
    expected = brute_force(study)
    problem = SizingProblem(study, study.objective[:1])
    plain = branch_and_bound(problem, {"mass": 1.0})  # which interval holds the optimum
    R = plain.solution.z[problem.index("R")] * problem.scale[problem.index("R")]
    region = next(r for r in r_regions(problem) if r[0] <= R <= r[1])
    whole = {k: (study.variables[k].lower, study.variables[k].upper) for k in ("m", "n")}

    def its_root(kw, sol):
        box = kw.get("box") or {}
        return box.get("R") == region and all(box.get(k) == v for k, v in whole.items()) and not kw.get("elastic")

    failing = _fail(monkeypatch, problem, its_root)
    result = branch_and_bound(problem, {"mass": 1.0})
    assert failing.failed >= 1 and not result.unresolved
    assert result.solution.f * problem.objective_scale[0] == pytest.approx(expected.value, rel=2e-6)
    assert result.integers == expected.integers
