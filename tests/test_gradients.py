"""Exact (CasADi) gradients of the model against finite differences, over the whole 0 < d/R <= 2.

model.md: both axle-force ratios are 0/0 at d/R -> 0 and d(theta_m)/dx is infinite at d/R = 2;
the code must still give accurate values and finite gradients there. Away from x = 2 central
differences check the gradients to 1e-5. At x = 2 exactly the FD converges only like sqrt(step)
(h has a (2 - x)**1.5 term), so there the gradient of H/F_t is also checked against its analytic
derivative d(H/F_t)/dx = K*(sin(theta_m) - h)/x - 1/2, h = (theta_m - sin cos)/(2x), computed with
mpmath (at x = 2 it is -K*pi/8 - 1/2).
"""
from __future__ import annotations

import math

import casadi as ca
import mpmath
import numpy as np
import pytest

from trenchopt.derivatives import assert_partials, check_partials
from trenchopt.model import evaluate
from trenchopt.physics.forces import axle_force_ratios

from .conftest import params

OUTPUTS = ["H", "V", "F_t", "T", "E_s", "D_p", "f_theta_max"]
WRT = ["R", "B", "d", "U", "f", "K", "k_theta"]
MASS_WRT = ["R", "B", "mass", "M_v0", "rho_r_eq", "beta_v", "beta_r", "rho_ballast"]
MASS_OUTPUTS = ["D_p", "N", "W_min", "M_p", "e", "M_b"]
RTOL = 1e-5
# atol per partial: RTOL_ABS * |y|/|x|, i.e. an elasticity of 1e-7. It only matters where the
# exact partial is (close to) zero, e.g. dT/dR = 0 (T = m*k_theta*U*d/(2*pi*r*f) does not depend on R).
ELASTICITY_ATOL = 1e-7

SPECIAL_X = [1e-6, 1e-3, 0.0499999, 0.05, 0.0500001, 0.1, 0.5, 1.0, 1.2, 1.9, 1.9499999, 1.95,
             1.9500001, 1.99]


def _random_x(count, seed=5):
    rng = np.random.default_rng(seed)
    return list(rng.uniform(1e-3, 1.99, count))


X_POINTS = SPECIAL_X + _random_x(30 - len(SPECIAL_X))


def _point(x, i, law="given", mode="direct"):
    rng = np.random.default_rng(100 + i)
    p = params(law, mode)
    p.update(R=rng.uniform(0.16, 0.8), B=rng.uniform(0.5, 1.5), U=rng.uniform(0.002, 0.33),
             f=rng.uniform(0.2, 3.0), K=rng.uniform(0.5, 2.5), m=int(rng.integers(1, 16)),
             n=int(rng.integers(1, 21)))
    if law == "given":
        p["k_theta"] = rng.uniform(200.0, 3000.0)
    if i % 3 == 1:  # a third of the points with tool-force intercepts
        p["A_theta"], p["A_R"] = rng.uniform(0.0, 800.0, 2)
    p["d"] = x * p["R"]
    if mode == "mass_model":
        M_r = p["rho_r_eq"] * math.pi * p["R"] ** 2 * p["B"]
        p["mass"] = p["M_v0"] + M_r + rng.uniform(1e3, 50e3)
    return p


def _fun(law="given", mode="direct"):
    return lambda q: evaluate(q, law, mode)


def _assert_checks(checks, point, values, rtol=RTOL, rel_step=1e-6):
    # FD round-off grows like eps/step: the floor on the elasticity follows the step
    elasticity = max(ELASTICITY_ATOL, 100 * np.finfo(float).eps / rel_step)
    if abs(point["d"] / point["R"] - 1.0) < 1e-12:
        # l_max = U*sin(min(theta_m, pi/2))/(f*n) has a jump in its 2nd derivative at d/R = 1:
        # there a central FD is only first-order accurate (the exact partial is right)
        elasticity = max(elasticity, 1e-5)
    for c in checks:
        assert np.isfinite(c.exact), c
        atol = elasticity * abs(float(values[c.output])) / abs(float(point[c.wrt]))
        assert_partials([c], rtol=rtol, atol=atol)


