"""The design-review report of one design: an optimum, a front's knee, or a design the user
gives (``check``), optionally side by side with a second design, constraint by constraint.

Sections: summary (with a verdict for each failed constraint, and why), requirement and
parameters, design, outputs in engineering units, constraints with margins and sensitivities,
parameter sensitivities, figures, solver. ``design_report`` returns a :class:`Report`;
``design_sections`` the parts, for the Pareto report's knee.
"""
from __future__ import annotations

import math
from dataclasses import asdict

from .. import __version__
from ..model import COMMON, DEFAULTS, FORCE_CONSTANTS, LOADS
from ..quantities import INPUTS, SIZING, quantity
from ..sizing.result import ConstraintResult, SizingResult
from ..units import to_display
from . import plots
from ..sizing.result import format_elasticity as _fmt_elasticity
from .document import (Figure, Paragraph, Provenance, Report, Section, Table, number, percent, report_date, shown,
                       shown_with_second, solver_statistics, unit_of)

OUTPUT_GROUPS = (
    ("Kinematics and geometry", ("d_over_R", "theta_m", "u_t", "l_max", "N_a", "s", "S", "s_over_l_max")),
    ("Tool and drum forces", ("k_theta", "k_R", "F_t", "T", "T_peak_bound", "f_theta_max", "f_R_max",
                              "H_over_F_t", "V_over_F_t", "H", "V")),
    ("Power", ("P_r", "P_H", "P_L", "P_T", "P_A", "F_F", "F_W")),
    ("Production and energy", ("vdot", "E_s", "E_sT", "Q", "Q_N")),
    ("Mass, traction and balance", ("mass", "M_r", "M_b", "W", "B_T", "N", "D_p", "W_min", "F_t_max",
                                    "X1", "X2", "X3", "M_p", "e")),
)
KEY_NUMBERS = ("R", "B", "m", "n", "U", "f", "mass", "T_act", "vdot", "P_T", "E_s")
SENSITIVITIES_SHOWN = 15


def _label_of(result: SizingResult) -> str:
    if result.solver.get("method") == "check":
        return "design"
    return "optimum" if result.success else "design"


def _designs(result, label, compare) -> list[tuple[str, SizingResult]]:
    designs = [(label or _label_of(result), result)]
    if compare is not None:
        other_label, other = compare
        designs.append((other_label, other))
    return designs


# -- text ---------------------------------------------------------------------------------------
def failure_text(label: str, r: SizingResult, c: ConstraintResult) -> str:
    """What a failed constraint means, by how much it fails, and (for traction) why."""
    q, unit = c.quantity, unit_of(c.quantity)
    by = f"{shown(q, abs(c.margin), digits=4)} {unit}".strip()
    if c.name == "drawbar_pull":
        o = r.outputs
        W, B_T, V, H, C_T = o["W"], o["B_T"], o["V"], o["H"], o["C_T"]
        sign = "+" if V < 0 else "−"
        text = (f"{label} fails drawbar_pull by {by} ({percent(abs(c.rel_margin))} of the pull available). "
                f"At d/R = {number(o['d_over_R'], 3)} the drum needs H = {shown('H', H, digits=4)} kN of tractive "
                f"thrust (H/F_t = {number(o['H_over_F_t'], 4)} times F_t = {shown('F_t', o['F_t'], digits=4)} kN), "
                f"but the tracks give only D_p = C_T (W − B_T − V) = {number(C_T, 3)} × "
                f"({shown('W', W, digits=4)} − {shown('B_T', B_T, digits=4)} {sign} "
                f"{shown('V', abs(V), digits=4)}) kN "
                f"= {shown('D_p', o['D_p'], digits=4)} kN: the machine cannot feed its drum at this operating point. "
                f"It would need C_T ≥ {number(H / (W - B_T - V), 3)}, or a gross weight W ≥ W_min = "
                f"{shown('W_min', o['W_min'], digits=4)} kN (eq 43; it has {shown('W', W, digits=4)} kN), or a net "
                f"cutting force F_t ≤ F_t_max = {shown('F_t_max', o['F_t_max'], digits=4)} kN (eq 57, corrected)")
        if o.get("A_theta", 0.0) == 0.0 and o.get("A_R", 0.0) == 0.0 and o["F_t"] > 0:
            U_max = o["U"] * o["F_t_max"] / o["F_t"]
            text += (f", that is a traverse speed U ≤ {shown('U', U_max, digits=4)} {unit_of('U')} "
                     f"(forces are proportional to U) instead of {shown('U', o['U'], digits=4)} {unit_of('U')}")
        return text + "."
    relation = ">" if c.sense == "<=" else "<"
    return (f"{label} fails {c.name} by {by} ({percent(abs(c.rel_margin))} of the limit): {q} = "
            f"{shown(q, c.value)} {unit} {relation} {shown(q, c.limit)} {unit}; {c.meaning}.")


