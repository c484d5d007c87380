"""The reliability of a held design, against independent references: the lognormal tail (a row
linear in e_c), OpenTURNS' own FORM on the same limit state and distributions, Monte Carlo for
FORM on rows that are linear in standard space, nested Gauss-Hermite quadrature for SALib's
Sobol' indices, finite differences for the exact derivatives, and exact identities."""
from __future__ import annotations

import copy
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from numpy.polynomial.hermite_e import hermegauss
from scipy import stats
from scipy.special import ndtr, ndtri

from trenchopt.errors import InputError
from trenchopt.sizing.solve import optimize
from trenchopt.study import Study
from trenchopt.uncertainty import reliability
from trenchopt.uncertainty.form import Form
from trenchopt.uncertainty.limit_state import HeldDesign
from trenchopt.uncertainty.sampling import sample_failures

from sizing_studies import REFERENCE, reference_data

S_EC = math.sqrt(math.log1p(0.2**2))  # the reference e_c: lognormal, median 12 MJ/m^3, cov 0.2


def without_uncertain(data: dict) -> dict:
    """The reference study's data without [uncertain], nor the front that needs it."""
    del data["uncertain"]
    data["pareto"]["front"] = [f for f in data["pareto"]["front"] if not any(o.startswith("beta:")
                                                                             for o in f["objectives"])]
    return data


def _study(uncertain: dict | None) -> Study:
    data = copy.deepcopy(reference_data())
    if uncertain is None:
        without_uncertain(data)
    else:
        data["uncertain"] = uncertain
    return Study.from_dict(data)


@pytest.fixture(scope="module")
def study():
    return Study.from_toml(REFERENCE)


@pytest.fixture(scope="module")
def optimum(study):
    return optimize(study)


@pytest.fixture(scope="module")
def mc(study, optimum):
    """10^6 pseudo-random samples of the reference optimum (Clopper-Pearson intervals)."""
    return reliability(study, optimum, samples=10**6, method="mc", sobol=False)


def _row(held: HeldDesign, name: str) -> int:
    return held.row_names.index(name)


# -- sampling against an exact probability --------------------------------------------------------
def test_drive_torque_against_the_lognormal_tail(study, optimum):
    """With T_act raised by 30 %, drive_torque fails when e_c*c > T_act (T + R f_theta_max is
    linear in e_c under the specific-energy law): pf is the lognormal's tail, exactly. QMC's and
    MC's intervals hold it, and FORM's beta is its normal quantile (a monotone function of one
    input has a plane as its limit state in standard space)."""
    design = {**optimum.design, "T_act": 1.3 * optimum.design["T_act"]}
    held = HeldDesign(study, design)
    i = _row(held, "drive_torque")
    c = held.nominal_value[i] / study.parameters["e_c"]
    threshold = (design["T_act"] + held.tolerance[i]) / c
    exact = stats.lognorm(S_EC, scale=12e6).sf(threshold)
    assert 0.05 < exact < 0.15
    qmc = sample_failures(held, 10**6, "qmc").rows[i]
    assert qmc.low <= exact <= qmc.high and qmc.high - qmc.low < 2e-3
    mc = sample_failures(held, 2 * 10**5, "mc", seed=7).rows[i]
    assert mc.low <= exact <= mc.high
    form = Form(held).row(i)
    assert form.kind == "beta"
    assert form.beta == pytest.approx(math.log(threshold / 12e6) / S_EC, rel=1e-7)
    assert form.design_point["e_c"] == pytest.approx(threshold, rel=1e-8)
    assert form.importance["e_c"] == pytest.approx(1.0, abs=1e-9)


