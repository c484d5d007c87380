"""The result of a reliability-based sizing as a value object: the reliable design (its
constraint table at the nominal inputs), the nominal optimum it is compared with, each targeted
row's target, FORM beta and shifted inputs, the SORA iterations and, once checked, the sampled
pf of each targeted row against its target. ``to_dict``/``to_json`` give plain data, ``str``
the tables the CLI prints.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from statistics import NormalDist

from ..jsonable import plain
from ..sizing.result import ConstraintResult, SizingResult
from ..tables import format_table, named
from ..units import to_display
from ..quantities import quantity
from .distributions import shown_value
from .sampling import Estimate

COST_NAMES = ("mass", "M_b", "T_act", "P_T", "R", "B", "m", "n", "U", "f", "X1")
SOLVER_NOISE = 1e-6  # a difference this small, relative to the values, is the solver's tolerance: shown as 0


@dataclass(frozen=True)
class TargetRow:
    """A targeted row at the reliable design."""

    name: str
    group: str  # the constraint that carries the target
    given: str  # beta_target or pf_target, as the study gives it
    value: float
    beta_target: float
    pf_target: float  # Phi(-beta_target)
    beta: float | None  # FORM's at the design (None: no number, see form_text)
    form_text: str
    residual: float | None  # beta - beta_target (inf: the row cannot fail)
    met: bool  # beta >= beta_target - BETA_TOL
    importance: dict[str, float]  # alpha_i^2 at FORM's design point
    shifted_point: dict[str, float]  # x*: the inverse MPP at the design (SI), where the row was last imposed
    standard_point: dict[str, float]  # u*, |u*| = beta_target
    performance: float  # the row's worst violation on |u| <= beta_target, SI (<= tolerance: met)
    shifted: ConstraintResult | None  # the row at x* in the last sizing: value, limit, margin, multiplier

    @property
    def form_pf(self) -> float:
        """Phi(-beta) at the design (0 where the row cannot fail)."""
        if self.beta is None:
            return 0.0 if self.met else math.nan
        return _phi(-self.beta)


@dataclass(frozen=True)
class TargetCheck:
    """A targeted row's failure probability sampled at the reliable design, against its target
    and against FORM (the gap is FORM's error, stated with the sampling interval)."""

    name: str
    pf_target: float
    form_pf: float
    sampled: Estimate
    verdict: str  # "met", "consistent", "missed"
    text: str

    @classmethod
    def of(cls, row: TargetRow, e: Estimate) -> TargetCheck:
        if e.high <= row.pf_target:
            verdict, words = "met", "met: the sampled pf and its 95 % interval are below the target"
        elif e.low <= row.pf_target:
            verdict, words = "consistent", "consistent: the target lies inside the sampled pf's 95 % interval"
        else:
            verdict, words = "missed", "missed: the sampled pf exceeds the target beyond its interval (FORM's error)"
        return cls(row.name, row.pf_target, row.form_pf, e, verdict, words)

    @property
    def form_error(self) -> tuple[float, float, float]:
        """sampled pf / FORM pf - 1, with the ends of its 95 % interval (FORM's relative error)."""
        f = self.form_pf
        if not f > 0:
            return math.nan, math.nan, math.nan
        return self.sampled.pf / f - 1.0, self.sampled.low / f - 1.0, self.sampled.high / f - 1.0

    @property
    def sampled_beta(self) -> tuple[float, float, float]:
        return sampled_beta(self.sampled)


def sampled_beta(e: Estimate) -> tuple[float, float, float]:
    """-Phi^-1(pf) of a sampled pf, with its interval (from the pf interval's ends)."""
    return _beta(e.pf), _beta(e.high), _beta(e.low)


@dataclass(frozen=True)
class Iteration:
    """One SORA iterate: the design, the objective, the design change from the previous one,
    and the reliability assessment there (FORM beta, performance measure, the next shift)."""

    number: int  # 0: the start (the nominal optimum, or the sweep's neighbour)
    design: dict[str, float]
    objective_values: dict[str, float]
    change: float | None  # max scaled design change from the previous iterate
    beta: dict[str, float | None]  # FORM beta of each targeted row at the design
    performance: dict[str, float]  # worst scaled violation on each row's target ball (<= 0: met)
    shifted_point: dict[str, dict[str, float]]  # each row's inverse MPP at this design (SI)
    solves: int  # solves (Ipopt or Newton) of the sizing that gave this design
    sizing_time: float  # its wall time [s]
    assessment_time: float  # the reliability assessment's [s]


@dataclass(frozen=True)
class ReliableOptimum:
    study: str
    study_hash: str
    law: str
    objective: tuple[str, ...]
    status: str  # "optimal", "infeasible", "not_converged", "solver_failure"
    success: bool
    converged: bool
    method: str  # in words
    approximation: str  # in words
    criterion: str  # the stopping rule, in words
    integer_method: str  # branch_and_bound or enumerate
    sizing: SizingResult  # the reliable design; its constraint table at the nominal inputs
    nominal: SizingResult  # the nominal optimum (targets ignored): the comparison
    targets: tuple[TargetRow, ...]
    iterations: tuple[Iteration, ...]
    wall_time: float
    notes: tuple[str, ...] = ()
    start: str = "the nominal optimum"  # iteration 0
    check: tuple[TargetCheck, ...] = ()  # the sampled check (``rbdo.check_reliability``)
    reliability: object = field(default=None, repr=False)  # its ReliabilityResult of the reliable design

    def target(self, name: str) -> TargetRow:
        return named(self.targets, name)

    @property
    def design(self) -> dict[str, float]:
        return self.sizing.design

    def cost(self) -> dict[str, tuple[float, float, float]]:
        """What the reliability costs: (reliable, nominal, difference) of the mass, ballast,
        rated torque, power and the design variables, SI."""
        if not (self.success and self.nominal.success):
            return {}
        a, b = self.sizing.outputs, self.nominal.outputs
        return {k: (a[k], b[k], a[k] - b[k]) for k in COST_NAMES if k in a and k in b}

    def to_dict(self, results: bool = True) -> dict:
        """Plain data; `results` False leaves out the sizing results and the check's
        reliability result (the SORA account alone, for a front's points)."""
        data = {k: getattr(self, k) for k in ("study", "study_hash", "law", "objective", "status", "success",
                                              "converged", "method", "approximation", "criterion",
                                              "integer_method", "wall_time", "notes", "start")}
        data.update(targets=[asdict(t) for t in self.targets], iterations=[asdict(i) for i in self.iterations],
                    cost={k: {"reliable": v[0], "nominal": v[1], "difference": v[2]} for k, v in self.cost().items()},
                    check=[{**asdict(c), "form_error": c.form_error, "sampled_beta": c.sampled_beta}
                           for c in self.check])
        if results:
            data.update(sizing=self.sizing.to_dict(), nominal=self.nominal.to_dict(),
                        reliability=self.reliability.to_dict() if self.reliability is not None else None)
        return plain(data)

    def to_json(self, indent: int = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    def _repr_html_(self) -> str:
        """Jupyter: the review of the reliable design beside the nominal optimum, inline."""
        from ..report.reliable import reliable_report

        return reliable_report(self)._repr_html_()

    # -- text ------------------------------------------------------------------------------
    def __str__(self) -> str:
        head = f"{self.study}: reliability-based optimum, {self.status} ({self.law} law" + (
            f"; {len(self.iterations) - 1} SORA iterations" + (", converged" if self.converged else "")
            if self.success or self.status == "not_converged" else "") + ")"
        parts = [head]
        if not self.success:  # what went wrong first: the notes, the sizing's diagnosis
            parts += [*(f"Note: {n}" for n in self.notes), "", str(self.sizing)]
            if self.iterations:
                parts += ["", "Iterations", format_table(iteration_rows(self), headers=iteration_headers(self))]
            return "\n".join(parts)
        parts += ["", f"Method: {self.method}.", f"Approximation: {self.approximation}.",
                  f"Stopping rule: {self.criterion}."]
        if self.targets:
            parts += ["", "Targeted rows at the design (FORM)", format_table(target_rows(self), headers=(
                "constraint", "target", "FORM beta", "residual", "shifted inputs (inverse MPP)", "multiplier"))]
        cost = self.cost()
        if cost:
            parts += ["", "What the reliability costs (reliable against nominal optimum)",
                      format_table(cost_rows(self), headers=("name", "reliable", "nominal", "difference", "unit"))]
        if self.iterations:
            parts += ["", "Iterations", format_table(iteration_rows(self), headers=iteration_headers(self))]
        if self.check:
            parts += ["", check_title(self), format_table(check_rows(self), headers=CHECK_HEADERS)]
        parts += ["", "The reliable design (constraints at the study's nominal inputs):", str(self.sizing)]
        parts += [f"Note: {n}" for n in self.notes]
        return "\n".join(parts)


def _phi(z: float) -> float:
    return 0.5 * math.erfc(-z / math.sqrt(2.0))


def _beta(pf: float) -> float:
    if pf <= 0.0:
        return math.inf
    if pf >= 1.0:
        return -math.inf
    return -NormalDist().inv_cdf(pf)


def _shown(name: str, value: float, digits: int = 4) -> str:
    if name in ("m", "n"):
        return f"{value:.0f}"
    return f"{to_display(name, value):.{digits}g}"


def target_text(t: TargetRow) -> str:
    if t.given == "beta_target":
        return f"beta {t.value:g} (pf {t.pf_target:.3g})"
    return f"pf {t.value:g} (beta {t.beta_target:.4g})"


def beta_text(beta: float | None, form_text: str = "") -> str:
    if beta is None:
        return "cannot fail" if form_text.startswith(("cannot", "beta >")) else "–"
    return f"{beta:.5g}"


def target_rows(result: ReliableOptimum) -> list[tuple[str, ...]]:
    rows = []
    for t in result.targets:
        residual = "–" if t.residual is None else ("+inf" if math.isinf(t.residual) else f"{t.residual:+.2g}")
        point = ", ".join(f"{k} {shown_value(k, v)}" for k, v in t.shifted_point.items())
        mult = "–" if t.shifted is None else multiplier_text(result, t.shifted)
        rows.append((t.name, target_text(t), beta_text(t.beta, t.form_text), residual, point, mult))
    return rows


def multiplier_text(result: ReliableOptimum, c: ConstraintResult) -> str:
    """The shifted row's multiplier, in objective units per the row's unit ('0.2383 t per kN')."""
    obj = result.objective[0].lstrip("-")
    if c.multiplier * abs(c.limit) <= SOLVER_NOISE * abs(result.sizing.outputs.get(obj, 0.0)):
        return "0" if c.active else "0 (inactive)"
    scale = to_display(obj, 1.0) / to_display(c.quantity, 1.0)
    unit_o, unit_c = quantity(obj).display_unit, quantity(c.quantity).display_unit
    return f"{c.multiplier * scale:.4g} {unit_o or '1'} per {unit_c or 'unit'}"


def cost_rows(result: ReliableOptimum) -> list[tuple[str, ...]]:
    rows = []
    for k, (a, b, diff) in result.cost().items():
        noise = abs(diff) <= SOLVER_NOISE * max(abs(a), abs(b))
        text = "0" if noise else ("+" if diff > 0 else "") + _shown(k, diff)
        rows.append((k, _shown(k, a), _shown(k, b), text, quantity(k).display_unit))
    return rows


def iteration_headers(result: ReliableOptimum) -> tuple[str, ...]:
    objectives = tuple(f"{o.lstrip('-')} [{quantity(o.lstrip('-')).display_unit}]" for o in result.objective)
    return ("iteration", *objectives, "m", "n", *(f"beta {t.name}" for t in result.targets), "design change")


def iteration_rows(result: ReliableOptimum) -> list[tuple[str, ...]]:
    rows = []
    for it in result.iterations:
        objectives = [_shown(o.lstrip("-"), abs(it.objective_values.get(o, math.nan)), 6) for o in result.objective]
        betas = [beta_text(it.beta.get(t.name), t.form_text if it.beta.get(t.name) is None else "")
                 for t in result.targets]
        change = "–" if it.change is None else f"{it.change:.2e}"
        first = " (nominal)" if result.start == "the nominal optimum" else " (start)"
        rows.append((f"{it.number}" + (first if it.number == 0 else ""), *objectives,
                     _shown("m", it.design.get("m", math.nan)), _shown("n", it.design.get("n", math.nan)), *betas,
                     change))
    return rows


CHECK_HEADERS = ("constraint", "target pf", "FORM pf", "sampled pf", "95 % interval", "sampled/FORM - 1",
                 "sampled beta", "verdict")


def check_title(result: ReliableOptimum) -> str:
    s = result.reliability.sampling if result.reliability is not None else {}
    return (f"Sampled check at the reliable design ({str(s.get('method', '')).upper()}, {s.get('samples')} samples; "
            "FORM's error is the sampled pf against FORM's, with the sampling interval)")


def check_rows(result: ReliableOptimum) -> list[tuple[str, ...]]:
    rows = []
    for c in result.check:
        err, lo, hi = c.form_error
        b, b_lo, b_hi = c.sampled_beta
        rows.append((c.name, f"{c.pf_target:.4g}", f"{c.form_pf:.4g}", f"{c.sampled.pf:.4g}",
                     f"[{c.sampled.low:.4g}, {c.sampled.high:.4g}]",
                     "–" if math.isnan(err) else f"{err:+.3f} [{lo:+.3f}, {hi:+.3f}]",
                     f"{b:.4g} [{b_lo:.4g}, {b_hi:.4g}]", c.verdict))
    return rows
