"""`wayframe map show|import|export`: draw a building map, build one from a plan or OpenStreetMap
GeoJSON, write one back as a plan."""

from __future__ import annotations

import argparse
import sys

from wayframe.schema.printable import printable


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
    view = show.add_mutually_exclusive_group()
    view.add_argument("--fit", action="store_true", help="fit the whole floor into --width x --height (the default)")
    view.add_argument(
        "--scale",
        type=float,
        metavar="M",
        help="metres per character cell (across and down); a floor larger than the box is cropped "
        "around --center, else around the route, else the pose",
    )
    show.add_argument("--center", metavar="NODE", help="with --scale: the node in the middle of the drawing")
    show.set_defaults(run=run_show)

    imp = sub.add_parser(
        "import",
        help="build a map from a floor plan (docs/maps.md) or OpenStreetMap indoor GeoJSON",
        description=(
            "Build a map from SOURCE, validate it and write it to --out (node-link .json, or a Parquet "
            "folder for any other name); an existing --out is never replaced. --format plan (the default, "
            "except for a .geojson file) reads the floor-plan text format; --format osm reads GeoJSON "
            "following OpenStreetMap's Simple Indoor Tagging (one --level). Every problem is listed, "
            "with its line in a plan."
        ),
    )
    imp.add_argument("source", metavar="SOURCE", help="a .plan file, or a .geojson file with --format osm")
    imp.add_argument("--out", required=True, metavar="MAP", help="the map file (.json) or folder to write")
    imp.add_argument("--force", action="store_true", help="replace an existing --out .json file")
    imp.add_argument("--format", choices=("plan", "osm"), help="what SOURCE is (default: osm for .geojson, else plan)")
    imp.add_argument("--level", metavar="N", help="osm: the floor to import (needed when the data has several)")
    imp.add_argument("--name", metavar="ID", help="the map id (default: the plan's 'map' line, else the file name)")
    imp.set_defaults(run=run_import)

    exp = sub.add_parser(
        "export",
        help="write a map as a floor plan (the bundled floor when MAP is omitted)",
        description="Write MAP in the floor-plan text format (docs/maps.md): to --out, or to standard output.",
    )
    exp.add_argument("map", nargs="?", metavar="MAP", help="map file or folder (default: the bundled floor)")
    exp.add_argument("--to", choices=("plan",), default="plan", help="the format to write (plan)")
    exp.add_argument("--out", metavar="FILE", help="the plan file to write (never replaced; default: standard output)")
    exp.add_argument("--force", action="store_true", help="replace an existing --out file")
    exp.set_defaults(run=run_export)


def _listing(err: Exception, where: str, what: str) -> Exception:
    """Print every problem of a ValidationError to stderr; the one-line error to raise after them."""
    from wayframe.schema.errors import ValidationError, WayframeError

    if not isinstance(err, ValidationError):
        return err
    for problem in err.problems:
        print(printable(problem), file=sys.stderr)
    return WayframeError(f"{where}: {len(err.problems)} problem(s), {what}")


