"""Writing a report's files: HTML, Markdown with its PNGs, PDF, and the data as CSV (each with
a sidecar JSON), an xlsx workbook and JSON.

Everything is rendered in memory first (the slow, failure-prone part: figures, PDF pages);
only then are the files written, each atomically (``storage.atomic``), the PNGs before the
Markdown that references them. An exception or Ctrl-C while rendering writes nothing; one
while writing leaves every file either as it was or complete, and no temporary files.

Data files (``report.data`` says the convention): SI units; a CSV has its header on line 1
and nothing else but rows (``pandas.read_csv(path)``, Python's csv module and a spreadsheet
read it at their defaults); its provenance and the meaning and unit of each column are in
``NAME.csv.json`` beside it; ``STEM.xlsx`` holds the same tables as sheets and a provenance sheet.
"""
from __future__ import annotations

import csv
import io
import json
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

from ..errors import InputError
from ..interrupts import check as check_interrupted
from ..jsonable import plain
from ..storage.atomic import write_bytes_atomic
from .data import COLUMNS, UNITS_CONVENTION, safe_text
from ..quantities import quantity
from .document import Report, registered

DOCUMENTS = ("html", "md", "pdf")
DATA = ("csv", "json", "xlsx")
FORMATS = DOCUMENTS + DATA


def build_report(obj, *, study=None, front=None, compare=None, label=None, title=None, date=None,
                 stem=None, bounds=None, envelope=None, reliability=None) -> Report:
    """The report of a SizingResult (a design review) or of a Front (a Pareto report)."""
    from ..pareto import Front
    from ..sizing.result import SizingResult

    options = (study, front, compare, label, title, date, stem, bounds, envelope, reliability)
    if isinstance(obj, Report):
        if any(v is not None for v in options):
            raise TypeError("build_report: a Report is already built; pass no options with it")
        return obj
    if isinstance(obj, SizingResult):
        from .design import design_report

        report = design_report(obj, study=study, front=front, compare=compare, label=label, title=title, date=date,
                               stem=stem or "design", bounds=bounds)
        if envelope is not None:
            from .envelope import add_envelope

            add_envelope(report, envelope, depth=obj.outputs.get("d"))
        if reliability is not None:
            from .reliability import add_reliability

            add_reliability(report, reliability)
        return report
    if isinstance(obj, Front):
        if any(v is not None for v in (study, front, label, bounds, envelope, reliability)):
            raise TypeError("a Pareto report takes its study and knee from the front: pass no study, front, label, "
                            "bounds, envelope or reliability")
        from .front import pareto_report

        return pareto_report(obj, compare=compare, title=title, date=date, stem=stem or "pareto")
    raise TypeError(f"write_report: expected a SizingResult, a Front or a Report, got {type(obj).__name__}")


def write_report(obj, out_dir, formats: Sequence[str] = DOCUMENTS, *, data: bool = True, study=None, front=None,
                 compare=None, label=None, title=None, date=None, stem=None, bounds=None, envelope=None,
                 reliability=None) -> list[Path]:
    """Write the report of `obj` (a SizingResult, a Front or a built Report) into `out_dir`.

    `formats`: documents from html, md (with its PNGs beside it), pdf; `data` also writes the
    report's data as CSV (with sidecar JSON), xlsx and JSON (``"csv"``, ``"xlsx"``, ``"json"`` in
    `formats` write one of them).
    For a SizingResult: `study` adds the assumptions register and the variables' bounds, `front`
    the Pareto front with the design marked, `compare=(label, result)` a second design side by
    side (e.g. ``check(study, table1)``), `bounds` what moving each bound the design sits on
    would gain (``sizing.bounds.bound_moves(study, result)``: re-solves, computed by the caller);
    `envelope` (an ``envelope.Envelope`` of the design) adds the operating envelope section and
    `reliability` (a ``uncertainty.ReliabilityResult`` of the design) the reliability sections,
    before the appendix (``trenchopt.review.review_analyses(study, result)`` computes both).
    `date` (str or datetime) fixes the date the report carries;
    `stem` names the files (default 'design' or 'pareto'). Returns the paths written.
    """
    report = build_report(obj, study=study, front=front, compare=compare, label=label, title=title, date=date,
                          stem=stem, bounds=bounds, envelope=envelope, reliability=reliability)
    chosen = _check_formats(formats)
    if data:
        chosen += tuple(f for f in DATA if f not in chosen)
    return write_files(report, out_dir, chosen)


