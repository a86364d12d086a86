"""The rule-based baseline on hand-written instructions."""

from __future__ import annotations

import pytest

from wayframe.model.systems.heuristic import Heuristic
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment


def _seg(text: str) -> list[tuple[str, str]]:
    tokens = text.split()
    return [(" ".join(tokens[s.start : s.end]), str(s.frame)) for s in Heuristic().segments(tokens)]


@pytest.mark.parametrize(
    "text, expected",
    [
        ("take the second door on the left", [("take the second door on the left", "EDL2")]),
        ("turn right", [("turn right", "GHR1")]),
        ("turn left at the 3rd hallway", [("turn left at the 3rd hallway", "GHL3")]),
        (
            "go to the end of the hall and turn left , then enter the first room on your right .",
            [("go to the end of the hall and turn left", "GHLZ"), ("enter the first room on your right", "EDR1")],
        ),
        ("the door straight ahead", [("the door straight ahead", "EDSZ")]),
        ("Enter the LAST office on the Right", [("Enter the LAST office on the Right", "EDRZ")]),
        ("walk to the end of the corridor", [("walk to the end of the corridor", "GHSZ")]),
        ("head down the hall . thank you", []),
        ("head straight down the hall , take the next hall on the left", [("take the next hall on the left", "GHL1")]),
        ("ignoring the doors on both sides , turn letf", [("turn letf", "GHL1")]),
        (
            "pass two doors on the right and take the next one",
            [("pass two doors on the right and take the next one", "EDR3")],
        ),
        ("it's two classrooms down on the right", [("it's two classrooms down on the right", "EDR2")]),
        ("enter the dorr at the end of the hlal", [("enter the dorr at the end of the hlal", "EDSZ")]),
        (
            "turn right . there is a doorway on the left , that is your room",
            [("turn right", "GHR1"), ("there is a doorway on the left", "EDL1")],
        ),
        ("don't turn yet . there are lots of doors here", []),
    ],
)
def test_rules(text: str, expected: list[tuple[str, str]]) -> None:
    assert _seg(text) == expected


def test_predict_gives_one_analysis_and_round_trips() -> None:
    h = Heuristic.train([], {})
    answers = h.predict("turn left then take the 2nd door on the right".split(), Pose("X", 0), None, k=5)
    assert len(answers) == 1
    assert answers[0].segments == (Segment(0, 2, Frame.parse("GHL1")), Segment(3, 10, Frame.parse("EDR2")))
    arrays, meta = h.to_arrays()
    assert Heuristic.from_arrays(arrays, meta).segments("turn left".split()) == h.segments("turn left".split())
    with pytest.raises(ValueError):
        Heuristic.from_arrays({}, {"rules_version": 99})
