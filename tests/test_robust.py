"""Robust sizing: one machine for every section of the route. The machine re-evaluated in each
section on its own (sizing.solve.check, and model.evaluate with the constraint rows) passes
every row; the optimum equals brute-force enumeration of (m, n); each section's operating point
is the fastest advance the operating envelope's geometric program finds; multipliers and
elasticities agree with finite differences of the whole robust optimum; what sizes what follows
the KKT forces; route-time objective, limit and front; bad inputs are one line."""
from __future__ import annotations

import itertools
import json
import math
import re

import pandas as pd
import pytest

from trenchopt.cli import main
from trenchopt.constraints import GROUPS
from trenchopt.envelope import fastest_advance
from trenchopt.errors import InputError
from trenchopt.model import evaluate
from trenchopt.route import route_front, route_fronts, size_route
from trenchopt.scenarios import parse_scenarios, scenario_study, with_scenarios
from trenchopt.sizing.robust import RobustResult, robust_optimize, robust_problem
from trenchopt.sizing.solve import check, optimize
from trenchopt.study import Study

from sizing_studies import ROUTE, reference

ROWS_TOL = 1e-6  # a row of a design the optimiser returns holds to this (relative to its scale)


@pytest.fixture(scope="module")
def route():
    return Study.from_toml(ROUTE)


@pytest.fixture(scope="module")
def robust(route):
    return size_route(route, workers=1)


def _section_design(section):
    return {k: section.result.outputs[k] for k in section.result.design}


# -- the check the issue asks for ------------------------------------------------------------------
def test_each_section_re_evaluated_on_its_own_passes_every_row(route, robust):
    assert robust.success and len(robust.sections) == 3
    for section in robust.sections:
        own = scenario_study(route, section.scenario)
        design = _section_design(section)
        assert {k: design[k] for k in robust.machine} == robust.machine  # one machine in every section
        checked = check(own, design)
        assert checked.status == "feasible", checked.notes
        # and by hand: the model on floats, every enabled row of the section's study
        ns = {**own.parameters, **own.limits, **design}
        ns.update(evaluate(ns, own.law, "mass_model"))
        rows = [r for g in own.constraints for r in GROUPS[g]]
        assert len(rows) == len(section.result.constraints)
        for row in rows:
            value, limit = float(row.value(ns)), float(row.limit(ns))
            scale = max(abs(value), abs(limit))
            assert float(row.violation(ns)) <= ROWS_TOL * scale, (section.scenario.name, row.name, value, limit)
            reported = section.result.constraint(row.name)
            assert reported.value == pytest.approx(value, rel=1e-9, abs=1e-9 * scale)
        assert section.result.outputs["vdot"] >= own.limits["vdot_required"] * (1 - ROWS_TOL)
    assert robust.passes


def test_the_robust_mass_is_at_least_every_sections_own_optimum(route, robust):
    """An independent bound: each section's own optimum (its own NLP, batch) needs no more mass
    than a machine that must also meet the others; here the weak seabed sizes the route."""
    own = [optimize(scenario_study(route, sc)) for sc in route.scenarios]
    masses = [r.objective_values["mass"] for r in own]
    assert robust.machine["mass"] >= max(masses) * (1 - 2e-6)
    assert robust.machine["mass"] == pytest.approx(masses[1], rel=2e-6)  # the weak seabed's own least mass
    assert [r.objective_values["mass"] for r in robust.own] == pytest.approx(masses, rel=1e-6)
    costs = {row["scenario"]: row for row in robust.costs()}
    firm = costs["reference rock, firm seabed"]
    assert firm["mass cost"] == pytest.approx(robust.machine["mass"] - masses[0], rel=1e-9)
    assert firm["mass cost"] > 10e3  # more than 10 t of ballast the firm seabed alone would not need


def _small_route(route: Study) -> Study:
    return route.free("m", 12, 15).free("n", 3, 8)


