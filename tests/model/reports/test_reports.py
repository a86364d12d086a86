"""The evaluation report: tables recomputed from the rows, the paper's figures beside ours, a
self-contained HTML page, deterministic output, and `wayframe report build` from results alone."""

from __future__ import annotations

import re
from itertools import combinations

import numpy as np
import pytest

from tests.helpers.runs import small_run, written_run
from wayframe.cli import main
from wayframe.model.evaluation.metrics import exact_counts, overlap_counts, total
from wayframe.model.evaluation.runs import read_results
from wayframe.model.evaluation.significance import compare
from wayframe.model.reports.document import Figure, Table, to_html, to_markdown
from wayframe.model.reports.evaluation_report import (
    PAPER_TABLE3,
    PAPER_TABLE4,
    build_sections,
    main_table_text,
    pct,
    rows_by,
    scores,
    table3,
    write_evaluation_report,
)


@pytest.fixture(scope="module")
def run():
    return small_run()


def _tables(sections) -> list[Table]:
    return [b for s in sections for b in s.blocks if isinstance(b, Table)]


def test_table3_rows_are_the_pooled_figures_with_the_paper_beside(run):
    groups = rows_by(run.results)
    sc = scores(run.results)
    t = table3("mixed", ["heuristic", "perceptron", "fs-backend"], sc)
    by_system = {r[0]: r for r in t.rows}
    for system in ("heuristic", "perceptron", "fs-backend"):
        rows = groups[("mixed", system)]
        gold = [[(s["start"], s["end"], s["frame"]) for s in r["gold_segments"]] for r in rows]
        assert len(gold) == 96
        from wayframe.model.evaluation.runs import segments_of

        ex = total(exact_counts(segments_of(r["gold_segments"]), segments_of(r["pred_segments"])) for r in rows)
        ov = total(overlap_counts(segments_of(r["gold_segments"]), segments_of(r["pred_segments"])) for r in rows)
        ok = sum(r["success"] for r in rows)
        row = by_system[system]
        assert row[1:4] == (pct(ex.precision), pct(ex.recall), pct(ex.f1))
        assert row[5:8] == (pct(ov.precision), pct(ov.recall), pct(ov.f1))
        assert row[9] == f"{pct(ok / 96)} ({ok}/96)"
        assert row[10] == f"{PAPER_TABLE3[system][2]:.1f}"
    # on the giver partition only fs-backend has a paper figure (Table 4)
    giver = {r[0]: r for r in table3("giver", ["heuristic", "fs-backend"], sc).rows}
    assert giver["heuristic"][10] == "–" and giver["fs-backend"][10] == f"{PAPER_TABLE4['giver'][6]:.1f}"


def test_report_sections_cover_the_issue(run):
    sections = build_sections(run.results, run.info, learning=run.learning, pairs=(("perceptron", "fs-backend"),))
    titles = [s.title for s in sections]
    for part in ("Mixed", "giver", "Start position"):
        assert any(part in t and t.startswith("Overall results") for t in titles), part
    for t in (
        "Frame-Segment w/ Backend across partitions",
        "Results by frame",
        "Significance",
        "Spread over folds",
        "Plots",
        "Learning curve",
        "Timings",
    ):
        assert t in titles
    md = to_markdown("r", sections)
    assert "The corpus is synthetic" in md and "paper's own corpus" in md
    assert "perceptron → fs-backend" in md
    figures = [b for s in sections for b in s.blocks if isinstance(b, Figure)]
    assert {f.name for f in figures} == {"follow_through", "per_frame_f1", "confusion", "learning_curve"}
    assert all(f.png.startswith(b"\x89PNG") for f in figures)


