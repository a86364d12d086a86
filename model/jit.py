"""The `njit` every numba kernel in `wayframe.model` is decorated with, and where compiled code is kept.

Compiled kernels are cached per user in `$WAYFRAME_CACHE/numba/<digest>` (default
`~/.cache/wayframe/`), never next to the sources (which may be read-only). The digest covers the
sources of every module that holds kernels (decode/, features/, systems/ and this file): a kernel
inlines the kernels and constants it calls from other files, which numba's own per-file staleness
check does not see, so any change there starts a fresh cache instead of loading stale machine code.

A process that decodes one short instruction (`wayframe follow`) may instead run the kernels as the
plain Python functions they are written as (`interpret_kernels()`, before any kernel module is
imported): the same code and the same float64 arithmetic, without importing numba or loading
machine code, which costs more than such a decode.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

KERNEL_FOLDERS = ("decode", "features", "systems")
_interpret = False
_compiled = False  # a kernel was handed to numba: this process's kernels stay compiled


def cache_root() -> Path:
    """`$WAYFRAME_CACHE` (the variable names the cache root), else `~/.cache/wayframe`."""
    root = os.environ.get("WAYFRAME_CACHE")
    return Path(root).expanduser() if root else Path.home() / ".cache" / "wayframe"


def source_digest() -> str:
    """A digest of the kernel-holding sources (names and bytes)."""
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256(Path(__file__).read_bytes())
    for folder in KERNEL_FOLDERS:
        for path in sorted((here / folder).glob("*.py")):
            digest.update(f"{folder}/{path.name}".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def numba_cache_dir() -> Path:
    """Where this installation's compiled kernels are cached."""
    return cache_root() / "numba" / source_digest()


def _point_numba_cache() -> None:
    path = str(numba_cache_dir())
    # numba reads the variable at import and again whenever it reloads its configuration
    os.environ["NUMBA_CACHE_DIR"] = path
    from numba.core import config

    config.CACHE_DIR = path  # type: ignore[attr-defined]


def interpret_kernels() -> bool:
    """Run every kernel as plain Python in this process (True), if no kernel was decorated yet
    (False: too late, they stay compiled)."""
    global _interpret
    if not _compiled:
        _interpret = True
    return _interpret


def interpreting() -> bool:
    """Whether the kernels of this process run as plain Python."""
    return _interpret


def njit(*args: Any, **options: Any) -> Any:
    """`numba.njit(cache=True, ...)` with the cache in the user's folder; used as `@njit(...)` or
    `@njit`. Returns the function itself when the process interprets its kernels."""

    def decorate(fn: Callable[..., Any]) -> Any:
        global _compiled
        if _interpret:
            return fn
        import numba

        if not _compiled:
            _point_numba_cache()
            _compiled = True
        return numba.njit(**{"cache": True, **options})(fn)

    if len(args) == 1 and callable(args[0]) and not options:
        return decorate(args[0])
    return decorate
