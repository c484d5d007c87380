"""A report as PDF with matplotlib's PdfPages: A4 text pages (tables drawn as monospaced text)
and figure pages (two vector figures a page, captioned). No dependency beyond matplotlib.

Text pages use the PDF core fonts (Helvetica, Courier: nothing embedded, and twenty times faster
to write than embedded DejaVu); they cover Latin-1, so the few other characters a report uses
are spelled out (θ as theta, ≥ as >=). Figure pages keep matplotlib's DejaVu fonts.
"""
from __future__ import annotations

import io
import textwrap

from .document import Figure, Paragraph, Report, Table

A4 = (8.27, 11.69)  # inches
MARGIN = 0.6  # inches
FOOTER = 0.35  # inches kept free at the bottom for the footer
CELL_MAX = 46  # characters; longer cells are cut with an ellipsis (the HTML shows them whole)
MONO_ADVANCE = 0.6  # Courier: advance width per em
SANS, MONO = "Helvetica", "Courier"  # PDF core fonts
STYLES = {  # size (pt), weight, family, colour, line spacing factor
    "title": (15, "bold", SANS, "#1b1f24", 1.5),
    "h2": (12, "bold", SANS, "#1b1f24", 1.6),
    "h3": (10.5, "bold", SANS, "#1b1f24", 1.6),
    "text": (8.5, "medium", SANS, "#1b1f24", 1.35),
    "note": (8.5, "medium", SANS, "#444c56", 1.35),
    "pass": (8.5, "bold", SANS, "#1e6b40", 1.35),
    "fail": (8.5, "bold", SANS, "#a52a1f", 1.35),
    "caption": (8, "bold", SANS, "#1b1f24", 1.4),
    "mono": (7.5, "medium", MONO, "#1b1f24", 1.3),
}
CORE_FONTS = {"pdf.use14corefonts": True}
SPELLED = {"θ": "theta", "ψ": "psi", "π": "pi", "ρ": "rho", "−": "-", "–": "-", "—": "-", "≥": ">=",
           "≤": "<=", "…": "...", "’": "'", "“": '"', "”": '"', "₀": "0", "ₜ": "_t"}


def latin1(text: str) -> str:
    """`text` in the core fonts' Latin-1: the report's few other characters spelled out."""
    for k, v in SPELLED.items():
        text = text.replace(k, v)
    return text.encode("latin-1", errors="replace").decode("latin-1")
WRAP = {"title": 58, "h2": 80, "h3": 90, "caption": 100, "fail": 96, "pass": 96}
WRAP_TEXT = 104  # characters of 8.5 pt sans on an A4 line


def _cut(text: str) -> str:
    return text if len(text) <= CELL_MAX else text[: CELL_MAX - 3] + "..."


def table_lines(t: Table) -> tuple[list[str], list[str | None]]:
    """The table as aligned monospaced lines (header, rule, rows) and the tint behind each (or None)."""
    rows = [tuple(_cut(latin1(c)) for c in r) for r in t.text_rows()]
    headers = tuple(latin1(h) for h in t.headers)
    allrows = [headers] + rows
    widths = [max(len(r[i]) for r in allrows) for i in range(len(t.headers))]

    def line(row):
        return "  ".join(c.rjust(w) if j in t.numeric else c.ljust(w) for j, (c, w) in enumerate(zip(row, widths)))

    lines = [line(headers).rstrip(), "  ".join("-" * w for w in widths)] + [line(r).rstrip() for r in rows]
    emphasis = [None, None] + ["#fde2dd" if i in t.failing else "#fff4d6" if i in t.highlight else None
                               for i in range(len(rows))]
    return lines, emphasis