def test_inverse_form_is_forms_inverse(study, optimum):
    """The performance-measure problem at beta_target = FORM's beta of a row gives back that
    row's limit (violation = its tolerance) at FORM's design point; for drive torque, linear in
    e_c, the worst point on the ball is e_c = median exp(s beta) exactly."""
    design = {**optimum.design, "T_act": 1.3 * optimum.design["T_act"], "mass": optimum.design["mass"] + 2000.0}
    held = HeldDesign(study, design)
    form = Form(held)
    for name in ("drive_torque", "drawbar_pull", "power"):
        i = _row(held, name)
        direct = form.row(i)
        inverse = form.performance(i, direct.beta)
        assert inverse.violation == pytest.approx(held.tolerance[i], abs=1e-6 * held.scale[i]), name
        for k, v in direct.design_point.items():
            assert inverse.design_point[k] == pytest.approx(v, rel=1e-5, abs=1e-9), (name, k)
    worst = form.performance(_row(held, "drive_torque"), 2.0)
    assert worst.design_point["e_c"] == pytest.approx(12e6 * math.exp(S_EC * 2.0), rel=1e-9)
    with pytest.raises(InputError, match="^beta_target=9"):
        form.performance(0, 9)


def test_an_interrupt_casadi_swallowed_in_a_form_solve_is_raised_not_a_solver_failure(study, optimum):
    """FORM's and inverse FORM's Ipopt solves go through interrupts.call_solver: an interrupt
    CasADi swallowed (Ipopt then ends 'NonIpopt_Exception_Thrown', which a reliable sizing
    reported as a solver failure, exit 4, at 1 of 14 random Ctrl-Cs of the command line) is
    raised as the KeyboardInterrupt it was; the next solve runs as before."""
    from trenchopt import interrupts

    from trenchopt.uncertainty.form import CONVERGED

    held = HeldDesign(study, optimum.design)
    form, i = Form(held), _row(held, "drawbar_pull")
    for solve, solved in ((lambda: form.row(i), lambda row: row.kind == "beta" and row.solver_status in CONVERGED),
                          (lambda: form.performance(i, 2.0), lambda point: point.status in CONVERGED)):
        interrupts._pending = True  # what the handler records where CasADi's frame was interrupted
        with pytest.raises(KeyboardInterrupt):
            solve()
        assert solved(solve())


def test_system_is_the_union_of_rows(study, optimum):
    """With e_c the only uncertain input every failing row fails above a threshold of e_c, so the
    rows' failure sets are nested and any-row-fails is the row that fails most, sample by sample."""
    s = _study({"e_c": {"distribution": "lognormal", "median": "12 MJ/m^3", "cov": 0.2}})
    result = sample_failures(HeldDesign(s, optimum.design), 2 * 10**5, "mc")
    counts = [e.failures for e in result.rows]
    assert result.system.failures == max(counts) and sum(c > 0 for c in counts) >= 3


def test_a_design_that_fails_at_the_nominal_inputs(study):
    """The Table 1 machine ([compare]) fails drawbar pull at C_T = 0.43, and production (it cuts
    at the paper's 0.01245 m^3/s) whatever the inputs. With C_T uniform on [0.3, 1.0] drawbar pull
    holds above C_T* = (H - tol)/(W - B_T - V): pf = (C_T* - 0.3)/0.7 exactly; the system fails
    always, and with the production limit lowered to the machine's rate, exactly as drawbar pull
    does (no other row depends on C_T)."""
    s = _study({"C_T": {"distribution": "uniform", "lower": 0.3, "upper": 1.0}})
    label, design = study.compare
    for limit in (None, 0.01245):
        held = HeldDesign(s if limit is None else s.with_limits(vdot_required=limit), design)
        i, p = _row(held, "drawbar_pull"), _row(held, "production")
        assert held.nominal_violation[i] > held.tolerance[i] and sum(held.depends) == 1
        ns = held.namespace({})
        c_star = (ns["H"] - held.tolerance[i]) / (ns["W"] - ns["B_T"] - ns["V"])
        exact = (c_star - 0.3) / 0.7
        assert 0.3 < exact < 0.9
        for method in ("qmc", "mc"):
            r = sample_failures(held, 10**5, method)
            e = r.rows[i]
            assert e.failures <= e.samples and e.low <= exact <= e.high, (method, e, exact)
            if limit is None:
                assert r.rows[p].pf == 1.0 and r.system.failures == r.system.samples
            else:
                assert r.rows[p].failures == 0 and r.system.failures == e.failures
    form = Form(held).row(i)
    assert form.beta == pytest.approx(-ndtri(exact), rel=1e-7) and form.beta < 0


