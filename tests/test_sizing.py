"""Sizing: exact integer optima against brute force, constraints re-checked with analyze,
elasticities against finite differences of re-solved optima, infeasibility diagnosis."""
from __future__ import annotations

import json
import math

import pytest

from trenchopt import analyze
from trenchopt.cli import main
from trenchopt.sizing.problem import SizingProblem
from trenchopt.sizing.solve import check, optimize

from sizing_studies import REFERENCE, counted_solves, given_law, least_power, reference

G = 9.80665


@pytest.fixture(scope="module")
def ref_result():
    return optimize(reference())


def _analyze_design(study, result):
    inputs = {k: v for k, v in study.parameters.items() if k != "T_act"}
    inputs.update({k: v for k, v in result.design.items() if k != "T_act"})
    inputs["law"] = study.law
    return analyze(inputs)


def test_reference_optimum_passes_every_constraint_when_reanalyzed(ref_result):
    """Re-evaluate the optimum through the public analyze() and check sizing.md's constraints
    written out here independently (tolerance: Ipopt's, 1e-6 relative)."""
    study, r = reference(), ref_result
    assert r.status == "optimal"
    assert r.design["m"] == int(r.design["m"]) and r.design["n"] == int(r.design["n"])
    o = _analyze_design(study, r)
    lim = study.limits
    tol = 1e-6
    L = study.parameters["L_track"]
    assert o["H"] <= o["D_p"] * (1 + tol)
    assert o["W"] - o["B_T"] - o["V"] > 0
    assert o["V"] <= lim["V_down_max"] * (1 + tol) and -o["V"] <= lim["V_up_max"] * (1 + tol)
    M_p = (o["W_v"] - o["B_v"]) * r.design["X1"] + (o["W_r"] - o["B_r"] - o["V"]) * (L / 2 + 0.5 + r.design["R"]) \
        - o["H"] * (r.design["R"] - 0.3)
    assert abs(M_p / (o["W"] - o["B_T"] - o["V"])) <= L / 6 * (1 + tol)
    assert o["E_s"] <= lim["E_s_max"] * (1 + tol)
    assert o["T"] + r.design["R"] * o["f_theta_max"] <= r.design["T_act"] * (1 + tol)
    assert o["P_T"] <= lim["P_max"] * (1 + tol)
    assert 2 * math.pi * r.design["R"] * r.design["f"] <= lim["u_t_max"] * (1 + tol)
    assert max(o["f_theta_max"], o["f_R_max"]) <= lim["f_rating"] * (1 + tol)
    assert o["l_max"] <= lim["h"] * (1 + tol)
    assert lim["s_min_ratio"] * (1 - tol) <= o["s_over_l_max"] <= lim["s_max_ratio"] * (1 + tol)
    assert r.design["U"] * r.design["B"] * 0.3 >= lim["vdot_required"] * (1 - tol)
    assert r.design["B"] >= lim["B_min"] * (1 - tol)
    assert o["N_a"] >= lim["N_a_min"] * (1 - tol)
    M_r = study.parameters["rho_r_eq"] * math.pi * r.design["R"] ** 2 * r.design["B"]
    ballast = r.design["mass"] - study.parameters["M_v0"] - M_r
    assert -1e-3 <= ballast <= lim["M_b_max"] * (1 + tol)
    assert 0.3 <= 2 * r.design["R"]


def test_reference_optimum_binds_what_sizing_md_says(ref_result):
    """sizing.md: with the specific-energy law at 0.02 m^3/s drawbar pull and tip speed bind."""
    active = set(ref_result.active)
    assert {"drawbar_pull", "tip_speed", "production"} <= active
    assert ref_result.constraint("power").rel_margin < 0.15  # power near its limit


def _brute_force(study):
    return optimize(study, method="enumerate")


def _assert_same_optimum(bnb, brute):
    assert bnb.status == brute.status == "optimal"
    for name in bnb.objective:
        a, b = bnb.objective_values[name], brute.objective_values[name]
        assert a == pytest.approx(b, rel=2e-6, abs=1e-6), name


