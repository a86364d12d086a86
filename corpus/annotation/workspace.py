"""An annotation workspace: a dataset folder plus one append-only journal per annotator.

```
WORKSPACE/
  instructions.parquet  annotations.parquet  maps/<map_id>.json   (a dataset folder)
  journals/<annotator>.jsonl                                        (one per annotator)
```

Every change an annotator makes is one JSON line appended to their journal, flushed and fsynced
before `Journal.append` returns, so the UI can show it as saved and a kill loses at most the
keystroke in flight (a torn last line is dropped on reopen). The journal also records the
annotator's UI state (the instruction open, the queue order, work-in-progress drafts), so reopening
resumes where they left off. `compact` folds every journal into `annotations.parquet` (and picked
goals into `instructions.parquet`) atomically; journals stay the source of truth, so compaction is
idempotent and several annotators can compact while others keep working.

Several annotators at once: each writes only their own journal (an exclusive lock on the file stops
the same name being opened twice), and compaction replaces only the rows of the
(instruction, annotator) pairs that appear in journals, so no one overwrites another's annotations.

Gold on compaction (adjudication proper belongs to `wayframe dataset adjudicate`): a journal's done
annotation becomes gold when no annotation from outside the journals is gold for that instruction,
it is follow-able (its frames reach the goal), and every other journal's follow-able done
annotation on that instruction has the same segments (then the earliest is gold). A row that an
adjudication already marked gold keeps its flag while its segments are unchanged.
"""

from __future__ import annotations

import contextlib
import fcntl
import getpass
import json
import os
import re
import shutil
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pyarrow as pa

from wayframe.corpus.annotation.locks import compact_lock
from wayframe.corpus.store import atomic_folder, read_table, write_table
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment
from wayframe.schema.tables import ANNOTATIONS

JOURNAL_VERSION = 1
DEFAULT_WORKSPACE = "workspace"
"""`wayframe annotate` without a folder opens `./workspace` (created from the bundled corpus)."""
KINDS = ("open", "order", "draft", "annotation", "goal", "reject")
FINAL_STATUSES = ("done", "flagged", "skipped")
REJECTED = "rejected"
"""The status of a `reject` entry's row: the instruction is unusable (the reason is its note)."""
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")


def default_annotator() -> str:
    """The login name, made safe for a file name."""
    try:
        name = getpass.getuser()
    except (KeyError, OSError):
        name = os.environ.get("USER", "") or "annotator"
    name = re.sub(r"[^A-Za-z0-9._-]", "_", name).lstrip("._-") or "annotator"
    return name[:64]


def check_annotator(name: str) -> str:
    if not _NAME.fullmatch(name):
        raise WayframeError(
            f"annotator {name!r}: use letters, digits, '.', '_' or '-' (at most 64, starting with a letter or digit)"
        )
    return name


# -- journal entries -----------------------------------------------------------------------------
SpanTuple = tuple[int, int, str | None]


@dataclass(frozen=True, slots=True)
class Entry:
    """One journal line. `data` holds the kind's fields (see `Journal` methods)."""

    seq: int
    time: datetime
    kind: str
    instruction: str
    data: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> str:
        record = {"v": JOURNAL_VERSION, "seq": self.seq, "time": _iso(self.time), "kind": self.kind}
        if self.instruction:
            record["id"] = self.instruction
        record.update(self.data)
        return json.dumps(record, ensure_ascii=False, separators=(",", ":"))


