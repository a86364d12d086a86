"""`wayframe map show`: the default floor, following frames, and errors on bad maps or arguments."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from wayframe.cli import main
from wayframe.corpus.world.floor import default_map, map_to_json


def test_show_default_floor(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "show"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"map default: {default_map().number_of_nodes()} nodes, 170 rooms, areas A B C D"
    drawing = out[1:41]
    assert {len(line) for line in drawing} == {100}
    assert "┼" in "".join(drawing) and "╨" in "".join(drawing)


def test_show_follows_frames(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "show", "--pose", "J2@0", "--frames", "GHL2,EDR2", "--width", "60", "--height", "24"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert {len(line) for line in out[1:25]} == {60}
    drawing = "\n".join(out[1:25])
    assert ">" in drawing and "━" in drawing and "◆" in drawing
    assert out[-1] == "J2@0 GHL2 EDR2: destination room 140 (node R140), final pose R140@0"


def test_show_reports_where_following_failed(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "show", "--pose", "J2@0", "--frames", "GHL2 EDL3"]) == 1
    last = capsys.readouterr().out.splitlines()[-1]
    assert last.startswith("J2@0 GHL2 EDL3: following failed at frame 2 (EDL3) from J5@90:")
    assert "only two doors on the left" in last


def test_show_invalid_map_prints_every_problem(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = json.loads(map_to_json(default_map()))
    data["nodes"][0]["x"] = "west"
    data["nodes"][1]["kind"] = "stairs"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    assert main(["map", "show", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert any("node 'J1'" in line and "coordinate 'x'" in line for line in err)
    assert any("node 'J2'" in line and "unknown kind 'stairs'" in line for line in err)
    assert err[-1] == f"wayframe: error: {path}: {len(err) - 1} problem(s), map not drawn"


def test_show_malformed_json_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "broken.json"
    path.write_text('{\n  "nodes": [,]\n}', encoding="utf-8")
    assert main(["map", "show", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad JSON at line 2" in err[0] and str(path) in err[0]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--frames", "EDL1"], "--frames needs --pose"),
        (["--pose", "Q9@0"], "has no node 'Q9'"),
        (["--pose", "J2@east"], "is not a number of degrees"),
        (["--pose", "J2@0", "--frames", "EDS1"], "not one of the 18 valid frames"),
        (["--width", "5"], "at least 20x8"),
    ],
)
def test_show_user_errors(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "show", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
