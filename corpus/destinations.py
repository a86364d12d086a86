"""Outputs the user names (`--out`, `--rejects`, report folders): created exclusively, never over
what the user has.

Every command that writes a file or folder the user named goes through this module:

- `check_output(path, force=...)` refuses, with one line naming the place: a path inside an
  exported version (`exports/NAME/vN`, recognised by its `manifest.json`), one of a workspace's
  own files (`instructions.parquet`, `annotations.parquet`, `maps/`, `journals/`, ...), one of the
  command's own input files, a folder, anything that is not a regular file (a device, a fifo), a
  missing or unwritable folder; and an existing file unless `force`. Paths are compared after
  resolving symlinks, so a link to a workspace's table is refused like the table itself, and
  `force` never lifts these refusals, only the "already exists" one.
- `exclusive_text_file` / `exclusive_write_bytes` stage the content in a temporary file beside
  the target (`.NAME.*.tmp`, fsynced) and publish it with `os.link`, which fails when the target
  exists, so a file that appears meanwhile is never replaced; with `force` the staged file is
  renamed over the old one (`os.replace`, atomic: the old file or the new one, never half).
- `refuse_version_folder(folder)` stops any command writing into a version folder (import
  `--into`, compaction, adjudication, annotation).
- `output_folder(path, force=...)` is `check_output` for folders a command fills (reports).

An OS failure while writing (a full disk, a read-only or /proc destination) becomes a
`WayframeError` naming the file, and the staged temporary file is removed.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TextIO

from wayframe.corpus.store import _fsync_folder, _umask, staging_prefix
from wayframe.schema.errors import WayframeError, WriteError

MANIFEST = "manifest.json"
"""The file that makes a folder an exported (immutable) version."""
WORKSPACE_MARK = "instructions.parquet"
"""The file that makes a folder a workspace or dataset folder."""
WORKSPACE_ENTRIES = frozenset(
    {"instructions.parquet", "annotations.parquet", "maps", "journals", "queues", MANIFEST, "quarantine"}
)
"""A workspace's own entries: no user-named output may be (or lie under) one of them."""

PathLike = str | os.PathLike[str]


def _real(path: PathLike) -> Path:
    return Path(os.path.realpath(os.fspath(path)))


def version_folder_of(path: PathLike) -> Path | None:
    """The exported version folder that `path` (symlinks resolved) is or lies in, if any."""
    real = _real(path)
    for folder in (real, *real.parents):
        if (folder / MANIFEST).is_file() and (folder / WORKSPACE_MARK).exists():
            return folder
    return None


def refuse_version_folder(folder: PathLike, action: str = "write into it") -> None:
    """Raise when `folder` is (or lies in) an exported version: versions never change."""
    version = version_folder_of(folder)
    if version is not None:
        raise WayframeError(
            f"{folder}: is an exported dataset version ({version}); versions are immutable, "
            f"refusing to {action} (export a new version from a workspace instead)"
        )


def _owner(real: Path) -> tuple[str, Path] | None:
    """('version' | 'workspace', folder) when `real` is a version's file or a workspace's own file."""
    for folder in real.parents:
        if (folder / MANIFEST).is_file() and (folder / WORKSPACE_MARK).exists():
            return "version", folder
        if (folder / WORKSPACE_MARK).is_file():
            first = real.relative_to(folder).parts[0]
            if first in WORKSPACE_ENTRIES or first.startswith("."):
                return "workspace", folder
    return None


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return _real(a) == _real(b)


def check_output(path: PathLike, *, force: bool = False, what: str = "output", inputs: Iterable[PathLike] = ()) -> Path:
    """`path` as a Path when a new file may be written there (see the module doc); else one-line
    WayframeError naming `what` and the path."""
    p = Path(path)
    head = f"{what} {p}"
    if p.name in ("", ".", ".."):
        raise WayframeError(f"{head}: not a file name")
    real = _real(p)
    owner = _owner(real)
    if owner is not None:
        kind, folder = owner
        raise WayframeError(
            f"{head}: is a file of the {kind} {folder}; refusing to write there (not even with --force)"
        )
    for source in inputs:
        if _real(source) == real or (p.exists() and Path(source).exists() and _same_file(p, Path(source))):
            raise WayframeError(f"{head}: is this command's input; refusing to write over it (not even with --force)")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as err:
        raise WayframeError(f"{head}: cannot be checked ({err.strerror or err})") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise WayframeError(f"{head}: is a folder; give a file name")
        if not stat.S_ISREG(st.st_mode):
            raise WayframeError(f"{head}: is not a regular file (a device, fifo or socket); refusing to write there")
        if not force:
            raise WayframeError(f"{head}: already exists (refusing to overwrite; give --force to replace it)")
    parent = real.parent
    if not parent.is_dir():
        raise WayframeError(f"{head}: folder {p.parent} does not exist")
    return p


