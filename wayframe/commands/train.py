"""`wayframe train`: train one segmentation system on a dataset and write a model file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from wayframe.model.systems.settings import DEFAULT_EPOCHS


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "train",
        help="train a segmentation system and save it as a model file",
        description="Train a system (heuristic, crf, crf-backend, perceptron, perceptron-backend, "
        "semimarkov, fs, fs-backend) on the gold annotations of a dataset and write a model "
        "file. Prints the training size, the time and the training-set follow-through.",
    )
    p.add_argument("--system", required=True, metavar="NAME", help="the system to train")
    p.add_argument(
        "--dataset",
        metavar="PATH|NAME@vN",
        default=None,
        help="a dataset folder or an exported version (default: the bundled corpus)",
    )
    p.add_argument("--out", required=True, metavar="PATH", help="the model file to write (.npz; never replaced)")
    p.add_argument(
        "--force", action="store_true", help="replace an existing --out file (never a workspace's or version's file)"
    )
    p.add_argument(
        "--epochs",
        type=int,
        default=None,
        metavar="N",
        help=f"perceptron epochs: perceptron*, semimarkov, fs* (default {DEFAULT_EPOCHS})",
    )
    p.add_argument(
        "--max-iterations",
        type=int,
        default=None,
        metavar="N",
        help="L-BFGS iterations of crf* (default 100)",
    )
    p.add_argument("--c1", type=float, default=None, metavar="X", help="L1 coefficient of crf* (default 0)")
    p.add_argument("--c2", type=float, default=None, metavar="X", help="L2 coefficient of crf* (default 1)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the per-epoch shuffle (default 0)")
    p.set_defaults(run=run)


SETTING_OPTIONS = {"epochs": "--epochs", "max_iterations": "--max-iterations", "c1": "--c1", "c2": "--c2"}
"""Training settings (`model.systems.settings`) and the options that set them."""


def settings_from(args: argparse.Namespace, systems: tuple[str, ...]) -> dict[str, float | int]:
    """The setting options given, checked against `systems`: an option none of them takes, or a bad
    value, is a one-line WayframeError naming the option."""
    from wayframe.model.systems.registry import system_spec
    from wayframe.model.systems.settings import setting_problem
    from wayframe.schema.errors import WayframeError

    given: dict[str, float | int] = {}
    for key, option in SETTING_OPTIONS.items():
        value = getattr(args, key)
        if value is None:
            continue
        problem = setting_problem(key, value)
        if problem:
            raise WayframeError(f"{option} {value}: {problem}")
        if not any(key in system_spec(s).settings for s in systems):
            takes = sorted({SETTING_OPTIONS[k] for s in systems for k in system_spec(s).settings})
            raise WayframeError(
                f"{option}: does not apply to {', '.join(systems)}"
                + (f" (settings: {', '.join(takes)})" if takes else " (it takes no settings)")
            )
        given[key] = value
    return given


def run(args: argparse.Namespace) -> int:
    import time

    from wayframe.api import open_dataset, train
    from wayframe.corpus.destinations import check_output
    from wayframe.model.io.modelfile import save_model
    from wayframe.model.systems.registry import system_spec
    from wayframe.schema.errors import WayframeError
    from wayframe.scoring import score

    system_spec(args.system)
    out = Path(args.out)
    if out.is_dir():
        raise WayframeError(f"--out {out}: is a folder; give a file name, e.g. {out / (args.system + '.npz')}")
    check_output(out, force=args.force, what="--out")
    settings = settings_from(args, (args.system,))
    if args.seed < 0:
        raise WayframeError(f"--seed {args.seed}: must be a non-negative integer")
    dataset = open_dataset(args.dataset)
    examples = dataset.examples()
    name = args.dataset or "bundled corpus"
    print(f"training {args.system} on {len(examples)} instructions ({name})", flush=True)

    def progress(epoch: int, mistakes: int) -> None:
        print(f"  epoch {epoch}: {mistakes} training mistakes", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    model = train(args.system, dataset, seed=args.seed, progress=progress, source=name, **settings)
    elapsed = time.perf_counter() - t0
    save_model(model.segmenter, out, model.training, force=args.force)
    reached = exact = 0
    if examples:  # the heuristic trains on no examples
        fit = score(model, dataset)
        reached, exact = fit.reached, fit.segments_exact
    n = max(len(examples), 1)
    print(f"trained in {elapsed:.1f} s")
    print(
        f"training-set follow-through: {reached}/{len(examples)} = {100 * reached / n:.1f}%"
        f"  (exact segmentation {100 * exact / n:.1f}%)"
    )
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0