def test_robust_optimum_equals_brute_force_on_a_small_route(route):
    """Every (m, n) of a small route solved with m and n fixed from several starts (the cold
    start and drums across the radius range), lexicographically: least mass, then least T_act
    among the choices that reach it."""
    study = _small_route(route)
    result = robust_optimize(study)
    problem = robust_problem(study)
    starts = [None] + [problem.start_from({"R": R}) for R in (0.2, 0.35, 0.6)]
    k_mass, k_torque = problem.objectives.index("mass"), problem.objectives.index("T_act")

    def best(objective, k, fixed, eps=None):
        values = [sol.f * problem.objective_scale[k] for s in starts
                  for sol in [problem.solve({objective: 1.0}, fixed=fixed, eps=eps, start=s, hot=False)] if sol.success]
        return min(values, default=math.inf)

    choices = list(itertools.product(range(12, 16), range(3, 9)))
    mass = {c: best("mass", k_mass, dict(zip("mn", c))) for c in choices}
    least = min(mass.values())
    bound = least * (1 + 1e-6)
    torque = {c: best("T_act", k_torque, dict(zip("mn", c)), {"mass": bound}) for c in choices if mass[c] <= bound}
    winner = min(torque, key=torque.get)
    assert result.objective_values["mass"] == pytest.approx(least, rel=2e-6)
    assert result.objective_values["T_act"] == pytest.approx(torque[winner], rel=1e-6)
    assert (result.machine["m"], result.machine["n"]) == winner
    enumerated = robust_optimize(study, method="enumerate")  # the exhaustive search of sizing.integer
    assert (enumerated.machine["m"], enumerated.machine["n"]) == winner
    assert enumerated.objective_values["T_act"] == pytest.approx(torque[winner], rel=1e-6)


@pytest.mark.slow
def test_robust_optimum_equals_brute_force_over_the_whole_lattice(route, robust):
    """The reference route's own bounds (m <= 15, n <= 20): least mass over every choice."""
    problem = robust_problem(route)
    starts = [None] + [problem.start_from({"R": R}) for R in (0.2, 0.35, 0.6)]
    k = problem.objectives.index("mass")
    least = math.inf
    for m, n in itertools.product(range(1, 16), range(1, 21)):
        for s in starts:
            sol = problem.solve({"mass": 1.0}, fixed={"m": m, "n": n}, start=s, hot=False)
            if sol.success:
                least = min(least, sol.f * problem.objective_scale[k])
    assert robust.objective_values["mass"] == pytest.approx(least, rel=2e-6)


# -- operating points, multipliers, what sizes what ---------------------------------------------------
def test_each_section_runs_at_the_fastest_advance_the_envelope_finds(route, robust):
    """With the machine fixed the sections are independent: each U is the global optimum of the
    section's geometric program (cvxpy + Clarabel, no start), the production row aside."""
    for section in robust.sections:
        own = scenario_study(route, section.scenario)
        point = fastest_advance(own, robust.machine, own.parameters["d"])
        assert point.feasible
        assert section.result.outputs["U"] == pytest.approx(point.U, rel=1e-5)


def test_elasticities_are_finite_differences_of_the_whole_robust_optimum(route, robust):
    """d ln mass / d ln C_T of the weak seabed (its drawbar row) against re-solving the route with
    that section's C_T 0.5 % higher; the firm seabed's C_T does not size the mass."""
    weak = robust.section("reference rock, weak seabed")
    e = weak.result.constraint("drawbar_pull").elasticity
    assert e == pytest.approx(weak.result.sensitivities["C_T"], rel=1e-6)
    h = 0.005

    def mass_with(name, C_T):
        scenarios = [sc if sc.name != name else type(sc)(sc.name, sc.share, {**sc.overrides, "C_T": C_T}, sc.length)
                     for sc in route.scenarios]
        return robust_optimize(with_scenarios(route, scenarios)).objective_values["mass"]

    up, down = mass_with(weak.scenario.name, 0.30 * (1 + h)), mass_with(weak.scenario.name, 0.30 * (1 - h))
    fd = (math.log(up) - math.log(down)) / (math.log(1 + h) - math.log(1 - h))
    assert e == pytest.approx(fd, rel=2e-3)
    assert e < -0.5
    firm = robust.section("reference rock, firm seabed")
    assert firm.result.constraint("drawbar_pull").elasticity == 0.0
    assert mass_with(firm.scenario.name, 0.43 * 1.01) == pytest.approx(robust.machine["mass"], rel=1e-6)


