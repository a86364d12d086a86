"""The command palette's review commands (the app yields them beside its own): adjudicate (each
annotator's version side by side), annotator progress, the practice score in practice mode, and
export of the workspace as a dataset version, run in a thread worker with the result shown when
it is done (`wayframe dataset export` from inside the UI)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from textual.app import SystemCommand

from wayframe.annotate.practice import PracticeWorkspace
from wayframe.annotate.review import Review
from wayframe.annotate.screens.adjudication import open_adjudication
from wayframe.annotate.screens.practice_score import PracticeScoreScreen
from wayframe.annotate.screens.progress import ProgressScreen
from wayframe.schema.errors import WayframeError


def review_commands(app: Any) -> Iterator[SystemCommand]:
    ws = app.ws
    if isinstance(ws, PracticeWorkspace):
        yield SystemCommand(
            "Practice score", "Your practice against the gold: exact, frames, room", lambda: show_practice(app)
        )
    else:
        yield SystemCommand(
            "Adjudicate", "Each annotator's version side by side (the adjudication queue)", lambda: adjudicate(app)
        )
        yield SystemCommand(
            "Export dataset version",
            "Freeze the workspace as NAME@vN (dataset export), in the background",
            lambda: export_in_background(app),
        )
    yield SystemCommand(
        "Annotator progress", "Done, in progress, skipped, flagged, rejected per annotator", lambda: show_progress(app)
    )


def adjudicate(app: Any) -> None:
    review = Review(app.ws)
    current = app.session.current.id if app.session.current is not None else None
    if not review.ids:
        app.notify("the adjudication queue is empty (run `wayframe dataset adjudicate` first)", severity="warning")
        return
    open_adjudication(app, review, current)


def show_progress(app: Any) -> None:
    app.push_screen(ProgressScreen(app.ws.folder, app.ws.annotator, len(app.ws.instructions)))


def show_practice(app: Any) -> None:
    app.push_screen(PracticeScoreScreen(app.ws.report()))


def export_in_background(app: Any, root: Any = None) -> Any:
    """Run `dataset export` on the workspace in a thread worker; notify the result (or the error)."""
    from wayframe.corpus.annotation.release import export_version

    folder = app.ws.folder

    def run() -> None:
        try:
            r = export_version(folder, root=root)
        except WayframeError as err:
            app.call_from_thread(app.notify, f"export failed: {err}", severity="error")
            app.last_export = err
            return
        rows = r.manifest["rows"]
        text = (
            f"exported {r.spec} to {r.path}: {rows['instructions']} instructions, {rows['annotations']} "
            f"annotations ({rows['gold']} gold)"
            if r.created
            else f"no change since {r.spec}; nothing written"
        )
        app.last_export = r
        app.call_from_thread(app.notify, text, title="dataset export", timeout=10)

    app.notify(f"exporting {folder}…", title="dataset export")
    return app.run_worker(run, thread=True, group="export", exclusive=True, name="export")