def run_import(args: argparse.Namespace) -> int:
    from collections import Counter
    from pathlib import Path

    from wayframe.corpus.destinations import check_output, exclusive_write_bytes, refuse_version_folder
    from wayframe.corpus.world.floor import map_to_json, save_map
    from wayframe.schema.errors import WayframeError

    source, out = Path(args.source), Path(args.out)
    fmt = args.format or ("osm" if source.suffix.lower() == ".geojson" else "plan")
    json_out = out.suffix.lower() == ".json"
    if json_out:
        check_output(out, force=args.force, what="--out", inputs=[source])
    else:
        refuse_version_folder(out.parent)
        if out.exists():
            raise WayframeError(f"--out {out}: already exists; refusing to replace it")
    if fmt == "plan" and args.level is not None:
        raise WayframeError("--level is for --format osm (a plan holds one floor)")
    notes: tuple[str, ...] = ()
    try:
        if fmt == "plan":
            from wayframe.corpus.world.plan import read_plan

            graph = read_plan(source)
            if args.name:
                graph.graph["name"] = args.name
        else:
            from wayframe.corpus.world.osm import read_osm

            floor = read_osm(source, level=args.level, name=args.name)
            graph, notes = floor.graph, floor.ignored
        if json_out:
            from wayframe.corpus.world.floor import check_map

            check_map(graph, str(out))
            exclusive_write_bytes(out, map_to_json(graph).encode("utf-8"), force=args.force, what="--out")
        else:
            save_map(graph, out)
    except WayframeError as err:
        raise _listing(err, str(source), "nothing written") from None
    kinds = Counter(k for _, k in graph.nodes(data="kind"))
    areas = sorted({str(a) for _, a in graph.nodes(data="area")})
    print(
        f"wrote {out}: map {graph.graph['name']}, {graph.number_of_nodes()} nodes ({kinds['room']} rooms, "
        f"{kinds['door']} doors, {kinds['junction']} junctions, {kinds['end']} ends), "
        f"{graph.number_of_edges()} edges, areas {' '.join(areas)}"
    )
    if notes:
        print("ignored: " + "; ".join(notes))
    return 0


def run_export(args: argparse.Namespace) -> int:
    from pathlib import Path

    from wayframe.corpus.world.floor import default_map, load_map
    from wayframe.corpus.world.plan import plan_text
    from wayframe.schema.errors import WayframeError

    try:
        graph = default_map() if args.map is None else load_map(args.map)
    except WayframeError as err:
        raise _listing(err, str(args.map), "nothing written") from None
    if args.out is None:
        sys.stdout.write(plan_text(graph))
        return 0
    from wayframe.corpus.destinations import exclusive_write_bytes

    out = Path(args.out)
    exclusive_write_bytes(
        out, plan_text(graph).encode("utf-8"), force=args.force, what="--out", inputs=[args.map] if args.map else []
    )
    print(f"wrote {out}: map {graph.graph.get('name', '?')} as a plan")
    return 0


def run_show(args: argparse.Namespace) -> int:
    from wayframe.corpus.world.floor import default_map, load_map, room_nodes
    from wayframe.corpus.world.render import MAX_SCALE, MIN_SCALE, render_map, view_around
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
                print(printable(problem), file=sys.stderr)
            raise WayframeError(f"{args.map}: {len(err.problems)} problem(s), map not drawn") from None
    name = graph.graph.get("name", "?")
    if args.center is not None and args.scale is None:
        raise WayframeError("--center needs --scale (with --fit the whole floor is drawn)")
    if args.center is not None and args.center not in graph:
        raise WayframeError(f"--center {args.center}: map {name!r} has no node {args.center!r}")
    if args.scale is not None and not MIN_SCALE <= args.scale <= MAX_SCALE:
        raise WayframeError(f"--scale {args.scale:g}: give {MIN_SCALE:g} to {MAX_SCALE:g} metres per cell")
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
    view = None
    if args.scale is not None:
        around = [args.center] if args.center else route or ([pose.node] if pose else [])
        view = view_around(graph, around, args.width, args.height, scale=args.scale)
    rendered = render_map(graph, width=args.width, height=args.height, pose=pose, route=route, goal=goal, view=view)
    rooms = len(room_nodes(graph))
    areas = sorted({str(a) for _, a in graph.nodes(data="area") if a})
    scale = f", {args.scale:g} m per cell" if view is not None else ""
    print(f"map {name}: {graph.number_of_nodes()} nodes, {rooms} rooms, areas {' '.join(areas) or '-'}{scale}")
    print(rendered.text)
    print(
        "door ╨╥╞╡ (stub toward its room); · room, label hidden"
        + ("; > pose" if pose else "")
        + ("; ━ route; ◆ goal" if route else "")
    )
    if verdict:
        print(verdict)
    return status
