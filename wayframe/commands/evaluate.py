"""`wayframe evaluate`: partitioned cross-validation of the systems and the evaluation report."""

from __future__ import annotations

import argparse
import dataclasses
import shlex
import sys
from datetime import UTC
from pathlib import Path

from wayframe.commands.train import SETTING_OPTIONS, settings_from


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="cross-validate systems on the mixed, giver and start partitions and write a report",
        description="Four-fold cross-validation of the chosen systems on each chosen partition. Writes "
        "results.parquet (one row per partition, fold, system and instruction), report.md and a "
        "self-contained report.html, and prints the main table. Figures are identical whatever "
        "--jobs is.",
    )
    p.add_argument(
        "--dataset",
        metavar="PATH|NAME@vN",
        default=None,
        help="a dataset folder or an exported version (default: the bundled corpus)",
    )
    p.add_argument("--systems", default="all", metavar="all|A,B,...", help="systems to evaluate (default all eight)")
    p.add_argument(
        "--partitions",
        default="mixed,giver,start",
        metavar="P,...",
        help="partitions among mixed, giver, start (default all three)",
    )
    p.add_argument("--folds", type=int, default=4, metavar="N", help="folds per partition (default 4)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the partitions and training (default 0)")
    p.add_argument(
        "--epochs",
        type=int,
        default=None,
        metavar="N",
        help="perceptron epochs of perceptron*, semimarkov, fs* (default 10)",
    )
    p.add_argument(
        "--max-iterations", type=int, default=None, metavar="N", help="L-BFGS iterations of crf* (default 100)"
    )
    p.add_argument("--c1", type=float, default=None, metavar="X", help="L1 coefficient of crf* (default 0)")
    p.add_argument("--c2", type=float, default=None, metavar="X", help="L2 coefficient of crf* (default 1)")
    p.add_argument(
        "--jobs", type=int, default=1, metavar="N", help="folds trained in parallel (default 1; -1 = all cores)"
    )
    p.add_argument(
        "--out", default=None, metavar="DIR", help="report folder (default exports/reports/<UTC timestamp>/)"
    )
    p.add_argument(
        "--learning-curve",
        action="store_true",
        help="also train on 10%%, 25%% and 50%% of each training fold (first partition) and plot the curve",
    )
    p.add_argument(
        "--compare",
        default="crf:fs",
        metavar="A:B,...",
        help="system pairs for the per-frame table (Table 2 layout; default crf:fs)",
    )
    p.set_defaults(run=run)


def parse_systems(text: str) -> tuple[str, ...]:
    from wayframe.model.systems.registry import SYSTEMS, system_spec

    if text.strip() == "all":
        return tuple(SYSTEMS)
    names = tuple(dict.fromkeys(s.strip() for s in text.split(",") if s.strip()))
    for n in names:
        system_spec(n)
    return names


def parse_pairs(text: str) -> tuple[tuple[str, str], ...]:
    from wayframe.model.systems.registry import system_spec
    from wayframe.schema.errors import WayframeError

    pairs = []
    for item in (x.strip() for x in text.split(",") if x.strip()):
        a, sep, b = item.partition(":")
        if not sep or not a or not b:
            raise WayframeError(f"--compare {item!r}: write pairs as A:B, e.g. crf:fs")
        system_spec(a)
        system_spec(b)
        pairs.append((a, b))
    return tuple(pairs)


def default_out(root: Path | None = None) -> Path:
    from datetime import datetime

    stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    return (root or Path("exports") / "reports") / stamp


def command_line(args: argparse.Namespace, out: Path) -> str:
    """The command as run (canonical option order), for the report."""
    parts = ["wayframe", "evaluate"]
    if args.dataset:
        parts += ["--dataset", args.dataset]
    parts += [
        "--systems",
        args.systems,
        "--partitions",
        args.partitions,
        "--folds",
        str(args.folds),
        "--seed",
        str(args.seed),
    ]
    for key, option in SETTING_OPTIONS.items():
        if getattr(args, key, None) is not None:
            parts += [option, str(getattr(args, key))]
    parts += ["--jobs", str(args.jobs)]
    if args.learning_curve:
        parts.append("--learning-curve")
    if args.compare != "crf:fs":
        parts += ["--compare", args.compare]
    parts += ["--out", str(out)]
    return " ".join(shlex.quote(p) for p in parts)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from wayframe.api import open_dataset
    from wayframe.estimators import estimator
    from wayframe.model.evaluation.runs import LEARNING_FRACTIONS, EvalConfig, plan_jobs
    from wayframe.model.reports.evaluation_report import main_table_text, scores, write_evaluation_report
    from wayframe.schema.errors import WayframeError
    from wayframe.scoring import cross_validate

    systems = parse_systems(args.systems)
    partitions = tuple(dict.fromkeys(p.strip() for p in args.partitions.split(",") if p.strip()))
    pairs = parse_pairs(args.compare)
    if args.jobs == 0:
        raise WayframeError("--jobs 0: give a positive number of workers, or -1 for all cores")
    out = Path(args.out) if args.out else default_out()
    if out.exists() and not out.is_dir():
        raise WayframeError(f"--out {out}: is a file, not a folder")
    if out.is_dir() and any(out.iterdir()):
        raise WayframeError(f"--out {out}: folder is not empty; choose a new one")
    given = settings_from(args, systems)
    chosen = []
    for s in systems:  # each setting option applies to the chosen systems that take it
        est = estimator(s)
        chosen.append(est.set_params(**{k: v for k, v in given.items() if k in est.get_params()}))
    learning = LEARNING_FRACTIONS if args.learning_curve else ()
    config = EvalConfig(
        systems,
        partitions,
        folds=args.folds,
        seed=args.seed,
        epochs=args.epochs,
        learning_fractions=learning,
        learning_partition=partitions[0] if partitions else "mixed",
    )
    config.check()
    dataset = open_dataset(args.dataset)
    n_jobs = len(plan_jobs(config))
    print(
        f"evaluating {len(systems)} system(s) x {len(partitions)} partition(s) x {args.folds} folds"
        f"{' + learning curve' if args.learning_curve else ''} on {len(dataset.examples())} instructions "
        f"({args.dataset or 'bundled corpus'}), {args.jobs} job(s)",
        flush=True,
    )
    with tqdm(total=n_jobs, unit="model", file=sys.stderr, dynamic_ncols=True) as bar:

        def progress(job) -> None:
            bar.set_postfix_str(f"{job.partition}/{job.system}/fold {job.fold + 1}", refresh=False)
            bar.update(1)

        result = cross_validate(
            chosen,
            dataset,
            partitions=partitions,
            folds=args.folds,
            seed=args.seed,
            jobs=args.jobs,
            epochs=args.epochs,
            learning_fractions=learning,
            progress=progress,
            source=args.dataset,
        )
    result = dataclasses.replace(result, info=dataclasses.replace(result.info, command=command_line(args, out)))
    result.write(out)
    md, page = write_evaluation_report(out, result.results, result.info, learning=result.learning, pairs=pairs)
    print(main_table_text(scores(result.results)))
    print(f"wrote {out / 'results.parquet'}, {md}, {page} ({result.info.seconds:.0f} s)")
    return 0
