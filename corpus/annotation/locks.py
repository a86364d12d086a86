"""The workspace lock: one writer of a workspace's Parquet tables at a time, across processes.

Compaction, adjudication and import all rewrite `instructions.parquet` / `annotations.parquet` of a
workspace; each holds this lock while it does, so their read-modify-write cycles cannot interleave.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

LOCK_FILE = ".compact.lock"


@contextlib.contextmanager
def compact_lock(folder: str | os.PathLike[str]) -> Iterator[None]:
    """Serialises writers of the workspace's Parquet tables (compaction, adjudication, import), across
    processes: an flock on WORKSPACE/.compact.lock. Not re-entrant."""
    fd = os.open(Path(folder) / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)