def _failed(r: SizingResult) -> list[ConstraintResult]:
    return [c for c in r.constraints if c.margin < -1e-5 * max(abs(c.limit), 1e-12)]


def _objective_text(r: SizingResult) -> str:
    parts = [f"{name.lstrip('-')} = {shown(name.lstrip('-'), abs(v) if name.startswith('-') else v)} "
             f"{unit_of(name.lstrip('-'))}".strip() for name, v in r.objective_values.items()]
    kind = "lexicographic: " if len(r.objective) > 1 else ""
    verbs = ["maximise" if o.startswith("-") else "minimise" for o in r.objective]
    goal = ", then ".join(f"{v} {o.lstrip('-')}" for v, o in zip(verbs, r.objective))
    return f"Objective ({kind}{goal}): {', '.join(parts)}."


def _key_numbers(r: SizingResult) -> str:
    items = []
    for k in KEY_NUMBERS:
        if k in r.outputs:
            items.append(f"{k} = {_with_unit(k, r.outputs[k])}")
    return "; ".join(items) + "."


def _with_unit(name: str, value: float) -> str:
    """'274.16 kW (372.8 PS)': the value, its unit, and the second unit where customary."""
    first = shown(name, value)
    return f"{first} {unit_of(name)}".strip() + shown_with_second(name, value)[len(first):]


def summary(designs, study=None) -> list[Paragraph]:
    (label, r), others = designs[0], designs[1:]
    out = [Paragraph(f"{label.capitalize()}: {r.status} ({r.law} law, study '{r.study}').")]
    if r.objective_values:
        out.append(Paragraph(_objective_text(r)))
    if r.outputs:
        out.append(Paragraph(f"Key numbers: {_key_numbers(r)}"))
    active = [c for c in r.by_sensitivity() if c.active]
    if active and r.objective_values:
        def why(c):
            return f"elasticity {c.elasticity:+.3g}" if math.isfinite(c.elasticity) else "at its limit"
        out.append(Paragraph("Binding constraints, most sensitive first: "
                             + ", ".join(f"{c.name} ({why(c)})" for c in active) + "."))
    for c in _failed(r):
        out.append(Paragraph(failure_text(label, r, c), "fail"))
    if not r.success and not r.outputs:
        out.append(Paragraph(f"No design: the solve ended '{r.status}' (see the solver statistics).", "fail"))
    if r.diagnosis:
        out.append(Paragraph("No design meets the requirement. Least relaxation that would: "
                             + "; ".join(d.hint for d in r.diagnosis), "fail"))
    for other_label, o in others:
        fails = _failed(o)
        verdict = (f"{other_label} ({o.status}) fails {len(fails)} constraint{'s' if len(fails) != 1 else ''}: "
                   f"{', '.join(c.name for c in fails)}." if fails else
                   f"{other_label} ({o.status}) meets every constraint.")
        out.append(Paragraph(f"Compared with {other_label}: " + verdict, "note"))
        for c in fails:
            out.append(Paragraph(failure_text(other_label, o, c), "fail"))
        if r.success and o.outputs and r.outputs:
            out.append(Paragraph(_comparison_text(label, r, other_label, o)))
        differ = _differing_limits(r, o)
        if differ:
            out.append(Paragraph(f"The two designs were checked against different limits: {differ}.", "note"))
    if r.success and not _failed(r) and r.solver.get("method") != "check":
        out.append(Paragraph(f"The {label} meets every constraint of the study.", "pass"))
    return out


def _comparison_text(label, r, other_label, o) -> str:
    bits = []
    for k in ("mass", "T_act", "P_T", "vdot", "R", "m", "n", "f", "U"):
        if k in r.outputs and k in o.outputs:
            unit = unit_of(k)
            bits.append(f"{k} {shown(k, r.outputs[k], digits=4)} vs {shown(k, o.outputs[k], digits=4)}"
                        f"{(' ' + unit) if unit else ''}")
    return f"{label.capitalize()} vs {other_label}: " + ", ".join(bits) + "."


def _differing_limits(a: SizingResult, b: SizingResult) -> str:
    out = []
    for k in SIZING:
        if k == "T_act" or k not in a.outputs or k not in b.outputs:
            continue
        va, vb = a.outputs[k], b.outputs[k]
        if not math.isclose(va, vb, rel_tol=1e-9, abs_tol=1e-12):
            out.append(f"{k} {shown(k, va)} vs {shown(k, vb)} {unit_of(k)}".strip())
    return "; ".join(out)


