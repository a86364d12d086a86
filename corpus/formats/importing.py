"""Importing (`wayframe corpus import FILE`): bring instructions from CoNLL, JSONL or raw CSV/JSONL files into
a workspace, streaming (memory holds one batch of records, plus the set of instruction ids).

Each record is checked on its own (format, tokens, segments, frames, IOB2) and against the
workspace: the map is known (the workspace's `maps/`, or a map file given with `--map`, which is
then added to `maps/`: a workspace may hold instructions on several buildings), the start is a hallway node, the goal a node of the map, the id new,
a gold annotation follow-able to its goal. With `--strict` (the default) one bad record means
nothing is imported and every problem is listed with its line; with `--skip-bad` the good records
go in and the bad ones are written, as they stood, to a rejects file in the input's format (fix
and import that file again). The workspace's tables are rewritten atomically, instructions first
(an instruction without annotations is valid, so a crash in between loses no consistency), under
the workspace's compaction lock so that an annotator's compaction cannot interleave.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from wayframe.corpus.annotation.locks import compact_lock
from wayframe.corpus.limits import check_input_file
from wayframe.schema.errors import Problem, ValidationError, WayframeError

if TYPE_CHECKING:  # kept light: `wayframe --help` imports this module for the choices of `corpus import`
    import networkx as nx
    import pyarrow as pa

    from wayframe.corpus.formats.jsonl import Record, Rejected

FORMATS = ("conll", "jsonl", "raw", "doccano", "labelstudio")
"""Import formats; doccano and Label Studio are read through `corpus.formats.registry`."""
DEFAULT_WORKSPACE = "workspace"
BATCH = 5000
_SUFFIX_FORMAT = {
    ".conll": "conll",
    ".bio": "conll",
    ".iob": "conll",
    ".iob2": "conll",
    ".tsv": "conll",
    ".txt": "conll",
    ".jsonl": "jsonl",
    ".ndjson": "jsonl",
    ".csv": "raw",
    ".json": "labelstudio",  # doccano's files are .jsonl: say --format doccano
}


@dataclass(frozen=True, slots=True)
class ImportResult:
    source: Path
    workspace: Path
    instructions: int
    annotations: int
    rejected: int
    rejects: Path | None
    created_workspace: bool
    problems: tuple[Problem, ...]


def _staging_prefix(name: str) -> str:
    """`corpus.store.staging_prefix`, imported when an import runs: the store loads pyarrow, and
    every command's argument parser imports this module for `FORMATS`."""
    from wayframe.corpus.store import staging_prefix

    return staging_prefix(name)


def detect_format(path: Path) -> str:
    fmt = _SUFFIX_FORMAT.get(path.suffix.lower())
    if fmt is None:
        raise WayframeError(
            f"{path}: cannot tell the format from the suffix {path.suffix!r}; give --format {'|'.join(FORMATS)}"
        )
    return fmt


def reader_for(fmt: str, path: Path) -> Callable[..., Iterator[Record | Rejected]]:
    """The streaming reader of a format (raw: CSV or JSONL by the suffix, else by a leading `{`)."""
    from wayframe.corpus.formats import conll, jsonl, rawtext

    if fmt == "conll":
        return conll.read_conll
    if fmt == "jsonl":
        return jsonl.read_jsonl
    if fmt == "raw":
        suffix = path.suffix.lower()
        if suffix in (".jsonl", ".ndjson", ".json"):
            return rawtext.read_raw_jsonl
        if suffix != ".csv" and _first_character(path) == "{":
            return rawtext.read_raw_jsonl
        return rawtext.read_raw_csv
    if fmt in FORMATS:
        from wayframe.corpus.formats.registry import get

        return get(fmt).read()
    raise WayframeError(f"format {fmt!r}: choose one of {', '.join(FORMATS)}")


def _first_character(path: Path) -> str:
    with open(path, encoding="utf-8-sig", errors="replace") as f:
        return f.read(256).lstrip()[:1]


