"""Build the real-language datasets `corpus/data/dev-real/` and `corpus/data/real-train/` from their
hand annotations (`corpus/data/real/*.annotations.jsonl`, rules in docs/guidelines.md).

Each annotation row is one drawn R2R sentence (see `corpus.datasets.real_draw`): either set aside
(`set_aside` names the reason) or joined into an instruction (`text`, verbatim) with gold `spans`
(character offsets and a frame each) and an `exit` field that says how the text leaves the start room:
`null` (it does not; any hallway pose), `"door"` (start on a door node) or `"L"`/`"R"` (start on a
door node whose room lies on that side of the heading: "exit the room and turn left" from a pose
already facing left of the room's door, SPEC §1).

For each instruction the builder enumerates every hallway start pose on the default floor (hall
node x direction of each of its hall edges) that meets the exit constraint and from which the gold
frames are feasible, picks one by a seeded random choice, and takes the goal to be where the frames
end; the dataset's own validation then re-follows every gold annotation. An instruction feasible
from no pose is an error here (the annotator sets it aside as `infeasible`). The output depends only
on the annotation files, the map and the seed: `--check` rebuilds in memory and compares content hashes.

    python -m wayframe.corpus.datasets.real_sets --write    # rewrite both folders
    python -m wayframe.corpus.datasets.real_sets --check    # exit 1 when a folder is not current
"""

from __future__ import annotations

import json
import sys
import zlib
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from wayframe.corpus.datasets.dataset import Annotation, Dataset, Instruction, load_dataset, save_dataset
from wayframe.corpus.datasets.tokenizer import Token, tokenize
from wayframe.corpus.world.floor import default_map, hall_nodes, position
from wayframe.corpus.world.geometry import direction, side_of
from wayframe.corpus.world.simulator import SIDE_MIN_TURN, Simulator
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

SEED = 20260511
ANNOTATOR = "real-gold"
CREATED = datetime(2026, 5, 11, tzinfo=UTC)
"""Fixed annotation time (the output must not depend on the clock)."""
DATA = Path(__file__).parent.parent / "data"
REAL_FOLDER = DATA / "real"


@dataclass(frozen=True, slots=True)
class RealSet:
    """One real-language dataset: its annotation file, output folder and instruction-id prefix."""

    name: str
    annotations: Path
    folder: Path
    salt: int


SETS: tuple[RealSet, ...] = (
    RealSet("dev-real", REAL_FOLDER / "dev-real.annotations.jsonl", DATA / "dev-real", 1),
    RealSet("real-train", REAL_FOLDER / "real-train.annotations.jsonl", DATA / "real-train", 2),
)
EXITS = (None, "door", "L", "R")
SET_ASIDE_REASONS = (
    "stairs",
    "outdoors",
    "in_room",
    "no_hall_action",
    "stop_only_action",
    "underspecified",
    "ordinal_beyond_3",
    "infeasible",
    "instruction_already_drawn",
    "text_in_dev_real",
)
"""The reasons a drawn sentence is set aside (docs/guidelines.md §4). The last two are not language reasons:
the R2R instruction was drawn before, or (real-train only) the text equals or contains a dev-real instruction's
text, which would put dev-real wording into training (R2R workers often write the same short sentence)."""


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The annotation file's rows (one JSON object a line), used and set aside."""
    if not path.exists():
        raise WayframeError(f"{path}: no such annotation file")
    rows = []
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        try:
            row = json.loads(line)
        except json.JSONDecodeError as err:
            raise WayframeError(f"{path.name}:{n}: not JSON: {err.msg}") from None
        reason = row.get("set_aside")
        if reason and reason not in SET_ASIDE_REASONS:
            raise WayframeError(f"{path.name}:{n}: unknown set-aside reason {reason!r}")
        rows.append(row)
    return rows


def used_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in rows if not r.get("set_aside")]


def token_segments(text: str, tokens: Sequence[Token], spans: Sequence[dict[str, Any]], where: str) -> list[Segment]:
    """Character spans -> token segments; a span must start at a token start and end at a token end."""
    starts = {t.start: i for i, t in enumerate(tokens)}
    ends = {t.end: i for i, t in enumerate(tokens)}
    out = []
    for s in spans:
        a, b = s["start"], s["end"]
        if text[a:b] != s["text"]:
            raise WayframeError(f"{where}: span {a}..{b} reads {text[a:b]!r}, not {s['text']!r}")
        if a not in starts or b not in ends:
            raise WayframeError(f"{where}: span {s['text']!r} does not start and end on token boundaries")
        out.append(Segment(starts[a], ends[b] + 1, Frame.parse(s["frame"])))
    for x, y in zip(out, out[1:]):
        if y.start < x.end:
            raise WayframeError(f"{where}: segments overlap or are out of order")
    return out


def hall_poses(graph: nx.Graph) -> list[Pose]:
    """Every hallway start pose: each hall node facing along each of its hall edges (sorted)."""
    poses = []
    for node in sorted(hall_nodes(graph)):
        x, y = position(graph, node)
        for nb in sorted(graph.neighbors(node)):
            if graph.edges[node, nb].get("kind") == "hall":
                poses.append(Pose(node, direction(x, y, *position(graph, nb))))
    return poses