# -- tables -------------------------------------------------------------------------------------
def _parameter_names(r: SizingResult, study) -> list[str]:
    if study is not None:
        names = list(study.parameters)
    else:
        mode = "mass_model" if "M_v0" in r.outputs else "direct"
        names = list(dict.fromkeys((*COMMON, *FORCE_CONSTANTS.get(r.law, ()), *LOADS[mode], *DEFAULTS)))
    return [k for k in names if k in r.outputs and k not in r.design and k in INPUTS]


def _limit_names(r: SizingResult, study) -> list[str]:
    names = list(study.limits) if study is not None else [k for k in SIZING if k in r.outputs]
    return [k for k in names if k != "T_act" and k in r.outputs and k not in r.design]


def _value_table(names, designs, caption, extra=None, show_second=False) -> Table:
    headers = ("name", "quantity", "unit", *(label for label, _ in designs))
    rows = []
    for k in names:
        q = quantity(k)
        value = shown_with_second if show_second else shown
        rows.append((k, q.label, unit_of(k),
                     *(value(k, r.outputs[k]) if k in r.outputs else "–" for _, r in designs)))
    if extra:
        rows += extra
    return Table(headers, rows, caption, numeric=tuple(range(3, 3 + len(designs))))


def requirement_tables(designs, study) -> list[Table]:
    r = designs[0][1]
    constraint_of: dict[str, list[str]] = {}
    for c in r.constraints:
        if c.limit_param:
            constraint_of.setdefault(c.limit_param, []).append(c.name)
    limits = _limit_names(r, study)
    table = _value_table(limits, designs, "Requirement and limits (the constraints' parameters)")
    table.headers = (*table.headers, "constraint")
    table.rows = [(*row, ", ".join(constraint_of.get(row[0], []))) for row in table.rows]
    params = _parameter_names(r, study)
    return [table, _value_table(params, designs, "Parameters (fixed inputs of the model)")]


def design_table(designs, study) -> Table:
    names = list(dict.fromkeys(k for _, r in designs for k in r.design))
    table = _value_table(names, designs, "Design: the free variables")
    if study is None:
        return table
    highlight = []
    rows = []
    for i, row in enumerate(table.rows):
        k = row[0]
        var = study.variables.get(k)
        if var is None:
            rows.append((*row, "", "", ""))
            continue
        v = designs[0][1].outputs.get(k, math.nan)
        span = max(var.upper - var.lower, 1e-12)
        at = ("lower" if abs(v - var.lower) <= 1e-5 * span else "upper" if abs(var.upper - v) <= 1e-5 * span else "")
        if at:
            highlight.append(i)
        rows.append((*row, shown(k, var.lower), shown(k, var.upper), at))
    table.headers = (*table.headers, "lower bound", "upper bound", "at bound" if len(designs) == 1
                     else f"{designs[0][0]} at bound")
    table.rows, table.highlight = rows, tuple(highlight)
    table.numeric = (*table.numeric, len(table.headers) - 3, len(table.headers) - 2)
    return table


def output_tables(designs, discrete) -> list[Table]:
    tables = []
    for title, names in OUTPUT_GROUPS:
        names = [k for k in names if k in designs[0][1].outputs]
        extra = None
        if title.startswith("Tool and drum") and discrete:
            extra = [("T peak", "peak drum torque, discrete cutters", "kN·m",
                      *(shown("T", discrete[label]["T_peak"]) for label, _ in designs)),
                     ("T peak/mean", "peak/mean torque, discrete cutters", "",
                      *(number(discrete[label]["T_peak"] / discrete[label]["T_mean"], 4) for label, _ in designs)),
                     ("H peak", "peak tractive thrust, discrete cutters", "kN",
                      *(shown("H", discrete[label]["H_peak"]) for label, _ in designs)),
                     ("V peak", "peak down thrust, discrete cutters", "kN",
                      *(shown("V", discrete[label]["V_peak"]) for label, _ in designs))]
        tables.append(_value_table(names, designs, title, extra, show_second=True))
    return tables


def _multiplier(r: SizingResult, c: ConstraintResult) -> str:
    """The multiplier in display units: objective display unit per limit display unit."""
    if not r.objective or not c.active or c.multiplier == 0.0 or not math.isfinite(c.multiplier):
        return ""
    obj = r.objective[0].lstrip("-")
    factor = to_display(obj, 1.0) / to_display(c.quantity, 1.0)
    unit = unit_of(c.quantity) or "1"
    return f"{number(c.multiplier * factor, 3)} {unit_of(obj)}/{unit}"


