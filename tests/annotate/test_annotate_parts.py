"""The UI's Textual-free parts on their own: suggestions with margins and caching, verdicts, queue
filters, guidelines."""

from __future__ import annotations

from tests.helpers.workspace import StandInModel, tiny_map
from wayframe.annotate.guidelines import frame_rows
from wayframe.annotate.suggest import Suggester
from wayframe.annotate.widgets.map_view import verdict
from wayframe.annotate.widgets.queue import Row, matches
from wayframe.corpus.datasets.tokenizer import tokenize
from wayframe.corpus.world.floor import validate_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.frames import VALID_FRAMES, Frame
from wayframe.schema.pose import Pose


class Inst:
    def __init__(self, iid: str, text: str) -> None:
        self.id, self.text, self.tokens = iid, text, tokenize(text)
        self.map_id, self.start = "tiny", Pose("J0", 0)


def test_suggester_margins_cache_and_learning_bumps_the_version() -> None:
    graph = tiny_map()
    sim = Simulator(graph)
    model = StandInModel()
    sug = Suggester(model, lambda _: sim, k=3)
    inst = Inst("a", "enter the second door on the left")
    first = sug.suggest(inst)
    assert [s.rank for s in first] == [1, 2, 3]
    assert (
        str(first[0].segments[0].frame) == "EDL2"
        and first[0].reaches("R102")
        and not first[1].reaches("R102")
        and first[0].destination == "R102"
    )
    assert first[0].margin == first[0].score - first[1].score > 0
    assert all(s.margin == first[0].score - s.score for s in first[1:])
    assert sug.suggest(inst) is first  # cached
    assert sug.learn(inst, first[1].segments) and sug.version == 1
    assert sug.cached("a") is None  # new weights: suggestions are recomputed...
    assert sug.latest("a") == (0, first)  # ...while the previous answer can still be shown
    fresh = sug.suggest(inst)
    assert fresh is not first and sug.latest("a") == (1, fresh)
    assert model.learned == [(str(first[1].segments[0].frame),)]


def test_verdict_states() -> None:
    graph = tiny_map()
    sim = Simulator(graph)
    start = Pose("J0", 0)
    f = Frame.parse
    assert verdict(graph, sim, start, (f("EDL2"),), "R102").text == "reaches the goal, room 102"
    assert verdict(graph, sim, start, (f("EDL1"),), "R102").text == "reaches room 101 instead of room 102"
    v = verdict(graph, sim, start, (f("EDL3"),), "R102")
    assert v.kind == "impossible" and v.text.startswith("frame 1 (EDL3) is impossible here: only two doors on the left")
    v = verdict(graph, sim, start, (f("EDL1"), f("EDL1")), "R102")
    assert v.kind == "impossible" and v.text.startswith("frame 2 (EDL1)")
    assert verdict(graph, sim, start, (f("GHL1"),), None).kind == "nogoal"
    assert verdict(graph, sim, start, (), "R102", unframed=1).text.startswith("no frames yet (1 segment(s)")
    assert verdict(graph, sim, start, (f("EDL2"),), "R102").route[0] == "J0"


def test_queue_filter_words() -> None:
    row = Row("s0012", "Enter the second door", "flagged")
    assert matches(row, "flagged") and matches(row, "second flagged") and matches(row, "s001")
    assert not matches(row, "done") and not matches(row, "todo") and not matches(row, "third")
    assert matches(Row("x", "y", "to do"), "todo")


def test_guidelines_cover_every_frame() -> None:
    rows = frame_rows()
    assert [r[0] for r in rows] == [str(f) for f in VALID_FRAMES]
    assert all(meaning and example for _, meaning, example in rows)


def test_raw_text_shown_only_when_spacing_says_more_than_the_tokens() -> None:
    from wayframe.annotate.widgets.instruction_view import raw_differs

    assert raw_differs(tokenize("turn left.Then enter"))
    assert raw_differs(tokenize("walk down the hall , take"))
    assert not raw_differs(tokenize("Turn left. Then enter the right-hand door, it's 214!"))


def test_tiny_map_is_valid() -> None:
    assert validate_map(tiny_map(), "tiny") == []


def test_queue_filter_fields_and_free_text() -> None:
    from wayframe.annotate.widgets.queue import Row, matches

    row = Row("i7", "turn left at the hall", "flagged", frozenset({"EDL2", "GHR1"}), frozenset({"alice"}), True)
    assert matches(row, "status:flagged frame:EDL2 flag:yes annotator:alice")
    assert matches(row, "frame:gh left")  # a frame prefix, and a word of the text
    assert not matches(row, "status:todo")
    assert not matches(row, "frame:EDR")
    assert not matches(row, "flag:no")
    assert not matches(row, "annotator:bob")
    assert matches(Row("i8", "x", "to do"), "status:todo flag:no")
