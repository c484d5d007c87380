"""A robust result as text: its tables (sections, what sizes what, what robustness costs) as
rows of display strings, shared by the printed result and the design review (``report.robust``)."""
from __future__ import annotations

import math

from ..quantities import quantity
from ..tables import display_rows, format_table
from ..units import to_display
from .robust import Holder, RobustResult

SECTION_HEADERS = ("section", "length [km]", "share", "overrides", "U [m/h]", "f [rpm]", "production [m³/h]",
                   "required [m³/h]", "P_T [kW]", "sizes the machine", "on its limit here", "checked alone")
SIZES_HEADERS = ("quantity", "value", "unit", "pulled by", "sized by", "also holding it", "read at")
ALSO_SHOWN = 2  # holders named besides the one that sizes a quantity
COST_HEADERS_FIXED = ("section", "own optimum", "own m, n")
COST_TOL = 1e-5  # a cost within this (relative) is the optimiser's tolerance, shown as 0


def value_text(name: str, value: float, digits: int = 4) -> str:
    if value is None or not math.isfinite(value):
        return "–"
    if quantity(name).integer:
        return str(int(round(value)))
    return f"{to_display(name, value):.{digits}g}"


def unit_text(name: str) -> str:
    """The display unit of `name` as the reports print it: 'kN·m', 'm³/h'."""
    return quantity(name).display_unit.replace("*", "·").replace("^3", "³").replace("^2", "²")


def with_unit(name: str, value: float) -> str:
    return f"{value_text(name, value)} {unit_text(name)}".rstrip()


def cost_free(cost: float, robust: float) -> bool:
    """A cost within the optimiser's tolerance of nothing."""
    return math.isfinite(cost) and abs(cost) <= COST_TOL * max(abs(robust), 1e-12)


def holder_text(h: Holder) -> str:
    """'drawbar_pull in weak seabed (100 %)', 'bound (62 %)', 'integer choice (100 %)'."""
    where = f" in {h.section}" if h.section else ""
    return f"{h.by}{where} ({100 * h.share:.3g} %)"


def _override_text(name: str, value: float) -> str:
    return f"{name} = {with_unit(name, value)}"


def section_rows(r: RobustResult) -> list[tuple[str, ...]]:
    rows = []
    for s in r.sections:
        o, sc = s.result.outputs, s.scenario
        rows.append((sc.name, "–" if sc.length is None else f"{sc.length / 1000:.4g}", f"{sc.share:.3g}",
                     ", ".join(_override_text(k, v) for k, v in sc.overrides.items()) or "none",
                     value_text("U", o["U"]), value_text("f", o["f"]), value_text("vdot", o["vdot"]),
                     value_text("vdot_required", o.get("vdot_required", math.nan)), value_text("P_T", o["P_T"]),
                     ", ".join(s.binding) or "nothing", ", ".join(s.at_limit) or "nothing",
                     "passes" if s.passes else "FAILS: " + "; ".join(s.check.notes)))
    return rows


def sizes_rows(r: RobustResult) -> list[tuple[str, ...]]:
    rows = []
    for z in r.sizes:
        pulled = ", ".join(f"{h.by[len('objective '):]} ({h.side})" for h in z.pulls) or "nothing"
        sized = "; ".join(f"from {h.side}: {holder_text(h)}" for h in z.sized_by) or \
            "nothing (any value in a range is optimal)"
        also = [h for h in z.holders if h not in z.sized_by][:ALSO_SHOWN]
        rows.append((z.quantity, value_text(z.quantity, z.value), unit_text(z.quantity), pulled, sized,
                     "; ".join(f"from {h.side}: {holder_text(h)}" for h in also) or "–", z.stage))
    return rows


def cost_headers(r: RobustResult) -> tuple[str, ...]:
    heads = list(COST_HEADERS_FIXED)
    for o in _shared_objectives(r):
        unit = unit_text(o)
        heads += [f"{o} own [{unit}]", f"{o} robust [{unit}]", f"robustness costs [{unit}]"]
    return tuple(heads)


