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

from collections.abc import Callable
from typing import Literal

from textual import on, work
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.screen import Screen
from textual.theme import Theme
from textual.widgets import Footer, Input
from textual.worker import get_current_worker

from wayframe.annotate.keys import BINDINGS, key_help
from wayframe.annotate.screens.frame_entry import FrameScreen
from wayframe.annotate.screens.goal import GoalScreen
from wayframe.annotate.screens.help import HelpScreen
from wayframe.annotate.screens.prompt import PromptScreen
from wayframe.annotate.session import Session
from wayframe.annotate.state import Editor, EditRefused, Span
from wayframe.annotate.suggest import Suggester, Suggestion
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

    def __init__(self, session: Session, *, model_expected: bool) -> None:
        super().__init__()
        self.session = session
        self.model_expected = model_expected  # a model is loading (or failed): not "annotate by hand"
        self.model_name = "loading model…" if model_expected else "no model"
        self.goal_preview: str | None = None  # the room highlighted on the map while picking a goal

    # -- layout ----------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        yield TitleBar("", id="titlebar")
        with Horizontal(id="main"):
            yield QueuePanel(id="queue")
            with Vertical(id="work"):
                yield InstructionView(id="instruction")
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
        self.instruction_view.focus()
        self.post_message(self.Ready())
        self._refresh_progress()
        self.app.theme_changed_signal.subscribe(self, self._theme_changed)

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
        return [Row(i.id, i.text, self.session.status_of(i.id)) for i in self.session.ordered()]

    def _update_row(self, iid: str) -> None:
        inst = self.session.by_id[iid]
        self.queue.set_row(Row(iid, inst.text, self.session.status_of(iid)))

    def _first_unfinished(self, after: str | None = None) -> str | None:
        return self.session.first_unfinished(self.queue.shown_ids, after)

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
            self.suggestions_view.status = ""
            if se.current is not None:
                self.request_suggestions_for(se.current.id)
            if se.order == "uncertainty":
                self.rank_by_uncertainty()
        else:
            self.suggestions_view.set_status(f"model {name}: annotate by hand")
        self._refresh_title()

    @work(thread=True, group="learn")
    def learn_from(self, iid: str, segments: tuple[Segment, ...]) -> None:
        """One online perceptron step from an accepted annotation (never blocks typing)."""
        suggester = self.session.suggester
        if suggester is None:
            return
        try:
            changed = suggester.learn(self.session.by_id[iid], segments)
        except Exception as err:
            self.app.call_from_thread(self._model_failed, f"learning failed: {err}")
            return
        self.app.call_from_thread(self._learned, changed)

    def _learned(self, changed: bool) -> None:
        suggester = self.session.suggester
        if suggester is None:
            return
        self.suggestions_view.set_status(f"learned from {suggester.learned} accepted · model v{suggester.version}")
        if self.session.order == "uncertainty" and suggester.learned % self.RERANK_EVERY == 0:
            self.rank_by_uncertainty(fresh=True)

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

    def _ranking_progress(self, n: int, total: int) -> None:
        self.queue.set_progress(f"ranking by uncertainty {n} / {total}…")

    # -- drawing ----------------------------------------------------------------------------------
    def _refresh_all(self) -> None:
        self._refresh_instruction()
        self._refresh_map()
        self._refresh_suggestions()
        self._refresh_progress()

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
            sv.status = ""
        applied = se.applied if se.editor is not None and se.editor.suggested else None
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

    def action_edge(self, end: int) -> None:
        self._edit(lambda ed: ed.move_to(ed.n - 1 if end else 0))

    def action_anchor(self) -> None:
        self._edit(lambda ed: ed.toggle_anchor())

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

        def done(frame: Frame | None) -> None:
            if frame is not None:
                self._edit(lambda e: e.set_frame(frame))

        title = (
            "Frame for the selection"
            if i is None or ed.anchor is not None
            else f"Frame for segment {i + 1} (now {current or 'none'})"
        )
        self.app.push_screen(FrameScreen("", title), done)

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
        v = self.map_view.verdict
        if v is not None and v.kind in ("impossible", "elsewhere") and se.confirm != ed.generation:
            se.confirm = ed.generation
            self._refuse(f"the route does not reach the goal ({v.text}): enter again accepts anyway, F flags")
            return
        self._finish("done", segments, "suggestion" if ed.suggested else "edited")
        self.call_after_refresh(self.learn_from, inst.id, segments)  # paint the next one first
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

        def done(note: str | None) -> None:
            if note is None or se.current is None or se.current.id != iid:
                return
            self._finish("flagged", se.framed_segments(), "edited", note.strip())
            self._go(self._first_unfinished(after=iid))

        self.app.push_screen(
            PromptScreen(f"Flag {iid}: what is wrong?", "note (e.g. cannot reach the goal)", old.note if old else ""),
            done,
        )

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
        def done(value: str | None) -> None:
            if not value:
                return
            iid = value.strip()
            if iid not in self.session.by_id:
                self._refuse(f"jump: no instruction with id {iid!r}")
                return
            self.load(iid)

        self.app.push_screen(PromptScreen("Jump to instruction id", "id"), done)

    def action_filter(self) -> None:
        self.query_one("#filter", Input).focus()

    @on(Input.Submitted, "#filter")
    def _filter_done(self) -> None:
        self.instruction_view.focus()
        self._refresh_progress()

    @on(QueuePanel.Picked)
    def _picked(self, event: QueuePanel.Picked) -> None:
        self.instruction_view.focus()
        self.load(event.instruction_id)

    def action_toggle_order(self) -> None:
        se = self.session
        se.toggle_order()
        if se.order == "uncertainty":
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

        def done(node: str | None) -> None:
            self.goal_preview = None
            if node is not None and se.current is not None and se.current.id == inst.id:
                se.pick_goal(inst.id, node)
            self._refresh_all()

        self.app.push_screen(GoalScreen(rooms), done)

    def preview_goal(self, node: str | None) -> None:
        """Show `node` on the map as the candidate goal (None: no candidate)."""
        self.goal_preview = node
        self._refresh_map()

    def action_compact(self) -> None:
        try:
            result = self.session.ws.compact()
        except WayframeError as err:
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
