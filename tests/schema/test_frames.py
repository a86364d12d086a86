import pytest
from hypothesis import given
from hypothesis import strategies as st

from wayframe.schema.errors import BIOError, FrameError
from wayframe.schema.frames import PAPER_FRAMES, VALID_FRAMES, Frame, complete, is_valid
from wayframe.schema.pose import Pose
from wayframe.schema.segments import TAGS, Segment, bio_to_segments, segments_to_bio


def test_eighteen_valid_frames_and_fifteen_seen_in_paper() -> None:
    assert len(VALID_FRAMES) == 18
    assert len(PAPER_FRAMES) == 15
    assert {str(f) for f in VALID_FRAMES} - {str(f) for f in PAPER_FRAMES} == {"GHL3", "GHR3", "GHSZ"}
    assert all(f.index == i for i, f in enumerate(VALID_FRAMES))


def test_validity_rules_by_enumeration() -> None:
    count = 0
    for a in "GE":
        for e in "HD":
            for s in "LRS":
                for o in "123Z":
                    expected = ((a == "G") == (e == "H")) and (s != "S" or o == "Z")
                    assert is_valid(a, e, s, o) is expected
                    count += expected
    assert count == 18


@pytest.mark.parametrize("bad", ["EHL2", "GDL1", "EDS1", "XDL2", "EDL4", "EDL", "EDL22", ""])
def test_invalid_frames_refused(bad: str) -> None:
    with pytest.raises(FrameError):
        Frame.parse(bad)


def test_parse_format_round_trip_and_case() -> None:
    assert str(Frame.parse(" edl2 ")) == "EDL2"
    assert Frame.parse("EDL2").describe() == "enter the second door on the left"
    assert [str(f) for f in complete("ed")][:2] == ["EDL1", "EDL2"]
    assert complete("eds") == (Frame.parse("EDSZ"),)


def test_bio_round_trip_and_errors() -> None:
    tags = ["O", "B-EDL2", "I-EDL2", "B-EDL2", "B-GHR1", "I-GHR1", "O"]
    segs = bio_to_segments(tags)
    assert segs == [
        Segment(1, 3, Frame.parse("EDL2")),
        Segment(3, 4, Frame.parse("EDL2")),
        Segment(4, 6, Frame.parse("GHR1")),
    ]
    assert segments_to_bio(segs, len(tags)) == tags
    with pytest.raises(BIOError, match="token 1"):
        bio_to_segments(["O", "I-EDL2"])
    with pytest.raises(BIOError, match="token 2"):
        bio_to_segments(["B-EDL2", "I-EDL2", "I-EDL1"])
    with pytest.raises(BIOError):
        bio_to_segments(["B-EDS1"])


@given(st.lists(st.sampled_from(TAGS), max_size=30))
def test_bio_segments_round_trip_on_well_formed_sequences(raw: list[str]) -> None:
    # repair into well-formed IOB2 by turning an orphan I-X into B-X, then round-trip
    tags: list[str] = []
    for t in raw:
        if t.startswith("I-") and (not tags or tags[-1][2:] != t[2:] or tags[-1] == "O"):
            t = "B-" + t[2:]
        tags.append(t)
    assert segments_to_bio(bio_to_segments(tags), len(tags)) == tags


def test_pose_parse_and_normalise() -> None:
    assert Pose.parse("J3@450") == Pose("J3", 90)
    assert str(Pose("J3", -90)) == "J3@270"
    assert Pose("a", 359.9999999).heading == 0.0