def import_file(
    file: str | os.PathLike[str], workspace: str | os.PathLike[str] = DEFAULT_WORKSPACE, **options: Any
) -> ImportResult:
    """Import `file` into `workspace` (see the module doc and `_import_file` for the options). Strict:
    raises ValidationError with every problem and changes nothing when a record is bad; an OS
    failure (a full disk, a read-only folder) is one line naming the workspace, nothing changed."""
    try:
        return _import_file(file, workspace, **options)
    except WayframeError:
        raise
    except OSError as err:
        from wayframe.corpus.store import write_failure

        raise write_failure(Path(workspace), err) from None


def _import_file(
    file: str | os.PathLike[str],
    workspace: str | os.PathLike[str] = DEFAULT_WORKSPACE,
    *,
    fmt: str | None = None,
    skip_bad: bool = False,
    rejects: str | os.PathLike[str] | None = None,
    report: Callable[[Problem], None] | None = None,
    batch: int = BATCH,
    now: datetime | None = None,
    force: bool = False,
    maps: Sequence[str | os.PathLike[str]] = (),
) -> ImportResult:
    """Import `file` into `workspace` (see the module doc). Strict: raises ValidationError with
    every problem and changes nothing when a record is bad. `maps`: map files the records may name
    (by the map's id) besides the workspace's own; those used are added to its `maps/`."""
    from wayframe.corpus.destinations import check_output, exclusive_text_file, refuse_version_folder
    from wayframe.corpus.formats.jsonl import Record, Rejected
    from wayframe.corpus.store import clean_stale_staging

    source = Path(file)
    check_input_file(source)
    fmt = fmt or detect_format(source)
    read = reader_for(fmt, source)
    ws = Path(workspace)
    refuse_version_folder(ws, "import into it")
    exists = ws.exists()
    if exists and not (ws / "instructions.parquet").is_file():
        raise WayframeError(f"{ws}: exists but is not a workspace (no instructions.parquet)")
    if exists:
        clean_stale_staging(ws)
    else:  # the parent is the user's folder: only what an import of this workspace would leave
        clean_stale_staging(ws.parent, only=("import", ws.name))
    rejects_path = Path(rejects) if rejects else source.with_name(f"{source.stem}.rejects{source.suffix}")
    if skip_bad:
        # checked first: the rejects file is put into place last, after the good records went in
        check_output(rejects_path, force=force, what="--rejects", inputs=[source])
    now = now or datetime.now(UTC)
    checker = _WorkspaceChecks(ws if exists else None, source.name, _offered_maps(maps, ws if exists else None))

    problems: list[Problem] = []
    n_inst = n_ann = n_bad = 0
    with contextlib.ExitStack() as stack:
        if not exists:
            ws.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(
            stack.enter_context(
                tempfile.TemporaryDirectory(dir=ws if exists else ws.parent, prefix=_staging_prefix("import"))
            )
        )
        staged = stack.enter_context(_Staged(staging, batch))
        rejected: TextIO | None = None
        handle = stack.enter_context(open(source, encoding="utf-8-sig", newline=""))
        pending: list[Record] = []

        def validated() -> Iterator[Record | Rejected]:
            """The records read, each checked against the workspace and then, a batch at a time,
            by the dataset validator's own row checks: what is accepted is what validates."""
            for item in read(handle, source.name, now=now):
                if isinstance(item, Record):
                    item, found = checker.check(item)
                    if found:
                        item = Rejected(item.line, item.raw, tuple(found))
                if isinstance(item, Rejected):
                    yield item
                    continue
                pending.append(item)
                if len(pending) >= batch:
                    yield from _validator_checked(pending, source.name)
                    pending.clear()
            yield from _validator_checked(pending, source.name)
            pending.clear()

        for item in validated():
            if isinstance(item, Rejected):
                n_bad += 1
                problems.extend(item.problems)
                if report:
                    for p in item.problems:
                        report(p)
                if skip_bad:
                    if rejected is None:
                        rejected = stack.enter_context(
                            exclusive_text_file(rejects_path, force=force, what="--rejects", inputs=[source])
                        )
                        if fmt == "raw" and read.__name__ == "read_raw_csv":
                            rejected.write(_csv_header(source) + "\n")
                    rejected.write(item.raw + ("\n\n" if fmt == "conll" else "\n"))
                continue
            staged.add(item)
            n_inst += 1
            n_ann += len(item.annotations)
        if problems and not skip_bad:
            raise ValidationError(problems, f"{source}: nothing imported, {n_bad} bad record(s)")
        staged.close()
        if exists:
            from wayframe.corpus.world.floor import save_map

            for map_id, graph in sorted(checker.added_maps().items()):  # the map before the rows that use it
                save_map(graph, ws / "maps" / f"{map_id}.json")
            _merge_into(ws, staged)
        else:
            _create_workspace(ws, staged, checker.used_maps())
    return ImportResult(source, ws, n_inst, n_ann, n_bad, rejects_path if n_bad else None, not exists, tuple(problems))