@pytest.mark.slow
def test_branch_and_bound_equals_brute_force_reference(ref_result):
    _assert_same_optimum(ref_result, _brute_force(reference()))


@pytest.mark.parametrize("make", [given_law, least_power], ids=["given_law", "least_power"])
def test_branch_and_bound_equals_brute_force(make):
    study = make()
    _assert_same_optimum(optimize(study), _brute_force(study))


def test_given_law_optimum_sits_on_bounds():
    """sizing.md: with the given law at the paper's rate the optimum sits on its bounds
    (smallest drum, fastest rotation, no ballast) and the law rewards removing rings."""
    r = optimize(given_law())
    assert r.design["f"] == pytest.approx(190 / 60, rel=1e-6)
    assert r.outputs["M_b"] == pytest.approx(0.0, abs=1.0)


def _resolve_mass(problem, integers, start, param, factor):
    p = problem.p0.copy()
    p[problem.param_names.index(param)] *= factor
    sol = problem.solve({"mass": 1.0}, fixed=integers, params=p, start=start)
    assert sol.success, sol.status
    return sol.f * problem.objective_scale[problem.objectives.index("mass")]


@pytest.mark.parametrize("param", ["C_T", "vdot_required", "u_t_max", "e_c", "M_v0", "K"])
def test_elasticities_match_finite_differences_of_resolved_optima(ref_result, param):
    study = reference()
    problem = SizingProblem(study)
    integers = {"m": ref_result.design["m"], "n": ref_result.design["n"]}
    start = problem.solve({"mass": 1.0}, fixed=integers)
    h = 1e-4
    up = _resolve_mass(problem, integers, start, param, 1 + h)
    down = _resolve_mass(problem, integers, start, param, 1 - h)
    fd = (math.log(up) - math.log(down)) / (math.log(1 + h) - math.log(1 - h))
    rows = [c for c in ref_result.constraints if c.limit_param == param]
    exact = rows[0].elasticity if rows else ref_result.sensitivities.get(param, 0.0)
    assert exact == pytest.approx(fd, rel=2e-3, abs=1e-6)


def test_same_inputs_same_outputs():
    a, b = optimize(reference()).to_dict(), optimize(reference()).to_dict()
    for d in (a, b):
        d.pop("solver")
    assert a == b


def test_problem_is_built_once_and_reused():
    problem = SizingProblem(reference())
    first = problem.solve({"mass": 1.0}, fixed={"m": 10, "n": 8})
    p = problem.p0.copy()
    p[problem.param_names.index("C_T")] = 0.5
    problem.solve({"mass": 1.0}, fixed={"m": 9, "n": 8}, params=p, start=first)
    newton = problem._newton
    problem.solve({"T_act": 1.0}, fixed={"m": 10, "n": 8}, eps={"mass": 1e5}, start=first)
    problem.solve({"mass": 1.0}, fixed={"m": 9, "n": 7}, params=p, start=None)
    # one cold Ipopt instance (a warm-start one only with Newton off), one Newton KKT system
    assert list(problem._solvers) == [(False, False, None)] and problem._newton is newton is not None


def test_a_study_sized_again_reuses_its_nlp_and_a_changed_one_gets_its_own():
    """optimize keeps each study's NLP (sizing.problem.built): the same study again is the same
    NLP and the same optimum as from a new one; a study that differs in one value (C_T, or a
    parameter changed in place in its dict) gets an NLP of its own, and its optimum is the one
    a newly built NLP gives: nothing sized before it shows in its result."""
    from trenchopt.sizing.problem import built, clear_built

    clear_built()
    study = reference()
    assert built(study) is built(reference())
    changed = study.fix("C_T", 0.5)
    assert built(changed) is not built(study)
    fresh = optimize(changed, problem=SizingProblem(changed))
    again = optimize(changed)
    assert again.objective_values == pytest.approx(fresh.objective_values, rel=1e-9)
    edited = reference()
    edited.parameters["C_T"] = 0.5  # a notebook editing the mapping in place
    assert built(edited) is not built(reference())
    # ... after it was sized: the NLP kept for its old content is not edited with it
    original = reference().parameters["C_T"]
    sized = reference()
    built(sized)
    sized.parameters["C_T"] = 0.5
    assert built(reference()).study.parameters["C_T"] == original
    clear_built()