def test_significance_rows_match_the_tests(run):
    sc = scores(run.results)
    sections = build_sections(run.results, run.info)
    sig = [t for t in _tables(sections) if t.caption.startswith("Per-instruction follow-through, Mixed")][0]
    systems = ["heuristic", "perceptron", "fs-backend"]
    assert [r[0] for r in sig.rows] == [f"{a} vs {b}" for a, b in combinations(systems, 2)]
    for r, (a, b) in zip(sig.rows, combinations(systems, 2)):
        res = compare(sc[("mixed", a)].success, sc[("mixed", b)].success)
        assert (int(r[3]), int(r[4])) == (res.a_only, res.b_only)
        assert r[8] == ("yes" if res.t_p < 0.05 else "no")
        assert r[9] == "significant"  # the paper: pairs not singled out are significant


def test_spread_over_folds(run):
    sc = scores(run.results)
    sp = [
        t
        for t in _tables(build_sections(run.results, run.info))
        if t.caption.startswith("Follow-through per test fold, Mixed")
    ][0]
    row = {r[0]: r for r in sp.rows}["perceptron"]
    rates = np.array(sc[("mixed", "perceptron")].fold_rates)
    assert len(rates) == 4
    assert row[5] == pct(rates.mean()) and row[6] == pct(np.std(rates, ddof=1))


def test_learning_curve_table_grows_with_training_size(run):
    sections = build_sections(run.results, run.info, learning=run.learning)
    t = [t for t in _tables(sections) if t.caption.startswith("Follow-through (%) by share")][0]
    assert t.header == ("system", "25%", "100%")
    sizes = [[float(re.search(r"n=(\d+)", c).group(1)) for c in r[1:]] for r in t.rows]
    assert all(a < b for a, b in sizes)


def test_html_is_self_contained_and_output_is_deterministic(run, tmp_path):
    md1, html1 = write_evaluation_report(tmp_path / "a", run.results, run.info, learning=run.learning)
    md2, html2 = write_evaluation_report(tmp_path / "b", run.results, run.info, learning=run.learning)
    assert md1.read_text() == md2.read_text() and html1.read_bytes() == html2.read_bytes()
    page = html1.read_text()
    assert page.count("data:image/png;base64,") == 4
    assert not re.search(r"""(src|href)=['"](?!data:)""", page)  # nothing fetched from elsewhere
    assert "<table>" in page and "The corpus is synthetic" in page
    assert sorted(p.name for p in (tmp_path / "a" / "plots").iterdir()) == [
        "confusion.png",
        "follow_through.png",
        "learning_curve.png",
        "per_frame_f1.png",
    ]


def test_html_escapes_text():
    from wayframe.model.reports.document import Section, table

    page = to_html("t", [Section("s").add("<b>x</b> & `y`", table(["<a>"], [["<script>"]]))])
    assert "<script>" not in page and "&lt;script&gt;" in page and "<code>y</code>" in page


def test_main_table_text(run):
    text = main_table_text(scores(run.results))
    lines = text.splitlines()
    assert lines[0] == "Mixed partition" and "Instruction giver partition" in lines
    fs = [line for line in lines if line.strip().startswith("fs-backend")]
    assert len(fs) == 3 and fs[0].split()[-1] == "88.1" and fs[2].split()[-1] == "80.0"


def test_cli_report_build_reproduces_the_report(tmp_path, capsys):
    folder = written_run(tmp_path / "run")
    loaded = read_results(folder)
    write_evaluation_report(
        tmp_path / "direct", loaded.table, loaded.info, learning=read_results(folder / "learning_curve.parquet").table
    )
    assert main(["report", "build", str(folder), "--out", str(tmp_path / "rebuilt")]) == 0
    assert "Mixed partition" in capsys.readouterr().out
    assert (tmp_path / "rebuilt" / "report.md").read_text() == (tmp_path / "direct" / "report.md").read_text()


def test_learning_curve_rows_in_spec_order(run):
    from wayframe.model.reports.evaluation_report import learning_points

    assert list(learning_points(run.learning, run.results, "mixed")) == ["heuristic", "perceptron", "fs-backend"]
