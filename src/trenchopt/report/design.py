"""The design-review report of one design: an optimum, a front's knee, or a design the user
gives (``check``), optionally side by side with a second design, constraint by constraint.

Order: the summary (requirement, design, what binds and why, bounds, margins, the comparison);
the assumptions register; the tables with their figures (requirement and limits, design and
bounds, constraints, outputs, the traction of the paper's machine reconciled, the front,
sensitivities); the solver's account in an appendix. ``design_report`` returns a
:class:`Report`; ``design_sections`` the parts, for the Pareto report's knee.

Reports only read results: the bound re-solves (``sizing.bounds.bound_moves``) are computed by
the caller and passed in as `bounds`.
"""
from __future__ import annotations

import math

from .. import __version__
from ..model import COMMON, DEFAULTS, FORCE_CONSTANTS, LOADS
from ..quantities import INPUTS, SIZING, quantity
from ..sizing.result import ConstraintResult, SizingResult
from ..sizing.result import format_elasticity as _fmt_elasticity
from ..units import to_display
from ..sizing import margins
from . import plots
from .data import constraint_rows, front_rows, json_design, output_rows, units_map, variable_rows
from .document import (Figure, Paragraph, Provenance, Report, Section, Table, number, per, percent, report_date,
                       shown, shown_with_second, solver_statistics, unit_of)
from .register import register, register_table
from .summary import (binding_texts, bound_texts, capital, comparison_texts, design_text, failure_paragraphs,
                      margin_text, paper_machine_text, reconciliation_note, requirement_text, with_unit)
from .traction import is_table1_machine, reconcile

OUTPUT_GROUPS = (
    ("Kinematics and geometry", ("d_over_R", "theta_m", "u_t", "l_max", "N_a", "s", "S", "s_over_l_max")),
    ("Tool and drum forces", ("k_theta", "k_R", "F_t", "T", "T_peak_bound", "f_theta_max", "f_R_max",
                              "H_over_F_t", "V_over_F_t", "H", "V")),
    ("Power", ("P_r", "P_H", "P_L", "P_T", "P_A", "F_F", "F_W")),
    ("Production and energy", ("vdot", "E_s", "E_sT", "Q", "Q_N")),
    ("Mass, traction and balance", ("mass", "M_r", "M_b", "W", "B_T", "N", "D_p", "W_min", "F_t_max",
                                    "X1", "X2", "X3", "M_p", "e")),
)
SENSITIVITIES_SHOWN = 15
NEGLIGIBLE = 1e-6  # a multiplier whose elasticity (relative effect) is below this is solver noise: 0
STATUS_WORDS = {
    "Solve_Succeeded": "Ipopt converged",
    "Solved_To_Acceptable_Level": "Ipopt converged to its acceptable tolerance",
    "Newton_KKT_Verified": ("a warm re-solve by Newton's method on the known active set, accepted only where it "
                            "verifies as Ipopt's solution would (every row met, multipliers of the right sign, "
                            "stationary to 1e-10, a minimum)"),
    "Interior_Point_KKT_Verified": ("a solve from a nearby point that Newton could not take, by trenchopt's "
                                    "compiled interior-point method (Ipopt's, on a problem this small), then put "
                                    "on its active set by Newton and accepted only where it verifies as Ipopt's "
                                    "solution would (every row met, multipliers of the right sign, stationary to "
                                    "1e-10, a minimum)"),
    "Interior_Point_First_Order_Verified": ("a solve from a nearby point by trenchopt's compiled interior-point "
                                            "method whose optimum Newton could not put on its active set (a "
                                            "degenerate vertex, its multipliers not unique), accepted only where "
                                            "every row is met to 1e-9, no direction the active constraints allow "
                                            "lowers the objective and none curves it down (a minimum), as Ipopt's "
                                            "solution there is taken"),
    "Start_First_Order_Verified": ("a solve not needed: its start (the earlier stage's optimum, for a "
                                   "tie-breaking polish; a relaxation that landed on its integer choice, put on "
                                   "it) already meets its first-order conditions (no direction the active "
                                   "constraints allow lowers the objective), every row met to 1e-9"),
    "Infeasible_Problem_Detected": ("a branch-and-bound node whose box of integers admits no feasible design: "
                                    "pruned, as branch-and-bound is meant to (not a failure of the optimum)"),
    "Maximum_Iterations_Exceeded": ("a solve that reached its iteration limit; for a solve from a nearby start "
                                    "the limit is 50 (one that long is nearly always proving its node infeasible), "
                                    "and the elastic problem then decides the node: pruned as infeasible where the "
                                    "rows need a relaxation, else solved again without the limit"),
}


