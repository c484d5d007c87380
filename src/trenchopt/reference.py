"""Table 1 of Vu et al. (2017), the KIOST UTV, as analyze() inputs (model.md, reference values).

k_theta = 717.8 N (k_R/K; the table's 781 N is a transposition). Weights with g = 9.81 as the table.
The values the paper does not give are stated assumptions, marked below.
"""
from __future__ import annotations

TABLE1 = {
    "R": 0.25, "B": 0.5, "m": 10, "n": 10, "d": 0.3, "U": 0.083, "f": 1.0,
    "r": 1.2e-3, "K": 1.8, "k_theta": 1292.0 / 1.8,
    "W": 294.3e3, "B_T": 7.182e3 + 59.566e3,
    "W_v": 264.9e3, "B_v": 59.566e3, "W_r": 6.867e3, "B_r": 7.182e3,
    "C_T": 0.6, "mu": 0.1, "rho_water": 1025.0, "g": 9.81,
    # assumptions (not in the paper): granite-like rock, a pick and its block, no auxiliaries
    "rho_rock": 2600.0, "C_D": 1.0, "h_ct": 0.05, "w_ct": 0.025, "P_aux": 0.0,
    # assumptions: the geometry of sizing.md's reference study, CG over the track centre
    "L_track": 3.0, "c_front": 0.5, "X1": 0.0,
}

# The paper's printed Table 1 outputs at d = 0.3 m (SI).
TABLE1_PRINTED = {
    "F_t": 94.863e3, "T": 23.72e3, "Q": 672.7e3, "H": 177.96e3, "P_r_PS": 202.7, "P_H_PS": 20.1,
    "f_theta_max": 4.8658e3, "V_max_sweep": 29.486e3,
}