def _offered_maps(files: Sequence[str | os.PathLike[str]], ws: Path | None) -> dict[str, nx.Graph]:
    """The maps of `--map` files by their id (each validated); a map whose id the workspace already
    holds must be that same map, and two files may not give one id."""
    from wayframe.corpus.formats.jsonl import is_map_id
    from wayframe.corpus.world.floor import load_map, map_to_json

    out: dict[str, nx.Graph] = {}
    for file in files:
        graph = load_map(file)
        map_id = str(graph.graph.get("name") or Path(file).stem)
        if not is_map_id(map_id):
            raise WayframeError(
                f"--map {file}: its name {map_id!r} cannot be a map id (letters, digits, '-', '_', '.')"
            )
        if map_id in out:
            raise WayframeError(f"--map {file}: a second map named {map_id!r}")
        held = ws / "maps" / f"{map_id}.json" if ws is not None else None
        if held is not None and held.is_file() and map_to_json(load_map(held)) != map_to_json(graph):
            raise WayframeError(f"--map {file}: the workspace's maps/{map_id}.json is a different map of that name")
        out[map_id] = graph
    return out


def _validator_checked(records: list[Record], name: str) -> Iterator[Record | Rejected]:
    """`records` as they are, or Rejected with the problems the dataset validator's row checks
    (`schema.validate.check_instructions` / `check_annotations`, as `corpus validate` runs them)
    find in them once stored as tables."""
    if not records:
        return
    from wayframe.corpus.datasets.dataset import annotations_to_table, instructions_to_table
    from wayframe.corpus.formats.jsonl import Rejected
    from wayframe.schema.validate import check_annotations, check_instructions, rows_with_problems

    try:
        instructions = instructions_to_table([r.instruction for r in records])
        annotations = annotations_to_table([a for r in records for a in r.annotations])
    except Exception as err:  # noqa: BLE001 - any conversion failure (a value Arrow cannot store) rejects the record
        if len(records) > 1:
            for r in records:
                yield from _validator_checked([r], name)
            return
        r = records[0]
        message = " ".join(str(err).split()) or type(err).__name__
        yield Rejected(r.line, r.raw, (Problem(f"{name} line {r.line}", f"cannot be stored: {message}"),))
        return
    found: list[list[Problem]] = [[] for _ in records]
    owner = [k for k, r in enumerate(records) for _ in r.annotations]
    counts = {r.instruction.id: len(r.instruction.tokens) for r in records}
    for label, problems, rows_of in (
        ("instructions", check_instructions(instructions, "instructions"), lambda row: row),
        ("annotations", check_annotations(annotations, "annotations", counts), lambda row: owner[row]),
    ):
        for p in problems:
            rows = rows_with_problems([p], label)
            field = p.where.split(", ", 1)[1] if ", " in p.where else label
            for k in {rows_of(row) for row in rows} if rows else range(len(records)):
                r = records[k]
                place = f"{name} line {r.line} (instruction {r.instruction.id}), {field}"
                found[k].append(Problem(place, p.message))
    for r, problems in zip(records, found):
        yield Rejected(r.line, r.raw, tuple(problems)) if problems else r