def _label_of(result: SizingResult) -> str:
    if result.solver.get("method") == "check":
        return "design"
    if result.diagnosis:
        return "least-relaxation point"
    return "optimum" if result.success else "design"


def _designs(result, label, compare) -> list[tuple[str, SizingResult]]:
    designs = [(label or _label_of(result), result)]
    if compare is not None:
        designs.append(compare)
    return designs


# -- the summary --------------------------------------------------------------------------------
def summary(designs, study=None, bounds=None, epsilon=None) -> list[Paragraph]:
    (label, r), others = designs[0], designs[1:]
    out = [Paragraph(f"{capital(label)}: {r.status} ({r.law} law, study '{r.study}').")]
    if r.outputs:
        out.append(Paragraph(requirement_text(r, study)))
    if r.diagnosis:
        out.append(Paragraph("No design meets the requirement. Least relaxation that would: "
                             + "; ".join(d.hint for d in r.diagnosis)
                             + ". The numbers in this report are the least-relaxation (elastic) point, not a design.",
                             "fail"))
    elif r.outputs:
        text = design_text("recommended design" if label == "optimum" else label, r, epsilon)
        machine = paper_machine_text(r)
        out.append(Paragraph(text + (f" {machine}." if machine else "")))
    if not r.success and not r.outputs:
        out.append(Paragraph(f"No design: the solve ended '{r.status}' (see the appendix).", "fail"))
    if r.objective_values and not r.diagnosis:
        out.append(Paragraph(_objective_text(r, epsilon)))
        words = binding_texts(r) + bound_texts(r, study, bounds, front_point=bool(epsilon))
        if words:
            out.append(Paragraph("What binds, and why (most sensitive first):"))
            out += [Paragraph(w) for w in words]
    out += failure_paragraphs(label, r)
    if r.outputs and not r.diagnosis:
        text = margin_text(r)
        if text:
            out.append(Paragraph(text))
    if not others and reconciliation_note(r):
        out.append(reconciliation_note(r))
    for other_label, o in others:
        out += comparison_texts(label, r, other_label, o)
        differ = _differing_limits(r, o)
        if differ:
            out.append(Paragraph(f"The two designs were checked against different limits: {differ}.", "note"))
    if r.success and not margins.failed(r) and r.solver.get("method") != "check":
        out.append(Paragraph(f"The {label} meets every constraint of the study.", "pass"))
    return out


def _objective_text(r: SizingResult, epsilon=None) -> str:
    parts = [f"{name.lstrip('-')} = {with_unit(name.lstrip('-'), abs(v) if name.startswith('-') else v)}"
             for name, v in r.objective_values.items()]
    verbs = ["maximise" if o.startswith("-") else "minimise" for o in r.objective]
    goal = ", then ".join(f"{v} {o.lstrip('-')}" for v, o in zip(verbs, r.objective))
    if epsilon:
        bounds = ", ".join(f"{k.lstrip('-')} {'≥' if k.startswith('-') else '≤'} ε" for k in epsilon)
        return (f"Objective (epsilon-constraint: {verbs[0]} {r.objective[0].lstrip('-')} subject to {bounds}): "
                f"{', '.join(parts)}.")
    kind = "lexicographic: " if len(r.objective) > 1 else ""
    return f"Objective ({kind}{goal}): {', '.join(parts)}."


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
    from ..sizing.bounds import on_bound

    names = list(dict.fromkeys(k for _, r in designs for k in r.design))
    table = _value_table(names, designs, "Design: the free variables")
    if study is None:
        return table
    sides = dict(on_bound(study, designs[0][1]))
    highlight, rows = [], []
    for i, row in enumerate(table.rows):
        k = row[0]
        var = study.variables.get(k)
        if var is None:
            rows.append((*row, "", "", ""))
            continue
        if k in sides:
            highlight.append(i)
        rows.append((*row, shown(k, var.lower), shown(k, var.upper), sides.get(k, "")))
    table.headers = (*table.headers, "lower bound", "upper bound", "at bound" if len(designs) == 1
                     else f"{designs[0][0]} at bound")
    table.rows, table.highlight = rows, tuple(highlight)
    table.numeric = (*table.numeric, len(table.headers) - 3, len(table.headers) - 2)
    return table


