"""`corpus import`: strict and skip-bad imports, rejects files, workspace checks, streaming memory."""

from __future__ import annotations

import io
import tracemalloc
from pathlib import Path

import pytest

from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.corpus.formats.conll import write_conll
from wayframe.corpus.formats.importing import import_file
from wayframe.schema.errors import ValidationError, WayframeError

GOOD_BLOCK = "# id = {id}\n# start = J2@0\n# annotator = alice\nTurn\tB-GHR1\nright\tI-GHR1\n.\tO\n\n"
BAD_BLOCK = "# id = {id}\n# start = J2@0\ngo\tO\nleft\tI-GHL1\n\n"


def conll_file(tmp_path: Path, blocks: list[str], name: str = "in.conll") -> Path:
    path = tmp_path / name
    path.write_text("".join(blocks), encoding="utf-8")
    return path


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_import_into_a_new_workspace(tmp_path: Path) -> None:
    src = conll_file(tmp_path, [GOOD_BLOCK.format(id="a"), GOOD_BLOCK.format(id="b")])
    result = import_file(src, tmp_path / "ws")
    assert (result.instructions, result.annotations, result.rejected, result.created_workspace) == (2, 2, 0, True)
    ds = load_dataset(tmp_path / "ws")
    assert [i.id for i in ds.instructions] == ["a", "b"]
    assert ds.instructions[0].area  # filled in from the start node's area on the map
    assert [a.annotator for a in ds.annotations] == ["alice", "alice"]
    assert (tmp_path / "ws" / "journals").is_dir() and (tmp_path / "ws" / "maps" / "default.json").is_file()


def test_strict_import_reports_every_bad_record_and_changes_nothing(tmp_path: Path) -> None:
    ws = write_dataset(tmp_path / "ws", make_dataset(4))
    before = snapshot(ws)
    src = conll_file(
        tmp_path,
        [
            GOOD_BLOCK.format(id="n1"),
            BAD_BLOCK.format(id="n2"),
            GOOD_BLOCK.format(id="i0001"),
            BAD_BLOCK.format(id="n4"),
        ],
    )
    seen = []
    with pytest.raises(ValidationError) as err:
        import_file(src, ws, report=seen.append)
    lines = [str(p) for p in err.value.problems]
    assert len(lines) == 3 and lines == [str(p) for p in seen]
    assert lines[0].startswith("in.conll line 11") and "I-GHL1 follows O" in lines[0]
    assert "in.conll line 13 (instruction i0001), field id" in lines[1] and "already in the workspace" in lines[1]
    assert lines[2].startswith("in.conll line 23")
    assert "nothing imported, 3 bad record(s)" in str(err.value)
    assert snapshot(ws) == before
    assert not (tmp_path / "in.rejects.conll").exists()


def test_skip_bad_imports_good_records_and_writes_rejects(tmp_path: Path) -> None:
    ws = write_dataset(tmp_path / "ws", make_dataset(4))
    src = conll_file(tmp_path, [GOOD_BLOCK.format(id="n1"), BAD_BLOCK.format(id="n2"), GOOD_BLOCK.format(id="n3")])
    result = import_file(src, ws, skip_bad=True)
    assert (result.instructions, result.rejected) == (2, 1)
    ds = load_dataset(ws)
    assert [i.id for i in ds.instructions][-2:] == ["n1", "n3"] and len(ds.instructions) == 6
    assert len(ds.annotations) == 4 + 2
    rejects = result.rejects
    assert rejects == tmp_path / "in.rejects.conll"
    assert rejects.read_text() == BAD_BLOCK.format(id="n2").rstrip("\n") + "\n\n"
    # the rejects file is importable once fixed
    rejects.write_text(rejects.read_text().replace("I-GHL1", "B-GHL1"))
    assert import_file(rejects, ws).instructions == 1


def test_gold_annotations_must_reach_the_goal(tmp_path: Path) -> None:
    ds = make_dataset(2, seed=3)
    inst, gold = ds.instructions[0], ds.annotations[0]
    out = io.StringIO()
    write_conll([(inst, [gold])], out)
    good = out.getvalue()
    wrong_goal = good.replace(f"# goal = {inst.goal}", "# goal = J2")
    src = conll_file(tmp_path, [wrong_goal])
    with pytest.raises(ValidationError, match="does not reach J2"):
        import_file(src, tmp_path / "ws")
    assert not (tmp_path / "ws").exists()
    assert import_file(conll_file(tmp_path, [good], "ok.conll"), tmp_path / "ws").instructions == 1
    assert load_dataset(tmp_path / "ws").gold(inst.id).segments == gold.segments


def test_unknown_map_and_nodes_are_named(tmp_path: Path) -> None:
    src = tmp_path / "raw.csv"
    src.write_text("id,text,start,goal,map\na,go,J2@0,,\nb,go,R999@0,,\nc,go,J2@0,,mars\n", encoding="utf-8")
    with pytest.raises(ValidationError) as err:
        import_file(src, tmp_path / "ws")
    text = "\n".join(str(p) for p in err.value.problems)
    assert "raw.csv line 3 (instruction b), field start: node 'R999' is not on map default" in text
    assert "raw.csv line 4 (instruction c), field map: map 'mars' is not in the workspace" in text


def test_format_is_taken_from_the_suffix_or_given(tmp_path: Path) -> None:
    src = tmp_path / "data.bin"
    src.write_text('{"text": "go left", "start": "J2@0"}\n', encoding="utf-8")
    with pytest.raises(WayframeError, match="--format"):
        import_file(src, tmp_path / "ws")
    assert import_file(src, tmp_path / "ws", fmt="raw").instructions == 1
    with pytest.raises(WayframeError, match="not a workspace"):
        (tmp_path / "plain").mkdir()
        import_file(src, tmp_path / "plain", fmt="raw")


def _peak_import(tmp_path: Path, n: int) -> int:
    src = tmp_path / f"big{n}.conll"
    with open(src, "w", encoding="utf-8") as f:
        for k in range(n):
            f.write(GOOD_BLOCK.format(id=f"x{k:07d}"))
    tracemalloc.start()
    try:
        import_file(src, tmp_path / f"ws{n}", batch=200)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_import_streams_memory_does_not_grow_with_the_file(tmp_path: Path) -> None:
    _peak_import(tmp_path, 10)  # first use imports modules and loads the map: not what is measured
    small = _peak_import(tmp_path, 2000)
    large = _peak_import(tmp_path, 12000)
    assert load_dataset(tmp_path / "ws12000").instructions[-1].id == "x0011999"
    # Only the set of instruction ids grows with the file (~100 bytes an id); holding the records
    # themselves (tokens, annotations, Python objects) would cost well over 1 kB each.
    per_record = (large - small) / 10000
    assert per_record < 250, (small, large, per_record)
