"""The m*n individual cutters summed at their actual angles (model.md, Discrete cutters).

The integral model is the time average of this one: an independent check of the closed forms,
and the source of the peak torque and axle loads that the drive and bearings see. numpy only.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .forces import tool_force
from .kinematics import exit_angle


@dataclass(frozen=True)
class CutterHistory:
    """Instantaneous drum loads over one cutter pitch of rotation, 2*pi/(m*n)."""

    phase: np.ndarray  # drum rotation angle from the start of the pitch [rad]
    T: np.ndarray  # torque [N m]
    H: np.ndarray  # horizontal axle force [N]
    V: np.ndarray  # vertical axle force [N]

    def mean(self, name: str) -> float:
        return float(np.mean(getattr(self, name)))

    def peak(self, name: str) -> float:
        return float(np.max(getattr(self, name)))


def simulate_cutters(
    R, m, n, d, U, f, k_theta, k_R, r, A_theta=0.0, A_R=0.0, samples: int = 4000
) -> CutterHistory:
    """Sum the forces of the m*n cutters over one pitch, sampled at the midpoints of `samples` steps.

    Cutter i of ring j sits at psi + 2*pi*(i + j/m)/n (rings staggered by 1/m of a pitch); it cuts
    while its angle from entry lies in [0, theta_m), with chip depth U*sin(theta)/(f*n).
    """
    m, n = int(m), int(n)
    pitch = 2.0 * np.pi / (m * n)
    psi = (np.arange(samples) + 0.5) * pitch / samples
    offsets = 2.0 * np.pi * (np.arange(n)[None, :] + np.arange(m)[:, None] / m).ravel() / n
    theta = np.mod(psi[:, None] + offsets[None, :], 2.0 * np.pi)
    theta_m = float(exit_angle(d / R))
    engaged = theta < theta_m
    l = U * np.sin(theta) / (f * n)
    f_theta = np.where(engaged, tool_force(k_theta, l, r, A_theta), 0.0)
    f_R = np.where(engaged, tool_force(k_R, l, r, A_R), 0.0)
    T = R * f_theta.sum(axis=1)
    H = (f_R * np.sin(theta) + f_theta * np.cos(theta)).sum(axis=1)
    V = (f_R * np.cos(theta) - f_theta * np.sin(theta)).sum(axis=1)
    return CutterHistory(phase=psi, T=T, H=H, V=V)
