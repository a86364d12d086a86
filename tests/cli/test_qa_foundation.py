"""Acceptance fixes to the foundation (issue 2): each test failed before its fix."""

from __future__ import annotations

from datetime import UTC

import pytest

from wayframe.cli import main
from wayframe.schema.errors import WayframeError
from wayframe.schema.pose import Pose


@pytest.mark.parametrize("text", ["J2@nan", "J2@inf", "J2@-inf", "J2@1e400"])
def test_pose_parse_refuses_a_heading_that_is_not_finite(text: str) -> None:
    with pytest.raises(WayframeError, match="not a finite number of degrees"):
        Pose.parse(text)


def test_pose_refuses_a_nan_heading() -> None:
    with pytest.raises(WayframeError, match="not a finite number"):
        Pose("J2", float("nan"))


def test_map_show_with_a_nan_heading_is_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "show", "--pose", "J2@nan"]) == 2
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [
        "wayframe: error: pose 'J2@nan': heading 'nan' is not a finite number of degrees"
    ]


def test_corpus_validate_without_a_path_checks_the_bundled_corpus(capsys: pytest.CaptureFixture[str]) -> None:
    from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER

    assert main(["corpus", "validate"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{DEFAULT_FOLDER}: valid (dataset: ")


def test_validate_names_a_broken_map_file_once(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "floor.json"
    bad.write_text("{ not json")
    assert main(["corpus", "validate", str(bad)]) == 1
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith(f"{bad}: bad JSON at line 1")
    assert first.count(str(bad)) == 1


@pytest.mark.parametrize("frames", [",,", "", " "])
def test_map_show_refuses_empty_frames(frames: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "show", "--pose", "J2@0", "--frames", frames]) == 2
    assert "no frames given" in capsys.readouterr().err


@pytest.mark.parametrize("tags", [["B-edl2"], ["B-EDL2", "I-edl2"], ["b-EDL2"]])
def test_bio_tags_are_exact_not_repaired(tags: list[str]) -> None:
    from wayframe.schema.errors import BIOError
    from wayframe.schema.segments import bio_to_segments

    with pytest.raises(BIOError, match=r"f\.conll line 3: token \d: tag"):
        bio_to_segments(tags, "f.conll line 3")


def test_bio_error_after_an_e_frame_reads_well() -> None:
    from wayframe.schema.errors import BIOError
    from wayframe.schema.segments import bio_to_segments

    with pytest.raises(BIOError, match="I-GHR1 follows an EDL2 segment, not B-GHR1 or I-GHR1"):
        bio_to_segments(["B-EDL2", "I-GHR1"])


def test_map_show_given_a_parquet_file_says_to_name_the_folder(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    from wayframe.corpus.world.floor import default_map, save_map

    folder = save_map(default_map(), tmp_path / "floor")
    assert main(["map", "show", str(folder / "nodes.parquet")]) == 2
    err = capsys.readouterr().err
    assert "a Parquet map is a folder holding nodes.parquet and edges.parquet; name the folder" in err
    assert main(["map", "show", str(folder)]) == 0


def test_a_failed_save_leaves_the_old_dataset_whole(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A disk that fills up while annotations.parquet is written must not leave new instructions
    beside old annotations (before the fix, instructions and maps were already replaced)."""
    import os

    from wayframe.corpus.datasets.dataset import Dataset, load_dataset, save_dataset

    bundled = load_dataset()
    folder = save_dataset(bundled, tmp_path / "ds")
    before = {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    kept = bundled.instructions[:10]
    ids = {i.id for i in kept}
    smaller = Dataset(kept, tuple(a for a in bundled.annotations if a.instruction_id in ids), bundled.maps)
    real_fsync = os.fsync

    def failing_fsync(fd: int) -> None:
        if ".annotations.parquet." in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(28, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", failing_fsync)
    with pytest.raises(
        WayframeError, match=r"dataset not saved \(the old files are untouched\): .*no space left on the device"
    ):
        save_dataset(smaller, folder)
    monkeypatch.setattr(os, "fsync", real_fsync)
    after = {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    assert after == before  # nothing replaced, no temporary file left behind
    assert load_dataset(folder).content_hash() == bundled.content_hash()


def test_annotation_frames_are_in_text_order_however_segments_were_given() -> None:
    from datetime import datetime

    from wayframe.corpus.datasets.dataset import Annotation
    from wayframe.schema.frames import Frame
    from wayframe.schema.segments import Segment

    later, first = Segment(3, 5, Frame.parse("EDL2")), Segment(0, 2, Frame.parse("GHR1"))
    ann = Annotation("i1", "alice", (later, first), datetime(2026, 1, 1, tzinfo=UTC), gold=False)
    assert [str(f) for f in ann.frames] == ["GHR1", "EDL2"]


def test_tokenizer_keeps_a_combining_accent_with_its_letter() -> None:
    from wayframe.corpus.datasets.tokenizer import tokenize

    text = "cafe\u0301 then na\u0308i\u0308ve"  # decomposed Unicode, as macOS writes it
    assert [t.text for t in tokenize(text)] == ["cafe\u0301", "then", "na\u0308i\u0308ve"]


def test_bundled_corpus_tokens_are_what_the_tokenizer_gives() -> None:
    from wayframe.corpus.datasets.dataset import load_dataset
    from wayframe.corpus.datasets.tokenizer import tokenize

    ds = load_dataset(verify=False)
    assert [i.id for i in ds.instructions if tokenize(i.text) != i.tokens] == []


def _floor_copy():
    import networkx as nx

    from wayframe.corpus.world.floor import default_map

    return nx.Graph(default_map())


def test_two_rooms_with_one_label_are_a_map_problem() -> None:
    from wayframe.corpus.world.floor import validate_map

    g = _floor_copy()
    g.nodes["R102"]["label"] = g.nodes["R101"]["label"]
    problems = [str(p) for p in validate_map(g, "m.json")]
    assert problems == [
        "m.json: nodes R101, R102: rooms share the label '101' (a goal named by its room number would be ambiguous)"
    ]


@pytest.mark.parametrize(
    "node, message",
    [
        ("R101", "'R101' is a room node; a start pose stands on a hallway"),
        ("NOPE", "'NOPE' is not a node of this map"),
    ],
)
def test_start_nodes_must_be_hallway_nodes_of_the_map(node: str, message: str) -> None:
    from wayframe.corpus.world.floor import validate_map

    g = _floor_copy()
    g.graph["start_nodes"] = [*g.graph["start_nodes"], node]
    assert [str(p) for p in validate_map(g, "m.json")] == [f"m.json: graph, start_nodes: {message}"]


def test_stats_without_gold_show_no_actions_per_instruction() -> None:
    from wayframe.corpus.datasets.dataset import Dataset, load_dataset
    from wayframe.corpus.datasets.stats import corpus_stats, format_stats

    bundled = load_dataset(verify=False)
    text = format_stats(corpus_stats(Dataset(bundled.instructions[:5], (), bundled.maps)))
    line = next(x for x in text.splitlines() if x.startswith("actions per instruction"))
    assert line.split()[-2:] == ["-", "1.96"]  # not "0.00": nothing is annotated


def test_synthesize_into_a_folder_that_cannot_be_created_is_one_line(
    tmp_path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    assert main(["corpus", "synthesize", "--out", str(blocker / "sub"), "--instructions", "3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"wayframe: error: {blocker / 'sub'}: cannot create the dataset folder: Not a directory"]
    assert blocker.read_text() == "not a folder"


def test_validate_a_misnamed_table_file(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    """An instructions table saved as edges.parquet was reported valid."""
    import shutil

    from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER

    shutil.copy(DEFAULT_FOLDER / "instructions.parquet", tmp_path / "edges.parquet")
    shutil.copy(DEFAULT_FOLDER / "instructions.parquet", tmp_path / "my-copy.parquet")
    assert main(["corpus", "validate", str(tmp_path / "edges.parquet")]) == 1
    assert capsys.readouterr().out.splitlines() == [  # one line, not also every map_edges column as missing
        f"{tmp_path / 'edges.parquet'}: holds a 'instructions' table, expected 'map_edges'"
    ]
    assert main(["corpus", "validate", str(tmp_path / "my-copy.parquet")]) == 0  # any other name: any table


def test_map_show_refuses_a_huge_size_instead_of_filling_memory(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "show", "--width", "1000000"]) == 2
    assert capsys.readouterr().err.strip() == (
        "wayframe: error: map rendering takes at most 1000x1000 characters, got 1000000x40"
    )


def test_synthesize_will_not_overwrite_the_bundled_corpus_with_another_config(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER

    before = (DEFAULT_FOLDER / "instructions.parquet").read_bytes()
    assert main(["corpus", "synthesize", "--seed", "5", "--instructions", "3", "--out", str(DEFAULT_FOLDER)]) == 2
    assert "non-default configuration needs --out DIR other than the bundled corpus" in capsys.readouterr().err
    assert (DEFAULT_FOLDER / "instructions.parquet").read_bytes() == before
