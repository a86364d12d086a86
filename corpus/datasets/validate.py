"""Validation of datasets, dataset files and map files: every problem, each with its place.

`validate_path` takes what a user points at (a dataset folder, one Parquet table, a map JSON file
or map folder); `validate_dataset` checks an in-memory Dataset, including that every gold annotation
is follow-able: its frames, followed from the start pose on the instruction's map, end at the goal.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import networkx as nx
import pyarrow as pa
import pyarrow.compute as pc

from wayframe.corpus.datasets.records import (
    ANNOTATIONS_FILE,
    INSTRUCTIONS_FILE,
    MAPS_FOLDER,
    Dataset,
    annotations_from_table,
    instructions_from_table,
)
from wayframe.corpus.store import open_table
from wayframe.schema.errors import Problem, ValidationError, WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.validate import CHECKS, check_annotations, check_instructions, check_map_edges, rows_with_problems

if TYPE_CHECKING:
    from wayframe.corpus.world.simulator import FollowResult

DEFAULT_MAP_ID = "default"


def _token_counts(table: pa.Table) -> dict[str, int]:
    ids = table.column("id").to_pylist()
    lengths = pc.list_value_length(table.column("tokens")).fill_null(0).to_pylist()
    return {i: n for i, n in zip(ids, lengths) if i is not None}


def _load_map_file(path: Path) -> tuple[nx.Graph | None, list[Problem]]:
    from wayframe.corpus.world import floor

    try:
        return floor.load_map(path), []
    except ValidationError as err:
        return None, list(err.problems)
    except WayframeError as err:
        message = str(err)  # load_map's errors already start with the file's name
        return None, [Problem("" if message.startswith(str(path)) else str(path), message)]


@dataclass(frozen=True)
class _Reading:
    """A dataset folder as read: the clean rows as a Dataset, every problem, and for each kept
    instruction / annotation its row in the file (so later problems name the right row)."""

    dataset: Dataset | None
    problems: list[Problem]
    instruction_rows: tuple[int, ...] = ()
    annotation_rows: tuple[int, ...] = ()


def _rows(table: pa.Table, rows: Sequence[int]) -> pa.Table:
    """The given rows of `table` (the table itself when that is all of them)."""
    return table if len(rows) == table.num_rows else table.take(pa.array(rows, pa.int64()))


def _read(root: Path) -> _Reading:
    instructions, problems = open_table(root / INSTRUCTIONS_FILE, "instructions")
    annotations, a_problems = open_table(root / ANNOTATIONS_FILE, "annotations")
    problems += a_problems
    maps: dict[str, nx.Graph] = {}
    broken_maps: set[str] = set()
    maps_dir = root / MAPS_FOLDER
    if maps_dir.is_dir():
        for path in sorted(maps_dir.glob("*.json")):
            graph, map_problems = _load_map_file(path)
            problems += map_problems
            if graph is None:
                broken_maps.add(path.stem)
            else:
                maps[path.stem] = graph
    if instructions is None or annotations is None:
        return _Reading(None, problems)
    if (
        DEFAULT_MAP_ID not in maps
        and DEFAULT_MAP_ID not in broken_maps
        and DEFAULT_MAP_ID in set(instructions.column("map_id").to_pylist())
    ):
        from wayframe.corpus.world import floor

        maps[DEFAULT_MAP_ID] = floor.default_map()  # the bundled floor need not be copied into every folder
    reading = _check_rows(instructions, annotations, maps, broken_maps, root)
    return _Reading(reading.dataset, problems + reading.problems, reading.instruction_rows, reading.annotation_rows)


def _check_rows(
    instructions: pa.Table, annotations: pa.Table, maps: dict[str, nx.Graph], broken_maps: set[str], root: Path | None
) -> _Reading:
    """The row and reference checks of a dataset's two tables and its (already checked) maps; the
    clean rows as a Dataset, so that references and follow-ability are checked for them too."""
    i_where = str(root / INSTRUCTIONS_FILE) if root else INSTRUCTIONS_FILE
    a_where = str(root / ANNOTATIONS_FILE) if root else ANNOTATIONS_FILE
    maps_where = str(root / MAPS_FOLDER) if root else MAPS_FOLDER
    i_problems = check_instructions(instructions, i_where)
    a_problems = check_annotations(annotations, a_where, _token_counts(instructions))
    problems = i_problems + a_problems
    bad_i = rows_with_problems(i_problems, i_where)
    map_ids = instructions.column("map_id").to_pylist()
    bad_i |= {r for r, m in enumerate(map_ids) if m in broken_maps}  # its map's problems are reported
    i_rows = tuple(r for r in range(instructions.num_rows) if r not in bad_i)
    kept_ids = set(_rows(instructions, i_rows).column("id").to_pylist())
    bad_a = rows_with_problems(a_problems, a_where)
    a_ids = annotations.column("instruction_id").to_pylist()
    a_rows = tuple(r for r in range(annotations.num_rows) if r not in bad_a and a_ids[r] in kept_ids)
    ds = Dataset(
        instructions_from_table(_rows(instructions, i_rows)),
        annotations_from_table(_rows(annotations, a_rows)),
        maps,
    )
    problems += reference_problems(ds, i_where, maps_where, rows=i_rows)
    return _Reading(ds, problems, i_rows, a_rows)


def check_tables(
    instructions: pa.Table, annotations: pa.Table, maps: Mapping[str, nx.Graph], where: str = ""
) -> list[Problem]:
    """Every problem of a dataset given as its two tables and its maps (a folder's tables read with
    `corpus.store.read_table`, whose layout is already checked): the same checks as loading it and
    `wayframe corpus validate` (rows, maps, references, gold follow-ability of every clean row).
    Places are prefixed with `where` (the folder), as `<where>/annotations.parquet row 3 ...`."""
    from wayframe.corpus.world import floor

    root = Path(where) if where else None
    maps_where = str(root / MAPS_FOLDER) if root else MAPS_FOLDER
    problems: list[Problem] = []
    broken: set[str] = set()
    for map_id in sorted(maps):
        map_problems = floor.validate_map(maps[map_id], f"{maps_where}/{map_id}.json")
        if map_problems:
            broken.add(map_id)
        problems += map_problems
    reading = _check_rows(instructions, annotations, dict(maps), broken, root)
    problems += reading.problems
    if reading.dataset is not None:
        a_where = str(root / ANNOTATIONS_FILE) if root else ANNOTATIONS_FILE
        problems += follow_problems(reading.dataset, a_where, rows=reading.annotation_rows)
    return problems


def read_folder(folder: str | os.PathLike[str]) -> tuple[Dataset | None, list[Problem]]:
    """Read a dataset folder, checking layouts, rows, maps and references (not follow-ability).
    Returns the Dataset (None if anything is wrong) and every problem found."""
    reading = _read(Path(folder))
    return (None, reading.problems) if reading.problems else (reading.dataset, [])


def check_folder(folder: str | os.PathLike[str]) -> list[Problem]:
    """Every problem of a dataset folder, gold follow-ability included (checked for every clean row)."""
    root = Path(folder)
    reading = _read(root)
    problems = list(reading.problems)
    if reading.dataset is not None:
        problems += follow_problems(reading.dataset, str(root / ANNOTATIONS_FILE), rows=reading.annotation_rows)
    return problems


def reference_problems(
    ds: Dataset, where: str = "instructions", maps_where: str = "maps", rows: Sequence[int] | None = None
) -> list[Problem]:
    """Each instruction's map is present, its start node is a hallway node of it, its goal a node of it.
    `rows` gives each instruction's row in the file (default: its position)."""
    from wayframe.corpus.world.floor import HALL_KINDS

    problems: list[Problem] = []
    for k, inst in enumerate(ds.instructions):
        at = f"{where} row {rows[k] if rows is not None else k} (id {inst.id})"
        graph = ds.maps.get(inst.map_id)
        if graph is None:
            problems.append(Problem(f"{at}, field map_id", f"map {inst.map_id!r} is not in {maps_where}"))
            continue
        node = inst.start.node
        if node not in graph:
            problems.append(Problem(f"{at}, field start_node", f"no node {node!r} in map {inst.map_id!r}"))
        elif graph.nodes[node].get("kind") not in HALL_KINDS:
            kind = graph.nodes[node].get("kind")
            problems.append(
                Problem(f"{at}, field start_node", f"{node!r} is a {kind} node; a start pose stands on a hallway")
            )
        if inst.goal is not None and inst.goal not in graph:
            problems.append(Problem(f"{at}, field goal", f"no node {inst.goal!r} in map {inst.map_id!r}"))
    return problems