def test_issue_example_probabilities(optimum):
    """The issue's measurement (C_T ~ normal(0.43, 0.05), e_c ~ lognormal(12 MJ/m^3, cov 0.2),
    10^6 samples): drawbar pull 0.51, drive torque 0.50, power 0.31, some row 0.59."""
    s = _study({"C_T": {"distribution": "normal", "mean": 0.43, "sd": 0.05},
                "e_c": {"distribution": "lognormal", "median": "12 MJ/m^3", "cov": 0.2}})
    r = sample_failures(HeldDesign(s, optimum.design), 10**6, "qmc")
    by = dict(zip(HeldDesign(s, optimum.design).row_names, r.rows))
    assert round(by["drawbar_pull"].pf, 2) == 0.51
    assert round(by["drive_torque"].pf, 2) == 0.50
    assert round(by["power"].pf, 2) == 0.31
    assert round(r.system.pf, 2) == 0.59


# -- FORM ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("row", ["specific_energy", "power", "drive_torque"])
def test_form_inside_the_monte_carlo_interval(mc, row):
    """Rows driven by e_c alone (alpha^2(e_c) ~ 1) have a limit state that is a plane in standard
    space: Phi(-beta) must fall inside Monte Carlo's 95 % interval."""
    r = mc.row(row)
    assert r.form.kind == "beta" and r.form.importance["e_c"] > 0.99
    assert r.probability.low <= r.form.pf <= r.probability.high, (r.form.pf, r.probability)


def test_form_with_a_negative_beta_against_the_exact_quantile(optimum):
    """C_T ~ normal(0.40, 0.05) alone: the design (on its limit at C_T = 0.43) fails at the median,
    so beta < 0; drawbar pull fails for C_T < C_T* = (H - tol)/(W - B_T - V), exactly
    pf = F(C_T*), and the interval of the sampled pf holds it."""
    s = _study({"C_T": {"distribution": "normal", "mean": 0.40, "sd": 0.05}})
    held = HeldDesign(s, optimum.design)
    i = _row(held, "drawbar_pull")
    ns = held.namespace({})
    c_star = (ns["H"] - held.tolerance[i]) / (ns["W"] - ns["B_T"] - ns["V"])
    truncated = stats.truncnorm((0.0 - 0.40) / 0.05, np.inf, loc=0.40, scale=0.05)
    pf = truncated.cdf(c_star)
    form = Form(held).row(i)
    assert form.kind == "beta" and form.beta < 0
    assert form.beta == pytest.approx(-ndtri(pf), rel=1e-7)
    assert form.design_point["C_T"] == pytest.approx(c_star, rel=1e-9)
    e = sample_failures(held, 2 * 10**5, "qmc").rows[i]
    assert e.low <= pf <= e.high


def test_rows_that_cannot_fail_or_always_fail(optimum):
    """Within the support: C_T uniform on [0.43, 0.6] and 1 t more ballast, drawbar pull cannot
    fail; on [0.2, 0.42] it always fails (no safe point); tip speed does not depend on C_T."""
    design = {**optimum.design, "mass": optimum.design["mass"] + 1000.0}
    safe = HeldDesign(_study({"C_T": {"distribution": "uniform", "lower": 0.43, "upper": 0.6}}), design)
    i = _row(safe, "drawbar_pull")
    form = Form(safe)
    assert form.row(i).kind == "no_failure_point" and "cannot fail" in form.row(i).text
    assert sample_failures(safe, 10**4, "mc").rows[i].failures == 0
    tip = form.row(_row(safe, "tip_speed"))
    assert tip.kind == "independent" and tip.beta is None
    doomed = HeldDesign(_study({"C_T": {"distribution": "uniform", "lower": 0.2, "upper": 0.42}}), optimum.design)
    verdict = Form(doomed).row(i)
    assert verdict.kind == "no_failure_point" and "fails almost surely" in verdict.text
    assert sample_failures(doomed, 10**4, "mc").rows[i].pf == 1.0


