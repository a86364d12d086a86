"""`wayframe train`: train one segmentation system on a dataset and write a model file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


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
    p.add_argument("--out", required=True, metavar="PATH", help="the model file to write (.npz)")
    p.add_argument(
        "--epochs",
        type=int,
        default=None,
        metavar="N",
        help="perceptron epochs, or L-BFGS iterations for crf* (default: the system's own)",
    )
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the per-epoch shuffle (default 0)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import time

    from wayframe.corpus.datasets.dataset import load_dataset
    from wayframe.model.io.modelfile import TrainingInfo, save_model
    from wayframe.model.systems.registry import system_spec, train_system
    from wayframe.schema.errors import WayframeError

    system_spec(args.system)
    out = Path(args.out)
    if out.is_dir():
        raise WayframeError(f"--out {out}: is a folder; give a file name, e.g. {out / (args.system + '.npz')}")
    if not out.parent.exists():
        raise WayframeError(f"--out {out}: folder {out.parent} does not exist")
    if args.epochs is not None and args.epochs < 1:
        raise WayframeError(f"--epochs {args.epochs}: must be at least 1")
    if args.seed < 0:
        raise WayframeError(f"--seed {args.seed}: must be a non-negative integer")
    dataset = load_dataset(args.dataset)
    examples = dataset.examples()
    name = args.dataset or "bundled corpus"
    print(f"training {args.system} on {len(examples)} instructions ({name})", flush=True)

    def progress(epoch: int, mistakes: int) -> None:
        print(f"  epoch {epoch}: {mistakes} training mistakes", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    model = train_system(args.system, examples, dataset.maps, seed=args.seed, epochs=args.epochs, progress=progress)
    elapsed = time.perf_counter() - t0
    save_model(model, out, TrainingInfo.of(examples, name, dataset.content_hash()))
    reached, exact = training_fit(model, examples, dataset.maps)
    n = max(len(examples), 1)
    print(f"trained in {elapsed:.1f} s")
    print(
        f"training-set follow-through: {reached}/{len(examples)} = {100 * reached / n:.1f}%"
        f"  (exact segmentation {100 * exact / n:.1f}%)"
    )
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


def training_fit(model, examples, maps) -> tuple[int, int]:
    """(instructions whose predicted frames reach the goal, instructions segmented exactly)."""
    from wayframe.corpus.world.simulator import Simulator

    sims: dict[str, Simulator] = {}
    reached = exact = 0
    for ex in examples:
        inst = ex.instruction
        sim = sims.get(inst.map_id) or sims.setdefault(inst.map_id, Simulator(maps[inst.map_id]))
        best = model.predict(inst.words, inst.start, sim, k=1)[0]
        exact += best.segments == tuple(sorted(ex.segments))
        if inst.goal is not None and sim.follow(inst.start, best.frames).reaches(inst.goal):
            reached += 1
    return reached, exact