def test_what_sizes_what(robust):
    sizes = {z.quantity: z for z in robust.sizes}
    assert set(sizes) == set(robust.machine)
    mass = sizes["mass"]
    assert mass.pull == "down" and mass.stage == "mass"
    (holder,) = mass.sized_by
    assert (holder.by, holder.section, holder.side) == ("drawbar_pull", "reference rock, weak seabed", "below")
    torque = sizes["T_act"]
    assert torque.stage == "T_act"  # free at the least mass: read where it is minimised
    assert torque.sized_by[0].by == "drive_torque" and torque.sized_by[0].side == "below"
    assert {h.section for h in torque.holders if h.by == "drive_torque"} >= {"reference rock, weak seabed"}
    assert sizes["X1"].sized_by == ()  # nothing holds the CG offset: any value in a range is optimal
    for z in robust.sizes:  # KKT stationarity: the forces balance
        assert z.residual < 1e-6, z
        for side in ("below", "above"):
            shares = [h.share for h in z.holders if h.side == side]
            assert not shares or sum(shares) == pytest.approx(1.0)
    # what sizes the machine, section by section: the weak seabed's traction, not the firm seabed's
    assert "drawbar_pull" in robust.section("reference rock, weak seabed").binding
    assert "drawbar_pull" not in robust.section("reference rock, firm seabed").binding


# -- route time ---------------------------------------------------------------------------------------
def test_route_time_is_the_sum_of_length_over_speed(robust):
    expected = math.fsum(s.scenario.length / s.result.outputs["U"] for s in robust.sections)
    assert robust.route_time == pytest.approx(expected, rel=1e-12)
    assert robust.route_time_max is None and robust.route_time_multipliers == {}


def test_a_route_time_limit_binds_and_its_multiplier_is_a_finite_difference(route, robust):
    limit = 42 * 3600.0
    assert robust.route_time > limit  # the least-torque machine takes longer: the limit binds
    tight = robust_optimize(route.with_limits(route_time_max="42 h"))
    looser = robust_optimize(route.with_limits(route_time_max="42.1 h"))
    assert tight.route_time <= limit * (1 + 1e-6)
    assert tight.objective_values["mass"] == pytest.approx(robust.objective_values["mass"], rel=2e-6)
    assert tight.objective_values["T_act"] > robust.objective_values["T_act"] * 1.05  # the speed costs torque
    fd = (tight.objective_values["T_act"] - looser.objective_values["T_act"]) / 360.0
    assert tight.route_time_multipliers["T_act"] == pytest.approx(fd, rel=0.02)
    assert tight.route_time_multipliers["mass"] == pytest.approx(0.0, abs=1e-6)
    assert tight.passes


def test_route_time_as_the_first_objective(route):
    fastest = robust_optimize(route, ("route_time", "mass"))
    least_mass = robust_optimize(route, ("mass", "route_time"))
    assert fastest.route_time < least_mass.route_time
    assert fastest.objective_values["mass"] > least_mass.objective_values["mass"]
    assert fastest.objective_values["route_time"] == pytest.approx(fastest.route_time, rel=1e-12)
    assert fastest.passes and least_mass.passes


