"""`wayframe corpus ...`: synthesize the default corpus, print its statistics, validate data, import."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from wayframe.schema.printable import printable

_KNOB_HELP = {
    "ambiguity": "probability of leaving out a slot the map resolves ('the second right' for a door)",
    "noise": "multiplier on every giver's keyword typo rate",
    "verbosity": "multiplier on clauses that describe no action inside segments",
    "period_inside_rate": "fraction of segments with a sentence boundary inside",
    "non_action_rate": "scale of text outside segments (greetings, room numbers, sign-offs)",
    "paraphrase": "probability of drawing a phrasing from all paraphrases instead of the canonical one",
    "door_turns": "probability that a door on a side is said with a turn verb ('hang a right through the 2nd doorway')",
    "relative_counting": "probability that a count to 2 or 3 is relative or negated ('not this hall, the next')",
    "corrections": "probability per segment of a correction or restart ('turn left, sorry, right')",
    "terse": "probability per instruction (times the giver's terse habit) of elliptical text ('2nd door left')",
    "side_landmarks": "probability per segment of a landmark clause with a side word ('with the windows to your right')",
    "superlatives": "probability that a first/last ordinal is said 'closest', 'nearest', 'farthest', 'far'",
    "abbreviations": "probability per side word (times the giver's abbreviation habit) of 'L', 'rt', 'RHS'",
    "openings": "probability per instruction of leaving the start room first ('exit the room and turn left.')",
    "closings": "probability per instruction of a closing stop or wait clause ('... and stop', 'wait there')",
    "turn_and_go": "probability that a hall turn goes on in its clause ('turn left and walk down the hallway')",
    "side_halls": "multiplier on third side halls (GHL3, GHR3) as gold frames (0 = never)",
    "hall_goals": "probability per instruction of a goal in a hallway instead of the room ('... walk to the end of the hall')",
}


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "corpus",
        help="synthesize, inspect, validate and import corpora",
        description="Synthesize, inspect, validate and import corpora.",
    )
    sub = parser.add_subparsers(dest="corpus_command", metavar="SUBCOMMAND", required=True)

    syn = sub.add_parser(
        "synthesize",
        help="write a synthetic corpus (default: the bundled one, from seed 0)",
        description="Write a synthetic corpus: routes from the planner, text from giver styles. Without --out, "
        "the default configuration rewrites the bundled corpus (corpus/data/default). Defaults of every "
        "option are those of corpus.synthesize.SynthesisConfig (listed in docs/corpus.md).",
    )
    syn.add_argument("--seed", type=int, help="random seed (default 0)")
    syn.add_argument("--out", metavar="DIR", help="dataset folder to write (default: the bundled corpus)")
    syn.add_argument(
        "--map",
        metavar="MAP",
        help="map to synthesize on: start poses, areas and routes come from it (default: the bundled floor; needs --out)",
    )
    syn.add_argument("--instructions", type=int, metavar="N", help="number of instructions (default 840)")
    syn.add_argument("--givers", type=int, metavar="N", help="number of givers (default 40)")
    syn.add_argument("--start-poses", type=int, metavar="N", help="start poses (default 15)")
    syn.add_argument("--routes-per-start", type=int, metavar="N", help="goal rooms per start pose (default 3)")
    for knob, text in _KNOB_HELP.items():
        syn.add_argument(f"--{knob.replace('_', '-')}", type=float, metavar="X", help=text)
    syn.set_defaults(run=run_synthesize)

    stats = sub.add_parser(
        "stats",
        help="Table 1's columns and the corpus figures, next to the paper's",
        description="Statistics of a dataset next to the paper's corpus (Table 1, section 3).",
    )
    stats.add_argument(
        "dataset", nargs="?", metavar="DATASET", help="a dataset folder or NAME@vN (default: the bundled corpus)"
    )
    stats.set_defaults(run=run_stats)

    val = sub.add_parser(
        "validate",
        help="list every problem of a dataset, a table or a map",
        description="Validate a dataset folder, one Parquet table, or a map file/folder "
        "(the bundled corpus when PATH is omitted); prints every problem, one per line, "
        "and exits 1 when there are any.",
    )
    val.add_argument("path", nargs="?", metavar="PATH", help="what to check (default: the bundled corpus)")
    val.set_defaults(run=run_validate)

    imp = sub.add_parser("import", help="import instructions or annotations from other formats")
    add_import_arguments(imp)
    imp.set_defaults(run=run_import)


def run_synthesize(args: argparse.Namespace) -> int:
    import time
    from dataclasses import replace
    from pathlib import Path

    from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER, save_dataset
    from wayframe.corpus.synth.synthesize import PER_INSTRUCTION, SynthesisConfig, phenomenon_rates, synthesize
    from wayframe.schema.errors import WayframeError

    names = ("seed", "instructions", "givers", "start_poses", "routes_per_start", *_KNOB_HELP)
    config = replace(SynthesisConfig(), **{k: getattr(args, k) for k in names if getattr(args, k) is not None})
    out = DEFAULT_FOLDER if args.out is None else Path(args.out)
    if config != SynthesisConfig() and out.resolve() == DEFAULT_FOLDER.resolve():
        raise WayframeError(
            "corpus synthesize: a non-default configuration needs --out DIR other than the "
            "bundled corpus (it is written only from the default one)"
        )
    if Path(out).exists() and not Path(out).is_dir():
        raise WayframeError(f"corpus synthesize: --out {out}: is a file, not a dataset folder")
    graph = None
    if args.map is not None:
        from wayframe.corpus.world.floor import load_map

        if args.out is None:
            raise WayframeError(
                "corpus synthesize: --map needs --out DIR (the bundled corpus is made on the bundled floor)"
            )
        graph = load_map(args.map)
    t0 = time.perf_counter()
    result = synthesize(config, graph)
    folder = save_dataset(result.dataset, out)
    seconds = time.perf_counter() - t0
    ds = result.dataset
    print(
        f"wrote {len(ds.instructions)} instructions ({result.segments} segments, {len(result.routes)} routes, "
        f"{len(result.givers)} givers) to {folder} in {seconds:.1f}s"
    )
    print(f"content hash {ds.content_hash()}")
    rates = phenomenon_rates(result)
    per_instruction = ", ".join(f"{k} {v:.2f}" for k, v in rates.items() if k in PER_INSTRUCTION)
    per_segment = ", ".join(f"{k} {v:.3f}" for k, v in rates.items() if k not in PER_INSTRUCTION)
    print(f"per segment: {per_segment}")
    print(f"per instruction: {per_instruction}")
    return 0


def run_stats(args: argparse.Namespace) -> int:
    from wayframe.corpus.datasets.dataset import resolve_spec
    from wayframe.corpus.datasets.folder import read_checked
    from wayframe.corpus.datasets.stats import format_stats, table_stats

    folder = resolve_spec(args.dataset)
    # The two tables, checked column-wise (layout, references, gold follow-able): building the
    # Python objects of load_dataset took 20-40 s at 100,000 instructions.
    instructions, annotations, _ = read_checked(folder)
    title = (
        f"dataset {folder}: {instructions.num_rows} instructions\n"
        "paper = Shimizu & Haas (2009), Table 1 and section 3, on their own corpus\n"
    )
    print(format_stats(table_stats(instructions, annotations), title=title))
    return 0


def run_validate(args: argparse.Namespace) -> int:
    from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER
    from wayframe.corpus.datasets.validate import validate_path

    if args.path is None:
        args.path = str(DEFAULT_FOLDER)
    problems = validate_path(args.path)
    for problem in problems:
        print(printable(problem))
    if problems:
        print(f"{args.path}: {len(problems)} problem(s)", file=sys.stderr)
        return 1
    print(f"{args.path}: valid ({_describe(args.path)})")
    return 0


def _describe(path: str) -> str:
    """A few words on what a valid path holds, read from file metadata only."""
    from pathlib import Path

    import pyarrow.parquet as pq

    p = Path(path)
    if p.is_dir() and (p / "instructions.parquet").exists():
        n_i = pq.read_metadata(p / "instructions.parquet").num_rows
        n_a = pq.read_metadata(p / "annotations.parquet").num_rows
        n_m = len(list((p / "maps").glob("*.json"))) if (p / "maps").is_dir() else 0
        return f"dataset: {n_i} instructions, {n_a} annotations, {n_m} map file(s); every gold annotation follow-able"
    if p.suffix.lower() == ".parquet":
        return f"table: {pq.read_metadata(p).num_rows} rows"
    return "map"


def add_import_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of `wayframe corpus import`."""
    from wayframe.corpus.formats.importing import DEFAULT_WORKSPACE, FORMATS

    parser.add_argument(
        "file",
        metavar="FILE",
        help="the file to import (CoNLL, JSONL, raw CSV/JSONL, doccano JSONL, Label Studio JSON)",
    )
    parser.add_argument(
        "--format",
        choices=FORMATS,
        help="file format (default: from the suffix: .conll/.bio/.txt conll, .jsonl jsonl, .csv raw, .json labelstudio; "
        "doccano files need --format doccano)",
    )
    parser.add_argument(
        "--into",
        metavar="WORKSPACE",
        default=DEFAULT_WORKSPACE,
        help=f"workspace (dataset folder) to import into; created if missing (default: ./{DEFAULT_WORKSPACE})",
    )
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        "--strict", dest="skip_bad", action="store_false", help="import nothing when any record is bad (the default)"
    )
    mode.add_argument(
        "--skip-bad",
        dest="skip_bad",
        action="store_true",
        help="import the good records and write the bad ones to the rejects file",
    )
    parser.set_defaults(skip_bad=False)
    parser.add_argument(
        "--rejects", metavar="PATH", help="rejects file for --skip-bad (default: FILE.rejects.<ext> beside FILE)"
    )
    parser.add_argument(
        "--force", action="store_true", help="replace an existing rejects file (never the input or a workspace's file)"
    )
    parser.add_argument(
        "--map",
        dest="maps",
        action="append",
        default=[],
        metavar="MAP",
        help="a map file the records may name by its id (repeatable); the maps used are added to the "
        "workspace's maps/ (a workspace may hold instructions on several maps)",
    )


def run_import(args: argparse.Namespace) -> int:
    """Run `corpus import`; every bad record is printed to stderr (one line each)."""
    from wayframe.corpus.formats.importing import import_file

    result = import_file(
        args.file,
        args.into,
        fmt=args.format,
        skip_bad=args.skip_bad,
        rejects=args.rejects,
        force=args.force,
        maps=args.maps,
        report=lambda p: print(f"wayframe: {printable(p)}", file=sys.stderr),
    )
    made = " (new workspace)" if result.created_workspace else ""
    print(
        f"imported {result.instructions} instruction(s) and {result.annotations} annotation(s) "
        f"from {result.source} into {result.workspace}{made}"
    )
    if result.rejected:
        print(f"skipped {result.rejected} bad record(s); written to {result.rejects}")
    return 0
