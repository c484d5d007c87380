"""The Python API of study scripts and notebooks: one import, optimise (raising on an infeasible
study, with its diagnosis), check, fronts as the CLI computes them, sweeps, tables with units,
names, the depth requirement, short reprs and a fast notebook display."""
from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import pandas as pd
import pytest

import trenchopt
from sizing_studies import REFERENCE, reference
from trenchopt.errors import InfeasibleError, InputError
from trenchopt.quantities import INPUTS, OUTPUTS, SIZING


@pytest.fixture(scope="module")
def ref_result():
    return trenchopt.optimize(reference())


def test_one_import_is_lazy_and_has_the_workflow():
    code = ("import sys, trenchopt\n"
            "heavy = [m for m in ('casadi', 'pandas', 'matplotlib', 'cvxpy', 'pint') if m in sys.modules]\n"
            "names = [n for n in ('Study', 'optimize', 'check', 'front', 'sweep', 'write_report', 'names',\n"
            "                     'InfeasibleError', 'SizingResult', 'Front', 'plots') if n in dir(trenchopt)]\n"
            "print(heavy, len(names))\n"
            "print(callable(trenchopt.front), callable(trenchopt.sweep), callable(trenchopt.plots.front))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split("\n")[:2] == ["[] 11", "True True True"]


def test_optimize_takes_a_study_or_its_path(ref_result):
    again = trenchopt.optimize(str(REFERENCE))
    assert again.objective_values == pytest.approx(ref_result.objective_values, rel=1e-12)
    assert isinstance(trenchopt.Study.from_toml(REFERENCE), trenchopt.Study)
    with pytest.raises(InputError, match="expected a Study"):
        trenchopt.optimize(42)


def test_infeasible_raises_with_the_diagnosis_and_the_cli_never_calls_the_elastic_point_a_design():
    study = reference().fix("C_T", 0.3).with_limits(M_b_max="1 t")
    with pytest.raises(InfeasibleError) as err:
        trenchopt.optimize(study)
    result = err.value.result
    assert result.status == "infeasible" and not result.is_design and err.value.diagnosis == result.diagnosis
    assert "drawbar_pull" in str(err.value) and "\n" not in str(err.value)
    returned = trenchopt.optimize(study, errors="return")
    assert returned.status == "infeasible" and returned.diagnosis
    text = str(returned)
    assert "\nDesign\n" not in text and "Least-relaxation point" in text and "not a design" in text
    assert "not a design" in returned.to_frame("design").attrs["note"]
    res = subprocess.run([sys.executable, "-m", "trenchopt.cli", "optimize", str(REFERENCE), "--set", "C_T=0.3",
                          "--set", "M_b_max=1t"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 3
    assert "\nDesign\n" not in res.stdout and "Least-relaxation point" in res.stdout
    with pytest.raises(InputError, match="errors="):
        trenchopt.optimize(study, errors="ignore")


def test_check_takes_a_mapping_or_a_result(ref_result):
    study = reference()
    by_result = trenchopt.check(study, ref_result)
    by_mapping = trenchopt.check(study, {k: ref_result.design[k] for k in study.variables})
    assert by_result.status == "feasible" and by_result.is_design
    assert [c.value for c in by_result.constraints] == [c.value for c in by_mapping.constraints]
    paper = trenchopt.check(study, study.compare[1])
    assert paper.status == "infeasible" and paper.is_design and "\nDesign\n" in str(paper)


def test_a_check_whose_output_overflows_is_infeasible_without_a_warning(ref_result):
    """A drawbar coefficient of 1e-310 is inside its range (0, 1.5], and W_min = H / C_T + ...
    overflows there: the check says infeasible, W_min is inf (null in JSON), and no numpy
    warning reaches the user's terminal beside the verdict (seen in the hypothesis test of
    study files)."""
    import warnings

    study = reference().fix("C_T", 1e-310)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        checked = trenchopt.check(study, ref_result)
    assert checked.status == "infeasible" and "drawbar_pull" in checked.notes[0]
    assert checked.outputs["W_min"] == math.inf and json.loads(checked.to_json())["outputs"]["W_min"] is None


def test_m_and_n_are_ints_in_results_tables_and_json(ref_result):
    assert type(ref_result.design["m"]) is int and type(ref_result.outputs["n"]) is int
    again = trenchopt.SizingResult.from_dict(json.loads(ref_result.to_json()))
    assert type(again.design["m"]) is int
    assert '"m": 15' in ref_result.to_json() or '"m": ' in ref_result.to_json()
    assert json.loads(ref_result.to_json())["design"]["m"] == ref_result.design["m"]
    frame = ref_result.to_frame("design")
    assert type(frame.loc["m", "value"]) is int


def test_to_frame_tables_with_units(ref_result):
    r = ref_result
    si, shown = r.to_frame("outputs", units="SI"), r.to_frame("outputs", units="display")
    assert set(si.index) == set(r.outputs) and set(si.columns) == {"value", "unit", "quantity"}
    assert si.loc["vdot", "unit"] == "m^3/s" and shown.loc["vdot", "unit"] == "m^3/h"
    assert shown.loc["vdot", "value"] == pytest.approx(si.loc["vdot", "value"] * 3600, rel=1e-12)
    assert shown.loc["f", "value"] == pytest.approx(si.loc["f", "value"] * 60, rel=1e-12)  # rev/s -> rpm
    design = r.to_frame("design", units="display")
    assert list(design.index) == list(r.design) and design.loc["mass", "unit"] == "t"
    c_si, c_shown = r.to_frame(), r.to_frame("constraints", units="display")
    assert c_si.attrs["units"] == "SI" and c_shown.attrs["units"] == "display"
    row_si, row = c_si.loc["drawbar_pull"], c_shown.loc["drawbar_pull"]
    assert (row_si["unit"], row["unit"]) == ("N", "kN") and row["value"] == pytest.approx(row_si["value"] / 1e3)
    # the multiplier: kg per N in SI is t per kN in display units (a factor 1e-3 / 1e-3 = 1)
    assert row_si["multiplier unit"] == "kg per N" and row["multiplier unit"] == "t per kN"
    assert row["multiplier"] == pytest.approx(row_si["multiplier"], rel=1e-12)
    speed = c_shown.loc["production"]  # kg per m^3/s -> t per m^3/h: a factor 1e-3/3600
    assert speed["multiplier"] == pytest.approx(c_si.loc["production", "multiplier"] * 1e-3 / 3600, rel=1e-12)
    with pytest.raises(InputError, match="valid are"):
        r.to_frame("outputz")
    with pytest.raises(InputError, match="valid are"):
        r.to_frame(units="imperial")


def test_reprs_are_short(ref_result):
    text = repr(ref_result)
    assert len(text) < 300 and "27.73" in text and "m = 15, n = 10" in text and "drawbar_pull" in text


def test_names_lists_every_registered_name_with_units_and_meaning():
    frame = trenchopt.names()
    kinds = frame.index.get_level_values("kind")
    assert set(frame.loc["inputs"].index) == {*INPUTS, "T_act"}
    assert set(frame.loc["outputs"].index) == set(OUTPUTS)
    assert set(frame.loc["limits"].index) == set(SIZING) - {"T_act"}
    assert frame.loc[("limits", "d_required"), "constraint"] == "depth"
    assert "rows.peak" not in frame.index.get_level_values("name") and "constraints" in set(kinds)
    assert trenchopt.names("outputs").loc["vdot", "display unit"] == "m^3/h"
    res = subprocess.run([sys.executable, "-m", "trenchopt.cli", "names", "--json"], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0
    rows = json.loads(res.stdout)
    assert {r["name"] for r in rows if r["kind"] == "constraints"} >= {"drawbar_pull", "depth", "slot_depth"}
    text = subprocess.run([sys.executable, "-m", "trenchopt.cli", "names", "limits"], capture_output=True,
                          text=True, timeout=120).stdout
    assert all(name in text for name in SIZING if name != "T_act") and "MJ/m^3" in text
    with pytest.raises(InputError, match="valid kinds"):
        trenchopt.names("things")


# -- the depth requirement -----------------------------------------------------------------------
def test_a_free_depth_cuts_the_trench_it_must_cut():
    """The README's example frees d: without the depth requirement its optimum cuts shallower
    than the 0.3 m trench; with it, the optimum is the one with d held at 0.3 m (brute force: the
    depth requirement binds, so the optimum over d >= 0.3 m is the optimum at d = 0.3 m)."""
    base = reference().fix("C_T", 0.5).without("power")
    free = base.free("d", "0.2 m", "0.4 m")
    shallow = trenchopt.optimize(free)
    assert shallow.design["d"] < 0.29
    deep = trenchopt.optimize(free.with_constraint("depth", d_required="0.3 m"))
    held = trenchopt.optimize(base)  # d = 0.3 m, as the reference study fixes it
    assert deep.design["d"] == pytest.approx(0.3, rel=1e-4) and deep.design["d"] >= 0.3 * (1 - 1e-6)
    assert deep.objective_values["mass"] == pytest.approx(held.objective_values["mass"], rel=1e-6)
    depth = deep.constraint("depth")
    assert depth.active and depth.limit_param == "d_required" and depth.elasticity > 0
    with pytest.raises(InputError, match="not a limit of depth"):
        free.with_constraint("depth", h="0.3 m")
    with pytest.raises(InputError, match="missing limit"):
        free.with_constraint("depth")


def test_the_depth_constraint_from_a_study_file():
    text = reference().free("d", "0.2 m", "0.4 m").to_toml().replace(
        "[constraints.depth]\nenabled = false", '[constraints.depth]\nd_required = "300 mm"')
    study = trenchopt.Study.from_toml(text)
    assert "depth" in study.constraints and study.limits["d_required"] == pytest.approx(0.3)


# -- fronts: what `trenchopt pareto` computes -----------------------------------------------------
def test_front_is_what_the_cli_computes(tmp_path):
    study = reference()
    small = study.to_toml().replace("[pareto]\npoints = 25", "[pareto]\npoints = 4")
    path = tmp_path / "small.toml"
    path.write_text(small)
    s = trenchopt.Study.from_toml(path)
    front = trenchopt.front(s, 0)
    assert front.objectives == ("mass", "-vdot") and len(front.results) == 2 + 4 + front.kinds.count("refine")
    assert front.study.limits["vdot_required"] == pytest.approx(0.01245)  # the front's own limits
    assert all(r.outputs["vdot"] >= 0.01245 * (1 - 1e-6) for r in front.results)
    res = subprocess.run([sys.executable, "-m", "trenchopt.cli", "pareto", str(path), "--out", str(tmp_path / "out"),
                          "--format", "md"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    points = pd.read_csv(tmp_path / "out" / "front_mass_vs_vdot" / "pareto-points.csv")
    cli_mass = points["mass [kg]"].to_numpy()
    assert cli_mass == pytest.approx([r.outputs["mass"] for r in front.results], rel=1e-9)
    assert repr(front).startswith("Front('KIOST UTV reference study': mass vs -vdot")
    by_objectives = trenchopt.front(s, ["mass", "-vdot"], points=3)
    assert by_objectives.study.limits["vdot_required"] == pytest.approx(0.02)  # no front limits: the study's
    with pytest.raises(InputError, match="names 2 fronts"):
        trenchopt.front(s, 5)


# -- sweeps ---------------------------------------------------------------------------------------
def test_sweep_a_grid_each_case_its_own_optimum(ref_result):
    study = reference()
    frame = trenchopt.sweep(study, C_T=[0.43, 0.3], vdot_required=["72 m^3/h", "60 m^3/h"], workers=1)
    assert list(frame.index) == [0, 1, 2, 3] and frame.index.name == "case"
    assert frame[["C_T", "vdot_required"]].values.tolist() == [[0.43, 0.02], [0.43, 60 / 3600], [0.3, 0.02],
                                                               [0.3, 60 / 3600]]
    assert frame.attrs["units"]["mass"] == "kg" and frame.attrs["units"]["vdot_required"] == "m^3/s"
    assert frame.loc[0, "mass"] == pytest.approx(ref_result.objective_values["mass"], rel=1e-9)
    direct = trenchopt.optimize(study.fix("C_T", 0.3).with_limits(vdot_required="60 m^3/h"))
    assert frame.loc[3, "mass"] == pytest.approx(direct.objective_values["mass"], rel=1e-7)
    assert frame.loc[3, "m"] == direct.design["m"] and frame.loc[3, "status"] == "optimal"
    assert set(frame.columns) >= {"status", "success", "R", "B", "m", "n", "mass", "T_act", "vdot", "binding",
                                  "active", "diagnosis"}
    assert frame.loc[0, "binding"] == ref_result.by_sensitivity()[0].name


def test_sweep_a_table_failed_cases_are_rows_with_their_diagnosis():
    study = reference()
    cases = pd.DataFrame({"C_T": [0.43, 0.3], "M_b_max": ["60 t", "1 t"]})
    frame = trenchopt.sweep(study, cases, workers=1, units="display")
    assert frame.loc[1, "status"] == "infeasible" and not frame.loc[1, "success"]
    assert "drawbar_pull" in frame.loc[1, "diagnosis"] and frame.loc[0, "diagnosis"] == ""
    assert frame.attrs["units"]["mass"] == "t" and frame.loc[0, "mass"] == pytest.approx(27.73, abs=0.01)
    listed = trenchopt.sweep(study, [{"C_T": 0.43}, {"C_T": 0.3, "M_b_max": "1 t"}], workers=1, units="display")
    assert listed["mass"].iloc[0] == pytest.approx(frame["mass"].iloc[0], rel=1e-12)


def test_sweep_a_design_variable_holds_it_at_each_value():
    frame = trenchopt.sweep(reference(), m=[10, 12], workers=1)
    assert frame["m"].tolist() == [10, 12]
    direct = trenchopt.optimize(reference().fix("m", 12))
    assert frame.loc[1, "mass"] == pytest.approx(direct.objective_values["mass"], rel=1e-7)


@pytest.mark.parametrize("call, words", [
    (lambda s: trenchopt.sweep(s, C_T=[0.3, -1]), "sweep case '1'"),
    (lambda s: trenchopt.sweep(s, Q_x=[1]), "Q_x"),
    (lambda s: trenchopt.sweep(s), "nothing to sweep"),
    (lambda s: trenchopt.sweep(s, [{"C_T": 0.3}], C_T=[0.4]), "not both"),
    (lambda s: trenchopt.sweep(s, C_T=[]), "no values"),
])
def test_sweep_bad_input_is_a_one_line_error(call, words):
    with pytest.raises(InputError, match=words):
        call(reference())


def test_sweep_on_a_process_pool_equals_the_serial_sweep():
    serial = trenchopt.sweep(reference(), C_T=[0.35, 0.5], workers=1)
    pooled = trenchopt.sweep(reference(), C_T=[0.35, 0.5], workers=2)
    columns = [c for c in serial.columns if c != "wall_time"]
    pd.testing.assert_frame_equal(serial[columns], pooled[columns])


# -- a notebook's display --------------------------------------------------------------------------
def test_notebook_display_is_the_short_view_and_fast(ref_result):
    """_repr_html_ draws one figure and the tables; the full review draws four figures: the short
    view takes well under the full one's time (both measured here, figures drawn afresh)."""
    from trenchopt.report.html import result_html

    result_html(ref_result)  # warm up matplotlib and the fonts

    def fastest(draw):  # the least of three: a busy machine (the suite on every core) inflates one
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            html = draw()
            times.append(time.perf_counter() - t0)
        return html, min(times)

    short, t_short = fastest(ref_result._repr_html_)
    full, t_full = fastest(lambda: result_html(ref_result))
    assert short.count("<img") == 1 and full.count("<img") == 4
    assert "drawbar_pull" in short and "<table>" in short and "result.report()" in short
    assert t_short < 0.75 * t_full, (t_short, t_full)
    report = ref_result.report()
    assert report._repr_html_().count("<img") == 4  # the full review on demand


def test_plot_helpers_draw_into_the_axes_they_are_given(ref_result):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trenchopt import plots

    fig, axes = plt.subplots(1, 3)
    try:
        assert plots.axle_forces(ref_result, ax=axes[0]) is axes[0]
        assert plots.torque(("optimum", ref_result), ax=axes[1]) is axes[1]
        assert plots.power([ref_result], ax=axes[2]) is axes[2]
        h = axes[0].lines[0].get_ydata()  # H/F_t = K*h(x) + (1 - x/2), h(2) = (pi - 0)/(2*2): K*pi/4 at slot milling
        assert axes[0].lines[0].get_xdata()[-1] == 2.0 and h[-1] == pytest.approx(1.8 * math.pi / 4, rel=1e-6)
        assert axes[1].get_ylabel() == "drum torque [kN·m]" and len(axes[2].patches) == 4
        with pytest.raises(InputError):
            plots.power([object()], ax=axes[2])
    finally:
        plt.close(fig)