def bounds_table(bounds) -> Table | None:
    """The bound re-solves: each bound moved outward, and what each objective gains."""
    if not bounds:
        return None
    objectives = bounds[0].objectives
    rows = []
    for b in bounds:
        name = b.variable
        moved = "–" if not math.isfinite(b.moved_to) else shown(name, b.moved_to)
        gains = []
        for k in objectives:
            base = k.lstrip("-")
            gain = b.gain(k)
            gains.append("–" if not math.isfinite(gain) else shown(base, gain))
        mult = b.per_unit(objectives[0])
        mult_text = ("" if b.integer or not math.isfinite(mult) else
                     f"{number(to_display(objectives[0].lstrip('-'), mult) / to_display(name, 1.0))} "
                     f"{per(unit_of(objectives[0].lstrip('-')), unit_of(name))}")
        rows.append((name, b.side, unit_of(name), shown(name, b.bound), moved, b.status, *gains, mult_text, b.note))
    headers = ("variable", "bound", "unit", "value", "moved to", "re-solve",
               *(f"{k.lstrip('-')} saved [{unit_of(k.lstrip('-'))}]" for k in objectives),
               f"multiplier ({objectives[0].lstrip('-')})", "note")
    return Table(headers, rows, "Variables on a bound: the study re-solved with that bound moved outward (an integer "
                 "by one, a continuous variable by 0.1 %); savings below the solver's tolerance (1e-6 of the "
                 "objective) are 0", numeric=(3, 4, *range(6, 7 + len(objectives))))


def output_table(title: str, names, designs, discrete) -> Table:
    names = [k for k in names if k in designs[0][1].outputs]
    extra = None
    if title.startswith("Tool and drum") and discrete:
        extra = [("T peak", "peak drum torque, discrete cutters", "kN·m",
                  *(shown("T", discrete[label]["T_peak"]) for label, _ in designs)),
                 ("T peak/mean", "peak/mean torque, discrete cutters", "",
                  *(number(discrete[label]["T_peak"] / discrete[label]["T_mean"]) for label, _ in designs)),
                 ("H peak", "peak tractive thrust, discrete cutters", "kN",
                  *(shown("H", discrete[label]["H_peak"]) for label, _ in designs)),
                 ("V peak", "peak down thrust, discrete cutters", "kN",
                  *(shown("V", discrete[label]["V_peak"]) for label, _ in designs))]
    return _value_table(names, designs, title, extra, show_second=True)


def multiplier_text(r: SizingResult, c: ConstraintResult) -> str:
    """The multiplier in display units ('0.2728 t per kN'); 0 when the constraint is inactive or
    its relative effect is below NEGLIGIBLE (the solver's tolerance)."""
    if not r.objective or not r.objective_values:
        return ""
    obj = r.objective[0].lstrip("-")
    J = abs(r.objective_values.get(r.objective[0], math.nan))
    _, scale = margins.reference(c, r.outputs)
    relative = (abs(c.elasticity) if math.isfinite(c.elasticity) else
                c.multiplier * scale / J if math.isfinite(scale) and J > 0 else c.multiplier)
    if not c.active or not math.isfinite(c.multiplier) or relative < NEGLIGIBLE:
        return "0"
    factor = to_display(obj, 1.0) / to_display(c.quantity, 1.0)
    return f"{number(c.multiplier * factor)} {per(unit_of(obj), unit_of(c.quantity))}"


