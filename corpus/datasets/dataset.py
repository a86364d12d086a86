"""Datasets on disk: find a dataset folder, load it (checked) and save it (checked first, atomic).

A dataset folder holds `instructions.parquet`, `annotations.parquet` (layouts in `schema.tables`)
and `maps/<map_id>.json`; in memory it is a `Dataset` (`corpus.datasets.records`, re-exported here).
Loading checks everything (layout, rows, maps, gold follow-ability, `corpus.datasets.validate`) and
refuses bad data with every problem listed; saving checks the same things first and writes nothing
when any fails.
"""

from __future__ import annotations

import os
from pathlib import Path

from wayframe.corpus.datasets import versions
from wayframe.corpus.datasets.records import (
    ANNOTATIONS_FILE,
    INSTRUCTIONS_FILE,
    MAPS_FOLDER,
    Annotation,
    Dataset,
    Example,
    Instruction,
    Token,
    annotations_from_table,
    annotations_to_table,
    instructions_from_table,
    instructions_to_table,
    paused_gc,
)
from wayframe.corpus.datasets.validate import follow_problems, read_folder, validate_dataset
from wayframe.corpus.store import atomic_write_files, table_to_bytes
from wayframe.corpus.world import floor
from wayframe.schema.errors import ValidationError, WayframeError

__all__ = [
    "ANNOTATIONS_FILE",
    "DEFAULT_FOLDER",
    "INSTRUCTIONS_FILE",
    "MAPS_FOLDER",
    "Annotation",
    "Dataset",
    "Example",
    "Instruction",
    "Token",
    "annotations_from_table",
    "annotations_to_table",
    "instructions_from_table",
    "instructions_to_table",
    "load_dataset",
    "resolve_spec",
    "save_dataset",
]

DEFAULT_FOLDER = Path(__file__).parent.parent / "data" / "default"


# ---- load / save -------------------------------------------------------------------------------


def resolve_spec(spec: str | os.PathLike[str] | None) -> Path:
    """The dataset folder a spec names: None = bundled corpus, a folder path, or `NAME@vN` /
    `NAME@latest` (an exported version, resolved by `corpus.datasets.versions`)."""
    if spec is None:
        if not (DEFAULT_FOLDER / INSTRUCTIONS_FILE).exists():
            raise WayframeError(
                f"the bundled corpus is missing ({DEFAULT_FOLDER}); write it with `wayframe corpus synthesize`"
            )
        return DEFAULT_FOLDER
    text = os.fspath(spec)
    path = Path(text)
    if not path.exists() and isinstance(spec, str) and versions.is_spec(text):
        return Path(versions.resolve(text))
    if not path.exists():
        raise WayframeError(f"{text}: no such dataset folder (nor a NAME@vN version)")
    if not path.is_dir():
        raise WayframeError(f"{text}: is a file; a dataset is a folder with {INSTRUCTIONS_FILE} and {ANNOTATIONS_FILE}")
    return path


def load_dataset(spec: str | os.PathLike[str] | None = None, *, verify: bool = True) -> Dataset:
    """Load a dataset folder (see `resolve_spec`), checking layout, rows and maps; with `verify`
    also that every gold annotation is follow-able to its goal. ValidationError lists every problem."""
    folder = resolve_spec(spec)
    with paused_gc():
        ds, problems = read_folder(folder)
        if ds is not None and verify and not problems:
            problems = follow_problems(ds, str(folder / ANNOTATIONS_FILE))
    if problems or ds is None:
        raise ValidationError(problems, f"{folder}: invalid dataset")
    return ds


def save_dataset(dataset: Dataset, folder: str | os.PathLike[str], *, verify: bool = True) -> Path:
    """Write `dataset` into `folder` (created if needed): every file is staged and fsynced before
    any is renamed into place (`corpus.store.atomic_write_files`); map files of maps no longer in
    the dataset are removed last, so the folder then holds exactly `dataset`.

    Everything is checked first (the same checks as `load_dataset`); on any problem nothing is
    written and ValidationError lists every problem."""
    target = Path(folder)
    problems = validate_dataset(dataset, str(target), follow=verify)
    if problems:
        raise ValidationError(problems, f"{target}: dataset not saved")
    payloads: dict[Path, bytes] = {
        target / MAPS_FOLDER / f"{map_id}.json": floor.map_to_json(dataset.maps[map_id]).encode("utf-8")
        for map_id in sorted(dataset.maps)
    }
    payloads[target / INSTRUCTIONS_FILE] = table_to_bytes(
        dataset.instructions_table(), "instructions", str(target / INSTRUCTIONS_FILE)
    )
    payloads[target / ANNOTATIONS_FILE] = table_to_bytes(
        dataset.annotations_table(), "annotations", str(target / ANNOTATIONS_FILE)
    )
    try:
        (target / MAPS_FOLDER).mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise WayframeError(f"{target}: cannot create the dataset folder: {err.strerror or err}") from None
    try:
        atomic_write_files(payloads)  # all staged first: a failed write leaves the old dataset whole
    except OSError as err:  # a full disk, no permission: one line naming the folder
        raise WayframeError(
            f"{target}: dataset not saved (the old files are untouched): {err.strerror or err}"
        ) from err
    for stale in (target / MAPS_FOLDER).glob("*.json"):
        if stale.stem not in dataset.maps:  # the folder holds exactly this dataset
            stale.unlink()
    return target
