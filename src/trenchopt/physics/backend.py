"""The float / numpy / CasADi shim that lets each physics function be written once.

Overridden, and nothing else: ``sin cos sqrt atan2 acos where fmin fmax``.
Each dispatches to CasADi when any argument is a CasADi type (SX, MX, DM) and to numpy
otherwise, so a function of these evaluates on floats, numpy arrays (vectorised) and symbols.
Physics code must not branch with a Python ``if`` on a value: use :func:`where`.
"""
from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

pi = float(np.pi)

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_symbolic(*args: Any) -> bool:
    """True when any argument is a CasADi SX/MX/DM."""
    return any(isinstance(a, _CASADI_TYPES) for a in args)


def _unary(np_fun, ca_fun):
    def fun(x):
        return ca_fun(x) if is_symbolic(x) else np_fun(x)

    fun.__name__ = np_fun.__name__
    return fun


sin = _unary(np.sin, ca.sin)
cos = _unary(np.cos, ca.cos)
sqrt = _unary(np.sqrt, ca.sqrt)
acos = _unary(np.arccos, ca.acos)


def atan2(y, x):
    return ca.atan2(y, x) if is_symbolic(y, x) else np.arctan2(y, x)


def fmin(a, b):
    return ca.fmin(a, b) if is_symbolic(a, b) else np.minimum(a, b)


def fmax(a, b):
    return ca.fmax(a, b) if is_symbolic(a, b) else np.maximum(a, b)


def where(condition, if_true, if_false):
    """Elementwise select. Both branches are evaluated: keep each finite on the whole domain."""
    if is_symbolic(condition, if_true, if_false):
        return ca.if_else(condition, if_true, if_false)
    return np.where(condition, if_true, if_false)


def scalar(value):
    """A 0-d numpy result as a Python float; anything else unchanged."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return float(value)
    if isinstance(value, np.floating):
        return float(value)
    return value