def _status(r: SizingResult, c: ConstraintResult) -> str:
    return "FAILS" if margins.fails(c, r.outputs) else "active" if c.active else "ok"


def _order(r: SizingResult) -> list[ConstraintResult]:
    """An optimum's constraints most sensitive first; a checked design's failures first."""
    if r.objective_values:
        failing = margins.failed(r)
        return failing + [c for c in r.by_sensitivity() if c not in failing]
    return margins.tightest_first(r)


def constraint_table(designs) -> Table:
    """Every constraint: value, limit, margin, and the sensitivities of an optimum; with two
    designs, side by side, each with its verdict. Failed rows in red, active ones emphasised."""
    (label, r), others = designs[0], designs[1:]
    ordered = _order(r)
    solved = bool(r.objective_values)
    rows, highlight, failing = [], [], []
    if not others:
        headers = ("constraint", "meaning", "value", "", "limit", "unit", "margin", "relative margin", "status")
        if solved:
            headers += ("elasticity", "multiplier")
        for c in ordered:
            row = (c.name, c.meaning, shown(c.quantity, c.value), c.sense, shown(c.quantity, c.limit),
                   unit_of(c.quantity), shown(c.quantity, c.margin), percent(margins.relative(c, r.outputs)),
                   _status(r, c))
            rows.append(row + ((_fmt_elasticity(c.elasticity), multiplier_text(r, c)) if solved else ()))
        caption = ("Constraints, most sensitive first (elasticity = d ln objective / d ln limit; multiplier = "
                   "d objective / d limit)" if solved else "Constraints, failures first, then tightest first")
        numeric = (2, 4, 6, 7, 9)
        bad = {c.name for c in margins.failed(r)}
    else:
        other_label, o = others[0]
        headers = ("constraint", "unit", "", f"{label}: value", "limit", "relative margin", "status", "elasticity",
                   f"{other_label}: value", "limit", "relative margin", "status")
        for c in ordered:
            try:
                d = o.constraint(c.name)
                theirs = (shown(d.quantity, d.value), shown(d.quantity, d.limit),
                          percent(margins.relative(d, o.outputs)), _status(o, d))
            except KeyError:
                theirs = ("–", "–", "–", "")
            rows.append((c.name, unit_of(c.quantity), c.sense, shown(c.quantity, c.value),
                         shown(c.quantity, c.limit), percent(margins.relative(c, r.outputs)), _status(r, c),
                         _fmt_elasticity(c.elasticity), *theirs))
        bad = {c.name for c in margins.failed(r)} | {c.name for c in margins.failed(o)}
        caption = (f"Constraints side by side ({label}'s most sensitive first; elasticity = d ln objective / "
                   "d ln limit)")
        numeric = (3, 4, 5, 7, 8, 9, 10)
    for i, c in enumerate(ordered):
        if c.name in bad:
            failing.append(i)
        elif c.active:
            highlight.append(i)
    caption += f"; {margins.DEFINITION}"
    return Table(headers, rows, caption, numeric=numeric, highlight=tuple(highlight), failing=tuple(failing))


def sensitivity_table(r: SizingResult) -> Table | None:
    rows = [(k, f"{v:+.3g}", quantity(k).label) for k, v in r.sensitivities.items() if abs(v) > NEGLIGIBLE]
    if not rows:
        return None
    return Table(("parameter", "elasticity", "quantity"), rows[:SENSITIVITIES_SHOWN],
                 "Parameter sensitivities, d ln objective / d ln parameter (largest first)", numeric=(1,))


