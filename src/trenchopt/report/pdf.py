"""A report as a paged PDF document, laid out by ReportLab's Platypus: A4, a table of contents
and the PDF outline (bookmarks) from the section headings, "page N of M" on every page, tables
that flow across pages with their header repeated, cells that wrap (never cut), figures where
their text is.

Fonts: DejaVu Sans (matplotlib ships it; embedded as a subset), so every character a report uses
(θ, ≥, ³, ·, −) prints as written. Table text is 7.5 pt (7 pt for the widest tables), body text
9 pt. A table too wide for A4 portrait at that size goes on an A4 landscape page; a figure wider
than the portrait text column too (it keeps its drawn size, so its lettering stays readable).
Figures are PNG at print resolution (``document.FIGURE_DPI``).
"""
from __future__ import annotations

import contextlib
import functools
import io
from pathlib import Path
from xml.sax.saxutils import escape

from .document import Figure, Paragraph, Report, Table

MARGIN = 50.0  # points
FIGURE_CAPTION_ROOM = 60.0  # points kept below a figure for its caption
FONT, BOLD, ITALIC, BOLD_ITALIC = "DejaVuSans", "DejaVuSans-Bold", "DejaVuSans-Oblique", "DejaVuSans-BoldOblique"
TABLE_SIZES = (7.5, 7.0)  # points: the table font, then the fallback for the widest tables
CELL_PAD = 3.0  # points each side of a cell's text
TINTS = {"highlight": "#fff4d6", "failing": "#fde2dd", "header": "#e8ecf0"}
KINDS = {"fail": ("#8e1f14", "#fdf0ee", "#c0392b"), "pass": ("#1e6b40", "#eef8f1", "#2e8b57"),
         "note": ("#3d444d", "#f6f8fa", "#8c959f")}


@functools.lru_cache(maxsize=1)
def register_fonts() -> str:
    """Register DejaVu Sans (matplotlib's copy) with ReportLab; the family name."""
    import matplotlib
    from reportlab.lib.fonts import addMapping
    from reportlab.pdfbase import pdfmetrics
    from reportlab.pdfbase.ttfonts import TTFont

    root = Path(matplotlib.get_data_path()) / "fonts" / "ttf"
    for name in (FONT, BOLD, ITALIC, BOLD_ITALIC):
        pdfmetrics.registerFont(TTFont(name, str(root / f"{name}.ttf")))
    for bold, italic, name in ((0, 0, FONT), (1, 0, BOLD), (0, 1, ITALIC), (1, 1, BOLD_ITALIC)):
        addMapping(FONT, bold, italic, name)
    return FONT


@functools.lru_cache(maxsize=1)
def styles() -> dict:
    from reportlab.lib import colors
    from reportlab.lib.enums import TA_RIGHT
    from reportlab.lib.styles import ParagraphStyle

    register_fonts()
    body = ParagraphStyle("body", fontName=FONT, fontSize=9, leading=12, spaceAfter=4)
    out = {
        "body": body,
        "title": ParagraphStyle("title", parent=body, fontName=BOLD, fontSize=16, leading=20, spaceAfter=8),
        "h2": ParagraphStyle("h2", parent=body, fontName=BOLD, fontSize=13, leading=16, spaceBefore=10,
                             spaceAfter=5, keepWithNext=1),
        "h3": ParagraphStyle("h3", parent=body, fontName=BOLD, fontSize=11, leading=14, spaceBefore=8, spaceAfter=4,
                             keepWithNext=1),
        "h4": ParagraphStyle("h4", parent=body, fontName=BOLD, fontSize=10, leading=13, spaceBefore=6, spaceAfter=3,
                             keepWithNext=1),
        "caption": ParagraphStyle("caption", parent=body, fontName=BOLD, fontSize=8.5, leading=11, spaceBefore=4,
                                  spaceAfter=3, keepWithNext=1),
        "figcaption": ParagraphStyle("figcaption", parent=body, fontSize=8.5, leading=11, textColor="#444c56",
                                     spaceAfter=8),
        "toc0": ParagraphStyle("toc0", parent=body, fontSize=9.5, leading=13, leftIndent=10, firstLineIndent=-10),
        "toc1": ParagraphStyle("toc1", parent=body, fontSize=8.5, leading=11, leftIndent=24, firstLineIndent=-10),
        "toc2": ParagraphStyle("toc2", parent=body, fontSize=8, leading=10, leftIndent=38, firstLineIndent=-10),
    }
    for kind, (text, back, border) in KINDS.items():
        out[kind] = ParagraphStyle(kind, parent=body, textColor=text, backColor=back, borderColor=border,
                                   borderWidth=0.6, borderPadding=(4, 5, 4, 5), spaceBefore=5, spaceAfter=8,
                                   fontName=BOLD if kind == "fail" else FONT)
    for size in TABLE_SIZES:
        cell = ParagraphStyle(f"cell{size}", fontName=FONT, fontSize=size, leading=size * 1.25)
        out[("cell", size)] = cell
        out[("num", size)] = ParagraphStyle(f"num{size}", parent=cell, alignment=TA_RIGHT)
        out[("head", size)] = ParagraphStyle(f"head{size}", parent=cell, fontName=BOLD)
        out[("fail", size)] = ParagraphStyle(f"failcell{size}", parent=cell, fontName=BOLD,
                                             textColor=colors.HexColor("#8e1f14"))
        out[("failnum", size)] = ParagraphStyle(f"failnum{size}", parent=out[("fail", size)], alignment=TA_RIGHT)
        out[("bold", size)] = ParagraphStyle(f"boldcell{size}", parent=cell, fontName=BOLD)
        out[("boldnum", size)] = ParagraphStyle(f"boldnum{size}", parent=out[("bold", size)], alignment=TA_RIGHT)
    return out


