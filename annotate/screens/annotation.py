"""The annotation screen: the queue, the open instruction, its map and the model's suggestions,
and every key of the work (`annotate.keys`).

Attributes down, messages up: the screen turns keys into calls on the `Session` (which owns the
open instruction, its `Editor` and the journal writes) and hands each panel what to show by a
method call; the panels post messages (`QueuePanel.Picked`) back up. The model runs in thread
workers: suggestions are requested per instruction and tagged with the instruction id and the
editor's generation, so a result that arrives after the annotator moved on or edited is never
applied.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any, Literal

from textual import events, on, work
from textual.actions import parse as parse_action
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.screen import Screen
from textual.theme import Theme
from textual.widgets import Footer
from textual.worker import get_current_worker

from wayframe.annotate.entry import Entry, RoomPicker
from wayframe.annotate.keys import BINDINGS, PASS_THROUGH, key_actions, key_help
from wayframe.annotate.queue_order import FINISHED
from wayframe.annotate.screens.help import HelpScreen
from wayframe.annotate.session import Session, reason_of
from wayframe.annotate.state import Editor, EditRefused, FrameEntry, Span
from wayframe.annotate.suggest import Suggester, Suggestion
from wayframe.annotate.widgets.entry_bar import EntryBar
from wayframe.annotate.widgets.instruction_view import InstructionView
from wayframe.annotate.widgets.map_view import MapView, verdict
from wayframe.annotate.widgets.queue import QueuePanel, Row
from wayframe.annotate.widgets.suggestions_view import SuggestionsView
from wayframe.annotate.widgets.title_bar import Title, TitleBar
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment


class AnnotationScreen(Screen[None]):
    """Segment instructions into action frames against the map, with live model suggestions."""

    BINDINGS = BINDINGS

    RERANK_EVERY = 25
    """In uncertainty order, margins are recomputed with the learned weights this often."""

    class Ready(Message):
        """The first instruction is open: the app may start loading the model."""

    RETRY_SECONDS = 3.0
    """How often edits kept in memory (the journal could not be written) are tried again; every
    edit tries them too."""

    def __init__(self, session: Session, *, model_expected: bool) -> None:
        super().__init__()
        self.session = session
        self.model_expected = model_expected  # a model is loading (or failed): not "annotate by hand"
        self.model_name = "loading model…" if model_expected else "no model"
        self.goal_preview: str | None = None  # the room highlighted on the map while picking a goal
        self.entry: Entry | None = None  # what is being typed (a frame, a note, an id, the filter, a goal)
        self._echo: list[str] = []  # letters a set frame completed for the annotator, still to be typed
        self._keys = key_actions(BINDINGS)
        # what was last painted: (instruction id, the suggestions tuple shown); an accept needs it
        self.seen: tuple[str | None, object] = (None, None)
        self.to_learn: deque[tuple[str, tuple[Segment, ...]]] = deque()  # accepted, not learned yet
        self._retraining = 0  # the retrain running (its number), 0 when none
        self._start_at_top = False  # open the most uncertain instruction once the margins come

    # -- layout ----------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        yield TitleBar("", id="titlebar")
        with Horizontal(id="main"):
            yield QueuePanel(id="queue")
            with Vertical(id="work"):
                yield InstructionView(id="instruction")
                yield EntryBar(id="entry")
                with Horizontal(id="lower"):
                    yield MapView(id="map")
                    yield SuggestionsView(id="suggestions")
        yield Footer()

    @property
    def queue(self) -> QueuePanel:
        return self.query_one(QueuePanel)

    @property
    def instruction_view(self) -> InstructionView:
        return self.query_one(InstructionView)

    @property
    def entry_bar(self) -> EntryBar:
        return self.query_one(EntryBar)

    @property
    def map_view(self) -> MapView:
        return self.query_one(MapView)

    @property
    def suggestions_view(self) -> SuggestionsView:
        return self.query_one(SuggestionsView)

    def on_mount(self) -> None:
        se = self.session
        self.queue.border_title = "Queue"
        self.instruction_view.border_title = "Instruction"
        self.map_view.border_title = "Map"
        self.suggestions_view.border_title = "Suggestions"
        self.queue.set_rows(self._rows())
        allowed = set(se.only) if se.only is not None else se.by_id
        start = se.ws.view.position if se.ws.view.position in allowed else None
        in_order = se.ordered()
        first = start or se.first_unfinished(self.queue.shown_ids) or (in_order[0].id if in_order else None)
        if first is not None:
            self.load(first)
        self.entry_bar.display = False
        self.instruction_view.focus()
        self.post_message(self.Ready())
        self._refresh_progress()
        self.app.theme_changed_signal.subscribe(self, self._theme_changed)
        self.set_interval(self.RETRY_SECONDS, self.retry_saving)

    def retry_saving(self) -> None:
        """Write the edits kept in memory, if any; the title bar says when they are saved."""
        if self.session.retry_saving():
            self._refresh_title()

    def _theme_changed(self, theme: Theme) -> None:
        """Panels that draw their own text redraw it in the new theme's colours."""
        self.query_one(TitleBar).refresh_view()
        self.queue.refresh_progress()
        self.queue.query_one("#queue-list").refresh()
        self.instruction_view.refresh_view()
        self.map_view.refresh_view()
        self.suggestions_view.refresh_view()

    # -- queue -----------------------------------------------------------------------------------
    def _rows(self) -> list[Row]:
        return [self._row(i.id) for i in self.session.ordered()]

    def _row(self, iid: str) -> Row:
        se = self.session
        status = se.status_of(iid)
        frames: set[str] = set()
        annotators: set[str] = set()
        flagged = status == "flagged"
        for a in se.ws.dataset.annotations_for(iid):
            frames.update(str(s.frame) for s in a.segments)
            annotators.add(a.annotator)
            flagged = flagged or a.status == "flagged"
        record = se.ws.record(iid)
        if record is not None:
            frames.update(str(s.frame) for s in record.segments)
            annotators.add(se.ws.annotator)
        return Row(iid, se.by_id[iid].text, status, frozenset(frames), frozenset(annotators), flagged)

    def _update_row(self, iid: str) -> None:
        self.queue.set_row(self._row(iid))

    def _first_unfinished(self, after: str | None = None) -> str | None:
        """The next unfinished instruction in the queue's order: in uncertainty order the most
        uncertain one left (from the top), in corpus order the next one after `after`."""
        se = self.session
        if se.order == "uncertainty" and se.margins:
            shown = self.queue.shown_ids
            return next((i for i in shown if se.ws.status(i) not in FINISHED and i != after), None)
        return se.first_unfinished(self.queue.shown_ids, after)

    def _apply_order(self) -> None:
        self.queue.set_rows(self._rows())
        if self.session.current is not None:
            self.queue.set_current(self.session.current.id)
        self._refresh_progress()

    # -- opening an instruction -----------------------------------------------------------------
    def load(self, iid: str) -> None:
        """Open `iid` and show it, then ask the model about it."""
        self.goal_preview = None
        self.session.open(iid)
        self.queue.set_current(iid)
        self._refresh_all()
        self.request_suggestions_for(iid)

    def request_suggestions_for(self, iid: str) -> None:
        """Fresh suggestions for `iid` unless the current weights already made them."""
        se = self.session
        if se.suggester is None or se.editor is None:
            return
        if se.suggester.cached(iid) is not None:
            self._prefetch_after(iid)
            return
        if not se.suggestions:
            self.suggestions_view.set_status("thinking…")
        self.suggest(iid, se.editor.generation)

    @work(thread=True, exclusive=True, group="suggest")
    def suggest(self, iid: str, generation: int) -> None:
        """Ask the model for the k best analyses of `iid`; the result is tagged (iid, generation)."""
        suggester = self.session.suggester
        assert suggester is not None
        try:
            result = suggester.suggest(self.session.by_id[iid])
        except Exception as err:  # a model bug must not take the annotator's session down
            self.app.call_from_thread(self._model_failed, f"suggestion failed: {err}")
            return
        if not get_current_worker().is_cancelled:
            self.app.call_from_thread(self._suggestions_ready, iid, generation, result)

    @work(thread=True, exclusive=True, group="prefetch")
    def prefetch(self, ids: list[str]) -> None:
        """Suggestions for the next instructions in the queue, so moving on shows them at once."""
        worker = get_current_worker()
        for iid in ids:
            suggester = self.session.suggester
            if worker.is_cancelled or suggester is None:
                return
            if suggester.cached(iid) is None:
                try:
                    suggester.suggest(self.session.by_id[iid])
                except Exception:
                    return
                self.app.call_from_thread(self._update_row, iid)

    def _prefetch_after(self, iid: str, count: int = 3) -> None:
        ids = self.queue.shown_ids
        suggester = self.session.suggester
        if iid in ids and suggester is not None:
            k = ids.index(iid)
            self.prefetch([i for i in ids[k + 1 : k + 1 + count] if suggester.cached(i) is None])

    def _model_failed(self, text: str) -> None:
        self.suggestions_view.set_status(text)

    def _suggestions_ready(self, iid: str, generation: int, suggestions: tuple[Suggestion, ...]) -> None:
        self._update_row(iid)
        if self.session.receive(iid, generation, suggestions):
            self._refresh_all()
            self._prefetch_after(iid)

    # -- the model (loaded by the app) ------------------------------------------------------------
    def model_status(self, text: str) -> None:
        """The model is still coming (training on a first run): `text` says how far it is."""
        self.model_name = "training…"
        self.suggestions_view.set_status(text)
        self._refresh_title()

    def model_ready(self, suggester: Suggester | None, name: str) -> None:
        """The model is loaded (`suggester`), or could not be (None; `name` says why)."""
        se = self.session
        self.model_name = name
        se.model_ready(suggester)
        if suggester is not None:
            self.suggestions_view.status = self._learned_note()  # a workspace model's, from the start
            if se.current is not None:
                self.request_suggestions_for(se.current.id)
            if se.order == "uncertainty":
                self.rank_by_uncertainty()
        else:
            self.suggestions_view.set_status(f"model {name}: annotate by hand")
        self._refresh_title()

    def learn_from(self, iid: str, segments: tuple[Segment, ...]) -> None:
        """Queue an accepted annotation for learning; a thread worker learns it (never blocks typing)."""
        self.to_learn.append((iid, segments))
        self.call_after_refresh(self.learn_pending)  # paint the next instruction first

    def _learn_one(self) -> bool:
        """Learn the oldest accepted annotation still queued; False when none is left."""
        suggester = self.session.suggester
        try:
            iid, segments = self.to_learn.popleft()
        except IndexError:
            return False
        if suggester is not None:
            suggester.learn(self.session.by_id[iid], segments)
        return True

    @work(thread=True, group="learn")
    def learn_pending(self, keep: bool = False) -> None:
        """Learn every queued annotation, then keep the model in the workspace (`online_model`)."""
        try:
            learned = keep
            while self._learn_one():
                learned = True
            if learned:
                self.app.call_from_thread(self._learned)
                keep_model = getattr(self.app, "keep_model", None)
                if keep_model is not None:
                    keep_model(force=keep)
        except OSError as err:  # a full disk, a read-only workspace: the journal still has every annotation
            self.app.call_from_thread(self._model_failed, f"suggestion model not saved: {reason_of(err)}")
        except Exception as err:
            self.app.call_from_thread(self._model_failed, f"learning failed: {err}")

    async def learn_now(self) -> None:
        """Finish learning what was accepted (on quit): wait for the learning worker, learn the rest."""
        for worker in list(self.workers):
            if worker.group == "learn" and not worker.is_finished:
                await worker.wait()
        while self._learn_one():
            pass

    def learned_text(self) -> str:
        """What the model has learned from: `learned from 37 accepted · retrained on 120 gold`."""
        suggester = self.session.suggester
        if suggester is None:
            return ""
        text = f"learned from {suggester.learned} accepted"
        if suggester.retrained_on is not None:
            text += f" · retrained on {suggester.retrained_on} gold"
        return text

    def _learned_note(self) -> str:
        """`learned_text` once the model has learned anything (else nothing to say)."""
        suggester = self.session.suggester
        if suggester is None or (not suggester.learned and suggester.retrained_on is None):
            return ""
        return self.learned_text()

    def _learned(self) -> None:
        suggester = self.session.suggester
        if suggester is None:
            return
        self.suggestions_view.set_status(f"{self.learned_text()} · model v{suggester.version}")
        if self.session.order == "uncertainty" and suggester.learned % self.RERANK_EVERY == 0:
            self.rank_by_uncertainty(fresh=True)

    def action_retrain(self) -> None:
        """Retrain the suggestion model on the workspace's gold in a worker; swapped in when done."""
        if self.session.suggester is None:
            self._refuse("retrain: there is no suggestion model yet")
            return
        self._retraining += 1
        self.suggestions_view.set_status("retraining on the workspace's gold…")
        self.retrain(self._retraining)

    @work(thread=True, exclusive=True, group="retrain")
    def retrain(self, number: int) -> None:
        from wayframe.annotate.online_model import retrain

        se = self.session
        suggester = se.suggester
        assert suggester is not None
        accepted_before = {(r.instruction, r.time) for r in list(se.ws.view.records.values())}
        try:
            model, used = retrain(suggester.model, se.ws)
        except Exception as err:
            self.app.call_from_thread(self._model_failed, f"retrain failed: {err}")
            return
        if get_current_worker().is_cancelled:
            return
        self.app.call_from_thread(self._retrained, number, model, used, accepted_before)

    def _retrained(self, number: int, model: Any, used: int, accepted_before: set[tuple[str, Any]]) -> None:
        """Swap in the retrained model, unless a newer retrain was started; what was accepted while
        it trained is taught to it first, so nothing accepted is lost."""
        se = self.session
        suggester = se.suggester
        if number != self._retraining or suggester is None:
            return
        self._retraining = 0
        records = [r for r in se.ws.view.records.values() if (r.instruction, r.time) not in accepted_before]
        late = [(r.instruction, tuple(r.segments)) for r in records if r.status == "done" and r.segments]

        def replay(m: Any) -> None:
            sim = se.ws.simulator
            for iid, segs in late:
                inst = se.by_id[iid]
                m.learn([t.text for t in inst.tokens], inst.start, sim(inst.map_id), segs)

        suggester.swap(model, used, replay)
        suggester.learned = len(late)
        self.suggestions_view.set_status(f"retrained · {self.learned_text()} · model v{suggester.version}")
        if se.current is not None:
            self.request_suggestions_for(se.current.id)
        self.learn_pending(keep=True)  # keeps the new model in the workspace

    @work(thread=True, exclusive=True, group="order")
    def rank_by_uncertainty(self, fresh: bool = False) -> None:
        """Margins of every unfinished instruction (smallest first in the queue), computed here and
        handed to the UI thread at the end; `fresh` recomputes those already known."""
        se = self.session
        suggester = se.suggester
        if suggester is None:
            return
        worker = get_current_worker()
        known = {} if fresh else dict(se.margins)
        todo = [i for i in se.unfinished() if i.id not in known]
        margins: dict[str, float] = {}
        for n, inst in enumerate(todo, 1):
            if worker.is_cancelled:
                return
            try:
                margins[inst.id] = suggester.margin(inst)
            except Exception:
                margins[inst.id] = float("inf")
            if n % 25 == 0:
                self.app.call_from_thread(self._ranking_progress, n, len(todo))
        if not worker.is_cancelled:
            self.app.call_from_thread(self._ranked, {**known, **margins})

    def _ranked(self, margins: dict[str, float]) -> None:
        self.session.margins = margins
        self._apply_order()
        if self._start_at_top and self.session.order == "uncertainty":
            self._start_at_top = False
            self._go_most_uncertain()

    def _go_most_uncertain(self) -> None:
        """Open the most uncertain unfinished instruction (uncertainty order starts there)."""
        top = self._first_unfinished()
        if top is not None and (self.session.current is None or top != self.session.current.id):
            self.load(top)

    def _ranking_progress(self, n: int, total: int) -> None:
        self.queue.set_progress(f"ranking by uncertainty {n} / {total}…")

    # -- drawing ----------------------------------------------------------------------------------
    def _refresh_all(self) -> None:
        self._refresh_instruction()
        self._refresh_map()
        self._refresh_suggestions()
        self._refresh_progress()
        se = self.session
        shown = (None if se.current is None else se.current.id, se.suggestions)
        self.call_after_refresh(self._painted, shown)

    def _painted(self, shown: tuple[str | None, object]) -> None:
        """The instruction and suggestions in `shown` are on screen now (they may be accepted)."""
        se = self.session
        if se.current is not None and shown[0] == se.current.id and shown[1] is se.suggestions:
            self.seen = shown

    def _refresh_progress(self) -> None:
        self.queue.set_progress(self.session.progress())
        self._refresh_title()

    def _refresh_title(self) -> None:
        ws = self.session.ws
        self.query_one(TitleBar).show_title(Title(ws.folder.name, ws.annotator, self.model_name, self.session.saved))

    def _refresh_instruction(self) -> None:
        se, view = self.session, self.instruction_view
        inst = se.current
        if inst is None:
            view.show_instruction(se.editor, message=se.message)
            return
        goal = se.goal()
        goal_text = "no goal (G picks one)" if goal is None else f"goal {se.graph().nodes[goal].get('label') or goal}"
        info = f"{inst.id} · giver {inst.giver} · route {inst.route} · start {inst.start} · {goal_text} · {se.status_of(inst.id)}"
        view.border_title = f"Instruction {inst.id}"
        view.border_subtitle = "suggested: enter accepts" if se.editor and se.editor.suggested else ""
        view.show_instruction(se.editor, tokens=inst.tokens, raw=inst.text, info=info, message=se.message)

    def _refresh_map(self) -> None:
        se = self.session
        if se.current is None or se.editor is None:
            return
        inst = se.current
        unframed = sum(1 for s in se.editor.spans if s.frame is None)
        goal = se.goal()
        route_verdict = verdict(
            se.graph(), se.ws.simulator(inst.map_id), inst.start, se.editor.frames_so_far(), goal, unframed=unframed
        )
        self.map_view.show(se.graph(), inst.start, goal, route_verdict, self.goal_preview)

    def _refresh_suggestions(self) -> None:
        se, sv = self.session, self.suggestions_view
        if se.suggester is None:
            if not self.model_expected:
                sv.status = "no model: annotate by hand"
            elif not sv.status:
                sv.status = "loading model…"
        elif sv.status == "thinking…" and se.suggestions:
            sv.status = self._learned_note()
        applied = se.applied_rank()
        graph = None if se.current is None else se.graph()
        sv.show_suggestions(graph, se.suggestions, applied, se.goal())

    # -- editing ----------------------------------------------------------------------------------
    def _edit(self, change: Callable[[Editor], None]) -> None:
        se = self.session
        if se.editor is None:
            return
        try:
            changed = se.edit(change)
        except EditRefused as err:
            self._refuse(str(err))
            return
        if changed:
            self._refresh_all()
            self._update_row(se.current.id)
        else:
            self._refresh_instruction()

    def _refuse(self, text: str) -> None:
        self.session.message = text
        self.app.bell()
        self._refresh_instruction()

    def action_move(self, delta: int) -> None:
        self._edit(lambda ed: ed.move(delta))

    def action_extend(self, delta: int) -> None:
        self._edit(lambda ed: ed.move(delta, extend=True))

    def action_cue(self, direction: int) -> None:
        self._edit(lambda ed: ed.next_cue(direction))

    def action_segment(self, direction: int) -> None:
        self._edit(lambda ed: ed.next_segment(direction))

    def action_edge(self, end: int) -> None:
        self._edit(lambda ed: ed.move_to(ed.n - 1 if end else 0))

    def action_anchor(self) -> None:
        self._edit(lambda ed: ed.toggle_anchor())

    def action_phrase(self) -> None:
        self._edit(lambda ed: ed.select_phrase())

    def action_grow(self) -> None:
        self._edit(lambda ed: ed.grow_phrase())

    def action_clear(self) -> None:
        self._edit(lambda ed: ed.clear())

    def action_clear_selection(self) -> None:
        self.instruction_view.focus()
        self._edit(lambda ed: ed.clear_selection())

    def action_make(self) -> None:
        ed = self.session.editor
        before = None if ed is None else ed.generation
        self._edit(lambda e: e.make_segment())
        if ed is not None and ed.generation != before:  # a refused make keeps its message, no dialog
            self.action_set_frame()

    def action_set_frame(self) -> None:
        ed = self.session.editor
        if ed is None:
            return
        i = ed.span_index_at(ed.cursor)
        if i is None and ed.anchor is None:
            self._refuse("set frame: the cursor is not on a segment (select tokens and press m)")
            return
        current = ed.spans[i].frame if i is not None else None
        title = (
            "Frame for the selection"
            if i is None or ed.anchor is not None
            else f"Frame for segment {i + 1} (now {current or 'none'})"
        )
        self._open_entry(Entry("frame", title, frame=FrameEntry()))

    def action_cycle_slot(self, slot: int) -> None:
        self._edit(lambda ed: ed.cycle_slot(slot))

    def action_delete(self) -> None:
        self._edit(lambda ed: ed.delete_segment())

    def action_mark_outside(self) -> None:
        self._edit(lambda ed: ed.mark_outside())

    def action_split(self) -> None:
        self._edit(lambda ed: ed.split())

    def action_merge(self) -> None:
        self._edit(lambda ed: ed.merge_next())

    def action_nudge(self, edge: Literal["start", "end"], delta: int) -> None:
        self._edit(lambda ed: ed.nudge(edge, delta))

    def action_edge_to_cursor(self, edge: Literal["start", "end"]) -> None:
        self._edit(lambda ed: ed.edge_to_cursor(edge))

    def action_undo(self) -> None:
        self._edit(lambda ed: ed.undo())

    def action_redo(self) -> None:
        self._edit(lambda ed: ed.redo())

    def action_alternative(self, rank: int) -> None:
        se = self.session
        if rank > len(se.suggestions):
            self._refuse(f"suggestion {rank}: the model offered {len(se.suggestions)}")
            return
        s = se.suggestions[rank - 1]
        self._edit(lambda ed: ed.apply(tuple(Span(x.start, x.end, x.frame) for x in s.segments), suggested=True))
        se.applied = rank
        self._refresh_suggestions()

    # -- deciding ----------------------------------------------------------------------------------
    def action_accept(self) -> None:
        """Save the annotation as it stands as done, learn from it, open the next unfinished."""
        se = self.session
        ed, inst = se.editor, se.current
        if ed is None or inst is None:
            return
        try:
            segments = ed.segments()
        except EditRefused as err:
            self._refuse(str(err))
            return
        if not segments:
            self._refuse("nothing to accept: no segments (S skips, F flags with a note)")
            return
        if self.seen[0] != inst.id or (ed.suggested and self.seen[1] is not se.suggestions):
            # typed ahead (a fast double enter): this instruction or its suggestion was never on screen
            self._refuse(f"{inst.id}: not accepted, its suggestion was not on screen yet; enter accepts it now")
            return
        v = self.map_view.verdict
        if v is not None and v.kind in ("impossible", "elsewhere") and se.confirm != ed.generation:
            se.confirm = ed.generation
            self._refuse(f"the route does not reach the goal ({v.text}): enter again accepts anyway, F flags")
            return
        self._finish("done", segments, "suggestion" if ed.suggested else "edited")
        self.learn_from(inst.id, segments)
        self._go(self._first_unfinished(after=inst.id))

    def _finish(self, status: str, segments: tuple[Segment, ...], source: str, note: str = "") -> None:
        self.session.finish(status, segments, source, note)
        self._update_row(self.session.current.id)
        self._refresh_progress()

    def action_skip(self) -> None:
        if self.session.current is None:
            return
        iid = self.session.current.id
        self._finish("skipped", (), "edited")
        self._go(self._first_unfinished(after=iid))

    def action_flag(self) -> None:
        se = self.session
        if se.current is None:
            return
        iid = se.current.id
        old = se.ws.record(iid)
        entry = Entry("flag", f"Flag {iid}: what is wrong? (e.g. cannot reach the goal)", target=iid)
        entry.line.text = old.note if old else ""
        self._open_entry(entry)

    def _flag_done(self, entry: Entry) -> None:
        se = self.session
        iid = entry.target
        if se.current is None or se.current.id != iid:
            return
        self._finish("flagged", se.framed_segments(), "edited", entry.line.text.strip())
        self._go(self._first_unfinished(after=iid))

    # -- moving between instructions --------------------------------------------------------------
    def _go(self, iid: str | None) -> None:
        if iid is None:
            self.session.message = "every instruction in the queue is finished"
            self._refresh_instruction()
            return
        self.load(iid)

    def _step(self, delta: int) -> None:
        ids = self.queue.shown_ids
        current = self.session.current
        if not ids or current is None:
            return
        k = ids.index(current.id) if current.id in ids else -1
        self.load(ids[(k + delta) % len(ids)])

    def action_next(self) -> None:
        self._step(1)

    def action_previous(self) -> None:
        self._step(-1)

    def action_next_unfinished(self) -> None:
        current = self.session.current
        self._go(self._first_unfinished(after=current.id if current else None))

    def action_jump(self) -> None:
        self._open_entry(Entry("jump", "Jump to instruction id"))

    def _jump_done(self, entry: Entry) -> None:
        iid = entry.line.text.strip()
        if not iid:
            return
        if iid not in self.session.by_id:
            self._refuse(f"jump: no instruction with id {iid!r}")
            return
        self.load(iid)

    def action_filter(self) -> None:
        entry = Entry("filter", "Filter the queue")
        entry.line.text = self.queue.filter_text
        self._open_entry(entry)

    def _filter_typed(self, entry: Entry) -> None:
        self.queue.set_filter(entry.line.text)

    def _filter_done(self, entry: Entry) -> None:
        """Enter in the filter: keep it; open its first instruction unless the current one passes it."""
        self.queue.set_filter(entry.line.text)
        self._refresh_progress()
        current = self.session.current
        shown = self.queue.shown_ids
        if shown and (current is None or current.id not in shown):
            self.load(shown[0])

    @on(QueuePanel.Picked)
    def _picked(self, event: QueuePanel.Picked) -> None:
        self.instruction_view.focus()
        self.load(event.instruction_id)

    def action_toggle_order(self) -> None:
        """Corpus / uncertainty order; uncertainty order opens the most uncertain unfinished one
        (once the margins are known)."""
        se = self.session
        se.toggle_order()
        if se.order == "uncertainty":
            self._start_at_top = True
            if se.suggester is None:
                se.message = "uncertainty order needs the model; it applies once the model is loaded"
            else:
                self.rank_by_uncertainty()
        self._apply_order()
        self._refresh_instruction()

    def action_pick_goal(self) -> None:
        se = self.session
        inst = se.current
        if inst is None:
            return
        if inst.goal is not None:
            self._refuse(
                f"{inst.id} already has its goal ({inst.goal}); only instructions without one get a goal picked"
            )
            return
        rooms = sorted(
            ((n, str(a.get("label") or n)) for n, a in se.graph().nodes(data=True) if a.get("kind") == "room"),
            key=lambda r: (r[1], r[0]),
        )
        self._open_entry(Entry("goal", "Pick the goal room", rooms=RoomPicker(rooms), target=inst.id))
        self.preview_goal(self.entry.rooms.highlighted if self.entry and self.entry.rooms else None)

    def _goal_done(self, entry: Entry) -> None:
        se = self.session
        node = entry.rooms.highlighted if entry.rooms else None
        self.goal_preview = None
        if node is None:
            self._refuse("pick the goal: no room matches")
            return
        if se.current is not None and se.current.id == entry.target:
            se.pick_goal(se.current.id, node)
        self._refresh_all()

    def preview_goal(self, node: str | None) -> None:
        """Show `node` on the map as the candidate goal (None: no candidate)."""
        self.goal_preview = node
        self._refresh_map()

    def action_toggle_map(self) -> None:
        """Hide the map (the suggestions take its room) or show it again."""
        self.map_view.display = not self.map_view.display
        self.set_class(not self.map_view.display, "no-map")
        if self.map_view.display:
            self._refresh_map()

    def on_resize(self, event: events.Resize) -> None:
        """A small terminal (80x24) gets the compact layout of app.tcss (`narrow`, `short`)."""
        self.set_class(event.size.width < 100, "narrow")
        self.set_class(event.size.height < 30, "short")

    def action_compact(self) -> None:
        try:
            result = self.session.ws.compact()
        except (WayframeError, OSError) as err:
            self._refuse(f"compaction failed: {err}")
            return
        self.session.message = (
            f"compacted: {result.rows} annotation rows ({result.from_journals} from journals) written"
        )
        self._refresh_instruction()

    def action_map_zoom(self, steps: int) -> None:
        self.map_view.zoom(steps)

    def action_map_pan(self, dx: int, dy: int) -> None:
        self.map_view.pan(dx, dy)

    def action_map_reset(self) -> None:
        self.map_view.reset_view()

    def action_help(self) -> None:
        self.app.push_screen(HelpScreen(key_help(self.BINDINGS, self.app.get_key_display)))

    # -- keys: every key is handled here, in the order typed --------------------------------------
    def take_key(self, event: events.Key) -> bool:
        """Handle `event` at once, before Textual routes it (the app calls this for every key, in
        order): an open entry takes its keys, then a binding of `keys.py` runs. Handling keys here
        rather than in a dialog of their own means a burst (`fedl3`) can never reach a dialog before
        it exists, nor a binding of this screen meant for the dialog. False: let Textual have it."""
        key = event.key
        if self.entry is not None:
            self._entry_key(self.entry, key, event.character if event.is_printable else None)
            return True
        if self._echo:
            typed = (event.character or "").upper()
            expected = self._echo.pop(0)
            if typed == expected:
                return True  # the letter the frame entry completed for the annotator
            self._echo.clear()
        if key in PASS_THROUGH:
            return False
        if self.focused is self.queue.query_one("#filter"):
            self.action_filter()  # a click put the focus in the filter: type into it
            self._entry_key(self.entry, key, event.character if event.is_printable else None)  # type: ignore[arg-type]
            return True
        action = self._keys.get(key)
        if action is None:
            return bool(event.is_printable)  # an unbound letter does nothing (and goes nowhere else)
        target, name, params = parse_action(action)
        if target == "app":
            return False  # quit: the app's own binding
        getattr(self, f"action_{name}")(*params)
        return True

    def _open_entry(self, entry: Entry) -> None:
        self.entry = entry
        self._echo.clear()
        self.entry_bar.show_entry(entry)

    def _close_entry(self) -> None:
        self.entry = None
        self.entry_bar.show_entry(None)
        if self.goal_preview is not None:
            self.preview_goal(None)

    def _entry_key(self, entry: Entry, key: str, char: str | None) -> None:
        entry.message = ""
        if key == "escape":
            self._close_entry()
            if entry.kind == "filter":
                self._refresh_progress()
            return
        if entry.kind == "frame":
            self._frame_key(entry, key, char)
        elif key == "enter":
            self._close_entry()
            {"flag": self._flag_done, "jump": self._jump_done, "filter": self._filter_done, "goal": self._goal_done}[
                entry.kind
            ](entry)
            return
        elif entry.kind == "goal" and entry.rooms is not None:
            if key in ("up", "down"):
                entry.rooms.move(1 if key == "down" else -1)
            elif key == "backspace":
                entry.rooms.backspace()
            elif char:
                entry.rooms.type(char)
            self.preview_goal(entry.rooms.highlighted)
        elif key == "backspace":
            entry.line.backspace()
        elif char:
            entry.line.type(char)
        if entry.kind == "filter":
            self._filter_typed(entry)
        if self.entry is entry:
            self.entry_bar.show_entry(entry)

    def _frame_key(self, entry: Entry, key: str, char: str | None) -> None:
        """A key of the frame entry; a frame typed whole is set at once (no enter needed)."""
        fe = entry.frame
        assert fe is not None
        if key == "enter":
            if fe.frame is None:
                entry.message = fe.incomplete()
                self.app.bell()
                return
            self._set_frame(fe.frame)
            return
        if key == "backspace":
            fe.backspace()
        elif key in ("up", "down"):
            fe.cycle(1 if key == "down" else -1)
        elif char and char.isalnum():
            reason = fe.type(char)
            if reason:
                entry.message = f"refused: {reason}"
                self.app.bell()
            elif fe.frame is not None:
                echo = list(fe.echo)
                self._set_frame(fe.frame)
                self._echo = echo
                return
        else:
            entry.message = "letters and digits type the frame; enter sets it, escape cancels"

    def _set_frame(self, frame: Frame) -> None:
        self._close_entry()
        self._edit(lambda e: e.set_frame(frame))
