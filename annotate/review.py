"""What the adjudication screen shows and does, without Textual: each annotator's version of an
instruction (the annotations table's rows, overlaid by the live journals), where the versions
differ token by token, each version's map verdict, and the adjudicator's decisions (take a
version, reject with a reason), written to the adjudicator's journal.

A version taken here becomes gold at the next `wayframe dataset adjudicate` (the adjudicator's
done, follow-able annotation settles the instruction); a reject settles it without gold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from wayframe.annotate.widgets.map_view import Verdict, verdict
from wayframe.corpus.annotation.adjudicate import ADJUDICATOR, QUEUE, read_queue
from wayframe.corpus.annotation.agreement import BUNDLED_GOLD
from wayframe.corpus.annotation.workspace import Record, Workspace, read_journals
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment, segments_to_bio

SHOWN = ("done", "flagged")
"""The statuses of versions worth comparing (a skipped or rejected row has no segments to take)."""


@dataclass(frozen=True, slots=True)
class Version:
    """One annotator's segmentation of the instruction, with what it does on the map."""

    annotator: str
    segments: tuple[Segment, ...]
    status: str
    verdict: Verdict
    imported: bool  # imported corpus gold rather than an annotator's work here

    @property
    def frames(self) -> str:
        return " ".join(str(s.frame) for s in self.segments) or "(no segments)"


@dataclass(frozen=True, slots=True)
class Decision:
    """What the adjudicator decided on the instruction: `taken` (a version), `edited`, `rejected`."""

    kind: str
    text: str


class Review:
    """The versions of the queue's instructions in a workspace, and the adjudicator's decisions."""

    def __init__(self, ws: Workspace, ids: list[str] | None = None) -> None:
        self.ws = ws
        self.by_id = {i.id: i for i in ws.instructions}
        queue_path = ws.folder / QUEUE
        self.reasons: dict[str, str] = {}
        if ids is None:
            entries = read_queue(queue_path) if queue_path.is_file() else []
            ids = [str(e["id"]) for e in entries]
            self.reasons = {str(e["id"]): str(e.get("reason", "")) for e in entries}
        elif queue_path.is_file():
            self.reasons = {str(e["id"]): str(e.get("reason", "")) for e in read_queue(queue_path)}
        self.ids = [i for i in ids if i in self.by_id]
        self.reload()

    def reload(self) -> None:
        """Read the rows and journals again (other annotators keep working meanwhile)."""
        import pyarrow.compute as pc

        from wayframe.corpus.store import read_table

        wanted = set(self.ids)
        rows: dict[str, dict[str, tuple[tuple[Segment, ...], str, bool]]] = {}
        path = self.ws.folder / "annotations.parquet"
        if path.exists() and wanted:
            table = read_table(path, "annotations")
            table = table.filter(pc.is_in(table.column("instruction_id"), value_set=_strings(sorted(wanted))))
            for r in table.to_pylist():
                segs = tuple(Segment(s["start"], s["end"], Frame.parse(s["frame"])) for s in r["segments"])
                rows.setdefault(r["instruction_id"], {})[r["annotator"]] = (segs, r["status"], bool(r["gold"]))
        views = read_journals(self.ws.folder)
        for name, view in views.items():
            for iid, rec in view.records.items():
                if iid in wanted:
                    rows.setdefault(iid, {})[name] = (rec.segments, rec.status, False)
        self.rows = rows
        self.journalled = set(views)

    def versions(self, iid: str) -> list[Version]:
        """Every annotator's shown version (the adjudicator's decision excluded: it is shown apart),
        by annotator name; imported gold is marked."""
        inst = self.by_id[iid]
        graph = self.ws.dataset.maps[inst.map_id]
        sim = self.ws.simulator(inst.map_id)
        goal = self.ws.goal_of(inst)
        out = []
        for name, (segs, status, gold) in sorted(self.rows.get(iid, {}).items()):
            if name == ADJUDICATOR or status not in SHOWN:
                continue
            imported = name in BUNDLED_GOLD or (gold and name not in self.journalled)
            out.append(
                Version(
                    name, segs, status, verdict(graph, sim, inst.start, tuple(s.frame for s in segs), goal), imported
                )
            )
        return out

    def differing(self, iid: str, versions: list[Version] | None = None) -> frozenset[int]:
        """Tokens whose IOB2 tag is not the same in every version."""
        versions = self.versions(iid) if versions is None else versions
        n = len(self.by_id[iid].tokens)
        tags = [segments_to_bio(v.segments, n) for v in versions]
        return frozenset(i for i in range(n) if len({t[i] for t in tags}) > 1)

    def decision(self, iid: str) -> Decision | None:
        """The adjudicator's own record on `iid` (this session's annotator), if any."""
        rec: Record | None = self.ws.record(iid)
        if rec is None:
            return None
        if rec.status == "rejected":
            return Decision("rejected", f"rejected: {rec.note}")
        frames = " ".join(str(s.frame) for s in rec.segments) or "(no segments)"
        how = rec.note or rec.source
        return Decision("taken", f"{rec.status}: {frames} ({how})")

    def take(self, iid: str, version: Version, seconds: float = 0.0) -> Record:
        """Make `version` the adjudicator's annotation of `iid` (gold at the next adjudication)."""
        return self.ws.save_annotation(
            iid,
            version.segments,
            status="done",
            note=f"took {version.annotator}'s version",
            seconds=seconds,
            source="adjudicated",
        )

    def reject(self, iid: str, reason: str) -> Record:
        return self.ws.reject(iid, reason)

    def edit_draft(self, iid: str, version: Version) -> None:
        """Start editing from `version`: it becomes the adjudicator's draft, which the annotation screen opens."""
        spans = tuple((s.start, s.end, str(s.frame)) for s in version.segments)
        self.ws.save_draft(iid, spans, spans[0][0] if spans else 0, False)


def _strings(values: list[str]) -> Any:
    import pyarrow as pa

    return pa.array(values, pa.string())
