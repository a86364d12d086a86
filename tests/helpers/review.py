"""A tiny workspace two annotators disagree on, adjudicated: the queue the review screens open."""

from __future__ import annotations

from datetime import date
from pathlib import Path

from tests.helpers.workspace import make_tiny_workspace
from wayframe.annotate.app import AnnotateApp
from wayframe.corpus.annotation.adjudicate import adjudicate_workspace
from wayframe.corpus.annotation.workspace import Workspace
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment

VERSIONS = {
    # t1 "enter the second door on the left" (goal R102): alice right, bob says the first door
    ("alice", "t1"): ((0, 7, "EDL2"),),
    ("bob", "t1"): ((0, 7, "EDL1"),),
    # t2 "walk down the hall , take the first door on the rigth" (goal R103): same frame, other extent
    ("alice", "t2"): ((5, 11, "EDR1"),),
    ("bob", "t2"): ((0, 11, "EDR1"),),
}


def segs(spans: tuple[tuple[int, int, str], ...]) -> tuple[Segment, ...]:
    return tuple(Segment(s, e, Frame.parse(f)) for s, e, f in spans)


def disputed_workspace(folder: Path) -> Path:
    ws = make_tiny_workspace(folder)
    for who in ("alice", "bob"):
        w = Workspace.open(ws, who)
        for (name, iid), spans in VERSIONS.items():
            if name == who:
                w.save_annotation(iid, segs(spans), seconds=12.0)
        w.close()
    adjudicate_workspace(ws, rule="unanimous")
    return ws


def review_app(ws: Path, annotator: str = "adjudicator", **kw) -> AnnotateApp:
    return AnnotateApp(Workspace.open(ws, annotator), monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5), **kw)
