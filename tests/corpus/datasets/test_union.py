"""Datasets combined for training (`corpus.datasets.union`): every part kept, clashes refused in one line."""

from __future__ import annotations

from dataclasses import replace

import networkx as nx
import pytest

from tests.helpers.datasets import make_dataset
from tests.helpers.toydata import toy_dataset, toy_map
from wayframe.corpus.datasets.union import union
from wayframe.corpus.datasets.validate import validate_dataset
from wayframe.schema.errors import WayframeError


def _renamed(ds, prefix: str):
    ids = {i.id: f"{prefix}{i.id}" for i in ds.instructions}
    return type(ds)(
        tuple(replace(i, id=ids[i.id]) for i in ds.instructions),
        tuple(replace(a, instruction_id=ids[a.instruction_id]) for a in ds.annotations),
        ds.maps,
    )


def test_union_keeps_every_part_and_every_map() -> None:
    toy, default = toy_dataset(20), make_dataset(15, seed=2)
    both = union([toy, default], ["toy", "default"])
    assert [i.id for i in both.instructions] == [i.id for i in toy.instructions + default.instructions]
    assert len(both.annotations) == len(toy.annotations) + len(default.annotations)
    assert set(both.maps) == {"toy", "default"}
    assert {e.instruction.id for e in both.examples()} == {
        e.instruction.id for e in (*toy.examples(), *default.examples())
    }
    assert validate_dataset(both, "union", follow=True) == []
    assert union([toy], ["toy"]) is toy


def test_a_shared_map_id_with_the_same_map_is_one_map() -> None:
    a, b = make_dataset(10, seed=1), _renamed(make_dataset(10, seed=3), "b-")
    both = union([a, b], ["a", "b"])
    assert list(both.maps) == ["default"] and len(both) == 20


def test_an_id_clash_is_refused_in_one_line_naming_both_parts() -> None:
    a, b = toy_dataset(12), toy_dataset(12, seed=5)
    with pytest.raises(WayframeError) as err:
        union([a, b], ["data/a", "data/b"])
    text = str(err.value)
    assert "\n" not in text
    assert text.startswith("data/b: instruction id 'toy000' and 11 more also in data/a")


def test_a_different_map_under_the_same_id_is_refused() -> None:
    a = toy_dataset(8)
    other = nx.Graph(toy_map())
    other.remove_node("E")
    b = type(a)(_renamed(a, "x-").instructions, _renamed(a, "x-").annotations, {"toy": other})
    with pytest.raises(WayframeError, match=r"^b: map 'toy' differs from the map of that id in a;"):
        union([a, b], ["a", "b"])