@pytest.mark.parametrize("i, x", list(enumerate(X_POINTS)))
def test_partials_given_law(i, x):
    p = _point(x, i)
    checks = check_partials(_fun(), p, WRT, OUTPUTS)
    assert len(checks) == len(WRT) * len(OUTPUTS)
    _assert_checks(checks, p, evaluate(p))


@pytest.mark.parametrize("i, x", list(enumerate(X_POINTS[::3])))
def test_partials_specific_energy_law(i, x):
    p = _point(x, i, law="specific_energy")
    wrt = [w for w in WRT if w != "k_theta"] + ["e_c", "m"]
    fun = _fun("specific_energy")
    _assert_checks(check_partials(fun, p, wrt, OUTPUTS + ["k_theta"]), p, fun(p))


@pytest.mark.parametrize("i, x", list(enumerate(X_POINTS[::3])))
def test_partials_mass_model(i, x):
    p = _point(x, i, mode="mass_model")
    fun = _fun(mode="mass_model")
    _assert_checks(check_partials(fun, p, MASS_WRT + ["d", "K"], MASS_OUTPUTS + ["H", "V"]), p, fun(p))


@pytest.mark.parametrize("x", [1e-3, 0.7, 1.5, 2.0])
def test_dT_dR_is_zero(x):
    """T = m*k_theta*U*d/(2*pi*r*f) without intercepts: no R in it. The model computes it as
    F_t*R, so the exact partial is zero only to round-off."""
    p = _point(x, 0)
    (c,) = check_partials(_fun(), p, ["R"], ["T"], scheme="forward")
    scale = float(evaluate(p)["T"]) / p["R"]
    assert abs(c.exact) < 1e-13 * scale
    assert abs(c.finite_difference) < 1e-8 * scale


# ------------------------------------------------------------------------ slot milling, d/R = 2

SCHEME_AT_2 = {"d": "backward", "R": "forward"}  # both move x = d/R down, inside the domain


@pytest.mark.parametrize("i", [0, 2, 3, 5])  # the points without intercepts (i % 3 != 1)
@pytest.mark.parametrize("rel_step, rtol", [(1e-6, 1e-2), (1e-9, 1e-3)])
def test_partials_at_slot_milling(i, rel_step, rtol):
    p = _point(2.0, i)
    assert p["A_theta"] == p["A_R"] == 0.0
    values = evaluate(p)
    for name in WRT:
        scheme = SCHEME_AT_2.get(name, "central")
        checks = check_partials(_fun(), p, [name], OUTPUTS, rel_step=rel_step, scheme=scheme)
        # only the partials through x converge slowly; the rest keep the usual tolerance
        _assert_checks(checks, p, values, rtol=rtol if name in SCHEME_AT_2 else RTOL,
                       rel_step=rel_step)


def test_intercepts_have_a_vertical_tangent_at_slot_milling():
    """With intercepts the true slope is infinite at d = 2R: the intercept parts are
    A_theta*theta_m (F_t, T) and A_theta*sin(theta_m) (H), and theta_m = pi - sqrt(2*(2 - x)) + ...
    So "finite gradients" at x = 2 holds only for proportional forces (the paper's, the default).
    This pins down the behaviour: the one-sided FD slope grows like 1/sqrt(step)."""
    p = _point(2.0, 1)
    assert p["A_theta"] > 0
    proportional_slope = p["m"] * p["k_theta"] * p["U"] / (p["r"] * 2 * math.pi * p["R"] * p["f"])
    slopes = []
    for step in (1e-4, 1e-6, 1e-8):
        (c,) = check_partials(_fun(), p, ["d"], ["F_t"], rel_step=step, scheme="backward")
        slopes.append(c.finite_difference - proportional_slope)
    assert slopes[1] / slopes[0] == pytest.approx(10.0, rel=0.05)
    assert slopes[2] / slopes[1] == pytest.approx(10.0, rel=0.05)
    # just inside, the gradient is finite and FD-accurate
    q = _point(1.999, 1)
    _assert_checks(check_partials(_fun(), q, ["d", "R"], OUTPUTS), q, evaluate(q))


