"""The report as Markdown (``report.md``): the same sections as the page, figures linked by
their file names in the report folder."""

from __future__ import annotations

from pathlib import Path

from mddpg.report.document import Document, Figure, Section, Table, Text


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", "<br>")


def _table(t: Table) -> str:
    lines = [f"**{t.title}**", ""]
    lines.append("| " + " | ".join(_cell(c) for c in t.columns) + " |")
    lines.append("|" + "|".join("---" for _ in t.columns) + "|")
    for i, row in enumerate(t.rows):
        cells = []
        for j, c in enumerate(row):
            bold = (i, j) in t.classes and t.classes[(i, j)].startswith("v-")
            cells.append(f"**{_cell(c)}**" if bold and c else _cell(c))
        lines.append("| " + " | ".join(cells) + " |")
    if t.note:
        lines += ["", f"_{t.note}_"]
    return "\n".join(lines)


def _block(b: Text | Table | Figure) -> str:
    if isinstance(b, Table):
        return _table(b)
    if isinstance(b, Figure):
        return f"![{b.caption}]({Path(b.path).name})\n\n_{b.caption}_"
    if b.kind == "rule":
        return f"> {b.text}"
    if b.kind == "note":
        return f"_{b.text}_"
    return b.text


def _section(s: Section) -> str:
    heading = f'<a id="{s.id}"></a>\n\n' + "#" * s.level + f" {s.title}"
    return "\n\n".join([heading, *(_block(b) for b in s.blocks)])


def render(doc: Document) -> str:
    """The Markdown text."""
    facts = "\n".join(f"- **{k}**: {v}" for k, v in doc.facts)
    toc = "\n".join(("  " if s.level > 2 else "") + f"- [{s.title}](#{s.id})" for s in doc.sections)
    return "\n\n".join([f"# {doc.title}", facts, toc, *(_section(s) for s in doc.sections)]) + "\n"


def write(doc: Document, path: Path) -> Path:
    """``render(doc)`` into ``path``."""
    Path(path).write_text(render(doc), encoding="utf-8")
    return Path(path)
