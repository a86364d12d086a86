"""`wayframe dataset ...`: versions (export, versions, show, diff, verify), agreement, adjudication,
annotators' progress, format conversion."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from wayframe.schema.printable import printable

DEFAULT_WORKSPACE = "workspace"


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "dataset",
        help="dataset versions, agreement, adjudication, format conversion",
        description="Freeze workspaces as immutable dataset versions (exports/NAME/vN), compare and verify "
        "them, measure agreement between annotators, adjudicate gold, convert between formats.",
    )
    sub = parser.add_subparsers(dest="dataset_command", metavar="SUBCOMMAND", required=True)
    roots = argparse.ArgumentParser(add_help=False)
    roots.add_argument("--exports", metavar="DIR", help="exports root (default: $WAYFRAME_EXPORTS, else ./exports)")

    p = sub.add_parser(
        "export",
        parents=[roots],
        help="freeze a workspace as the next version NAME@vN",
        description="Compact the workspace's journals and freeze its instructions, maps and "
        "annotations as exports/NAME/vN (Parquet, maps, manifest.json). Nothing is written "
        "when the content equals the latest version.",
    )
    p.add_argument(
        "workspace",
        nargs="?",
        default=DEFAULT_WORKSPACE,
        metavar="WORKSPACE",
        help=f"workspace or dataset folder (default: ./{DEFAULT_WORKSPACE})",
    )
    p.add_argument("--name", help="dataset name (default: the folder's name)")
    p.add_argument("--message", "-m", default="", help="what changed, kept in the manifest")
    p.set_defaults(run=run_export)

    p = sub.add_parser("versions", parents=[roots], help="list exported versions")
    p.add_argument("name", nargs="?", help="only this dataset")
    p.set_defaults(run=run_versions)

    p = sub.add_parser("show", parents=[roots], help="a version's manifest and Table 1 statistics")
    p.add_argument("spec", metavar="NAME@vN")
    p.add_argument("--json", action="store_true", help="print the manifest as JSON")
    p.set_defaults(run=run_show)

    p = sub.add_parser("diff", parents=[roots], help="instructions added, removed, re-annotated between two datasets")
    p.add_argument("a", metavar="OLD", help="NAME@vN or a dataset folder")
    p.add_argument("b", metavar="NEW", help="NAME@vN or a dataset folder")
    p.add_argument(
        "--limit", type=_count, default=50, metavar="N", help="list at most N items per section (default 50; 0: all)"
    )
    p.add_argument("--json", action="store_true", help="the whole difference as JSON")
    p.set_defaults(run=run_diff)

    p = sub.add_parser("verify", parents=[roots], help="recompute a version's hashes; name every changed file")
    p.add_argument("spec", metavar="NAME@vN")
    p.set_defaults(run=run_verify)

    p = sub.add_parser(
        "agreement",
        help="inter-annotator agreement of a workspace",
        description="For instructions finished (status done) by two or more annotators: segment "
        "F1 (exact, overlap), token Cohen's kappa (Fleiss' for 3+), Krippendorff's alpha per token and per "
        "frame slot, frame confusion, agreement on the reached destination; per pair and overall. Imported "
        "corpus gold (synth, real-gold, gold rows without a journal) is left out unless --include-imported.",
    )
    p.add_argument(
        "workspace",
        nargs="?",
        default=DEFAULT_WORKSPACE,
        metavar="WORKSPACE",
        help=f"workspace, dataset folder or NAME@vN (default: ./{DEFAULT_WORKSPACE})",
    )
    p.add_argument("--exports", metavar="DIR", help="exports root for NAME@vN")
    p.add_argument(
        "--include-adjudicator", action="store_true", help="count the adjudicator's annotations as an annotator's"
    )
    p.add_argument(
        "--include-imported",
        action="store_true",
        help="count imported corpus gold (synth, real-gold, gold without a journal) as an annotator, labelled (imported)",
    )
    p.add_argument("--json", action="store_true", help="the report as JSON (with the full confusion matrix)")
    p.set_defaults(run=run_agreement)

    p = sub.add_parser(
        "adjudicate",
        help="decide gold per instruction; queue the disagreements",
        description="For instructions finished by two or more annotators: the adjudicator's "
        "annotation wins, else the rule decides; the winner must reach the goal. Gold flags are "
        "written to annotations.parquet; the rest goes to WORKSPACE/queues/adjudication.jsonl, "
        "which the annotation UI opens as a queue.",
    )
    p.add_argument("workspace", nargs="?", default=DEFAULT_WORKSPACE, metavar="WORKSPACE")
    p.add_argument(
        "--rule",
        choices=("unanimous", "majority"),
        default="unanimous",
        help="unanimous (default): every annotator identical; majority: more than half",
    )
    p.add_argument(
        "--adjudicator",
        default="adjudicator",
        metavar="NAME",
        help="annotator whose annotation settles an instruction (default: adjudicator)",
    )
    p.add_argument("--queue", metavar="PATH", help="queue file (default: WORKSPACE/queues/adjudication.jsonl)")
    p.add_argument("--dry-run", action="store_true", help="report, write nothing")
    p.set_defaults(run=run_adjudicate)

    p = sub.add_parser(
        "progress",
        help="per annotator: done, in progress, skipped, flagged, rejected, today, seconds per instruction",
        description="Read the workspace's journals (current while annotators work) and print one line per annotator.",
    )
    p.add_argument("workspace", nargs="?", default=DEFAULT_WORKSPACE, metavar="WORKSPACE")
    p.add_argument("--json", action="store_true", help="the figures as JSON")
    p.set_defaults(run=run_progress)

    p = sub.add_parser(
        "convert",
        parents=[roots],
        help="write a dataset or file as conll, jsonl, raw CSV or parquet",
        description="SOURCE is NAME@vN, a dataset folder, or a CoNLL/JSONL/raw file. CoNLL and JSONL "
        "are lossless; raw CSV keeps only the instructions; parquet writes a dataset folder.",
    )
    p.add_argument("source", metavar="SOURCE")
    p.add_argument(
        "--to",
        required=True,
        choices=("conll", "jsonl", "raw", "parquet", "doccano", "labelstudio", "hf"),
        help="doccano: JSONL with character spans; labelstudio: tasks JSON; hf: a Parquet file for "
        "datasets.load_dataset('parquet', ...) with IOB2 tags as a ClassLabel sequence",
    )
    p.add_argument("--out", required=True, metavar="PATH", help="the file (or, --to parquet, folder) to create")
    p.add_argument(
        "--force", action="store_true", help="replace an existing --out file (never a workspace's or version's file)"
    )
    p.add_argument(
        "--format",
        choices=("conll", "jsonl", "raw", "doccano", "labelstudio"),
        help="format of a SOURCE file (default: from its suffix)",
    )
    p.set_defaults(run=run_convert)


def _count(text: str) -> int:
    """An argparse type: a whole number >= 0."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number >= 0")
    return value


