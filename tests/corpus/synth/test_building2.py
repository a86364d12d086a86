"""The second bundled building: its plan makes the shipped map, whose corpus is the synthesizer's from seed 0."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import networkx as nx
import pytest

from wayframe.cli import main
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.corpus.synth.synthesize import SynthesisConfig, synthesize
from wayframe.corpus.world.floor import load_map, map_to_json
from wayframe.corpus.world.geometry import direction
from wayframe.corpus.world.plan import read_plan

DATA = Path(__file__).parents[3] / "corpus" / "data"
PLAN, MAP, FOLDER = DATA / "building2.plan", DATA / "building2_map.json", DATA / "building2"


@pytest.fixture(scope="module")
def g() -> nx.Graph:
    return load_map(MAP)


def test_the_plan_makes_the_shipped_map(g: nx.Graph) -> None:
    assert map_to_json(read_plan(PLAN)) == MAP.read_text()


def test_a_different_shape_from_the_first(g: nx.Graph) -> None:
    halls = g.edge_subgraph((u, v) for u, v, k in g.edges(data="kind") if k == "hall")
    assert nx.cycle_basis(halls)  # a loop
    angles = {
        round(direction(g.nodes[u]["x"], g.nodes[u]["y"], g.nodes[v]["x"], g.nodes[v]["y"]) % 180)
        for u, v in halls.edges
    }
    assert angles - {0, 90}  # halls at angles that are not 90 degrees
    assert {60, 50, 130, 160} <= angles
    kinds = Counter(k for _, k in g.nodes(data="kind"))
    assert kinds["end"] >= 5 and kinds["room"] >= 120
    hall_end_doors = [n for n in g if g.nodes[n]["kind"] == "door" and halls.degree(n) == 1]
    assert len(hall_end_doors) == 4  # rooms at hall ends
    assert len({a for _, a in g.nodes(data="area")}) == 4
    xs = [x for _, x in g.nodes(data="x")]
    assert max(xs) - min(xs) > 160  # a long corridor


def test_shipped_corpus_is_the_synthesis_from_its_seed(g: nx.Graph) -> None:
    shipped = load_dataset(FOLDER)
    made = synthesize(SynthesisConfig(), g)
    assert shipped.content_hash() == made.dataset.content_hash()
    assert len(shipped.instructions) == 840 and {i.map_id for i in shipped.instructions} == {"building2"}
    areas = Counter(i.area for i in shipped.instructions)
    assert set(areas) == {"west", "loop", "east", "annex"} and min(areas.values()) >= 150
    # start poses stand on this map, not the bundled floor
    assert all(i.start.node in g and g.nodes[i.start.node]["kind"] != "room" for i in shipped.instructions)


def test_synthesize_on_a_map_from_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "b2"
    assert (
        main(["corpus", "synthesize", "--map", str(MAP), "--out", str(out), "--instructions", "45", "--seed", "3"]) == 0
    )
    assert capsys.readouterr().out.startswith("wrote 45 instructions (")
    ds = load_dataset(out)
    assert set(ds.maps) == {"building2"} and len(ds.instructions) == 45
    assert main(["corpus", "synthesize", "--map", str(MAP)]) == 2
    assert "--map needs --out DIR" in capsys.readouterr().err
