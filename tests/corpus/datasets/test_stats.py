"""Corpus statistics: hand-checked figures on a tiny dataset, and agreement with a plain loop on the bundled one."""

from __future__ import annotations

from collections import Counter, defaultdict
from datetime import UTC, datetime

import pytest

from tests.helpers.datasets import seg
from wayframe.corpus.datasets.dataset import Annotation, Dataset, Instruction, load_dataset
from wayframe.corpus.datasets.stats import PAPER_COUNTS, corpus_stats, format_stats
from wayframe.schema.pose import Pose

T = datetime(2026, 1, 1, tzinfo=UTC)


def inst(i: str, text: str, start: str, goal: str | None, giver: str = "g1") -> Instruction:
    return Instruction.from_text(
        i, text, giver=giver, route="r", map_id="m", start=Pose.parse(start), goal=goal, area="A"
    )


@pytest.fixture()
def tiny() -> Dataset:
    instructions = (
        # tokens: Turn(0) left(1) .(2) Enter(3) the(4) second(5) door(6) .(7)
        inst("a", "Turn left. Enter the second door.", "J1@0", "R1"),
        # tokens: Go(0) down(1) .(2) Take(3) it(4)
        inst("b", "Go down. Take it", "J1@0", "R1", giver="g2"),
        inst("c", "Enter the door", "J1@0", "R2"),
        inst("d", "Enter the door", "J2@90", "R3"),
        inst("e", "no annotation here", "J2@90", None),
    )
    annotations = (
        Annotation("a", "x", (seg(0, 2, "GHL1"), seg(3, 7, "EDL2")), T, gold=True),
        Annotation("a", "y", (seg(0, 8, "EDSZ"),), T, gold=False),  # not gold: ignored
        Annotation("b", "x", (seg(0, 5, "EDSZ"),), T, gold=True),  # period inside
        Annotation("c", "x", (seg(0, 3, "EDL1"),), T, gold=True),
        Annotation("d", "x", (seg(0, 3, "EDL1"),), T, gold=True),
    )
    return Dataset(instructions, annotations, {})


def test_tiny_dataset_figures(tiny: Dataset) -> None:
    st = corpus_stats(tiny)
    assert st.instructions == 5 and st.annotated == 4
    assert st.segments == 5
    assert st.actions_per_instruction == pytest.approx(5 / 4)
    assert st.period_inside == 1  # "Go down . Take it"; "Turn left ." ends at left, its period is outside
    assert st.period_inside_share == pytest.approx(1 / 5)
    assert st.routes == 3  # (J1@0, R1), (J1@0, R2), (J2@90, R3); the goal-less instruction is no route
    assert st.start_poses == 2
    assert st.destinations_per_start == pytest.approx(1.5)
    assert st.instructions_per_route == pytest.approx(4 / 3)
    assert st.givers == 2
    # memorize: J1@0 -> R1 gets 2 of its 3, J2@90 -> R3 gets 1 of 1
    assert st.memorize == pytest.approx(3 / 4)
    rows = {r["frame"]: r for r in st.frames.to_pylist()}
    assert rows["EDL1"]["count"] == 2 and rows["EDL1"]["mean_length"] == pytest.approx(3.0)
    assert rows["EDSZ"]["count"] == 1 and rows["EDSZ"]["mean_length"] == pytest.approx(5.0)
    assert rows["EDL2"]["mean_length"] == pytest.approx(4.0)
    assert rows["GHR2"]["count"] == 0 and rows["GHR2"]["mean_length"] is None  # paper frame, absent here
    assert rows["GHR2"]["paper_count"] == PAPER_COUNTS["GHR2"]
    assert "GHSZ" not in rows  # neither present nor in the paper


def test_unseen_valid_frames_are_listed_when_present(tiny: Dataset) -> None:
    extra = tiny.with_annotation(Annotation("e", "x", (seg(0, 3, "GHSZ"),), T, gold=True))
    rows = {r["frame"]: r for r in corpus_stats(extra).frames.to_pylist()}
    assert rows["GHSZ"]["count"] == 1 and rows["GHSZ"]["paper_count"] is None


def test_format_has_table_1_columns_and_the_figures(tiny: Dataset) -> None:
    text = format_stats(corpus_stats(tiny), title="tiny")
    lines = text.splitlines()
    assert lines[0] == "tiny"
    assert lines[1].split() == ["frame", "count", "mean", "len", "paper", "count", "paper", "len"]
    edl1 = next(line for line in lines if line.startswith("EDL1"))
    assert edl1.split() == ["EDL1", "2", "3.0", "201", "10.1"]
    for label in (
        "actions per instruction",
        "segments with a period inside",
        "routes",
        "instructions per route",
        "start poses",
        "destinations per start pose",
        "givers",
        "memorize start -> destination",
    ):
        assert any(line.startswith(label) for line in lines), label
    assert any(line.startswith("memorize start -> destination") and "75.0%" in line for line in lines)


def test_bundled_corpus_matches_a_plain_loop() -> None:
    ds = load_dataset()
    st = corpus_stats(ds)
    counts: Counter[str] = Counter()
    lengths: defaultdict[str, list[int]] = defaultdict(list)
    inside = 0
    for i in ds.instructions:
        words = i.words
        for s in ds.gold(i.id).segments:
            counts[str(s.frame)] += 1
            lengths[str(s.frame)].append(len(s))
            inside += any(w in (".", "!", "?") for w in words[s.start : s.end - 1])
    rows = {r["frame"]: r for r in st.frames.to_pylist()}
    assert {f: r["count"] for f, r in rows.items() if r["count"]} == dict(counts)
    for f, values in lengths.items():
        assert rows[f]["mean_length"] == pytest.approx(sum(values) / len(values))
    assert st.period_inside == inside
    by_start: defaultdict[Pose, Counter[str]] = defaultdict(Counter)
    for i in ds.instructions:
        by_start[i.start][i.goal] += 1
    assert st.memorize == pytest.approx(sum(max(c.values()) for c in by_start.values()) / len(ds.instructions))
    assert st.routes == sum(len(c) for c in by_start.values())


def test_empty_and_unannotated_datasets_give_zeros_not_errors() -> None:
    st = corpus_stats(Dataset((), (), {}))
    assert st.instructions == 0 and st.segments == 0 and st.routes == 0 and st.memorize == 0.0
    lone = Dataset((inst("z", "hi there", "J1@0", None),), (), {})
    st = corpus_stats(lone)
    assert st.instructions == 1 and st.annotated == 0 and st.givers == 1 and st.routes == 0
    assert "EDSZ" in format_stats(st)