def _ot_marginal(ot, spec: dict):
    """An OpenTURNS marginal from a [uncertain] entry in SI (built from the entry, not from ours)."""
    kind = spec["distribution"]
    lower, upper = spec.get("lower"), spec.get("upper")
    if kind == "uniform":
        return ot.Uniform(spec["lower"], spec["upper"])
    if kind == "normal":
        base = ot.Normal(spec["mean"], spec["sd"])
        lower = 0.0 if lower is None else lower  # C_T and K: the valid range starts at 0
    else:
        s = math.sqrt(math.log1p(spec["cov"] ** 2))
        median = spec["median"] if "median" in spec else spec["mean"] / math.sqrt(1 + spec["cov"] ** 2)
        base = ot.LogNormal(math.log(median), s, 0.0)
        if lower is None and upper is None:
            return base
        lower = 0.0 if lower is None else lower
    if upper is None:
        return ot.TruncatedDistribution(base, lower, ot.TruncatedDistribution.LOWER)
    return ot.TruncatedDistribution(base, lower, upper)


def openturns_event(held: HeldDesign, row: str, table: dict, hessian: bool = False):
    """(openturns, the event "row fails" on OpenTURNS' own joint distribution of `table`, the
    marginals' medians, the input names): a PythonFunction of model.evaluate on floats with
    finite-difference gradient (and Hessian, for SORM)."""
    ot = pytest.importorskip("openturns")
    names = [k for k in table if k != "correlation"]
    i = _row(held, row)

    def limit_state(x):
        ns = held.namespace({k: float(v) for k, v in zip(names, x)})
        return [(float(held.rows[i].violation(ns)) - held.tolerance[i]) / held.scale[i]]

    function = ot.PythonFunction(len(names), 1, limit_state)
    marginals = [_ot_marginal(ot, table[k]) for k in names]
    median = [m.computeQuantile(0.5)[0] for m in marginals]
    function.setGradient(ot.CenteredFiniteDifferenceGradient([1e-6 * abs(m) for m in median],
                                                             function.getEvaluation()))
    if hessian:
        function.setHessian(ot.CenteredFiniteDifferenceHessian([1e-4 * abs(m) for m in median],
                                                               function.getEvaluation()))
    R = ot.CorrelationMatrix(len(names))
    for pair in table.get("correlation", []):
        a, b = names.index(pair["inputs"][0]), names.index(pair["inputs"][1])
        R[a, b] = pair["rho"]
    distribution = ot.JointDistribution(marginals, ot.NormalCopula(R))
    event = ot.ThresholdEvent(ot.CompositeRandomVector(function, ot.RandomVector(distribution)), ot.Greater(), 0.0)
    return ot, event, median, names


def abdo_rackwitz(ot, start):
    """OpenTURNS' Abdo-Rackwitz search, tolerances 1e-10, from `start`."""
    solver = ot.AbdoRackwitz()
    solver.setMaximumIterationNumber(1000)
    solver.setMaximumCallsNumber(100000)
    for setter in ("setMaximumAbsoluteError", "setMaximumRelativeError", "setMaximumResidualError",
                   "setMaximumConstraintError"):
        getattr(solver, setter)(1e-10)
    solver.setStartingPoint(start)
    return solver


