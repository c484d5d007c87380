"""The content model of a report: sections of paragraphs, tables and figures, with the
provenance every output carries (trenchopt's version, the study's hash, solver statistics, the
date).

A :class:`Report` is built once (``report.design.design_report``, ``report.front.pareto_report``)
and rendered by ``report.html``, ``report.markdown`` and ``report.pdf``; ``report.files``
writes it. Nothing here imports matplotlib or pandas at module level.
"""
from __future__ import annotations

import io
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Any

from ..quantities import SECOND_UNITS, known, quantity
from ..units import to_display

FIGURE_DPI = 200  # PNG figures (Markdown, PDF): print resolution
DIGITS = 4  # significant figures of the numbers a report shows


# -- numbers and units as a report shows them --------------------------------------------------
def pretty_unit(unit: str) -> str:
    """'kN*m' -> 'kN·m', 'm^3/h' -> 'm³/h' (the registry's spelling, for reading)."""
    return unit.replace("^3", "³").replace("^2", "²").replace("*", "·")


registered = known  # True when `name` is in the registry of quantities (or an expression over them)


def unit_of(name: str) -> str:
    return pretty_unit(quantity(name).display_unit)


def per(numerator: str, denominator: str) -> str:
    """An unambiguous unit of a ratio: 't per m/s', 't per unit' (never 't/m/s')."""
    return f"{numerator or '1'} per {denominator or 'unit'}"


def number(value: float, digits: int = DIGITS) -> str:
    """`digits` significant figures, no exponent for ordinary engineering magnitudes."""
    if value is None or not math.isfinite(value):
        return "–"
    if value == 0:
        return "0"
    if value == int(value) and abs(value) < 1e6:
        return f"{int(value)}"
    a = abs(value)
    if 1e-4 <= a < 1e7:
        decimals = max(digits - 1 - int(math.floor(math.log10(a))), 0)
        text = f"{value:.{decimals}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text
    return f"{value:.{digits - 1}e}"


def shown(name: str, value: float, unit: str | None = None, digits: int = DIGITS) -> str:
    """The SI `value` of quantity `name` in its display unit (or `unit`), as text."""
    if value is None or not math.isfinite(value):
        return "–"
    return number(to_display(name, value, unit), digits)


def shown_with_second(name: str, value: float) -> str:
    """As :func:`shown`, with the customary second unit in brackets (kW and PS)."""
    text = shown(name, value)
    if name in SECOND_UNITS and value is not None and math.isfinite(value):
        text += f" ({shown(name, value, SECOND_UNITS[name])} {pretty_unit(SECOND_UNITS[name])})"
    return text


def percent(fraction: float, digits: int = 3) -> str:
    if fraction is None or not math.isfinite(fraction):
        return "–"
    value = 100.0 * fraction
    if abs(value) < 5e-4:
        return "0 %"
    return f"{number(value, digits)} %"


def objective_base(name: str) -> str:
    """'-vdot' -> 'vdot' (a maximised objective is named with a leading minus)."""
    return name[1:] if name.startswith("-") else name


def objective_label(name: str) -> str:
    """An axis or column label: 'mass [t]', 'vdot [m³/h] (maximised)'."""
    base = objective_base(name)
    text = f"{base} [{unit_of(base)}]" if unit_of(base) else base
    return text + (" (maximised)" if name.startswith("-") else "")


# Objectives in words, for titles ('mass against production (maximised)').
OBJECTIVE_WORDS = {"mass": "mass", "vdot": "production", "T_act": "rated drive torque", "P_T": "total power",
                   "E_s": "specific energy", "E_sT": "overall specific energy"}


def objective_words(name: str) -> str:
    """'-vdot' -> 'production (maximised)', 'T_act' -> 'rated drive torque'; other outputs by
    their registered label."""
    base = objective_base(name)
    words = OBJECTIVE_WORDS.get(base) or quantity(base).label.split(" (")[0]
    return words + (" (maximised)" if name.startswith("-") else "")


def front_words(objectives) -> str:
    """'mass against production (maximised)'; three: 'mass against production (maximised) and
    rated drive torque'."""
    words = [objective_words(o) for o in objectives]
    return f"{words[0]} against " + " and ".join(words[1:])


# -- blocks ------------------------------------------------------------------------------------
@dataclass
class Paragraph:
    text: str
    kind: str = "text"  # "text", "note", "pass", "fail"


@dataclass
class Table:
    headers: tuple[str, ...]
    rows: list[tuple[str, ...]]
    caption: str = ""
    numeric: tuple[int, ...] = ()  # columns aligned right
    highlight: tuple[int, ...] = ()  # rows shown emphasised (at a bound, the knee)
    failing: tuple[int, ...] = ()  # rows of a failed constraint (shown in red)

    def text_rows(self) -> list[tuple[str, ...]]:
        return [tuple(str(c) for c in r) for r in self.rows]


