"""The report as a document: sections of text, tables and figures, rendered by
:mod:`mddpg.report.html` and :mod:`mddpg.report.markdown` alike, and how numbers are written."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from mddpg.report.stats import Estimate


@dataclass
class Text:
    """A paragraph; ``code`` spans between backticks are kept as code."""

    text: str
    kind: str = "p"  # p | note (smaller, grey) | rule (a boxed statement)


@dataclass
class Table:
    """A table as shown: header and rows of text (a cell's lines split at ``\\n``);
    ``classes`` marks cells (e.g. verdicts)."""

    id: str
    title: str
    columns: list[str]
    rows: list[list[str]]
    note: str = ""
    classes: dict[tuple[int, int], str] = field(default_factory=dict)  # (row, col) -> class
    sub: frozenset[int] = frozenset()  # columns whose lines after the first are small print


@dataclass
class Figure:
    """A PNG file of the report folder with its caption."""

    path: Path
    caption: str


Block = Text | Table | Figure


@dataclass
class Section:
    """A titled part of the document (``id``: its anchor)."""

    id: str
    title: str
    blocks: list[Block] = field(default_factory=list)
    level: int = 2  # 2: a part of the table of contents; 3: a sub-part


@dataclass
class Document:
    """Title, header facts (label, value) and sections."""

    title: str
    facts: list[tuple[str, str]]
    sections: list[Section]


def fmt(x: float) -> str:
    """A number in at most about four significant digits: ``17.2``, ``0.95``, ``1,234``."""
    if x is None or not math.isfinite(x):
        return "–"
    if x == 0:
        return "0"
    a = abs(x)
    if a >= 1000:
        return f"{x:,.0f}"
    if a >= 100:
        return f"{x:.0f}"
    if a >= 10:
        return f"{x:.1f}"
    if a >= 0.01:
        return f"{x:.3g}" if a < 1 else f"{x:.2f}"
    return f"{x:.2g}"


def fmt_ci(e: Estimate) -> str:
    """``17.2 [16.9, 17.5]``; ``–`` without runs."""
    if e.n == 0 and not math.isfinite(e.point):
        return "–"
    return f"{fmt(e.point)} [{fmt(e.lo)}, {fmt(e.hi)}]"


def fmt_ci_lines(e: Estimate) -> str:
    """``17.2\\n[16.9, 17.5]`` (the interval on a line of its own); ``–`` without runs."""
    text = fmt_ci(e)
    return text.replace(" [", "\n[", 1) if text != "–" else text