class _Pages:
    """Flows lines of text down A4 pages, a footer on each."""

    def __init__(self, pdf, footer: str):
        self.pdf, self.footer, self.page, self.number = pdf, footer, None, 0
        self.y = 0.0  # inches from the top

    def _new(self):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.close()
        self.page = Figure(figsize=A4)
        FigureCanvasAgg(self.page)
        self.number += 1
        self.y = MARGIN

    def close(self):
        import matplotlib

        if self.page is not None:
            self._footer(self.page, SANS)
            with matplotlib.rc_context(CORE_FONTS):
                self.pdf.savefig(self.page)
            self.page = None

    def _footer(self, fig, family: str = "sans-serif"):
        text = textwrap.shorten(self.footer, 150)
        if family == SANS:
            text = latin1(text)
        style = dict(fontsize=6, color="#57606a", family=family, fontweight="medium" if family == SANS else "normal")
        fig.text(MARGIN / A4[0], 0.22 / A4[1], text, **style)
        fig.text(1 - MARGIN / A4[0], 0.22 / A4[1], f"page {self.number}", ha="right", **style)

    def room(self, height: float):
        if self.page is None or self.y + height > A4[1] - MARGIN - FOOTER:
            self._new()

    def lines(self, lines: list[str], style: str = "text", size: float | None = None, family: str | None = None,
              marked: list[str | None] | None = None, repeat: list[str] = ()):
        """Lines down the page, a new page when one is full; a line with a `marked` colour gets a
        band of it behind; `repeat` (a table's header) heads each new page."""
        from matplotlib.patches import Rectangle

        s, weight, fam, colour, spacing = STYLES[style]
        size = size or s
        line_h = size * spacing / 72.0
        marked = marked or [None] * len(lines)
        for i, (text, mark) in enumerate(zip(lines, marked)):
            if self.page is None or self.y + line_h > A4[1] - MARGIN - FOOTER:
                self._new()
                if i > 0 and repeat:
                    self.lines(list(repeat), style, size, family)
            if mark:
                self.page.add_artist(Rectangle((MARGIN / A4[0] - 0.004, 1 - (self.y + line_h) / A4[1]),
                                               (A4[0] - 2 * MARGIN) / A4[0] + 0.008, line_h / A4[1],
                                               transform=self.page.transFigure, color=mark, zorder=0))
            self.y += line_h
            self.page.text(MARGIN / A4[0], 1 - (self.y - 0.28 * line_h) / A4[1], latin1(text), fontsize=size,
                           fontweight=weight, family=family or fam, color=colour, va="baseline", zorder=1)

    def write(self, text: str, style: str = "text", size: float | None = None, family: str | None = None):
        self.lines([text], style, size, family)

    def gap(self, inches: float = 0.08):
        self.y += inches

    def paragraph(self, text: str, style: str = "text"):
        self.lines(textwrap.wrap(latin1(text), WRAP.get(style, WRAP_TEXT)) or [""], style)
        self.gap()

    def table(self, t: Table):
        lines, emphasis = table_lines(t)
        usable = (A4[0] - 2 * MARGIN) * 72.0
        size = max(4.8, min(7.5, usable / (MONO_ADVANCE * max(len(x) for x in lines))))
        if t.caption:
            self.room(size * 1.3 / 72.0 * 4 + 0.2)
            self.paragraph(t.caption, "caption")
        self.lines(lines, "mono", size, MONO, emphasis, repeat=lines[:2])
        self.gap(0.14)

    def figures(self, figures: list[tuple[int, Figure]]):
        """Two figures a page, each scaled to the page width and captioned below."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure as MplFigure

        self.close()
        width = A4[0] - 2 * MARGIN
        slot = (A4[1] - 2 * MARGIN - FOOTER) / 2
        caption_h = 0.55
        for start in range(0, len(figures), 2):
            page = MplFigure(figsize=A4, layout="constrained")
            FigureCanvasAgg(page)
            self.number += 1
            column = page.subfigures(1, 3, width_ratios=[MARGIN, width, MARGIN])[1]
            chunk = figures[start:start + 2]
            heights = [min(width * f.size[1] / f.size[0], slot - caption_h) for _, f in chunk]
            ratios = [MARGIN - 0.25]
            for h in heights:
                ratios += [h, caption_h]
            ratios.append(max(A4[1] - sum(ratios), 0.01))
            rows = column.subfigures(len(ratios), 1, height_ratios=ratios)
            for k, (number, fig) in enumerate(chunk):
                fig.draw(into=rows[1 + 2 * k])
                rows[2 + 2 * k].text(0.0, 0.92, "\n".join(textwrap.wrap(f"Figure {number}. {fig.caption}", 125)),
                                     va="top", fontsize=7.5, color="#444c56")
            self._footer(page)
            self.pdf.savefig(page)


def render_pdf(report: Report) -> bytes:
    """The report as PDF bytes (written to a file by ``report.files``, atomically)."""
    from matplotlib.backends.backend_pdf import PdfPages

    p = report.provenance
    buf = io.BytesIO()
    metadata = {"Title": report.title, "Author": f"trenchopt {p.version}", "Creator": f"trenchopt {p.version}",
                "Subject": f"study '{p.study}', hash {p.study_hash}, {p.date}",
                "Keywords": f"trenchopt {p.version}; study hash {p.study_hash}"}
    with PdfPages(buf, metadata=metadata) as pdf:
        pages = _Pages(pdf, p.line())
        pages.paragraph(report.title, "title")
        width = max(len(k) for k, _ in p.rows()) + 2
        for k, v in p.rows():
            pages.write(f"{k.ljust(width)}{v}", "mono")
        pages.gap(0.12)
        for para in report.summary:
            pages.paragraph(para.text, para.kind)
        number = 0
        for section in report.sections:
            figs = [b for b in section.blocks if isinstance(b, Figure)]
            if figs:
                numbered = [(number + 1 + k, f) for k, f in enumerate(figs)]
                number += len(figs)
                pages.room(1.0)
                pages.paragraph(section.title, f"h{section.level}")
                pages.paragraph(f"Figures {numbered[0][0]}–{numbered[-1][0]} follow.", "note")
                pages.figures(numbered)
                continue
            pages.room(1.6)  # a heading is never the last thing on a page
            pages.paragraph(section.title, f"h{section.level}")
            for block in section.blocks:
                if isinstance(block, Table):
                    pages.table(block)
                elif isinstance(block, Paragraph):
                    pages.paragraph(block.text, block.kind)
        pages.close()
    return buf.getvalue()