def reconciliation_table(other_label: str, o: SizingResult) -> list:
    steps = reconcile(o)
    rows = []
    for i, s in enumerate(steps):
        rows.append((str(i), s.change, shown("H", s.H), shown("D_p", s.D_p), shown("H", s.H - s.D_p)))
    last = steps[-1]
    same = (math.isclose(last.H, o.outputs["H"], rel_tol=1e-9) and math.isclose(last.D_p, o.outputs["D_p"],
                                                                                  rel_tol=1e-9))
    text = (f"The reproduction evaluates {other_label} with Table 1's own inputs; this review evaluates it in the "
            "study's model. Changing those inputs one at a time (each row keeps the changes above it) leads from "
            "the one pair of figures to the other"
            + (f": the last row is this review's H = {shown('H', o.outputs['H'])} kN and D_p = "
               f"{shown('D_p', o.outputs['D_p'])} kN." if same else
               f"; a difference remains to this review's H = {shown('H', o.outputs['H'])} kN and D_p = "
               f"{shown('D_p', o.outputs['D_p'])} kN (other inputs differ)."))
    return [Paragraph(text),
            Table(("step", "input taken from the study", "H [kN]", "D_p [kN]", "H − D_p [kN]"), rows,
                  f"Traction of {other_label}: from Table 1 as printed to the study's model", numeric=(2, 3, 4))]


def solver_blocks(designs) -> list:
    stats = [solver_statistics(r.solver) for _, r in designs]
    keys = list(dict.fromkeys(k for s in stats for k in s))
    rows = [(k, *(s.get(k, "") for s in stats)) for k in keys]
    blocks: list = [Table(("", *(label for label, _ in designs)), rows, "Solver statistics")]
    for label, r in designs:
        statuses = dict(r.solver.get("statuses") or {})
        if statuses:
            words = [f"'{k}' × {v}: {STATUS_WORDS.get(k, 'an Ipopt status (see the Ipopt documentation)')}"
                     for k, v in statuses.items()]
            blocks.append(Paragraph(f"{capital(label)}: {r.solver.get('solves', '?')} solves (Ipopt, Newton "
                                    f"re-solves, interior-point solves, or starts verified) over {r.solver.get('nodes', '?')} nodes; "
                                    + "; ".join(words) + "."))
    return blocks


# -- the report ---------------------------------------------------------------------------------
def discrete_loads(designs) -> dict[str, dict[str, float]]:
    out = {}
    for label, r in designs:
        if r.outputs:
            h = plots.cutter_history(r)
            out[label] = {"T_peak": h.peak("T"), "T_mean": h.mean("T"), "H_peak": h.peak("H"),
                          "V_peak": h.peak("V"), "V_min": float(h.V.min()), "samples": len(h.phase)}
    return out


def figures(designs, front=None, prefix: str = "") -> dict[str, Figure]:
    """The design figures by what they show: 'forces' (axle forces, force per angle, torque),
    'power', 'front'."""
    plotted = [(label, r) for label, r in designs if r.outputs]
    if not plotted:
        return {}
    figs = {
        "axle-forces": Figure(f"{prefix}axle-forces", "H/F_t and V/F_t against d/R (eqs 31-34), operating point "
                              "marked.", lambda: plots.axle_force_figure(plotted)),
        "force-per-angle": Figure(f"{prefix}force-per-angle", "Force per unit angle around the drum, f'_θ and f'_R "
                                  "= (m n/2π) f(θ), θ in [0, θ_m]; the area under f'_θ is F_t.",
                                  lambda: plots.force_per_angle_figure(plotted)),
        "torque": Figure(f"{prefix}torque", "Drum torque over one cutter pitch from the discrete cutters, against its "
                         "mean (eq 22), the peak bound of the drive_torque constraint and the rated T_act.",
                         lambda: plots.cutter_torque_figure(plotted)),
        "power": Figure(f"{prefix}power", "Power breakdown: P_r, P_H, the friction and tool-drag part of P_L, P_aux; "
                        "dashed: installed power P_max.", lambda: plots.power_figure(plotted)),
    }
    if front is not None:
        figs["front"] = Figure(f"{prefix}front", "The Pareto front, points coloured by their binding (most sensitive "
                               "active) constraint; the design marked.",
                               lambda: plots.front_figure(front, highlights=plotted))
    return figs


FIGURES_AFTER = {"Tool and drum forces": ("axle-forces", "force-per-angle", "torque"), "Power": ("power",)}


