"""The map side of training a backend system: each example's pose table, one Simulator per map."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import networkx as nx
import numpy as np

from wayframe.corpus.datasets.dataset import Example
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.systems.sharing import shared_simulator


def example_pose_tables(
    examples: Sequence[Example], maps: Mapping[str, nx.Graph], backend: bool
) -> list[np.ndarray | None]:
    """`succ` of each example's `pose_graph(start)` when `backend`, else None for every example."""
    if not backend:
        return [None] * len(examples)
    sims: dict[str, Simulator] = {}
    tables: list[np.ndarray | None] = []
    for ex in examples:
        mid = ex.instruction.map_id
        if mid not in sims:
            sims[mid] = shared_simulator(maps[mid])  # one per process in an evaluation (`sharing`)
        tables.append(sims[mid].pose_graph(ex.instruction.start).succ)
    return tables