def check_output_folder(path: PathLike, names: Iterable[str], *, force: bool = False, what: str = "--out") -> Path:
    """Refuse (one line) unless each of `names` may be written in the folder `path` (existing or
    not): not a file, not in a version, not a workspace's own entry, an existing one only with `force`."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise WayframeError(f"{what} {folder}: is a file, not a folder")
    refuse_version_folder(folder)
    if folder.is_dir():
        for name in names:
            check_output(folder / name, force=force, what=what)
    else:
        owner = _owner(_real(folder) / "x")
        if owner is not None:
            raise WayframeError(f"{what} {folder}: lies in the {owner[0]} {owner[1]}; refusing to write there")
    return folder


def output_folder(path: PathLike, names: Iterable[str], *, force: bool = False, what: str = "--out") -> Path:
    """The folder `path` (created if missing) when each of `names` may be written in it
    (`check_output_folder`)."""
    folder = check_output_folder(path, names, force=force, what=what)
    if not folder.is_dir():
        try:
            folder.mkdir(parents=True)
        except OSError as err:
            raise WayframeError(f"{what} {folder}: cannot create the folder ({err.strerror or err})") from None
    return folder


def _publish(tmp: Path, target: Path, force: bool, what: str) -> None:
    """Put the staged `tmp` at `target`: exclusively (`os.link`), or replacing it with `force`."""
    if force:
        check_output(target, force=True, what=what)
        os.replace(tmp, target)
        return
    try:
        os.link(tmp, target)
    except FileExistsError:
        raise WayframeError(
            f"{what} {target}: appeared while it was being written (refusing to overwrite; give --force)"
        ) from None
    except OSError as err:
        if err.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK, errno.ENOSYS):
            raise
        # No hard links on this file system: claim the name with O_EXCL, then rename over the claim.
        os.close(os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        os.replace(tmp, target)
        return
    os.unlink(tmp)


def _os_failure(what: str, target: Path, err: OSError) -> WayframeError:
    reason = {errno.ENOSPC: "no space left on the device", errno.EDQUOT: "disk quota exceeded"}.get(
        err.errno or 0, err.strerror or str(err)
    )
    return WriteError(f"{what} {target}: cannot write ({reason}); nothing written")


@contextlib.contextmanager
def exclusive_binary_file(
    path: PathLike, *, force: bool = False, what: str = "output", inputs: Iterable[PathLike] = ()
) -> Iterator[Path]:
    """Yield a staged temporary path to fill; published at `path` when the block succeeds."""
    target = check_output(path, force=force, what=what, inputs=inputs)
    try:
        fd, name = tempfile.mkstemp(dir=target.parent, prefix=staging_prefix(target.name), suffix=".tmp")
    except OSError as err:
        raise _os_failure(what, target, err) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        _publish(tmp, target, force, what)
    except OSError as err:
        raise _os_failure(what, target, err) from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()
    _fsync_folder(target.parent)


@contextlib.contextmanager
def exclusive_text_file(
    path: PathLike, *, force: bool = False, what: str = "output", inputs: Iterable[PathLike] = ()
) -> Iterator[TextIO]:
    """A text handle (UTF-8, no newline translation) whose content appears at `path` only when the
    block succeeds, and only if `path` did not exist (or `force`)."""
    with exclusive_binary_file(path, force=force, what=what, inputs=inputs) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as handle:
            yield handle
            handle.flush()


def exclusive_write_bytes(
    path: PathLike, data: bytes, *, force: bool = False, what: str = "output", inputs: Iterable[PathLike] = ()
) -> Path:
    """Write `data` to a new file `path` (see `exclusive_binary_file`)."""
    with exclusive_binary_file(path, force=force, what=what, inputs=inputs) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(data)
    return Path(path)


def exclusive_write_files(files: dict[Path, bytes], *, force: bool = False, what: str = "output") -> None:
    """Several new files: every one is checked first, so a refusal writes none of them."""
    for target in files:
        check_output(target, force=force, what=what)
    for target, data in files.items():
        exclusive_write_bytes(target, data, force=force, what=what)
