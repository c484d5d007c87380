"""A report as Markdown (GitHub-flavoured tables) that references PNG files written beside it,
ready to paste into a design-review document."""
from __future__ import annotations

import re
from collections.abc import Mapping

from .document import Figure, Paragraph, Report, Table

_PREFIX = {"fail": "> **Fails:** ", "pass": "> **Passes:** ", "note": "> "}


_LOOSE_UNDERSCORE = re.compile(r"(?<!\w)_|_(?!\w)")  # one that could open or close emphasis


def _text(text: str) -> str:
    """Plain text made inert: '*' and an underscore outside a word escaped (T_act stays)."""
    return _LOOSE_UNDERSCORE.sub(r"\\_", str(text).replace("*", "\\*"))


def _cell(text: str) -> str:
    return _text(text).replace("|", "\\|").replace("\n", " ")


def _table(t: Table) -> str:
    lines = []
    if t.caption:
        lines += [f"*{_cell(t.caption)}*", ""]
    lines.append("| " + " | ".join(_cell(h) or " " for h in t.headers) + " |")
    lines.append("|" + "|".join("---:" if j in t.numeric else "---" for j in range(len(t.headers))) + "|")
    for i, row in enumerate(t.text_rows()):
        strong = i in t.highlight or i in t.failing
        cells = [(f"**{_cell(c)}**" if strong and c else _cell(c)) for c in row]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _paragraph(p: Paragraph) -> str:
    return _PREFIX.get(p.kind, "") + _text(p.text)


def figure_files(report: Report) -> dict[str, str]:
    """Figure name -> the PNG file name beside the Markdown file."""
    return {f.name: f"{report.stem}-{f.name}.png" for f in report.figures()}


def render_markdown(report: Report, files: Mapping[str, str] | None = None) -> str:
    files = files or figure_files(report)
    out = [f"# {_text(report.title)}", "", "| | |", "|---|---|"]
    out += [f"| {_cell(k)} | {_cell(v)} |" for k, v in report.provenance.rows(solver=False)]
    out.append("")
    for p in report.summary:
        out += [_paragraph(p), ""]
    number = 0
    for section in report.sections:
        out += ["#" * section.level + " " + _text(section.title), ""]
        for block in section.blocks:
            if isinstance(block, Table):
                out += [_table(block), ""]
            elif isinstance(block, Figure):
                number += 1
                out += [f"![Figure {number}]({files[block.name]})", "",
                        f"*Figure {number}. {_text(block.caption)}*", ""]
            else:
                out += [_paragraph(block), ""]
    out += ["---", "", f"*{_text(report.provenance.line())}*", ""]
    return "\n".join(out)
