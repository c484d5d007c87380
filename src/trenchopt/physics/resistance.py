"""Resistance to the drum's rotation under water (model.md; paper eqs 35-37)."""
from __future__ import annotations


def face_friction(mu, rho_rock, vdot, u_t):
    """F_F = mu*rho_rock*vdot*u_t, friction of the cuttings on the face (eq 35) [N]."""
    return mu * rho_rock * vdot * u_t


def tool_drag(C_D, h_ct, w_ct, rho_water, u_t):
    """F_W = 0.5*C_D*h_ct*w_ct*rho_water*u_t^2, hydrodynamic drag of one tool (eq 36) [N]."""
    return 0.5 * C_D * h_ct * w_ct * rho_water * u_t**2


def wall_shear(C_D, h_ct, S, rho_water, u_t):
    """tau_w = 0.5*C_D*(h_ct/S)*rho_water*u_t^2, mean shear on the drum (eq 37) [Pa]."""
    return 0.5 * C_D * (h_ct / S) * rho_water * u_t**2
