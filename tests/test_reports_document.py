"""The design review as a document: the order a reviewer reads (summary, assumptions register,
tables and figures, solver appendix), what it says about bounds, comparisons and margins, and
the PDF read back as a reader's viewer reads it (fonts, outline, page numbers, every table cell).
"""
from __future__ import annotations

import math
import re

import pytest

import report_cases as cases
from figure_checks import text_problems as _text_problems
from trenchopt.report.document import Paragraph, Provenance, Report, Section, Table


def _text(report: Report) -> str:
    parts = [p.text for p in report.summary]
    for s in report.sections:
        parts.append(s.title)
        parts += [b.text for b in s.blocks if isinstance(b, Paragraph)]
    return "\n".join(parts)


def _section(report: Report, title: str) -> Section:
    return next(s for s in report.sections if s.title == title)


def _tables(report: Report) -> list[Table]:
    return [b for s in report.sections for b in s.blocks if isinstance(b, Table)]


# -- order and the summary -------------------------------------------------------------------------
def test_the_review_opens_with_its_summary_and_ends_with_the_solver():
    titles = [s.title for s in cases.design_report().sections]
    assert titles[0] == "Summary" and titles[1] == "Assumptions register"
    assert titles[-1] == "Appendix: solver"
    assert titles.index("Constraints") < titles.index("Appendix: solver")
    summary = " ".join(b.text for b in _section(cases.design_report(), "Summary").blocks)
    assert "Solve_Succeeded" not in summary and "Ipopt" not in summary  # solver metadata is in the appendix


def test_the_summary_states_the_requirement_and_the_design():
    summary = " ".join(b.text for b in _section(cases.design_report(), "Summary").blocks)
    o = cases.optimum().outputs
    assert ("Requirement: Cut a trench 500 mm wide and 300 mm deep at no less than 72 m³/h (0.02 m³/s), in rock of "
            "cutting specific energy e_c = 12 MJ/m³") in summary
    assert "drawbar coefficient C_T = 0.43" in summary and "from a carrier of 27 t base mass" in summary
    assert (f"Recommended design: a drum of R = {o['R'] * 1e3:.4g} mm, B = 500 mm, m = {round(o['m'])} rings of "
            f"n = {round(o['n'])} cutters") in summary
    assert "drawbar_pull: traction sets the mass" in summary
    assert f"H = {o['H'] / 1e3:.4g} kN" in summary
    assert "Margins: the nearest constraints that do not bind are" in summary


def test_a_variable_on_a_bound_is_priced_by_a_resolve():
    """m = 15 (upper bound 15): the re-solve with m <= 16 against the optimum with m fixed at 16
    (a different problem, solved here); f = 190 rpm: the bound's multiplier against a finite
    difference ten times finer."""
    from trenchopt.sizing.solve import optimize

    study, r = cases.study(), cases.optimum()
    moves = {b.variable: b for b in cases.bounds()}
    assert set(moves) == {"B", "m", "f"}
    fixed16 = optimize(study.fix("m", 16))
    best = min(r.outputs["mass"], fixed16.outputs["mass"])
    assert moves["m"].after["mass"] == pytest.approx(best, rel=1e-7)
    gain_T = r.outputs["T_act"] - fixed16.outputs["T_act"]
    assert moves["m"].gain("T_act") == pytest.approx(gain_T, rel=1e-4)
    summary = " ".join(b.text for b in _section(cases.design_report(), "Summary").blocks)
    assert "m = 15 is the study's upper bound: raising it to 16 would save" in summary
    assert f"{gain_T / 1e3:.4g} kN·m of T_act" in summary
    f = study.variables["f"]
    finer = f.upper * (1 + 1e-4)
    fd = (r.outputs["mass"] - optimize(study.free("f", f.lower, finer)).outputs["mass"]) / (finer - f.upper)
    assert moves["f"].per_unit() == pytest.approx(fd, rel=2e-3)
    per_rpm_t = fd / 60.0 / 1000.0  # kg per rev/s -> t per rpm
    shown = re.search(r"f = 190 rpm is the study's upper bound: its multiplier is ([0-9.]+) t per rpm", summary)
    assert shown and float(shown.group(1)) == pytest.approx(per_rpm_t, rel=2e-3)
    assert "B = 500 mm is the study's lower bound and held by trench_width too" in summary


