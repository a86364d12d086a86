"""`wayframe annotate`: the keyboard-only annotation app (Textual).

Attributes down, messages up: the app owns the workspace, the `Editor` of the open instruction and
the model; it sets the panels' attributes and asks them to redraw, and the panels post messages
(`QueuePanel.Picked`, `GoalScreen.Previewed`) back up. Every edit is written to the annotator's
journal (fsynced) before the title bar says "saved". The model runs in thread workers: suggestions
are requested per instruction and tagged with the instruction id and the editor's generation, so a
result that arrives after the annotator moved on or edited is never applied.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import replace
from datetime import date
from typing import Any

from rich.style import Style
from rich.text import Text
from textual import on, work
from textual.app import App, ComposeResult, SystemCommand
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import Footer, Input
from textual.worker import get_current_worker

from wayframe.annotate.quiet import QuietStatic
from wayframe.annotate.screens.dialogs import FrameScreen, GoalScreen, HelpScreen, PromptScreen
from wayframe.annotate.state import Editor, EditRefused, Snapshot, Span
from wayframe.annotate.suggest import Suggester, Suggestion
from wayframe.annotate.widgets.instruction_view import InstructionView
from wayframe.annotate.widgets.map_view import MapView, verdict
from wayframe.annotate.widgets.queue import QueuePanel, Row
from wayframe.annotate.widgets.suggestions_view import SuggestionsView
from wayframe.corpus.annotation.workspace import Workspace
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame

ORDERS = ("corpus", "uncertainty")
FINISHED = ("done", "flagged", "skipped")
ModelLoader = Callable[[Callable[[str], None]], tuple[Any, str]]
"""`loader(say) -> (model, name)`, run in a thread; `say(text)` shows progress (e.g. training)."""


def _b(key: str, action: str, description: str, id: str, show: bool = False, key_display: str | None = None) -> Binding:
    return Binding(key, action, description, show=show, id=id, key_display=key_display)


HELP_TEXT: dict[str, str] = {
    "accept": "accept the annotation as it stands, learn from it, go to the next unfinished",
    "edit.make": "make a segment of the selection (or the cursor token), then type its frame",
    "edit.frame": "type the frame of the segment at the cursor (edl2), completed as typed",
    "queue.next": "next instruction in the queue",
    "app.help": "this help: keys and the frame guidelines",
    "app.quit": "quit (compacts the journal into the Parquet tables)",
}


class AnnotateApp(App[None]):
    """Segment instructions into action frames against the map, with live model suggestions."""

    CSS_PATH = "app.tcss"
    TITLE = "Wayframe annotate"
    ENABLE_COMMAND_PALETTE = True

    BINDINGS = [
        _b("enter", "accept", "accept", "accept", True, "⏎"),
        *(_b(str(k), f"alternative({k})", f"use suggestion {k}", f"alternative.{k}") for k in range(1, 6)),
        _b("left,h", "move(-1)", "previous token", "cursor.left"),
        _b("right,l", "move(1)", "next token", "cursor.right"),
        _b("b", "cue(-1)", "previous cue word (ordinal, side, door, hall, verb, punctuation)", "cursor.cue_left"),
        _b("w", "cue(1)", "next cue word", "cursor.cue_right"),
        _b("home", "edge(0)", "first token", "cursor.home"),
        _b("end", "edge(1)", "last token", "cursor.end"),
        _b("shift+left,H", "extend(-1)", "extend the selection left", "select.left"),
        _b("shift+right,L", "extend(1)", "extend the selection right", "select.right"),
        _b("v", "anchor", "set / clear the selection anchor", "select.anchor"),
        _b("escape", "clear_selection", "clear the selection", "select.clear"),
        _b("m", "make", "segment", "edit.make", True),
        _b("f", "set_frame", "frame", "edit.frame", True),
        _b("exclamation_mark", "cycle_slot(0)", "cycle the action slot (G/E)", "edit.slot1", False, "!"),
        _b("at", "cycle_slot(1)", "cycle the entity slot (H/D)", "edit.slot2", False, "@"),
        _b("number_sign", "cycle_slot(2)", "cycle the side slot (L/R/S)", "edit.slot3", False, "#"),
        _b("dollar_sign", "cycle_slot(3)", "cycle the ordinal slot (1/2/3/Z)", "edit.slot4", False, "$"),
        _b("d,delete", "delete", "delete the segment at the cursor", "edit.delete"),
        _b("x", "mark_outside", "mark the selection as non-action text", "edit.outside"),
        _b("s", "split", "split the segment at the cursor", "edit.split"),
        _b("j", "merge", "merge the segment with the next", "edit.merge"),
        _b("left_square_bracket", "nudge('start', -1)", "segment start one token left", "edit.start_left", False, "["),
        _b(
            "right_square_bracket", "nudge('start', 1)", "segment start one token right", "edit.start_right", False, "]"
        ),
        _b("left_curly_bracket", "nudge('end', -1)", "segment end one token left", "edit.end_left", False, "{"),
        _b("right_curly_bracket", "nudge('end', 1)", "segment end one token right", "edit.end_right", False, "}"),
        _b("u,ctrl+z", "undo", "undo", "edit.undo", True),
        _b("ctrl+r,ctrl+y", "redo", "redo", "edit.redo"),
        _b("F", "flag", "flag with a note", "instruction.flag"),
        _b("S", "skip", "skip", "instruction.skip"),
        _b("n,pagedown", "next", "next", "queue.next", True),
        _b("p,pageup", "previous", "previous instruction", "queue.previous"),
        _b("N", "next_unfinished", "next unfinished instruction", "queue.next_unfinished"),
        _b("g", "jump", "jump to an instruction by id", "queue.jump"),
        _b("slash", "filter", "filter the queue", "queue.filter", False, "/"),
        _b("o", "toggle_order", "order: corpus / uncertainty", "queue.order"),
        _b("G", "pick_goal", "pick the goal room on the map", "map.goal"),
        _b("c", "compact", "compact the journal into the Parquet tables", "workspace.compact"),
        _b("question_mark", "help", "help", "app.help", True, "?"),
        _b("q", "quit", "quit", "app.quit", True),
    ]

    def __init__(
        self,
        workspace: Workspace,
        *,
        model_loader: ModelLoader | None = None,
        order: str | None = None,
        k: int = 5,
        only: list[str] | None = None,
        monotonic: Callable[[], float] = time.monotonic,
        today: Callable[[], date] = date.today,
    ) -> None:
        super().__init__()
        if order is not None and order not in ORDERS:
            raise WayframeError(f"--order {order!r}: one of {', '.join(ORDERS)}")
        self.ws = workspace
        self.model_loader = model_loader
        self.k = k
        # the command line wins; otherwise resume the order this annotator last used
        self.order = order or (workspace.view.order if workspace.view.order in ORDERS else "corpus")
        self._monotonic = monotonic
        self._today = today
        self.suggester: Suggester | None = None
        self.model_name = "loading model…" if model_loader else "no model"
        self.by_id = {i.id: i for i in workspace.instructions}
        unknown = [i for i in only or () if i not in self.by_id]
        if unknown:
            raise WayframeError(f"queue: instruction {unknown[0]!r} is not in the workspace")
        self.only = list(dict.fromkeys(only)) if only is not None else None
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
        self._confirm: int | None = None
        self.compacted_on_exit = False
        self.pending: set[str] = set()

    # -- layout ----------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        yield QuietStatic("", id="titlebar")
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
        self.queue.border_title = "Queue"
        self.instruction_view.border_title = "Instruction"
        self.map_view.border_title = "Map"
        self.suggestions_view.border_title = "Suggestions"
        self.queue.set_rows(self._rows())
        allowed = set(self.only) if self.only is not None else self.by_id
        start = self.ws.view.position if self.ws.view.position in allowed else None
        ordered = self._ordered()
        first = start or self._first_unfinished() or (ordered[0].id if ordered else None)
        if first is not None:
            self.load(first)
        self.instruction_view.focus()
        if self.model_loader is not None:
            self.load_model()
        self._refresh_progress()

    # -- queue -----------------------------------------------------------------------------------
    def status_of(self, iid: str) -> str:
        status = self.ws.status(iid)
        if status == "to do" and self.suggester is not None and self.suggester.cached(iid):
            return "suggested"
        return status

    def _ordered(self) -> list[Any]:
        """The queue: every instruction (or only those of `--queue`, in its order), by corpus order
        or by uncertainty (unfinished first, smallest margin first)."""
        items = [self.by_id[i] for i in self.only] if self.only is not None else list(self.ws.instructions)
        if self.order == "uncertainty" and self.margins:
            pos = {inst.id: n for n, inst in enumerate(items)}

            def key(inst: Any) -> tuple[int, float, int]:
                done = self.ws.status(inst.id) in FINISHED
                return (int(done), self.margins.get(inst.id, float("inf")), pos[inst.id])

            items.sort(key=key)
        return items

    def _rows(self) -> list[Row]:
        return [Row(i.id, i.text, self.status_of(i.id)) for i in self._ordered()]

    def _visible_ids(self) -> list[str]:
        return [r.id for r in self.queue.visible()]

    def _first_unfinished(self, after: str | None = None) -> str | None:
        ids = self._visible_ids() or [i.id for i in self._ordered()]
        if after in ids:
            k = ids.index(after)
            ids = ids[k + 1 :] + ids[: k + 1]
        return next((i for i in ids if self.ws.status(i) not in FINISHED and i != after), None)

    def _refresh_progress(self) -> None:
        ids = self.only if self.only is not None else None
        total = len(ids) if ids is not None else len(self.ws.instructions)
        done = self.ws.done_count(ids)
        mean = self.ws.mean_seconds()
        t = Text(no_wrap=True, overflow="ellipsis")  # three lines in a narrow panel: never wrap
        t.append(f"{done} / {total} done\n", Style(bold=True, color="#00d787"))
        t.append(f"today {self.ws.done_on(self._today())} · {'–' if mean is None else f'{mean:.1f}'} s/instr\n")
        t.append(f"order: {self.order}", Style(color="#87afd7"))  # the filter shows in its own input below
        self.queue.set_progress(t)
        self._refresh_title()

    def _refresh_title(self) -> None:
        t = Text(no_wrap=True, overflow="ellipsis")
        t.append(" wayframe annotate ", Style(bold=True, reverse=True))
        t.append(f" {self.ws.folder.name} · {self.ws.annotator} · model: {self.model_name} · ")
        t.append(self.saved, Style(color="#00d787" if self.saved.startswith("saved") else "#ffaf00", bold=True))
        t.append("   ? help · ctrl+p commands", Style(dim=True))
        self.query_one("#titlebar", QuietStatic).show(t)

    def _update_row(self, iid: str) -> None:
        inst = self.by_id[iid]
        self.queue.set_row(Row(iid, inst.text, self.status_of(iid)))

    # -- opening an instruction -----------------------------------------------------------------
    def load(self, iid: str) -> None:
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
        self._preapplied: int | None = None
        self.loaded_at = self._monotonic()
        self.message = note
        self._confirm = None
        self.ws.open_instruction(iid)
        graph = self.ws.dataset.maps[inst.map_id]
        self.map_view.graph = graph
        self.map_view.start = inst.start
        self.map_view.highlight = None
        self.suggestions_view.graph = graph
        self.queue.set_current(iid)
        # show what the model already said (perhaps with the weights before the last learn step)
        latest = self.suggester.latest(iid) if self.suggester else None
        self.suggestions = latest[1] if latest else ()
        self.suggestions_for = iid if latest else None
        if latest:
            self._maybe_preapply(iid, self.editor.generation)
        self._refresh_all()
        self.request_suggestions_for(iid)

    def request_suggestions_for(self, iid: str) -> None:
        """Fresh suggestions for `iid` unless the current weights already made them."""
        if self.suggester is None or self.editor is None:
            return
        if self.suggester.cached(iid) is not None:
            self._prefetch_after(iid)
            return
        if not self.suggestions:
            self.suggestions_view.status = "thinking…"
            self.suggestions_view.refresh_view()
        self.suggest(iid, self.editor.generation)

    @work(thread=True, exclusive=True, group="suggest")
    def suggest(self, iid: str, generation: int) -> None:
        """Ask the model for the k best analyses of `iid`; the result is tagged (iid, generation)."""
        assert self.suggester is not None
        try:
            result = self.suggester.suggest(self.by_id[iid])
        except Exception as err:  # a model bug must not take the annotator's session down
            self.call_from_thread(self._model_failed, f"suggestion failed: {err}")
            return
        if not get_current_worker().is_cancelled:
            self.call_from_thread(self._suggestions_ready, iid, generation, result)

    @work(thread=True, exclusive=True, group="prefetch")
    def prefetch(self, ids: list[str]) -> None:
        """Suggestions for the next instructions in the queue, so moving on shows them at once."""
        worker = get_current_worker()
        for iid in ids:
            if worker.is_cancelled or self.suggester is None:
                return
            if self.suggester.cached(iid) is None:
                try:
                    self.suggester.suggest(self.by_id[iid])
                except Exception:
                    return
                self.call_from_thread(self._update_row, iid)

    def _prefetch_after(self, iid: str, count: int = 3) -> None:
        ids = self._visible_ids()
        if iid in ids and self.suggester is not None:
            k = ids.index(iid)
            self.prefetch([i for i in ids[k + 1 : k + 1 + count] if self.suggester.cached(i) is None])

    def _model_failed(self, text: str) -> None:
        self.suggestions_view.status = text
        self.suggestions_view.refresh_view()

    def _suggestions_ready(self, iid: str, generation: int, suggestions: tuple[Suggestion, ...]) -> None:
        self._update_row(iid)
        if self.current is None or self.current.id != iid or self.editor is None:
            return  # the annotator moved on: keep it in the cache only
        self.suggestions = suggestions
        self.suggestions_for = iid
        self._maybe_preapply(iid, generation)
        self._refresh_all()
        self._prefetch_after(iid)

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
            ed.apply(best, suggested=True)
        self._preapplied = ed.generation
        self.applied = 1
        if untouched:  # the wait for a first answer (a cold model compiles) is not annotation time
            self.loaded_at = self._monotonic()

    # -- model ------------------------------------------------------------------------------------
    @work(thread=True, group="model")
    def load_model(self) -> None:
        assert self.model_loader is not None
        try:
            model, name = self.model_loader(lambda text: self.call_from_thread(self._model_status, text))
        except Exception as err:  # shown in the UI; annotation works without a model
            self.call_from_thread(self._model_ready, None, f"unavailable ({err})")
            return
        self.call_from_thread(self._model_ready, model, name)

    def _model_status(self, text: str) -> None:
        self.model_name = "training…"
        self.suggestions_view.status = text
        self.suggestions_view.refresh_view()
        self._refresh_title()

    def _model_ready(self, model: Any, name: str) -> None:
        self.model_name = name
        if self.editor is not None and self.editor.generation == 0:
            # nothing done yet on the open instruction: its seconds count from now, not from
            # startup (loading, or on a first run training, the model is not annotation time)
            self.loaded_at = self._monotonic()
        if model is not None:
            self.suggester = Suggester(model, self.ws.simulator, k=self.k, name=name)
            self.suggestions_view.status = ""
            if self.current is not None:
                self.request_suggestions_for(self.current.id)
            if self.order == "uncertainty":
                self.rank_by_uncertainty()
        else:
            self.suggestions_view.status = f"model {name}: annotate by hand"
            self.suggestions_view.refresh_view()
        self._refresh_title()

    @work(thread=True, group="learn")
    def learn_from(self, iid: str, segments: tuple[Any, ...]) -> None:
        """One online perceptron step from an accepted annotation (never blocks typing)."""
        if self.suggester is None:
            return
        try:
            changed = self.suggester.learn(self.by_id[iid], segments)
        except Exception as err:
            self.call_from_thread(self._model_failed, f"learning failed: {err}")
            return
        self.call_from_thread(self._learned, changed)

    RERANK_EVERY = 25
    """In uncertainty order, margins are recomputed with the learned weights this often."""

    def _learned(self, changed: bool) -> None:
        if self.suggester is None:
            return
        self.suggestions_view.status = (
            f"learned from {self.suggester.learned} accepted · model v{self.suggester.version}"
        )
        self.suggestions_view.refresh_view()
        if self.order == "uncertainty" and self.suggester.learned % self.RERANK_EVERY == 0:
            self.rank_by_uncertainty(fresh=True)

    @work(thread=True, exclusive=True, group="order")
    def rank_by_uncertainty(self, fresh: bool = False) -> None:
        """Margins of every unfinished instruction (smallest first in the queue), computed here and
        handed to the UI thread at the end; `fresh` recomputes those already known."""
        if self.suggester is None:
            return
        worker = get_current_worker()
        known = {} if fresh else dict(self.margins)
        todo = [i for i in self._ordered() if self.ws.status(i.id) not in FINISHED and i.id not in known]
        margins: dict[str, float] = {}
        for n, inst in enumerate(todo, 1):
            if worker.is_cancelled:
                return
            try:
                margins[inst.id] = self.suggester.margin(inst)
            except Exception:
                margins[inst.id] = float("inf")
            if n % 25 == 0:
                self.call_from_thread(self._ranking_progress, n, len(todo))
        if not worker.is_cancelled:
            self.call_from_thread(self._ranked, {**known, **margins})

    def _ranked(self, margins: dict[str, float]) -> None:
        self.margins = margins
        self._apply_order()

    def _ranking_progress(self, n: int, total: int) -> None:
        self.queue.set_progress(f"ranking by uncertainty {n} / {total}…")

    def _apply_order(self) -> None:
        self.queue.set_rows(self._rows())
        if self.current is not None:
            self.queue.set_current(self.current.id)
        self._refresh_progress()

    # -- drawing ----------------------------------------------------------------------------------
    def _refresh_all(self) -> None:
        self._refresh_instruction()
        self._refresh_map()
        self._refresh_suggestions()
        self._refresh_progress()

    def _refresh_instruction(self) -> None:
        view = self.instruction_view
        inst = self.current
        view.editor = self.editor
        if inst is not None:
            view.raw = inst.text
            view.offsets = inst.tokens
            goal = self.ws.goal_of(inst)
            graph = self.ws.dataset.maps[inst.map_id]
            goal_text = "no goal (G picks one)" if goal is None else f"goal {graph.nodes[goal].get('label') or goal}"
            view.info = f"{inst.id} · giver {inst.giver} · route {inst.route} · start {inst.start} · {goal_text} · {self.status_of(inst.id)}"
            view.border_title = f"Instruction {inst.id}"
            view.border_subtitle = "suggested: enter accepts" if self.editor and self.editor.suggested else ""
        view.message = self.message
        view.refresh_view()

    def _refresh_map(self) -> None:
        if self.current is None or self.editor is None:
            return
        inst = self.current
        graph = self.ws.dataset.maps[inst.map_id]
        unframed = sum(1 for s in self.editor.spans if s.frame is None)
        goal = self.ws.goal_of(inst)
        mv = self.map_view
        mv.goal = goal
        mv.verdict = verdict(
            graph, self.ws.simulator(inst.map_id), inst.start, self.editor.frames_so_far(), goal, unframed=unframed
        )
        mv.refresh_view()

    def _refresh_suggestions(self) -> None:
        sv = self.suggestions_view
        sv.suggestions = self.suggestions
        sv.goal = self.ws.goal_of(self.current) if self.current is not None else None
        sv.applied = self.applied if self.editor is not None and self.editor.suggested else None
        if self.suggester is None:
            if self.model_loader is None:
                sv.status = "no model: annotate by hand"
            elif not sv.status:
                sv.status = "loading model…"
        elif sv.status == "thinking…" and self.suggestions:
            sv.status = ""
        sv.refresh_view()

    # -- editing ----------------------------------------------------------------------------------
    def _edit(self, change: Callable[[Editor], None]) -> None:
        ed = self.editor
        if ed is None:
            return
        before, cursor = ed.generation, ed.cursor
        try:
            change(ed)
        except EditRefused as err:
            self.message = str(err)
            self.bell()
            self._refresh_instruction()
            return
        self.message = ""
        if ed.generation != before:
            self._save_draft()
            self._refresh_all()
            self._update_row(self.current.id)
        else:
            if ed.cursor != cursor:  # a cursor move is not an edit, but a reopened session resumes there
                self.ws.open_instruction(self.current.id, cursor=ed.cursor)
            self._refresh_instruction()

    def _save_draft(self) -> None:
        ed, inst = self.editor, self.current
        assert ed is not None and inst is not None
        spans = tuple((s.start, s.end, None if s.frame is None else str(s.frame)) for s in ed.spans)
        self.saved = "saving…"
        self.ws.save_draft(inst.id, spans, ed.cursor, ed.suggested)  # fsynced when it returns
        self.saved = f"saved ✓ #{self.ws.journal.entries[-1].seq}"
        self._confirm = None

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
        ed = self.editor
        before = None if ed is None else ed.generation
        self._edit(lambda e: e.make_segment())
        if ed is not None and ed.generation != before:  # a refused make keeps its message, no dialog
            self.action_set_frame()

    def action_set_frame(self) -> None:
        ed = self.editor
        if ed is None:
            return
        i = ed.span_index_at(ed.cursor)
        if i is None and ed.anchor is None:
            self.message = "set frame: the cursor is not on a segment (select tokens and press m)"
            self.bell()
            self._refresh_instruction()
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
        self.push_screen(FrameScreen("", title), done)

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

    def action_nudge(self, edge: str, delta: int) -> None:
        self._edit(lambda ed: ed.nudge(edge, delta))  # type: ignore[arg-type]

    def action_undo(self) -> None:
        self._edit(lambda ed: ed.undo())

    def action_redo(self) -> None:
        self._edit(lambda ed: ed.redo())

    def action_alternative(self, rank: int) -> None:
        if rank > len(self.suggestions):
            self.message = f"suggestion {rank}: the model offered {len(self.suggestions)}"
            self.bell()
            self._refresh_instruction()
            return
        s = self.suggestions[rank - 1]
        self._edit(lambda ed: ed.apply(tuple(Span(x.start, x.end, x.frame) for x in s.segments), suggested=True))
        self.applied = rank
        self._refresh_suggestions()

    # -- deciding ----------------------------------------------------------------------------------
    def action_accept(self) -> None:
        """Save the annotation as it stands as done, learn from it, open the next unfinished."""
        ed, inst = self.editor, self.current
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
        if v is not None and v.kind in ("impossible", "elsewhere") and self._confirm != ed.generation:
            self._confirm = ed.generation
            self._refuse(f"the route does not reach the goal ({v.text}): enter again accepts anyway, F flags")
            return
        self._finish("done", segments, "suggestion" if ed.suggested else "edited")
        self.call_after_refresh(self.learn_from, inst.id, segments)  # paint the next one first
        self._go(self._first_unfinished(after=inst.id))

    def _refuse(self, text: str) -> None:
        self.message = text
        self.bell()
        self._refresh_instruction()

    def _finish(self, status: str, segments: tuple[Any, ...], source: str, note: str = "") -> None:
        inst = self.current
        assert inst is not None
        seconds = self._monotonic() - self.loaded_at
        self.ws.save_annotation(inst.id, segments, status=status, note=note, seconds=seconds, source=source)
        self.saved = f"saved ✓ #{self.ws.journal.entries[-1].seq}"
        self._update_row(inst.id)
        self._refresh_progress()

    def _framed_segments(self) -> tuple[Any, ...]:
        from wayframe.schema.segments import Segment

        ed = self.editor
        return tuple(Segment(s.start, s.end, s.frame) for s in ed.spans if s.frame is not None) if ed else ()

    def action_skip(self) -> None:
        if self.current is None:
            return
        iid = self.current.id
        self._finish("skipped", (), "edited")
        self._go(self._first_unfinished(after=iid))

    def action_flag(self) -> None:
        if self.current is None:
            return
        iid = self.current.id
        old = self.ws.record(iid)

        def done(note: str | None) -> None:
            if note is None or self.current is None or self.current.id != iid:
                return
            self._finish("flagged", self._framed_segments(), "edited", note.strip())
            self._go(self._first_unfinished(after=iid))

        self.push_screen(
            PromptScreen(f"Flag {iid}: what is wrong?", "note (e.g. cannot reach the goal)", old.note if old else ""),
            done,
        )

    # -- moving between instructions --------------------------------------------------------------
    def _go(self, iid: str | None) -> None:
        if iid is None:
            self.message = "every instruction in the queue is finished"
            self._refresh_instruction()
            return
        self.load(iid)

    def _step(self, delta: int) -> None:
        ids = self._visible_ids()
        if not ids or self.current is None:
            return
        k = ids.index(self.current.id) if self.current.id in ids else -1
        self.load(ids[(k + delta) % len(ids)])

    def action_next(self) -> None:
        self._step(1)

    def action_previous(self) -> None:
        self._step(-1)

    def action_next_unfinished(self) -> None:
        self._go(self._first_unfinished(after=self.current.id if self.current else None))

    def action_jump(self) -> None:
        def done(value: str | None) -> None:
            if not value:
                return
            iid = value.strip()
            if iid not in self.by_id:
                self.message = f"jump: no instruction with id {iid!r}"
                self.bell()
                self._refresh_instruction()
                return
            self.load(iid)

        self.push_screen(PromptScreen("Jump to instruction id", "id"), done)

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
        self.order = ORDERS[(ORDERS.index(self.order) + 1) % len(ORDERS)]
        self.ws.set_order(self.order)
        if self.order == "uncertainty":
            if self.suggester is None:
                self.message = "uncertainty order needs the model; it applies once the model is loaded"
            else:
                self.rank_by_uncertainty()
        self._apply_order()
        self._refresh_instruction()

    def action_pick_goal(self) -> None:
        inst = self.current
        if inst is None:
            return
        if inst.goal is not None:
            self._refuse(
                f"{inst.id} already has its goal ({inst.goal}); only instructions without one get a goal picked"
            )
            return
        graph = self.ws.dataset.maps[inst.map_id]
        rooms = sorted(
            ((n, str(a.get("label") or n)) for n, a in graph.nodes(data=True) if a.get("kind") == "room"),
            key=lambda r: (r[1], r[0]),
        )

        def done(node: str | None) -> None:
            self.map_view.highlight = None
            if node is not None and self.current is not None and self.current.id == inst.id:
                self.ws.pick_goal(inst.id, node)
                self.saved = f"saved ✓ #{self.ws.journal.entries[-1].seq}"
            self._refresh_all()

        self.push_screen(GoalScreen(rooms), done)

    @on(GoalScreen.Previewed)
    def _preview_goal(self, event: GoalScreen.Previewed) -> None:
        self.map_view.highlight = event.node
        self._refresh_map()

    def action_compact(self) -> None:
        try:
            result = self.ws.compact()
        except WayframeError as err:
            self._refuse(f"compaction failed: {err}")
            return
        self.message = f"compacted: {result.rows} annotation rows ({result.from_journals} from journals) written"
        self._refresh_instruction()

    def action_help(self) -> None:
        self.push_screen(HelpScreen(self.key_help()))

    def key_help(self) -> list[tuple[str, str]]:
        """(keys, what they do) for every binding, for the help screen."""
        out = []
        for b in self.BINDINGS:
            assert isinstance(b, Binding)
            keys = b.key_display or " ".join(self.get_key_display(Binding(k.strip(), "")) for k in b.key.split(","))
            out.append((keys, HELP_TEXT.get(b.id or "", b.description)))
        out.append(("ctrl+p", "command palette"))
        return out

    async def action_quit(self) -> None:
        try:
            self.ws.compact()
            self.compacted_on_exit = True
        except WayframeError as err:  # the journal is safe; say so and leave anyway
            self.notify(f"compaction failed, the journal keeps everything: {err}", severity="error")
        self.exit()

    # -- command palette --------------------------------------------------------------------------
    def get_system_commands(self, screen: Screen) -> Iterable[SystemCommand]:
        yield from super().get_system_commands(screen)
        yield SystemCommand("Compact journal now", "Fold journals into annotations.parquet", self.action_compact)
        yield SystemCommand("Toggle queue order", "Corpus order / smallest margin first", self.action_toggle_order)
        yield SystemCommand(
            "Next unfinished instruction", "Skip to the next instruction not done", self.action_next_unfinished
        )
        yield SystemCommand("Jump to instruction", "Open an instruction by id", self.action_jump)
        yield SystemCommand("Pick goal room", "Choose the goal of an instruction without one", self.action_pick_goal)
        yield SystemCommand("Flag instruction", "Flag the instruction with a note", self.action_flag)
        yield SystemCommand("Skip instruction", "Mark as skipped and move on", self.action_skip)
        yield SystemCommand("Annotation help", "Keys and frame guidelines", self.action_help)