def _check_formats(formats: Iterable[str]) -> tuple[str, ...]:
    if isinstance(formats, str):
        raise InputError(f"report formats {formats!r}: give a sequence, e.g. ('html', 'pdf')")
    formats = tuple(formats)
    bad = [f for f in formats if f not in FORMATS]
    if bad:
        raise InputError(f"report format {bad[0]!r}: valid are {', '.join(FORMATS)}")
    return formats


def render_files(report: Report, formats: Sequence[str]) -> list[tuple[str, bytes]]:
    """(file name, content) of every file, in the order they are to be written."""
    formats = _check_formats(formats)
    files: list[tuple[str, bytes]] = []
    stem = report.stem
    tables = {key: rows for key, rows in report.data.items() if key != "json"}
    if "csv" in formats:
        for key, rows in tables.items():
            name = f"{stem}-{key}.csv"
            files += [(name, csv_bytes(rows)), (f"{name}.json", json_bytes(sidecar(report, name, key, rows)))]
    if "xlsx" in formats:
        from .workbook import workbook_bytes

        files.append((f"{stem}.xlsx", workbook_bytes(report, tables)))
    if "json" in formats:
        files.append((f"{stem}.json", json_bytes(report.data.get("json", {}))))
    report.render_figures(png=bool({"md", "pdf"} & set(formats)), svg="html" in formats)
    if "md" in formats:
        from .markdown import figure_files, render_markdown

        names = figure_files(report)
        files += [(names[f.name], f.png()) for f in report.figures()]
        files.append((f"{stem}.md", render_markdown(report, names).encode("utf-8")))
    if "pdf" in formats:
        from .pdf import render_pdf

        files.append((f"{stem}.pdf", render_pdf(report)))
    if "html" in formats:
        from .html import render_html

        files.append((f"{stem}.html", render_html(report).encode("utf-8")))
    return files


def write_files(report: Report, out_dir, formats: Sequence[str] = FORMATS) -> list[Path]:
    files = render_files(report, formats)  # all in memory before the first file is touched
    check_interrupted()  # a Ctrl-C that a library caught while rendering writes nothing
    out = Path(out_dir)
    return [write_bytes_atomic(out / name, data) for name, data in files]


# -- data --------------------------------------------------------------------------------------
def json_bytes(data) -> bytes:
    return (json.dumps(plain(data), indent=2, allow_nan=False) + "\n").encode("utf-8")


def columns(rows: Sequence[dict]) -> list[str]:
    return list(dict.fromkeys(k for row in rows for k in row))


def csv_bytes(rows: Sequence[dict]) -> bytes:
    """Rows as CSV: the header on line 1, then one line per row (SI values; see ``report.data``)."""
    buf = io.StringIO()
    names = columns(rows)
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([safe_text(k) for k in names])
    for row in rows:
        writer.writerow([cell(row.get(k)) for k in names])
    return buf.getvalue().encode("utf-8")


def cell(value):
    """A data value as a CSV or workbook cell: numbers as numbers, None as empty, text made
    safe for a spreadsheet, lists and dicts as JSON."""
    value = plain(value)
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, dict)):
        return safe_text(json.dumps(value))
    return safe_text(value)


_UNIT_IN_NAME = re.compile(r"\[([^\]]*)\]$")


def column_unit(name: str) -> str:
    """The unit a column is in: '[kg]' in its name, or where a long table says it."""
    m = _UNIT_IN_NAME.search(name)
    if m:
        return m.group(1)
    if name in ("value", "limit", "margin"):
        return "the row's 'unit (SI)'"
    if name == "multiplier":
        return "the row's 'multiplier unit (SI)'"
    if name == "display value":
        return "the row's 'display unit'"
    return ""


def describe(report: Report, name: str) -> tuple[str, str]:
    """(unit, what it holds) of data column `name`: the report's own description, else the
    shared one (``report.data.COLUMNS``), else the label of the quantity it is named after."""
    if name in report.columns:
        return report.columns[name]
    text = COLUMNS.get(name, "")
    if not text:
        base = _UNIT_IN_NAME.sub("", name).strip()
        text = quantity(base).label if registered(base) else ""
    return column_unit(name), text


def sidecar(report: Report, name: str, key: str, rows: Sequence[dict]) -> dict:
    """What a CSV's sidecar NAME.csv.json says: where the data came from, its units, its columns."""
    described = [(c, *describe(report, c)) for c in columns(rows)]
    return {"file": name, "table": key, "title": report.title, "provenance": report.provenance.to_dict(),
            "units": UNITS_CONVENTION, "read_with": "pandas.read_csv(path)",
            "columns": [{"name": c, "unit": unit, "description": text} for c, unit, text in described]}
