"""`wayframe follow`: segment one instruction into action frames and follow them on the map."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import networkx as nx

DEFAULT_POSE = "J6@0"
"""The default start pose: the central cross junction of the default floor (40, 25), facing east."""
INTERPRET_MAX_TOKENS = 80
"""Up to this many tokens, one decode runs the kernels as plain Python (`wayframe.model.jit`): less
CPU than importing numba and loading compiled code (about 0.7 s; bench/bench_startup.py), and
nothing to compile on a first run. Longer instructions use the compiled kernels (cached)."""
THREAD_POOL_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Set to 1 for `follow` (unless the user set them) before numpy loads: one short decode gains
nothing from BLAS/OpenMP worker threads, and starting them cost about 0.1 s of CPU per run on the
2-core machine (CPU time above the wall time; bench/bench_startup.py)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "follow",
        help="segment an instruction into action frames and follow it on the map",
        description="Print the segments the model finds with their frames, the route on the map and "
        "the destination room, or at which frame following fails and why (exit status 1). "
        "Without --model the default model is used: fs-backend trained on the bundled corpus and real-train "
        "(shipped with wayframe; other systems are trained once and cached under "
        "$WAYFRAME_CACHE or ~/.cache/wayframe).",
    )
    p.add_argument("text", help='the instruction, e.g. "take the second door on the left"')
    p.add_argument(
        "--pose",
        metavar="NODE@HEADING",
        default=None,
        help=f"start pose, heading in degrees counter-clockwise from east "
        f"(default {DEFAULT_POSE} on the default floor: the central junction facing east)",
    )
    p.add_argument("--map", metavar="PATH", default=None, help="a map file or folder (default: the default floor)")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--model", metavar="PATH", default=None, help="a model file written by `wayframe train`")
    source.add_argument(
        "--system",
        metavar="NAME",
        default=None,
        help="use the default model of this system (trained on the bundled corpus and real-train, cached)",
    )
    p.add_argument("-k", type=int, default=1, metavar="N", help="also list the N best analyses (1..5)")
    p.add_argument("--width", type=int, default=100, help="map width in characters (default 100)")
    p.add_argument("--height", type=int, default=40, help="map height in characters (default 40)")
    p.add_argument("--no-map", action="store_true", help="do not draw the map")
    p.set_defaults(run=run)


def one_thread_pools() -> bool:
    """Limit numpy's BLAS/OpenMP thread pools to one thread for this process, if numpy is not
    loaded yet (the variables are read when it loads; in a process that has it, e.g. the tests'
    `main([...])`, nothing is changed). True if the limit was set."""
    import os
    import sys

    if "numpy" in sys.modules:
        return False
    for name in THREAD_POOL_VARIABLES:
        os.environ.setdefault(name, "1")
    return True


def run(args: argparse.Namespace) -> int:
    import sys

    one_thread_pools()
    from wayframe.api import default_model, load_model, map_graph, start_pose, tokens_of
    from wayframe.model.io.default_model import DEFAULT_SYSTEM
    from wayframe.schema.errors import WayframeError

    if not 1 <= args.k <= 5:
        raise WayframeError(f"-k {args.k}: must be between 1 and 5")
    if not args.no_map:
        from wayframe.corpus.world.render import MAX_HEIGHT, MAX_WIDTH, MIN_HEIGHT, MIN_WIDTH

        if not (MIN_WIDTH <= args.width <= MAX_WIDTH and MIN_HEIGHT <= args.height <= MAX_HEIGHT):
            # checked before any work, so that no partial answer is printed above the error
            raise WayframeError(
                f"--width {args.width} --height {args.height}: map rendering needs at least "
                f"{MIN_WIDTH}x{MIN_HEIGHT} and at most {MAX_WIDTH}x{MAX_HEIGHT} characters"
            )
    tokens = tokens_of(args.text)
    if len(tokens) <= INTERPRET_MAX_TOKENS and _no_training(args):
        from wayframe.model.jit import interpret_kernels

        interpret_kernels()
    if args.map is not None and args.pose is None:
        raise WayframeError(f"--map {args.map}: give the start pose with --pose NODE@HEADING")
    graph = map_graph(args.map)
    pose = start_pose(args.pose or DEFAULT_POSE, graph, where="--pose")
    if args.model is not None:
        model = load_model(args.model)
    else:

        def say(message: str) -> None:
            print(message, file=sys.stderr, flush=True)

        model = default_model(args.system or DEFAULT_SYSTEM, on_train=say)
    followed = model.follow_best(tokens, pose, args.k, map=graph)
    best = followed[0]
    print(
        f"{model.system} from {pose}" + (" (default start: central junction, facing east)" if args.pose is None else "")
    )
    print("segments:")
    if not best.segments:
        print("  (none: no action found in the instruction)")
    for seg in best.segments:
        print(f"  {seg.frame}  {best.prediction.phrase(seg)!r:60}  {seg.frame.describe()}")
    route = list(best.route)
    if not args.no_map:
        from wayframe.corpus.world.render import render_map

        picture = render_map(
            graph,
            width=args.width,
            height=args.height,
            pose=pose,
            route=route,
            goal=best.destination if best.ok else None,
        )
        print("\n".join(picture.lines))
    print(f"route: {' -> '.join(route)}")
    if best.ok:
        print(f"destination: {_place(graph, best.destination)}")
    else:
        assert best.failed_at is not None
        seg = best.segments[best.failed_at]
        print(f"following fails at {best.reason} [{best.prediction.phrase(seg)!r}]")
    if args.k > 1:
        print(f"{len(followed)} best analyses:")
        for i, r in enumerate(followed, 1):
            where = _place(graph, r.destination) if r.ok else f"fails at {r.reason}"
            parts = " | ".join(f"{s.frame} {r.prediction.phrase(s)!r}" for s in r.segments) or "(no action)"
            print(f"  {i}. score {r.score:10.3f}  {parts}  -> {where}")
    return 0 if best.ok else 1


def _no_training(args: argparse.Namespace) -> bool:
    """Whether the model comes ready (a file, or the shipped default on an unchanged bundled corpus):
    training must never run on interpreted kernels."""
    from wayframe.model.io.default_model import DEFAULT_SYSTEM, SHIPPED_SYSTEMS, recorded_corpus_hash

    if args.model is not None:
        return True
    system = args.system or DEFAULT_SYSTEM
    return system in SHIPPED_SYSTEMS and recorded_corpus_hash(system) is not None


def _place(graph: nx.Graph, node: str | None) -> str:
    if node is None:
        return "(none)"
    data = graph.nodes[node]
    if data.get("kind") == "room":
        return f"room {data.get('label') or node} (node {node})"
    return f"{data.get('kind', 'node')} {node}"
