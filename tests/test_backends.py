"""model.evaluate is one function on floats, numpy arrays and CasADi SX/MX (model.md; design notes).

Every output key must agree across the four backends to 1e-12 relative, for both cutting laws and
both load modes, on points that cover the whole 0 < d/R <= 2 range including the series bands.
"""
from __future__ import annotations

import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from trenchopt.model import evaluate

from .conftest import params

RTOL = 1e-12
N_POINTS = 40
MODES = [(law, mode) for law in ("given", "specific_energy") for mode in ("direct", "mass_model")]


def _points(law, mode, seed=7):
    """N_POINTS random designs around Table 1, as a list of input dicts (floats)."""
    rng = np.random.default_rng(seed)
    base = params(law, mode)
    x = rng.uniform(1e-3, 2.0, N_POINTS)
    x[:8] = [1e-6, 1e-3, 0.049, 0.05, 0.051, 1.95, 1.9999, 2.0]
    pts = []
    for i in range(N_POINTS):
        p = dict(base)
        p["R"] = rng.uniform(0.16, 0.8)
        p["B"] = rng.uniform(0.5, 1.5)
        p["m"] = float(rng.integers(1, 16))
        p["n"] = float(rng.integers(1, 21))
        p["d"] = x[i] * p["R"]
        p["U"] = rng.uniform(0.002, 0.33)
        p["f"] = rng.uniform(0.1, 3.1)
        p["K"] = rng.uniform(0.0, 2.5)
        p["A_theta"] = 0.0 if i % 2 else rng.uniform(0.0, 500.0)
        p["A_R"] = 0.0 if i % 3 else rng.uniform(0.0, 900.0)
        p["X1"] = rng.uniform(-0.5, 0.5)
        if law == "given":
            p["k_theta"] = rng.uniform(200.0, 3000.0)
        else:
            p["e_c"] = rng.uniform(5e6, 60e6)
        if mode == "mass_model":
            M_r = p["rho_r_eq"] * np.pi * p["R"] ** 2 * p["B"]
            p["mass"] = p["M_v0"] + M_r + rng.uniform(0.0, 60e3)
        pts.append(p)
    return pts


def _close(a, b, rtol=RTOL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.all(np.abs(a - b) <= rtol * np.maximum(np.abs(a), np.abs(b)))


def _mismatches(ref: dict, other: dict, rtol=RTOL):
    assert set(ref) == set(other)
    return {k: (ref[k], other[k]) for k in ref if not _close(ref[k], other[k], rtol)}


@pytest.fixture(scope="module", params=MODES, ids=lambda m: f"{m[0]}-{m[1]}")
def case(request):
    law, mode = request.param
    pts = _points(law, mode)
    floats = [{k: float(v) for k, v in evaluate(p, law, mode).items()} for p in pts]
    return law, mode, pts, floats


def test_float_outputs_are_finite(case):
    _, _, _, floats = case
    for out in floats:
        bad = {k: v for k, v in out.items() if not np.isfinite(v)}
        assert not bad


def test_numpy_vector_matches_floats(case):
    law, mode, pts, floats = case
    vec = {k: np.array([p[k] for p in pts]) for k in pts[0]}
    out = evaluate(vec, law, mode)
    for k, v in out.items():
        v = np.broadcast_to(np.asarray(v, float), (N_POINTS,))
        ref = np.array([f[k] for f in floats])
        assert _close(v, ref), (k, np.max(np.abs(v - ref) / np.maximum(np.abs(ref), 1e-300)))


@pytest.mark.parametrize("sym", [ca.SX, ca.MX], ids=["SX", "MX"])
def test_casadi_matches_floats(case, sym):
    law, mode, pts, floats = case
    names = list(pts[0])
    syms = {k: sym.sym(k) for k in names}
    out = evaluate(syms, law, mode)
    keys = list(out)
    fun = ca.Function("evaluate", [ca.vertcat(*syms.values())], [ca.vertcat(*(out[k] for k in keys))])
    # one call on all points at once (columns), then point by point for the first few
    X = np.array([[p[k] for p in pts] for k in names])
    Y = np.array(fun.map(N_POINTS)(X))
    for j, k in enumerate(keys):
        ref = np.array([f[k] for f in floats])
        assert _close(Y[j], ref), (k, Y[j], ref)
    for p, ref in list(zip(pts, floats))[:8]:
        y = np.array(fun(np.array([p[k] for k in names]))).ravel()
        bad = _mismatches(ref, dict(zip(keys, y)))
        assert not bad, bad


def test_casadi_symbols_mixed_with_floats(case):
    """The sizing problem passes symbols for some inputs and floats for the rest."""
    law, mode, pts, floats = case
    wrt = ["R", "d", "U", "f"]
    syms = {k: ca.SX.sym(k) for k in wrt}
    x = ca.vertcat(*syms.values())
    for p, ref in list(zip(pts, floats))[:10]:
        out = evaluate({**p, **syms}, law, mode)
        keys = list(out)
        fun = ca.Function("f", [x], [ca.vertcat(*(ca.SX(out[k]) if not isinstance(out[k], ca.SX)
                                                  else out[k] for k in keys))])
        y = np.array(fun(np.array([p[k] for k in wrt]))).ravel()
        bad = _mismatches(ref, dict(zip(keys, y)))
        assert not bad, bad


def test_outputs_identical_for_both_loads_where_loads_do_not_matter():
    """The drum's own outputs do not depend on how the weights are given."""
    direct = evaluate(params("given", "direct"), "given", "direct")
    mass = evaluate(params("given", "mass_model"), "given", "mass_model")
    for k in ("F_t", "T", "H", "V", "P_r", "E_s", "f_theta_max", "Q"):
        assert float(direct[k]) == float(mass[k])


def test_physics_imports_no_optimiser_or_dataframes():
    code = ("import sys, trenchopt.model, trenchopt.physics.discrete, trenchopt.derivatives; "
            "heavy = [m for m in ('pandas', 'matplotlib', 'cvxpy', 'pymoo', 'clarabel') if m in sys.modules]; "
            "print(','.join(heavy))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == ""