def _iso(t: datetime) -> str:
    return t.astimezone(UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


def _parse_entry(line: str, where: str) -> Entry:
    try:
        record = json.loads(line)
    except json.JSONDecodeError as err:
        raise WayframeError(f"{where}: not a JSON object ({err.msg})") from None
    if not isinstance(record, dict):
        raise WayframeError(f"{where}: not a JSON object")
    if record.get("v") != JOURNAL_VERSION:
        raise WayframeError(f"{where}: journal version {record.get('v')!r} is not {JOURNAL_VERSION}")
    kind = record.pop("kind", None)
    if kind not in KINDS:
        raise WayframeError(f"{where}: field kind {kind!r} is not one of {', '.join(KINDS)}")
    try:
        time = datetime.fromisoformat(str(record.pop("time")).replace("Z", "+00:00"))
        seq = int(record.pop("seq"))
    except (KeyError, ValueError) as err:
        raise WayframeError(f"{where}: field seq/time missing or malformed ({err})") from None
    record.pop("v")
    instruction = str(record.pop("id", ""))
    if kind != "order" and not instruction:
        raise WayframeError(f"{where}: field id missing for a {kind} entry")
    return Entry(seq, time, kind, instruction, record)


def read_journal(path: str | os.PathLike[str]) -> list[Entry]:
    """All complete entries of a journal. A last line without its newline is a write torn by a kill
    (the keystroke in flight) and is ignored; any other bad line is an error naming file and line."""
    p = Path(path)
    if not p.exists():
        return []
    data = p.read_bytes()
    lines = data.split(b"\n")
    complete, torn = lines[:-1], lines[-1]
    entries = []
    for number, raw in enumerate(complete, 1):
        if not raw.strip():
            continue
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise WayframeError(f"{p}, line {number}: not UTF-8 text") from None
        entries.append(_parse_entry(text, f"{p}, line {number}"))
    del torn
    return entries


class Journal:
    """The annotator's append-only journal, opened for writing and locked for this process."""

    def __init__(self, path: str | os.PathLike[str], *, clock: Any = None) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._clock = clock or (lambda: datetime.now(UTC))
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise WayframeError(
                f"{self.path}: this annotator already has the workspace open in another process "
                "(choose another name with --annotator)"
            ) from None
        self._fd = fd
        self._drop_torn_tail()
        self.entries: list[Entry] = read_journal(self.path)
        self._seq = self.entries[-1].seq if self.entries else 0

    def _drop_torn_tail(self) -> None:
        size = os.fstat(self._fd).st_size
        if size == 0:
            return
        data = os.pread(self._fd, size, 0)
        keep = data.rfind(b"\n") + 1
        if keep != size:
            os.ftruncate(self._fd, keep)
            os.fsync(self._fd)

    def append(
        self, kind: str, instruction: str = "", *, durable: bool = True, at: datetime | None = None, **data: Any
    ) -> Entry:
        """Write one entry (dated `at`, default now) and (when `durable`) fsync it; when this returns
        the change is on disk.

        Without fsync the line is still in the kernel once `write` returns, so it survives the
        process being killed, only not a power cut; the next durable entry fsyncs it too. A failed
        write or fsync (OSError: disk full, read-only) leaves the journal as it was (a partly
        written line is cut off again, the seq not used), so the same entry can be retried."""
        if kind not in KINDS:
            raise ValueError(f"journal entry kind {kind!r}")
        entry = Entry(self._seq + 1, at or self._clock(), kind, instruction, data)
        line = (entry.to_json() + "\n").encode("utf-8")
        size = os.lseek(self._fd, 0, os.SEEK_END)
        try:
            written = 0
            while written < len(line):
                written += os.write(self._fd, line[written:])
            if durable:
                os.fsync(self._fd)
        except OSError:
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, size)
            raise
        self._seq = entry.seq
        self.entries.append(entry)
        return entry

    def now(self) -> datetime:
        """The time the next entry gets (the journal's clock)."""
        return self._clock()

    def close(self) -> None:
        if self._fd >= 0:
            with contextlib.suppress(OSError):
                fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# -- what a journal says -------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Record:
    """An annotator's latest decision on one instruction (`status` done, flagged or skipped)."""

    instruction: str
    status: str
    segments: tuple[Segment, ...]
    note: str
    time: datetime
    seconds: float
    source: str  # "suggestion" (accepted as suggested) or "edited"


@dataclass(frozen=True, slots=True)
class Draft:
    """Work in progress on one instruction, newer than its record (if any)."""

    spans: tuple[SpanTuple, ...]
    cursor: int
    suggested: bool
    time: datetime