def _shared_objectives(r: RobustResult) -> list[str]:
    return [o.lstrip("-") for o in r.objective if o.lstrip("-") != "route_time"]


def cost_rows(r: RobustResult) -> list[tuple[str, ...]]:
    rows = []
    for sc, own, cost in zip(r.scenarios, r.own, r.costs()):
        ok = own is not None and own.success
        integers = f"{int(own.design['m'])}, {int(own.design['n'])}" if ok and "m" in own.design and "n" in own.design \
            else "–"
        row = [sc.name, own.status if own is not None else "not sized", integers]
        for o in _shared_objectives(r):
            row += [value_text(o, cost[f"{o} own"]), value_text(o, cost[f"{o} robust"]),
                    _signed(o, cost[f"{o} cost"], cost[f"{o} robust"])]
        rows.append(tuple(row))
    return rows


def _signed(name: str, value: float, reference: float) -> str:
    """A cost with its sign; within the lexicographic tolerance of `reference`, 0."""
    if not math.isfinite(value):
        return "–"
    if cost_free(value, reference):
        return "0"
    return f"{to_display(name, value):+.4g}"


def route_time_text(r: RobustResult) -> str:
    """'route time 41.2 h (limit 45 h, not binding)' or '' when the route has no lengths."""
    if not math.isfinite(r.route_time):
        return ""
    text = f"route time {with_unit('route_time', r.route_time)}"
    if "route_time" not in r.objective:
        text += " at each section's fastest advance"
    if r.route_time_max is not None:
        limit = with_unit("route_time_max", r.route_time_max)
        saved = [f"{with_unit(k.lstrip('-'), m * 3600.0)} of {k.lstrip('-')}"
                 for k, m in r.route_time_multipliers.items() if m * 3600.0 > COST_TOL * abs(r.outputs.get(
                     k.lstrip("-"), 0.0))]
        text += (f" (limit {limit}, binding: an hour more would save {' and '.join(saved)})" if saved else
                 f" (limit {limit}, not binding)")
    return text


def robust_text(r: RobustResult) -> str:
    parts = [f"{r.study}: {r.status}, one machine for {len(r.scenarios)} sections ({r.law} law)"]
    if r.objective_values:
        parts += ["", "Objective (lexicographic)" if len(r.objective) > 1 else "Objective",
                  format_table([(k, value_text(k.lstrip("-"), abs(v)), unit_text(k.lstrip("-")))
                                for k, v in r.objective_values.items()])]
    if r.machine:
        parts += ["", "Machine (shared by every section)",
                  format_table(display_rows(r.machine), headers=("name", "value", "unit", "quantity"))]
    if r.sections:
        parts += ["", "Sections (each at its fastest advance with this machine)" if "route_time" not in r.objective
                  else "Sections", format_table([row[:1] + row[4:] for row in section_rows(r)],
                                                headers=SECTION_HEADERS[:1] + SECTION_HEADERS[4:])]
        text = route_time_text(r)
        if text:
            parts += ["", text[0].upper() + text[1:] + "."]
    if r.sizes:
        parts += ["", "What sizes what (KKT forces at the optimum; rule: trenchopt.sizing.robust)",
                  format_table(sizes_rows(r), headers=SIZES_HEADERS)]
    if r.own:
        parts += ["", "What robustness costs: each section's own optimum against the robust machine",
                  format_table(cost_rows(r), headers=cost_headers(r))]
    if r.diagnosis:
        parts += ["", "No machine meets the whole route. Least relaxation that would:",
                  *(f"  {d}" for d in r.diagnosis)]
    s = r.solver
    parts += ["", f"Solver: {s.get('method')}, {s.get('solves')} solves, {s.get('nodes')} nodes, "
                  f"{s.get('iterations')} iterations, {1000 * s.get('wall_time', 0.0):.0f} ms"]
    parts += [f"Note: {n}" for n in r.notes]
    return "\n".join(parts)
