"""The integral model against the sum of the m*n individual cutters (model.md, Discrete cutters).

The time averages of the discrete torque and axle forces over one pitch equal the closed forms to
the accuracy of the time step; the peaks are the figures model.md quotes; the peak torque never
exceeds sizing.md's drive_torque bound T + R*f_theta_max.
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from trenchopt.model import evaluate
from trenchopt.physics.discrete import simulate_cutters

from .conftest import table1_params


def _closed_and_discrete(m, n, x, samples=4000, **overrides):
    p = table1_params(m=m, n=n, **overrides)
    p["d"] = x * p["R"]
    out = evaluate(p)
    hist = simulate_cutters(p["R"], m, n, p["d"], p["U"], p["f"], p["k_theta"], p["K"] * p["k_theta"],
                            p["r"], p["A_theta"], p["A_R"], samples=samples)
    return {k: float(v) for k, v in out.items()}, hist


MEAN_CASES = [  # (m, n, d/R), all with m*n >= 10
    (10, 10, 1.2),
    (2, 5, 0.3),
    (5, 4, 1.5),
    (1, 10, 0.8),
    (3, 7, 1.95),
    (4, 4, 1.999),
    (4, 4, 2.0),
    (10, 20, 0.05),
    (2, 5, 0.01),
    (15, 1, 0.6),
    (6, 3, 1.7),
]


@pytest.mark.parametrize("m, n, x", MEAN_CASES)
def test_means_equal_closed_forms(m, n, x):
    out, hist = _closed_and_discrete(m, n, x)
    assert hist.mean("T") == pytest.approx(out["T"], rel=1e-3)
    assert hist.mean("H") == pytest.approx(out["H"], rel=1e-3)
    assert hist.mean("V") == pytest.approx(out["V"], rel=1e-3)


@pytest.mark.parametrize("m, n, x", [(2, 5, 0.3), (5, 4, 1.5), (3, 7, 1.95)])
def test_means_with_intercepts(m, n, x):
    out, hist = _closed_and_discrete(m, n, x, A_theta=400.0, A_R=900.0)
    for name in ("T", "H", "V"):
        assert hist.mean(name) == pytest.approx(out[name], rel=1e-3)


def test_V_near_its_sign_change():
    """K = 1.8: V changes sign near d/R = 1.1; there compare at the scale of F_t."""
    out, hist = _closed_and_discrete(3, 4, 1.1)
    assert abs(out["V"]) < 0.01 * out["F_t"]
    assert abs(hist.mean("V") - out["V"]) <= 1e-4 * out["F_t"]


def test_table1_means_within_1e4():
    out, hist = _closed_and_discrete(10, 10, 1.2)
    for name in ("T", "H", "V"):
        assert hist.mean(name) == pytest.approx(out[name], rel=1e-4)


@pytest.mark.parametrize("m, n, ratio", [(10, 10, 1.03), (1, 3, 1.75)])
def test_table1_peak_to_mean_torque(m, n, ratio):
    _, hist = _closed_and_discrete(m, n, 1.2, samples=20000)
    assert hist.peak("T") / hist.mean("T") == pytest.approx(ratio, abs=0.01)


def _assert_torque_bound(m, n, x, samples):
    out, hist = _closed_and_discrete(m, n, x, samples=samples)
    p = table1_params()
    bound = out["T"] + p["R"] * out["f_theta_max"]
    assert out["T_peak_bound"] == pytest.approx(bound, rel=1e-14)
    assert hist.peak("T") <= bound * (1 + 1e-12), (m, n, x, hist.peak("T"), bound)


BOUND_X = [1e-3, 0.05, 0.3, 0.7, 1.0, 1.2, 1.6, 1.9, 1.999]


@pytest.mark.parametrize("x", BOUND_X)
def test_drive_torque_bound(x):
    """sizing.md's drive_torque: peak discrete torque <= T + R*f_theta_max (m <= 10, n <= 20)."""
    for m, n in itertools.product((1, 2, 3, 5, 7, 10), (1, 2, 3, 4, 6, 9, 13, 20)):
        _assert_torque_bound(m, n, x, samples=600)


def test_drive_torque_bound_single_cutter_is_nearly_tight():
    """m = n = 1 at small depth: the peak is one cutter's force at exit, the bound's second term."""
    out, hist = _closed_and_discrete(1, 1, 0.01, samples=100000)
    p = table1_params()
    # sampled just before the exit: short of the exact peak by about one step's rise of sin
    assert hist.peak("T") == pytest.approx(p["R"] * out["f_theta_max"], rel=1e-3)
    assert hist.peak("T") <= out["T_peak_bound"]


@pytest.mark.slow
def test_drive_torque_bound_full_grid():
    for x in np.linspace(0.02, 1.98, 15):
        for m, n in itertools.product(range(1, 11), range(1, 21)):
            _assert_torque_bound(m, n, float(x), samples=800)
