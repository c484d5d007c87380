"""Diagnoses that cure (issue 7): every cure an infeasible study's diagnosis states is applied to
the study and the study re-optimised: it is then feasible (exact integers, the same optimiser a
user runs). A cure that needs a value outside the parameter's valid range is not offered; a bound
that blocks a cure is named, and the cure raises it."""
from __future__ import annotations

import pytest

from trenchopt.quantities import INPUTS, SIZING
from trenchopt.sizing.relax import apply_cure
from trenchopt.sizing.solve import check, optimize
from trenchopt.units import to_display

from sizing_studies import reference


def _variation(fixes: dict, free: dict | None = None):
    study = reference()
    for name, value in fixes.items():
        study = study.fix(name, value)
    for name, bounds in (free or {}).items():
        study = study.free(name, *bounds)
    return study


# Infeasible variations of the reference study (studies/kiost_utv.toml).
CASES = {
    "slippery ground": {"C_T": 0.01},                        # the case: the mass bound blocks ballast
    "little ballast": {"C_T": 0.3, "M_b_max": "1 t"},      # the README's example
    "no ballast": {"C_T": 0.35, "M_b_max": 0},
    "small engine": {"P_max": "100 kW"},
    "five times the production": {"vdot_required": "0.1 m^3/s"},
    "slow tips": {"u_t_max": "1 m/s"},
    "very hard rock": {"e_c": "5000 MJ/m^3"},               # C_T would have to exceed its range
    "hard rock": {"e_c": "60 MJ/m^3"},
    "weak cutters": {"f_rating": "1 kN"},
    "short tools": {"h": "1 mm"},
    "wide trench": {"B_min": "2 m"},
    "ice": {"C_T": 0.0001},                                 # ballast would exceed any mass
    "production and traction": {"C_T": 0.2, "vdot_required": "0.03 m^3/s"},
}


def _cures(result) -> list[tuple[dict, dict]]:
    """Every (cure, design) pair the diagnosis states, each once."""
    unique = {}
    for relaxation in result.diagnosis:
        assert len(relaxation.designs) == len(relaxation.cures)
        for cure, design in zip(relaxation.cures, relaxation.designs):
            unique[tuple(sorted(cure.items()))] = (dict(cure), dict(design))
    return list(unique.values())


def _stated_cures(study) -> list[tuple[dict, dict]]:
    """The cures of an infeasible study, each a change within the valid ranges, printed as
    applied, and with a design that meets every constraint of the cured study: evaluated by
    `check` (the model on floats, no optimiser) and within the cured study's bounds."""
    result = optimize(study)
    assert result.status == "infeasible", result.status
    cures = _cures(result)
    assert cures, [r.hint for r in result.diagnosis]
    hints = " ".join(r.hint for r in result.diagnosis)
    for cure, design in cures:
        for key, value in cure.items():
            name = key.partition(".")[0]
            assert {**INPUTS, **SIZING}[name].contains(value), (key, value)
            assert f"{to_display(name, value):.4g}" in hints, (key, value, hints)  # the cure as printed
        cured = apply_cure(study, cure)
        for name, var in cured.variables.items():
            assert var.lower - 1e-9 * abs(var.lower) <= design[name] <= var.upper + 1e-9 * abs(var.upper), name
        # every row met to 1e-6 of its size; a zero limit (ballast, ground contact: kg, N) to 0.01 (10 g, 0.01 N)
        table = check(cured, design).constraints
        failing = [(c.name, c.value, c.limit) for c in table
                   if c.margin < -max(1e-6 * max(abs(c.value), abs(c.limit)), 1e-2 if c.limit == 0 else 0.0)]
        assert not failing, (cure, failing)
    return cures


def _check_every_cure_cures(study) -> list[dict]:
    """Every stated cure applied, the study re-optimised: optimal each time."""
    cures = _stated_cures(study)
    for cure, _ in cures:
        cured = optimize(apply_cure(study, cure))
        assert cured.status == "optimal", (cure, cured.status, cured.notes)
    return [c for c, _ in cures]


