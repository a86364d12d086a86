"""`wayframe corpus synthesize | stats | validate | import` through the real entry point."""

from __future__ import annotations

import dataclasses

import pytest

from wayframe.cli import build_parser, main
from wayframe.corpus.datasets.dataset import load_dataset, save_dataset
from wayframe.schema.frames import Frame


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_stats_of_the_bundled_corpus_next_to_the_paper(capsys) -> None:
    code, out, err = run(capsys, "corpus", "stats")
    assert code == 0 and err == ""
    lines = out.splitlines()
    ghr1 = next(line for line in lines if line.startswith("GHR1"))
    assert ghr1.split()[-2:] == ["315", "10.4"]  # the paper's column beside ours
    assert any(line.startswith("instructions ") and line.split()[-2:] == ["840", "840"] for line in lines)
    ds = load_dataset(None)
    routes = str(len({(i.start, i.goal) for i in ds.instructions}))  # 45 to rooms, plus the hall goals
    assert any(line.startswith("routes (start pose, goal)") and line.split()[-2:] == [routes, "45"] for line in lines)
    assert "Shimizu & Haas" in out


def test_synthesize_into_a_folder_is_deterministic(capsys, tmp_path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    code, out, _ = run(capsys, "corpus", "synthesize", "--seed", "2", "--instructions", "60", "--out", str(a))
    assert code == 0
    assert "wrote 60 instructions" in out and str(a) in out
    run(capsys, "corpus", "synthesize", "--seed", "2", "--instructions", "60", "--out", str(b))
    ha, hb = load_dataset(a).content_hash(), load_dataset(b).content_hash()
    assert ha == hb and ha in out
    code, out, _ = run(capsys, "corpus", "stats", str(a))
    assert code == 0 and any(line.startswith("instructions ") and line.split()[-2] == "60" for line in out.splitlines())


def test_synthesize_knobs_reach_the_config(capsys, tmp_path) -> None:
    out_dir = tmp_path / "noisy"
    code, _, _ = run(
        capsys, "corpus", "synthesize", "--instructions", "80", "--period-inside-rate", "0", "--out", str(out_dir)
    )
    assert code == 0
    ds = load_dataset(out_dir)
    for i in ds.instructions:
        for s in ds.gold(i.id).segments:
            assert "." not in i.words[s.start : s.end]


def test_non_default_synthesis_needs_out(capsys) -> None:
    code, _, err = run(capsys, "corpus", "synthesize", "--seed", "3")
    assert code == 2
    assert err.startswith("wayframe: error:") and "--out" in err and len(err.strip().splitlines()) == 1


def test_bad_knob_is_one_line_naming_it(capsys, tmp_path) -> None:
    code, _, err = run(capsys, "corpus", "synthesize", "--ambiguity", "2", "--out", str(tmp_path / "x"))
    assert code == 2 and "ambiguity" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_stats_of_a_missing_dataset_is_a_user_error(capsys, tmp_path) -> None:
    code, out, err = run(capsys, "corpus", "stats", str(tmp_path / "nope"))
    assert code == 2 and out == "" and "nope" in err and len(err.strip().splitlines()) == 1


def test_validate_the_bundled_corpus(capsys) -> None:
    from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER

    code, out, err = run(capsys, "corpus", "validate", str(DEFAULT_FOLDER))
    assert code == 0 and err == ""
    assert len(out.strip().splitlines()) == 1 and "valid" in out and "840 instructions" in out


def test_validate_lists_every_unfollowable_gold_annotation(capsys, tmp_path) -> None:
    ds = load_dataset()
    broken = []
    for a in ds.annotations[:3]:  # make three gold annotations end somewhere else
        segs = list(a.segments)
        last = segs[-1]
        wrong = "EDSZ" if str(last.frame) != "EDSZ" else "EDL1"
        segs[-1] = dataclasses.replace(last, frame=Frame.parse(wrong))
        broken.append(dataclasses.replace(a, segments=tuple(segs)))
    changed = {a.instruction_id for a in broken}
    ds2 = ds.with_annotations(broken)
    folder = tmp_path / "broken"
    save_dataset(ds2, folder, verify=False)
    code, out, err = run(capsys, "corpus", "validate", str(folder))
    assert code == 1
    lines = out.strip().splitlines()
    assert len(lines) >= 3
    for iid in changed:
        assert any(iid in line for line in lines), iid
    assert "problem" in err


def test_validate_a_missing_path(capsys, tmp_path) -> None:
    code, out, _ = run(capsys, "corpus", "validate", str(tmp_path / "missing.parquet"))
    assert code == 1 and "no such file" in out


def test_import_is_registered_from_corpus_importing() -> None:
    parser = build_parser()
    args = parser.parse_args(["corpus", "import", "some.conll"])
    from wayframe.commands.corpus import run_import

    assert args.run is run_import


def test_synthesize_refuses_a_file_as_out(capsys, tmp_path) -> None:
    target = tmp_path / "file.txt"
    target.write_text("keep me")
    code, _, err = run(capsys, "corpus", "synthesize", "--instructions", "50", "--out", str(target))
    assert code == 2 and "is a file" in err
    assert target.read_text() == "keep me"