def test_threads_sizing_one_study_at_once_each_have_their_own_nlp(ref_result):
    """An NLP's solves share their memory (Ipopt's and Newton's buffers): two threads of one
    process (a Dask worker with two threads) sizing the same study at once each get an NLP of
    their own, and the optimum the serial run gets (the reference result)."""
    from concurrent.futures import ThreadPoolExecutor

    from trenchopt.sizing.problem import built

    study = reference()
    with ThreadPoolExecutor(2) as pool:
        nlps = list(pool.map(lambda _: id(built(study)), range(2)))
        results = list(pool.map(lambda _: optimize(study), range(4)))
    assert id(built(study)) not in nlps  # the main thread's is its own too
    for r in results:
        assert r.objective_values == pytest.approx(ref_result.objective_values, rel=1e-9)
        assert r.design == pytest.approx(ref_result.design, rel=1e-7)


def test_constraint_table_fields_and_json(ref_result):
    data = json.loads(ref_result.to_json())
    row = data["constraints"][0]
    assert set(row) >= {"name", "value", "limit", "margin", "rel_margin", "active", "multiplier", "elasticity"}
    frame = ref_result.to_frame()
    assert "drawbar_pull" in frame.index and frame.loc["drawbar_pull", "active"]
    assert all(c.margin >= -1e-6 * max(abs(c.limit), 1.0) for c in ref_result.constraints)
    text = str(ref_result)
    assert text.index("Constraints") < text.index("drawbar_pull") < text.index("ground_contact")


def test_infeasible_study_is_diagnosed_with_the_relaxation_that_cures_it():
    study = reference().fix("C_T", 0.3).with_limits(M_b_max="1 t")
    r = optimize(study)
    assert r.status == "infeasible" and not r.success
    drawbar = next(d for d in r.diagnosis if d.name == "drawbar_pull")
    assert "needs C_T >=" in drawbar.hint and "more ballast" in drawbar.hint
    # independent check: the C_T it says is needed makes the study feasible, a little less does not
    assert optimize(study.fix("C_T", drawbar.needed * 1.001)).status == "optimal"
    assert optimize(study.fix("C_T", drawbar.needed * 0.99)).status == "infeasible"


