"""A dataset folder's files as Arrow tables and maps: read (checked column-wise), written.

What versions, conversion and statistics work on: the `instructions` and `annotations` tables of a
folder (a workspace, a dataset folder or an exported version) and its `maps/<map_id>.json`, without
building Python records for every row.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import networkx as nx
import pyarrow as pa

from wayframe.corpus.datasets.records import ANNOTATIONS_FILE, INSTRUCTIONS_FILE, MAPS_FOLDER, annotations_to_table
from wayframe.corpus.datasets.validate import check_tables
from wayframe.corpus.store import read_table, write_table
from wayframe.corpus.world.floor import load_map, save_map
from wayframe.schema.errors import ValidationError

MANIFEST = "manifest.json"
"""The file that makes a dataset folder an exported version (`corpus.datasets.versions`)."""


def folder_maps(folder: str | os.PathLike[str]) -> dict[str, nx.Graph]:
    """The maps of a dataset folder (`maps/<id>.json`), by map id."""
    return {p.stem: load_map(p) for p in sorted((Path(folder) / MAPS_FOLDER).glob("*.json"))}


def read_annotations(folder: Path) -> pa.Table:
    """A folder's annotations table. A workspace may have none yet (an empty table); a version
    always has one, so there a missing file is an error naming it, not an empty table."""
    path = folder / ANNOTATIONS_FILE
    if path.exists() or (folder / MANIFEST).exists():
        return read_table(path, "annotations")
    return annotations_to_table([])


def read_checked(
    folder: str | os.PathLike[str], refusal: str = "invalid dataset"
) -> tuple[pa.Table, pa.Table, dict[str, nx.Graph]]:
    """A dataset folder's instructions and annotations tables and its maps, checked
    (`corpus.datasets.validate.check_tables`); ValidationError listing every problem, prefixed
    `<folder>: <refusal>`."""
    source = Path(folder)
    instructions = read_table(source / INSTRUCTIONS_FILE, "instructions")
    annotations = read_annotations(source)
    maps = folder_maps(source)
    problems = check_tables(instructions, annotations, maps, str(source))
    if problems:
        raise ValidationError(problems, f"{source}: {refusal}")
    return instructions, annotations, maps


def write_dataset_files(folder: Path, instructions: pa.Table, annotations: pa.Table, maps: dict[str, Any]) -> None:
    """Write the two tables and `maps/<id>.json` into `folder` (a folder being built: not atomic itself)."""
    write_table(instructions, folder / INSTRUCTIONS_FILE, "instructions")
    write_table(annotations, folder / ANNOTATIONS_FILE, "annotations")
    (folder / MAPS_FOLDER).mkdir()
    for map_id, graph in sorted(maps.items()):
        save_map(graph, folder / MAPS_FOLDER / f"{map_id}.json")
