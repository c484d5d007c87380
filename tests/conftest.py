"""Shared inputs for the validation suite, and one probe (the process pools a test starts).

No expected number lives here: every expected number in the tests comes from model.md /
sizing.md, from quadrature, from the discrete cutter sum, from mpmath or from finite differences.
"""
from __future__ import annotations

import numpy as np
import pytest

from trenchopt.model import DEFAULTS
from trenchopt.reference import TABLE1

# Mass model of sizing.md's reference study (Table 1 carrier, steel ballast).
MASS_MODEL = {"M_v0": 27000.0, "rho_r_eq": 7130.0, "beta_v": 0.2249, "beta_r": 1.046,
              "rho_ballast": 7850.0}
DIRECT_LOADS = ("W", "B_T", "W_v", "B_v", "W_r", "B_r")

# e_c of sizing.md: Table 1's k_theta/(r*s) = 717.8/(1.2e-3*0.05) = 11.96 MJ/m^3, "use 12".
E_C = 12e6


def table1_params(**overrides) -> dict:
    """Table 1 as a complete ``model.evaluate`` input dict (law 'given', loads 'direct')."""
    p = {**DEFAULTS, **TABLE1}
    p.update(overrides)
    return p


def params(law: str = "given", load_mode: str = "direct", **overrides) -> dict:
    """Table 1 adapted to a cutting law and a load mode, as an ``evaluate`` input dict."""
    p = table1_params()
    if law == "specific_energy":
        del p["k_theta"]
        p["e_c"] = E_C
    if load_mode == "mass_model":
        for k in DIRECT_LOADS:
            del p[k]
        p.update(MASS_MODEL)
        p["mass"] = 35000.0  # > M_v0 + M_r = 27700 kg: 7.3 t of ballast
    p.update(overrides)
    return p


def pytest_collection_modifyitems(config, items):
    """@pytest.mark.slow runs only when asked for: ``-m slow`` (or any -m naming it) or
    TRENCHOPT_SLOW=1; the default run stays fast."""
    import os

    if "slow" in (config.getoption("-m") or "") or os.environ.get("TRENCHOPT_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow: run with -m slow or TRENCHOPT_SLOW=1")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def rng():
    return np.random.default_rng(20171016)


@pytest.fixture
def pools_started(monkeypatch):
    """The process pools started while the test runs (each ProcessPoolExecutor built), in order."""
    import concurrent.futures

    started = []

    class Counted(concurrent.futures.ProcessPoolExecutor):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            started.append(self)

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", Counted)
    return started


@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler for the test's duration: a shell starts background jobs with
    SIGINT ignored, and Python then installs none (PyErr_SetInterrupt does nothing, a SIGINT
    is lost), so a test that simulates a Ctrl-C needs it in place."""
    import signal

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)