def test_front_of_mass_against_route_time(route):
    (spec,) = route_fronts(route)
    assert spec.objectives == ("mass", "route_time")
    front = route_front(route, spec.objectives, 4, progress=False)
    assert [r.success for r in front.results] == [True] * len(front.results)
    anchor_mass, anchor_time = front.results[0], front.results[1]
    optimal = sorted(front.optimal, key=lambda i: front.results[i].machine["mass"])
    times = [front.results[i].route_time for i in optimal]
    assert times == sorted(times, reverse=True)  # more mass buys a faster route
    assert anchor_time.route_time < anchor_mass.route_time
    for r, eps in zip(front.results[2:], front.eps[2:]):
        assert r.route_time <= eps["route_time"] * (1 + 1e-6)
        assert r.passes
    frame = front.to_frame()  # a notebook's view of the front: data, and the plot with its table
    assert list(frame["mass"]) == [r.machine["mass"] for r in front.results]
    assert frame["binding"].iloc[0] == "drawbar_pull (reference rock, weak seabed)"
    assert "data:image/svg+xml;base64," in front._repr_html_()  # the plot, inline
    for k in (4,):  # a point: the least mass under a route-time limit at its epsilon, solved afresh
        eps = front.eps[k]["route_time"]
        alone = robust_optimize(route.with_limits(route_time_max=eps), ("mass", "route_time", "T_act"))
        assert front.results[k].objective_values["mass"] == pytest.approx(alone.objective_values["mass"], rel=1e-5)
        assert front.results[k].machine["m"] == alone.machine["m"] and front.results[k].machine["n"] == alone.machine["n"]


# -- results as data -------------------------------------------------------------------------------
def test_result_json_round_trip(robust, tmp_path):
    path = tmp_path / "result.json"
    path.write_text(robust.to_json())
    back = RobustResult.read(path)
    assert back.machine == robust.machine and back.objective_values == robust.objective_values
    assert [s.result.constraints for s in back.sections] == [s.result.constraints for s in robust.sections]
    assert back.sizes == robust.sizes and [o.design for o in back.own] == [o.design for o in robust.own]
    data = json.loads(path.read_text())
    data["sections"][0]["result"]["constraints"][0]["name"] = "no_such_row"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match="no_such_row"):
        RobustResult.read(path)


def test_printed_result(robust):
    text = str(robust)
    assert "one machine for 3 sections" in text
    assert "from below: drawbar_pull in reference rock, weak seabed (100 %)" in text
    assert "+10.65" in text  # the firm seabed's own optimum is 10.65 t lighter


# -- bad inputs --------------------------------------------------------------------------------------
def test_objectives_must_be_shared(route):
    with pytest.raises(InputError, match=r"objective P_T: not a quantity the sections share"):
        robust_optimize(route, ("P_T",))
    with pytest.raises(InputError, match="objective -vdot"):
        robust_optimize(route, ("mass", "-vdot"))


def test_route_time_needs_lengths(route):
    tables = [{"name": s.name, "share": s.share, **s.overrides} for s in route.scenarios]
    shares = with_scenarios(route, parse_scenarios(tables, route))
    assert robust_optimize(shares).success  # the machine needs no lengths
    with pytest.raises(InputError, match="given by share"):
        robust_optimize(shares, ("mass", "route_time"))
    with pytest.raises(InputError, match="given by share"):
        robust_optimize(shares.with_limits(route_time_max="40 h"))


def test_a_study_without_scenarios_is_refused():
    with pytest.raises(InputError, match="no scenarios"):
        robust_optimize(reference())


def test_route_time_in_the_study_file(route):
    data = {**json.loads(json.dumps(route.to_dict()))}
    data["constraints"]["route_time"] = {"route_time_max": "40 h"}
    study = Study.from_dict(data)
    assert study.limits["route_time_max"] == 144000.0
    assert "route_time" not in study.constraints  # a limit of the route, not a row of one design
    assert study.to_dict()["constraints"]["route_time"] == {"route_time_max": 144000.0}
    assert study.fix("route_time_max", "30 h").limits["route_time_max"] == 108000.0
    data["constraints"]["route_time"] = {}
    with pytest.raises(InputError, match=r"constraints.route_time.route_time_max: missing limit"):
        Study.from_dict(data)
    data["constraints"]["route_time"] = {"route_time_max": "-3 h"}
    with pytest.raises(InputError, match=r"route_time_max='-3 h': out of range"):
        Study.from_dict(data)
    data["constraints"]["route_time"] = {"route_time_max": "3 kg"}
    with pytest.raises(InputError, match=r"kg is not a unit of s"):
        Study.from_dict(data)
    with pytest.raises(InputError, match="a limit of the whole route"):
        parse_scenarios([{"name": "x", "share": 1.0, "route_time_max": "3 h"}], study)


