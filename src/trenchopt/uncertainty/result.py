"""The reliability of a held design as a value object: per row the probability of failure with
its interval, the margin's distribution, FORM's beta and design point, and the Sobol' indices;
the system's probability; the inputs' distributions. ``to_dict``/``to_json`` give plain data,
``str`` the tables the CLI prints.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass

from ..jsonable import plain
from ..tables import format_table, named
from .distributions import Uncertainty, shown_value
from .form import FormRow
from .sampling import Estimate, MarginSummary
from .sobol import SobolRow


@dataclass(frozen=True)
class RowReliability:
    name: str
    quantity: str  # what the row's value and limit measure (its margin's unit)
    sense: str
    meaning: str
    depends: bool  # on the uncertain inputs
    nominal_margin: float  # SI, >= 0 holds, at the study's nominal inputs
    probability: Estimate
    margin: MarginSummary | None  # None when the row does not depend on the inputs
    form: FormRow | None
    sobol: SobolRow | None


@dataclass(frozen=True)
class ReliabilityResult:
    study: str
    study_hash: str
    law: str
    design: dict[str, float]  # the held variables, SI
    nominal: dict[str, float]  # the study's value of each uncertain input (the sizing value), SI
    uncertainty: Uncertainty
    rows: tuple[RowReliability, ...]
    system: Estimate  # any row fails
    sampling: dict  # method, samples, replicates, seed, wall_time
    analysis: dict  # form (bool), form_time, sobol_samples, sobol_time, tolerance rule
    notes: tuple[str, ...] = ()

    def row(self, name: str) -> RowReliability:
        return named(self.rows, name)

    @property
    def binding(self) -> tuple[RowReliability, ...]:
        """The rows with a Sobol' analysis (they depend on the inputs and fail in the sampling),
        most likely to fail first."""
        return tuple(r for r in self.by_probability() if r.sobol is not None)

    def form_verdicts(self) -> dict[str, list[str]]:
        """FORM's verdicts that are not a number, each with the rows it applies to."""
        out: dict[str, list[str]] = {}
        for r in self.by_probability():
            if r.form is not None and r.form.kind != "beta":
                out.setdefault(r.form.text, []).append(r.name)
        return out

    def by_probability(self) -> list[RowReliability]:
        """Rows that depend on the uncertain inputs, most likely to fail first."""
        return sorted((r for r in self.rows if r.depends), key=lambda r: -r.probability.pf)

    def to_dict(self) -> dict:
        data = asdict(self)
        data["uncertainty"] = self.uncertainty.to_dict()
        return plain(data)

    def to_json(self, indent: int = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    # -- text ------------------------------------------------------------------------------
    def __str__(self) -> str:
        s = self.sampling
        parts = [f"{self.study}: reliability of a held design ({self.law} law)", "",
                 f"Uncertain inputs ({'correlated' if self.uncertainty.correlation else 'independent'}; "
                 f"{self.uncertainty.COPULA})",
                 format_table(input_rows(self), headers=("input", "distribution", "nominal", "nominal at"))]
        parts += ["", f"Probability of failure at the design ({s['method'].upper()}, {s['samples']} samples"
                  + (f" in {s['replicates']} replicates" if s["method"] == "qmc" else "")
                  + "; 95 % intervals)" + (" and FORM" if self.analysis.get("form") else ""),
                  format_table([(r.name, estimate(r.probability), interval(r.probability),
                                 f"{r.probability.failures}", *form_cells(r.form), importance_text(r.form))
                                for r in self.by_probability()] +
                               [("system (any row)", estimate(self.system), interval(self.system),
                                 f"{self.system.failures}", "", "", "")],
                               headers=("constraint", "pf", "95 % interval", "failures", "FORM beta", "FORM pf",
                                        "importance alpha^2"))]
        parts += [line for line in independent_lines(self)]
        verdicts = [f"  {', '.join(rows)}: {text}" for text, rows in self.form_verdicts().items()]
        if verdicts:
            parts += ["FORM without a number:", *verdicts]
        if self.binding:
            rows = []
            for r in self.binding:
                for k in self.uncertainty.names:
                    rows.append((r.name, k, f"{r.sobol.first[k]:.3f} ± {r.sobol.first_conf[k]:.3f}",
                                 f"{r.sobol.total[k]:.3f} ± {r.sobol.total_conf[k]:.3f}"))
            parts += ["", f"Sobol' indices of the margins (SALib, {self.binding[0].sobol.evaluations} evaluations; "
                          "± 95 % bootstrap)", format_table(rows, headers=("constraint", "input", "first order",
                                                                            "total"))]
        parts += [f"Note: {n}" for n in self.notes]
        return "\n".join(parts)


def independent_lines(result: ReliabilityResult) -> list[str]:
    """The rows that do not depend on the uncertain inputs: those that fail whatever they are
    (pf = 1), and those that hold (pf = 0)."""
    lines = []
    for fails, verdict in ((True, "fail whatever they are (pf = 1)"), (False, "hold (pf = 0)")):
        names = [r.name for r in result.rows if not r.depends and (r.probability.pf == 1.0) == fails]
        if names:
            lines.append(f"Independent of the uncertain inputs, {verdict}: {', '.join(names)}.")
    return lines


def input_rows(result: ReliabilityResult) -> list[tuple[str, str, str, str]]:
    """(input, distribution, nominal, the nominal's quantile) of each uncertain input."""
    rows = []
    for m in result.uncertainty.marginals:
        nominal = result.nominal[m.name]
        rows.append((m.name, m.text(), shown_value(m.name, nominal, 5), f"{100 * float(m.cdf(nominal)):.3g} %"))
    return rows


def probability(p: float, digits: int = 4) -> str:
    return "0" if p == 0 else f"{p:.{digits}g}" if p >= 1e-3 else f"{p:.{digits - 1}e}"


def _digits(e: Estimate) -> int:
    """Figures enough to tell the interval's ends apart (at least 4, at most 8)."""
    digits = 4
    while digits < 8 and e.low != e.high and probability(e.low, digits) == probability(e.high, digits):
        digits += 1
    return digits


def estimate(e: Estimate) -> str:
    """The estimate, to the figures its interval needs."""
    return probability(e.pf, _digits(e))


def interval(e: Estimate) -> str:
    digits = _digits(e)
    return f"[{probability(e.low, digits)}, {probability(e.high, digits)}]"


def form_cells(form: FormRow | None) -> tuple[str, str]:
    if form is None:
        return "", ""
    if form.kind == "beta":
        return f"{form.beta:.4g}", probability(form.pf)
    return {"independent": "–", "beyond": "|beta| > 7", "no_failure_point": "cannot fail",
            "solver_failure": "no result"}[form.kind], ""


def importance_text(form: FormRow | None, shown_at_least: float = 0.005) -> str:
    if form is None or form.kind != "beta" or not all(math.isfinite(v) for v in form.importance.values()):
        return ""
    items = sorted(form.importance.items(), key=lambda kv: -kv[1])
    return ", ".join(f"{k} {v:.2f}" for k, v in items if v >= shown_at_least)