def test_the_comparison_with_the_paper_machine_is_fair_and_reconciled():
    """Table 1's machine was designed for 44.8 m^3/h; the two traction figures (the reproduction's
    Table 1 as printed, the review's study model) are reconciled step by step; the first and last
    steps against the closed forms and against the check, computed here."""
    from trenchopt.report.traction import reconcile

    text = _text(cases.design_report())
    label, t1 = cases.table1()
    assert "designed for the paper's rate" in text and "44.82 m³/h" in text
    assert f"{label} was not designed for this study's 72 m³/h" in text
    steps = reconcile(t1)
    hand = cases.table1_by_hand(C_T=0.43)
    H = hand["H"]
    assert steps[0].H == pytest.approx(H, rel=1e-9)
    assert steps[0].D_p == pytest.approx(hand["D_p"], rel=1e-9)
    assert (steps[-1].H, steps[-1].D_p) == pytest.approx((t1.outputs["H"], t1.outputs["D_p"]), rel=1e-9)
    assert f"H = {H / 1e3:.4g} kN" in text and "reconciled" in text
    table = _section(cases.design_report(), "Traction of the Table 1 machine, reconciled").blocks[1]
    assert table.rows[0][2] == f"{H / 1e3:.4g}" and table.rows[-1][3] == f"{t1.outputs['D_p'] / 1e3:.4g}"


def test_the_assumptions_register_reads_the_study_files_comments():
    from trenchopt.reference import TABLE1 as t

    table = _section(cases.design_report(), "Assumptions register").blocks[0]
    rows = {(r[1], r[2]): r for r in table.rows}
    for name in ("rho_rock", "C_D", "h_ct", "w_ct", "P_aux"):  # the study file says "assumption"
        assert rows[(name, "parameter")][0] == "assumed", name
    e_c = t["k_theta"] / (t["r"] * t["B"] / t["m"])  # Table 1's k_theta/(r s)
    assert rows[("e_c", "parameter")][0] == "derived" and f"{e_c / 1e6:.4g} MJ/m³" in rows[("e_c", "parameter")][5]
    assert rows[("beta_v", "parameter")][0] == "derived"
    assert rows[("K", "parameter")][:1] == ("given",) and "Table 1" in rows[("K", "parameter")][4]
    assert rows[("C_T", "parameter")][4] == "Vu et al. 2017"
    assert rows[("g", "parameter")][4] == "model default (model.md)"
    assert rows[("T_act", "Table 1 machine (Vu et al. 2017)")][0] == "assumed"  # "the paper gives no rating"
    assert rows[("rho_rock", "parameter")][6] == str(_line_of("rho_rock"))


def _line_of(key: str) -> int:
    for number, line in enumerate(cases.STUDY.read_text().splitlines(), start=1):
        if re.match(rf"\s*{key}\s*=", line):
            return number
    raise KeyError(key)


def test_numbers_units_and_multipliers_as_a_reviewer_reads_them():
    report = cases.design_report()
    constraints = _section(report, "Constraints").blocks[0]
    assert "relative margin = margin/|limit|" in constraints.caption
    tables = _tables(report)
    cells = [c for t in tables for r in t.text_rows() for c in r]
    assert not [c for c in cells if re.search(r"\b(t|kg)/(m/s|kN|rpm)", c)], "units never 't/m/s'"
    bounds = next(t for t in tables if t.caption.startswith("Variables on a bound"))
    assert any("t per rpm" in c for r in bounds.rows for c in r)
    # a single design's constraint table: every multiplier shown, 0 where the constraint is slack
    from trenchopt.report.design import constraint_table

    alone = constraint_table([("optimum", cases.optimum())])
    col = alone.headers.index("multiplier")
    status = alone.headers.index("status")
    slack = [r[col] for r in alone.rows if r[status] == "ok"]
    assert slack and set(slack) == {"0"}
    active = {r[0]: r[col] for r in alone.rows if r[status] == "active"}
    c = cases.optimum().constraint("drawbar_pull")
    assert active["drawbar_pull"] == f"{c.multiplier * 1e3 / 1e3:.4g} t per kN"  # kg/N = t/kN


def test_a_checked_design_shows_its_failures_first_and_flagged():
    from trenchopt.report.design import design_report

    label, t1 = cases.table1()
    report = design_report(t1, study=cases.study(), label=label, date=cases.DATE)
    table = _section(report, "Constraints").blocks[0]
    status = [r[table.headers.index("status")] for r in table.rows]
    assert status[:2] == ["FAILS", "FAILS"] and "FAILS" not in status[2:]
    assert table.failing == (0, 1)
    assert [r[0] for r in table.rows[:2]] == ["drawbar_pull", "production"]  # the worse first: -77 % then -38 %