def _status(c: ConstraintResult, failed: set[str]) -> str:
    return "FAILS" if c.name in failed else "active" if c.active else "ok"


def constraint_table(designs) -> Table:
    """Every constraint: value, limit, margin, and the sensitivities of an optimum; with two
    designs, side by side, each with its verdict. Failed rows in red, active ones emphasised."""
    (label, r), others = designs[0], designs[1:]
    ordered = r.by_sensitivity() if r.objective_values else sorted(r.constraints, key=lambda c: c.rel_margin)
    solved = bool(r.objective_values)
    failed = {c.name for c in _failed(r)}
    rows, highlight, failing = [], [], []
    if not others:
        headers = ("constraint", "meaning", "value", "", "limit", "unit", "margin", "margin %", "status")
        if solved:
            headers += ("elasticity", "multiplier")
        for c in ordered:
            row = (c.name, c.meaning, shown(c.quantity, c.value), c.sense, shown(c.quantity, c.limit),
                   unit_of(c.quantity), shown(c.quantity, c.margin), percent(c.rel_margin), _status(c, failed))
            rows.append(row + ((_fmt_elasticity(c.elasticity), _multiplier(r, c)) if solved else ()))
        caption = ("Constraints, most sensitive first (elasticity = d ln objective / d ln limit; multiplier = "
                   "d objective / d limit)" if solved else "Constraints, tightest first")
        numeric = (2, 4, 6, 7, 9)
    else:
        other_label, o = others[0]
        failed_o = {c.name for c in _failed(o)}
        headers = ("constraint", "unit", "", f"{label}: value", "limit", "margin %", "status", "elasticity",
                   f"{other_label}: value", "limit", "margin %", "status")
        for c in ordered:
            try:
                d = o.constraint(c.name)
                theirs = (shown(d.quantity, d.value), shown(d.quantity, d.limit), percent(d.rel_margin),
                          _status(d, failed_o))
            except KeyError:
                theirs = ("–", "–", "–", "")
            rows.append((c.name, unit_of(c.quantity), c.sense, shown(c.quantity, c.value),
                         shown(c.quantity, c.limit), percent(c.rel_margin), _status(c, failed),
                         _fmt_elasticity(c.elasticity), *theirs))
        failed |= failed_o
        caption = (f"Constraints side by side ({label}'s most sensitive first; elasticity = d ln objective / "
                   "d ln limit)")
        numeric = (3, 4, 5, 7, 8, 9, 10)
    for i, c in enumerate(ordered):
        if c.name in failed:
            failing.append(i)
        elif c.active:
            highlight.append(i)
    return Table(headers, rows, caption, numeric=numeric, highlight=tuple(highlight), failing=tuple(failing))


def sensitivity_table(r: SizingResult) -> Table | None:
    rows = [(k, f"{v:+.3g}", quantity(k).label) for k, v in r.sensitivities.items() if abs(v) > 1e-6]
    if not rows:
        return None
    return Table(("parameter", "elasticity", "quantity"), rows[:SENSITIVITIES_SHOWN],
                 "Parameter sensitivities, d ln objective / d ln parameter (largest first)", numeric=(1,))


def solver_table(designs) -> Table:
    stats = [solver_statistics(r.solver) for _, r in designs]
    keys = list(dict.fromkeys(k for s in stats for k in s))
    rows = [(k, *(s.get(k, "") for s in stats)) for k in keys]
    return Table(("", *(label for label, _ in designs)), rows, "Solver statistics")


# -- the report ---------------------------------------------------------------------------------
def discrete_loads(designs) -> dict[str, dict[str, float]]:
    out = {}
    for label, r in designs:
        if r.outputs:
            h = plots.cutter_history(r)
            out[label] = {"T_peak": h.peak("T"), "T_mean": h.mean("T"), "H_peak": h.peak("H"),
                          "V_peak": h.peak("V"), "V_min": float(h.V.min()), "samples": len(h.phase)}
    return out


