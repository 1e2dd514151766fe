"""The report folder from synthetic runs: files, the page's structure (sections, the claims
table, embedded images, nothing loaded from outside), the Markdown and the CSV numbers."""

from __future__ import annotations

import csv
from html.parser import HTMLParser
from pathlib import Path

import pytest
import yaml

from mddpg.report.app import write_report
from mddpg.report.build import ReportSettings
from mddpg.report.stats import Bootstrap

from .runs import config, make_run

CLAIMS = {
    "metrics": {
        "final_steps": {"source": "train", "column": "steps", "better": "lower"},
        "test_steps": {"source": "eval", "column": "steps", "better": "lower"},
    },
    "claims": [
        {
            "id": "R1",
            "figure": "Fig. 7",
            "statement": "The fuzzy reward needs fewer steps.",
            "comparisons": [
                {
                    "metric": "final_steps",
                    "a": {"reward.kind": "fuzzy"},
                    "b": {"reward.kind": "time_force"},
                }
            ],
        },
        {
            "id": "R2",
            "statement": "Trained beats the P controller.",
            "traces": True,
            "comparisons": [
                {
                    "metric": "test_steps",
                    "where": {"reward.kind": "fuzzy"},
                    "a": {"policy": "mddpg"},
                    "b": {"policy": "p_controller"},
                }
            ],
        },
        {
            "id": "R3",
            "statement": "Something not run.",
            "comparisons": [
                {
                    "metric": "final_steps",
                    "a": {"reward.kind": "fuzzy"},
                    "b": {"reward.kind": "time"},
                }
            ],
        },
    ],
}


