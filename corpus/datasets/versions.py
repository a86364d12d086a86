"""Dataset versions: immutable, hashed snapshots of a workspace under `exports/<name>/v<N>/`.

```
exports/<name>/v3/
  instructions.parquet  annotations.parquet  maps/<map_id>.json     (a dataset folder)
  manifest.json     schema and wayframe versions, parent, time, message, row counts, frame
                    distribution, annotators, the SHA-256 of every file, one content hash
```

Versions are written by `corpus.annotation.release.export_version` (it needs the workspace); this
module names, finds, reads, hashes, verifies and compares them. `verify` recomputes every file's
hash and names each file changed, missing or added since export; when the files match, it checks
the manifest's content hash and row counts, and the tables themselves with the dataset validator. The exports root is the project's `exports/`
(found by `exports_root` from a workspace or the current folder: a `wayframe.toml`, or a
`pyproject.toml` beside `exports/`) unless `WAYFRAME_EXPORTS` or an explicit root says otherwise. A version is named `NAME@vN`
(`NAME@latest` for the newest).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wayframe.corpus.datasets.columns import annotation_rows
from wayframe.corpus.datasets.folder import MANIFEST, folder_maps, read_annotations
from wayframe.corpus.datasets.validate import check_tables
from wayframe.schema.errors import Problem, WayframeError

EXPORTS_ENV = "WAYFRAME_EXPORTS"
MANIFEST_FORMAT = "wayframe-dataset-version/1"
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][\w.-]*$")
SPEC_PATTERN = re.compile(r"^(?P<name>[A-Za-z0-9][\w.-]*)@(?:v(?P<n>\d+)|(?P<latest>latest))$")
_VERSION_DIR = re.compile(r"^v(\d+)$")
CONTENT_HASH_METHOD = (
    "wayframe.corpus.datasets.versions.table_hash (wayframe-tables/1): SHA-256 of the tables' column values, "
    "rows sorted, and the maps' JSON; not Dataset.content_hash()"
)
"""Says in every manifest which hash `content_hash` is: model files and evaluation reports record
`Dataset.content_hash()` (a row-by-row serialization), a different number for the same content."""


# ----------------------------------------------------------------------------- names and places


PROJECT_FILE = "wayframe.toml"


def exports_root(root: str | os.PathLike[str] | None = None, *, start: str | os.PathLike[str] | None = None) -> Path:
    """The folder holding every exported dataset, wherever the command runs from: `root`, else
    `$WAYFRAME_EXPORTS`, else the project's: walking up from `start` (a workspace) and then from
    the current folder, the first folder that holds a `wayframe.toml` (its `exports = "..."`,
    relative to it, default `exports/`) or a `pyproject.toml` beside an `exports/` folder; else the
    project this wayframe is installed from when it has `exports/`; else `./exports`."""
    if root is not None:
        return Path(root)
    if os.environ.get(EXPORTS_ENV):
        return Path(os.environ[EXPORTS_ENV])
    for origin in (start, Path.cwd()):
        if origin is None:
            continue
        for folder in (Path(origin).resolve(), *Path(origin).resolve().parents):
            found = _project_exports(folder)
            if found is not None:
                return found
    installed = Path(__file__).resolve().parents[2]  # the source tree of an editable install
    if (installed / "pyproject.toml").is_file() and (installed / "exports").is_dir():
        return installed / "exports"
    return Path("exports")


def _project_exports(folder: Path) -> Path | None:
    """The exports folder of the project rooted at `folder`, or None when `folder` is no project root."""
    project = folder / PROJECT_FILE
    if project.is_file():
        import tomllib

        try:
            config = tomllib.loads(project.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
            raise WayframeError(f"{project}: not readable TOML ({err})") from None
        value = config.get("exports", "exports")
        if not isinstance(value, str) or not value:
            raise WayframeError(f"{project}: exports must be a folder name, not {value!r}")
        return folder / value
    if (folder / "pyproject.toml").is_file() and (folder / "exports").is_dir():
        return folder / "exports"
    return None


def is_spec(text: str) -> bool:
    """Does `text` name a version (`NAME@vN` or `NAME@latest`)?"""
    return SPEC_PATTERN.fullmatch(text) is not None


def parse_spec(spec: str) -> tuple[str, int | None]:
    """`"corpus@v3"` -> ("corpus", 3); `"corpus@latest"` -> ("corpus", None)."""
    m = SPEC_PATTERN.fullmatch(spec)
    if m is None:
        raise WayframeError(f"{spec!r}: not a dataset version; write NAME@vN (e.g. corpus@v2) or NAME@latest")
    return m["name"], None if m["latest"] else int(m["n"])


NAME_MAX = 100
"""The longest dataset name: it is a folder name and part of every spec."""


def check_name(name: str) -> str:
    """`name` when it is a dataset name: the whole of it matches NAME_PATTERN (a trailing newline
    does not slip past `$`), at most NAME_MAX characters."""
    if len(name) > NAME_MAX:
        raise WayframeError(f"dataset name of {len(name)} characters: at most {NAME_MAX}")
    if not NAME_PATTERN.fullmatch(name):
        raise WayframeError(
            f"dataset name {name!r}: use letters, digits, '.', '_' or '-', starting with a letter or digit"
        )
    return name


def version_numbers(name: str, root: str | os.PathLike[str] | None = None) -> list[int]:
    """The version numbers of `name` present on disk, ascending (hidden half-built folders ignored)."""
    folder = exports_root(root) / name
    if not folder.is_dir():
        return []
    found = []
    for child in folder.iterdir():
        m = _VERSION_DIR.match(child.name)
        if m and (child / MANIFEST).is_file():
            found.append(int(m[1]))
    return sorted(found)


def resolve(spec: str, root: str | os.PathLike[str] | None = None) -> Path:
    """The folder of version `NAME@vN` (or `NAME@latest`); WayframeError naming what exists if absent."""
    name, number = parse_spec(spec)
    numbers = version_numbers(name, root)
    base = exports_root(root)
    if not numbers:
        names = (
            sorted(p.name for p in base.iterdir() if p.is_dir() and version_numbers(p.name, root))
            if base.is_dir()
            else []
        )
        known = f"exported datasets: {', '.join(names)}" if names else "nothing has been exported there yet"
        raise WayframeError(f"{spec}: no dataset named {name!r} in {base} ({known})")
    if number is None:
        number = numbers[-1]
    if number not in numbers:
        raise WayframeError(f"{spec}: {name} has no version {number} (versions: {', '.join(f'v{n}' for n in numbers)})")
    return base / name / f"v{number}"


def read_manifest(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """A version's manifest (bounded in size and nesting); WayframeError when it is missing,
    unreadable or not a manifest. Its fields are checked by `verify_version`; the few that naming
    and listing need (spec, created, content_hash, rows) are checked here."""
    from wayframe.corpus.limits import loads, read_capped

    path = Path(folder) / MANIFEST
    if not path.exists() and not path.is_symlink():
        raise WayframeError(f"{path}: no manifest (not an exported dataset version)")
    manifest = loads(read_capped(path, "manifest", "WAYFRAME_MAX_MANIFEST_BYTES"), str(path))
    if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
        raise WayframeError(f"{path}: not a {MANIFEST_FORMAT} manifest")
    for key, kind in (("spec", str), ("created", str), ("content_hash", str), ("rows", dict), ("files", dict)):
        if not isinstance(manifest.get(key), kind):
            raise WayframeError(f"{path}: field {key!r} is missing or not {_kind_name(kind)} (manifest damaged)")
    return manifest


def version_info(spec: str, root: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """What an evaluation report records about the version it ran on: spec, path, content hash."""
    folder = resolve(spec, root)
    m = read_manifest(folder)
    return {
        "spec": m["spec"],
        "name": m["name"],
        "version": m["version"],
        "path": str(folder),
        "content_hash": m["content_hash"],
        "created": m["created"],
    }


@dataclass(frozen=True, slots=True)
class VersionSummary:
    spec: str
    path: Path
    created: str
    message: str
    instructions: int
    annotations: int
    gold: int
    content_hash: str


def list_versions(root: str | os.PathLike[str] | None = None, name: str | None = None) -> list[VersionSummary]:
    """Every version under the exports root (or of one dataset), by name then number."""
    base = exports_root(root)
    names = [name] if name else sorted(p.name for p in base.iterdir() if p.is_dir()) if base.is_dir() else []
    out = []
    for n in names:
        for v in version_numbers(n, root):
            folder = base / n / f"v{v}"
            m = read_manifest(folder)
            rows = m.get("rows", {})
            out.append(
                VersionSummary(
                    m["spec"],
                    folder,
                    m["created"],
                    m.get("message", ""),
                    rows.get("instructions", 0),
                    rows.get("annotations", 0),
                    rows.get("gold", 0),
                    m["content_hash"],
                )
            )
    return out


# ----------------------------------------------------------------------------- hashing


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def data_files(folder: Path) -> Iterator[str]:
    """Relative paths (POSIX) of the files of a version, the manifest excluded."""
    for p in sorted(folder.rglob("*")):
        if p.is_file() and p.name != MANIFEST:
            yield p.relative_to(folder).as_posix()


def files_hash(files: dict[str, dict[str, Any]]) -> str:
    """One SHA-256 over the sorted `path sha256` lines of the files."""
    h = hashlib.sha256()
    for rel in sorted(files):
        h.update(f"{rel} {files[rel]['sha256']}\n".encode())
    return h.hexdigest()


# ----------------------------------------------------------------------------- hashes of tables


def table_hash(instructions: Any, annotations: Any, maps: dict[str, Any]) -> str:
    """SHA-256 of the content of a dataset's tables and maps, independent of the Parquet encoding
    and of row order (rows sorted by id, annotations by instruction and annotator): column values
    are hashed from their Arrow buffers, so 100,000 instructions hash in well under a second."""
    import pyarrow.compute as pc

    from wayframe.corpus.world.floor import map_to_json
    from wayframe.schema.tables import TABLES

    h = hashlib.sha256(b"wayframe-tables/1\n")
    orders = {
        "instructions": [("id", "ascending")],
        "annotations": [("instruction_id", "ascending"), ("annotator", "ascending")],
    }
    for name, table in (("instructions", instructions), ("annotations", annotations)):
        table = table.take(pc.sort_indices(table, sort_keys=orders[name]))
        h.update(f"{name} {table.num_rows}\n".encode())
        for f in TABLES[name]:
            h.update(f"{f.name}\n".encode())
            _digest(h, table.column(f.name).combine_chunks())
    for map_id in sorted(maps):
        h.update(f"map {map_id}\n".encode())
        h.update(map_to_json(maps[map_id]).encode("utf-8"))
    return h.hexdigest()


def _digest(h: Any, arr: Any) -> None:
    """Feed an Arrow array's values (and nulls) into `h`, the same bytes for the same values."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.compute as pc

    t = arr.type
    h.update(len(arr).to_bytes(8, "little"))
    h.update(np.packbits(arr.is_null().to_numpy(zero_copy_only=False)).tobytes())
    if pa.types.is_string(t) or pa.types.is_large_string(t):
        lengths = pc.fill_null(pc.binary_length(arr), 0).to_numpy(zero_copy_only=False).astype(np.int64)
        h.update(lengths.tobytes())
        width = 8 if pa.types.is_large_string(t) else 4
        offsets = np.frombuffer(arr.buffers()[1], dtype=f"<i{width}")[arr.offset : arr.offset + len(arr) + 1]
        data = arr.buffers()[2]
        if data is not None and len(offsets):
            h.update(memoryview(data)[int(offsets[0]) : int(offsets[-1])])
    elif pa.types.is_list(t) or pa.types.is_large_list(t):
        lengths = pc.fill_null(pc.list_value_length(arr), 0).to_numpy(zero_copy_only=False).astype(np.int64)
        h.update(lengths.tobytes())
        _digest(h, arr.flatten())
    elif pa.types.is_struct(t):
        for i in range(t.num_fields):
            _digest(h, pc.struct_field(arr, [i]))
    elif pa.types.is_timestamp(t):
        h.update(pc.fill_null(arr.cast(pa.int64()), 0).to_numpy(zero_copy_only=False).astype("<i8").tobytes())
    elif pa.types.is_boolean(t):
        h.update(pc.fill_null(arr, False).to_numpy(zero_copy_only=False).astype(np.uint8).tobytes())
    elif pa.types.is_integer(t):
        h.update(pc.fill_null(arr, 0).to_numpy(zero_copy_only=False).astype("<i8").tobytes())
    elif pa.types.is_floating(t):
        h.update(pc.fill_null(arr, 0.0).to_numpy(zero_copy_only=False).astype("<f8").tobytes())
    else:
        raise TypeError(f"cannot hash a column of type {t}")


