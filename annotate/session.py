"""One annotator's session on a workspace: the queue and its order, the open instruction and its
`Editor`, the model's suggestions for it, and every write to the journal. No Textual here: the
annotation screen turns keys into these calls and shows the result.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from datetime import date
from pathlib import Path
from typing import Any

from wayframe.annotate.queue_order import FINISHED, ORDERS, next_unfinished, ordered
from wayframe.annotate.state import Editor, Snapshot, Span
from wayframe.annotate.suggest import Suggester, Suggestion
from wayframe.corpus.annotation.workspace import Entry, Journal, Workspace
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment


@dataclass(frozen=True, slots=True)
class Progress:
    """The queue's progress lines: `312 / 840 done`, done today and mean seconds, the order."""

    done: int
    total: int
    done_today: int
    mean_seconds: float | None
    order: str


def reason_of(err: OSError) -> str:
    """`No space left on device`, `Permission denied`: what the title bar says went wrong."""
    return err.strerror or str(err) or type(err).__name__


class KeptJournal:
    """The workspace's journal, kept by the session: an entry that cannot be written (any OSError:
    a full disk, a read-only workspace) stays in `pending`, in order, and the workspace's view has
    it all the same; every later write, and `retry` (the screen's timer), first writes the pending
    entries in order, so the journal on disk ends up with every edit as if nothing had failed."""

    def __init__(self, journal: Journal) -> None:
        self.journal = journal
        self.pending: list[tuple[Entry, bool]] = []  # (entry, durable), oldest first
        self.error: OSError | None = None  # why the oldest pending entry is not on disk

    @property
    def path(self) -> Path:
        return self.journal.path

    @property
    def entries(self) -> list[Entry]:
        """The entries on disk (the pending ones are not)."""
        return self.journal.entries

    @property
    def last_seq(self) -> int:
        return self.journal.entries[-1].seq if self.journal.entries else 0

    def append(self, kind: str, instruction: str = "", *, durable: bool = True, **data: Any) -> Entry:
        """Write one entry (after the pending ones); when it cannot be written, keep it pending and
        return it as it will be written (the workspace folds it into its view either way)."""
        entry = Entry(self.last_seq + len(self.pending) + 1, self.journal.now(), kind, instruction, data)
        self.pending.append((entry, durable))
        self.retry()
        return entry

    def retry(self) -> bool:
        """Write the pending entries in order, stopping at the first that fails; whether all are written."""
        while self.pending:
            entry, durable = self.pending[0]
            try:
                self.journal.append(entry.kind, entry.instruction, durable=durable, at=entry.time, **entry.data)
            except OSError as err:
                self.error = err
                return False
            self.pending.pop(0)
        self.error = None
        return True

    def close(self) -> None:
        self.journal.close()


