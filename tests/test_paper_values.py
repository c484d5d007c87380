"""Every reference value of model.md's "Reference values" section (and sizing.md's D_p figures).

Figures 5-6 were read off the paper's plots: model.md asks for 0.01 in the ratios and 0.02 in d/R,
with the "at d/R" statements located by root finding / minimisation on the closed forms. Table 1
numbers are tested to half a unit in the last digit model.md prints, and the paper's own printed
figures to 0.5 %.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from trenchopt.model import analyze, evaluate
from trenchopt.physics.forces import axle_force_ratios
from trenchopt.reference import TABLE1, TABLE1_PRINTED

from .conftest import table1_params

PS = 735.49875  # W, metric horsepower (model.md)
RATIO_TOL = 0.01  # in H/F_t, V/F_t (read off the paper's figures)
XTOL = 0.02  # in d/R


def ratios(x, K):
    h, v = axle_force_ratios(x, K)
    return float(h), float(v)


def H_ratio(x, K):
    return ratios(x, K)[0]


def V_ratio(x, K):
    return ratios(x, K)[1]


def argmax_H(K):
    res = minimize_scalar(lambda x: -H_ratio(x, K), bounds=(0.05, 1.95), method="bounded",
                          options={"xatol": 1e-10})
    assert res.success
    return res.x, -res.fun


def root(fun, lo, hi):
    return brentq(fun, lo, hi, xtol=1e-14)


# --------------------------------------------------------------------------- Figures 5 and 6

@pytest.mark.parametrize("K", [1.0, 2.0, 1.8, 0.0, 2.5])
def test_limits_as_depth_vanishes(K):
    """H/F_t -> 1 and V/F_t -> K as d -> 0 (the closed forms are 0/0 there)."""
    for x in (1e-14, 1e-10):
        h, v = ratios(x, K)
        assert h == pytest.approx(1.0, abs=1e-4)
        assert v == pytest.approx(K, abs=1e-4)
    # and the approach is sqrt-like, not a jump: h - 1 = K*(2/3)*sqrt(2x) + O(x)
    x = 1e-8
    h, v = ratios(x, K)
    assert h - 1.0 == pytest.approx(K * (2 / 3) * math.sqrt(2 * x) - x / 2, rel=1e-6, abs=1e-15)


def test_K1_statements():
    K = 1.0
    x_max, h_max = argmax_H(K)
    # the paper: maximum 1.37 at d/R = 0.5
    assert x_max == pytest.approx(0.5, abs=XTOL)
    assert h_max == pytest.approx(1.37, abs=RATIO_TOL)
    # model.md's closed-form figures: 1.364 at 0.504
    assert x_max == pytest.approx(0.504, abs=5e-4)
    assert h_max == pytest.approx(1.364, abs=5e-4)
    # at d/R = 0.5, V/F_t = 0.13
    assert H_ratio(0.5, K) == pytest.approx(1.37, abs=RATIO_TOL)
    assert V_ratio(0.5, K) == pytest.approx(0.13, abs=RATIO_TOL)
    # V = 0 at d/R = 0.64
    assert root(lambda x: V_ratio(x, K), 0.3, 1.9) == pytest.approx(0.64, abs=XTOL)


def test_K2_statements():
    K = 2.0
    # H/F_t = 2 at d/R = 0.55 (first crossing, on the rising branch)
    assert root(lambda x: H_ratio(x, K) - 2.0, 0.1, 0.9) == pytest.approx(0.55, abs=XTOL)
    # maximum 2.07 at d/R = 0.92 (the paper's text: 0.9)
    x_max, h_max = argmax_H(K)
    assert x_max == pytest.approx(0.92, abs=XTOL)
    assert x_max == pytest.approx(0.9, abs=XTOL + 0.005)  # the paper's 0.9, read off a plot
    assert h_max == pytest.approx(2.07, abs=RATIO_TOL)
    # V/F_t = 1 at d/R = 0.425
    assert root(lambda x: V_ratio(x, K) - 1.0, 0.1, 0.9) == pytest.approx(0.425, abs=XTOL)
    # V = 0 at d/R = 1.18
    assert root(lambda x: V_ratio(x, K), 0.5, 1.99) == pytest.approx(1.18, abs=XTOL)


@pytest.mark.parametrize(
    "x, K, H_expected, V_expected",
    [
        (0.15, 1.0, 1.28, 0.57),
        (0.15, 2.0, 1.64, 1.49),
        (0.75, 1.0, 1.34, -0.09),  # printed "20.9": a lost minus sign and decimal
        (0.75, 2.0, 2.06, 0.53),
    ],
)
def test_values_at_depth(x, K, H_expected, V_expected):
    h, v = ratios(x, K)
    assert h == pytest.approx(H_expected, abs=RATIO_TOL)
    assert v == pytest.approx(V_expected, abs=RATIO_TOL)


def test_printed_V_at_015_for_K2():
    """The paper prints 1.5 for V/F_t at d/R = 0.15, K = 2 (model.md: 1.49)."""
    assert V_ratio(0.15, 2.0) == pytest.approx(1.5, abs=RATIO_TOL)


@pytest.mark.parametrize("K", [0.0, 1.0, 1.8, 2.0, 2.5])
def test_slot_milling(K):
    """d/R = 2: H/F_t = K*pi/4 (0.785 .. 1.571), V/F_t = -pi/4 whatever K. Exact."""
    h, v = ratios(2.0, K)
    assert h == pytest.approx(K * math.pi / 4, rel=1e-13, abs=1e-15)
    assert v == pytest.approx(-math.pi / 4, rel=1e-13)


def test_slot_milling_printed_range():
    assert H_ratio(2.0, 1.0) == pytest.approx(0.785, abs=5e-4)
    assert H_ratio(2.0, 2.0) == pytest.approx(1.571, abs=5e-4)


def test_K18_V_zero_near_11():
    """The paper: V = 0 near d/R = 1.1 for K = 1.8 (Table 1's tools)."""
    assert root(lambda x: V_ratio(x, 1.8), 0.5, 1.99) == pytest.approx(1.1, abs=0.05)


# --------------------------------------------------------------------------- Table 1

@pytest.fixture(scope="module")
def table1():
    return analyze(TABLE1)


def test_table1_k_theta_is_kR_over_K():
    assert TABLE1["k_theta"] == pytest.approx(717.8, abs=0.05)  # model.md: not the printed 781


@pytest.mark.parametrize(
    "name, scale, expected, half_unit",
    [
        ("F_t", 1e3, 94.82, 0.005),
        ("T", 1e3, 23.70, 0.005),
        ("Q", 1e3, 672.4, 0.05),
        ("vdot", 1.0, 0.01245, 5e-7),
        ("H", 1e3, 177.9, 0.05),
        ("P_r", 1e3, 148.9, 0.05),
        ("P_r", PS, 202.5, 0.05),
        ("P_H", 1e3, 14.76, 0.005),
        ("P_H", PS, 20.07, 0.005),
        ("f_theta_max", 1e3, 4.965, 5e-4),  # the erratum value; the paper prints 4.8658
    ],
)
def test_table1_model_md_values(table1, name, scale, expected, half_unit):
    assert table1[name] / scale == pytest.approx(expected, abs=half_unit)


def test_table1_radial_force_is_K_times_tangential(table1):
    assert table1["f_R_max"] == pytest.approx(TABLE1["K"] * table1["f_theta_max"], rel=1e-12)
    assert table1["f_R_max"] / 1e3 == pytest.approx(1.8 * 4.965, abs=1e-3)


def test_table1_f_theta_max_formula(table1):
    """d/R = 1.2 > 1: the largest chip depth is at theta = pi/2, f_theta_max = k_theta*U/(r*f*n)."""
    p = TABLE1
    assert table1["f_theta_max"] == pytest.approx(
        p["k_theta"] * p["U"] / (p["r"] * p["f"] * p["n"]), rel=1e-12)


def test_table1_erratum_eq26_reproduces_printed_value(table1):
    """The paper's 4.8658 kN is eq 26-27 applied beyond its range (d/R = 1.2): 2*pi*T*sqrt(2R/d-1)/(m*n*R)."""
    p = TABLE1
    eq26 = 2 * math.pi * table1["T"] * math.sqrt(2 * p["R"] / p["d"] - 1) / (p["m"] * p["n"] * p["R"])
    assert eq26 == pytest.approx(TABLE1_PRINTED["f_theta_max"], rel=1e-3)
    assert table1["f_theta_max"] > 1.01 * eq26  # and the right value is not that


@pytest.mark.parametrize(
    "name, scale, printed",
    [
        ("F_t", 1.0, TABLE1_PRINTED["F_t"]),
        ("T", 1.0, TABLE1_PRINTED["T"]),
        ("Q", 1.0, TABLE1_PRINTED["Q"]),
        ("H", 1.0, TABLE1_PRINTED["H"]),
        ("P_r", PS, TABLE1_PRINTED["P_r_PS"]),
        ("P_H", PS, TABLE1_PRINTED["P_H_PS"]),
    ],
)
def test_table1_paper_printed_values(table1, name, scale, printed):
    assert table1[name] / scale == pytest.approx(printed, rel=5e-3)


def test_table1_printed_constants_agree_with_model_md():
    """The reference module's transcription of the paper's printed outputs."""
    assert TABLE1_PRINTED["F_t"] == 94.863e3
    assert TABLE1_PRINTED["H"] == 177.96e3
    assert TABLE1_PRINTED["V_max_sweep"] == 29.486e3


@pytest.mark.parametrize("C_T, expected_kN", [(0.43, 101.9), (0.6, 142.2)])
def test_drawbar_pull_sizing_md(C_T, expected_kN):
    """sizing.md: D_p = 0.43*(294.3 - 66.75 + 9.49) = 101.9 kN (142.2 kN at C_T = 0.6)."""
    out = analyze({**TABLE1, "C_T": C_T})
    assert out["D_p"] / 1e3 == pytest.approx(expected_kN, abs=0.05)
    # the terms sizing.md spells out
    assert out["W"] / 1e3 == pytest.approx(294.3, abs=5e-4)
    assert out["B_T"] / 1e3 == pytest.approx(66.75, abs=5e-3)
    assert -out["V"] / 1e3 == pytest.approx(9.49, abs=5e-3)
    # and the Table 1 machine cannot feed its drum: H = 177.9 kN > D_p
    assert out["H"] > out["D_p"]


def _V_of_depth(d):
    return float(evaluate(table1_params(d=d))["V"])


def _V_reference(d):
    """V(d) written out from model.md with numpy's acos (no code under test): V/F_t * F_t."""
    p = TABLE1
    x = d / p["R"]
    t = math.acos(1.0 - x)
    S, C = math.sin(t), math.cos(t)
    v_ratio = (p["K"] * S**2 / 2 - (t - S * C) / 2) / x
    F_t = p["m"] * p["k_theta"] * p["U"] * d / (p["r"] * 2 * math.pi * p["R"] * p["f"])
    return v_ratio * F_t


def test_table1_maximum_down_thrust():
    """Table 1's "maximum down thrust" 29.486 kN is the largest V over a sweep of d in (0, 2R].

    The closed forms give 29.09 kN at d = 0.1286 m (d/R = 0.514), 1.35 % below the paper's
    figure (the paper's F_t is itself 0.05 % high); model.md asks for about 2 %.
    """
    R = TABLE1["R"]
    ds = np.linspace(1e-6, 2 * R, 4001)
    V = evaluate(table1_params(d=ds))["V"]
    i = int(np.argmax(V))
    bracket = (ds[max(i - 1, 0)], ds[i + 1])
    res = minimize_scalar(lambda d: -_V_of_depth(d), bounds=bracket, method="bounded",
                          options={"xatol": 1e-12})
    V_max, d_at = -res.fun, res.x
    assert V_max >= V[i] - 1e-9 * abs(V[i])
    assert V_max == pytest.approx(TABLE1_PRINTED["V_max_sweep"], rel=0.02)
    # against model.md's formulas written out independently
    ref = minimize_scalar(lambda d: -_V_reference(d), bounds=(0.05, 0.25), method="bounded",
                          options={"xatol": 1e-12})
    assert V_max == pytest.approx(-ref.fun, rel=1e-9)
    assert d_at == pytest.approx(ref.x, abs=1e-5)
    assert d_at / R == pytest.approx(0.514, abs=0.002)
    # at Table 1's own d = 0.3 V is negative: the drum pulls itself into the cut
    assert _V_of_depth(0.3) < 0
    assert _V_of_depth(0.3) == pytest.approx(_V_reference(0.3), rel=1e-12)
