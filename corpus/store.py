"""Atomic file writes and versioned Parquet tables.

A write goes to a temporary file in the destination's folder, is flushed and fsynced, then renamed
over the destination (and the folder is fsynced), so a crash leaves either the old file or the new
one, never half of one. Parquet files carry `wayframe.schema` and `wayframe.schema_version`; reading
refuses a missing or unknown version, a wrong layout or a corrupt file with one line naming the file.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from wayframe.schema.errors import Problem, ValidationError, WayframeError, WriteError

if TYPE_CHECKING:  # the table functions import pyarrow when called: atomic writes (maps, JSON) stay light
    import pyarrow as pa


def _fsync_folder(folder: Path) -> None:
    """Make a rename durable. Not every platform can open a folder; there the rename is all we get."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    """The process umask. Read from /proc where possible: setting and restoring it (the portable
    way) briefly changes it for every thread, and the annotation UI runs worker threads."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def staging_prefix(name: str) -> str:
    """The prefix of a staging file or folder for `name`: hidden, and carrying the writer's process
    id so that `clean_stale_staging` can tell a killed writer's leftovers from a live one's."""
    return f".{name}.{os.getpid()}."


_STAGING_PID = re.compile(r"^\.(?P<name>.+?)\.(?P<pid>\d+)\.[a-z0-9_]{8}(?:\.tmp)?$")


def _writer_alive(name: str) -> bool:
    m = _STAGING_PID.match(name)
    if m is None:
        return True  # not ours to judge: never removed
    pid = int(m["pid"])
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def clean_stale_staging(folder: str | os.PathLike[str], only: tuple[str, ...] = ()) -> list[Path]:
    """Remove the staging files and folders (`.NAME.<pid>.<8 chars>.tmp`, `.import.<pid>.<8 chars>`)
    that a killed writer left in `folder`: those whose process is gone. `only` limits it to those
    NAMEs (in a folder that is not Wayframe's own, e.g. a new workspace's parent). Returns what was
    removed."""
    removed: list[Path] = []
    base = Path(folder)
    try:
        entries = list(base.iterdir())
    except OSError:
        return removed
    for p in entries:
        # `.old` folders are left alone: after a kill mid-swap one may hold the only copy
        if not p.name.startswith(".") or not (p.name.endswith(".tmp") or p.name.startswith(".import.")):
            continue
        m = _STAGING_PID.match(p.name)
        if only and (m is None or m["name"] not in only):
            continue
        if _writer_alive(p.name):
            continue
        try:
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink()
        except OSError:
            continue
        removed.append(p)
    return removed


