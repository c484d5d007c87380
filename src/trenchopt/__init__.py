"""trenchopt: design optimisation of up-milling rock-cutting drums on underwater tracked vehicles.

The public names load on first use, so that ``trenchopt --help`` pays for none of casadi,
cvxpy, pandas or matplotlib.
"""
from __future__ import annotations

import importlib

__version__ = "0.1.0"

_PUBLIC = {
    "analyze": "model", "evaluate": "model",
    "check_partials": "derivatives", "assert_partials": "derivatives",
    "simulate_cutters": "physics.discrete",
    "TrenchoptError": "errors", "InputError": "errors", "InfeasibleError": "errors",
    "SolverError": "errors",
}
__all__ = [*_PUBLIC, "__version__"]


def __getattr__(name: str):
    if name in _PUBLIC:
        return getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
    raise AttributeError(f"module 'trenchopt' has no attribute {name!r}")
