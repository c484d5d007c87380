"""A report as one self-contained HTML page: CSS inline, figures as base64 SVG data: URIs (vector,
text drawn as paths: no fonts needed), no scripts, nothing from the network. Opens in any
browser, offline, and prints sharp.

``render_html`` gives the whole page; ``report_fragment`` the same content as a <div> with its
own scoped style, for Jupyter's ``_repr_html_`` (``result_html``, ``front_html``).
"""
from __future__ import annotations

import base64
from html import escape

from .document import Figure, Paragraph, Report, Table

CSS = """
.trenchopt-report { font-family: "DejaVu Sans", "Helvetica Neue", Arial, sans-serif; color: #1b1f24;
  line-height: 1.45; font-size: 14px; max-width: 1100px; margin: 0 auto; padding: 0 16px 32px; }
.trenchopt-report h1 { font-size: 22px; margin: 18px 0 6px; }
.trenchopt-report h2 { font-size: 18px; margin: 26px 0 8px; border-bottom: 2px solid #d0d7de; padding-bottom: 3px; }
.trenchopt-report h3 { font-size: 15px; margin: 20px 0 6px; }
.trenchopt-report p { margin: 6px 0; }
.trenchopt-report p.fail { border-left: 4px solid #c0392b; background: #fdf0ee; padding: 6px 10px; }
.trenchopt-report p.pass { border-left: 4px solid #2e8b57; background: #eef8f1; padding: 6px 10px; }
.trenchopt-report p.note { border-left: 4px solid #8c959f; background: #f6f8fa; padding: 6px 10px; }
.trenchopt-report table { border-collapse: collapse; margin: 8px 0 14px; font-size: 12.5px; }
.trenchopt-report caption { caption-side: top; text-align: left; font-weight: 600; padding: 2px 0 4px; }
.trenchopt-report th, .trenchopt-report td { border-bottom: 1px solid #e1e4e8; padding: 3px 8px;
  text-align: left; vertical-align: top; }
.trenchopt-report th { background: #f0f3f6; border-bottom: 1px solid #afb8c1; }
.trenchopt-report td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.trenchopt-report tr.hl td { background: #fff4d6; font-weight: 600; }
.trenchopt-report tr.fail td { background: #fde2dd; color: #8e1f14; font-weight: 600; }
.trenchopt-report table.provenance td:first-child { color: #57606a; }
.trenchopt-report table.provenance td { border: none; padding: 1px 10px 1px 0; }
.trenchopt-report figure { margin: 12px 0 18px; }
.trenchopt-report figure img { max-width: 100%; height: auto; border: 1px solid #e1e4e8; }
.trenchopt-report figcaption { font-size: 12.5px; color: #57606a; margin-top: 3px; }
.trenchopt-report footer { margin-top: 28px; font-size: 12px; color: #57606a; border-top: 1px solid #d0d7de;
  padding-top: 6px; }
.trenchopt-report nav ol { margin: 4px 0; padding-left: 22px; columns: 2; font-size: 13px; }
.trenchopt-report a { color: #0b5cad; text-decoration: none; }
@media print { .trenchopt-report { max-width: none; } .trenchopt-report figure { break-inside: avoid; } }
"""


def data_uri(svg: bytes) -> str:
    return "data:image/svg+xml;base64," + base64.b64encode(svg).decode("ascii")


def _table(t: Table) -> str:
    parts = ["<table>"]
    if t.caption:
        parts.append(f"<caption>{escape(t.caption)}</caption>")
    parts.append("<thead><tr>" + "".join(f"<th>{escape(h)}</th>" for h in t.headers) + "</tr></thead><tbody>")
    for i, row in enumerate(t.text_rows()):
        cls = ' class="fail"' if i in t.failing else ' class="hl"' if i in t.highlight else ""
        cells = "".join(f'<td class="num">{escape(c)}</td>' if j in t.numeric else f"<td>{escape(c)}</td>"
                        for j, c in enumerate(row))
        parts.append(f"<tr{cls}>{cells}</tr>")
    parts.append("</tbody></table>")
    return "\n".join(parts)


def _figure(f: Figure, number: int) -> str:
    caption = f"Figure {number}. {f.caption}"
    return (f'<figure id="fig-{escape(f.name)}"><img src="{data_uri(f.svg())}" alt="{escape(caption)}">'
            f"<figcaption>{escape(caption)}</figcaption></figure>")


def _paragraph(p: Paragraph) -> str:
    cls = f' class="{p.kind}"' if p.kind != "text" else ""
    return f"<p{cls}>{escape(p.text)}</p>"


def _body(report: Report, heading: str = "h1") -> str:
    parts = [f"<{heading}>{escape(report.title)}</{heading}>", '<table class="provenance"><tbody>']
    parts += [f"<tr><td>{escape(k)}</td><td>{escape(v)}</td></tr>" for k, v in report.provenance.rows(solver=False)]
    parts.append("</tbody></table>")
    parts += [_paragraph(p) for p in report.summary]
    toc = [(i, s) for i, s in enumerate(report.sections)]
    if len(toc) > 3:
        parts.append("<nav><ol>" + "".join(f'<li><a href="#s{i}">{escape(s.title)}</a></li>' for i, s in toc
                                           if s.level == 2) + "</ol></nav>")
    number = 0
    for i, section in enumerate(report.sections):
        tag = f"h{section.level}"
        parts.append(f'<section id="s{i}"><{tag}>{escape(section.title)}</{tag}>')
        for block in section.blocks:
            if isinstance(block, Table):
                parts.append(_table(block))
            elif isinstance(block, Figure):
                number += 1
                parts.append(_figure(block, number))
            else:
                parts.append(_paragraph(block))
        parts.append("</section>")
    parts.append(f"<footer>{escape(report.provenance.line())}</footer>")
    return "\n".join(parts)


def render_html(report: Report) -> str:
    """The whole report as a standalone HTML page."""
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<meta name=\"generator\" content=\"trenchopt {escape(report.provenance.version)}\">\n"
            f"<title>{escape(report.title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            f"<main class=\"trenchopt-report\">\n{_body(report)}\n</main>\n</body>\n</html>\n")


def report_fragment(report: Report) -> str:
    """The report as an HTML fragment (a <div> with its scoped style), for notebooks."""
    return f'<div class="trenchopt-report">\n<style>{CSS}</style>\n{_body(report, "h2")}\n</div>'


def result_html(result, **options) -> str:
    """``SizingResult._repr_html_``: the design report's tables and plots, inline."""
    from .design import design_report

    return report_fragment(design_report(result, **options))


def front_html(front, **options) -> str:
    """``Front._repr_html_``: the Pareto report's tables and plots, inline."""
    from .front import pareto_report

    return report_fragment(pareto_report(front, **options))
