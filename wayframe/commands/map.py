"""`wayframe map show`: draw a building map in the terminal, optionally following frames on it."""

from __future__ import annotations

import argparse
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    group = subparsers.add_parser("map", help="building maps: draw one, follow frames on it")
    sub = group.add_subparsers(dest="map_command", metavar="SUBCOMMAND", required=True)
    show = sub.add_parser(
        "show",
        help="draw a map (the default floor when MAP is omitted), with a pose and a followed route",
        description=(
            "Draw MAP (a node-link .json file or a folder with nodes.parquet/edges.parquet; the bundled "
            "default floor when omitted). With --pose, draw the pose arrow; with --pose and --frames, "
            "follow the frames from the pose, draw the route and print the destination or why "
            "following failed (exit status 1)."
        ),
    )
    show.add_argument("map", nargs="?", metavar="MAP", help="map file or folder (default: the bundled floor)")
    show.add_argument("--pose", metavar="NODE@HEADING", help="start pose, e.g. J2@0 (heading in degrees, 0 = east)")
    show.add_argument("--frames", metavar="FRAMES", help="frames to follow from --pose, e.g. GHL2,EDR2")
    show.add_argument("--width", type=int, default=100, help="characters per line (default 100)")
    show.add_argument("--height", type=int, default=40, help="lines of map (default 40)")
    show.set_defaults(run=run_show)


def run_show(args: argparse.Namespace) -> int:
    from wayframe.corpus.world.floor import default_map, load_map, room_nodes
    from wayframe.corpus.world.render import render_map
    from wayframe.schema.errors import ValidationError, WayframeError
    from wayframe.schema.frames import Frame
    from wayframe.schema.pose import Pose

    if args.map is None:
        graph = default_map()
    else:
        try:
            graph = load_map(args.map)
        except ValidationError as err:
            for problem in err.problems:
                print(problem, file=sys.stderr)
            raise WayframeError(f"{args.map}: {len(err.problems)} problem(s), map not drawn") from None
    name = graph.graph.get("name", "?")
    pose = Pose.parse(args.pose) if args.pose else None
    if pose is not None and pose.node not in graph:
        raise WayframeError(f"--pose {args.pose}: map {name!r} has no node {pose.node!r}")
    frames: tuple[Frame, ...] = ()
    if args.frames is not None:
        if pose is None:
            raise WayframeError("--frames needs --pose (where to start following)")
        frames = tuple(Frame.parse(f) for f in args.frames.replace(",", " ").split())
        if not frames:
            raise WayframeError(f"--frames {args.frames!r}: no frames given (e.g. GHL2,EDR2)")

    route: list[str] = []
    goal = None
    verdict = ""
    status = 0
    if pose is not None and frames:
        from wayframe.corpus.world.simulator import Simulator

        result = Simulator(graph).follow(pose, frames)
        for path in result.paths:
            route.extend(path if not route else path[1:])
        shown = " ".join(map(str, frames))
        if result.ok:
            goal = result.destination
            data = graph.nodes[goal]
            what = f"room {data['label']}" if data.get("kind") == "room" else f"{data.get('kind')} {goal}"
            verdict = f"{pose} {shown}: destination {what} (node {goal}), final pose {result.poses[-1]}"
        else:
            verdict = f"{pose} {shown}: following failed at {result.reason}"
            status = 1
    rendered = render_map(graph, width=args.width, height=args.height, pose=pose, route=route, goal=goal)
    rooms = len(room_nodes(graph))
    areas = sorted({str(a) for _, a in graph.nodes(data="area") if a})
    print(f"map {name}: {graph.number_of_nodes()} nodes, {rooms} rooms, areas {' '.join(areas) or '-'}")
    print(rendered.text)
    print(
        "door ╨╥╞╡ (stub toward its room), o on a diagonal; · room, label hidden"
        + ("; > pose" if pose else "")
        + ("; ━ route; ◆ goal" if route else "")
    )
    if verdict:
        print(verdict)
    return status
