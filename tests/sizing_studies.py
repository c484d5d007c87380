"""Studies the sizing tests share: the reference study and two variants of it."""
from __future__ import annotations

import copy
import functools
import tomllib
from pathlib import Path

from trenchopt.study import Study

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "studies" / "kiost_utv.toml"
ROUTE = ROOT / "studies" / "kiost_route.toml"  # the reference study along a route of three sections


@functools.lru_cache(maxsize=None)
def _reference_parsed() -> dict:
    return tomllib.loads(REFERENCE.read_text())


def reference_data() -> dict:
    """The reference study file's data, a copy of its own: a test may edit it (one that edited
    the shared one changed every later test's reference study in its process)."""
    return copy.deepcopy(_reference_parsed())


def reference() -> Study:
    return Study.from_toml(REFERENCE)


def reference_front(objectives) -> Study:
    """The reference study with the limits of its front of `objectives`."""
    study = reference()
    spec = next(f for f in study.fronts if f.objectives == objectives)
    return study.with_limits(**spec.limits)


def given_law() -> Study:
    """The paper's `given` law at the paper's own rate, smaller integer ranges."""
    data = copy.deepcopy(reference_data())
    data["study"]["law"] = "given"
    del data["parameters"]["e_c"]
    del data["uncertain"]["e_c"]  # an input of the specific-energy law only
    data["parameters"]["k_theta"] = "717.8 N"
    data["constraints"]["production"]["vdot_required"] = "0.01245 m^3/s"
    data["variables"]["m"] = {"lower": 1, "upper": 8}
    data["variables"]["n"] = {"lower": 1, "upper": 10}
    return Study.from_dict(data)


def least_power() -> Study:
    """Least total power, then mass; the cutting depth free; better ground."""
    data = copy.deepcopy(reference_data())
    data["study"]["objective"] = ["P_T", "mass"]
    del data["parameters"]["d"]
    data["variables"]["d"] = {"lower": "0.2 m", "upper": "0.45 m"}
    data["compare"]["design"]["d"] = "0.3 m"  # the compared machine (Table 1's) sets every variable
    data["parameters"]["C_T"] = 0.6
    data["variables"]["m"] = {"lower": 2, "upper": 10}
    data["variables"]["n"] = {"lower": 2, "upper": 12}
    return Study.from_dict(data)


def counted_solves(monkeypatch) -> list:
    """A list that grows by one at every solve of any SizingProblem from here on: each call of
    SizingProblem.solve, and each Newton-alone re-solve or first-order check that verifies its
    point (one that does not is no solve: the solve after it is) -- the independent count a
    result's solver statistics are held to."""
    from trenchopt.sizing.problem import SizingProblem

    calls = []
    solve = SizingProblem.solve

    def counted(method):
        def call(self, *a, **kw):
            sol = method(self, *a, **kw)
            if sol is not None:
                calls.append(1)
            return sol
        return call

    monkeypatch.setattr(SizingProblem, "solve", lambda self, *a, **kw: calls.append(1) or solve(self, *a, **kw))
    for name in ("newton_solve", "stationary"):
        monkeypatch.setattr(SizingProblem, name, counted(getattr(SizingProblem, name)))
    return calls
