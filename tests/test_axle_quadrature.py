"""The closed forms of F_t, H and V (eqs 21, 31-34) against scipy quadrature of the force integrals.

With m*n cutters spread uniformly the force per unit angle is f'(theta) = (m*n/(2*pi))*f(theta),
f_theta = A_theta + k_theta*l/r, f_R = A_R + K*k_theta*l/r, l = U*sin(theta)/(f*n), and
    F_t = int f'_theta,  H = int (f'_R sin + f'_theta cos),  V = int (f'_R cos - f'_theta sin)
over theta in [0, theta_m], theta_m = acos(1 - d/R). The kernel h(x) is also checked against
mpmath at 40 digits where the code switches to its series (x -> 0, x -> 2).
"""
from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from scipy.integrate import quad

from trenchopt.physics import forces, kinematics

RTOL = 1e-9
EPSREL = 1e-12
N_POINTS = 200


def _theta_m(x):
    # independent of the code's atan2 form; acos(1 - x) is accurate enough for x >= 1e-3
    return math.acos(1.0 - x)


def _quad(fun, t_m, scale=1.0):
    """int_0^t_m fun; `scale` bounds |fun|, so that an integral near zero (V at its sign change)
    is asked for absolute, not relative, accuracy."""
    return quad(fun, 0.0, t_m, epsabs=1e-13 * scale * t_m, epsrel=EPSREL, limit=200)[0]


