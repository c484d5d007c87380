"""FORM: each row's reliability index beta, the distance from the origin of standard normal
space to its most probable failure point (the design point), found by Ipopt on the CasADi model
with exact first and second derivatives.

    beta = min |u|  s.t.  G(u) >= 0   (the row fails; G from ``HeldDesign.limit_state``)

when the origin (every input at its median) is safe; when the origin already fails, the same
search for the nearest safe point gives beta = -|u*| (negative: the design fails at its
medians). pf = Phi(-beta) is FORM's approximation (the limit state replaced by its tangent plane
at u*); the importance factors alpha_i^2 = (u*_i/|u*|)^2 sum to 1 (with correlated inputs they
belong to the independent variables u of the Cholesky order).

One NLP serves every row and design: the row is chosen by a one-hot weight vector, the sign of
the search and the design by parameters. The search is boxed to |u_i| <= U_BOX = 7 (where the
erf/erfinv forms of truncated and uniform inputs are accurate, see ``distributions``): a design
point outside it is reported as |beta| > 7 (pf < 1.3e-12), not as a number; no failure point
inside it (Ipopt: infeasible) as "cannot fail" within the distributions' support. A row that
does not depend on the uncertain inputs gets no beta at all.

``Form.performance`` is the inverse problem (the performance-measure approach): the worst
violation of a row on the ball |u| <= beta_target, and where it is; a reliability-based sizing
(SORA) would shift the row's inputs to that point in its next deterministic solve.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import InputError
from ..interrupts import call_solver
from .distributions import normal_cdf
from .limit_state import HeldDesign

U_BOX = 7.0
# bound_relax_factor 0: Ipopt otherwise relaxes g >= 0 to g >= -1e-8 and stops just off the surface
IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-12,
         "ipopt.acceptable_tol": 1e-9, "ipopt.max_iter": 500, "ipopt.bound_relax_factor": 0.0, "expand": True}
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
INFEASIBLE = ("Infeasible_Problem_Detected",)
ON_SURFACE = 1e-7  # |G(u*)| (scaled) accepted as on the limit surface


@dataclass(frozen=True)
class FormRow:
    """FORM's account of one row. `kind`: "beta" (a number), "independent" (the row does not
    depend on the uncertain inputs), "beyond" (design point outside |u_i| <= U_BOX),
    "no_failure_point" (none inside it), "solver_failure"."""

    name: str
    kind: str
    text: str  # the verdict in words
    beta: float | None = None  # signed: < 0 when the row fails at the origin (the medians)
    pf: float | None = None  # Phi(-beta)
    design_point: dict[str, float] = field(default_factory=dict)  # x*, SI
    standard_point: dict[str, float] = field(default_factory=dict)  # u*
    importance: dict[str, float] = field(default_factory=dict)  # alpha_i^2
    iterations: int = 0
    solver_status: str = ""


class Form:
    """FORM on the rows of a held design (the NLP is built once)."""

    def __init__(self, held: HeldDesign):
        self.held = held
        self.names = held.uncertainty.names
        k, nrows = len(self.names), len(held.rows)
        u = ca.SX.sym("u", k)
        v = ca.SX.sym("v", len(held.design_names))
        p = ca.SX.sym("p", len(held.fixed_names))
        w = ca.SX.sym("w", nrows)
        sign = ca.SX.sym("s")
        G = held.limit_state(u, v, p)
        self._G = ca.Function("G", [u, v, p], [G, ca.jacobian(G, u)])
        nlp = {"x": u, "p": ca.vertcat(v, p, w, sign), "f": 0.5 * ca.dot(u, u), "g": sign * ca.dot(w, G)}
        self._solver = ca.nlpsol("form", "ipopt", nlp, IPOPT)
        self._symbols = (u, v, p, w, G)

    @functools.cached_property
    def _inverse(self):
        """max w.G(u) over |u|^2 <= beta^2 (the performance-measure problem, inverse FORM)."""
        u, v, p, w, G = self._symbols
        beta = ca.SX.sym("beta")
        nlp = {"x": u, "p": ca.vertcat(v, p, w, beta), "f": -ca.dot(w, G), "g": ca.dot(u, u) - beta**2}
        return ca.nlpsol("inverse_form", "ipopt", nlp, IPOPT)

    @functools.cached_property
    def _origin(self):
        G, J = self._G(np.zeros(len(self.names)), self.held.v0, self.held.p0)
        return np.array(G).ravel(), np.array(J)

    def row(self, i: int) -> FormRow:
        held, name = self.held, self.held.rows[i].name
        if not held.depends[i]:
            fails = held.nominal_violation[i] > held.tolerance[i]
            return FormRow(name, "independent", "does not depend on the uncertain inputs: "
                           + ("fails whatever they are (pf = 1)" if fails else "cannot fail (pf = 0)"))
        G0, J0 = self._origin
        g0, grad = G0[i], J0[i]
        sign = 1.0 if g0 <= 0.0 else -1.0  # search the failure domain, or (origin fails) the safe one
        norm2 = float(grad @ grad)
        u0 = np.clip(-g0 * grad / norm2, -U_BOX, U_BOX) if norm2 > 0.0 else np.zeros(len(self.names))
        w = np.zeros(len(held.rows))
        w[i] = 1.0
        params = np.concatenate([held.v0, held.p0, w, [sign]])
        sol, stats = call_solver(self._solver, dict(x0=u0, p=params, lbx=-U_BOX, ubx=U_BOX, lbg=0.0, ubg=np.inf))
        status, iterations = stats["return_status"], int(stats["iter_count"])
        u_star = np.array(sol["x"]).ravel()
        g_star = float(np.array(self._G(u_star, held.v0, held.p0)[0]).ravel()[i])
        side = "failure" if sign > 0 else "safe"
        if status in INFEASIBLE:
            if sign > 0:
                return FormRow(name, "no_failure_point", f"cannot fail: no failure point within |u_i| <= {U_BOX:g} "
                               f"(pf < {_box_pf(len(self.names)):.1e}, the probability outside that box; Ipopt: {status})", iterations=iterations,
                               solver_status=status)
            return FormRow(name, "no_failure_point", f"fails almost surely: no safe point within |u_i| <= {U_BOX:g} "
                           f"(pf > 1 - {_box_pf(len(self.names)):.1e}; Ipopt: {status})", iterations=iterations, solver_status=status)
        if status not in CONVERGED or abs(g_star) > ON_SURFACE:
            return FormRow(name, "solver_failure", f"no design point: Ipopt ended '{status}' with the row's limit "
                           f"state at {g_star:.3g} (scaled)", iterations=iterations, solver_status=status)
        if np.max(np.abs(u_star)) >= U_BOX * (1.0 - 1e-6):
            bound = f"beta > {U_BOX:g}" if sign > 0 else f"beta < -{U_BOX:g}"
            return FormRow(name, "beyond", f"{bound}: the nearest {side} point lies outside |u_i| <= {U_BOX:g} "
                           f"(FORM pf {'<' if sign > 0 else '>'} {_tail(sign):.1e})", iterations=iterations,
                           solver_status=status)
        distance = float(np.linalg.norm(u_star))
        beta = sign * distance
        alpha2 = (u_star / distance) ** 2 if distance > 0 else np.full(len(u_star), math.nan)
        x_star = np.array(held.to_physical(u_star)).ravel()
        pf = normal_cdf(-beta)
        return FormRow(name, "beta", f"beta = {beta:.4g}, pf = Phi(-beta) = {pf:.3g}", beta=beta, pf=pf,
                       design_point=dict(zip(self.names, map(float, x_star))),
                       standard_point=dict(zip(self.names, map(float, u_star))),
                       importance=dict(zip(self.names, map(float, alpha2))), iterations=iterations,
                       solver_status=status)

    def rows(self) -> tuple[FormRow, ...]:
        return tuple(self.row(i) for i in range(len(self.held.rows)))

    def performance(self, i: int, beta_target: float) -> PerformancePoint:
        """Inverse FORM (the performance-measure approach) for row `i`: the worst violation on
        the ball |u| <= beta_target; the row meets its target reliability (FORM) when that
        worst violation is <= its tolerance. The u* found is what a SORA loop shifts the
        row's inputs to in the next deterministic sizing."""
        held = self.held
        if not 0.0 < beta_target < U_BOX:
            raise InputError(f"beta_target={beta_target!r}: out of range, valid is 0 < beta_target < {U_BOX:g}")
        G0, J0 = self._origin
        grad = J0[i]
        norm = float(np.linalg.norm(grad))
        u0 = beta_target * grad / norm if norm > 0.0 else np.zeros(len(self.names))
        w = np.zeros(len(held.rows))
        w[i] = 1.0
        sol, stats = call_solver(self._inverse, dict(x0=u0, p=np.concatenate([held.v0, held.p0, w, [beta_target]]),
                                                     lbx=-U_BOX, ubx=U_BOX, lbg=-np.inf, ubg=0.0))
        status = stats["return_status"]
        u_star = np.array(sol["x"]).ravel()
        g = -float(sol["f"])
        return PerformancePoint(held.rows[i].name, beta_target, status, g * held.scale[i] + held.tolerance[i],
                                dict(zip(self.names, map(float, u_star))),
                                dict(zip(self.names, map(float, np.array(held.to_physical(u_star)).ravel()))))


@dataclass(frozen=True)
class PerformancePoint:
    """Inverse FORM's answer for one row at a target beta."""

    name: str
    beta_target: float
    status: str  # Ipopt's
    violation: float  # the row's worst violation on |u| <= beta_target, SI (> tolerance: target missed)
    standard_point: dict[str, float]
    design_point: dict[str, float]


def _box_pf(k: int) -> float:
    """An upper bound on the probability outside the box |u_i| <= U_BOX of k inputs."""
    return min(2.0 * k * normal_cdf(-U_BOX), 1.0)


def _tail(sign: float) -> float:
    return normal_cdf(-U_BOX) if sign > 0 else 1.0 - normal_cdf(-U_BOX)
