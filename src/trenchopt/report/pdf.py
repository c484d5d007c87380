"""A report as PDF with matplotlib's PdfPages: A4 text pages (tables drawn as monospaced text)
and figure pages (two vector figures a page, captioned). No dependency beyond matplotlib."""
from __future__ import annotations

import io
import textwrap

from .document import Figure, Paragraph, Report, Table

A4 = (8.27, 11.69)  # inches
MARGIN = 0.6  # inches
FOOTER = 0.35  # inches kept free at the bottom for the footer
CELL_MAX = 46  # characters; longer cells are cut with an ellipsis (the HTML shows them whole)
MONO_ADVANCE = 0.602  # DejaVu Sans Mono: advance width per em
STYLES = {  # size (pt), weight, family, colour, line spacing factor
    "title": (15, "bold", "sans-serif", "#1b1f24", 1.5),
    "h2": (12, "bold", "sans-serif", "#1b1f24", 1.6),
    "h3": (10.5, "bold", "sans-serif", "#1b1f24", 1.6),
    "text": (8.5, "normal", "sans-serif", "#1b1f24", 1.35),
    "note": (8.5, "normal", "sans-serif", "#444c56", 1.35),
    "pass": (8.5, "bold", "sans-serif", "#1e6b40", 1.35),
    "fail": (8.5, "bold", "sans-serif", "#a52a1f", 1.35),
    "caption": (8, "bold", "sans-serif", "#1b1f24", 1.4),
}
WRAP = {"title": 70, "h2": 90, "h3": 100, "caption": 110}
WRAP_TEXT = 118  # characters of 8.5 pt sans on an A4 line


def _cut(text: str) -> str:
    return text if len(text) <= CELL_MAX else text[: CELL_MAX - 1] + "…"


def table_lines(t: Table) -> tuple[list[str], list[bool]]:
    """The table as aligned monospaced lines (header, rule, rows) and which lines to emphasise."""
    rows = [tuple(_cut(c) for c in r) for r in t.text_rows()]
    allrows = [tuple(t.headers)] + rows
    widths = [max(len(r[i]) for r in allrows) for i in range(len(t.headers))]

    def line(row):
        return "  ".join(c.rjust(w) if j in t.numeric else c.ljust(w) for j, (c, w) in enumerate(zip(row, widths)))

    lines = [line(t.headers).rstrip(), "  ".join("-" * w for w in widths)] + [line(r).rstrip() for r in rows]
    emphasis = [False, False] + [i in t.highlight for i in range(len(rows))]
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
        if self.page is not None:
            self._footer(self.page)
            self.pdf.savefig(self.page)
            self.page = None

    def _footer(self, fig):
        fig.text(MARGIN / A4[0], 0.22 / A4[1], textwrap.shorten(self.footer, 150), fontsize=6, color="#57606a")
        fig.text(1 - MARGIN / A4[0], 0.22 / A4[1], f"page {self.number}", fontsize=6, color="#57606a", ha="right")

    def room(self, height: float):
        if self.page is None or self.y + height > A4[1] - MARGIN - FOOTER:
            self._new()

    def write(self, text: str, style: str = "text", size: float | None = None, family: str | None = None,
              weight: str | None = None, colour: str | None = None):
        s, w, fam, col, spacing = STYLES[style]
        size = size or s
        height = size * spacing / 72.0
        self.room(height)
        self.y += height
        self.page.text(MARGIN / A4[0], 1 - self.y / A4[1], text, fontsize=size, fontweight=weight or w,
                       family=family or fam, color=colour or col, va="baseline")

    def gap(self, inches: float = 0.08):
        self.y += inches

    def paragraph(self, text: str, style: str = "text"):
        width = WRAP.get(style, WRAP_TEXT)
        for line in textwrap.wrap(text, width) or [""]:
            self.write(line, style)
        self.gap()

    def table(self, t: Table):
        lines, emphasis = table_lines(t)
        usable = (A4[0] - 2 * MARGIN) * 72.0
        size = max(4.8, min(7.5, usable / (MONO_ADVANCE * max(len(x) for x in lines))))
        line_h = size * 1.3 / 72.0
        if t.caption:
            self.room(line_h * 4 + 0.2)
            self.paragraph(t.caption, "caption")
        head = lines[:2]
        for i, (line, bold) in enumerate(zip(lines, emphasis)):
            if i >= 2 and self.page is not None and self.y + line_h > A4[1] - MARGIN - FOOTER:
                self._new()
                for h in head:
                    self.write(h, size=size, family="monospace")
            self.write(line, size=size, family="monospace", weight="bold" if bold else "normal",
                       colour="#a52a1f" if bold else "#1b1f24")
        self.gap(0.14)

    def figures(self, figures: list[tuple[int, Figure]]):
        """Two figures a page, each scaled to the page width and captioned below."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure as MplFigure

        self.close()
        width = A4[0] - 2 * MARGIN
        slot = (A4[1] - 2 * MARGIN - FOOTER) / 2
        for start in range(0, len(figures), 2):
            page = MplFigure(figsize=A4)
            FigureCanvasAgg(page)
            self.number += 1
            for k, (number, fig) in enumerate(figures[start:start + 2]):
                w, h = fig.size
                height = min(width * h / w, slot - 0.55)
                top = MARGIN + k * slot
                sub = page.add_subfigure(page.add_gridspec(1, 1, left=MARGIN / A4[0], right=1 - MARGIN / A4[0],
                                                           top=1 - top / A4[1],
                                                           bottom=1 - (top + height) / A4[1])[0, 0])
                sub.set_layout_engine("constrained")
                fig.draw(into=sub)
                caption = textwrap.wrap(f"Figure {number}. {fig.caption}", 120)
                for j, line in enumerate(caption):
                    page.text(MARGIN / A4[0], 1 - (top + height + 0.18 + 0.14 * j) / A4[1], line, fontsize=7.5,
                              color="#444c56")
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
        pages.table(Table(("", ""), p.rows(), ""))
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
            pages.room(0.8)
            pages.paragraph(section.title, f"h{section.level}")
            for block in section.blocks:
                if isinstance(block, Table):
                    pages.table(block)
                elif isinstance(block, Paragraph):
                    pages.paragraph(block.text, block.kind)
        pages.close()
    return buf.getvalue()
