"""`wayframe evaluate`: partitioned cross-validation of the systems and the evaluation report."""

from __future__ import annotations

import argparse
import dataclasses
import shlex
import sys
from datetime import UTC
from pathlib import Path
from typing import TYPE_CHECKING

from wayframe.commands.train import SETTING_OPTIONS, settings_from
from wayframe.model.systems.settings import DEFAULT_EPOCHS

if TYPE_CHECKING:
    from wayframe.model.evaluation.runs import EvalResult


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
        action="append",
        default=None,
        help="a dataset folder or an exported version to train on (default: the bundled corpus); give it "
        "more than once to train on the union (instruction ids must not clash)",
    )
    p.add_argument(
        "--test",
        metavar="PATH|NAME@vN",
        default=None,
        help="held-out evaluation: train each system once on --dataset and score it on this dataset "
        "(no cross-validation unless --partitions is given too)",
    )
    p.add_argument(
        "--model",
        metavar="FILE",
        default=None,
        help="with --test: score this saved model as it is (nothing is trained)",
    )
    p.add_argument("--systems", default="all", metavar="all|A,B,...", help="systems to evaluate (default all eight)")
    p.add_argument(
        "--partitions",
        default=None,
        metavar="P,...",
        help="partitions among mixed, giver, start, building (default mixed,giver,start; none with --test)",
    )
    p.add_argument(
        "--folds",
        type=int,
        default=None,
        metavar="N",
        help="folds per partition (default 4; for --partitions building alone, the number of maps: "
        "the building partition has one fold per map)",
    )
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the partitions and training (default 0)")
    p.add_argument(
        "--epochs",
        type=int,
        default=None,
        metavar="N",
        help=f"perceptron epochs of perceptron*, semimarkov, fs* (default {DEFAULT_EPOCHS})",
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
        "--backend",
        choices=("joblib", "dask"),
        default="joblib",
        help="where the cross-validation folds run: joblib processes here (--jobs), or a Dask cluster "
        "(pip install 'wayframe[dask]'); held-out training (--test) runs here (default joblib)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="with --backend dask: the scheduler to use, e.g. tcp://10.0.0.5:8786 (default: a local "
        "cluster of --jobs worker processes, at least 2, started for the run)",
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
    for spec in args.dataset or []:
        parts += ["--dataset", spec]
    if args.model:
        parts += ["--model", args.model]
    if args.test:
        parts += ["--test", args.test]
    if not args.model:
        parts += ["--systems", args.systems]
    if args.partitions:
        parts += ["--partitions", args.partitions, "--folds", str(args.folds)]
    parts += ["--seed", str(args.seed)]
    for key, option in SETTING_OPTIONS.items():
        if getattr(args, key, None) is not None:
            parts += [option, str(getattr(args, key))]
    parts += ["--jobs", str(args.jobs)]
    if args.backend != "joblib":
        parts += ["--backend", args.backend]
    if args.scheduler:
        parts += ["--scheduler", args.scheduler]
    if args.learning_curve:
        parts.append("--learning-curve")
    if args.compare != "crf:fs":
        parts += ["--compare", args.compare]
    parts += ["--out", str(out)]
    return " ".join(shlex.quote(p) for p in parts)


def run(args: argparse.Namespace) -> int:
    from wayframe.schema.errors import WayframeError

    if args.model and not args.test:
        raise WayframeError("--model: give --test DATASET to score the saved model on")
    if args.model and (args.dataset or args.partitions or args.learning_curve or args.systems != "all"):
        raise WayframeError(
            "--model: a saved model is scored as it is; --dataset, --systems, --partitions and --learning-curve do not apply"
        )
    if args.learning_curve and args.test and not args.partitions:
        raise WayframeError("--learning-curve: needs cross-validation; give --partitions with --test")
    pairs = parse_pairs(args.compare)
    if args.jobs == 0:
        raise WayframeError("--jobs 0: give a positive number of workers, or -1 for all cores")
    if args.scheduler and args.backend != "dask":
        raise WayframeError(f"--scheduler {args.scheduler}: give --backend dask to use a Dask scheduler")
    out = Path(args.out) if args.out else default_out()
    if out.exists() and not out.is_dir():
        raise WayframeError(f"--out {out}: is a file, not a folder")
    if out.is_dir() and any(out.iterdir()):
        raise WayframeError(f"--out {out}: folder is not empty; choose a new one")
    from wayframe.corpus.destinations import check_output_folder

    check_output_folder(out, ("results.parquet", "report.md", "report.html"))
    if args.model:
        result = _score_model(args)
    else:
        result = _train_and_evaluate(args, out)
    from wayframe.model.reports.evaluation_report import main_table_text, scores, write_evaluation_report

    result = dataclasses.replace(result, info=dataclasses.replace(result.info, command=command_line(args, out)))
    write_run(result, out)
    md, page = write_evaluation_report(out, result.results, result.info, learning=result.learning, pairs=pairs)
    print(main_table_text(scores(result.results)))
    print(f"wrote {out / 'results.parquet'}, {md}, {page} ({result.info.seconds:.0f} s)")
    return 0


def write_run(result: EvalResult, out: Path) -> None:
    from wayframe.model.evaluation.runs import write_run as write

    write(result, out)


def _score_model(args: argparse.Namespace) -> EvalResult:
    """`--model FILE --test DATASET`: the saved model scored as it is."""
    from wayframe.api import load_model
    from wayframe.model.evaluation.runs import EvalResult
    from wayframe.scoring import evaluate_held_out

    model = load_model(args.model)
    print(f"scoring {args.model} ({model.system}) on {args.test}", flush=True)
    run = evaluate_held_out(model, test=args.test, model_file=args.model)
    return EvalResult(run.results, run.learning, run.info, run.maps)


def _folds(args: argparse.Namespace, partitions: tuple[str, ...], maps: int) -> int:
    """--folds, else 4, or one fold per map when the building partition runs alone."""
    if args.folds is not None:
        return args.folds
    return maps if partitions == ("building",) else 4


def _train_and_evaluate(args: argparse.Namespace, out: Path) -> EvalResult:
    """Cross-validation on --dataset (the union when given more than once) and/or training on it and
    testing on --test."""
    from tqdm import tqdm

    from wayframe.estimators import estimator
    from wayframe.model.evaluation.held_out import combined
    from wayframe.model.evaluation.partitions import assign_folds
    from wayframe.model.evaluation.runs import LEARNING_FRACTIONS, EvalConfig, EvalResult, plan_jobs
    from wayframe.scoring import cross_validate, evaluate_held_out, training_data

    systems = parse_systems(args.systems)
    cv = args.partitions is not None or args.test is None
    partitions = (
        tuple(dict.fromkeys(p.strip() for p in (args.partitions or "mixed,giver,start").split(",") if p.strip()))
        if cv
        else ()
    )
    given = settings_from(args, systems)
    chosen = []
    for s in systems:  # each setting option applies to the chosen systems that take it
        est = estimator(s)
        chosen.append(est.set_params(**{k: v for k, v in given.items() if k in est.get_params()}))
    learning = LEARNING_FRACTIONS if args.learning_curve else ()
    specs = args.dataset or [None]
    dataset, spec, parts = training_data(specs if len(specs) > 1 else specs[0])
    args.folds = _folds(args, partitions, len(dataset.maps))
    n_jobs = len(systems) if args.test else 0
    if cv:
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
        examples = dataset.examples()
        for part in partitions:  # a partition the data cannot fill is refused before anything runs
            assign_folds(examples, part, args.folds, args.seed)
        n_jobs += len(plan_jobs(config))
    plan = []
    if cv:
        plan.append(
            f"{len(partitions)} partition(s) x {args.folds} folds{' + learning curve' if args.learning_curve else ''}"
        )
    if args.test:
        plan.append(f"held-out on {args.test}")
    print(
        f"evaluating {len(systems)} system(s): {' and '.join(plan)}; training on {len(dataset.examples())} "
        f"instructions ({spec or 'bundled corpus'}), "
        + (f"on dask ({args.scheduler or 'a local cluster'})" if args.backend == "dask" else f"{args.jobs} job(s)"),
        flush=True,
    )
    with tqdm(total=n_jobs, unit="model", file=sys.stderr, dynamic_ncols=True) as bar:

        def progress(job) -> None:
            fold = "" if job.partition == "held-out" else f"/fold {job.fold + 1}"
            bar.set_postfix_str(f"{job.partition}/{job.system}{fold}", refresh=False)
            bar.update(1)

        cv_run = None
        if cv:
            cv_run = cross_validate(
                chosen,
                dataset,
                partitions=partitions,
                folds=args.folds,
                seed=args.seed,
                jobs=args.jobs,
                epochs=args.epochs,
                learning_fractions=learning,
                progress=progress,
                source=spec,
                backend=args.backend,
                scheduler=args.scheduler,
            )
        held = None
        if args.test:
            held = evaluate_held_out(
                chosen,
                dataset,
                args.test,
                seed=args.seed,
                jobs=args.jobs,
                epochs=args.epochs,
                progress=progress,
                source=spec,
            )
    runs = [EvalResult(r.results, r.learning, r.info, r.maps) for r in (cv_run, held) if r is not None]
    result = runs[0] if len(runs) == 1 else combined(*runs)
    return dataclasses.replace(result, info=dataclasses.replace(result.info, dataset_parts=parts))