def _openturns_form(held: HeldDesign, row: str, table: dict):
    ot, event, median, names = openturns_event(held, row, table)
    algo = ot.FORM(abdo_rackwitz(ot, median), event)
    algo.run()
    result = algo.getResult()
    return (result.getGeneralisedReliabilityIndex(), dict(zip(names, result.getPhysicalSpaceDesignPoint())),
            dict(zip(names, result.getImportanceFactors(ot.AnalyticalResult.CLASSICAL))))


CORRELATED = {  # truncations that bite, a lognormal given by its mean, two correlations
    "C_T": {"distribution": "normal", "mean": 0.43, "sd": 0.1, "lower": 0.25, "upper": 0.65},
    "e_c": {"distribution": "lognormal", "mean": 12e6, "cov": 0.25, "upper": 30e6},
    "K": {"distribution": "normal", "mean": 1.8, "sd": 0.1},
    "correlation": [{"inputs": ["e_c", "K"], "rho": 0.5}, {"inputs": ["C_T", "e_c"], "rho": -0.3}],
}
REFERENCE_SI = {"C_T": {"distribution": "normal", "mean": 0.43, "sd": 0.05},
                "e_c": {"distribution": "lognormal", "median": 12e6, "cov": 0.2},
                "K": {"distribution": "uniform", "lower": 1.6, "upper": 2.0},
                "mu": {"distribution": "uniform", "lower": 0.05, "upper": 0.6},
                "rho_rock": {"distribution": "uniform", "lower": 2200.0, "upper": 2800.0}}
OT_CASES = {"reference, specific_energy": (REFERENCE_SI, "specific_energy", 0.0),
            "reference, power": (REFERENCE_SI, "power", 0.0),
            "reference, drawbar_pull with 2 t more": (REFERENCE_SI, "drawbar_pull", 2000.0),
            "correlated and truncated, drawbar_pull with 20 t more": (CORRELATED, "drawbar_pull", 20000.0)}


@pytest.mark.parametrize("case", OT_CASES)
def test_form_against_openturns(optimum, case):
    """OpenTURNS' FORM (Abdo-Rackwitz on a PythonFunction of model.evaluate on floats, its own
    Nataf transformation) on the same limit state and distributions: beta, the design point and
    the importance factors to 1e-4."""
    table, row, extra_mass = OT_CASES[case]
    s = _study(table)
    held = HeldDesign(s, {**optimum.design, "mass": optimum.design["mass"] + extra_mass})
    ours = Form(held).row(_row(held, row))
    assert ours.kind == "beta" and 0.3 < abs(ours.beta) < 5
    beta, point, importance = _openturns_form(held, row, table)
    assert ours.beta == pytest.approx(beta, rel=1e-4)
    for k, v in point.items():
        assert ours.design_point[k] == pytest.approx(v, rel=1e-4), k
    for k, v in importance.items():
        assert ours.importance[k] == pytest.approx(v, abs=1e-4), k


def test_exact_derivatives_of_the_limit_state(study, optimum):
    """The CasADi limit state G(u) (transform and model) against central differences of the
    numpy path (scipy's maps, model.evaluate on arrays), at a point away from the medians."""
    s = _study(CORRELATED)
    held = HeldDesign(s, optimum.design)
    u0 = np.array([-0.8, 1.1, 0.4])
    G = held.limit_state
    import casadi as ca

    u = ca.SX.sym("u", 3)
    jac = ca.Function("J", [u], [ca.jacobian(G(u, held.v0, held.p0), u)])
    exact = np.array(jac(u0))
    h = 1e-6
    numeric = np.empty_like(exact)
    for j in range(3):
        up, down = u0.copy(), u0.copy()
        up[j] += h
        down[j] -= h
        gu = held.violations(held.uncertainty.to_inputs(up[None, :]))[:, 0] / held.scale
        gd = held.violations(held.uncertainty.to_inputs(down[None, :]))[:, 0] / held.scale
        numeric[:, j] = (gu - gd) / (2 * h)
    np.testing.assert_allclose(exact, numeric, rtol=1e-5, atol=1e-8)
    assert any(abs(exact[i]).max() > 1e-3 for i in range(len(held.rows)))