@dataclass(frozen=True, slots=True)
class JournalView:
    """The state one journal describes: records, drafts, picked goals, the open instruction (and
    its token cursor, when known), order."""

    records: dict[str, Record]
    drafts: dict[str, Draft]
    goals: dict[str, str]
    position: str | None
    order: str | None
    cursor: int | None = None  # the token cursor on `position` (last `open` or `draft` entry there)


def _segments(raw: Any, where: str) -> tuple[Segment, ...]:
    try:
        return tuple(sorted(Segment(int(s), int(e), Frame.parse(str(f))) for s, e, f in raw))
    except (TypeError, ValueError) as err:
        raise WayframeError(f"{where}: field segments: {err}") from None


def view_of(entries: list[Entry], where: str = "journal") -> JournalView:
    records: dict[str, Record] = {}
    drafts: dict[str, Draft] = {}
    goals: dict[str, str] = {}
    position: str | None = None
    order: str | None = None
    cursor: int | None = None
    for e in entries:
        place = f"{where}, entry {e.seq}"
        d = e.data
        if e.kind == "open":
            position = e.instruction
            cursor = int(d["cursor"]) if d.get("cursor") is not None else None
        elif e.kind == "order":
            order = str(d.get("order", "corpus"))
        elif e.kind == "goal":
            goals[e.instruction] = str(d["goal"])
        elif e.kind == "draft":
            spans = tuple((int(s), int(t), None if f is None else str(f)) for s, t, f in d.get("spans", ()))
            drafts[e.instruction] = Draft(spans, int(d.get("cursor", 0)), bool(d.get("suggested", False)), e.time)
            if e.instruction == position:
                cursor = drafts[e.instruction].cursor
        elif e.kind == "annotation":
            status = str(d.get("status", "done"))
            if status not in FINAL_STATUSES:
                raise WayframeError(f"{place}: field status {status!r} is not one of {', '.join(FINAL_STATUSES)}")
            records[e.instruction] = Record(
                e.instruction,
                status,
                _segments(d.get("segments", ()), place),
                str(d.get("note", "")),
                e.time,
                float(d.get("seconds", 0.0)),
                str(d.get("source", "edited")),
            )
            drafts.pop(e.instruction, None)
        elif e.kind == "reject":
            reason = str(d.get("reason", "")).strip()
            if not reason:
                raise WayframeError(f"{place}: a reject entry needs a reason")
            records[e.instruction] = Record(e.instruction, REJECTED, (), reason, e.time, 0.0, "rejected")
            drafts.pop(e.instruction, None)
    return JournalView(records, drafts, goals, position, order, cursor)


# -- the workspace -------------------------------------------------------------------------------
def journal_folder(folder: str | os.PathLike[str]) -> Path:
    return Path(folder) / "journals"


def journal_path(folder: str | os.PathLike[str], annotator: str) -> Path:
    return journal_folder(folder) / f"{check_annotator(annotator)}.jsonl"


def create_workspace(folder: str | os.PathLike[str], source: str | os.PathLike[str] | None = None) -> Path:
    """Create `folder` as a copy of a dataset (the bundled corpus when `source` is None, a folder,
    or an exported `NAME@vN`), atomically: a half-created workspace never appears."""
    from wayframe.corpus.datasets.dataset import resolve_spec

    target = Path(folder)
    src = resolve_spec(source)  # None: the bundled corpus; a folder; or an exported NAME@vN
    missing = [n for n in ("instructions.parquet", "maps") if not (src / n).exists()]
    if missing:
        raise WayframeError(f"{src}: not a dataset folder (missing {', '.join(missing)})")
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_folder(target) as build:
        for name in ("instructions.parquet", "annotations.parquet"):
            if (src / name).exists():
                shutil.copy2(src / name, build / name)
        shutil.copytree(src / "maps", build / "maps")
        (build / "journals").mkdir()
    return target


def is_workspace(folder: str | os.PathLike[str]) -> bool:
    return (Path(folder) / "instructions.parquet").is_file()