def _random_cases(seed, count):
    rng = np.random.default_rng(seed)
    # d/R: log-uniform in (1e-3, 2] to cover the series band near 0, plus uniform; both ends
    x = np.concatenate([10 ** rng.uniform(-3, math.log10(2.0), count // 2),
                        rng.uniform(1e-3, 2.0, count - count // 2)])
    x[:4] = [1e-3, 0.05, 1.95, 2.0]
    K = rng.uniform(0.0, 2.5, count)
    return list(zip(x, K))


CASES = _random_cases(31, N_POINTS)


def _ratio_integrals(x, K):
    """(H/F_t, V/F_t) by quadrature for proportional forces (the common factor cancels)."""
    t_m = _theta_m(x)
    F = _quad(lambda t: math.sin(t), t_m)  # int sin = 1 - cos(theta_m) = x
    H = _quad(lambda t: K * math.sin(t) ** 2 + math.sin(t) * math.cos(t), t_m, K + 1)
    V = _quad(lambda t: K * math.sin(t) * math.cos(t) - math.sin(t) ** 2, t_m, K + 1)
    return H / F, V / F


@pytest.mark.parametrize("x, K", CASES)
def test_ratios_against_quadrature(x, K):
    H_ref, V_ref = _ratio_integrals(x, K)
    H, V = forces.axle_force_ratios(x, K)
    scale = max(abs(H_ref), abs(V_ref), 1.0)  # V crosses zero: compare at the scale of the ratios
    assert abs(float(H) - H_ref) <= RTOL * scale
    assert abs(float(V) - V_ref) <= RTOL * scale
    assert float(H) == pytest.approx(H_ref, rel=RTOL)


def _drum(rng):
    return dict(
        R=rng.uniform(0.15, 0.9), m=int(rng.integers(1, 16)), n=int(rng.integers(1, 21)),
        U=rng.uniform(0.002, 0.33), f=rng.uniform(0.2, 3.2), r=rng.uniform(5e-4, 5e-3),
        k_theta=rng.uniform(100.0, 5000.0),
    )


def _force_integrals(x, K, A_theta, A_R, g):
    """(F_t, H, V) by quadrature of the per-angle forces of model.md, with intercepts."""
    t_m = _theta_m(x)
    per_angle = g["m"] * g["n"] / (2 * math.pi)

    def f_theta(t):
        return per_angle * (A_theta + g["k_theta"] * g["U"] * math.sin(t) / (g["f"] * g["n"] * g["r"]))

    def f_R(t):
        return per_angle * (A_R + K * g["k_theta"] * g["U"] * math.sin(t) / (g["f"] * g["n"] * g["r"]))

    bound = f_R(math.pi / 2) + f_theta(math.pi / 2)  # the largest integrand, at most
    F_t = _quad(f_theta, t_m, bound)
    H = _quad(lambda t: f_R(t) * math.sin(t) + f_theta(t) * math.cos(t), t_m, bound)
    V = _quad(lambda t: f_R(t) * math.cos(t) - f_theta(t) * math.sin(t), t_m, bound)
    scale = _quad(lambda t: abs(f_R(t)) + abs(f_theta(t)), t_m, bound)  # the size of the integrands
    return F_t, H, V, scale


@pytest.mark.parametrize("index", range(N_POINTS))
def test_forces_with_intercepts_against_quadrature(index):
    rng = np.random.default_rng(1000 + index)
    x, K = CASES[index]
    g = _drum(rng)
    # a third of the cases with no intercepts (the paper), the rest with random ones
    if index % 3 == 0:
        A_theta = A_R = 0.0
    else:
        A_theta, A_R = rng.uniform(0.0, 2000.0, 2)
    d = x * g["R"]
    u_t = 2 * math.pi * g["R"] * g["f"]
    theta_m = kinematics.exit_angle(x)
    F_prop = forces.proportional_cutting_force(g["m"], g["k_theta"], g["U"], d, g["r"], u_t)
    F_t = forces.net_cutting_force(g["m"], g["n"], g["k_theta"], g["U"], d, g["r"], u_t, theta_m,
                                   A_theta)
    H, V = forces.axle_forces(F_prop, x, K, g["m"], g["n"], A_theta, A_R)

    F_ref, H_ref, V_ref, scale = _force_integrals(x, K, A_theta, A_R, g)
    assert float(F_t) == pytest.approx(F_ref, rel=RTOL)
    assert float(H) == pytest.approx(H_ref, rel=RTOL)
    assert abs(float(V) - V_ref) <= RTOL * scale
    if abs(V_ref) > 1e-3 * scale:
        assert float(V) == pytest.approx(V_ref, rel=1e-7)


@pytest.mark.parametrize("x", [1e-3, 0.3, 1.0, 1.2, 1.7, 2.0])
def test_proportional_force_is_integral_of_f_theta(x):
    """F_t = m*k_theta*U*d/(r*u_t) is int f'_theta without an intercept; the intercept adds
    m*n*A_theta*theta_m/(2*pi), the integral of a constant."""
    g = dict(R=0.25, m=10, n=10, U=0.083, f=1.0, r=1.2e-3, k_theta=717.8)
    F_ref, _, _, _ = _force_integrals(x, 1.8, 0.0, 0.0, g)
    u_t = 2 * math.pi * g["R"] * g["f"]
    F_prop = forces.proportional_cutting_force(g["m"], g["k_theta"], g["U"], x * g["R"], g["r"], u_t)
    assert float(F_prop) == pytest.approx(F_ref, rel=RTOL)
    F_int, _, _, _ = _force_integrals(x, 1.8, 300.0, 0.0, g)
    F_t = forces.net_cutting_force(g["m"], g["n"], g["k_theta"], g["U"], x * g["R"], g["r"], u_t,
                                   kinematics.exit_angle(x), 300.0)
    assert float(F_t) == pytest.approx(F_int, rel=RTOL)
    assert float(F_t - F_prop) == pytest.approx(g["m"] * g["n"] * 300.0 * math.acos(1 - x) / (2 * math.pi),
                                                rel=1e-12)


# ------------------------------------------------------------------ the kernel h(x) at 40 digits

def _h_mp(x):
    with mpmath.workdps(40):
        x = mpmath.mpf(x)
        t = mpmath.acos(1 - x)
        return (t - mpmath.sin(t) * mpmath.cos(t)) / (2 * x)


EDGES = [1e-14, 1e-10, 1e-6, 1e-3, 0.01, 0.0499999, 0.05, 0.0500001, 0.1, 0.5, 1.0, 1.5, 1.9,
         1.9499999, 1.95, 1.9500001, 1.99, 1.999999, 2.0 - 1e-10, 2.0]


@pytest.mark.parametrize("x", EDGES)
@pytest.mark.parametrize("K", [0.0, 1.0, 1.8, 2.5])
def test_ratios_against_mpmath_at_edges(x, K):
    """0/0 at x -> 0 and the infinite d(theta_m)/dx at x -> 2 cost no digits."""
    h = float(_h_mp(x))
    c = 1.0 - x / 2
    H, V = forces.axle_force_ratios(x, K)
    assert float(H) == pytest.approx(K * h + c, rel=1e-14, abs=1e-15)
    assert float(V) == pytest.approx(K * c - h, rel=1e-12, abs=2e-15)


def test_exit_angle_and_sine_against_mpmath():
    for x in EDGES:
        with mpmath.workdps(40):
            t = mpmath.acos(1 - mpmath.mpf(x))
            s = mpmath.sin(t)
        assert float(kinematics.exit_angle(x)) == pytest.approx(float(t), rel=1e-15)
        assert float(kinematics.sin_exit_angle(x)) == pytest.approx(float(s), rel=1e-15, abs=1e-30)


def test_vectorised_ratios_match_scalar():
    xs = np.array([c[0] for c in CASES])
    Ks = np.array([c[1] for c in CASES])
    H, V = forces.axle_force_ratios(xs, Ks)
    for i in range(0, N_POINTS, 17):
        h, v = forces.axle_force_ratios(float(xs[i]), float(Ks[i]))
        assert H[i] == h and V[i] == v