# -- Sobol' ---------------------------------------------------------------------------------------
def _quadrature_indices(held: HeldDesign, row: int, points: int = 14):
    """First-order and total indices of a row's margin by tensor Gauss-Hermite quadrature in
    standard normal space, the inputs from scipy.stats' ppf: Var(E[Y|X_i]) and E[Var(Y|X_~i)]."""
    z, w = hermegauss(points)
    w = w / w.sum()
    references = [stats.truncnorm(-0.43 / 0.05, np.inf, loc=0.43, scale=0.05), stats.lognorm(S_EC, scale=12e6),
                  stats.uniform(1.6, 0.4), stats.uniform(0.05, 0.55), stats.uniform(2200, 600)]
    k = len(references)
    grids = np.meshgrid(*([z] * k), indexing="ij")
    inputs = {name: ref.ppf(ndtr(g.ravel())) for name, ref, g in zip(held.uncertainty.names, references, grids)}
    Y = -held.violations(inputs, [row])[0].reshape([points] * k)
    W = np.einsum("a,b,c,d,e->abcde", w, w, w, w, w)
    mean = (W * Y).sum()
    var = (W * (Y - mean) ** 2).sum()
    first, total = {}, {}
    for i, name in enumerate(held.uncertainty.names):
        others = tuple(j for j in range(k) if j != i)
        cond_mean = (W * Y).sum(axis=others) / w  # E[Y | X_i] at each node of X_i
        first[name] = float((w * (cond_mean - mean) ** 2).sum() / var)
        mean_i = (Y * w.reshape([-1 if j == i else 1 for j in range(k)])).sum(axis=i, keepdims=True)
        cond_var = (w.reshape([-1 if j == i else 1 for j in range(k)]) * (Y - mean_i) ** 2).sum(axis=i)
        weights_others = W.sum(axis=i)
        total[name] = float((weights_others * cond_var).sum() / var)
    return first, total


def test_sobol_indices_against_quadrature(study, optimum):
    """SALib's first-order and total indices of the drawbar-pull margin (C_T, e_c and K matter,
    with interactions through the products C_T*V and K*F_t) against nested quadrature."""
    result = reliability(study, optimum, samples=2 * 10**4, form=False)
    held = HeldDesign(study, optimum.design)
    first, total = _quadrature_indices(held, _row(held, "drawbar_pull"))
    sobol = result.row("drawbar_pull").sobol
    assert first["e_c"] > 0.5 and first["C_T"] > 0.15 and first["K"] > 0.03 and first["mu"] < 1e-4
    for k in held.uncertainty.names:
        assert abs(sobol.first[k] - first[k]) <= 2 * sobol.first_conf[k] + 0.005, (k, sobol.first[k], first[k])
        assert abs(sobol.total[k] - total[k]) <= 2 * sobol.total_conf[k] + 0.005, (k, sobol.total[k], total[k])
    # binding rows: depend on the inputs and fail in the sampling; none of the safe ones
    assert {r.name for r in result.binding} == {"drawbar_pull", "drive_torque", "power", "specific_energy"}


