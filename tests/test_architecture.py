"""The architecture holds: no import cycle among wayframe's modules (imports inside functions and
TYPE_CHECKING blocks included), Textual only in the UI, argparse only in wayframe/ (the CLI).

The graph is grimp's (import-linter's own builder), built in a subprocess over a link tree laid out as
the installed package (`.ci/package_tree.py`): grimp walks folders, and wayframe's subpackages live in
sibling folders. The layer contracts themselves are checked by `.ci/lint-imports`.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import networkx as nx
import pytest

REPO = Path(__file__).resolve().parent.parent

_EDGES = """
import json, grimp
g = grimp.build_graph("wayframe", include_external_packages=True)
print(json.dumps(sorted([m, i] for m in g.modules if m.startswith("wayframe")
                        for i in g.find_modules_directly_imported_by(m))))
"""


@pytest.fixture(scope="module")
def imports(tmp_path_factory: pytest.TempPathFactory) -> nx.DiGraph:
    """importer -> imported, for every module of the wayframe package (external packages as leaves)."""
    tree = tmp_path_factory.mktemp("tree") / "src"
    subprocess.run([sys.executable, str(REPO / ".ci" / "package_tree.py"), str(tree)], check=True, capture_output=True)
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run(
        [sys.executable, "-c", _EDGES], cwd=tree, env=env, check=True, capture_output=True, text=True
    ).stdout
    graph = nx.DiGraph()
    graph.add_edges_from(tuple(edge) for edge in json.loads(out))
    return graph


def test_the_graph_covers_every_layer(imports: nx.DiGraph) -> None:
    for package in ("schema", "corpus", "model", "annotate", "commands"):
        assert any(m.startswith(f"wayframe.{package}.") for m in imports), package
    # an import inside a function (run_export's) is an edge too
    assert ("wayframe.commands.dataset", "wayframe.corpus.annotation.release") in imports.edges


def test_no_import_cycle(imports: nx.DiGraph) -> None:
    own = imports.subgraph(m for m in imports if m == "wayframe" or m.startswith("wayframe."))
    cycles = [sorted(c) for c in nx.strongly_connected_components(own) if len(c) > 1]
    if cycles:
        cycle = nx.find_cycle(own.subgraph(cycles[0]))
        shown = " -> ".join([u for u, _ in cycle] + [cycle[0][0]])
        pytest.fail(f"{len(cycles)} import cycle(s), e.g. {shown}; all: {cycles}")


def _importers(imports: nx.DiGraph, external: str, below: tuple[str, ...]) -> list[str]:
    return sorted(
        m
        for m, i in imports.edges
        if (i == external or i.startswith(f"{external}.")) and any(m == p or m.startswith(f"{p}.") for p in below)
    )


def test_only_the_ui_imports_textual(imports: nx.DiGraph) -> None:
    assert "textual" in imports  # the UI does: the check below looks at real edges
    assert _importers(imports, "textual", ("wayframe.corpus", "wayframe.model", "wayframe.schema")) == []


def test_no_argparse_below_the_cli(imports: nx.DiGraph) -> None:
    assert any(m.startswith("wayframe.commands") for m in imports.predecessors("argparse"))
    below = ("wayframe.annotate", "wayframe.model", "wayframe.corpus", "wayframe.schema")
    assert _importers(imports, "argparse", below) == []
