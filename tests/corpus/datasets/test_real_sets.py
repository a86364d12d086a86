"""The shipped real-language sets (corpus/data/dev-real and corpus/data/real-train, built from
corpus/data/real/): valid, current, drawn from their own pool, kept apart from each other and out of the
synthetic corpus, and following docs/guidelines.md."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from wayframe.corpus.datasets import real_draw, real_sets
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.corpus.datasets.validate import validate_path
from wayframe.corpus.world.floor import default_map, room_nodes

DEV, TRAIN = real_sets.SETS
SHIPPED = [s for s in real_sets.SETS if s.annotations.exists()]
MIN_USED = {"dev-real": 200, "real-train": 400}


@pytest.fixture(scope="module")
def dev_rows() -> list[dict]:
    return real_sets.read_rows(DEV.annotations)


@pytest.mark.parametrize("spec", SHIPPED, ids=lambda s: s.name)
def test_shipped_folder_validates_and_is_current(spec: real_sets.RealSet) -> None:
    assert validate_path(str(spec.folder)) == []
    shipped = load_dataset(spec.folder)
    assert shipped.content_hash() == real_sets.build(spec).content_hash()
    assert real_sets.main(["--check", "--only", spec.name]) == 0


@pytest.mark.parametrize("spec", SHIPPED, ids=lambda s: s.name)
def test_counts_and_every_draw_accounted_for(spec: real_sets.RealSet) -> None:
    rows = real_sets.read_rows(spec.annotations)
    ds = load_dataset(spec.folder)
    assert len(ds) >= MIN_USED[spec.name]
    used = real_sets.used_rows(rows)
    assert len(used) == len(ds)
    assert [i.id for i in ds.instructions] == [r["id"] for r in used]
    assert sorted(r["draw_rank"] for r in rows) == list(range(len(rows)))  # every draw accounted for
    assert all(r["set_aside"] for r in rows if "text" not in r)
    assert {r["set_aside"] for r in rows if r.get("set_aside")} <= set(real_sets.SET_ASIDE_REASONS)


def test_real_train_is_shipped() -> None:
    assert TRAIN in SHIPPED and TRAIN.folder.exists()


def test_rows_come_from_their_own_pool_and_are_never_shared() -> None:
    pools = json.loads(real_draw.POOLS_FILE.read_text(encoding="utf-8"))
    assert not set(pools["dev"]) & set(pools["train"])
    seen: dict[tuple[int, int], str] = {}
    for spec, pool in zip(real_sets.SETS, ("dev", "train")):
        if not spec.annotations.exists():
            continue
        for row in real_sets.read_rows(spec.annotations):
            assert row["path_id"] in pools[pool], (spec.name, row["path_id"])
            key = (row["path_id"], row["instruction"])
            assert seen.setdefault(key, spec.name) == spec.name, key
    # nor any route description: no path id, instruction id or text in both shipped folders
    shipped = {s.name: load_dataset(s.folder) for s in SHIPPED}
    if len(shipped) == 2:
        dev, train = shipped["dev-real"], shipped["real-train"]
        assert not {i.giver for i in dev.instructions} & {i.giver for i in train.instructions}
        assert not {i.id for i in dev.instructions} & {i.id for i in train.instructions}
        assert not {i.text for i in dev.instructions} & {i.text for i in train.instructions}


def test_draw_reproduces_when_the_source_is_present() -> None:
    folder = real_draw.source_folder()
    if (folder / "r2r-train-sentences.tsv").exists():
        assert real_draw.check(folder) == []
    else:  # a clone without ../shared: the recorded ranks are at least distinct and dense
        rows = real_sets.read_rows(DEV.annotations)
        assert len({r["draw_rank"] for r in rows}) == len(rows)


SHORT = 8
"""Source sentences under this many words ("Turn right and walk along the hallway.") are also what
the generator writes from its own templates: only longer ones are looked for in synthetic text."""


def test_dev_text_never_feeds_the_synthetic_corpus_or_training(dev_rows: list[dict]) -> None:
    real = [load_dataset(s.folder) for s in SHIPPED if s is not DEV]
    real_text = "\n".join(i.text for ds in real for i in ds.instructions).lower()
    synthetic = [load_dataset(None), load_dataset(DEV.folder.parent / "building2")]
    synthetic_text = "\n".join(i.text for ds in synthetic for i in ds.instructions).lower()
    rows = real_sets.used_rows(dev_rows)
    assert sum(len(r["text"].split()) >= SHORT for r in rows) >= len(rows) // 2  # the check has teeth
    for row in rows:
        assert row["text"].lower() not in real_text, row["id"]
        if len(row["text"].split()) >= SHORT:
            assert row["text"].lower() not in synthetic_text, row["id"]


_ROOM_LABELS = {str(default_map().nodes[n]["label"]) for n in room_nodes(default_map())}


@pytest.mark.parametrize("spec", SHIPPED, ids=lambda s: s.name)
def test_gold_segments_obey_the_mechanical_guideline_rules(spec: real_sets.RealSet) -> None:
    ds = load_dataset(spec.folder)
    for ex in ds.examples():
        words = ex.words
        for seg in ex.segments:
            inside = [w.lower() for w in words[seg.start : seg.end]]
            assert not any(w in _ROOM_LABELS or re.fullmatch(r"\d{3,}", w) for w in inside), (ex.instruction.id, inside)
            assert inside[0] not in {"stop", "wait", "stand"}, (ex.instruction.id, inside)
            assert re.search(r"\w", inside[-1]), (ex.instruction.id, inside)  # ends on a word, not punctuation
    for row in real_sets.used_rows(real_sets.read_rows(spec.annotations)):
        text = row["text"]
        for s in row["spans"]:
            assert text[s["start"] : s["end"]] == s["text"] == s["text"].strip()
            assert s["start"] == 0 or not text[s["start"] - 1].isalnum()  # on token boundaries
            assert s["end"] == len(text) or not (text[s["end"] - 1].isalnum() and text[s["end"]].isalnum())


@pytest.mark.parametrize("spec", SHIPPED, ids=lambda s: s.name)
def test_start_pose_is_one_of_the_feasible_ones_and_reaches_the_goal(spec: real_sets.RealSet) -> None:
    from wayframe.corpus.world.simulator import Simulator

    graph = default_map()
    sim = Simulator(graph)
    poses = real_sets.hall_poses(graph)
    rows = {r["id"]: r for r in real_sets.used_rows(real_sets.read_rows(spec.annotations))}
    ds = load_dataset(spec.folder)
    for ex in ds.examples():
        inst = ex.instruction
        feasible = real_sets.feasible_starts(sim, poses, ex.frames, rows[inst.id]["exit"])
        assert inst.start in feasible
        assert sim.follow(inst.start, ex.frames).destination == inst.goal
        assert inst.area == graph.nodes[inst.start.node]["area"]


def test_exit_constraint_puts_the_room_on_the_turned_side() -> None:
    graph = default_map()
    poses = real_sets.hall_poses(graph)
    left = [p for p in poses if real_sets.meets_exit(graph, p, "L")]
    right = [p for p in poses if real_sets.meets_exit(graph, p, "R")]
    assert left and right and not set(left) & set(right)
    assert all(graph.nodes[p.node]["kind"] == "door" for p in left + right)


def test_exported_jsonl_imports_to_the_same_dataset(tmp_path: Path) -> None:
    from wayframe.cli import main

    shipped = real_sets.REAL_FOLDER / "dev-real.jsonl"
    out = tmp_path / "dev.jsonl"
    assert main(["dataset", "convert", str(DEV.folder), "--to", "jsonl", "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == shipped.read_text(encoding="utf-8")
    assert main(["corpus", "import", str(shipped), "--into", str(tmp_path / "ws")]) == 0
    assert load_dataset(tmp_path / "ws").content_hash() == load_dataset(DEV.folder).content_hash()