# ----------------------------------------------------------------------------- verify


@dataclass(frozen=True, slots=True)
class VerifyResult:
    spec: str
    path: Path
    checked: int
    changed: tuple[str, ...] = ()
    missing: tuple[str, ...] = ()
    added: tuple[str, ...] = ()
    manifest_problems: tuple[str, ...] = field(default=())
    content_problems: tuple[Problem, ...] = field(default=())  # the dataset validator's, files unchanged

    @property
    def ok(self) -> bool:
        return not (self.changed or self.missing or self.added or self.manifest_problems or self.content_problems)

    def problems(self) -> list[str]:
        out = [f"{self.path / rel}: changed since export (SHA-256 differs)" for rel in self.changed]
        out += [f"{self.path / rel}: missing (listed in the manifest)" for rel in self.missing]
        out += [f"{self.path / rel}: added after export (not in the manifest)" for rel in self.added]
        out += [f"{self.path / MANIFEST}: {p}" for p in self.manifest_problems]
        out += [str(p) for p in self.content_problems]
        return out


def verify_version(spec: str, root: str | os.PathLike[str] | None = None) -> VerifyResult:
    """Check a version against its manifest: every listed file (confined to the version, no
    symlinks) with its size and SHA-256, files missing or added, the manifest's own hash over every
    field, its spec against the folder it sits in, its content hash and row counts, and the tables
    with the dataset validator."""
    folder = resolve(spec, root)
    m = read_manifest(folder)
    manifest_problems = _manifest_shape_problems(folder, m)
    listed_raw = m.get("files")
    listed: dict[str, dict[str, Any]] = listed_raw if isinstance(listed_raw, dict) else {}
    links, present = _walk_version(folder)
    manifest_problems += [f"{rel}: is a symbolic link; a version holds only its own files" for rel in links]
    changed, missing = [], []
    for rel, entry in sorted(listed.items()):
        problem = _listed_path_problem(rel)
        if problem:
            manifest_problems.append(f"files lists {rel!r}: {problem}")
            continue
        if not isinstance(entry, dict):
            manifest_problems.append(f"files[{rel!r}] is not an object with sha256 and bytes")
            continue
        if rel not in present:
            missing.append(rel)
        elif (folder / rel).stat().st_size != entry.get("bytes") or file_sha256(folder / rel) != entry.get("sha256"):
            changed.append(rel)
    added = [rel for rel in sorted(present) if rel not in listed]
    content_problems: list[Problem] = []
    try:
        hashed = files_hash(listed)
    except (KeyError, TypeError):
        hashed = ""
    if hashed != m.get("files_hash"):
        manifest_problems.append("the file list does not match the manifest's files_hash (manifest edited?)")
    if not (changed or missing or added or links) and all(
        (folder / f).is_file() for f in ("instructions.parquet", "annotations.parquet")
    ):
        manifest_problems += _content_problems(folder, m)
        # the tables are checked whatever the manifest says: a re-hashed forgery is still invalid
        from wayframe.corpus.store import open_table

        instructions, layout = open_table(folder / "instructions.parquet", "instructions")
        content_problems = list(layout)
        if instructions is not None:
            try:
                annotations = read_annotations(folder)
                content_problems += check_tables(instructions, annotations, folder_maps(folder), str(folder))
            except WayframeError as err:
                content_problems.append(Problem(str(folder), str(err)))
    listed_spec = m.get("spec")
    spec_text = listed_spec if isinstance(listed_spec, str) else f"{folder.parent.name}@{folder.name}"
    return VerifyResult(
        spec_text,
        folder,
        len(listed),
        tuple(changed),
        tuple(missing),
        tuple(added),
        tuple(manifest_problems),
        tuple(content_problems),
    )


