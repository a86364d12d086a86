"""Releasing a workspace: freeze it as the next immutable version `exports/<name>/v<N>/`.

A version is written into a hidden folder beside its final place and renamed into place in one
step (`corpus.store.atomic_folder`), so a crash leaves the complete version or nothing; its files
are then made read-only. Exporting content identical to the latest version (same
`versions.table_hash`) makes no new version. The manifest's fields are described in
`corpus.datasets.versions`, which reads, verifies and compares versions.
"""

from __future__ import annotations

import json
import os
import stat
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from wayframe.corpus.annotation.workspace import compact
from wayframe.corpus.datasets.folder import MANIFEST, read_checked, write_dataset_files
from wayframe.corpus.datasets.versions import (
    CONTENT_HASH_METHOD,
    MANIFEST_FORMAT,
    check_name,
    data_files,
    exports_root,
    file_sha256,
    files_hash,
    manifest_hash,
    read_manifest,
    table_hash,
    table_summary,
    version_numbers,
)
from wayframe.corpus.destinations import refuse_version_folder
from wayframe.corpus.store import atomic_folder, atomic_write_text, clean_stale_staging
from wayframe.schema.errors import WayframeError
from wayframe.schema.tables import SCHEMA_VERSION


@dataclass(frozen=True, slots=True)
class ExportResult:
    spec: str
    path: Path
    created: bool  # False: the content equals the latest version, nothing was written
    manifest: dict[str, Any]


def export_version(
    workspace: str | os.PathLike[str],
    *,
    name: str | None = None,
    message: str = "",
    root: str | os.PathLike[str] | None = None,
    now: datetime | None = None,
) -> ExportResult:
    """Freeze a workspace (its journals compacted first) or dataset folder as the next version of
    `name` (default: the folder's name). The tables are checked (`validate.check_tables`), hashed
    (`versions.table_hash`) and rewritten; nothing is written when they have problems or equal the
    latest version."""
    source = Path(workspace)
    if not (source / "instructions.parquet").is_file():
        raise WayframeError(f"{source}: no such workspace or dataset folder (no instructions.parquet)")
    if (source / "journals").is_dir():
        compact(source)
    name = check_name(name or source.resolve().name)
    instructions, annotations, maps = read_checked(source, "not exported")
    content = table_hash(instructions, annotations, maps)
    base = exports_root(root, start=source)  # the workspace's project, wherever this runs from
    numbers = version_numbers(name, base)
    if numbers:
        latest = base / name / f"v{numbers[-1]}"
        previous = read_manifest(latest)
        if previous.get("content_hash") == content:
            return ExportResult(previous["spec"], latest, False, previous)
    number = numbers[-1] + 1 if numbers else 1
    try:
        (base / name).mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise WayframeError(
            f"{base / name}: cannot create the version's folder ({err.strerror}; exports root {base})"
        ) from None
    target = base / name / f"v{number}"
    refuse_version_folder(base / name, "export a version into it")
    clean_stale_staging(base / name)
    with atomic_folder(target) as build:
        write_dataset_files(build, instructions, annotations, maps)
        files = {
            rel: {"sha256": file_sha256(build / rel), "bytes": (build / rel).stat().st_size}
            for rel in data_files(build)
        }
        manifest = _manifest(
            instructions,
            annotations,
            maps,
            name=name,
            number=number,
            parent=f"{name}@v{numbers[-1]}" if numbers else None,
            message=message,
            source=source,
            files=files,
            content=content,
            now=now,
        )
        manifest["manifest_hash"] = manifest_hash(manifest)
        atomic_write_text(build / MANIFEST, json.dumps(manifest, indent=2, ensure_ascii=False) + "\n")
        _make_read_only(build)
        build.chmod(0o755)  # the temporary folder it was built in is private
    return ExportResult(f"{name}@v{number}", target, True, manifest)


def _manifest(
    instructions: Any,
    annotations: Any,
    maps: dict[str, Any],
    *,
    name: str,
    number: int,
    parent: str | None,
    message: str,
    source: Path,
    files: dict[str, dict[str, Any]],
    content: str,
    now: datetime | None,
) -> dict[str, Any]:
    summary = table_summary(instructions, annotations, maps)
    return {
        "format": MANIFEST_FORMAT,
        "name": name,
        "version": number,
        "spec": f"{name}@v{number}",
        "parent": parent,
        "created": (now or datetime.now(UTC)).astimezone(UTC).isoformat(timespec="seconds"),
        "message": message,
        "source": str(source.resolve()),
        "schema_version": SCHEMA_VERSION,
        "wayframe_version": _wayframe_version(),
        "rows": summary["rows"],
        "frames": summary["frames"],
        "annotators": summary["annotators"],
        "files": files,
        "files_hash": files_hash(files),
        "content_hash": content,
        "content_hash_method": CONTENT_HASH_METHOD,
        "manifest_hash": "",  # set last, over every other field (versions.manifest_hash)
    }


def _wayframe_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("wayframe")
    except PackageNotFoundError:
        return "0+unknown"


def _make_read_only(folder: Path) -> None:
    for p in folder.rglob("*"):
        if p.is_file():
            p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