def _csv_header(source: Path) -> str:
    with open(source, encoding="utf-8-sig", newline="") as f:
        return f.readline().rstrip("\r\n")


class _WorkspaceChecks:
    """Checks records against the workspace: maps, nodes, ids, gold follow-ability."""

    def __init__(self, ws: Path | None, name: str, offered: Mapping[str, nx.Graph] | None = None) -> None:
        self.ws = ws
        self.name = name
        self.offered = dict(offered or {})
        self.maps: dict[str, nx.Graph | None] = {}
        self.sims: dict[str, Any] = {}
        self.ids: set[str] = set()
        if ws is not None:
            import pyarrow.parquet as pq

            self.ids = set(pq.read_table(ws / "instructions.parquet", columns=["id"]).column("id").to_pylist())

    def graph(self, map_id: str) -> nx.Graph | None:
        from wayframe.corpus.formats.jsonl import is_map_id

        if not is_map_id(map_id):  # a name, never a path: nothing outside maps/ is looked up
            return None
        if map_id not in self.maps:
            from wayframe.corpus.world.floor import default_map, load_map

            path = self.ws / "maps" / f"{map_id}.json" if self.ws is not None else None
            if path is not None and path.is_file():
                self.maps[map_id] = load_map(path)
            elif map_id in self.offered:
                self.maps[map_id] = self.offered[map_id]
            elif map_id == "default":
                self.maps[map_id] = default_map()
            else:
                self.maps[map_id] = None
        return self.maps[map_id]

    def added_maps(self) -> dict[str, nx.Graph]:
        """The used maps the workspace does not hold yet (offered with --map, or the default floor)."""
        have = self.ws / "maps" if self.ws is not None else None
        return {k: g for k, g in self.used_maps().items() if have is None or not (have / f"{k}.json").is_file()}

    def used_maps(self) -> dict[str, nx.Graph]:
        return {k: g for k, g in self.maps.items() if g is not None}

    def check(self, record: Record) -> tuple[Record, list[Problem]]:
        """The record (area filled in from the map when empty) and its problems."""
        inst = record.instruction
        out: list[Problem] = []

        def bad(field: str, message: str) -> None:
            out.append(Problem(f"{self.name} line {record.line} (instruction {inst.id}), field {field}", message))

        if inst.id in self.ids:
            bad("id", f"{inst.id!r} is already in the workspace (or earlier in this file)")
        g = self.graph(inst.map_id)
        if g is None:
            bad("map", f"map {inst.map_id!r} is not in the workspace (maps/{inst.map_id}.json)")
            return record, out
        node = inst.start.node
        if node not in g:
            bad("start", f"node {node!r} is not on map {inst.map_id}")
        elif g.nodes[node].get("kind") == "room":
            bad("start", f"node {node!r} is a room; a start pose is on a hallway node")
        if inst.goal is not None and inst.goal not in g:
            bad("goal", f"node {inst.goal!r} is not on map {inst.map_id}")
        if out:
            return record, out
        for a in record.annotations:
            if not a.gold:
                continue
            if inst.goal is None:
                bad("annotations", f"the gold annotation by {a.annotator} has no goal to reach")
                continue
            result = self.sim(inst.map_id).follow(inst.start, a.frames)
            if not result.reaches(inst.goal):
                why = result.reason or f"it ends at {result.destination}"
                bad("annotations", f"the gold annotation by {a.annotator} does not reach {inst.goal}: {why}")
        if out:
            return record, out
        self.ids.add(inst.id)
        if "area" in record.absent and g.nodes[node].get("area"):
            record = replace(record, instruction=replace(inst, area=str(g.nodes[node]["area"])))
        return record, out

    def sim(self, map_id: str) -> Any:
        if map_id not in self.sims:
            from wayframe.corpus.world.simulator import Simulator

            self.sims[map_id] = Simulator(self.graph(map_id))
        return self.sims[map_id]