def figures(designs, front=None, prefix: str = "") -> list[Figure]:
    plotted = [(label, r) for label, r in designs if r.outputs]
    if not plotted:
        return []
    figs = [
        Figure(f"{prefix}axle-forces", "H/F_t and V/F_t against d/R (eqs 31-34), operating point marked.",
               lambda into=None: plots.axle_force_figure(plotted, into=into)),
        Figure(f"{prefix}force-per-angle", "Force per unit angle around the drum, f'_θ and f'_R = (m n/2π) f(θ), "
               "θ in [0, θ_m]; the area under f'_θ is F_t.",
               lambda into=None: plots.force_per_angle_figure(plotted, into=into)),
        Figure(f"{prefix}torque", "Drum torque over one cutter pitch from the discrete cutters, against its mean "
               "(eq 22), the peak bound of the drive_torque constraint and the rated T_act.",
               lambda into=None: plots.cutter_torque_figure(plotted, into=into),
               (6.4 if len(plotted) == 1 else 9.6, 3.6)),
        Figure(f"{prefix}power", "Power breakdown: P_r, P_H, the friction and tool-drag part of P_L, P_aux; "
               "dashed: installed power P_max.", lambda into=None: plots.power_figure(plotted, into=into),
               (6.4, 1.5 + 0.75 * len(plotted))),
    ]
    if front is not None:
        figs.append(Figure(f"{prefix}front", "The Pareto front, points coloured by their binding (most sensitive "
                           "active) constraint; the design marked.",
                           lambda into=None: plots.front_figure(front, highlights=plotted, into=into),
                           (6.4 if len(front.objectives) == 2 else 12.0, 4.0)))
    return figs


def design_sections(result: SizingResult, *, study=None, front=None, compare=None, label=None,
                    prefix: str = "", level: int = 2):
    """(summary paragraphs, sections, data) of a design review; `prefix` names its figures."""
    designs = _designs(result, label, compare)
    discrete = discrete_loads(designs)
    sections = []
    if result.outputs:
        sections.append(Section("Requirement and parameters", list(requirement_tables(designs, study)), level))
        sections.append(Section("Design", [design_table(designs, study)], level))
        sections.append(Section("Outputs in engineering units", list(output_tables(designs, discrete)), level))
    if result.constraints:
        blocks = [constraint_table(designs)]
        blocks += [Paragraph(failure_text(lab, r, c), "fail") for lab, r in designs for c in _failed(r)]
        sections.append(Section("Constraints", blocks, level))
    sens = sensitivity_table(result)
    if sens is not None:
        sections.append(Section("Parameter sensitivities", [sens], level))
    figs = figures(designs, front, prefix)
    if figs:
        sections.append(Section("Figures", figs, level))
    notes = [Paragraph(f"{lab}: {n}", "note") for lab, r in designs for n in r.notes]
    notes.append(Paragraph("P_A = 0.5 ρ_rock vdot u_t² (power to accelerate the cuttings; the paper names it "
                           "without a formula) is reported, not included in P_T.", "note"))
    sections.append(Section("Solver", [solver_table(designs), *notes], level))
    data = {
        "constraints": [{"design": lab, **asdict(c)} for lab, r in designs for c in r.constraints],
        "outputs": [{"design": lab, "name": k, "value": v, "unit": quantity(k).unit,
                     "display_value": to_display(k, v), "display_unit": quantity(k).display_unit,
                     "label": quantity(k).label}
                    for lab, r in designs for k, v in r.outputs.items() if _registered(k)],
        "designs": [{"label": lab, "result": r.to_dict(), "discrete_cutters": discrete.get(lab)}
                    for lab, r in designs],
    }
    return summary(designs, study), sections, data


def _registered(name: str) -> bool:
    try:
        quantity(name)
    except KeyError:
        return False
    return True


def design_report(result: SizingResult, *, study=None, front=None, compare: tuple[str, SizingResult] | None = None,
                  label: str | None = None, title: str | None = None, date=None, stem: str = "design") -> Report:
    """The design-review report of `result`.

    `study` (the Study it came from) adds the variables' bounds and the study file's path;
    `front` adds the Pareto front with the design marked; `compare=(label, other)` puts a second
    design (e.g. ``check(study, table1)``) beside it, constraint by constraint.
    """
    intro, sections, data = design_sections(result, study=study, front=front, compare=compare, label=label)
    provenance = Provenance(__version__, result.study, result.study_hash, report_date(date),
                            solver_statistics(result.solver), getattr(study, "path", "") or "")
    if compare is not None and compare[1].study_hash != result.study_hash:
        intro.append(Paragraph(f"{compare[0]} comes from study hash {compare[1].study_hash}.", "note"))
    name = label or _label_of(result)
    title = title or f"Design review: {result.study}, {name}" + (f" vs {compare[0]}" if compare else "")
    data["json"] = {"trenchopt_report": 1, "kind": "design", "provenance": provenance.to_dict(),
                    "designs": data.pop("designs")}
    return Report("design", title, provenance, sections, intro, data, stem)