@dataclass(frozen=True, slots=True)
class CompactResult:
    rows: int  # annotation rows written
    from_journals: int  # of which come from journals
    annotators: tuple[str, ...]
    goals: int  # goals written into instructions.parquet
    skipped: dict[str, str] = field(default_factory=dict)  # annotator -> why their journal was left out


def read_journals(folder: str | os.PathLike[str], skipped: dict[str, str] | None = None) -> dict[str, JournalView]:
    """Every annotator's journal in the workspace, by annotator name. With `skipped` (a dict), a
    journal that cannot be read is left out and its reason recorded there instead of raised: one
    annotator's damaged journal never blocks the others (`wayframe annotate WS --repair` fixes it)."""
    out = {}
    for path in sorted(journal_folder(folder).glob("*.jsonl")):
        try:
            out[path.stem] = view_of(read_journal(path), str(path))
        except WayframeError as err:
            if skipped is None:
                raise
            skipped[path.stem] = str(err)
    return out


QUARANTINE = "quarantine"
"""WORKSPACE/quarantine/: journal lines `repair_journals` moved out, one file per annotator and run."""


@dataclass(frozen=True, slots=True)
class RepairResult:
    annotator: str
    kept: int
    moved: tuple[tuple[int, str], ...]  # (line number, reason) of each line moved to quarantine
    quarantine: Path | None


def repair_journals(folder: str | os.PathLike[str], now: datetime | None = None) -> list[RepairResult]:
    """Move every bad line (not UTF-8, not a journal entry) of every journal into
    `WORKSPACE/quarantine/<annotator>.<time>.jsonl`, keeping the good ones in order; each journal is
    rewritten atomically while its lock is held (an annotator working now makes it fail with one
    line). A torn last line (a kill mid-write) is dropped as on reopening."""
    from wayframe.corpus.destinations import refuse_version_folder
    from wayframe.corpus.store import atomic_write_bytes

    ws = Path(folder)
    if not is_workspace(ws):
        raise WayframeError(f"{ws}: not a workspace (no instructions.parquet)")
    refuse_version_folder(ws, "repair journals in it")
    stamp = (now or datetime.now(UTC)).strftime("%Y%m%dT%H%M%SZ")
    results = []
    for path in sorted(journal_folder(ws).glob("*.jsonl")):
        fd = os.open(path, os.O_RDWR)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise WayframeError(f"{path}: the annotator has the workspace open; close it first") from None
            data = path.read_bytes()
            lines = data.split(b"\n")[:-1]  # the last piece has no newline: torn, or empty
            good: list[bytes] = []
            bad: list[bytes] = []
            moved: list[tuple[int, str]] = []
            for number, raw in enumerate(lines, 1):
                if not raw.strip():
                    continue
                try:
                    _parse_entry(raw.decode("utf-8"), f"line {number}")
                except (UnicodeDecodeError, WayframeError) as err:
                    reason = "not UTF-8 text" if isinstance(err, UnicodeDecodeError) else str(err)
                    moved.append((number, reason))
                    bad.append(raw)
                    continue
                good.append(raw)
            quarantine = None
            if moved:
                quarantine = ws / QUARANTINE / f"{path.stem}.{stamp}.jsonl"
                quarantine.parent.mkdir(exist_ok=True)
                atomic_write_bytes(quarantine, b"".join(line + b"\n" for line in bad))
                atomic_write_bytes(path, b"".join(line + b"\n" for line in good))
            results.append(RepairResult(path.stem, len(good), tuple(moved), quarantine))
        finally:
            os.close(fd)
    return results


def compact(folder: str | os.PathLike[str]) -> CompactResult:
    """Fold every journal into `annotations.parquet` (and picked goals into
    `instructions.parquet`), each written atomically; safe while annotators keep working."""
    ws = Path(folder)
    if not is_workspace(ws):
        raise WayframeError(f"{ws}: not a workspace (no instructions.parquet)")
    from wayframe.corpus.destinations import refuse_version_folder

    refuse_version_folder(ws, "compact journals into it")
    skipped: dict[str, str] = {}
    with compact_lock(ws):
        views = read_journals(ws, skipped)
        instructions = read_table(ws / "instructions.parquet", "instructions")
        ann_path = ws / "annotations.parquet"
        base = read_table(ann_path, "annotations") if ann_path.exists() else None
        goals_written, instructions = _apply_goals(instructions, views)
        followable = _follow_checker(ws, instructions)
        table = _merge_annotations(base, views, followable)
        write_table(table, ann_path, "annotations")
        if goals_written:
            write_table(instructions, ws / "instructions.parquet", "instructions")
    n_journal = sum(len(v.records) for v in views.values())
    return CompactResult(table.num_rows, n_journal, tuple(views), goals_written, skipped)