def design_sections(result: SizingResult, *, study=None, front=None, compare=None, label=None, bounds=None,
                    epsilon=None, prefix: str = "", level: int = 2):
    """(summary paragraphs, sections, data) of a design review; `prefix` names its figures."""
    designs = _designs(result, label, compare)
    discrete = discrete_loads(designs)
    figs = figures(designs, front, prefix)
    sections = []
    if study is not None:
        compare_design = study.compare[1] if compare is not None and study.compare else None
        entries = register(study, compare_design)
        sections.append(Section("Assumptions register", [register_table(entries, compare and compare[0])], level))
    if result.outputs:
        sections.append(Section("Requirement and limits", list(requirement_tables(designs, study)), level))
        blocks = [design_table(designs, study)]
        table = bounds_table(bounds)
        if table is not None:
            blocks.append(table)
        sections.append(Section("Design", blocks, level))
    if result.constraints:
        sections.append(Section("Constraints", [constraint_table(designs)], level))
    if result.outputs:
        blocks = []
        for title, names in OUTPUT_GROUPS:
            blocks.append(output_table(title, names, designs, discrete))
            blocks += [figs[k] for k in FIGURES_AFTER.get(title, ()) if k in figs]
        sections.append(Section("Outputs in engineering units, with their figures", blocks, level))
    for other_label, o in designs:
        if is_table1_machine(o):
            sections.append(Section("Traction of the Table 1 machine, reconciled",
                                    reconciliation_table(other_label, o), level))
            break
    if "front" in figs:
        sections.append(Section("Pareto front", [figs["front"]], level))
    sens = sensitivity_table(result)
    if sens is not None:
        sections.append(Section("Parameter sensitivities", [sens], level))
    notes = [Paragraph(f"{lab}: {n}", "note") for lab, r in designs for n in r.notes]
    notes.append(Paragraph("P_A = 0.5 ρ_rock vdot u_t² (power to accelerate the cuttings; the paper names it "
                           "without a formula) is reported, not included in P_T.", "note"))
    sections.append(Section("Appendix: solver", [*solver_blocks(designs), *notes], level))
    data = {"variables": variable_rows(designs, study), "outputs": output_rows(designs),
            "constraints": constraint_rows(designs)}
    if front is not None:
        data["front-points"] = front_rows(front, front.to_frame())
    data["designs"] = [json_design(lab, r, discrete.get(lab)) for lab, r in designs]
    data["bounds"] = [b.to_dict() for b in bounds or ()]
    return summary(designs, study, bounds, epsilon), sections, data


def design_report(result: SizingResult, *, study=None, front=None, compare: tuple[str, SizingResult] | None = None,
                  label: str | None = None, title: str | None = None, date=None, stem: str = "design",
                  bounds=None) -> Report:
    """The design-review report of `result`.

    `study` (the Study it came from) adds the assumptions register and the variables' bounds;
    `front` adds the Pareto front with the design marked; `compare=(label, other)` puts a second
    design (e.g. ``check(study, table1)``) beside it, constraint by constraint; `bounds`
    (``sizing.bounds.bound_moves(study, result)``) prices the variables on their bounds.
    """
    intro, sections, data = design_sections(result, study=study, front=front, compare=compare, label=label,
                                            bounds=bounds)
    provenance = Provenance(__version__, result.study, result.study_hash, report_date(date),
                            solver_statistics(result.solver), getattr(study, "path", "") or "")
    if compare is not None and compare[1].study_hash != result.study_hash:
        intro.append(Paragraph(f"{compare[0]} comes from study hash {compare[1].study_hash}.", "note"))
    if study is not None and study.hash != result.study_hash:
        intro.append(Paragraph(f"The study given to this report (hash {study.hash}) is not the one the result was "
                               f"solved from (hash {result.study_hash}): its register and bounds may not be the "
                               "result's.", "fail"))
    name = label or _label_of(result)
    title = title or f"Design review: {result.study}, {name}" + (f" vs {compare[0]}" if compare else "")
    sections.insert(0, Section("Summary", intro))
    data["json"] = {"trenchopt_report": 1, "kind": "design", "provenance": provenance.to_dict(),
                    "units": units_map(*(r.outputs for _, r in _designs(result, label, compare))),
                    "designs": data.pop("designs"), "bounds": data.pop("bounds")}
    return Report("design", title, provenance, sections, [], data, stem)