def test_the_solver_appendix_explains_pruned_nodes():
    """Nodes Ipopt found infeasible are counted in the solver's statuses: the appendix says they
    were pruned, not that the optimum failed (the reference optimum now prunes its infeasible
    nodes by the earlier stage's bound, so its statuses are given three such nodes here)."""
    import dataclasses

    from trenchopt.report.design import design_report

    optimum = cases.optimum()
    from trenchopt.sizing.problem import INTERIOR_FIRST_ORDER_STATUS, INTERIOR_STATUS, NEWTON_STATUS, STATIONARY_STATUS

    statuses = {**optimum.solver["statuses"], "Infeasible_Problem_Detected": 3, NEWTON_STATUS: 2,
                STATIONARY_STATUS: 1, INTERIOR_STATUS: 4, INTERIOR_FIRST_ORDER_STATUS: 2}
    pruned = dataclasses.replace(optimum, solver={**optimum.solver, "statuses": statuses})
    appendix = " ".join(b.text for b in _section(design_report(pruned, study=cases.study()), "Appendix: solver").blocks
                        if isinstance(b, Paragraph))
    assert "'Infeasible_Problem_Detected' × 3" in appendix
    assert "pruned" in appendix and "not a failure of the optimum" in appendix
    # trenchopt's own Newton re-solves are not passed off as an Ipopt status
    assert "'Newton_KKT_Verified' × 2: a warm re-solve by Newton's method" in appendix
    assert "'Start_First_Order_Verified' × 1: a solve not needed: its start" in appendix
    assert "'Interior_Point_KKT_Verified' × 4: a solve from a nearby point that Newton could not take" in appendix
    assert ("'Interior_Point_First_Order_Verified' × 2: a solve from a nearby point by trenchopt's compiled "
            "interior-point method whose optimum Newton could not put on its active set") in appendix
    assert "Ipopt documentation" not in appendix


# -- the Pareto report -------------------------------------------------------------------------------
def test_the_pareto_report_is_titled_in_words_and_its_knee_says_its_epsilon():
    report = cases.pareto_report()
    front = cases.front()
    assert report.title.endswith("mass against production (maximised)")
    eps = -front.eps[front.knee]["-vdot"] * 3600.0  # m^3/s -> m^3/h
    heading = f"Knee design (point {front.knee}, vdot ≥ ε = {eps:.4g} m³/h)"
    assert heading in [s.title for s in report.sections]
    text = _text(report)
    assert "It is an epsilon-constraint point of the front: the least mass subject to vdot ≥ ε" in text
    assert "Objective (epsilon-constraint: minimise mass subject to vdot ≥ ε)" in text
    assert "a front point: not re-solved with its bounds moved" in text


def test_a_front_read_back_reports_the_computations_time(tmp_path):
    """Read back from its finished checkpoint, a front reports the time its points took when
    computed (the sum of their solver times, recorded in the checkpoint), not the read-back's."""
    from trenchopt.pareto import compute_front
    from trenchopt.report.front import pareto_report

    study = cases.study().with_limits(vdot_required=0.01245)
    first = compute_front(study, ["mass", "-vdot"], 4, checkpoint=tmp_path / "c.jsonl")
    again = compute_front(study, ["mass", "-vdot"], 4, checkpoint=tmp_path / "c.jsonl")
    assert again.resumed == len(again.results)
    spent = sum(r.solver["wall_time"] for r in first.results)
    report = pareto_report(again, date=cases.DATE)
    text = _text(report)
    assert f"read back from its finished checkpoint in {1000 * again.wall_time:.0f} ms" in text
    assert f"took {spent:.3g} s of solver time when they were computed" in text
    assert report.provenance.solver["computation time"].startswith(f"{spent:.3g} s")
    assert "wall time" not in report.provenance.solver
    fresh = pareto_report(first, date=cases.DATE)
    assert fresh.provenance.solver["wall time"] == f"{first.wall_time:.3g} s"


# -- the PDF, read back -----------------------------------------------------------------------------
STANDARD_14 = {"/Helvetica", "/Helvetica-Bold", "/Times-Roman", "/Courier", "/Symbol", "/ZapfDingbats"}


def _squash(text: str) -> str:
    return re.sub(r"\s+", "", text)


@pytest.fixture(scope="module")
def pdf():
    from pypdf import PdfReader

    return PdfReader(cases.design_dir() / "design.pdf")


def _fonts_and_sizes(reader):
    fonts, sizes = {}, []
    for page in reader.pages:
        for name, ref in page["/Resources"]["/Font"].items():
            fonts[str(ref.get_object()["/BaseFont"])] = ref.get_object()

        def visit(text, cm, tm, font, size):
            if text.strip():
                sizes.append(size * math.hypot(tm[0], tm[1]) * math.hypot(cm[0], cm[1]))
        page.extract_text(visitor_text=visit)
    return fonts, sizes