def meets_exit(graph: nx.Graph, pose: Pose, exit: str | None) -> bool:
    """Whether `pose` fits how the text leaves the start room (see the module docstring)."""
    if exit is None:
        return True
    if graph.nodes[pose.node].get("kind") != "door":
        return False
    if exit == "door":
        return True
    room = next(nb for nb in graph.neighbors(pose.node) if graph.edges[pose.node, nb].get("kind") == "doorway")
    return side_of(pose.heading, direction(*position(graph, pose.node), *position(graph, room)), SIDE_MIN_TURN) == exit


def feasible_starts(sim: Simulator, poses: Sequence[Pose], frames: Sequence[Frame], exit: str | None) -> list[Pose]:
    """The poses meeting the exit constraint from which the frames can all be followed."""
    return [p for p in poses if meets_exit(sim.graph, p, exit) and sim.follow(p, frames).ok]


def build(spec: RealSet, graph: nx.Graph | None = None) -> Dataset:
    """The dataset of `spec`'s annotation file (deterministic)."""
    graph = default_map() if graph is None else graph
    sim = Simulator(graph)
    poses = hall_poses(graph)
    map_id = str(graph.graph.get("name", "default"))
    instructions: list[Instruction] = []
    annotations: list[Annotation] = []
    for row in used_rows(read_rows(spec.annotations)):
        where = f"{spec.annotations.name}, {row['id']}"
        if row.get("exit") not in EXITS:
            raise WayframeError(f"{where}: exit must be one of {EXITS}, not {row.get('exit')!r}")
        text = row["text"]
        tokens = tokenize(text)
        segments = token_segments(text, tokens, row["spans"], where)
        frames = [s.frame for s in segments]
        if not frames:
            raise WayframeError(f"{where}: no gold segment (set the row aside instead)")
        starts = feasible_starts(sim, poses, frames, row.get("exit"))
        if not starts:
            raise WayframeError(f"{where}: frames {' '.join(map(str, frames))} are feasible from no start pose")
        rng = np.random.default_rng([SEED, spec.salt, zlib.crc32(row["id"].encode())])
        start = starts[int(rng.integers(len(starts)))]
        goal = sim.follow(start, frames).destination
        assert goal is not None
        instructions.append(
            Instruction(
                id=row["id"],
                text=text,
                tokens=tokens,
                giver=f"r2r-{row['path_id']}",
                route=f"{start}>{goal}",
                map_id=map_id,
                start=start,
                goal=goal,
                area=str(graph.nodes[start.node]["area"]),
            )
        )
        annotations.append(
            Annotation(row["id"], ANNOTATOR, tuple(segments), CREATED, gold=True, note=row.get("notes", ""))
        )
    return Dataset(tuple(instructions), tuple(annotations), {map_id: graph})


def summary(spec: RealSet, dataset: Dataset) -> dict[str, Any]:
    """Counts for the README and the report: drawn, used, set aside by reason, frames, actions."""
    rows = read_rows(spec.annotations)
    frames = Counter(str(f) for a in dataset.annotations for f in a.frames)
    lengths = Counter(len(a.frames) for a in dataset.annotations)
    sentences = Counter(len(r["sentences"]) for r in used_rows(rows))
    n = len(dataset.instructions)
    return {
        "drawn": len(rows),
        "used": n,
        "set_aside": dict(sorted(Counter(r["set_aside"] for r in rows if r.get("set_aside")).items())),
        "frames": dict(sorted(frames.items(), key=lambda kv: (-kv[1], kv[0]))),
        "actions_per_instruction": round(sum(frames.values()) / n, 3) if n else 0.0,
        "instructions_by_actions": dict(sorted(lengths.items())),
        "instructions_by_sentences": dict(sorted(sentences.items())),
        "exits": dict(Counter(str(r.get("exit")) for r in used_rows(rows))),
    }


USAGE = "usage: python -m wayframe.corpus.datasets.real_sets (--write | --check) [--only NAME]"


def main(argv: Sequence[str] | None = None) -> int:
    """`--write` rebuilds and writes the folders; `--check` exits 1 when a shipped folder differs from a rebuild.
    (Plain argv parsing: command-line parsing with argparse lives in wayframe/ only.)"""
    args = list(sys.argv[1:] if argv is None else argv)
    only = None
    if "--only" in args:
        i = args.index("--only")
        only = args[i + 1] if i + 1 < len(args) else ""
        del args[i : i + 2]
    if args not in (["--write"], ["--check"]) or (only is not None and only not in {s.name for s in SETS}):
        print(USAGE, file=sys.stderr)
        return 2
    write = args == ["--write"]
    stale = 0
    for spec in SETS:
        if only and spec.name != only:
            continue
        if not spec.annotations.exists():
            continue
        try:
            dataset = build(spec)
            if write:
                save_dataset(dataset, spec.folder)
                print(f"{spec.folder}: {json.dumps(summary(spec, dataset))}")
            elif load_dataset(spec.folder).content_hash() != dataset.content_hash():
                print(
                    f"wayframe: error: {spec.folder}: not current; run `python -m {__spec__.name} --write`",
                    file=sys.stderr,
                )
                stale += 1
            else:
                print(f"{spec.folder}: current ({len(dataset)} instructions)")
        except WayframeError as err:
            print(f"wayframe: error: {err}", file=sys.stderr)
            return 1
    return 1 if stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
