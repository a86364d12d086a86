"""Error analysis on hand-made rows (causes, confusion, slot errors, breakdowns) and from a real
results file through `wayframe report errors`."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers.datasets import seg
from tests.helpers.runs import written_run
from wayframe.cli import main
from wayframe.model.evaluation.runs import read_results
from wayframe.model.reports.errors import best_matches, breakdown, cause, confusion, length_bin, outcome, slot_errors


def row(gold, pred, *, success=False, failed_at=None, **extra):
    enc = lambda segs: [{"start": s.start, "end": s.end, "frame": str(s.frame)} for s in segs]  # noqa: E731
    base = {
        "instruction_id": "i1",
        "gold_segments": enc(gold),
        "pred_segments": enc(pred),
        "success": success,
        "failed_at": failed_at,
        "giver": "g1",
        "route": "R1",
        "area": "A",
        "tokens": ["w"] * 12,
    }
    return {**base, **extra}


GOLD = [seg(0, 4, "GHL1"), seg(5, 10, "EDR2")]


@pytest.mark.parametrize(
    "pred, expected",
    [
        ([seg(0, 2, "GHL1"), seg(2, 4, "GHL1"), seg(5, 10, "EDR2")], "segmentation: split segment"),
        ([seg(0, 10, "GHL1")], "segmentation: merged segments"),
        ([seg(0, 4, "GHL1")], "segmentation: missing segment"),
        ([], "segmentation: missing segment"),
        ([seg(0, 4, "GHL1"), seg(5, 10, "EDR2"), seg(10, 12, "EDSZ")], "segmentation: extra segment"),
        ([seg(0, 4, "GHL1"), seg(5, 9, "EDL2")], "one slot wrong: side"),
        ([seg(0, 3, "GHL1"), seg(6, 10, "EDR1")], "one slot wrong: ordinal"),
        ([seg(0, 4, "EDL1"), seg(5, 10, "EDR2")], "one frame wrong (several slots)"),
        ([seg(0, 4, "GHR1"), seg(5, 10, "EDR3")], "several frames wrong"),
        ([seg(1, 4, "GHL1"), seg(5, 10, "EDR2")], "frames right, still failed"),
    ],
)
def test_causes_by_hand(pred, expected):
    assert cause(GOLD, pred) == expected


def test_outcomes():
    assert outcome(row(GOLD, GOLD, success=True)) == "reached the goal"
    assert outcome(row(GOLD, [], failed_at=0)) == "infeasible frame"
    assert outcome(row(GOLD, [seg(0, 4, "GHR1")])) == "feasible but wrong place"


def test_confusion_over_overlapping_segments():
    rows = [
        row(GOLD, [seg(0, 2, "GHL1"), seg(2, 4, "GHR1"), seg(11, 12, "EDSZ")]),
        row([seg(0, 3, "EDSZ")], [seg(0, 3, "EDSZ")]),
    ]
    matrix, labels = confusion(rows)
    assert labels == ["GHL1", "GHR1", "EDR2", "EDSZ", "none"]
    at = lambda g, p: int(matrix[labels.index(g), labels.index(p)])  # noqa: E731
    assert at("GHL1", "GHL1") == 1 and at("GHL1", "GHR1") == 1  # the split gold segment: both halves
    assert at("EDR2", "none") == 1  # missed
    assert at("none", "EDSZ") == 1 and at("EDSZ", "EDSZ") == 1  # extra, and a correct one
    assert matrix.sum() == 5 and np.all(matrix[labels.index("GHR1")] == 0)


def test_slot_errors_use_the_best_overlapping_match():
    pred = [seg(0, 1, "GHR1"), seg(1, 4, "GHL2"), seg(5, 10, "EDL3")]
    assert best_matches(GOLD, pred) == [(GOLD[0], pred[1]), (GOLD[1], pred[2])]
    errs = slot_errors([row(GOLD, pred)])
    assert errs["ordinal"] == (2, 1, 2) and errs["side"] == (1, 0, 2)
    assert errs["action"] == (0, 0, 2) and errs["frame"] == (2, 1, 2)


def test_breakdown_by_length_and_actions():
    rows = [
        row(GOLD, GOLD, success=True, instruction_id="a", tokens=["w"] * 8),
        row(GOLD, [], instruction_id="b", tokens=["w"] * 25),
        row(GOLD[:1], [], instruction_id="c", tokens=["w"] * 9),
        row(GOLD[:1], GOLD[:1], success=True, instruction_id="d", tokens=["w"] * 45),
    ]
    other = {r["instruction_id"]: {**r, "success": True} for r in rows}
    t = breakdown(rows, other, "length", "x", "y")
    assert t.rows == (
        ("1-10 tokens", "2", "50.0", "100.0"),
        ("21-30 tokens", "1", "0.0", "100.0"),
        ("41+ tokens", "1", "100.0", "100.0"),
    )
    t = breakdown(rows, other, "actions", "x", "y")
    assert [r[:3] for r in t.rows] == [("1 action(s)", "2", "50.0"), ("2 action(s)", "2", "50.0")]
    assert length_bin(41) == "41+ tokens" and length_bin(10) == "1-10 tokens"


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    return written_run(tmp_path_factory.mktemp("run"))


def test_cli_report_errors_from_results(run_folder, tmp_path, capsys):
    out = tmp_path / "errors"
    code = main(
        [
            "report",
            "errors",
            str(run_folder / "results.parquet"),
            "--system",
            "fs-backend",
            "--against",
            "heuristic",
            "--out",
            str(out),
            "--limit",
            "2",
        ]
    )
    assert code == 0, capsys.readouterr().err
    md = (out / "errors.md").read_text()
    html = (out / "errors.html").read_text()
    assert "synthetic" in md and "## Frame confusion" in md and "## Per-slot error rates" in md
    for part in ("by giver", "by route", "by start area", "by length", "by actions", "Worst givers", "Worst routes"):
        assert part in md, part
    loaded = read_results(run_folder)
    rows = [r for r in loaded.table.to_pylist() if r["partition"] == "mixed"]
    ours = {r["instruction_id"]: r["success"] for r in rows if r["system"] == "fs-backend"}
    theirs = {r["instruction_id"]: r["success"] for r in rows if r["system"] == "heuristic"}
    n_wr = sum(not ours[i] and theirs[i] for i in ours)
    n_rw = sum(ours[i] and not theirs[i] for i in ours)
    assert f"## fs-backend wrong, heuristic right\n\n{n_wr} instruction(s)" in md
    assert f"## heuristic wrong, fs-backend right\n\n{n_rw} instruction(s)" in md
    shown = min(2, n_wr) + min(2, n_rw)
    assert md.count("Route of fs-backend:") == shown and md.count("Route of heuristic:") == shown
    assert md.count("\nText: ") == shown
    assert "data:image/png;base64," in html and "<pre>" in html and "src='http" not in html
    failed = sum(not v for v in ours.values())
    causes_rows = [
        line for line in md.splitlines() if line.startswith(("| segmentation", "| one ", "| several", "| frames right"))
    ]
    assert sum(int(line.split("|")[2]) for line in causes_rows) == failed  # one cause per failed instruction


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--system", "crf"], "--system crf: not in the results"),
        (["--against", "fs-backend"], "both fs-backend"),
        (["--partition", "weird"], "--partition weird"),
    ],
)
def test_cli_report_errors_user_errors(run_folder, tmp_path, capsys, argv, message):
    code = main(["report", "errors", str(run_folder), "--out", str(tmp_path / "e"), "--against", "heuristic", *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "e" / "errors.md").exists()


def test_cli_report_errors_on_a_foreign_file(tmp_path, capsys):
    bad = tmp_path / "results.parquet"
    bad.write_text("hello")
    assert main(["report", "errors", str(bad)]) == 2
    assert "not a readable Parquet file" in capsys.readouterr().err
