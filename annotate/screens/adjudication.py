"""The adjudication screen: for the queue's instruction, every annotator's version side by side
(one row each: their segments with frames, the tokens where the versions differ highlighted, and
the map verdict of each), and the adjudicator's keys: 1..9 take that row's version, `e` edits the
current row's version in the annotation screen, `R` rejects the instruction with a reason, n / p
walk the queue. What the keys decide is written by `annotate.review.Review` to the journal.
"""

from __future__ import annotations

from typing import Any

from rich.style import Style
from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.containers import VerticalScroll
from textual.screen import Screen
from textual.widgets import Footer, Input, Static

from wayframe.annotate.keys import ADJUDICATION_BINDINGS
from wayframe.annotate.review import Review, Version
from wayframe.annotate.theme import Palette, palette
from wayframe.annotate.widgets.map_view import VERDICT_MARK, verdict_style


def version_text(review: Review, iid: str, version: Version, differing: frozenset[int], colours: Palette) -> Text:
    """One version's tokens: segments in their frame colour with the frame after the segment, a
    `|` where a segment starts, the tokens that differ between versions highlighted."""
    inst = review.by_id[iid]
    frame_at = {}
    starts, ends = {}, {}
    for seg in version.segments:
        starts[seg.start] = seg
        ends[seg.end - 1] = seg
        for i in range(seg.start, seg.end):
            frame_at[i] = seg.frame
    differs = Style(color=colours["review-differs"], bgcolor=colours["review-differs-background"], underline=True)
    text = Text()
    for i, tok in enumerate(inst.tokens):
        if i:
            text.append(" ")
        if i in starts:
            text.append("|", colours.frame(starts[i].frame, bold=True))
        style = colours.frame(frame_at[i]) if i in frame_at else colours.style("token-plain")
        if i in differing:
            style = style + differs
        text.append(tok.text, style)
        if i in ends:
            text.append(f"[{ends[i].frame}]", colours.frame(ends[i].frame, bold=True))
    return text


