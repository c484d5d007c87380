"""The result of a sizing: a value object with the design, every model output, the constraint
table (value, limit, margin, multiplier, elasticity) and the solver's account.

Printed like a GPkit solution: sections, most sensitive constraints first. ``to_dict`` and
``to_json`` give plain data, ``to_frame`` a pandas DataFrame (pandas is imported on call).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

from ..errors import InputError
from ..jsonable import dumps, plain, read_json
from ..quantities import INPUTS, quantity
from ..tables import display_rows, format_table, named
from ..units import to_display


INTEGERS = tuple(k for k, q in INPUTS.items() if q.integer)  # m, n


@dataclass(frozen=True)
class ConstraintResult:
    name: str
    quantity: str  # what value and limit measure
    sense: str
    value: float  # SI
    limit: float  # SI
    margin: float  # signed, >= 0 when satisfied, SI
    rel_margin: float  # margin / |limit|
    active: bool
    multiplier: float  # d(objective)/d(limit) in objective units per limit unit, >= 0
    elasticity: float  # d ln(objective) / d ln(limit parameter); nan where there is none
    limit_param: str | None
    meaning: str


@dataclass(frozen=True)
class Relaxation:
    """What an infeasible study needs: the least violation of one constraint, and its cure."""

    name: str
    violation: float  # SI, in the constraint's quantity
    limit_param: str | None
    needed: float  # the limit parameter's value that would admit it (nan if none)
    hint: str
    # each a complete set of changes (SI) that makes the study feasible, checked before it was
    # stated: {"C_T": 0.1299} or {"M_b_max": 1.011e6, "mass.upper": 1.039e6}; sizing.relax.apply_cure
    cures: tuple[Mapping[str, float], ...] = ()
    designs: tuple[Mapping[str, float], ...] = ()  # for each cure, a design that meets every row once it is applied


@dataclass(frozen=True)
class SizingResult:
    study: str
    study_hash: str
    law: str
    objective: tuple[str, ...]
    status: str  # "optimal", "infeasible", "solver_failure"
    success: bool
    objective_values: dict[str, float]
    design: dict[str, float]  # the free variables, SI
    outputs: dict[str, float]  # every model output and input, SI
    constraints: tuple[ConstraintResult, ...]
    solver: dict  # method, solves, nodes, iterations, wall_time, build_time, ipopt statuses
    diagnosis: tuple[Relaxation, ...] = ()
    sensitivities: dict = field(default_factory=dict)  # parameter -> d ln obj / d ln parameter
    notes: tuple[str, ...] = field(default_factory=tuple)

    def __post_init__(self):
        for values in (self.design, self.outputs):  # the integer inputs (m, n) as ints, whatever computed them
            for name in INTEGERS:
                v = values.get(name)
                if isinstance(v, float) and v.is_integer():
                    values[name] = int(v)

    @property
    def is_design(self) -> bool:
        """True when `design` is a design: an optimum, or a design given to ``check``. An
        infeasible study's `design` is the least-relaxation (elastic) point, which violates the
        constraints its diagnosis lists: not a design."""
        return self.success or self.solver.get("method") == "check"

    # -- data ------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain data (nan as None), with the version of trenchopt that wrote it."""
        from .. import __version__
        from .result_schema import VERSION_KEY

        return {VERSION_KEY: __version__, **plain(self)}

    def to_json(self, indent: int = 2) -> str:
        return dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_dict(cls, data: dict) -> SizingResult:
        """The inverse of ``to_dict``, checked field by field (``result_schema``): a result that
        is not whole, consistent and of a compatible trenchopt version is a ResultError (an
        InputError) naming the field."""
        from .. import __version__
        from .result_schema import validated

        d = validated(data, __version__)
        d["constraints"] = tuple(ConstraintResult(**c) for c in d["constraints"])
        d["diagnosis"] = tuple(Relaxation(**r) for r in d["diagnosis"])
        return cls(**d)

    @classmethod
    def read(cls, path) -> SizingResult:
        """A result saved as JSON (``trenchopt report`` writes result.json); a file that is not
        one is an InputError naming the file and the field."""
        from .result_schema import ResultError

        parsed = read_json(path)
        try:
            return cls.from_dict(parsed)
        except ResultError as err:
            raise InputError(f"{path}: {err}") from None

    def to_frame(self, what: str = "constraints", units: str = "SI"):
        """A table of the result as a DataFrame: "constraints" (one row per constraint: value,
        limit and margin in `unit`, the multiplier in `multiplier unit`, elasticity, ...),
        "design" (the free variables) or "outputs" (every input and output), each with a unit
        column; `units` "SI" (the units the code works in) or "display" (engineering units, as
        the reports print). m and n stay integers. ``frame.attrs``: units, status, study."""
        import pandas as pd

        from ..tables import FrameUnits

        if units not in ("SI", "display"):
            raise InputError(f"to_frame units={units!r}: valid are 'SI' and 'display'")
        shown = FrameUnits(units)
        if what == "constraints":
            primary = self.objective[0] if self.objective else None
            rows = []
            for c in self.constraints:
                row = asdict(c)
                k = shown.factor(c.quantity)
                row.update(value=c.value * k, limit=c.limit * k, margin=c.margin * k, unit=shown.unit(c.quantity))
                if primary is not None:
                    row["multiplier"] = c.multiplier * shown.factor(primary.lstrip("-")) / k
                    row["multiplier unit"] = f"{shown.unit(primary.lstrip('-')) or '1'} per {row['unit'] or 'unit'}"
                rows.append(row)
            columns = ["name", "quantity", "sense", "value", "limit", "margin", "unit", "rel_margin", "active",
                       "multiplier", "multiplier unit", "elasticity", "limit_param", "meaning"]
            frame = pd.DataFrame(rows, columns=[c for c in columns if not rows or c in rows[0]]).set_index("name")
        elif what in ("design", "outputs"):
            values = self.design if what == "design" else self.outputs
            index = pd.Index(list(values), name="name")
            frame = pd.DataFrame({"value": pd.Series([shown.value(k, v) for k, v in values.items()], index=index,
                                                     dtype=object),  # m, n stay integers beside the floats
                                  "unit": [shown.unit(k) for k in values],
                                  "quantity": [quantity(k).label for k in values]}, index=index)
            if not self.is_design and what == "design":
                frame.attrs["note"] = "the least-relaxation (elastic) point of an infeasible study: not a design"
        else:
            raise InputError(f"to_frame what={what!r}: valid are 'constraints', 'design' and 'outputs'")
        frame.attrs.update(units=units, status=self.status, study=self.study)
        return frame

    def __repr__(self) -> str:
        head = f"SizingResult({self.study!r}: {self.status}"
        if self.objective_values:
            head += ", " + ", ".join(f"{k} = {_shown(k, v)} {_unit(k)}".rstrip()
                                     for k, v in self.objective_values.items())
        if self.success and {"m", "n"} <= set(self.outputs):
            head += f", m = {self.outputs['m']}, n = {self.outputs['n']}"
        active = self.active
        if self.success and active:
            head += f"; binding: {', '.join(c.name for c in self.by_sensitivity() if c.active)}"
        if self.diagnosis:
            head += f"; needs: {'; '.join(r.hint.split(';')[0] for r in self.diagnosis)}"
        return head + ")"

    def report(self, **options):
        """The full design-review report (``report.design.design_report``): displays inline in
        Jupyter, and ``trenchopt.write_report(report, out_dir)`` writes it."""
        from ..report.design import design_report

        return design_report(self, **options)

    def _repr_html_(self) -> str:
        """Jupyter: the result's tables and one figure, inline (fast); ``result.report()`` is the
        full design review."""
        from ..report.inline import result_summary_html

        return result_summary_html(self)

    def constraint(self, name: str) -> ConstraintResult:
        return named(self.constraints, name)

    @property
    def active(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.constraints if c.active)

    def by_sensitivity(self) -> list[ConstraintResult]:
        """Active constraints first, the largest |elasticity| first among them; then the rest,
        tightest first."""
        def key(c):
            e = abs(c.elasticity) if math.isfinite(c.elasticity) else 0.0
            return (not c.active, -e, c.rel_margin)
        return sorted(self.constraints, key=key)

    # -- text ------------------------------------------------------------------------------
    def __str__(self) -> str:
        parts = [f"{self.study}: {self.status} ({self.law} law)"]
        if self.objective_values:
            parts += ["", "Objective (lexicographic)" if len(self.objective) > 1 else "Objective",
                      format_table([(k, f"{_shown(k, v)}", _unit(k)) for k, v in self.objective_values.items()])]
        if self.design:
            heading = ("Design" if self.is_design else
                       "Least-relaxation point (the elastic solve's, not a design: it violates the constraints below)")
            parts += ["", heading, format_table(display_rows(self.design), headers=("name", "value", "unit", "quantity"))]
        if self.diagnosis:
            parts += ["", "No design meets the requirement. Least relaxation that would:",
                      *(f"  {r.hint}" for r in self.diagnosis)]
        if self.constraints:
            from . import margins

            order = self.by_sensitivity() if self.objective_values else margins.tightest_first(self)
            rows = [(c.name, "FAILS" if margins.fails(c, self.outputs) else "*" if c.active else "",
                     format_elasticity(c.elasticity),
                     f"{to_display(c.quantity, c.value):.5g}", c.sense, f"{to_display(c.quantity, c.limit):.5g}",
                     quantity(c.quantity).display_unit, _percent(margins.relative(c, self.outputs)))
                    for c in order]
            title = ("most sensitive first (* active; elasticity d ln obj / d ln limit)" if self.objective_values
                     else "failures first, then tightest first (* at its limit)")
            title += f"; {margins.DEFINITION}"
            parts += ["", f"Constraints, {title}",
                      format_table(rows, headers=("constraint", "", "elasticity", "value", "", "limit", "unit",
                                                  "margin"))]
        if self.sensitivities:
            rows = [(k, f"{v:+.3g}", quantity(k).label) for k, v in self.sensitivities.items() if abs(v) > 1e-6]
            parts += ["", "Parameter sensitivities (d ln obj / d ln parameter)",
                      format_table(rows[:12], headers=("parameter", "elasticity", "quantity"))]
        s = self.solver
        if s.get("method") != "check":
            parts += ["", f"Solver: {s.get('method')}, {s.get('solves')} solves, {s.get('nodes')} nodes, "
                          f"{s.get('iterations')} iterations, {1000 * s.get('wall_time', 0.0):.0f} ms"
                          f" (build {1000 * s.get('build_time', 0.0):.0f} ms)"]
        parts += [f"Note: {n}" for n in self.notes]
        return "\n".join(parts)


def _percent(fraction: float) -> str:
    return f"{100 * fraction:.3g}%" if math.isfinite(fraction) else "–"


def _shown(name: str, value: float) -> str:
    base = name.lstrip("-")
    return f"{to_display(base, abs(value) if name.startswith('-') else value):.6g}"


def _unit(name: str) -> str:
    return quantity(name.lstrip("-")).display_unit


def format_elasticity(e: float | None) -> str:
    """Signed, 3 figures; below 1e-6 (solver noise on an inactive constraint) shown as 0."""
    if e is None or not math.isfinite(e):
        return ""
    return "0" if abs(e) < 1e-6 else f"{e:+.3g}"