def test_the_pdf_fonts_are_embedded_or_core_and_readable(pdf):
    fonts, sizes = _fonts_and_sizes(pdf)
    for name, font in fonts.items():
        descriptor = font.get("/FontDescriptor")
        embedded = descriptor is not None and any(k in descriptor.get_object() for k in
                                                  ("/FontFile", "/FontFile2", "/FontFile3"))
        assert embedded or name in STANDARD_14, name
    assert any("DejaVuSans" in name for name in fonts)
    assert sizes and min(sizes) >= 6.99, f"smallest text {min(sizes):.2f} pt"


def test_the_pdf_has_bookmarks_a_contents_page_and_page_numbers(pdf):
    report = cases.design_report()
    outline = [o.title for o in pdf.outline if not isinstance(o, list)]
    assert outline == [s.title for s in report.sections if s.level == 2]
    n = len(pdf.pages)
    texts = [page.extract_text() for page in pdf.pages]
    for i, text in enumerate(texts, start=1):
        assert f"page {i} of {n}" in text, i
    assert "Contents" in texts[0] and all(s.title in " ".join(texts[:2]) for s in report.sections[:3])
    assert pdf.metadata.title == report.title


def test_the_pdf_holds_every_table_cell_whole(pdf):
    text = _squash(" ".join(page.extract_text() for page in pdf.pages))
    report = cases.design_report()
    missing = [c for t in _tables(report) for r in [t.headers, *t.text_rows()] for c in r
               if _squash(c) and _squash(c) not in text]
    assert not missing, missing[:5]


def test_a_table_too_wide_for_portrait_goes_landscape_uncut(tmp_path):
    from pypdf import PdfReader

    from trenchopt.report.pdf import render_pdf

    headers = tuple(f"column heading number {j}" for j in range(14))
    rows = [tuple(f"cell {i}.{j} with several words of text" if j % 2 else f"{1234.5678 * (i + 1) * (j + 1):.6g}"
                  for j in range(14)) for i in range(30)]
    rows.append(("a" * 120,) + ("x",) * 13)  # one word longer than any column: broken, never cut
    table = Table(headers, rows, "A wide table", numeric=tuple(range(0, 14, 2)))
    report = Report("design", "Wide", Provenance("0", "s", "h", cases.DATE, {}), [Section("Wide", [table])])
    reader = PdfReader(__import__("io").BytesIO(render_pdf(report)))
    landscape = [p for p in reader.pages if float(p.mediabox.width) > float(p.mediabox.height)]
    assert landscape, "the wide table is on a landscape page"
    text = _squash(" ".join(p.extract_text() for p in reader.pages))
    assert all(_squash(c) in text for r in [headers, *rows] for c in r)


# -- the figures --------------------------------------------------------------------------------------
def test_figures_have_no_clipped_or_overlapping_text():
    figures = list(cases.design_report().figures()) + list(cases.pareto_report().figures())
    assert len(figures) == 11
    for f in figures:
        assert not _text_problems(f.draw()), (f.name, _text_problems(f.draw()))


def test_figures_print_at_200_dpi_and_html_shows_svg():
    import struct

    for f in cases.design_report().figures():
        png = f.png()
        at = png.index(b"pHYs")
        x, y, unit = struct.unpack(">IIB", png[at + 4:at + 13])
        assert unit == 1 and min(x, y) * 0.0254 >= 199.9, f.name  # pixels per metre
    html = (cases.design_dir() / "design.html").read_text(encoding="utf-8")
    assert html.count('<img src="data:image/svg+xml;base64,') == 5 and "data:image/png" not in html


def test_the_printed_check_flags_failures_first_with_the_same_relative_margins():
    """`trenchopt check` prints str(result): failures first, flagged FAILS, and the relative
    margin of the reports (ground_contact referred to W: N/W, by hand here)."""
    label, t1 = cases.table1()
    lines = str(t1).splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("constraint "))
    rows = [line.split() for line in lines[head + 2:] if line and not line.startswith("Note")]
    assert [r[0] for r in rows[:2]] == ["drawbar_pull", "production"] and rows[0][1] == rows[1][1] == "FAILS"
    assert not [r for r in rows[2:] if "FAILS" in r]
    o = t1.outputs
    ground = next(r for r in rows if r[0] == "ground_contact")
    assert ground[-1] == f"{100 * (o['W'] - o['B_T'] - o['V']) / o['W']:.3g}%"
