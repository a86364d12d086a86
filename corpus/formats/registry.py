"""The file formats Wayframe reads and writes, by name: one module per format, and this table
(doccano's reader-catalog idea) that `corpus import --format` and `dataset convert --to` consult.

A reader is `read(handle, name, *, now=None) -> Iterator[Record | Rejected]` (`corpus.formats.jsonl`:
every bad record is a `Rejected` naming its line); a text writer is `write(items, handle) -> int`
over `(Instruction, annotations)` pairs. The Hugging Face export writes a binary Parquet file
(`corpus.formats.hf`) and is listed with `binary=True`. Modules are imported only when a format is
used, so `wayframe --help` stays light.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from wayframe.schema.errors import WayframeError


@dataclass(frozen=True, slots=True)
class Format:
    """A format: its module and the names of its reader and writer there (None: not offered)."""

    name: str
    module: str
    reader: str | None
    writer: str | None
    suffix: str
    describe: str
    binary: bool = False

    def read(self) -> Callable[..., Any]:
        if self.reader is None:
            raise WayframeError(f"format {self.name!r} is written, not read (import: {', '.join(READABLE)})")
        return getattr(importlib.import_module(self.module), self.reader)

    def write(self) -> Callable[..., Any]:
        if self.writer is None:
            raise WayframeError(f"format {self.name!r} is read, not written")
        return getattr(importlib.import_module(self.module), self.writer)


_P = "wayframe.corpus.formats."
FORMATS: dict[str, Format] = {
    f.name: f
    for f in (
        Format(
            "doccano", _P + "doccano", "read_doccano", "write_doccano", ".jsonl", "doccano sequence-labelling JSONL"
        ),
        Format(
            "labelstudio",
            _P + "labelstudio",
            "read_labelstudio",
            "write_labelstudio",
            ".json",
            "Label Studio tasks JSON",
        ),
        Format("hf", _P + "hf", None, "write_hf", ".parquet", "Hugging Face datasets Parquet", binary=True),
    )
}
"""The span-tool and Hugging Face formats (CoNLL, JSONL and raw text keep their own modules and switches)."""

READABLE: tuple[str, ...] = tuple(n for n, f in FORMATS.items() if f.reader)
WRITABLE: tuple[str, ...] = tuple(n for n, f in FORMATS.items() if f.writer)


def get(name: str) -> Format:
    try:
        return FORMATS[name]
    except KeyError:
        raise WayframeError(f"format {name!r}: choose one of {', '.join(FORMATS)}") from None