def _stage(target: Path, data: bytes) -> Path:
    """`data` in a fsynced temporary file beside `target`, with the permissions `target` will have."""
    folder = target.parent
    if not folder.is_dir():
        raise WayframeError(f"{target}: cannot write, folder {folder} does not exist")
    fd, tmp_name = tempfile.mkstemp(dir=folder, prefix=staging_prefix(target.name), suffix=".tmp")
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        if target.exists():
            with contextlib.suppress(OSError):
                os.chmod(tmp, target.stat().st_mode & 0o7777)
        else:
            os.chmod(tmp, 0o666 & ~_umask())
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return tmp


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Replace `path` with `data` atomically; on any failure the old file (if any) is untouched."""
    atomic_write_files({Path(path): data})


def atomic_write_files(files: Mapping[Path, bytes]) -> None:
    """Replace several files together: every one is written and fsynced to a temporary file first,
    and only then are they all renamed into place. A failure while writing (a full disk, a bad
    folder) leaves every old file untouched (and re-raises); only a crash during the final renames,
    a window of a few system calls, can leave some files new and others old."""
    staged: list[tuple[Path, Path]] = []
    target = Path()
    try:
        for path, data in files.items():
            target = Path(path)
            staged.append((_stage(target, data), target))
        for tmp, target in staged:
            os.replace(tmp, target)
    except BaseException as err:
        for tmp, _ in staged:
            with contextlib.suppress(OSError):
                tmp.unlink()
        if isinstance(err, OSError):
            raise write_failure(target, err) from None
        raise
    for folder in dict.fromkeys(target.parent for _, target in staged):
        _fsync_folder(folder)


def write_failure(target: Path, err: OSError) -> WriteError:
    """An OSError while writing `target` as one line naming it (a full disk, a read-only folder)."""
    import errno

    reason = {
        errno.ENOSPC: "no space left on the device",
        errno.EDQUOT: "disk quota exceeded",
        errno.EROFS: "read-only file system",
        errno.EACCES: "permission denied",
        errno.EPERM: "not permitted",
    }.get(err.errno or 0, err.strerror or _one_line(err))
    return WriteError(f"{target}: cannot write ({reason}); nothing was changed")


def atomic_write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> None:
    """`atomic_write_bytes` for text (no newline translation: what you pass is what is stored)."""
    atomic_write_bytes(path, text.encode(encoding))


@contextlib.contextmanager
def atomic_text_file(path: str | os.PathLike[str]) -> Iterator[TextIO]:
    """Write a text file in place of `path` only when the block succeeds (temp file in the same
    folder, fsync, rename)."""
    target = Path(path)
    if not target.parent.is_dir():
        raise WayframeError(f"{target}: cannot write, folder {target.parent} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=staging_prefix(target.name), suffix=".tmp")
    except OSError as err:
        raise write_failure(target, err) from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException as err:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(err, OSError):
            raise write_failure(target, err) from None
        raise


def conform(table: pa.Table, name: str, where: str = "") -> pa.Table:
    """`table` with exactly the named schema (column order, types, version metadata).

    Columns are matched by name; extra columns are refused rather than dropped, so nothing is
    silently lost on write. `where` (e.g. the destination file) names the place in errors."""
    import pyarrow as pa

    from wayframe.schema.tables import schema_for
    from wayframe.schema.validate import check_layout

    schema = schema_for(name)
    where = where or f"{name} table"
    problems = check_layout(table.schema.with_metadata(schema.metadata), name, where)
    extra = [c for c in table.column_names if c not in schema.names]
    if extra:
        problems.append(Problem(where, f"unexpected column(s) {', '.join(extra)}"))
    if problems:
        raise ValidationError(problems)
    columns = []
    for field in schema:
        column = table.column(field.name)
        if not field.nullable and column.null_count:
            raise ValidationError(
                [Problem(f"{where}, field {field.name}", f"{column.null_count} missing (null) value(s)")]
            )
        try:
            columns.append(column.cast(field.type))
        except (pa.ArrowException, ValueError) as err:
            raise ValidationError([Problem(f"{where}, field {field.name}", _one_line(err))]) from None
    return pa.Table.from_arrays(columns, schema=schema)


def table_to_bytes(table: pa.Table, name: str, where: str = "") -> bytes:
    """The Parquet encoding of `table` conformed to the named schema (zstd, with statistics)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    conformed = conform(table, name, where)
    sink = pa.BufferOutputStream()
    pq.write_table(conformed, sink, compression="zstd")
    return sink.getvalue().to_pybytes()


def write_table(table: pa.Table, path: str | os.PathLike[str], name: str) -> None:
    """Write `table` as the named Wayframe table (version metadata added), atomically."""
    atomic_write_bytes(path, table_to_bytes(table, name, str(path)))