def _pct(x: float) -> str:
    return "   n/a" if x != x else f"{100 * x:5.1f}%"


def run_export(args: argparse.Namespace) -> int:
    from wayframe.corpus.annotation.release import export_version

    r = export_version(args.workspace, name=args.name, message=args.message, root=args.exports)
    rows = r.manifest["rows"]
    if not r.created:
        print(f"no change since {r.spec} ({r.path}); nothing written")
        return 0
    print(f"exported {r.spec} to {r.path}")
    print(
        f"  {rows['instructions']} instructions, {rows['annotations']} annotations ({rows['gold']} gold), "
        f"{rows['maps']} map(s); parent {r.manifest['parent'] or '-'}"
    )
    print(f"  content hash {r.manifest['content_hash']}")
    return 0


def run_versions(args: argparse.Namespace) -> int:
    from wayframe.corpus.datasets.versions import check_name, exports_root, list_versions, resolve

    found = list_versions(args.exports, args.name and check_name(args.name))
    if not found and args.name:
        resolve(f"{args.name}@latest", args.exports)  # raises, naming the datasets that were exported
    if not found:
        print(f"no exported versions under {exports_root(args.exports)}")
        return 0
    width = max(len(v.spec) for v in found)
    print(f"{'version':<{width}}  {'created':<25}  {'instr':>7}  {'annot':>7}  {'gold':>7}  hash          message")
    for v in found:
        print(
            f"{printable(v.spec):<{width}}  {printable(v.created):<25}  {v.instructions:>7}  {v.annotations:>7}  "
            f"{v.gold:>7}  {printable(v.content_hash[:12])}  {printable(v.message)}"
        )
    return 0


