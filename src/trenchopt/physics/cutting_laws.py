"""Where k_theta comes from (model.md, Tool forces): the cutting law of a study.

- ``given`` (the paper): k_theta is a property of tool and rock, an input.
- ``specific_energy``: the rock has a cutting specific energy e_c [J/m^3] and each cutter cuts a
  groove of width s = B/m, so f_theta = e_c*s*l, i.e. k_theta = e_c*(B/m)*r; then P_r = e_c*vdot.
"""
from __future__ import annotations

LAWS = ("given", "specific_energy")


def k_theta_from_specific_energy(e_c, B, m, r):
    """k_theta = e_c*(B/m)*r [N]."""
    return e_c * (B / m) * r


def radial_constant(k_theta, K):
    """k_R = K*k_theta [N]."""
    return K * k_theta
