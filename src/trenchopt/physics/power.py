"""Power, production and energy (model.md; paper eqs 45-56)."""
from __future__ import annotations

from .backend import pi


def excavation_rate(U, B, d):
    """vdot = U*B*d (eq 49) [m^3/s]."""
    return U * B * d


def cutting_power(F_t, u_t):
    """P_r = F_t*u_t = 2*pi*f*T (eq 48) [W]."""
    return F_t * u_t


def thrust_power(H, U):
    """P_H = H*U (eq 47) [W]."""
    return H * U


def loss_power(F_F, F_W, m, n, u_t, P_aux):
    """P_L = (F_F + m*n*F_W)*u_t + P_aux: friction and churning at the tips, plus the rest [W]."""
    return (F_F + m * n * F_W) * u_t + P_aux


def acceleration_power(rho_rock, vdot, u_t):
    """P_A = 0.5*rho_rock*vdot*u_t^2, power to accelerate the cuttings to tip speed [W].

    The paper names P_A without a formula; this is model.md's, reported but not added to P_T.
    """
    return 0.5 * rho_rock * vdot * u_t**2


def total_power(P_r, P_H, P_L):
    """P_T = P_r + P_H + P_L (eqs 45, 51) [W]."""
    return P_r + P_H + P_L


def specific_energy(power, vdot):
    """Energy per excavated volume, power/vdot: E_sT with P_T (eq 50), E_s with P_r + P_H (eqs 52-53) [J/m^3]."""
    return power / vdot


def power_density(P_r, R, theta_m, B):
    """Q = P_r/(R*theta_m*B), power per cutting surface (eq 54) [W/m^2]."""
    return P_r / (R * theta_m * B)


def nominal_power_density(P_r, R, B):
    """Q_N = 2*P_r/(pi*R*B) (eq 55) [W/m^2]."""
    return 2.0 * P_r / (pi * R * B)