# ----------------------------------------------------------------------------- writing


class _Staged:
    """Good records, written batch by batch to staged Parquet files (the only memory they use)."""

    NAMES = ("instructions", "annotations")

    def __init__(self, staging: Path, size: int) -> None:
        self.staging, self.size = staging, size
        self.rows: dict[str, list[Any]] = {n: [] for n in self.NAMES}
        self.writers: dict[str, Any] = {}

    def __enter__(self) -> _Staged:
        return self

    def __exit__(self, *exc: object) -> None:
        for w in self.writers.values():
            w.close()
        self.writers.clear()

    def add(self, record: Record) -> None:
        self.rows["instructions"].append(record.instruction)
        self.rows["annotations"].extend(record.annotations)
        if len(self.rows["instructions"]) >= self.size:
            self.write()

    def write(self) -> None:
        import pyarrow.parquet as pq

        from wayframe.corpus.datasets.dataset import annotations_to_table, instructions_to_table

        converters: tuple[Callable[[Any], pa.Table], ...] = (instructions_to_table, annotations_to_table)
        for name, convert in zip(self.NAMES, converters):
            rows = self.rows[name]
            if not rows:
                continue
            table = convert(rows)
            if name not in self.writers:
                self.writers[name] = pq.ParquetWriter(self.path(name), table.schema, compression="zstd")
            self.writers[name].write_table(table)
            rows.clear()

    def close(self) -> None:
        self.write()
        self.__exit__()

    def path(self, name: str) -> Path:
        return self.staging / f"{name}.parquet"


def _concatenate(target: Path, parts: list[Path], name: str, batch: int = BATCH) -> None:
    """Write the rows of `parts` (Parquet files, in order) to `target` atomically, batch by batch."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from wayframe.corpus.store import conform
    from wayframe.schema.tables import schema_for

    schema = schema_for(name)
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=_staging_prefix(target.name), suffix=".tmp")
    except OSError as err:
        from wayframe.corpus.store import write_failure

        raise write_failure(target, err) from None
    try:
        with os.fdopen(fd, "wb") as handle:
            writer = pq.ParquetWriter(handle, schema, compression="zstd")
            try:
                for part in parts:
                    for rows in pq.ParquetFile(part).iter_batches(batch_size=batch):
                        writer.write_table(conform(pa.Table.from_batches([rows]), name))
            finally:
                writer.close()
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException as err:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(err, OSError):
            from wayframe.corpus.store import write_failure

            raise write_failure(target, err) from None
        raise


def _merge_into(ws: Path, staged: _Staged) -> None:
    """Append the staged rows to the workspace's tables, instructions first, under its compaction lock."""
    with compact_lock(ws):
        for name in staged.NAMES:
            new = staged.path(name)
            if not new.exists():
                continue
            target = ws / f"{name}.parquet"
            _concatenate(target, [target, new] if target.exists() else [new], name, staged.size)


def _create_workspace(ws: Path, staged: _Staged, maps: dict[str, nx.Graph]) -> None:
    """A new workspace holding only the imported records and the maps they use, created atomically."""
    from wayframe.corpus.datasets.dataset import annotations_to_table, instructions_to_table
    from wayframe.corpus.store import atomic_folder, write_table
    from wayframe.corpus.world.floor import save_map

    with atomic_folder(ws) as build:
        converters: tuple[Callable[[Any], pa.Table], ...] = (instructions_to_table, annotations_to_table)
        for name, empty in zip(staged.NAMES, converters):
            if staged.path(name).exists():
                _concatenate(build / f"{name}.parquet", [staged.path(name)], name, staged.size)
            else:
                write_table(empty([]), build / f"{name}.parquet", name)
        (build / "maps").mkdir()
        for map_id, graph in sorted(maps.items()):
            save_map(graph, build / "maps" / f"{map_id}.json")
        (build / "journals").mkdir()
        build.chmod(0o755)  # the temporary folder it was built in is private
