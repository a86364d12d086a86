"""`wayframe annotate`: the keyboard-only annotation app (Textual).

The app holds what outlives one screen: the annotator's `Session` on the workspace, the theme, the
model (loaded in a thread once the first instruction is open, then handed down to the annotation
screen), the command palette's commands, and quitting (which compacts the journal). It routes the
modal screens' messages to the annotation screen, where the work is (`screens.annotation`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from datetime import date
from typing import Any

from textual import events, work
from textual.app import App, SystemCommand
from textual.screen import Screen

from wayframe.annotate.online_model import Learned, OnlineModelStore, can_keep
from wayframe.annotate.review_commands import review_commands
from wayframe.annotate.screens.annotation import AnnotationScreen
from wayframe.annotate.session import Session
from wayframe.annotate.suggest import Suggester
from wayframe.annotate.theme import COLOURS, WAYFRAME_THEME
from wayframe.corpus.annotation.workspace import Workspace
from wayframe.schema.errors import WayframeError

ModelLoader = Callable[[Callable[[str], None]], tuple[Any, str]]
"""`loader(say) -> (model, name)`, run in a thread; `say(text)` shows progress (e.g. training)."""


class AnnotateApp(App[None]):
    """Segment instructions into action frames against the map, with live model suggestions."""

    CSS_PATH = "app.tcss"
    KEEP_EVERY = 10
    """The workspace model is written after this many accepted annotations (and on quit, and after a
    retrain): writing it costs ~150 ms of CPU, which after every accept slowed the next paint on a
    loaded machine. A kill loses at most that many online steps, never an annotation (the journal
    has them all; a retrain learns from them)."""
    TITLE = "Wayframe annotate"
    ENABLE_COMMAND_PALETTE = True

    def __init__(
        self,
        workspace: Workspace,
        *,
        model_loader: ModelLoader | None = None,
        order: str | None = None,
        k: int = 5,
        only: list[str] | None = None,
        review: Any = None,
        monotonic: Callable[[], float] = time.monotonic,
        today: Callable[[], date] = date.today,
        resume_model: bool = True,
    ) -> None:
        """`resume_model`: start from the workspace's own model (`online_model`) when it has one
        (False when the annotator named a model to start from)."""
        super().__init__()
        self.session = Session(workspace, order=order, only=only, monotonic=monotonic, today=today)
        self.ws = workspace
        self.model_loader = model_loader
        self.k = k
        self.compacted_on_exit = False
        self.unsaved = 0  # edits the journal could not take by the time the app quit (see `action_quit`)
        self.store = OnlineModelStore(workspace.folder)
        self.resume_model = resume_model
        self.base = ""  # the model the workspace model started from
        self._kept: tuple[int, int] | None = None  # (model version, learned) last written
        self.review = review  # an `annotate.review.Review`: open the adjudication screen first
        self.last_export: Any = None  # the result of the palette's export, when it has run
        self.register_theme(WAYFRAME_THEME)
        self.theme = WAYFRAME_THEME.name

    def get_theme_variable_defaults(self) -> dict[str, str]:
        """The annotation colours, for a theme that does not set them (see `annotate.theme`)."""
        return dict(COLOURS)

    def on_mount(self) -> None:
        if self.review is not None:  # `--queue adjudication`: the versions side by side, over the annotation screen
            from wayframe.annotate.screens.adjudication import open_adjudication

            open_adjudication(self, self.review)

    def get_default_screen(self) -> AnnotationScreen:
        return AnnotationScreen(self.session, model_expected=self.model_loader is not None)

    @property
    def annotation_screen(self) -> AnnotationScreen:
        """The annotation screen, under whichever dialog is open."""
        screen = self.screen_stack[0]
        assert isinstance(screen, AnnotationScreen)
        return screen

    # -- the model --------------------------------------------------------------------------------
    def on_annotation_screen_ready(self) -> None:
        if self.model_loader is not None:
            self.load_model()

    @work(thread=True, group="model")
    def load_model(self) -> None:
        """The workspace's own model when it has one, else the loader's (the bundled model)."""
        assert self.model_loader is not None
        if self.resume_model and self.store.exists():
            try:
                model, learned = self.store.load()
                self.call_from_thread(self._model_ready, model, f"workspace model, from {learned.base}", learned)
                return
            except WayframeError as err:  # a damaged file: start again from the bundled model
                self.call_from_thread(self.notify, f"workspace model not loaded: {err}", severity="warning")
        try:
            model, name = self.model_loader(lambda text: self.call_from_thread(self._model_status, text))
        except Exception as err:  # shown in the UI; annotation works without a model
            self.call_from_thread(self._model_ready, None, f"unavailable ({err})", None)
            return
        self.call_from_thread(self._model_ready, model, name, Learned(name))

    def _model_status(self, text: str) -> None:
        self.annotation_screen.model_status(text)

    def _model_ready(self, model: Any, name: str, learned: Learned | None = None) -> None:
        suggester = None
        if model is not None:
            learned = learned or Learned(name)
            self.base = learned.base
            suggester = Suggester(
                model,
                self.ws.simulator,
                k=self.k,
                name=name,
                learned=learned.accepted,
                retrained_on=learned.retrained_on,
            )
            self._kept = (suggester.version, suggester.learned)
        self.annotation_screen.model_ready(suggester, name)

    def keep_model(self, *, force: bool = False) -> None:
        """Write the suggestion model to the workspace once it learned `KEEP_EVERY` more accepted
        annotations (any change with `force`: on quit, after a retrain); from a thread worker."""
        suggester = self.session.suggester
        if suggester is None or not can_keep(suggester.model):
            return
        if not force and self._kept is not None and suggester.learned - self._kept[1] < self.KEEP_EVERY:
            return
        frozen, learned = suggester.frozen(self.store.freeze)
        state = (suggester.version, learned)
        if state == self._kept:
            return
        self.store.save(frozen, Learned(self.base, learned, suggester.retrained_on))
        self._kept = state

    # -- routing ------------------------------------------------------------------------------------
    async def on_event(self, event: events.Event) -> None:
        """Every key goes first, in the order typed, to a screen that takes keys itself (`take_key`):
        Textual would hand a key typed before a binding's action has run to the old focus."""
        if isinstance(event, events.Key) and not event.is_forwarded:
            take = getattr(self.screen, "take_key", None)
            if take is not None and take(event):
                return
        await super().on_event(event)

    # -- leaving ------------------------------------------------------------------------------------
    async def action_quit(self) -> None:
        """Finish learning, keep the model, compact; edits kept in memory (the journal could not be
        written) are tried once more, and if they still fail the app leaves with `unsaved` set and
        without compacting (the command then prints one line naming the journal and the count)."""
        session = self.session
        if session.unsaved():
            session.journal.retry()
            self.unsaved = session.unsaved()
            if self.unsaved:
                self.exit(return_code=2)
                return
        try:
            await self.annotation_screen.learn_now()
            self.keep_model(force=True)
        except (WayframeError, OSError) as err:
            self.notify(f"the suggestion model was not saved: {err}", severity="error")
        try:
            self.ws.compact()
            self.compacted_on_exit = True
        except (WayframeError, OSError) as err:  # the journal is safe; say so and leave anyway
            self.notify(f"compaction failed, the journal keeps everything: {err}", severity="error")
        self.exit()

    # -- command palette --------------------------------------------------------------------------
    def get_system_commands(self, screen: Screen[Any]) -> Iterable[SystemCommand]:
        yield from super().get_system_commands(screen)
        yield from review_commands(self)
        annotation = self.annotation_screen
        yield SystemCommand("Compact journal now", "Fold journals into annotations.parquet", annotation.action_compact)
        yield SystemCommand(
            "Toggle queue order", "Corpus order / smallest margin first", annotation.action_toggle_order
        )
        yield SystemCommand(
            "Next unfinished instruction", "Skip to the next instruction not done", annotation.action_next_unfinished
        )
        yield SystemCommand("Jump to instruction", "Open an instruction by id", annotation.action_jump)
        yield SystemCommand(
            "Pick goal room", "Choose the goal of an instruction without one", annotation.action_pick_goal
        )
        yield SystemCommand("Flag instruction", "Flag the instruction with a note", annotation.action_flag)
        yield SystemCommand("Skip instruction", "Mark as skipped and move on", annotation.action_skip)
        yield SystemCommand(
            "Retrain suggestion model from gold",
            "Train the suggestion model afresh on the workspace's gold, in the background; swapped in when done",
            annotation.action_retrain,
        )
        yield SystemCommand("Annotation help", "Keys and frame guidelines", annotation.action_help)