def _room(graph: nx.Graph, node: str) -> str:
    label = graph.nodes[node].get("label", "") if node in graph else ""
    return f"{node} (room {label})" if label else node


def follow_problems(ds: Dataset, where: str = "annotations", rows: Sequence[int] | None = None) -> list[Problem]:
    """Every gold annotation whose frames, followed from the start pose, do not end at the goal:
    where following fails and why, or which node it reaches instead. `rows` gives each
    annotation's row in the file (default: its position)."""
    from wayframe.corpus.world.simulator import Simulator

    sims: dict[str, Simulator] = {}
    results: dict[tuple[str, Pose, tuple[Frame, ...]], FollowResult] = {}
    problems: list[Problem] = []
    for k, ann in enumerate(ds.annotations):
        if not ann.gold:
            continue
        at = f"{where} row {rows[k] if rows is not None else k} (instruction {ann.instruction_id}), field segments"
        try:
            inst = ds.instruction(ann.instruction_id)
        except WayframeError:
            continue  # reported by the row checks
        if inst.map_id not in ds.maps:
            continue  # reported by the reference checks
        frames = ann.frames
        shown = " ".join(str(f) for f in frames) or "(none)"
        if inst.goal is None:
            problems.append(Problem(at, "gold annotation, but the instruction has no goal to verify it against"))
            continue
        graph = ds.maps[inst.map_id]
        if inst.map_id not in sims:
            sims[inst.map_id] = Simulator(graph)
        sim = sims[inst.map_id]
        key = (inst.map_id, inst.start, frames)
        result = results.get(key)
        if result is None:
            try:
                result = results[key] = sim.follow(inst.start, frames)
            except WayframeError as err:
                problems.append(Problem(at, f"gold frames {shown} cannot be followed from {inst.start}: {err}"))
                continue
        if result.failed_at is not None:
            problems.append(Problem(at, f"gold frames {shown} are not follow-able: {result.reason}"))
        elif result.destination is not None and result.destination != inst.goal:  # followed: a destination
            reached = _room(graph, result.destination)
            problems.append(
                Problem(
                    at, f"gold frames {shown} from {inst.start} reach {reached}, not the goal {_room(graph, inst.goal)}"
                )
            )
    return problems


