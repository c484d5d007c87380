"""Power, specific energy and the traction limits (model.md; eqs 21-22, 41-43, 47-57).

The references are model.md's formulas written out here, not the code's own outputs: P_r from the
inputs, P_r/vdot = e_c under the specific-energy law, and the two traction limits (eq 43, corrected
eq 57) checked by construction, H == D_p exactly where each says the drawbar saturates.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from trenchopt.model import analyze, evaluate
from trenchopt.reference import TABLE1

from .conftest import params

N_POINTS = 60


def _designs(law, seed=11, intercepts=False):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(N_POINTS):
        p = params(law)
        R = rng.uniform(0.16, 0.8)
        p.update(R=R, B=rng.uniform(0.5, 1.5), m=int(rng.integers(1, 16)), n=int(rng.integers(1, 21)),
                 d=rng.uniform(1e-4, 2.0) * R, U=rng.uniform(0.002, 0.33), f=rng.uniform(0.1, 3.2),
                 K=rng.uniform(0.0, 2.5), r=rng.uniform(5e-4, 5e-3), C_T=rng.uniform(0.2, 0.9))
        if i == 0:
            p["d"] = 2 * R
        if law == "given":
            p["k_theta"] = rng.uniform(100.0, 5000.0)
        else:
            p["e_c"] = rng.uniform(2e6, 100e6)
        if intercepts:
            p["A_theta"], p["A_R"] = rng.uniform(0.0, 1000.0, 2)
        out.append(p)
    return out


def _F_t_reference(p, k_theta):
    """Eq 21 with the intercept term, from the inputs."""
    u_t = 2 * math.pi * p["R"] * p["f"]
    theta_m = math.acos(1 - p["d"] / p["R"])
    return (p["m"] * k_theta * p["U"] * p["d"] / (p["r"] * u_t)
            + p["m"] * p["n"] * p["A_theta"] * theta_m / (2 * math.pi))


@pytest.mark.parametrize("intercepts", [False, True])
def test_cutting_power_is_force_times_tip_speed(intercepts):
    """P_r = F_t*u_t = 2*pi*f*T (eq 48), and F_t, T from eq 21-22."""
    for p in _designs("given", intercepts=intercepts):
        o = evaluate(p)
        F_t = _F_t_reference(p, p["k_theta"])
        u_t = 2 * math.pi * p["R"] * p["f"]
        assert float(o["F_t"]) == pytest.approx(F_t, rel=1e-12)
        assert float(o["T"]) == pytest.approx(F_t * p["R"], rel=1e-12)
        assert float(o["u_t"]) == pytest.approx(u_t, rel=1e-15)
        assert float(o["P_r"]) == pytest.approx(F_t * u_t, rel=1e-12)
        assert float(o["P_r"]) == pytest.approx(2 * math.pi * p["f"] * float(o["T"]), rel=1e-12)
        if not intercepts:  # with proportional forces P_r = m*k_theta*U*d/r, free of R and f
            assert float(o["P_r"]) == pytest.approx(p["m"] * p["k_theta"] * p["U"] * p["d"] / p["r"],
                                                    rel=1e-12)


def test_specific_energy_law_gives_rock_energy_per_volume():
    """k_theta = e_c*(B/m)*r makes P_r = e_c*vdot exactly, whatever m, n, R, f, d (model.md)."""
    for p in _designs("specific_energy"):
        o = evaluate(p, "specific_energy")
        vdot = p["U"] * p["B"] * p["d"]
        assert float(o["vdot"]) == pytest.approx(vdot, rel=1e-15)
        assert float(o["k_theta"]) == pytest.approx(p["e_c"] * p["B"] / p["m"] * p["r"], rel=1e-15)
        assert float(o["P_r"]) / vdot == pytest.approx(p["e_c"], rel=1e-12)


def test_specific_energy_law_is_independent_of_rings():
    """An optimiser cannot get cheap cutting by removing rings under this law."""
    base = params("specific_energy")
    P = [float(evaluate({**base, "m": m}, "specific_energy")["P_r"]) for m in (1, 3, 10, 15)]
    assert np.ptp(P) <= 1e-12 * P[0]
    assert P[0] == pytest.approx(base["e_c"] * base["U"] * base["B"] * base["d"], rel=1e-12)


@pytest.mark.parametrize("law", ["given", "specific_energy"])
def test_process_and_overall_specific_energy(law):
    """E_s = (P_r + P_H)/vdot (eqs 52-53), E_sT = P_T/vdot (eq 50), P_H = H*U (eq 47)."""
    for p in _designs(law, intercepts=True):
        o = {k: float(v) for k, v in evaluate(p, law).items()}
        vdot = p["U"] * p["B"] * p["d"]
        assert o["P_H"] == pytest.approx(o["H"] * p["U"], rel=1e-14)
        assert o["E_s"] == pytest.approx((o["P_r"] + o["P_H"]) / vdot, rel=1e-12)
        assert o["E_s"] == pytest.approx(o["P_r"] / vdot + o["H"] / (p["B"] * p["d"]), rel=1e-12)
        assert o["P_T"] == pytest.approx(o["P_r"] + o["P_H"] + o["P_L"], rel=1e-14)
        assert o["E_sT"] == pytest.approx(o["P_T"] / vdot, rel=1e-12)


def test_losses_and_densities_written_out():
    """Eqs 35-37, 54-55 and P_L, P_A of model.md, at Table 1 with a nonzero P_aux."""
    p = params(P_aux=1234.0)
    o = {k: float(v) for k, v in evaluate(p).items()}
    u_t = 2 * math.pi * p["R"] * p["f"]
    vdot = p["U"] * p["B"] * p["d"]
    F_F = p["mu"] * p["rho_rock"] * vdot * u_t
    F_W = 0.5 * p["C_D"] * p["h_ct"] * p["w_ct"] * p["rho_water"] * u_t**2
    S = 2 * math.pi * p["R"] / p["n"]
    assert o["F_F"] == pytest.approx(F_F, rel=1e-14)
    assert o["F_W"] == pytest.approx(F_W, rel=1e-14)
    assert o["tau_w"] == pytest.approx(0.5 * p["C_D"] * p["h_ct"] / S * p["rho_water"] * u_t**2, rel=1e-14)
    assert o["P_L"] == pytest.approx((F_F + p["m"] * p["n"] * F_W) * u_t + 1234.0, rel=1e-14)
    assert o["P_A"] == pytest.approx(0.5 * p["rho_rock"] * vdot * u_t**2, rel=1e-14)
    theta_m = math.acos(1 - p["d"] / p["R"])
    assert o["Q"] == pytest.approx(o["P_r"] / (p["R"] * theta_m * p["B"]), rel=1e-14)
    assert o["Q_N"] == pytest.approx(2 * o["P_r"] / (math.pi * p["R"] * p["B"]), rel=1e-14)


@pytest.mark.parametrize("law", ["given", "specific_energy"])
def test_corrected_eq57_saturates_the_drawbar(law):
    """Eq 57 (corrected, no factor 2): at F_t = F_t_max, H == D_p exactly.

    F_t is proportional to k_theta (no intercepts) and H/F_t, V/F_t do not depend on it, so scaling
    the tool constant by F_t_max/F_t puts the drum at F_t_max.
    """
    key = "k_theta" if law == "given" else "e_c"
    checked = 0
    for p in _designs(law, seed=12):
        o = evaluate(p, law)
        F_t_max, F_t = float(o["F_t_max"]), float(o["F_t"])
        if not (float(o["H_over_F_t"]) + p["C_T"] * float(o["V_over_F_t"]) > 0 and F_t_max > 0):
            continue  # eq 57 holds where its denominator is positive
        q = {**p, key: p[key] * F_t_max / F_t}
        s = {k: float(v) for k, v in evaluate(q, law).items()}
        assert s["F_t"] == pytest.approx(F_t_max, rel=1e-12)
        assert s["H"] == pytest.approx(s["D_p"], rel=1e-11)
        # the printed eq 57 (with its factor 2) would overshoot the drawbar pull
        q2 = {**p, key: p[key] * 2 * F_t_max / F_t}
        s2 = evaluate(q2, law)
        assert float(s2["H"]) > float(s2["D_p"])
        checked += 1
    assert checked > N_POINTS // 2


def test_corrected_eq57_at_table1():
    """Table 1 at C_T = 0.43: F_t_max = C_T*(W - B_T)/(H/F_t + C_T*V/F_t), written out."""
    o = analyze({**TABLE1, "C_T": 0.43})
    expected = 0.43 * (294.3e3 - 66.748e3) / (o["H_over_F_t"] + 0.43 * o["V_over_F_t"])
    assert o["F_t_max"] == pytest.approx(expected, rel=1e-12)
    assert o["F_t_max"] < o["F_t"]  # the machine cannot feed its drum (sizing.md)


def test_eq43_least_weight_saturates_the_drawbar():
    """Eq 43: W_min = H/C_T + V + B_T; with W = W_min the drawbar pull equals H exactly."""
    for p in _designs("given", seed=13, intercepts=True):
        o = evaluate(p)
        W_min = float(o["H"]) / p["C_T"] + float(o["V"]) + p["B_T"]
        assert float(o["W_min"]) == pytest.approx(W_min, rel=1e-12)
        if W_min <= 0:
            continue
        s = evaluate({**p, "W": W_min})
        assert float(s["H"]) == pytest.approx(float(s["D_p"]), rel=1e-11)
        # any lighter and the tracks cannot feed the drum
        lighter = evaluate({**p, "W": W_min * (1 - 1e-6)})
        assert float(lighter["H"]) > float(lighter["D_p"])


def test_drawbar_pull_and_normal_load_written_out():
    """Eq 41 and N = W - B_T - V, with the mass model of sizing.md."""
    p = params(load_mode="mass_model")
    o = {k: float(v) for k, v in evaluate(p, "given", "mass_model").items()}
    g = p["g"]
    M_r = p["rho_r_eq"] * math.pi * p["R"] ** 2 * p["B"]
    M_b = p["mass"] - p["M_v0"] - M_r
    W = p["mass"] * g
    B_T = g * (p["beta_v"] * p["M_v0"] + p["beta_r"] * M_r + p["rho_water"] / p["rho_ballast"] * M_b)
    assert o["M_r"] == pytest.approx(M_r, rel=1e-14)
    assert M_r == pytest.approx(700.0, rel=2e-3)  # sizing.md: 700 kg at R = 0.25, B = 0.5
    assert o["W"] == pytest.approx(W, rel=1e-14)
    assert o["B_T"] == pytest.approx(B_T, rel=1e-14)
    assert o["N"] == pytest.approx(W - B_T - o["V"], rel=1e-14)
    assert o["D_p"] == pytest.approx(p["C_T"] * (W - B_T - o["V"]), rel=1e-14)
    X2 = p["L_track"] / 2 + p["c_front"] + p["R"]
    X3 = p["R"] - p["d"]
    M_p = ((o["W_v"] - o["B_v"]) * p["X1"] + (o["W_r"] - o["B_r"] - o["V"]) * X2 - o["H"] * X3)
    assert o["M_p"] == pytest.approx(M_p, rel=1e-13)
    assert o["e"] == pytest.approx(M_p / o["N"], rel=1e-13)
