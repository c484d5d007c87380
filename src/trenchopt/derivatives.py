"""Derivative checking as a public API (after OpenMDAO's check_partials): CasADi's exact
gradients against central finite differences, for any function of named inputs."""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class PartialCheck:
    output: str
    wrt: str
    exact: float
    finite_difference: float

    @property
    def error(self) -> float:
        scale = max(abs(self.exact), abs(self.finite_difference), 1e-300)
        return abs(self.exact - self.finite_difference) / scale


def check_partials(
    fun: Callable[[Mapping], Mapping],
    point: Mapping[str, float],
    wrt: Sequence[str],
    outputs: Sequence[str],
    rel_step: float = 1e-6,
    scheme: str = "central",
) -> list[PartialCheck]:
    """d(output)/d(input) for each pair, exact (CasADi AD) and by central differences.

    `fun` maps a dict of inputs to a dict of outputs and must accept CasADi SX in place of
    floats for the `wrt` names (every physics function and ``model.evaluate`` do).
    `scheme` is "central", or "backward"/"forward" at the edge of a domain (d = 2R).
    """
    if scheme not in ("central", "backward", "forward"):
        raise ValueError(f"scheme={scheme!r}: valid are central, backward, forward")
    syms = {k: ca.SX.sym(k) for k in wrt}
    sym_out = fun({**point, **syms})
    x = ca.vertcat(*syms.values())
    y = ca.vertcat(*(sym_out[o] for o in outputs))
    jac = ca.Function("partials", [x], [ca.jacobian(y, x)])
    x0 = np.array([float(point[k]) for k in wrt])
    J = np.array(jac(x0))
    checks = []
    for j, name in enumerate(wrt):
        h = rel_step * max(abs(x0[j]), 1e-8)
        hi = 0.0 if scheme == "backward" else h
        lo = 0.0 if scheme == "forward" else h
        plus = fun({**point, name: x0[j] + hi})
        minus = fun({**point, name: x0[j] - lo})
        for i, o in enumerate(outputs):
            fd = (float(plus[o]) - float(minus[o])) / (hi + lo)
            checks.append(PartialCheck(o, name, float(J[i, j]), fd))
    return checks


def assert_partials(checks: Sequence[PartialCheck], rtol: float = 1e-5, atol: float = 0.0) -> None:
    """Raise AssertionError listing every partial whose exact and FD values disagree."""
    bad = [c for c in checks
           if abs(c.exact - c.finite_difference) > atol + rtol * max(abs(c.exact), abs(c.finite_difference))
           or not np.isfinite(c.exact)]
    if bad:
        lines = [f"d{c.output}/d{c.wrt}: exact {c.exact:.9g}, fd {c.finite_difference:.9g}" for c in bad]
        raise AssertionError("partials disagree:\n" + "\n".join(lines))