def _h_mp(x):
    with mpmath.workdps(40):
        x = mpmath.mpf(x)
        t = mpmath.acos(1 - x)
        return (t - mpmath.sin(t) * mpmath.cos(t)) / (2 * x), mpmath.sin(t)


def _ratio_gradients(K):
    x = ca.SX.sym("x")
    H, V = axle_force_ratios(x, K)
    return ca.Function("g", [x], [ca.gradient(H, x), ca.gradient(V, x)])


GRAD_X = [1e-6, 1e-3, 0.01, 0.0499999, 0.05, 0.0500001, 0.3, 0.7, 1.0, 1.3, 1.7, 1.9499999, 1.95,
          1.9500001, 1.99, 1.9999, 2.0 - 1e-8, 2.0]


@pytest.mark.parametrize("K", [0.0, 1.0, 1.8, 2.0, 2.5])
def test_ratio_gradients_against_analytic(K):
    g = _ratio_gradients(K)
    for x in GRAD_X:
        h, S = _h_mp(x)
        dh = (S - h) / x  # dh/dx
        dH_ref = float(K * dh - mpmath.mpf(1) / 2)
        dV_ref = float(-mpmath.mpf(K) / 2 - dh)
        dH, dV = (float(v) for v in g(x))
        assert math.isfinite(dH) and math.isfinite(dV)
        assert dH == pytest.approx(dH_ref, rel=1e-13, abs=1e-14), x
        assert dV == pytest.approx(dV_ref, rel=1e-13, abs=1e-14), x


@pytest.mark.parametrize("K", [0.0, 1.0, 1.8, 2.0, 2.5])
def test_ratio_gradient_at_x_2(K):
    dH, dV = (float(v) for v in _ratio_gradients(K)(2.0))
    assert dH == pytest.approx(-K * math.pi / 8 - 0.5, rel=1e-12)
    assert dV == pytest.approx(-K / 2 + math.pi / 8, rel=1e-12, abs=1e-15)


def test_model_gradient_of_H_ratio_wrt_d_at_x_2():
    """Through the whole model: d(H/F_t)/dd = (1/R)*(-K*pi/8 - 1/2) at d = 2R."""
    p = _point(2.0, 0)
    (c,) = check_partials(_fun(), p, ["d"], ["H_over_F_t"], scheme="backward")
    assert c.exact == pytest.approx((-p["K"] * math.pi / 8 - 0.5) / p["R"], rel=1e-12)
    assert c.finite_difference == pytest.approx(c.exact, rel=1e-2)


def test_gradients_finite_on_a_fine_sweep():
    """No inf/nan anywhere in 0 < x <= 2 (branch clamps, the series bands, both ends)."""
    p = params()
    syms = {k: ca.SX.sym(k) for k in ("d", "R", "K")}
    out = evaluate({**p, **syms})
    y = ca.vertcat(*(out[k] for k in OUTPUTS))
    J = ca.Function("J", [ca.vertcat(*syms.values())], [ca.jacobian(y, ca.vertcat(*syms.values()))])
    xs = np.concatenate([np.geomspace(1e-12, 1e-2, 60), np.linspace(1e-2, 2.0, 400),
                         2.0 - np.geomspace(1e-14, 1e-2, 60)])
    Jm = J.map(len(xs))
    args = np.vstack([xs * p["R"], np.full_like(xs, p["R"]), np.full_like(xs, p["K"])])
    vals = np.array(Jm(args))
    assert np.all(np.isfinite(vals))


def test_symbolic_zero_intercepts_at_slot_milling_give_finite_gradient():
    """Zero intercepts passed as symbols (as the sizing NLP does) must not turn the finite slope
    at d = 2R into 0*inf = NaN."""
    p = params(d=2 * params()["R"])
    syms = {k: ca.SX.sym(k) for k in ("d", "A_theta", "A_R")}
    out = evaluate({**p, **syms})
    y = ca.vertcat(out["F_t"], out["H"], out["V"])
    x = ca.vertcat(*syms.values())
    J = np.array(ca.Function("J", [x], [ca.jacobian(y, x)])([p["d"], 0.0, 0.0]))
    assert np.all(np.isfinite(J))