def _apply_goals(instructions: pa.Table, views: dict[str, JournalView]) -> tuple[int, pa.Table]:
    """Set the goal of instructions that have none to the earliest goal an annotator picked."""
    picks: dict[str, str] = {}
    for name in sorted(views):
        for iid, goal in views[name].goals.items():
            picks.setdefault(iid, goal)
    if not picks:
        return 0, instructions
    ids = instructions.column("id").to_pylist()
    goals = instructions.column("goal").to_pylist()
    changed = 0
    for i, iid in enumerate(ids):
        if goals[i] is None and iid in picks:
            goals[i] = picks[iid]
            changed += 1
    if not changed:
        return 0, instructions
    index = instructions.schema.get_field_index("goal")
    return changed, instructions.set_column(index, instructions.schema.field(index), pa.array(goals, pa.string()))


def _follow_checker(ws: Path, instructions: pa.Table) -> Any:
    """`check(instruction_id, segments) -> bool`: do the frames reach the instruction's goal?"""
    from wayframe.corpus.world.floor import load_map
    from wayframe.corpus.world.simulator import Simulator

    rows = {
        r["id"]: r for r in instructions.select(["id", "map_id", "start_node", "start_heading", "goal"]).to_pylist()
    }
    sims: dict[str, Simulator] = {}

    def check(iid: str, segments: tuple[Segment, ...]) -> bool:
        row = rows.get(iid)
        if row is None or row["goal"] is None or not segments:
            return False
        map_id = row["map_id"]
        if map_id not in sims:
            sims[map_id] = Simulator(load_map(ws / "maps" / f"{map_id}.json"))
        result = sims[map_id].follow(Pose(row["start_node"], row["start_heading"]), [s.frame for s in segments])
        return result.reaches(row["goal"])

    return check


def segs_of(rec: Record) -> list[dict[str, Any]]:
    return [{"start": s.start, "end": s.end, "frame": str(s.frame)} for s in rec.segments]


def _merge_annotations(base: pa.Table | None, views: dict[str, JournalView], followable: Any) -> pa.Table:
    journal_keys = {(iid, name) for name, v in views.items() for iid in v.records}
    kept: list[dict[str, Any]] = []
    previous: dict[tuple[str, str], dict[str, Any]] = {}
    outside_gold: set[str] = set()
    for row in base.to_pylist() if base is not None else []:
        key = (row["instruction_id"], row["annotator"])
        if key in journal_keys:
            previous[key] = row
        else:
            kept.append(row)
            if row["gold"]:
                outside_gold.add(row["instruction_id"])
    new_rows: list[dict[str, Any]] = []
    by_instruction: dict[str, list[tuple[datetime, str, Record]]] = {}
    for name, v in views.items():
        for iid, rec in v.records.items():
            by_instruction.setdefault(iid, []).append((rec.time, name, rec))
    for iid, recs in sorted(by_instruction.items()):
        recs.sort(key=lambda t: (t[0], t[1]))
        good = [(t, n, r) for t, n, r in recs if r.status == "done" and followable(iid, r.segments)]
        gold_name = None
        if iid not in outside_gold and good and all(r.segments == good[0][2].segments for _, _, r in good):
            gold_name = good[0][1]
        # An adjudicated gold row keeps its flag while unchanged; then no one else becomes gold.
        kept_gold = {
            name
            for _, name, rec in recs
            if rec.status == "done"
            and (prev := previous.get((iid, name))) is not None
            and prev["gold"]
            and prev["segments"] == segs_of(rec)
        }
        if kept_gold:
            gold_name = None
        for _, name, rec in recs:
            new_rows.append(
                {
                    "instruction_id": iid,
                    "annotator": name,
                    "segments": segs_of(rec),
                    "created": rec.time,
                    "gold": name == gold_name or name in kept_gold,
                    "status": rec.status,
                    "note": rec.note,
                }
            )
    return pa.Table.from_pylist(kept + new_rows, schema=ANNOTATIONS)


