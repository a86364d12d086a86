"""`wayframe map import` / `map export`: plans and OpenStreetMap GeoJSON to maps and back; errors write nothing."""

from __future__ import annotations

from pathlib import Path

import pytest

from wayframe.cli import main
from wayframe.corpus.world.floor import default_map, load_map
from wayframe.corpus.world.plan import plan_text

OSM_EXAMPLE = Path(__file__).parents[2] / "corpus" / "data" / "examples" / "osm_floor.geojson"


def test_export_then_import_gives_the_bundled_floor(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan, out = tmp_path / "default.plan", tmp_path / "default.json"
    assert main(["map", "export", "--to", "plan", "--out", str(plan)]) == 0
    assert plan.read_text() == plan_text(default_map())
    assert main(["map", "import", str(plan), "--out", str(out)]) == 0
    last = capsys.readouterr().out.splitlines()[-1]
    assert last == (
        f"wrote {out}: map default, 364 nodes (170 rooms, 170 doors, 20 junctions, 4 ends), 368 edges, areas A B C D"
    )
    g, h = default_map(), load_map(out)
    assert set(g.nodes) == set(h.nodes) and {frozenset(e) for e in g.edges} == {frozenset(e) for e in h.edges}
    assert all(g.nodes[n] == h.nodes[n] for n in g)


def test_export_to_stdout(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "export"]) == 0
    assert capsys.readouterr().out == plan_text(default_map())


def test_import_refuses_to_overwrite(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan, out = tmp_path / "a.plan", tmp_path / "a.json"
    plan.write_text("point A 0 0\npoint B 10 0\nhall A B\n  left 1\n")
    out.write_text("keep me")
    assert main(["map", "import", str(plan), "--out", str(out)]) == 2
    assert "already exists (refusing to overwrite" in capsys.readouterr().err
    assert out.read_text() == "keep me"
    assert main(["map", "export", "--out", str(out)]) == 2
    assert out.read_text() == "keep me"


def test_import_lists_every_problem_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan, out = tmp_path / "bad.plan", tmp_path / "bad.json"
    plan.write_text("point A 0 0\npoint B 10 zero\nhall A C\n  left 1\nstarts Q\n")
    assert main(["map", "import", str(plan), "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"{plan}:2: point: expected a number, found 'zero' (column 12)",
        f"{plan}:3: hall: 'C' names no point of the plan",
        f"{plan}:5: starts: 'Q' is no node of the plan",
        f"wayframe: error: {plan}: 3 problem(s), nothing written",
    ]
    assert not out.exists()


def test_import_osm(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "osm.json"
    assert main(["map", "import", str(OSM_EXAMPLE), "--format", "osm", "--level", "1", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert (
        lines[0]
        == f"wrote {out}: map osm_floor, 18 nodes (7 rooms, 7 doors, 2 junctions, 2 ends), 17 edges, areas East West"
    )
    assert lines[1].startswith("ignored: 1 corridor areas")
    assert load_map(out).graph["name"] == "osm_floor"
    assert main(["map", "import", str(OSM_EXAMPLE), "--out", str(tmp_path / "x.json")]) == 2
    assert "choose one with --level" in capsys.readouterr().err
    assert not (tmp_path / "x.json").exists()