def run_show(args: argparse.Namespace) -> int:
    from wayframe.corpus.datasets.stats import format_stats, table_stats
    from wayframe.corpus.datasets.versions import read_manifest, resolve
    from wayframe.corpus.store import read_table

    folder = resolve(args.spec, args.exports)
    m = read_manifest(folder)
    if args.json:
        print(json.dumps(m, indent=2, ensure_ascii=False))
        return 0
    rows = m["rows"]
    print(f"{printable(m['spec'])}  ({printable(folder)})")
    print(f"  created   {printable(m['created'])}   parent {printable(m.get('parent') or '-')}")
    print(f"  message   {printable(m.get('message') or '-')}")
    print(f"  wayframe  {m['wayframe_version']}   schema version {m['schema_version']}")
    print(
        f"  rows      {rows['instructions']} instructions, {rows['annotations']} annotations, "
        f"{rows['gold']} gold ({rows['gold_segments']} segments), {rows['maps']} map(s)"
    )
    print("  annotators " + ", ".join(f"{printable(k)} {printable(v)}" for k, v in m["annotators"].items()))
    print(f"  content   {m['content_hash']}  (versions.table_hash, not Dataset.content_hash)")
    print(
        "  files     "
        + "\n            ".join(f"{rel}  {e['bytes']:>10} B  {e['sha256'][:16]}" for rel, e in m["files"].items())
    )
    print()
    stats = table_stats(
        read_table(folder / "instructions.parquet", "instructions"),
        read_table(folder / "annotations.parquet", "annotations"),
    )
    print(format_stats(stats, title=f"{m['spec']}: Table 1 and corpus figures"))
    return 0


def _compact_if_workspace(spec: str) -> None:
    """Fold a live workspace's journals into its tables first, so that its latest edits count."""
    from pathlib import Path

    folder = Path(spec)
    if (folder / "journals").is_dir() and (folder / "instructions.parquet").is_file():
        from wayframe.corpus.annotation.workspace import compact

        compact(folder)


def run_diff(args: argparse.Namespace) -> int:
    from wayframe.corpus.datasets.versions import diff_datasets

    for spec in (args.a, args.b):
        _compact_if_workspace(spec)
    d = diff_datasets(args.a, args.b, args.exports)
    if args.json:
        print(json.dumps(d.to_dict(), indent=2, ensure_ascii=False))
        return 0
    limit = args.limit or None
    print(
        f"{args.a} -> {args.b}: {len(d.added)} added, {len(d.removed)} removed, {len(d.edited)} edited, "
        f"{len(d.reannotated)} annotation change(s)"
    )

    def section(title: str, lines: list[str]) -> None:
        if not lines:
            return
        print(f"{title}:")
        for line in lines[:limit]:
            print(f"  {printable(line)}")
        if limit is not None and len(lines) > limit:
            print(f"  ... and {len(lines) - limit} more (--limit 0 lists all)")

    section("added", list(d.added))
    section("removed", list(d.removed))
    section("edited", [f"{i}: {', '.join(f)}" for i, f in d.edited])
    section("re-annotated", [c.describe() for c in d.reannotated])
    return 0


def run_verify(args: argparse.Namespace) -> int:
    from wayframe.corpus.datasets.versions import verify_version

    r = verify_version(args.spec, args.exports)
    if r.ok:
        print(f"{r.spec}: ok, {r.checked} file(s) match the manifest")
        return 0
    for line in r.problems():
        print(printable(line), file=sys.stderr)
    print(f"{printable(r.spec)}: {len(r.problems())} problem(s): the version was changed after export")
    return 1


def run_agreement(args: argparse.Namespace) -> int:
    from pathlib import Path

    import pyarrow as pa
    import pyarrow.compute as pc

    from wayframe.corpus.annotation.agreement import agreement, imported_annotators
    from wayframe.corpus.datasets.folder import folder_maps
    from wayframe.corpus.datasets.versions import dataset_folder
    from wayframe.corpus.store import read_table

    folder = Path(dataset_folder(args.workspace, args.exports))
    _compact_if_workspace(str(folder))
    instructions = read_table(folder / "instructions.parquet", "instructions")
    annotations = read_table(folder / "annotations.parquet", "annotations")
    if not args.include_adjudicator:
        annotations = annotations.filter(pc.not_equal(annotations.column("annotator"), "adjudicator"))
    imported = imported_annotators(folder, annotations)
    left_out: list[str] = []
    if imported and not args.include_imported:
        left_out = sorted(imported)
        annotations = annotations.filter(
            pc.invert(pc.is_in(annotations.column("annotator"), value_set=pa.array(left_out, pa.string())))
        )
    report = agreement(instructions, annotations, folder_maps(folder), imported=imported)
    if args.json:
        data = report.to_dict()
        data["left_out_imported"] = left_out
        print(json.dumps(data, indent=2, ensure_ascii=False))
        return 0
    print(format_agreement(report, str(folder), left_out))
    return 0