def test_cli_optimize_and_exit_codes(capsys):
    assert main(["optimize", str(REFERENCE), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "optimal" and data["design"]["m"] == int(data["design"]["m"])
    assert main(["optimize", str(REFERENCE), "--set", "C_T=0.3", "--set", "M_b_max=1t"]) == 3
    out = capsys.readouterr()
    assert "drawbar_pull" in out.out and "Traceback" not in out.err


def test_check_reports_the_paper_machine_failing_drawbar_pull(capsys):
    design = dict(R="250mm", B="0.5m", m=10, n=10, U="0.083 m/s", f="60rpm", mass="30t", T_act="30 kN*m", X1=0)
    r = check(reference().fix("vdot_required", 0.01245), design)
    assert r.status == "infeasible"
    c = r.constraint("drawbar_pull")
    assert c.value > c.limit and c.margin < 0
    args = ["check", str(REFERENCE)] + [a for k, v in design.items() for a in ("--set", f"{k}={v}")]
    assert main(args + ["--set", "vdot_required=0.01245"]) == 3
    assert "drawbar_pull" in capsys.readouterr().out
    assert main(args[:-2]) == 2  # X1 not set: bad input
    assert "X1" in capsys.readouterr().err


def test_a_constraint_switched_off_in_python(ref_result):
    """Without drawbar pull the carrier needs no ballast for traction: the least mass can only
    fall, and the row is gone from the table; geometry cannot be switched off."""
    from trenchopt.errors import InputError

    r = optimize(reference().without("drawbar_pull"))
    assert r.status == "optimal" and "drawbar_pull" not in {c.name for c in r.constraints}
    assert r.objective_values["mass"] < ref_result.objective_values["mass"]
    assert r.outputs["M_b"] == pytest.approx(0.0, abs=1.0)
    with pytest.raises(InputError, match="geometry"):
        reference().without("slot_depth")


def test_a_warm_node_solve_stopped_at_its_limit_gives_the_unlimited_verdict(monkeypatch):
    """solve_node limits a solve from a start to WARM_ITERATIONS; the elastic problem decides a
    stopped node. Here the limit is 3, so that every Ipopt solve is stopped: an infeasible
    choice (m, n = 1, 1 or 2, 3) is still infeasible, sooner than Ipopt proves it, and a feasible
    one (10, 8) is solved again without the limit to the very point the unlimited solve finds."""
    import numpy as np

    from trenchopt.sizing import integer

    problem = SizingProblem(reference())
    start = problem.solve({"mass": 1.0}, fixed={"m": 11, "n": 12})
    # the limit is Ipopt's: the compiled interior point, which takes the feasible choice first, off
    monkeypatch.setattr(problem, "_interior_from", lambda *args, **kw: None)
    for fixed, feasible in (({"m": 1, "n": 1}, False), ({"m": 2, "n": 3}, False), ({"m": 10, "n": 8}, True)):
        found = {}
        for limit in (None, 3):
            monkeypatch.setattr(integer, "WARM_ITERATIONS", limit)
            record = integer.IntegerOptimum(None, {})
            found[limit] = (integer.solve_node(problem, record, start, weights={"mass": 1.0}, fixed=fixed), record)
        (full, full_record), (limited, limited_record) = found[None], found[3]
        assert limited_record.statuses[integer.ITERATION_LIMIT] == 1  # it was stopped
        assert limited.success is full.success is feasible
        if feasible:
            assert np.array_equal(limited.z, full.z) and limited.f == full.f
        else:
            assert full.status == limited.status == integer.INFEASIBLE
            assert limited_record.iterations < full_record.iterations


def test_every_solve_is_counted_with_its_status(monkeypatch):
    """The solver statistics count each solve once with its status, the lexicographic polish and
    the first objective's re-solve included, and an infeasible study's diagnosis (a reviewer
    adds the statuses up to the solves): against the solves counted independently."""
    calls = counted_solves(monkeypatch)
    for study in (reference(), reference().with_limits(vdot_required=0.05)):
        calls.clear()
        result = optimize(study)
        assert result.status == ("optimal" if study.limits["vdot_required"] != 0.05 else "infeasible")
        assert result.solver["solves"] == len(calls) > 0
        assert sum(result.solver["statuses"].values()) == len(calls)


def test_a_diagnosis_that_runs_its_own_elastic_search_counts_it(monkeypatch):
    """diagnose without the search's elastic result runs the elastic search itself: its solves,
    statuses and nodes are added, against the calls of SizingProblem.solve."""
    from trenchopt.sizing.integer import branch_and_bound
    from trenchopt.sizing.relax import diagnose

    study = reference().with_limits(vdot_required=0.05)
    problem = SizingProblem(study)
    failed = branch_and_bound(problem, {"mass": 1.0})
    assert failed.infeasible
    before = {"method": "branch_and_bound", "nodes": 0, "statuses": {}}
    failed.add_to(before)
    calls = counted_solves(monkeypatch)
    result = diagnose(problem, study, "branch_and_bound", before, failed)
    assert result.status == "infeasible"
    assert result.solver["solves"] == failed.solves + len(calls)
    assert sum(result.solver["statuses"].values()) == result.solver["solves"]
    assert result.solver["nodes"] > 0 and before["solves"] == failed.solves  # the caller's dict untouched
