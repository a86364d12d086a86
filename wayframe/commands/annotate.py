"""`wayframe annotate [WORKSPACE]`: the keyboard-only annotation UI, plus `--compact` to fold journals."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from wayframe.schema.errors import WayframeError
from wayframe.schema.printable import printable


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "annotate",
        help="segment instructions into action frames in the terminal UI (live model suggestions)",
        description=(
            "Open the annotation UI on WORKSPACE (default ./workspace; created from the bundled corpus and "
            "map when it does not exist). Every change is appended to journals/ANNOTATOR.jsonl and fsynced; "
            "quitting compacts the journals into annotations.parquet. Press ? in the UI for every key."
        ),
    )
    parser.add_argument(
        "workspace", nargs="?", default="workspace", metavar="WORKSPACE", help="workspace folder (default: ./workspace)"
    )
    parser.add_argument("--annotator", metavar="NAME", help="whose journal to write (default: the login name)")
    parser.add_argument(
        "--model",
        metavar="PATH",
        help="model file to start the suggestions from (default: the workspace's own model, "
        "WORKSPACE/model/online.npz, else the bundled fs-backend model)",
    )
    parser.add_argument(
        "--order",
        choices=("corpus", "uncertainty"),
        help="queue order (default: the last one used, else corpus); o switches it in the UI",
    )
    parser.add_argument(
        "--queue",
        metavar="FILE",
        help="annotate only the instructions of a queue file (JSON lines with an id), in its "
        "order; 'adjudication' opens the adjudication screen on WORKSPACE/queues/adjudication.jsonl from "
        "`dataset adjudicate` (each annotator's version side by side; the annotator defaults to adjudicator)",
    )
    parser.add_argument(
        "--practice",
        action="store_true",
        help="practice against the gold: annotate instructions that have gold without seeing it or suggestions, "
        "scored per instruction (kept in WORKSPACE/practice/, never gold)",
    )
    parser.add_argument(
        "--from",
        dest="source",
        metavar="DATASET",
        help="dataset folder or NAME@vN to create a new workspace from (default: the bundled corpus)",
    )
    parser.add_argument(
        "--compact", action="store_true", help="do not open the UI: fold every journal into the Parquet tables and exit"
    )
    parser.add_argument(
        "--new", action="store_true", help="create WORKSPACE (from the bundled corpus, or --from) if it does not exist"
    )
    parser.add_argument(
        "--repair",
        action="store_true",
        help="do not open the UI: move bad journal lines to WORKSPACE/quarantine/ and list them",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from wayframe.corpus.annotation.workspace import Workspace, compact, is_workspace

    if args.repair:
        return run_repair(args)
    if args.compact:
        if not is_workspace(args.workspace):
            raise WayframeError(f"{args.workspace}: not a workspace (no instructions.parquet)")
        result = compact(args.workspace)
        print(
            f"{args.workspace}: {result.rows} annotation rows written "
            f"({result.from_journals} from journals of {', '.join(result.annotators) or 'nobody'}); "
            f"{result.goals} goal(s) set"
        )
        for who, why in result.skipped.items():
            print(f"wayframe: {printable(who)}'s journal left out: {printable(why)} (fix: --repair)", file=sys.stderr)
        return 0

    from wayframe.annotate.app import AnnotateApp
    from wayframe.annotate.suggest import load_suggestion_model

    if args.model and not Path(args.model).is_file():
        raise WayframeError(f"--model {args.model}: no such model file")
    if not (sys.stdin.isatty() and sys.stdout.isatty()):
        raise WayframeError("wayframe annotate needs an interactive terminal (use --compact to fold journals)")
    if args.practice:
        return run_practice(args)
    only = read_queue_ids(args.queue, args.workspace) if args.queue else None
    adjudicating = args.queue == "adjudication"
    annotator = args.annotator or ("adjudicator" if adjudicating else None)
    ws = Workspace.open(args.workspace, annotator, create_from=args.source, create=args.new or None)
    try:
        review = None
        if adjudicating:
            from wayframe.annotate.review import Review

            review = Review(ws, only)
        app = AnnotateApp(
            ws,
            model_loader=lambda say: load_suggestion_model(args.model, say),
            order=args.order,
            only=only,
            review=review,
            resume_model=args.model is None,  # --model starts from that model, not the workspace's
        )
    except BaseException:
        ws.close(compact_now=False)
        raise
    try:
        app.run()
    finally:
        ws.close(compact_now=not (app.compacted_on_exit or app.unsaved))
    if app.unsaved:
        raise unsaved_error(app)
    return 0


def unsaved_error(app: Any) -> WayframeError:
    """The one line for edits the journal could not take by the time the UI quit."""
    from wayframe.annotate.session import reason_of

    journal = app.session.journal
    reason = f" ({reason_of(journal.error)})" if journal.error is not None else ""
    return WayframeError(
        f"{printable(str(journal.path))}: {app.unsaved} edit(s) not saved{reason}: the journal could not be written"
    )


def run_repair(args: argparse.Namespace) -> int:
    """`--repair`: move every bad journal line to WORKSPACE/quarantine/ and say which."""
    from wayframe.corpus.annotation.workspace import repair_journals

    results = repair_journals(args.workspace)
    for r in results:
        for number, reason in r.moved:
            print(f"{printable(r.annotator)} line {number}: {printable(reason)}")
        if r.moved:
            print(f"{printable(r.annotator)}: {len(r.moved)} bad line(s) moved to {r.quarantine}; {r.kept} kept")
    if not any(r.moved for r in results):
        print(f"{args.workspace}: every journal line is good ({sum(r.kept for r in results)} entries)")
    return 0


def run_practice(args: argparse.Namespace) -> int:
    """Practice mode: the gold hidden, no model, the practice journal; the score printed at the end."""
    from wayframe.annotate.app import AnnotateApp
    from wayframe.annotate.practice import open_practice

    if args.queue or args.source or args.model:
        raise WayframeError("--practice: works on the workspace's gold alone (no --queue, --from or --model)")
    ws = open_practice(args.workspace, args.annotator)
    try:
        app = AnnotateApp(ws, order=args.order, only=ws.practice_ids())
        ws.on_scored = lambda score: app.notify(score.describe(), title="practice")
        app.run()
    finally:
        ws.close(compact_now=False)
    if app.unsaved:
        raise unsaved_error(app)
    print(ws.report().summary())
    return 0


def read_queue_ids(spec: str, workspace: str) -> list[str]:
    """Instruction ids of a queue file (one JSON object with an `id` per line), in order."""
    import json

    path = Path(workspace) / "queues" / "adjudication.jsonl" if spec == "adjudication" else Path(spec)
    if not path.is_file():
        raise WayframeError(f"--queue {path}: no such file (run `wayframe dataset adjudicate` first?)")
    ids = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        try:
            ids.append(str(json.loads(line)["id"]))
        except (json.JSONDecodeError, KeyError, TypeError):
            raise WayframeError(f"{path}, line {number}: not a JSON object with an id") from None
    if not ids:
        raise WayframeError(f"{path}: the queue is empty (nothing to resolve)")
    return ids
