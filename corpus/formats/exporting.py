"""`wayframe dataset convert`: write a dataset (folder or `NAME@vN`) or an importable file as CoNLL,
JSONL, raw CSV, a Parquet dataset folder, doccano JSONL, Label Studio tasks or a Hugging Face
`datasets` Parquet file (the last three through `corpus.formats.registry`).

File outputs are streamed into a temporary file beside the target and renamed over it when
complete, so a failure leaves the old file (or none). CoNLL and JSONL carry everything (ids, text,
offsets, metadata, every annotation with its time, gold flag, status and note): importing the
output gives back the same dataset (`Dataset.content_hash()` equal). Raw CSV keeps only the
instructions (text, start, goal, metadata) for annotating afresh. Label Studio carries every
annotation too; doccano and the Hugging Face file carry one annotation per instruction (the gold
one, else the only one: `spans.reference`), and the Hugging Face file leaves out instructions
without one (`ConvertResult.left_out`).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from wayframe.corpus.datasets.dataset import Annotation, Instruction
from wayframe.corpus.destinations import check_output, exclusive_text_file
from wayframe.schema.errors import Problem, ValidationError, WayframeError

FORMATS = ("conll", "jsonl", "raw", "parquet", "doccano", "labelstudio", "hf")
SUFFIX = {
    "conll": ".conll",
    "jsonl": ".jsonl",
    "raw": ".csv",
    "parquet": "",
    "doccano": ".jsonl",
    "labelstudio": ".json",
    "hf": ".parquet",
}

Items = Iterable[tuple[Instruction, Iterable[Annotation]]]


@dataclass(frozen=True, slots=True)
class ConvertResult:
    out: Path
    fmt: str
    instructions: int
    left_out: int = 0  # instructions a one-annotation format could not carry (hf: no reference annotation)


def write_items(
    items: Items,
    fmt: str,
    out: str | os.PathLike[str],
    *,
    force: bool = False,
    inputs: tuple[str | os.PathLike[str], ...] = (),
) -> int:
    """Write instructions with their annotations as `fmt` (conll, jsonl, raw) to the new file `out`
    (`corpus.destinations`: an existing one only with `force`, never an input or a dataset's file)."""
    from wayframe.corpus.formats.conll import write_conll
    from wayframe.corpus.formats.jsonl import write_jsonl
    from wayframe.corpus.formats.rawtext import write_raw_csv
    from wayframe.corpus.formats.registry import FORMATS as REGISTERED

    writers = {"conll": write_conll, "jsonl": write_jsonl, "raw": write_raw_csv}
    writers.update({name: f.write() for name, f in REGISTERED.items() if f.writer and not f.binary})
    if fmt not in writers:
        raise WayframeError(f"format {fmt!r}: files are written as {', '.join(writers)}")
    with exclusive_text_file(out, force=force, what="--out", inputs=inputs) as handle:
        return writers[fmt](items, handle)


def write_output(
    items: Items,
    fmt: str,
    out: str | os.PathLike[str],
    *,
    force: bool = False,
    inputs: tuple[str | os.PathLike[str], ...] = (),
) -> tuple[int, int]:
    """`write_items` for every file format, the binary Hugging Face Parquet included: (instructions
    written, instructions left out)."""
    if fmt != "hf":
        return write_items(items, fmt, out, force=force, inputs=inputs), 0
    from wayframe.corpus.destinations import exclusive_binary_file
    from wayframe.corpus.formats.hf import write_hf

    with exclusive_binary_file(out, force=force, what="--out", inputs=inputs) as staged:
        result = write_hf(items, staged)
    return result.rows, result.left_out


def folder_items(
    folder: str | os.PathLike[str], batch: int = 5000
) -> Iterator[tuple[Instruction, tuple[Annotation, ...]]]:
    """Each instruction of a dataset folder (stored order) with its annotations (stored order),
    built from the Arrow tables `batch` instructions at a time: the whole dataset is never held
    as Python objects."""
    import numpy as np
    import pandas as pd
    import pyarrow as pa

    from wayframe.corpus.datasets.dataset import annotations_from_table, instructions_from_table
    from wayframe.corpus.store import read_table

    inst = read_table(Path(folder) / "instructions.parquet", "instructions")
    ann_path = Path(folder) / "annotations.parquet"
    ann = read_table(ann_path, "annotations") if ann_path.exists() else None
    n = inst.num_rows
    if ann is not None and ann.num_rows:
        where = pd.Index(inst.column("id").to_pylist()).get_indexer(ann.column("instruction_id").to_pylist())
        order = np.argsort(where, kind="stable")
        bounds = np.searchsorted(where[order], np.arange(n + 1))
    else:
        order, bounds = np.zeros(0, dtype=np.int64), np.zeros(n + 1, dtype=np.int64)
    for lo in range(0, n, batch):
        hi = min(lo + batch, n)
        instructions = instructions_from_table(inst.slice(lo, hi - lo))
        rows = order[bounds[lo] : bounds[hi]]
        annotations = annotations_from_table(ann.take(pa.array(rows))) if ann is not None and len(rows) else ()
        for k, instruction in enumerate(instructions):
            a, b = bounds[lo + k] - bounds[lo], bounds[lo + k + 1] - bounds[lo]
            yield instruction, tuple(annotations[a:b])


def convert(
    source: str | os.PathLike[str],
    out: str | os.PathLike[str],
    to: str,
    *,
    source_format: str | None = None,
    root: str | os.PathLike[str] | None = None,
    force: bool = False,
) -> ConvertResult:
    """Convert `source` (a dataset version, a dataset folder, or a CoNLL/JSONL/raw file) to `to`.
    A dataset is checked first (`corpus.datasets.validate.check_tables`); nothing is written
    when it has problems."""
    if to not in FORMATS:
        raise WayframeError(f"format {to!r}: choose one of {', '.join(FORMATS)}")
    target = Path(out)
    src = Path(source)
    if to != "parquet":
        check_output(target, force=force, what="--out", inputs=[src] if src.is_file() else [])
    elif target.exists():
        raise WayframeError(f"--out {target}: already exists (a Parquet conversion writes a new dataset folder)")
    if src.exists() and not src.is_dir():
        return _convert_file(src, target, to, source_format, force)
    from wayframe.corpus.datasets.folder import read_checked
    from wayframe.corpus.datasets.versions import dataset_folder

    folder = dataset_folder(source, root)
    instructions, annotations, maps = read_checked(folder, "not converted")
    if to == "parquet":
        from wayframe.corpus.datasets.folder import write_dataset_files
        from wayframe.corpus.store import atomic_folder

        if target.parent != Path() and not target.parent.is_dir():
            raise WayframeError(f"--out {target}: folder {target.parent} does not exist")
        from wayframe.corpus.destinations import refuse_version_folder

        refuse_version_folder(target.parent, "write a dataset folder into it")
        with atomic_folder(target) as build:
            write_dataset_files(build, instructions, annotations, maps)
            build.chmod(0o755)
        return ConvertResult(target, to, instructions.num_rows)
    del instructions, annotations, maps
    return ConvertResult(target, to, *write_output(folder_items(folder), to, target, force=force))


def _convert_file(src: Path, target: Path, to: str, source_format: str | None, force: bool) -> ConvertResult:
    """A file to another format: to Parquet it is an import into a new dataset folder (so it is
    checked against the maps); to a file, records are streamed through (bad ones listed, nothing
    written)."""
    from wayframe.corpus.formats.importing import detect_format, import_file, reader_for
    from wayframe.corpus.formats.jsonl import Rejected

    if to == "parquet":
        if target.exists():
            raise WayframeError(f"{target}: already exists (a Parquet conversion writes a new dataset folder)")
        result = import_file(src, target, fmt=source_format)
        return ConvertResult(target, to, result.instructions)
    from wayframe.corpus.limits import check_input_file

    check_input_file(src)
    fmt = source_format or detect_format(src)
    read = reader_for(fmt, src)
    problems: list[Problem] = []
    with open(src, encoding="utf-8-sig", newline="") as handle:

        def records() -> Iterator[tuple[Instruction, tuple[Annotation, ...]]]:
            for item in read(handle, src.name):
                if isinstance(item, Rejected):
                    problems.extend(item.problems)
                elif not problems:
                    yield item.instruction, item.annotations
            if problems:  # raised inside the writer: its temporary file is removed
                raise ValidationError(problems, f"{src}: {len(problems)} problem(s), {target} not written")

        n, left_out = write_output(records(), to, target, force=force, inputs=(src,))
    return ConvertResult(target, to, n, left_out)