def validate_dataset(ds: Dataset, where: str = "", *, follow: bool = True) -> list[Problem]:
    """Every problem of an in-memory dataset: rows (as they would be stored), maps, references and,
    with `follow`, gold follow-ability. `where` (a folder) prefixes the places."""
    from wayframe.corpus.world import floor

    base = Path(where) if where else None
    i_where = str(base / INSTRUCTIONS_FILE) if base else "instructions"
    a_where = str(base / ANNOTATIONS_FILE) if base else "annotations"
    m_where = str(base / MAPS_FOLDER) if base else "maps"
    problems: list[Problem] = []
    try:
        instructions = ds.instructions_table()
        annotations = ds.annotations_table()
    except (TypeError, ValueError, OverflowError) as err:  # wrong Python types in the dataclasses
        return [Problem(where or "dataset", f"cannot be stored: {err}")]
    problems += check_instructions(instructions, i_where)
    problems += check_annotations(annotations, a_where, _token_counts(instructions))
    for map_id in sorted(ds.maps):
        if not _safe_map_id(map_id):
            problems.append(
                Problem(f"{m_where}/{map_id}", "a map id is used as a file name: letters, digits, '_', '-', '.' only")
            )
        problems += floor.validate_map(ds.maps[map_id], f"{m_where}/{map_id}.json")
    if problems:
        return problems
    problems += reference_problems(ds, i_where, m_where)
    if follow and not problems:
        problems += follow_problems(ds, a_where)
    return problems


def _safe_map_id(map_id: str) -> bool:
    return bool(map_id) and not map_id.startswith(".") and all(c.isalnum() or c in "_-." for c in map_id)


_EXPECTED_TABLE = {
    INSTRUCTIONS_FILE: "instructions",
    ANNOTATIONS_FILE: "annotations",
    "nodes.parquet": "map_nodes",
    "edges.parquet": "map_edges",
}
"""The table a file of a dataset or map folder must hold, by its name (other names: any table)."""


def validate_path(path: str | os.PathLike[str]) -> list[Problem]:
    """Every problem of what `path` names: a dataset folder (with gold follow-ability), a single
    Wayframe Parquet table, a map JSON file or a map folder (nodes.parquet + edges.parquet)."""
    p = Path(path)
    where = str(p)
    if not p.exists():
        return [Problem(where, "no such file or folder")]
    if p.is_dir():
        if (p / INSTRUCTIONS_FILE).exists() or (p / ANNOTATIONS_FILE).exists():
            return check_folder(p)
        if (p / "nodes.parquet").exists():
            return _load_map_file(p)[1]
        return [Problem(where, f"not a dataset folder (no {INSTRUCTIONS_FILE}) nor a map folder (no nodes.parquet)")]
    suffix = p.suffix.lower()
    if suffix == ".json":
        return _load_map_file(p)[1]
    if suffix == ".parquet":
        table, problems = open_table(p, _EXPECTED_TABLE.get(p.name))
        if table is None:
            return problems
        from wayframe.schema.tables import table_name_of

        name = table_name_of(table.schema) or ""
        if name == "annotations" and p.name == ANNOTATIONS_FILE:
            siblings, _ = open_table(p.parent / INSTRUCTIONS_FILE, "instructions")
            if siblings is not None:  # check references against the dataset's own instructions
                return check_annotations(table, where, _token_counts(siblings))
        if name == "map_edges" and (p.parent / "nodes.parquet").exists():
            nodes, _ = open_table(p.parent / "nodes.parquet", "map_nodes")
            if nodes is not None:  # check endpoints against the map's own nodes
                pairs = set(zip(nodes.column("map_id").to_pylist(), nodes.column("id").to_pylist()))
                return check_map_edges(table, where, pairs)
        return CHECKS[name](table, where)
    return [Problem(where, "not a dataset folder, a .parquet table or a .json map")]