def format_agreement(report: Any, where: str, left_out: list[str] | tuple[str, ...] = ()) -> str:
    finished = ", ".join(f"{report.label(k)} {v}" for k, v in sorted(report.counts.items())) or "none"
    lines = [
        f"agreement in {where}: {report.multi_annotated} instruction(s) finished by 2+ annotators "
        f"(finished per annotator: {finished})"
    ]
    if left_out:
        lines.append(f"imported corpus gold left out: {', '.join(left_out)} (--include-imported counts it)")
    if report.overall is None:
        lines.append("nothing to compare: no instruction has two finished annotations")
        return "\n".join(lines)
    names = [
        "overall" if p is report.overall else f"{report.label(p.a)} ~ {report.label(p.b)}"
        for p in (*report.pairs, report.overall)
    ]
    width = max(20, *(len(n) for n in names))
    head = (
        f"{'pair':<{width}} {'instr':>6} {'identical':>9} {'exact F1':>8} {'overlap F1':>10} {'kappa':>6} "
        f"{'alpha':>6} {'same dest':>9} {'both reach':>10}"
    )
    lines += ["", head]
    for name, p in zip(names, (*report.pairs, report.overall)):
        reach = p.both_reach_goal / p.with_goal if p.with_goal else float("nan")
        lines.append(
            f"{name:<{width}} {p.instructions:>6} {_pct(p.identical / p.instructions):>9} {_pct(p.exact_f1):>8} "
            f"{_pct(p.overlap_f1):>10} {p.kappa:>6.3f} {p.alpha:>6.3f} {_pct(p.destination_agreement):>9} {_pct(reach):>10}"
        )
    if report.alpha:
        slots = "  ".join(f"{k} {report.alpha[k]:.3f}" for k in report.alpha if k != "token")
        lines.append(
            f"\nKrippendorff's alpha over all annotators (nominal): token (IOB2 tag) {report.alpha['token']:.3f}; "
            f"per frame slot: {slots}"
        )
    if report.fleiss is not None:
        lines.append(
            f"\nFleiss' kappa over all annotators ({report.fleiss_instructions} instructions): {report.fleiss:.3f}"
        )
    conf = report.confusion
    off = [(int(conf.loc[r, c]), r, c) for r in conf.index for c in conf.columns if r != c and conf.loc[r, c]]
    if off:
        lines.append(
            "\nframe confusion between annotators (first of a pair -> second; '-' = no segment), most frequent:"
        )
        for n, r, c in sorted(off, key=lambda t: (-t[0], t[1], t[2]))[:15]:
            lines.append(f"  {r:>4} -> {c:<4} {n:>6}")
    return "\n".join(lines)


def run_adjudicate(args: argparse.Namespace) -> int:
    from wayframe.corpus.annotation.adjudicate import adjudicate_workspace

    result, queue = adjudicate_workspace(
        args.workspace, rule=args.rule, adjudicator=args.adjudicator, queue=args.queue, dry_run=args.dry_run
    )
    how: dict[str, int] = {}
    for d in result.decisions:
        how[d.how] = how.get(d.how, 0) + 1
    print(f"{result.considered} instruction(s) with 2+ finished annotations; rule {result.rule}")
    print(
        f"  gold decided: {len(result.decisions)} (" + ", ".join(f"{k} {v}" for k, v in sorted(how.items())) + ")"
        if result.decisions
        else "  gold decided: 0"
    )
    print(f"  to resolve:   {len(result.disagreements)}" + ("" if args.dry_run else f" -> {queue}"))
    if result.rejected:
        print(f"  rejected by the adjudicator (no gold, not queued): {len(result.rejected)}")
    print(f"  gold flags changed: {result.changed}" + (" (dry run: nothing written)" if args.dry_run else ""))
    for dis in result.disagreements[:10]:
        print(f"    {printable(dis.instruction_id)}: {printable(dis.reason)}")
    if len(result.disagreements) > 10:
        print(f"    ... and {len(result.disagreements) - 10} more in the queue")
    return 0


def run_convert(args: argparse.Namespace) -> int:
    from wayframe.corpus.formats.exporting import convert

    r = convert(args.source, args.out, args.to, source_format=args.format, root=args.exports, force=args.force)
    print(f"wrote {r.instructions} instruction(s) as {r.fmt} to {r.out}")
    if r.left_out:
        print(f"  left out {r.left_out} instruction(s) without a gold (or single) annotation to carry")
    return 0


def run_progress(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    import pyarrow.parquet as pq

    from wayframe.corpus.annotation.progress import format_progress, workspace_progress

    rows = workspace_progress(args.workspace)
    if args.json:
        print(json.dumps([asdict(r) for r in rows], indent=2))
        return 0
    total = pq.read_metadata(f"{args.workspace}/instructions.parquet").num_rows
    print(f"progress in {args.workspace} (from the journals)")
    print(format_progress(rows, total))
    return 0
