"""Several datasets as one (`wayframe evaluate --dataset A --dataset B`, training on bundled + real-train).

The union keeps every part's instructions, annotations and maps. Instruction ids must be unique
across the parts (an id names one instruction in results, reports and error analyses), and a map
id used by two parts must name the same map; anything else is refused in one line naming both
parts, never resolved by renaming or picking one.
"""

from __future__ import annotations

from collections.abc import Sequence

import networkx as nx

from wayframe.corpus.datasets.records import Dataset
from wayframe.corpus.world.floor import map_to_json
from wayframe.schema.errors import WayframeError


def union(parts: Sequence[Dataset], names: Sequence[str] | None = None) -> Dataset:
    """One dataset holding every part's instructions, annotations and maps, in the parts' order.
    `names` (one per part, e.g. the specs given) name the parts in errors. A single part is returned as is."""
    labels = list(names) if names is not None else [f"dataset {k + 1}" for k in range(len(parts))]
    if len(labels) != len(parts):
        raise ValueError(f"{len(parts)} datasets but {len(labels)} names")
    if not parts:
        raise WayframeError("no dataset to combine")
    if len(parts) == 1:
        return parts[0]
    owner: dict[str, int] = {}
    for k, part in enumerate(parts):
        clash = sorted(i.id for i in part.instructions if i.id in owner)
        if clash:
            first = owner[clash[0]]
            more = f" and {len(clash) - 1} more" if len(clash) > 1 else ""
            raise WayframeError(
                f"{labels[k]}: instruction id {clash[0]!r}{more} also in {labels[first]}; "
                "datasets combined must not share instruction ids"
            )
        owner.update((i.id, k) for i in part.instructions)
    maps: dict[str, nx.Graph] = {}
    map_owner: dict[str, int] = {}
    for k, part in enumerate(parts):
        for map_id, graph in part.maps.items():
            if map_id not in maps:
                maps[map_id], map_owner[map_id] = graph, k
            elif graph is not maps[map_id] and map_to_json(graph) != map_to_json(maps[map_id]):
                raise WayframeError(
                    f"{labels[k]}: map {map_id!r} differs from the map of that id in {labels[map_owner[map_id]]}; "
                    "datasets combined must agree on their maps"
                )
    return Dataset(
        tuple(i for part in parts for i in part.instructions),
        tuple(a for part in parts for a in part.annotations),
        maps,
    )
