"""Acceptance fixes to the foundation (issue 2): each test failed before its fix."""
from __future__ import annotations

import pytest

from schema.errors import WayframeError
from schema.pose import Pose
from wayframe.cli import main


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
    assert err.strip().splitlines() == ["wayframe: error: pose 'J2@nan': heading 'nan' is not a finite number of degrees"]


def test_corpus_validate_without_a_path_checks_the_bundled_corpus(capsys: pytest.CaptureFixture[str]) -> None:
    from corpus.dataset import DEFAULT_FOLDER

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