@pytest.mark.parametrize("case", CASES)
def test_every_stated_cure_cures(case):
    _check_every_cure_cures(_variation(CASES[case]))


def _random_variations(count: int, seed: int = 7):
    """Random variations of the reference study (limits and ground drawn over wide ranges, a
    third of them changed at a time); the infeasible ones."""
    import numpy as np

    rng = np.random.default_rng(seed)
    names = ("C_T", "M_b_max", "P_max", "vdot_required", "u_t_max", "e_c", "f_rating", "h")
    for _ in range(count):
        values = (rng.uniform(0.02, 0.6), rng.uniform(0, 60e3), rng.uniform(50e3, 400e3), rng.uniform(0.005, 0.05),
                  rng.uniform(0.5, 6.0), rng.uniform(5e6, 60e6), rng.uniform(1e3, 30e3), rng.uniform(2e-3, 60e-3))
        keep = rng.random(len(names)) < 0.35
        study = _variation({k: v for k, v, kept in zip(names, values, keep) if kept})
        if optimize(study).status != "optimal":
            yield study


@pytest.mark.slow
def test_every_stated_cure_of_random_variations_has_a_design_and_reoptimises():
    """Each cure stated for 60 random variations comes with a design that meets every row once
    it is applied, and the cured study re-optimises to optimal. Before the solver's rewrite 2 of
    47 cures ended in solver_failure (Ipopt declared the root relaxation infeasible and the
    search ended); a root is now solved from several starts and an infeasible finding checked
    by the elastic problem."""
    assert sum(1 for study in _random_variations(60) if _check_every_cure_cures(study)) >= 15


def test_a_variable_bound_that_is_a_limit_is_raised():
    cures = _check_every_cure_cures(_variation({}, {"T_act": (0, "5 kN*m")}))
    assert any("T_act.upper" in c for c in cures)


def test_the_bound_that_blocks_ballast_is_named_and_raised():
    """C_T = 0.01: 'more ballast (with M_b_max raised ...)' alone does not cure, the mass
    variable's upper bound (110 t) blocks it: the cure names and raises it too."""
    result = optimize(_variation(CASES["slippery ground"]))
    drawbar = next(r for r in result.diagnosis if r.name == "drawbar_pull")
    assert "more ballast" in drawbar.hint and "upper bound of mass raised to" in drawbar.hint
    ballast = next(c for c in drawbar.cures if "M_b_max" in c)
    assert ballast["mass.upper"] > 110e3 and ballast["M_b_max"] > 60e3
    # and the bound raised alone, without M_b_max, does not cure: both are needed
    assert optimize(apply_cure(_variation(CASES["slippery ground"]), {"mass.upper": ballast["mass.upper"]})
                    ).status == "infeasible"


def test_a_cure_outside_the_valid_range_is_not_offered():
    result = optimize(_variation(CASES["very hard rock"]))
    drawbar = next(r for r in result.diagnosis if r.name == "drawbar_pull")
    assert "C_T cannot cure it within its valid range (0 < C_T <= 1.5)" in drawbar.hint
    assert all("C_T" not in cure for r in result.diagnosis for cure in r.cures)
    assert "needs C_T" not in drawbar.hint


def test_ballast_beyond_any_mass_is_not_offered():
    result = optimize(_variation(CASES["ice"]))
    drawbar = next(r for r in result.diagnosis if r.name == "drawbar_pull")
    assert "ballast cannot cure it within its valid range" in drawbar.hint
    assert [set(c) for c in drawbar.cures] == [{"C_T"}]


@pytest.mark.parametrize("case, param", [("small engine", "P_max"), ("slow tips", "u_t_max")])
def test_a_stated_threshold_is_the_least_that_cures(case, param):
    """Independent of the diagnosis' own arithmetic: 1 % short of the threshold the re-optimised
    study is still infeasible, at the stated value it is feasible."""
    study = _variation(CASES[case])
    relaxation = next(r for r in optimize(study).diagnosis if r.limit_param == param)
    assert optimize(study.fix(param, relaxation.needed * 0.99)).status == "infeasible"
    assert optimize(apply_cure(study, relaxation.cures[0])).status == "optimal"