def _markup(text: str) -> str:
    return escape(str(text)).replace("\n", "<br/>")


# -- tables ------------------------------------------------------------------------------------
def column_widths(t: Table, size: float, available: float) -> list[float] | None:
    """Widths that fit `available` points at font `size`: every column its natural width if that
    fits, else text columns wrapped (never below their longest word, numbers never wrapped);
    None if even that is too wide."""
    from reportlab.pdfbase.pdfmetrics import stringWidth

    rows = t.text_rows()
    fonts = [BOLD if i in t.highlight or i in t.failing else FONT for i in range(len(rows))]
    natural, minimum = [], []
    for j, head in enumerate(t.headers):
        cells = [(r[j], font) for r, font in zip(rows, fonts)]
        whole = [stringWidth(c, font, size) for c, font in cells] or [0.0]
        head_words = [stringWidth(w, BOLD, size) for w in head.split()] or [0.0]
        nat = max(max(whole), stringWidth(head, BOLD, size))
        if j in t.numeric:  # a number never wraps; its header may
            low = max(max(whole), max(head_words))
        else:
            low = max([stringWidth(w, font, size) for c, font in cells for w in c.split()] + head_words)
        natural.append(nat + 2 * CELL_PAD)
        minimum.append(min(low, nat) + 2 * CELL_PAD)
    if sum(natural) <= available:
        return natural
    if sum(minimum) > available:
        return None
    spare = available - sum(minimum)
    stretch = [n - m for n, m in zip(natural, minimum)]
    total = sum(stretch) or 1.0
    return [m + spare * s / total for m, s in zip(minimum, stretch)]


def table_layout(t: Table, portrait: float, landscape: float) -> tuple[str, float, list[float]]:
    """(orientation, font size, column widths) for table `t`: portrait if it fits there."""
    for orientation, available in (("portrait", portrait), ("landscape", landscape)):
        for size in TABLE_SIZES:
            widths = column_widths(t, size, available)
            if widths is not None:
                return orientation, size, widths
    size = TABLE_SIZES[-1]  # wider than a landscape page even wrapped: long words break (splitLongWords)
    n = len(t.headers)
    return "landscape", size, [landscape / n] * n


