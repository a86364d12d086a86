"""`wayframe report`: reports from a finished evaluation's results.parquet, without retraining."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("report", help="reports from an evaluation's results.parquet (no retraining)")
    sub = p.add_subparsers(dest="report_command", metavar="KIND", required=True)

    e = sub.add_parser(
        "errors",
        help="error analysis of one system against another",
        description="Frame confusion, per-slot error rates, failure categories, success by giver/route/start "
        "area/length/actions, the instructions one system gets wrong and the other right (with both "
        "routes drawn on the map), and the worst givers and routes. Writes errors.md and errors.html.",
    )
    e.add_argument("results", metavar="RESULTS", help="a results.parquet, or the report folder holding it")
    e.add_argument("--system", default="fs-backend", metavar="NAME", help="the system analysed (default fs-backend)")
    e.add_argument("--against", default="crf", metavar="NAME", help="the system compared with (default crf)")
    e.add_argument("--partition", default=None, metavar="P", help="partition to analyse (default mixed)")
    e.add_argument("--limit", type=int, default=8, metavar="N", help="instructions shown per contrast list (default 8)")
    e.add_argument("--out", default=None, metavar="DIR", help="output folder (default: beside RESULTS)")
    e.add_argument("--force", action="store_true", help="replace existing errors.md/errors.html")
    e.set_defaults(run=run_errors)

    b = sub.add_parser(
        "build",
        help="rebuild report.md/report.html from results.parquet",
        description="Recompute every table and plot of the evaluation report from a results.parquet "
        "(and learning_curve.parquet beside it, if any).",
    )
    b.add_argument("results", metavar="RESULTS", help="a results.parquet, or the report folder holding it")
    b.add_argument("--compare", default="crf:fs", metavar="A:B,...", help="pairs for the per-frame table")
    b.add_argument("--out", default=None, metavar="DIR", help="output folder (default: beside RESULTS)")
    b.add_argument("--force", action="store_true", help="replace existing report.md/report.html")
    b.set_defaults(run=run_build)


def _folder(results: str, out: str | None) -> tuple[Path, Path]:
    src = Path(results)
    base = src if src.is_dir() else src.parent
    return src, Path(out) if out else base


def run_errors(args: argparse.Namespace) -> int:
    from wayframe.model.evaluation.runs import read_results
    from wayframe.model.reports.errors import write_error_report
    from wayframe.schema.errors import WayframeError

    if args.limit < 0:
        raise WayframeError(f"--limit {args.limit}: must be 0 or more")
    src, out = _folder(args.results, args.out)
    loaded = read_results(src)
    md, page = write_error_report(
        loaded, out, args.system, args.against, args.partition, limit=args.limit, force=args.force
    )
    print(f"wrote {md} and {page}")
    return 0


def run_build(args: argparse.Namespace) -> int:
    from wayframe.commands.evaluate import parse_pairs
    from wayframe.model.evaluation.runs import LEARNING_FILE, read_results
    from wayframe.model.reports.evaluation_report import main_table_text, scores, write_evaluation_report

    src, out = _folder(args.results, args.out)
    loaded = read_results(src)
    curve_path = (src if src.is_dir() else src.parent) / LEARNING_FILE
    learning = read_results(curve_path).table if curve_path.exists() else None
    md, page = write_evaluation_report(
        out, loaded.table, loaded.info, learning=learning, pairs=parse_pairs(args.compare), force=args.force
    )
    print(main_table_text(scores(loaded.table)))
    print(f"wrote {md} and {page}")
    return 0