def open_table(path: str | os.PathLike[str], name: str | None = None) -> tuple[pa.Table | None, list[Problem]]:
    """Read a Wayframe Parquet file and report every layout problem instead of raising.

    `name` None takes the table name from the file's metadata. Returns the table conformed to its
    schema (None when it cannot be used) and the problems found."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from wayframe.schema.tables import TABLES, schema_for, table_name_of
    from wayframe.schema.validate import check_layout, loose_type

    where = str(path)
    p = Path(path)
    if not p.exists():
        return None, [Problem(where, "no such file")]
    if p.is_dir():
        return None, [Problem(where, "is a folder, expected a Parquet file")]
    try:
        # One read into memory: no file handle left open, and one consistent snapshot of the file.
        file = pq.ParquetFile(pa.BufferReader(p.read_bytes()))
        stored = file.schema_arrow
    except (pa.ArrowException, OSError, ValueError) as err:
        return None, [Problem(where, f"not a readable Parquet file (corrupt or truncated?): {_one_line(err)}")]
    if name is None:
        name = table_name_of(stored)
        if name is None:
            return None, [Problem(where, "no wayframe.schema in the Parquet metadata (not written by Wayframe?)")]
        if name not in TABLES:
            return None, [Problem(where, f"unknown table kind {name!r} (known: {', '.join(TABLES)})")]
    problems = check_layout(stored, name, where)
    if problems:
        return None, problems
    try:
        table = file.read(columns=TABLES[name].names)
    except (pa.ArrowException, OSError, ValueError) as err:
        return None, [Problem(where, f"not a readable Parquet file (corrupt or truncated?): {_one_line(err)}")]
    # Other writers differ in nullability flags and list item names; nulls are found by the row checks.
    loose = pa.schema([pa.field(f.name, loose_type(f.type)) for f in TABLES[name]], metadata=schema_for(name).metadata)
    try:
        columns = [table.column(f.name).cast(f.type) for f in loose]
    except (pa.ArrowException, ValueError) as err:
        return None, [Problem(where, f"columns cannot be read as the {name} layout: {_one_line(err)}")]
    return pa.Table.from_arrays(columns, schema=loose), []


def read_table(path: str | os.PathLike[str], name: str) -> pa.Table:
    """Read the named Wayframe table from `path`; ValidationError (one line, naming the file) if
    the file is missing, corrupt, of another table, of a missing/unknown version or wrong layout."""
    table, problems = open_table(path, name)
    if problems or table is None:
        raise ValidationError(problems or [Problem(str(path), "cannot be read")])
    return table


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or type(err).__name__


@contextlib.contextmanager
def atomic_folder(dest: str | os.PathLike[str], *, replace: bool = False) -> Iterator[Path]:
    """Build a folder beside `dest` and rename it into place when the block ends without error.

    On error the half-built folder is removed and `dest` is untouched. If `dest` exists it is
    refused unless `replace=True`, in which case the old folder is moved aside, the new one renamed
    in, and only then the old one deleted (never a moment without one of them on disk)."""
    target = Path(dest)
    parent = target.parent
    if not parent.is_dir():
        raise WayframeError(f"{target}: cannot create, folder {parent} does not exist")
    if target.exists() and not replace:
        raise WayframeError(f"{target}: already exists (refusing to overwrite)")
    try:
        build = Path(tempfile.mkdtemp(dir=parent, prefix=staging_prefix(target.name), suffix=".tmp"))
        os.chmod(build, 0o777 & ~_umask())  # mkdtemp makes it private; the result is an ordinary folder
    except OSError as err:
        raise write_failure(target, err) from None
    try:
        yield build
        for sub in [build, *(d for d in build.rglob("*") if d.is_dir())]:
            _fsync_folder(sub)
        if target.exists():
            if not replace:
                raise WayframeError(f"{target}: appeared while it was being built (refusing to overwrite)")
            old = Path(tempfile.mkdtemp(dir=parent, prefix=staging_prefix(target.name), suffix=".old"))
            os.replace(target, old / target.name)
            try:
                os.replace(build, target)
            except BaseException:
                os.replace(old / target.name, target)
                shutil.rmtree(old, ignore_errors=True)
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(build, target)
    except BaseException as err:
        shutil.rmtree(build, ignore_errors=True)
        if isinstance(err, OSError):
            raise write_failure(target, err) from None
        raise
    _fsync_folder(parent)