def table_flowable(t: Table, size: float, widths: list[float]):
    """The table as a ReportLab Table: a cell that fits its column is drawn as a string, one
    that does not as a wrapping Paragraph (text is never cut)."""
    from reportlab.lib import colors
    from reportlab.pdfbase.pdfmetrics import stringWidth
    from reportlab.platypus import Table as RLTable
    from reportlab.platypus import TableStyle

    st = styles()

    def cell(text, j, kind):
        font = BOLD if kind != "cell" else FONT
        if "\n" not in text and stringWidth(text, font, size) <= widths[j] - 2 * CELL_PAD + 1e-6:
            return text
        style = (f"{kind}num" if kind in ("fail", "bold") else "num") if j in t.numeric and kind != "head" else kind
        return _cell(text, st[(style, size)])

    data = [[cell(h, j, "head") for j, h in enumerate(t.headers)]]
    for i, row in enumerate(t.text_rows()):
        kind = "fail" if i in t.failing else "bold" if i in t.highlight else "cell"
        data.append([cell(c, j, kind) for j, c in enumerate(row)])
    commands = [("FONT", (0, 0), (-1, -1), FONT, size, size * 1.25), ("FONT", (0, 0), (-1, 0), BOLD, size, size * 1.25),
                *(("ALIGN", (j, 0), (j, -1), "RIGHT") for j in t.numeric),
                ("VALIGN", (0, 0), (-1, -1), "TOP"),
                ("LEFTPADDING", (0, 0), (-1, -1), CELL_PAD), ("RIGHTPADDING", (0, 0), (-1, -1), CELL_PAD),
                ("TOPPADDING", (0, 0), (-1, -1), 1.5), ("BOTTOMPADDING", (0, 0), (-1, -1), 1.5),
                ("BACKGROUND", (0, 0), (-1, 0), colors.HexColor(TINTS["header"])),
                ("LINEBELOW", (0, 0), (-1, 0), 0.6, colors.HexColor("#8c959f")),
                ("LINEBELOW", (0, 1), (-1, -1), 0.25, colors.HexColor("#d0d7de"))]
    for i in range(len(t.rows)):
        tint = TINTS["failing"] if i in t.failing else TINTS["highlight"] if i in t.highlight else None
        if tint:
            commands.append(("BACKGROUND", (0, i + 1), (-1, i + 1), colors.HexColor(tint)))
            commands.append(("FONT", (0, i + 1), (-1, i + 1), BOLD, size, size * 1.25))
        if i in t.failing:
            commands.append(("TEXTCOLOR", (0, i + 1), (-1, i + 1), colors.HexColor(KINDS["fail"][0])))
    return RLTable(data, colWidths=widths, repeatRows=1, hAlign="LEFT", style=TableStyle(commands))


def _cell(text: str, style):
    from reportlab.platypus import Paragraph as RLParagraph

    return RLParagraph(_markup(text), style)


# -- the document ------------------------------------------------------------------------------
def _document_class():
    from reportlab.platypus import BaseDocTemplate

    class Document(BaseDocTemplate):
        """Bookmarks and TOC entries from the headings; passes until the page count is stable."""

        total_pages = 0
        _stable = False

        def afterFlowable(self, flowable):
            heading = getattr(flowable, "bookmark", None)
            if heading is not None:
                level, text, key = heading
                self.canv.bookmarkPage(key)
                self.canv.addOutlineEntry(text, key, level=level, closed=level > 0)
                self.notify("TOCEntry", (level, text, self.page, key))

        def build(self, flowables, **kw):
            super().build(flowables, **kw)
            self._stable = self.page == self.total_pages
            self.total_pages = self.page

        def _allSatisfied(self):
            return super()._allSatisfied() and self._stable

    return Document


def _decorate(report: Report):
    """The page decoration: the report's title on top, provenance and 'page N of M' below."""
    p = report.provenance
    footer = f"trenchopt {p.version} · study '{p.study}' · hash {p.study_hash} · {p.date}"

    def draw(canvas, doc):
        width, height = canvas._pagesize
        canvas.saveState()
        canvas.setFont(FONT, 7)
        canvas.setFillColorRGB(0.34, 0.38, 0.42)
        canvas.drawString(MARGIN, height - MARGIN + 18, report.title[:140])
        canvas.drawString(MARGIN, MARGIN - 24, footer[:150])
        canvas.drawRightString(width - MARGIN, MARGIN - 24, f"page {doc.page} of {doc.total_pages or '?'}")
        canvas.restoreState()

    return draw


def _heading(text: str, level: int, key: str):
    """A heading paragraph that becomes a bookmark and a TOC entry (outline level `level`)."""
    from reportlab.platypus import Paragraph as RLParagraph

    style = styles()[f"h{min(level + 2, 4)}"]
    para = RLParagraph(_markup(text), style)
    para.bookmark = (level, text, key)
    return para