# -- the API and the command line ----------------------------------------------------------------
def test_held_design_errors(study, optimum):
    with pytest.raises(InputError, match="^X1: not set"):
        HeldDesign(study, {k: v for k, v in optimum.design.items() if k != "X1"})
    with pytest.raises(InputError, match="^design C_T: not a variable"):
        HeldDesign(study, {**optimum.design, "C_T": 0.4})
    with pytest.raises(InputError, match="no \\[uncertain\\] table"):
        HeldDesign(_study(None), optimum.design)
    with pytest.raises(InputError, match="^uncertain.C_T: C_T is a variable"):
        HeldDesign(study.free("C_T", 0.3, 0.6), {**optimum.design, "C_T": 0.43})
    held = HeldDesign(study, optimum.design)
    with pytest.raises(InputError, match="^samples=10: out of range"):
        sample_failures(held, 10)
    with pytest.raises(InputError, match="^method='lhs'"):
        sample_failures(held, 10**4, "lhs")
    with pytest.raises(InputError, match="^sobol_rows: 'traction'"):
        reliability(study, optimum, samples=10**4, form=False, sobol_rows=["traction"])


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "trenchopt.cli", *args], capture_output=True, text=True)


def test_cli_reliability_writes_the_review(optimum):
    """`trenchopt reliability STUDY --out` (report_cases runs it once): the review of the study's
    optimum with its reliability sections, its data at the project's convention."""
    import pandas as pd

    import report_cases

    out, printed = report_cases.command_run("reliability")
    assert "system (any row)" in printed and "drawbar_pull" in printed
    data = json.loads((out / "reliability.json").read_text())
    rel = data["reliability"]
    assert rel["sampling"]["samples"] == 16 * 2**11 and rel["uncertainty"]["inputs"][0]["input"] == "C_T"
    assert rel["design"] == pytest.approx(optimum.design, rel=1e-9) and type(rel["design"]["m"]) is int
    drawbar = next(r for r in rel["rows"] if r["name"] == "drawbar_pull")
    assert 0.45 < drawbar["probability"]["pf"] < 0.55 and drawbar["form"]["kind"] == "beta"
    md = (out / "reliability.md").read_text()
    for title in ("Reliability: uncertain inputs", "Reliability: probability of failure", "Reliability: FORM",
                  "Reliability: Sobol' indices", "reliability-margins.png"):
        assert title in md
    assert md.index("Reliability: uncertain inputs") < md.index("## Appendix: solver")
    assert (out / "reliability-margins.png").stat().st_size > 10_000
    table = pd.read_csv(out / "reliability-failure-probabilities.csv").set_index("constraint")
    assert table.loc["drawbar_pull", "pf"] == drawbar["probability"]["pf"]
    assert table.loc["drawbar_pull", "unit (SI)"] == "N" and table.loc["system", "samples"] == 16 * 2**11
    assert table.loc["drawbar_pull", "design point e_c [Pa]"] == pytest.approx(drawbar["form"]["design_point"]["e_c"])
    assert (out / "reliability.pdf").read_bytes()[:5] == b"%PDF-" and (out / "reliability.html").exists()


@pytest.mark.parametrize("args, words", [
    (("--set", "R=250mm", "--compare"), ("--set and --compare",)),
    (("--samples", "12.5"), ("--samples",)),
    (("--samples", "10"), ("samples=10",)),
    (("--sobol-samples", "1000"), ("sobol_samples=1000",)),
    (("--seed", "-1"), ("seed=-1",)),
    (("--samples", "1e9"), ("samples=1000000000",)),
    (("--set", "R=250mm"), ("B: not set",)),
])
def test_cli_reliability_bad_input(args, words):
    proc = _cli("reliability", str(REFERENCE), *args)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    for w in words:
        assert w in lines[0]


def test_cli_reliability_without_uncertain_inputs(tmp_path):
    import tomli_w

    data = without_uncertain(copy.deepcopy(reference_data()))
    path = tmp_path / "plain.toml"
    path.write_text(tomli_w.dumps(data))
    proc = _cli("reliability", str(path))
    assert proc.returncode == 2 and "no [uncertain] table" in proc.stderr


def test_reliability_help_imports_no_scipy_salib_or_openturns():
    code = ("import sys\nfrom trenchopt.cli import main\nmain(['reliability', '--help'])\n"
            "print('HEAVY=' + ','.join(m for m in ('scipy', 'SALib', 'openturns') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "HEAVY="