class AdjudicationScreen(Screen[str | None]):
    """Each annotator's version of the queue's instructions side by side; dismissed with the id
    of an instruction to edit in the annotation screen, or None."""

    BINDINGS = ADJUDICATION_BINDINGS
    CSS_PATH = "../review.tcss"

    def __init__(self, review: Review, start: str | None = None) -> None:
        super().__init__()
        self.review = review
        self.index = review.ids.index(start) if start in review.ids else 0
        self.row = 0
        self.versions: list[Version] = []
        self.message = ""

    def compose(self) -> ComposeResult:
        yield Static("", id="adj-title")
        yield Static("", id="adj-text")
        yield VerticalScroll(id="adj-rows")
        yield Static("", id="adj-decision")
        yield Input(placeholder="why is this instruction rejected? (enter records it, escape cancels)", id="adj-reason")
        yield Footer()

    @property
    def current(self) -> str | None:
        return self.review.ids[self.index] if self.review.ids else None

    def on_mount(self) -> None:
        self.query_one("#adj-text").border_title = "Instruction"
        self.query_one("#adj-rows").border_title = "Versions (1-9 take, e edit, R reject)"
        self.show()

    # -- drawing ---------------------------------------------------------------------------------
    def show(self) -> None:
        """Redraw the current instruction: title, text, one row per version, the decision."""
        colours = palette(self.app.theme_variables)
        rows = self.query_one("#adj-rows", VerticalScroll)
        rows.remove_children()
        iid = self.current
        if iid is None:
            self.query_one("#adj-title", Static).update(
                " Adjudication · the queue is empty (run `wayframe dataset adjudicate`)"
            )
            self.query_one("#adj-text", Static).update("")
            self.query_one("#adj-decision", Static).update("")
            return
        inst = self.review.by_id[iid]
        self.versions = self.review.versions(iid)
        self.row = min(self.row, max(0, len(self.versions) - 1))
        reason = self.review.reasons.get(iid, "")
        title = f" Adjudication · {iid} · {self.index + 1} of {len(self.review.ids)}" + (
            f" · {reason}" if reason else ""
        )
        self.query_one("#adj-title", Static).update(title)
        goal = self.review.ws.goal_of(inst)
        info = Text(inst.text + "\n", colours.style("instruction-raw"))
        info.append(
            f"start {inst.start} · goal {goal or 'not picked yet'} · {len(inst.tokens)} tokens",
            colours.style("instruction-info"),
        )
        self.query_one("#adj-text", Static).update(info)
        differing = self.review.differing(iid, self.versions)
        widgets = []
        for k, v in enumerate(self.versions):
            line = Text()
            mark = "▶" if k == self.row else " "
            line.append(f"{mark}{k + 1} ", Style(bold=True))
            who = v.annotator + (" (imported)" if v.imported else "") + ("" if v.status == "done" else f" [{v.status}]")
            line.append(f"{who}\n", colours.style("review-imported" if v.imported else "review-annotator", bold=True))
            line.append("   ")
            line.append_text(version_text(self.review, iid, v, differing, colours))
            line.append("\n   ")
            line.append(VERDICT_MARK[v.verdict.kind] + v.verdict.text, verdict_style(v.verdict.kind, colours))
            style = Style(bgcolor=colours["review-current-background"]) if k == self.row else Style()
            line.stylize(style)
            widgets.append(Static(line, classes="adj-row"))
        if not widgets:
            widgets.append(Static("no annotator has a version of this instruction yet", classes="adj-row"))
        rows.mount_all(widgets)
        decision = self.review.decision(iid)
        text = Text()
        if decision is not None:
            text.append(f"decided: {decision.text}", colours.style("review-decision", bold=True))
        else:
            text.append(
                f"not decided yet · {len(differing)} token(s) differ between the versions",
                colours.style("instruction-info"),
            )
        if self.message:
            text.append("\n" + self.message, colours.style("instruction-message", bold=True))
        self.query_one("#adj-decision", Static).update(text)

    # -- keys ------------------------------------------------------------------------------------
    def action_take(self, k: int) -> None:
        iid = self.current
        if iid is None or not 1 <= k <= len(self.versions):
            self.message = f"there is no version {k} here ({len(self.versions)} version(s))"
            self.show()
            return
        v = self.versions[k - 1]
        self.review.take(iid, v)
        self.message = f"took {v.annotator}'s version of {iid}"
        self.row = k - 1
        self.show()

    def action_row(self, delta: int) -> None:
        if self.versions:
            self.row = (self.row + delta) % len(self.versions)
            self.show()

    def action_edit(self) -> None:
        iid = self.current
        if iid is None:
            return
        if self.versions:
            self.review.edit_draft(iid, self.versions[self.row])
        self.dismiss(iid)

    def action_reject(self) -> None:
        if self.current is None:
            return
        box = self.query_one("#adj-reason", Input)
        box.value = ""
        box.add_class("asking")
        box.focus()

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        iid, reason = self.current, event.value.strip()
        box = self.query_one("#adj-reason", Input)
        if iid is None:
            return
        if not reason:
            self.message = "a reject needs a reason (escape cancels)"
            self.show()
            return
        self.review.reject(iid, reason)
        box.remove_class("asking")
        self.set_focus(None)
        self.message = f"rejected {iid}: {reason}"
        self.show()

    def on_key(self, event: events.Key) -> None:
        box = self.query_one("#adj-reason", Input)
        if event.key == "escape" and box.has_class("asking"):
            event.stop()
            event.prevent_default()
            box.remove_class("asking")
            self.set_focus(None)

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        """While the reason is typed, letters go to it, not to the keys of the screen."""
        return not (self.is_mounted and self.query_one("#adj-reason", Input).has_class("asking"))

    def action_step(self, delta: int) -> None:
        if self.review.ids:
            self.index = (self.index + delta) % len(self.review.ids)
            self.row = 0
            self.message = ""
            self.review.reload()
            self.show()

    def action_close(self) -> None:
        self.dismiss(None)


def open_adjudication(app: Any, review: Review, start: str | None = None) -> None:
    """Push the adjudication screen over the annotation screen; `e` comes back to the annotation
    screen with the chosen version as the draft of that instruction."""

    def back(iid: str | None) -> None:
        if iid is not None:
            app.annotation_screen.load(iid)

    app.push_screen(AdjudicationScreen(review, start), back)
