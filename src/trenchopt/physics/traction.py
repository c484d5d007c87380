"""Weight, buoyancy, traction and balance (model.md; paper eqs 38-44, 57; sizing.md mass model)."""
from __future__ import annotations

from . import backend as bk

G_STANDARD = 9.80665


def weight(mass, g):
    """W = M*g [N]."""
    return mass * g


def drum_mass(rho_r_eq, R, B):
    """M_r = rho_r_eq*pi*R^2*B: drum assembly mass scaled with its envelope (sizing.md) [kg]."""
    return rho_r_eq * bk.pi * R**2 * B


def system_loads(M_v0, M_r, M_b, beta_v, beta_r, beta_b, g):
    """Weights and buoyancies of the mass model (sizing.md) [N].

    Returns (W, B_T, W_v, B_v, W_r, B_r): the vehicle carries the ballast.
    """
    W_v = weight(M_v0 + M_b, g)
    B_v = g * (beta_v * M_v0 + beta_b * M_b)  # buoyancy (eqs 38-39) as fractions of weight
    W_r = weight(M_r, g)
    B_r = g * beta_r * M_r
    return W_v + W_r, B_v + B_r, W_v, B_v, W_r, B_r


def drum_axle_offset(L_track, c_front, R):
    """X2 = L_track/2 + c_front + R, drum axle ahead of the track centre [m]."""
    return 0.5 * L_track + c_front + R


def thrust_height(R, d):
    """X3 = R - d, height of H (the axle) above the surface the tracks stand on [m]."""
    return R - d


def normal_load(W, B_T, V):
    """N = W - B_T - V, the track normal load; N > 0 keeps the vehicle on the ground [N]."""
    return W - B_T - V


def drawbar_pull(C_T, W, B_T, V):
    """D_p = C_T*(W - (V + B_T)) (eq 41) [N]; the tracks feed the drum if H <= D_p (eq 42)."""
    return C_T * normal_load(W, B_T, V)


def least_weight(H, V, B_T, C_T):
    """Eq 43: the least weight W with H <= D_p, W = H/C_T + V + B_T [N]."""
    return H / C_T + V + B_T


def largest_cutting_force(C_T, W, B_T, h_ratio, v_ratio):
    """Corrected eq 57: F_t_max = C_T*(W - B_T)/(H/F_t + C_T*V/F_t) [N].

    The paper prints a factor 2 that eq 42 does not support (model.md erratum). Valid where the
    denominator is positive.
    """
    return C_T * (W - B_T) / (h_ratio + C_T * v_ratio)


def pitching_moment(W_v, B_v, W_r, B_r, V, H, X1, X2, X3):
    """M_p = (W_v - B_v)*X1 + (W_r - B_r - V)*X2 - H*X3 about the track-contact centre (eq 44) [N m]."""
    return (W_v - B_v) * X1 + (W_r - B_r - V) * X2 - H * X3


def load_eccentricity(M_p, N):
    """e = M_p/N: |e| <= L_track/6 keeps the ground pressure positive along the track [m]."""
    return M_p / N
