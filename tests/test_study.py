"""Study files: every bad input is a one-line error naming the key (exit code 2 from the CLI)."""
from __future__ import annotations

import copy
import subprocess
import sys

import pytest
import tomli_w

from trenchopt.errors import InputError
from trenchopt.study import Study

from sizing_studies import REFERENCE, reference_data


def _with(edit):
    data = copy.deepcopy(reference_data())
    edit(data)
    return data


CASES = {
    "unknown section": (lambda d: d.update(extra={}), "extra"),
    "unknown parameter": (lambda d: d["parameters"].update(k_thetta=1.0), "parameters.k_thetta"),
    "unknown variable key": (lambda d: d["variables"]["R"].update(lowr=0.2), "variables.R.lowr"),
    "inverted bounds": (lambda d: d["variables"].update(R={"lower": "0.8 m", "upper": "0.16 m"}), "variables.R"),
    "bound out of range": (lambda d: d["variables"].update(B={"lower": -1, "upper": 1}), "variables.B.lower"),
    "value out of range": (lambda d: d["parameters"].update(C_T=-0.4), "parameters.C_T"),
    "unit that does not fit": (lambda d: d["parameters"].update(r="1.2 kN"), "parameters.r"),
    "unknown constraint": (lambda d: d["constraints"].update(traction={}), "constraints.traction"),
    "unknown limit": (lambda d: d["constraints"]["power"].update(P_min="1 kW"), "constraints.power.P_min"),
    "missing limit": (lambda d: d["constraints"].update(power={}), "constraints.power.P_max"),
    "missing input": (lambda d: d["parameters"].pop("mu"), "mu"),
    "unknown law": (lambda d: d["study"].update(law="magic"), "study.law"),
    "bad objective": (lambda d: d["study"].update(objective=["weight"]), "study.objective"),
    "non-integer integer bound": (lambda d: d["variables"].update(m={"lower": 1.5, "upper": 4}), "variables.m.lower"),
    "geometry switched off": (lambda d: d["constraints"].update(ballast={"enabled": False}), "constraints.ballast"),
}


@pytest.mark.parametrize("case", CASES)
def test_bad_study_is_a_one_line_error_naming_the_key(case):
    edit, key = CASES[case]
    with pytest.raises(InputError) as err:
        Study.from_dict(_with(edit))
    message = str(err.value)
    assert key in message and "\n" not in message


def test_cli_exit_code_2_without_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(_with(CASES["inverted bounds"][0])))
    proc = subprocess.run([sys.executable, "-m", "trenchopt.cli", "optimize", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "variables.R" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_fix_and_free_are_one_mechanism():
    study = Study.from_toml(REFERENCE)
    fixed = study.fix("R", "300 mm")
    assert "R" not in fixed.variables and fixed.parameters["R"] == pytest.approx(0.3)
    freed = fixed.free("C_T", 0.3, 0.6)
    assert "C_T" in freed.variables and "C_T" not in freed.parameters
    assert freed.free("R", "200mm", "400mm").variables["R"].upper == pytest.approx(0.4)
    with pytest.raises(InputError, match="inverted"):
        study.free("R", 0.5, 0.2)


def test_study_built_in_python_equals_the_file():
    from_file = Study.from_toml(REFERENCE)
    in_python = Study.from_dict(copy.deepcopy(reference_data()))
    assert in_python.parameters == from_file.parameters and in_python.variables == from_file.variables
    assert in_python.limits == from_file.limits and in_python.constraints == from_file.constraints


WRONG_TYPES = {
    "constraint not a table": (lambda d: d["constraints"].update(power=5), "constraints.power"),
    "parameters not a table": (lambda d: d.update(parameters=5), "parameters"),
    "study not a table": (lambda d: d.update(study="x"), "study"),
    "objective not a list": (lambda d: d["study"].update(objective=5), "study.objective"),
    "front not an array": (lambda d: d["pareto"].update(front=5), "pareto.front"),
    "front limits not a table": (lambda d: d["pareto"]["front"][0].update(limits=5), "pareto.front[0].limits"),
    "compare design not a table": (lambda d: d["compare"].update(design=5), "compare.design"),
    "enabled not a bool": (lambda d: d["constraints"].update(power={"enabled": "no", "P_max": "1 kW"}),
                           "constraints.power.enabled"),
    "variable a list": (lambda d: d["variables"].update(R=[0.2, 0.4]), "variables.R"),
    "inverted limit pair": (lambda d: d["constraints"].update(spacing_ratio={"s_min_ratio": 9, "s_max_ratio": 8}),
                            "spacing_ratio"),
    "fixed depth beyond the drum": (lambda d: d["variables"].update(R="0.1 m"), "d="),
    "floating ballast": (lambda d: d["parameters"].update(rho_ballast=1000), "rho_ballast"),
}


@pytest.mark.parametrize("case", WRONG_TYPES)
def test_wrong_types_and_inconsistent_values_are_one_line_errors(case):
    edit, key = WRONG_TYPES[case]
    with pytest.raises(InputError) as err:
        Study.from_dict(_with(edit))
    assert key in str(err.value) and "\n" not in str(err.value)