class _Story:
    """The flowables of the document: a table or figure too wide for A4 portrait goes on a
    landscape page, the next one that fits portrait back on a portrait page."""

    def __init__(self, portrait: float, landscape: float):
        self.items: list = []
        self.portrait, self.landscape = portrait, landscape
        self.orientation = "portrait"

    def orient(self, orientation: str):
        from reportlab.platypus import NextPageTemplate, PageBreak

        if orientation != self.orientation:
            self.items += [NextPageTemplate(orientation), PageBreak()]
            self.orientation = orientation

    def add(self, *flowables):
        self.items += flowables

    def table(self, t: Table):
        from reportlab.platypus import Paragraph as RLParagraph

        orientation, size, widths = table_layout(t, self.portrait, self.landscape)
        self.orient(orientation)
        caption = [RLParagraph(_markup(t.caption), styles()["caption"])] if t.caption else []
        self.add(*caption, table_flowable(t, size, widths))

    def figure(self, f: Figure, number: int):
        from reportlab.lib.units import inch
        from reportlab.platypus import Image
        from reportlab.platypus import Paragraph as RLParagraph

        width, height = f.size[0] * inch, f.size[1] * inch
        self.orient("landscape" if width > self.portrait * 1.02 else "portrait")
        column = self.landscape if self.orientation == "landscape" else self.portrait
        tall = self.portrait if self.orientation == "landscape" else self.landscape  # the frame's height
        scale = min(1.0, column / width, (tall - FIGURE_CAPTION_ROOM) / height)  # a figure never taller than a page
        image = Image(io.BytesIO(f.png()), width=width * scale, height=height * scale, hAlign="LEFT")
        image.keepWithNext = 1  # with its caption; a heading before it keeps with both
        self.add(image, RLParagraph(_markup(f"Figure {number}. {f.caption}"), styles()["figcaption"]))


def render_pdf(report: Report) -> bytes:
    """The report as PDF bytes (written to a file by ``report.files``, atomically)."""
    from reportlab.lib.pagesizes import A4, landscape
    from reportlab.platypus import Frame, PageTemplate, Spacer
    from reportlab.platypus import Paragraph as RLParagraph
    from reportlab.platypus import Table as RLTable
    from reportlab.platypus import TableStyle
    from reportlab.platypus.tableofcontents import TableOfContents

    st = styles()
    p = report.provenance
    buf = io.BytesIO()
    Document = _document_class()
    doc = Document(buf, pagesize=A4, leftMargin=MARGIN, rightMargin=MARGIN, topMargin=MARGIN, bottomMargin=MARGIN,
                   title=report.title, author=f"trenchopt {p.version}", creator=f"trenchopt {p.version}",
                   subject=f"study '{p.study}', hash {p.study_hash}, {p.date}",
                   keywords=f"trenchopt {p.version}; study hash {p.study_hash}; {p.date}")
    decorate = _decorate(report)
    pages = []
    for name, size in (("portrait", A4), ("landscape", landscape(A4))):
        frame = Frame(MARGIN, MARGIN, size[0] - 2 * MARGIN, size[1] - 2 * MARGIN, id=name, leftPadding=0,
                      rightPadding=0, topPadding=0, bottomPadding=0)
        pages.append(PageTemplate(id=name, frames=[frame], pagesize=size, onPage=decorate))
    doc.addPageTemplates(pages)
    story = _Story(A4[0] - 2 * MARGIN, landscape(A4)[0] - 2 * MARGIN)

    story.add(RLParagraph(_markup(report.title), st["title"]))
    rows = [[_cell(k, st[("head", 7.5)]), _cell(v, st[("cell", 7.5)])] for k, v in p.rows(solver=False)]
    story.add(RLTable(rows, colWidths=[110, story.portrait - 110], hAlign="LEFT",
                      style=TableStyle([("VALIGN", (0, 0), (-1, -1), "TOP"), ("TOPPADDING", (0, 0), (-1, -1), 1),
                                        ("BOTTOMPADDING", (0, 0), (-1, -1), 1)])), Spacer(1, 8))
    for para in report.summary:
        story.add(RLParagraph(_markup(para.text), st.get(para.kind, st["body"])))
    toc = TableOfContents(levelStyles=[st["toc0"], st["toc1"], st["toc2"]], dotsMinLevel=0)
    story.add(RLParagraph("Contents", st["h2"]), toc)
    number = 0
    for i, section in enumerate(report.sections):
        if section.level == 2:
            story.orient("portrait")
        story.add(_heading(section.title, section.level - 2, f"s{i}"))
        for block in section.blocks:
            if isinstance(block, Table):
                story.table(block)
            elif isinstance(block, Figure):
                number += 1
                story.figure(block, number)
            elif isinstance(block, Paragraph):
                story.add(RLParagraph(_markup(block.text), st.get(block.kind, st["body"])))
    story.add(Spacer(1, 8), RLParagraph(_markup(p.line()), st[("cell", 7.5)]))  # the statistics, as in HTML and Markdown
    with _binary_streams():
        doc.multiBuild(story.items)
    return buf.getvalue()


@contextlib.contextmanager
def _binary_streams():
    """Streams written as binary (Flate only), not ASCII85 on top: ReportLab's pure-Python
    ASCII85 encoder was half the time of a report with figures. Restored after the build."""
    from reportlab import rl_config

    old = rl_config.useA85
    rl_config.useA85 = 0
    try:
        yield
    finally:
        rl_config.useA85 = old