@dataclass
class Figure:
    """A plot: `draw()` builds a matplotlib Figure; :meth:`png` and :meth:`svg` render it once
    each (the Figure is drawn once for both)."""

    name: str  # file-name part, unique in a report ("torque", "knee-front")
    caption: str
    draw: Callable[..., Any]
    _png: bytes | None = field(default=None, repr=False)

    _svg: bytes | None = field(default=None, repr=False)
    _drawn: Any = field(default=None, repr=False)  # the matplotlib Figure, drawn once for both formats

    @property
    def size(self) -> tuple[float, float]:
        """(width, height) in inches, as drawn (from the PNG's pixels at FIGURE_DPI)."""
        png = self.png()
        width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")  # IHDR
        return width / FIGURE_DPI, height / FIGURE_DPI

    def png(self) -> bytes:
        """The figure as PNG at print resolution (FIGURE_DPI), rendered once."""
        if self._png is None:
            self._png = self._save("png", dpi=FIGURE_DPI, metadata={"Software": None})
        return self._png

    def svg(self) -> bytes:
        """The figure as SVG (text as paths: no fonts needed), rendered once; for HTML."""
        if self._svg is None:
            self._svg = self._save("svg", metadata={"Date": None, "Creator": None})
        return self._svg

    def _save(self, fmt: str, **options) -> bytes:
        if self._drawn is None:
            self._drawn = self.draw()
        buf = io.BytesIO()
        self._drawn.savefig(buf, format=fmt, **options)
        if self._png is not None or self._svg is not None:
            self._drawn = None  # both formats rendered (this is the second): let the figure go
        return buf.getvalue()


Block = Paragraph | Table | Figure


@dataclass
class Section:
    title: str
    blocks: list[Block] = field(default_factory=list)
    level: int = 2  # 2: a section, 3: a subsection (the knee design inside a Pareto report)


@dataclass(frozen=True)
class Provenance:
    """What every output says about where it came from."""

    version: str
    study: str
    study_hash: str
    date: str
    solver: Mapping[str, Any]  # statistics of the solve(s), display-ready values
    study_path: str = ""

    def rows(self, solver: bool = True) -> list[tuple[str, str]]:
        """Key-value rows; without `solver`, the solver's statistics are one row of method and
        time (a document's opening block: the statistics are its appendix and its last line)."""
        rows = [("trenchopt", self.version), ("study", self.study), ("study hash", self.study_hash)]
        if self.study_path:
            rows.append(("study file", self.study_path))
        rows.append(("date", self.date))
        if solver:
            rows += [(f"solver {k}", str(v)) for k, v in self.solver.items()]
        elif self.solver:
            brief = [str(self.solver[k]) for k in ("method", "wall time") if k in self.solver]
            rows.append(("solver", ", ".join(brief) + " (statistics at the end)" if brief else "statistics at the end"))
        return rows

    def line(self) -> str:
        solver = ", ".join(f"{k} {v}" for k, v in self.solver.items())
        return (f"trenchopt {self.version}; study '{self.study}', hash {self.study_hash}; {self.date}; "
                f"solver: {solver}")

    def to_dict(self) -> dict:
        return {"trenchopt_version": self.version, "study": self.study, "study_hash": self.study_hash,
                "study_path": self.study_path, "date": self.date, "solver": dict(self.solver)}


def report_date(date: str | datetime | None = None) -> str:
    """The date a report carries: now (UTC) unless given (for reproducible output)."""
    if date is None:
        date = datetime.now(timezone.utc)
    if isinstance(date, datetime):
        if date.tzinfo is None:
            date = date.replace(tzinfo=timezone.utc)
        return date.astimezone(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return str(date)


def solver_statistics(solver: Mapping[str, Any]) -> dict[str, str]:
    """A result's ``solver`` dict in display form (times in ms, statuses as 'name: count')."""
    out: dict[str, str] = {}
    for key in ("method", "solves", "nodes", "iterations"):
        if key in solver:
            out[key] = str(solver[key])
    for key in ("wall_time", "ipopt_time", "build_time"):
        if key in solver and solver[key] is not None:
            out[key.replace("_", " ")] = f"{1000 * float(solver[key]):.0f} ms"
    if solver.get("statuses"):
        out["statuses"] = ", ".join(f"{k}: {v}" for k, v in solver["statuses"].items())
    return out


@dataclass
class Report:
    """A report: title, provenance, sections, and the data files that go with it.

    `data` maps a file-name suffix to its content: ``"json"`` to a JSON-ready dict, any other
    key (``"constraints"``, ``"points"``) to a table written as CSV (a list of dicts).
    `columns` gives the unit and meaning of the report's own data columns, column name ->
    (unit, what it holds), for the CSVs' sidecars and the workbook (the columns every report
    shares are described in ``report.data.COLUMNS``).
    """

    kind: str  # "design" or "pareto"
    title: str
    provenance: Provenance
    sections: list[Section]
    summary: list[Paragraph] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)
    stem: str = "report"
    columns: dict[str, tuple[str, str]] = field(default_factory=dict)

    def insert(self, sections: list[Section], summary: list[Paragraph] = ()) -> None:
        """Add `sections` before the appendix (the sections titled 'Appendix...', which stay
        last) and `summary` paragraphs at the end of the summary (its 'Summary' section, where
        the report has one)."""
        titles = [s.title for s in self.sections]
        at = next((i for i, t in enumerate(titles) if t.startswith("Appendix")), len(titles))
        self.sections[at:at] = sections
        if "Summary" in titles:
            self.sections[titles.index("Summary")].blocks += list(summary)
        else:
            self.summary += list(summary)

    def figures(self) -> Iterator[Figure]:
        for section in self.sections:
            for block in section.blocks:
                if isinstance(block, Figure):
                    yield block

    def render_figures(self, png: bool = True, svg: bool = False) -> None:
        """Render every figure now, as PNG and/or SVG (a report's slow part; files are written
        after it)."""
        for fig in self.figures():
            if png:
                fig.png()
            if svg:
                fig.svg()

    def _repr_html_(self) -> str:
        from .html import report_fragment

        return report_fragment(self)

    def write(self, out_dir, formats=None) -> list:
        """Write the report's files (default: every format, data included); the paths written."""
        from .files import FORMATS, write_files

        return write_files(self, out_dir, formats or FORMATS)