class Session:
    """The open instruction and everything the annotator did; the journal has each change when a
    method returns (fsynced by the workspace), or, when it cannot be written, `journal.pending`
    keeps it until a later write or `retry` succeeds (`saved` says which)."""

    def __init__(
        self,
        workspace: Workspace,
        *,
        order: str | None = None,
        only: list[str] | None = None,
        monotonic: Callable[[], float] = time.monotonic,
        today: Callable[[], date] = date.today,
    ) -> None:
        if order is not None and order not in ORDERS:
            raise WayframeError(f"--order {order!r}: one of {', '.join(ORDERS)}")
        self.ws = workspace
        self.journal = KeptJournal(workspace.journal)
        workspace.journal = self.journal  # type: ignore[assignment]  # every write of the workspace goes through it
        self.by_id = {i.id: i for i in workspace.instructions}
        unknown = [i for i in only or () if i not in self.by_id]
        if unknown:
            raise WayframeError(f"queue: instruction {unknown[0]!r} is not in the workspace")
        self.only = list(dict.fromkeys(only)) if only is not None else None
        # the command line wins; otherwise resume the order this annotator last used
        self.order = order or (workspace.view.order if workspace.view.order in ORDERS else "corpus")
        self.monotonic = monotonic
        self.today = today
        self.suggester: Suggester | None = None
        self.margins: dict[str, float] = {}
        self.current: Any = None
        self.editor: Editor | None = None
        self.suggestions: tuple[Suggestion, ...] = ()
        self.suggestions_for: str | None = None  # the instruction the shown suggestions belong to
        self.applied: int | None = None
        self._preapplied: int | None = None  # the editor generation right after a pre-apply
        self.loaded_at = 0.0
        self.saved = "saved ✓"
        self.message = ""
        self.confirm: int | None = None  # the generation a "does not reach the goal" warning was given for

    # -- the queue ---------------------------------------------------------------------------------
    def status_of(self, iid: str) -> str:
        status = self.ws.status(iid)
        if status == "to do" and self.suggester is not None and self.suggester.cached(iid):
            return "suggested"
        return status

    def ordered(self) -> list[Any]:
        """The queue: every instruction (or only those of `--queue`, in its order), in the order chosen."""
        items = [self.by_id[i] for i in self.only] if self.only is not None else list(self.ws.instructions)
        return ordered(items, self.order, self.margins, self.ws.status)

    def first_unfinished(self, shown: list[str], after: str | None = None) -> str | None:
        """The next unfinished of the `shown` queue (of the whole queue when nothing is shown)."""
        return next_unfinished(shown or [i.id for i in self.ordered()], after, self.ws.status)

    def unfinished(self) -> list[Any]:
        return [i for i in self.ordered() if self.ws.status(i.id) not in FINISHED]

    def progress(self) -> Progress:
        ids = self.only
        total = len(ids) if ids is not None else len(self.ws.instructions)
        done = self.ws.done_count(ids)
        return Progress(done, total, self.ws.done_on(self.today()), self.ws.mean_seconds(), self.order)

    def toggle_order(self) -> None:
        self.order = ORDERS[(ORDERS.index(self.order) + 1) % len(ORDERS)]
        self.ws.set_order(self.order)
        self._after_write()

    # -- the open instruction ----------------------------------------------------------------------
    def graph(self) -> Any:
        """The map of the open instruction."""
        return self.ws.dataset.maps[self.current.map_id]

    def goal(self) -> str | None:
        return self.ws.goal_of(self.current) if self.current is not None else None

    def open(self, iid: str) -> None:
        """Open `iid`: its draft, else its record, else nothing yet; the cursor where it was left;
        what the model already said (perhaps with the weights before the last learn step)."""
        inst = self.by_id[iid]
        words = [t.text for t in inst.tokens]
        draft = self.ws.draft(iid)
        record = self.ws.record(iid)
        snapshot = None
        if draft is not None:
            spans = tuple(Span(s, e, None if f is None else Frame.parse(f)) for s, e, f in draft.spans)
            snapshot = Snapshot(spans, min(draft.cursor, max(0, len(words) - 1)), None, draft.suggested)
        elif record is not None:
            snapshot = Snapshot(tuple(Span(s.start, s.end, s.frame) for s in record.segments))
        view = self.ws.view
        if view.position == iid and view.cursor is not None and words:  # resuming: the cursor was here
            cursor = max(0, min(view.cursor, len(words) - 1))
            snapshot = replace(snapshot, cursor=cursor) if snapshot is not None else Snapshot(cursor=cursor)
        self.current = inst
        try:
            self.editor = Editor(words, snapshot)
            note = ""
        except ValueError:  # the workspace's text changed under a saved draft or record
            self.editor = Editor(words)
            note = f"{iid}: the saved segments no longer fit its {len(words)} tokens; start again"
        self.applied = None
        self._preapplied = None
        self.loaded_at = self.monotonic()
        self.message = note
        self.confirm = None
        self.ws.open_instruction(iid)
        self._after_write()
        latest = self.suggester.latest(iid) if self.suggester else None
        self.suggestions = latest[1] if latest else ()
        self.suggestions_for = iid if latest else None
        if latest:
            self._maybe_preapply(iid, self.editor.generation)

    def edit(self, change: Callable[[Editor], None]) -> bool:
        """Apply `change` to the editor (EditRefused propagates); whether the segments changed (then
        the draft is saved) or only the cursor moved (then the journal notes where it is)."""
        ed = self.editor
        assert ed is not None
        before, cursor = ed.generation, ed.cursor
        change(ed)
        self.message = ""
        if ed.generation != before:
            self._save_draft()
            return True
        if ed.cursor != cursor:  # a cursor move is not an edit, but a reopened session resumes there
            self.ws.open_instruction(self.current.id, cursor=ed.cursor)
            self._after_write()
        return False

    def _save_draft(self) -> None:
        ed, inst = self.editor, self.current
        assert ed is not None and inst is not None
        spans = tuple((s.start, s.end, None if s.frame is None else str(s.frame)) for s in ed.spans)
        self.saved = "saving…"
        self.ws.save_draft(inst.id, spans, ed.cursor, ed.suggested)  # fsynced when it returns
        self._saved()
        self.confirm = None

    def _after_write(self) -> None:
        """After a write that is not an edit (a cursor move, an order): it may have written the kept edits."""
        if self.journal.pending or self.saved.startswith("not saved"):
            self._saved()

    def _saved(self) -> None:
        kept = self.journal
        if kept.pending:
            n = len(kept.pending)
            reason = reason_of(kept.error) if kept.error is not None else "waiting"
            self.saved = f"not saved: {reason} ({n} edit{'s' if n != 1 else ''} kept)"
        else:
            self.saved = f"saved ✓ #{kept.last_seq}"

    def retry_saving(self) -> bool:
        """Write the edits kept in memory, if any (the screen's timer); whether `saved` changed."""
        if not self.journal.pending:
            return False
        before = self.saved
        self.journal.retry()
        self._saved()
        return self.saved != before

    def unsaved(self) -> int:
        """Edits kept in memory that the journal does not have yet."""
        return len(self.journal.pending)

    def finish(self, status: str, segments: tuple[Segment, ...], source: str, note: str = "") -> None:
        """Record the open instruction as done, flagged or skipped, with its seconds."""
        inst = self.current
        assert inst is not None
        seconds = self.monotonic() - self.loaded_at
        self.ws.save_annotation(inst.id, segments, status=status, note=note, seconds=seconds, source=source)
        self._saved()

    def framed_segments(self) -> tuple[Segment, ...]:
        ed = self.editor
        return tuple(Segment(s.start, s.end, s.frame) for s in ed.spans if s.frame is not None) if ed else ()

    def pick_goal(self, iid: str, node: str) -> None:
        self.ws.pick_goal(iid, node)
        self._saved()

    def applied_rank(self) -> int | None:
        """The rank of the suggestion the instruction holds as it stands (after undo and redo too),
        or None when it holds the annotator's own segments."""
        ed = self.editor
        if ed is None or not ed.suggested:
            return None
        spans = tuple(Segment(s.start, s.end, s.frame) for s in ed.spans if s.frame is not None)
        if len(spans) != len(ed.spans):
            return None
        return next((s.rank for s in self.suggestions if tuple(sorted(s.segments)) == spans), None)

    # -- the model ---------------------------------------------------------------------------------
    def model_ready(self, suggester: Suggester | None) -> None:
        if self.editor is not None and self.editor.generation == 0:
            # nothing done yet on the open instruction: its seconds count from now, not from
            # startup (loading, or on a first run training, the model is not annotation time)
            self.loaded_at = self.monotonic()
        if suggester is not None:
            self.suggester = suggester

    def receive(self, iid: str, generation: int, suggestions: tuple[Suggestion, ...]) -> bool:
        """Suggestions for `iid` made when the editor was at `generation`: shown if `iid` is still
        open (whether it is, returned), applied only if nothing was edited since."""
        if self.current is None or self.current.id != iid or self.editor is None:
            return False  # the annotator moved on: keep it in the cache only
        self.suggestions = suggestions
        self.suggestions_for = iid
        self._maybe_preapply(iid, generation)
        return True

    def _maybe_preapply(self, iid: str, generation: int) -> None:
        """Pre-apply the best suggestion on an untouched instruction, or refresh a pre-applied one
        nobody has edited since; a result tagged with an older generation is never applied."""
        ed = self.editor
        if ed is None or not self.suggestions or generation != ed.generation:
            return
        untouched = not ed.spans and not ed.can_undo and self.ws.draft(iid) is None and self.ws.record(iid) is None
        if not untouched and self._preapplied != ed.generation:
            return
        best = tuple(Span(s.start, s.end, s.frame) for s in self.suggestions[0].segments)
        if ed.spans != best or not ed.suggested:
            ed.start_from(best)  # not undoable: undo stops at the suggestion
        self._preapplied = ed.generation
        self.applied = 1
        if untouched:  # the wait for a first answer (a cold model compiles) is not annotation time
            self.loaded_at = self.monotonic()