def test_an_infeasible_route_says_which_section(route):
    tables = [{"name": s.name, "length": s.length, **s.overrides} for s in route.scenarios]
    study = route.with_limits(M_b_max="20 t")
    study = with_scenarios(study, parse_scenarios([*tables, {"name": "mud", "length": "1 km", "C_T": 0.12}], study))
    result = size_route(study, workers=1)
    assert result.status == "infeasible" and not result.success and not result.sections
    assert any("in 'mud'" in d and d.startswith("drawbar_pull") for d in result.diagnosis), result.diagnosis
    assert any("'mud' is infeasible even on its own" in d for d in result.diagnosis)


# -- the command line ----------------------------------------------------------------------------------
def test_cli_robust_writes_the_review_and_a_result_envelope_reads(tmp_path, capsys):
    out = tmp_path / "route"
    code = main(["robust", str(ROUTE), "--out", str(out), "--format", "md", "--points", "3", "--workers", "1",
                 "--depths", "0.1,0.3"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "What sizes what" in printed and "front of the route, mass vs route_time" in printed
    md = (out / "robust.md").read_text()
    for title in ("## What sizes what", "## What robustness costs", "## Front of the route: mass against route_time",
                  "## Operating envelope", "## Section 1: reference rock, firm seabed", "## Section 3: hard rock",
                  "### Constraints"):
        assert title in md
    assert (out / "robust-route-front1.png").exists()
    points = pd.read_csv(out / "robust-envelope-points.csv")
    assert len(points) == 6 and set(points["scenario"]) == {s.name for s in RobustResult.read(out / "result.json").scenarios}
    machine = RobustResult.read(out / "result.json").machine
    assert main(["envelope", str(ROUTE), "--design", str(out / "result.json"), "--out", str(tmp_path / "env"),
                 "--depths", "0.3", "--workers", "1"]) == 0
    assert json.loads((tmp_path / "env" / "envelope.json").read_text())["machine"] == pytest.approx(machine)


def test_cli_bad_inputs_are_one_line(tmp_path, capsys):
    from sizing_studies import REFERENCE

    assert main(["robust", str(REFERENCE), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "no scenarios" in err
    study = tmp_path / "route_time.toml"
    study.write_text(ROUTE.read_text().replace('objective = ["mass", "T_act"]', 'objective = ["route_time"]'))
    assert main(["optimize", str(study)]) == 2  # one design has no route
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "route_time" in err


def test_cli_pareto_leaves_the_route_front_to_robust(tmp_path, capsys):
    study = tmp_path / "fronts.toml"
    # only the route front: the single-point fronts are trenchopt pareto's own business (tested there)
    single = re.compile(r'\[\[pareto\.front\]\]\nobjectives = \["mass", "(-vdot|T_act)"\]\n(limits = .*\n)?')
    text, removed = single.subn("", ROUTE.read_text())
    assert removed == 2
    study.write_text(text)
    assert main(["pareto", str(study), "--out", str(tmp_path / "p")]) == 0
    assert "a front of the route, computed by `trenchopt robust`" in capsys.readouterr().out


def test_every_solve_of_a_robust_optimum_is_counted_with_its_status(route, monkeypatch):
    """The route's sizing adds the solves of its stages at the chosen machine to the search's:
    both the count and the statuses, against the calls of SizingProblem.solve themselves (the
    statuses had been left out, and added up to 11 of 14 solves)."""
    from trenchopt.sizing.robust import robust_optimize

    from sizing_studies import counted_solves

    calls = counted_solves(monkeypatch)
    result = robust_optimize(_small_route(route))
    assert result.solver["solves"] == len(calls) > 0
    assert sum(result.solver["statuses"].values()) == len(calls)
