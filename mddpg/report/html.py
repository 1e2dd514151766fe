"""The report as one self-contained HTML page (``index.html``).

Styles are inline, figures embedded as base64 PNG (``data:`` URIs): the page loads nothing
from anywhere, so it can be mailed, archived or opened from a cluster's file system as it is.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from mddpg.report.document import Document, Figure, Section, Table, Text

CSS = """
body { font-family: -apple-system, "Segoe UI", "DejaVu Sans", Helvetica, Arial, sans-serif;
       margin: 0; color: #1d232a; background: #f6f7f9; line-height: 1.45; }
main { max-width: 1240px; margin: 0 auto; padding: 24px 32px 64px; background: #fff; }
h1 { font-size: 1.7em; margin: 0.2em 0 0.4em; }
h2 { font-size: 1.3em; margin-top: 2em; padding-bottom: 0.2em; border-bottom: 2px solid #d8dde3; }
h3 { font-size: 1.08em; margin-top: 1.5em; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 2px 16px;
           font-size: 0.9em; margin: 0 0 1em; }
dl.facts dt { color: #5b6673; } dl.facts dd { margin: 0; }
nav.toc { background: #f0f3f6; border-radius: 6px; padding: 10px 18px; font-size: 0.92em;
          display: inline-block; }
nav.toc ol { margin: 4px 0; padding-left: 22px; }
nav.toc ul { margin: 2px 0; padding-left: 18px; list-style: circle; }
a { color: #1f5fa8; text-decoration: none; } a:hover { text-decoration: underline; }
.scroll { overflow-x: auto; margin: 0.6em 0 1.2em; }
table { border-collapse: collapse; font-size: 0.86em; }
caption { text-align: left; font-weight: 600; padding: 4px 0; font-size: 1.05em; }
th, td { border: 1px solid #d8dde3; padding: 4px 8px; vertical-align: top; text-align: left; }
th { background: #eef1f4; position: sticky; top: 0; }
tbody tr:nth-child(even) td { background: #fafbfc; }
td[class^="v-"] { white-space: nowrap; }
td.v-supported { background: #d9f2de !important; color: #135c25; font-weight: 600; }
td.v-contradicted { background: #f9dcdc !important; color: #8a1c1c; font-weight: 600; }
td.v-inconclusive { background: #fdf0cf !important; color: #7a5400; font-weight: 600; }
td.v-not-run { background: #eceff2 !important; color: #5b6673; font-weight: 600; }
p.note { color: #5b6673; font-size: 0.88em; }
p.rule { background: #f0f3f6; border-left: 4px solid #1f5fa8; padding: 8px 12px;
         font-size: 0.92em; }
figure { margin: 1em 0 1.6em; } figure img { max-width: 100%; height: auto;
         border: 1px solid #e3e7eb; }
figcaption { font-size: 0.88em; color: #5b6673; margin-top: 4px; }
span.sub { color: #5b6673; font-size: 0.9em; }
code { background: #eef1f4; padding: 0 3px; border-radius: 3px; font-size: 0.92em; }
"""


def _inline(text: str) -> str:
    """Escaped text with `code` spans."""
    parts = re.split(r"`([^`]*)`", text)
    return "".join(
        f"<code>{html.escape(p)}</code>" if i % 2 else html.escape(p) for i, p in enumerate(parts)
    )


def _table(t: Table) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in t.columns)
    body = []
    for i, row in enumerate(t.rows):
        cells = []
        for j, cell in enumerate(row):
            cls = t.classes.get((i, j))
            attr = f' class="{cls}"' if cls else ""
            lines = [_inline(line) for line in cell.split("\n")]
            if j in t.sub and len(lines) > 1:
                lines = [lines[0], *(f'<span class="sub">{x}</span>' for x in lines[1:])]
            cells.append(f"<td{attr}>{'<br>'.join(lines)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    note = f'<p class="note">{_inline(t.note)}</p>' if t.note else ""
    return (
        f'<div class="scroll"><table id="{t.id}"><caption>{html.escape(t.title)}</caption>'
        f"<thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>{note}"
    )


def _figure(f: Figure) -> str:
    data = base64.b64encode(Path(f.path).read_bytes()).decode("ascii")
    alt = html.escape(f.caption, quote=True)
    return (
        f'<figure><img src="data:image/png;base64,{data}" alt="{alt}">'
        f"<figcaption>{_inline(f.caption)} ({html.escape(Path(f.path).name)})</figcaption>"
        "</figure>"
    )


def _block(b: Text | Table | Figure) -> str:
    if isinstance(b, Table):
        return _table(b)
    if isinstance(b, Figure):
        return _figure(b)
    return f'<p class="{b.kind}">{_inline(b.text)}</p>'


def _section(s: Section) -> str:
    tag = f"h{s.level}"
    return (
        f'<section id="{s.id}"><{tag}>{html.escape(s.title)}</{tag}>'
        + "".join(_block(b) for b in s.blocks)
        + "</section>"
    )


def _toc(sections: list[Section]) -> str:
    """Numbered top-level sections, each with its sub-sections in a nested list."""
    items: list[str] = []
    subs: list[str] = []

    def close() -> None:
        if subs and items:
            items[-1] = items[-1][: -len("</li>")] + "<ul>" + "".join(subs) + "</ul></li>"
        subs.clear()

    for s in sections:
        link = f'<a href="#{s.id}">{html.escape(s.title)}</a>'
        if s.level > 2:
            subs.append(f"<li>{link}</li>")
        else:
            close()
            items.append(f"<li>{link}</li>")
    close()
    return f'<nav class="toc"><strong>Contents</strong><ol>{"".join(items)}</ol></nav>'


def render(doc: Document) -> str:
    """The page's HTML text."""
    facts = "".join(f"<dt>{html.escape(k)}</dt><dd>{_inline(v)}</dd>" for k, v in doc.facts)
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{html.escape(doc.title)}</title><style>{CSS}</style></head><body><main>"
        f'<h1>{html.escape(doc.title)}</h1><dl class="facts">{facts}</dl>'
        f"{_toc(doc.sections)}"
        + "".join(_section(s) for s in doc.sections)
        + "</main></body></html>\n"
    )


def write(doc: Document, path: Path) -> Path:
    """``render(doc)`` into ``path``."""
    Path(path).write_text(render(doc), encoding="utf-8")
    return Path(path)