class Page(HTMLParser):
    """Tags, attributes and the text of every table cell of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.tables: dict[str, list[list[tuple[str, str]]]] = {}  # id -> rows of (class, text)
        self._table: str | None = None
        self._cell: list[str] | None = None
        self._cls = ""

    def handle_starttag(self, tag: str, attrs: list) -> None:
        a = dict(attrs)
        self.tags.append((tag, a))
        if tag == "table":
            self._table = a.get("id", "")
            self.tables[self._table] = []
        elif tag == "tr" and self._table is not None:
            self.tables[self._table].append([])
        elif tag in ("td", "th"):
            self._cell, self._cls = [], a.get("class", "") if tag == "td" else "th"

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None and self._table is not None:
            self.tables[self._table][-1].append((self._cls, "".join(self._cell).strip()))
            self._cell = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("runs")
    for seed in range(5):
        for reward, base in (("fuzzy", 15), ("time_force", 25)):
            cfg = config(seed=seed, **{"reward.kind": reward})
            make_run(root / "sweep" / f"{reward}_{seed}", cfg, steps=[base + seed] * 4)
    make_run(root / "sweep" / "cut", config(seed=9), steps=[30, 29], evals={})
    claims = root / "claims.yaml"
    claims.write_text(yaml.safe_dump(CLAIMS, sort_keys=False))
    out = root / "report"
    out.mkdir()
    (out / "curves_OLD.png").write_bytes(b"from an earlier report")
    settings = ReportSettings(
        runs=[root / "sweep"],
        claims=str(claims),
        last_n=2,
        window=2,
        bootstrap=Bootstrap(reps=200),
    )
    write_report(settings, out)
    return out


def rows(path: Path) -> list[dict]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_the_folder_holds_the_page_markdown_figures_and_csvs(report: Path) -> None:
    for name in (
        "index.html",
        "report.md",
        "claims.csv",
        "comparisons.csv",
        "variants.csv",
        "runs.csv",
        "final_performance.csv",
        "eval_tests.csv",
        "curves.csv",
        "curves_all.png",
        "curves_R1.png",
        "curves_R2.png",
    ):
        assert (report / name).is_file(), name
    assert not (report / "curves_R3.png").exists()  # not run: no variants to draw
    assert not (report / "curves_OLD.png").exists()  # an earlier report's figure is gone


def test_page_structure_claims_first_and_self_contained(report: Path) -> None:
    text = (report / "index.html").read_text()
    page = Page()
    page.feed(text)
    sections = [a["id"] for tag, a in page.tags if tag == "section"]
    assert sections[:3] == ["claims", "comparisons", "variants"]
    for wanted in ("final", "curves", "curves-R1", "tests", "traces", "runs", "method", "files"):
        assert wanted in sections
    toc = [a["href"] for tag, a in page.tags if tag == "a" and a.get("href", "").startswith("#")]
    assert toc == [f"#{s}" for s in sections]  # the table of contents lists every section
    claims = page.tables["claims-table"]
    header, *body = claims
    assert [c for _, c in header] == [
        "claim",
        "figure",
        "statement",
        "verdict",
        "evidence: d (> 0: a better) [95% CI]",
    ]
    assert [(r[0][1], r[3][1], r[3][0]) for r in body] == [
        ("R1", "supported", "v-supported"),
        ("R2", "supported", "v-supported"),
        ("R3", "not run", "v-not-run"),
    ]
    assert "d = 10.0 [" in body[0][4][1]
    images = [a for tag, a in page.tags if tag == "img"]
    assert len(images) == 3 and all(a["src"].startswith("data:image/png;base64,") for a in images)
    # nothing loaded from outside: no scripts, no linked files, no remote addresses
    assert not [t for t, a in page.tags if t in ("script", "link", "iframe")]
    assert all(a.get("src", "data:").startswith("data:") for _, a in page.tags)
    assert "http://" not in text and "https://" not in text
    traces = text[text.index('id="traces"') :]
    assert "no run with checkpoint.pt, no traces" in traces  # synthetic runs have none


def test_csv_numbers_are_the_hand_computed_ones(report: Path) -> None:
    (claim1, claim2, claim3) = rows(report / "claims.csv")
    assert (claim1["claim"], claim1["verdict"], claim1["supported"]) == ("R1", "supported", "1")
    assert claim3["verdict"] == "not run" and claim3["not_run"] == "1"
    comp = rows(report / "comparisons.csv")[0]
    # runs' steps 15..19 and 25..29: IQM 17 and 27, d = 27 - 17 (lower is better)
    assert (float(comp["a"]), float(comp["b"]), float(comp["diff"])) == (17.0, 27.0, 10.0)
    # the sides as the claim names them (before: overwritten by the estimates' columns)
    assert (comp["a_side"], comp["b_side"]) == ("reward.kind=fuzzy", "reward.kind=time_force")
    assert float(comp["diff_lo"]) > 0 and float(comp["poi"]) == 1.0 and comp["a_n"] == "5"
    variants = rows(report / "variants.csv")
    assert [(v["label"], v["runs"], v["seeds"]) for v in variants] == [
        ("reward=fuzzy", "5", "0 1 2 3 4"),
        ("reward=time_force", "5", "0 1 2 3 4"),
    ]
    final = {
        (r["variant"], r["source"], r["column"]): r for r in rows(report / "final_performance.csv")
    }
    assert float(final[("V1", "train", "steps")]["point"]) == 17.0
    assert float(final[("V1", "eval", "steps")]["point"]) == 17.0  # the synthetic tests: 17
    tests = rows(report / "eval_tests.csv")
    p_steps = [r for r in tests if r["policy"] == "p_controller" and r["column"] == "steps"]
    assert {float(r["point"]) for r in p_steps} == {20.0}
    assert {r["runs_all_success"] for r in tests} == {"5"}
    runs = {Path(r["path"]).name: r for r in rows(report / "runs.csv")}
    assert runs["cut"]["status"] == "skipped" and "interrupted" in runs["cut"]["reason"]
    assert runs["fuzzy_0"]["variant"] == "V1" and runs["fuzzy_0"]["eval_starts"] == "random"
    curves = rows(report / "curves.csv")
    first = [r for r in curves if r["variant"] == "V1" and r["metric"] == "steps"]
    assert [int(r["episode"]) for r in first] == [0, 1, 2, 3]
    assert float(first[0]["mean"]) == 17.0  # the mean over runs of 15..19


def test_markdown_has_the_same_claims_and_links_its_figures(report: Path) -> None:
    md = (report / "report.md").read_text()
    assert md.startswith("# MDDPG report")
    assert "| R1 | Fig. 7 | The fuzzy reward needs fewer steps. | **supported** |" in md
    assert "](curves_all.png)" in md and "Verdict rule." in md
    assert "- **version**: mddpg " in md and "- **machine**: " in md
    assert "skipped (see Runs)" in md