class Workspace:
    """A workspace opened by one annotator: the dataset, their journal and what it says.

    Every `save_*`/`pick_goal` call is on disk (fsynced) when it returns; `open_instruction` and
    `set_order` (UI state) are written without fsync: they survive a kill, not a power cut."""

    def __init__(self, folder: Path, annotator: str, dataset: Any, journal: Journal) -> None:
        self.folder = folder
        self.annotator = annotator
        self.dataset = dataset
        self.journal = journal
        self.view = view_of(journal.entries, str(journal.path))
        self._sims: dict[str, Any] = {}

    @classmethod
    def open(
        cls,
        folder: str | os.PathLike[str] = DEFAULT_WORKSPACE,
        annotator: str | None = None,
        *,
        create_from: str | os.PathLike[str] | None = None,
        create: bool | None = None,
        clock: Any = None,
    ) -> Workspace:
        """Open `folder`. A missing one is created (from `create_from`, default the bundled corpus)
        only when asked: `create` True, or `create_from` given, or `folder` is the default
        `./workspace`; a mistyped path is an error, never a new empty workspace."""
        from wayframe.corpus.datasets.dataset import load_dataset
        from wayframe.corpus.destinations import refuse_version_folder

        ws = Path(folder)
        name = check_annotator(annotator or default_annotator())
        refuse_version_folder(ws, "annotate in it")
        if not ws.exists():
            if create is None:
                create = create_from is not None or ws == Path(DEFAULT_WORKSPACE)
            if not create:
                raise WayframeError(
                    f"{ws}: no such workspace (give --new to create it from the bundled corpus, "
                    "or --from DATASET to create it from a dataset)"
                )
            create_workspace(ws, create_from)
        elif not is_workspace(ws):
            raise WayframeError(f"{ws}: exists but is not a workspace (no instructions.parquet)")
        from wayframe.corpus.store import clean_stale_staging

        for place in (ws, ws / "journals", ws / "maps"):  # what killed imports and saves left
            clean_stale_staging(place)
        dataset = load_dataset(ws)
        journal = Journal(journal_path(ws, name), clock=clock)
        try:
            self = cls(ws, name, dataset, journal)
            known = {i.id for i in dataset.instructions}
            unknown = sorted(set(self.view.records) - known)
            if unknown:
                raise WayframeError(
                    f"{journal.path}: annotates instruction {unknown[0]!r}, which is not in the workspace"
                )
        except BaseException:
            journal.close()
            raise
        return self

    # -- reading ---------------------------------------------------------------------------------
    @property
    def instructions(self) -> tuple[Any, ...]:
        return self.dataset.instructions

    def simulator(self, map_id: str) -> Any:
        from wayframe.corpus.world.simulator import Simulator

        if map_id not in self._sims:
            self._sims[map_id] = Simulator(self.dataset.maps[map_id])
        return self._sims[map_id]

    def goal_of(self, instruction: Any) -> str | None:
        """The instruction's goal, or the room this annotator picked on the map for it."""
        return instruction.goal or self.view.goals.get(instruction.id)

    def record(self, instruction_id: str) -> Record | None:
        return self.view.records.get(instruction_id)

    def draft(self, instruction_id: str) -> Draft | None:
        return self.view.drafts.get(instruction_id)

    def status(self, instruction_id: str) -> str:
        """`done`, `flagged`, `skipped`, `in progress` (a draft) or `to do`."""
        rec = self.record(instruction_id)
        if rec is not None:
            return rec.status
        return "in progress" if instruction_id in self.view.drafts else "to do"

    def done_count(self, among: Any = None) -> int:
        """Instructions this annotator has done (among the ids `among`, when given)."""
        keep = None if among is None else set(among)
        return sum(
            1 for r in self.view.records.values() if r.status == "done" and (keep is None or r.instruction in keep)
        )

    def done_on(self, day: Any) -> int:
        """Instructions this annotator finished on `day` (a date, in local time)."""
        return sum(1 for r in self.view.records.values() if r.status == "done" and r.time.astimezone().date() == day)

    def mean_seconds(self) -> float | None:
        secs = [r.seconds for r in self.view.records.values() if r.status == "done"]
        return sum(secs) / len(secs) if secs else None

    # -- writing (each fsynced before returning) -------------------------------------------------
    def _append(self, kind: str, instruction: str = "", *, durable: bool = True, **data: Any) -> Entry:
        entry = self.journal.append(kind, instruction, durable=durable, **data)
        self.view = _fold(self.view, entry, str(self.journal.path))
        return entry

    def open_instruction(self, instruction_id: str, cursor: int | None = None) -> None:
        """Remember the instruction on screen and, when given, its token cursor (UI state: written,
        not fsynced; see `Journal.append`), so a reopened session resumes with the cursor there."""
        if self.view.position == instruction_id and (cursor is None or cursor == self.view.cursor):
            return
        if cursor is None:
            self._append("open", instruction_id, durable=False)
        else:
            self._append("open", instruction_id, durable=False, cursor=int(cursor))

    def set_order(self, order: str) -> None:
        if self.view.order != order:
            self._append("order", durable=False, order=order)

    def save_draft(self, instruction_id: str, spans: tuple[SpanTuple, ...], cursor: int, suggested: bool) -> None:
        self._append("draft", instruction_id, spans=[list(s) for s in spans], cursor=cursor, suggested=suggested)

    def save_annotation(
        self,
        instruction_id: str,
        segments: tuple[Segment, ...],
        *,
        status: str = "done",
        note: str = "",
        seconds: float = 0.0,
        source: str = "edited",
    ) -> Record:
        if status not in FINAL_STATUSES:
            raise ValueError(f"status {status!r}")
        segs = [[s.start, s.end, str(s.frame)] for s in sorted(segments)]
        self._append(
            "annotation",
            instruction_id,
            status=status,
            segments=segs,
            note=note,
            seconds=round(float(seconds), 3),
            source=source,
        )
        return self.view.records[instruction_id]

    def reject(self, instruction_id: str, reason: str) -> Record:
        """Record that the instruction is unusable (a `reject` entry; its row gets status
        `rejected` with `reason` as its note): adjudication then neither makes gold of it nor queues it."""
        reason = " ".join(reason.split())
        if not reason:
            raise WayframeError(f"{instruction_id}: a reject needs a reason")
        self._append("reject", instruction_id, reason=reason)
        return self.view.records[instruction_id]

    def pick_goal(self, instruction_id: str, goal: str) -> None:
        self._append("goal", instruction_id, goal=goal)

    def compact(self) -> CompactResult:
        return compact(self.folder)

    def close(self, *, compact_now: bool = True) -> CompactResult | None:
        """Compact (unless told not to) and release the journal."""
        try:
            return self.compact() if compact_now else None
        finally:
            self.journal.close()


def _fold(view: JournalView, entry: Entry, where: str) -> JournalView:
    """`view` updated with one new entry (what `view_of` would give for the longer journal)."""
    new = view_of([entry], where)
    records = dict(view.records)
    drafts = dict(view.drafts)
    goals = dict(view.goals)
    records.update(new.records)
    for iid in new.records:
        drafts.pop(iid, None)
    drafts.update(new.drafts)
    goals.update(new.goals)
    position = new.position or view.position
    if entry.kind == "open":
        cursor = new.cursor
    elif entry.kind == "draft" and entry.instruction == position:
        cursor = new.drafts[entry.instruction].cursor
    else:
        cursor = view.cursor
    return JournalView(records, drafts, goals, position, new.order or view.order, cursor)