MANIFEST_FIELDS: dict[str, type | tuple[type, ...]] = {
    "format": str,
    "name": str,
    "version": int,
    "spec": str,
    "parent": (str, type(None)),
    "created": str,
    "message": str,
    "source": str,
    "schema_version": str,
    "wayframe_version": str,
    "rows": dict,
    "frames": dict,
    "annotators": dict,
    "files": dict,
    "files_hash": str,
    "content_hash": str,
    "content_hash_method": str,
    "manifest_hash": str,
}
"""Every field of a manifest and its JSON type; `manifest_hash` covers all the others."""


def manifest_hash(manifest: dict[str, Any]) -> str:
    """SHA-256 of the manifest's canonical JSON (sorted keys), `manifest_hash` itself left out: any
    edit of any field (a message, a count, the spec) changes it."""
    body = {k: v for k, v in manifest.items() if k != "manifest_hash"}
    text = json.dumps(body, sort_keys=True, ensure_ascii=False, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def _manifest_shape_problems(folder: Path, m: dict[str, Any]) -> list[str]:
    """Fields missing, of the wrong type or unknown; a hash that does not cover them; a spec that
    is not the folder's own (`exports/NAME/vN` must say `NAME@vN`)."""
    out = []
    for key, kind in MANIFEST_FIELDS.items():
        if key not in m:
            out.append(f"has no {key!r} field")
        elif not isinstance(m[key], kind) or (kind is int and isinstance(m[key], bool)):
            out.append(f"field {key!r} is {type(m[key]).__name__}, expected {_kind_name(kind)}")
    out += [f"unknown field {key!r}" for key in sorted(set(m) - set(MANIFEST_FIELDS))]
    if isinstance(m.get("manifest_hash"), str) and m["manifest_hash"] != manifest_hash(m):
        out.append("manifest_hash does not match the manifest's fields (manifest edited?)")
    here = f"{folder.parent.name}@{folder.name}"
    if m.get("spec") != here or m.get("name") != folder.parent.name or f"v{m.get('version')}" != folder.name:
        out.append(
            f"says it is {m.get('spec')!r} (name {m.get('name')!r}, version {m.get('version')!r}) "
            f"but sits in {folder.parent.name}/{folder.name}, the place of {here} (moved or copied?)"
        )
    return out


def _kind_name(kind: type | tuple[type, ...]) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    names = {str: "text", int: "an integer", dict: "an object", type(None): "null"}
    return " or ".join(names.get(k, k.__name__) for k in kinds)


def _listed_path_problem(rel: Any) -> str | None:
    """Why a path listed in the manifest cannot be one of the version's files, or None."""
    if not isinstance(rel, str) or not rel:
        return "not a relative path"
    parts = rel.split("/")
    if rel.startswith("/") or "\\" in rel or any(p in ("", ".", "..") for p in parts) or ":" in parts[0]:
        return "not a plain relative path inside the version (no '..', no absolute path)"
    if any(ord(c) < 32 for c in rel):
        return "holds control characters"
    return None


def _walk_version(folder: Path) -> tuple[list[str], set[str]]:
    """(symbolic links, regular files) under `folder` as POSIX relative paths, the manifest left out;
    links are never followed, other kinds of file (fifos) count as links: not a version's."""
    links: list[str] = []
    files: set[str] = set()
    for path in (folder, folder.parent):
        if path.is_symlink():
            links.append(path.name)
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        base = Path(dirpath)
        for name in [*dirnames, *filenames]:
            p = base / name
            rel = p.relative_to(folder).as_posix()
            if p.is_symlink():
                links.append(rel)
            elif name in filenames and rel != MANIFEST:
                if p.is_file():
                    files.add(rel)
                else:
                    links.append(rel)
        dirnames[:] = [d for d in dirnames if not (base / d).is_symlink()]
    return sorted(links), files


def table_summary(instructions: Any, annotations: Any, maps: dict[str, Any]) -> dict[str, Any]:
    """The manifest fields that the tables determine: `rows` (counts), `frames` (gold segments per
    frame), `annotators` (annotations per annotator); `verify` recomputes them."""
    import pyarrow.compute as pc

    from wayframe.schema.frames import VALID_FRAMES

    gold = annotations.filter(annotations.column("gold"))
    frames_col = pc.struct_field(pc.list_flatten(gold.column("segments")), "frame")
    frames = {d["values"]: d["counts"] for d in pc.value_counts(frames_col).to_pylist()} if len(frames_col) else {}
    annotators = (
        {d["values"]: d["counts"] for d in pc.value_counts(annotations.column("annotator")).to_pylist()}
        if annotations.num_rows
        else {}
    )
    return {
        "rows": {
            "instructions": instructions.num_rows,
            "annotations": annotations.num_rows,
            "gold": gold.num_rows,
            "gold_segments": len(frames_col),
            "maps": len(maps),
        },
        "frames": {str(f): frames[str(f)] for f in VALID_FRAMES if frames.get(str(f))},
        "annotators": dict(sorted(annotators.items())),
    }


def _content_problems(folder: Path, m: dict[str, Any]) -> list[str]:
    """The manifest's content hash and row counts against the (unchanged) files: catches a manifest
    edited by hand outside its file list (files_hash covers only that)."""
    from wayframe.corpus.store import open_table

    instructions, problems = open_table(folder / "instructions.parquet", "instructions")
    if instructions is None:
        return [str(p) for p in problems]
    try:
        annotations = read_annotations(folder)
        maps = folder_maps(folder)
    except WayframeError as err:
        return [str(err)]
    out = []
    if table_hash(instructions, annotations, maps) != m.get("content_hash"):
        out.append("content_hash does not match the tables and maps (manifest edited?)")
    try:
        actual = table_summary(instructions, annotations, maps)
    except (KeyError, TypeError, ValueError) as err:  # tables the validator will reject anyway
        return [*out, f"cannot summarise the tables ({err})"]
    listed_rows = m.get("rows")
    rows: dict[str, Any] = listed_rows if isinstance(listed_rows, dict) else {}
    for key, value in actual["rows"].items():
        if rows.get(key) != value:
            out.append(f"rows.{key} is {rows.get(key)!r}, the table has {value} rows (manifest edited?)")
    for key in ("frames", "annotators"):
        if m.get(key) != actual[key]:
            out.append(f"{key} does not match the tables (manifest edited?)")
    return out


# ----------------------------------------------------------------------------- diff


def dataset_folder(spec: str | os.PathLike[str], root: str | os.PathLike[str] | None = None) -> Path:
    """A version spec (under `root`) or a dataset folder path -> the folder."""
    text = os.fspath(spec)
    if not Path(text).exists() and is_spec(text):
        return resolve(text, root)
    folder = Path(text)
    if not (folder / "instructions.parquet").is_file():
        raise WayframeError(f"{text}: neither a dataset version (NAME@vN) nor a dataset folder")
    return folder


@dataclass(frozen=True, slots=True)
class AnnotationChange:
    """One (instruction, annotator) annotation that differs between two datasets."""

    instruction_id: str
    annotator: str
    kind: str  # "added", "removed" or "changed"
    removed: tuple[str, ...]  # segments only before, as "EDL2[3:7]"
    added: tuple[str, ...]  # segments only after
    gold: tuple[bool | None, bool | None]
    status: tuple[str | None, str | None]

    def describe(self) -> str:
        parts = [f"-{s}" for s in self.removed] + [f"+{s}" for s in self.added]
        before, after = self.gold
        if before != after and before is not None and after is not None:
            parts.append("now gold" if after else "no longer gold")
        elif after and self.kind == "added":
            parts.append("gold")
        if self.status[0] != self.status[1] and None not in self.status:
            parts.append(f"status {self.status[0]} -> {self.status[1]}")
        what = {"added": "new annotation", "removed": "annotation removed", "changed": ""}[self.kind]
        body = " ".join(parts) or "(no segments)"
        return f"{self.instruction_id} {self.annotator}: {what + ': ' if what else ''}{body}"


@dataclass(frozen=True)
class DatasetDiff:
    a: str
    b: str
    added: tuple[str, ...]  # instruction ids only in b
    removed: tuple[str, ...]  # instruction ids only in a
    edited: tuple[tuple[str, tuple[str, ...]], ...]  # (id, fields whose value changed)
    reannotated: tuple[AnnotationChange, ...]

    @property
    def empty(self) -> bool:
        return not (self.added or self.removed or self.edited or self.reannotated)

    def to_dict(self) -> dict[str, Any]:
        return {
            "a": self.a,
            "b": self.b,
            "added": list(self.added),
            "removed": list(self.removed),
            "edited": [{"id": i, "fields": list(f)} for i, f in self.edited],
            "reannotated": [
                {
                    "id": c.instruction_id,
                    "annotator": c.annotator,
                    "kind": c.kind,
                    "removed": list(c.removed),
                    "added": list(c.added),
                    "gold": list(c.gold),
                    "status": list(c.status),
                }
                for c in self.reannotated
            ],
        }


_COMPARED = (
    "text",
    "tokens",
    "token_starts",
    "token_ends",
    "giver",
    "route",
    "map_id",
    "start_node",
    "start_heading",
    "goal",
    "area",
)


def diff_datasets(
    a: str | os.PathLike[str], b: str | os.PathLike[str], root: str | os.PathLike[str] | None = None
) -> DatasetDiff:
    """Instructions added, removed and edited, and annotations added, removed or re-annotated
    (with the segments that changed) between two versions or dataset folders. Column-wise: only
    the rows that differ are looked at one by one."""
    import numpy as np
    import pandas as pd

    from wayframe.corpus.store import read_table

    fa, fb = dataset_folder(a, root), dataset_folder(b, root)
    ia, ib = (
        read_table(fa / "instructions.parquet", "instructions"),
        read_table(fb / "instructions.parquet", "instructions"),
    )
    ids_a = pd.Index(ia.column("id").to_pylist())
    ids_b = pd.Index(ib.column("id").to_pylist())
    added = tuple(sorted(ids_b.difference(ids_a)))
    removed = tuple(sorted(ids_a.difference(ids_b)))

    da, db = _instruction_strings(ia), _instruction_strings(ib)
    both = da.merge(db, on="id", suffixes=("_a", "_b"))
    edited = []
    if len(both):
        differs = np.column_stack([(both[f"{c}_a"] != both[f"{c}_b"]).to_numpy() for c in _COMPARED])
        for row in np.flatnonzero(differs.any(axis=1)):
            edited.append((both["id"].iat[row], tuple(c for c, d in zip(_COMPARED, differs[row]) if d)))
    edited.sort()

    def table(folder: Path, inst: Any) -> pd.DataFrame:
        rows, _ = annotation_rows(inst, read_annotations(folder), statuses=None)
        return rows[["instruction_id", "annotator", "key", "gold", "status"]]

    ra, rb = table(fa, ia), table(fb, ib)
    common = set(ids_a.intersection(ids_b))
    ra = ra[ra["instruction_id"].isin(common)]
    rb = rb[rb["instruction_id"].isin(common)]
    m = ra.merge(rb, on=["instruction_id", "annotator"], how="outer", suffixes=("_a", "_b"), indicator="side")
    differ = (
        (m["side"] != "both")
        | (m["key_a"] != m["key_b"])
        | (m["gold_a"] != m["gold_b"])
        | (m["status_a"] != m["status_b"])
    )
    changes = []
    for r in m[differ].sort_values(["instruction_id", "annotator"]).itertuples(index=False):
        kind = {"both": "changed", "left_only": "removed", "right_only": "added"}[r.side]
        before = set(_key_segments(r.key_a)) if kind != "added" else set()
        after = set(_key_segments(r.key_b)) if kind != "removed" else set()
        changes.append(
            AnnotationChange(
                r.instruction_id,
                r.annotator,
                kind,
                tuple(_show(s) for s in sorted(before - after)),
                tuple(_show(s) for s in sorted(after - before)),
                (None if kind == "added" else bool(r.gold_a), None if kind == "removed" else bool(r.gold_b)),
                (None if kind == "added" else r.status_a, None if kind == "removed" else r.status_b),
            )
        )
    return DatasetDiff(str(a), str(b), added, removed, tuple(edited), tuple(changes))


def _instruction_strings(table: Any) -> Any:
    """The compared instruction fields as plain comparable scalars (lists joined)."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.compute as pc

    cols: dict[str, Any] = {"id": table.column("id").to_numpy(zero_copy_only=False)}
    for c in _COMPARED:
        col = table.column(c)
        if pa.types.is_list(col.type):
            col = pc.binary_join(pc.cast(col, pa.list_(pa.string())), "\x1f")
        values = col.to_pandas()
        cols[c] = values if pd.api.types.is_numeric_dtype(values) else values.astype(object).fillna("\x00<none>")
    return pd.DataFrame(cols)


def _key_segments(key: Any) -> list[tuple[int, int, str]]:
    if not isinstance(key, str) or not key:
        return []
    out = []
    for piece in key.split():
        s, e, f = piece.split(":")
        out.append((int(s), int(e), f))
    return out


def _show(seg: tuple[int, int, str]) -> str:
    return f"{seg[2]}[{seg[0]}:{seg[1]}]"
