"""The building map (SPEC §2): graph convention, JSON and Parquet IO, validation, the bundled floor.

A map is a plain undirected `networkx.Graph`:

- `graph.graph["name"]`: the map id (`"default"` for the bundled floor); other graph attributes
  (the default floor's `start_nodes`) travel with the map.
- node ids are strings; node attributes `kind` (`junction|end|door|room`), `x`, `y` (float metres,
  x east, y north), `label` (rooms: their room number; others `""`), `area` (the wing, every node).
- edge attribute `kind`: `hall` (between hallway points) or `doorway` (door to room).

On disk a map is either a node-link JSON file, the shape `networkx.node_link_data(graph,
edges="edges")` gives (`{"directed": false, "multigraph": false, "graph": {...}, "nodes": [{"id":
..., "kind": ..., ...}], "edges": [{"source": ..., "target": ..., "kind": ...}]}`; the older
`"links"` key is read too), or a folder holding `nodes.parquet` and `edges.parquet`
(`schema.tables.MAP_NODES`/`MAP_EDGES`; the graph attributes as JSON in the nodes file's metadata
under `wayframe.graph`). Both round trip exactly.
"""

from __future__ import annotations

import json
import math
import os
from collections import defaultdict
from collections.abc import Iterable
from functools import cache
from pathlib import Path
from typing import Any

import networkx as nx

from wayframe.corpus.store import atomic_folder, atomic_write_bytes, atomic_write_text
from wayframe.schema.errors import Problem, ValidationError, WayframeError
from wayframe.schema.kinds import EDGE_KINDS, NODE_KINDS

HALL_KINDS: frozenset[str] = frozenset({"junction", "end", "door"})
"""Node kinds that lie on a hallway (a pose may stand on them)."""
NODE_FIELDS: tuple[str, ...] = ("kind", "x", "y", "label", "area")
GRAPH_META_KEY = b"wayframe.graph"
POSITION_DECIMALS = 3
"""Positions equal to the millimetre count as the same position."""

DEFAULT_MAP_PATH = Path(__file__).parent.parent / "data" / "default_map.json"
NODES_FILE = "nodes.parquet"
EDGES_FILE = "edges.parquet"


# ---------------------------------------------------------------- queries


def hall_nodes(graph: nx.Graph) -> list[str]:
    """Hallway points (junctions, ends, doors), in graph order: where poses may stand."""
    return [n for n, k in graph.nodes(data="kind") if k in HALL_KINDS]


def room_nodes(graph: nx.Graph) -> list[str]:
    """Room nodes, in graph order."""
    return [n for n, k in graph.nodes(data="kind") if k == "room"]


def room_by_label(graph: nx.Graph, label: str) -> str:
    """The node id of the room labelled `label` (a room number such as `"214"`)."""
    wanted = str(label).strip()
    for n in room_nodes(graph):
        if str(graph.nodes[n].get("label", "")) == wanted:
            return n
    raise WayframeError(f"map {graph.graph.get('name', '?')!r}: no room labelled {wanted!r}")


def position(graph: nx.Graph, node: str) -> tuple[float, float]:
    """`(x, y)` of a node, in metres."""
    data = graph.nodes[node]
    return float(data["x"]), float(data["y"])


@cache
def _default_map() -> nx.Graph:
    return nx.freeze(load_map(DEFAULT_MAP_PATH))


def default_map() -> nx.Graph:
    """The bundled default floor (loaded once, frozen: networkx refuses changes to it)."""
    return _default_map()


# ---------------------------------------------------------------- validation


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _list(nodes: Iterable[str], limit: int = 12) -> str:
    items = sorted(map(str, nodes))
    shown = ", ".join(items[:limit])
    return shown + (f", ... ({len(items) - limit} more)" if len(items) > limit else "")


def validate_map(graph: nx.Graph, where: str = "") -> list[Problem]:
    """Every problem of `graph` against SPEC §2 and the graph convention, in a stable order.

    Checks: node kind known, coordinates present and finite numbers, positions unique, rooms
    labelled (each label on one room only), `start_nodes` (if given) on hallways, every node in an area, edge kinds known and consistent with their endpoints (hall
    edges join hallway points, doorway edges join a door to a room), every door on a hallway with
    exactly one doorway edge, every room hanging off a door, the whole map connected.
    """
    prefix = f"{where}: " if where else ""
    problems: list[Problem] = []

    def add(place: str, message: str) -> None:
        problems.append(Problem(f"{prefix}{place}", message))

    if graph.is_directed() or graph.is_multigraph():
        add("graph", "a map is a simple undirected graph")
    if not isinstance(graph.graph.get("name"), str) or not graph.graph.get("name"):
        add("graph", "missing map name (graph attribute 'name')")

    kinds: dict[str, str | None] = {}
    at: dict[tuple[float, float], list[str]] = defaultdict(list)
    for node, data in graph.nodes(data=True):
        place = f"node {node!r}"
        if not isinstance(node, str):
            add(place, f"node id must be a string, not {type(node).__name__}")
        kind = data.get("kind")
        kinds[node] = kind if kind in NODE_KINDS else None
        if kind is None:
            add(place, "missing field 'kind'")
        elif kind not in NODE_KINDS:
            add(place, f"unknown kind {kind!r} (expected one of {', '.join(NODE_KINDS)})")
        coords_ok = True
        for axis in ("x", "y"):
            if axis not in data or data[axis] is None:
                add(place, f"missing coordinate {axis!r}")
                coords_ok = False
            elif not _is_number(data[axis]):
                add(place, f"coordinate {axis!r} is not a finite number: {data[axis]!r}")
                coords_ok = False
        if coords_ok:
            at[(round(float(data["x"]), POSITION_DECIMALS), round(float(data["y"]), POSITION_DECIMALS))].append(node)
        label = data.get("label", "")
        if not isinstance(label, str):
            add(place, f"label must be a string, not {label!r}")
        elif kind == "room" and not label.strip():
            add(place, "room without a label (room number)")
        area = data.get("area")
        if not isinstance(area, str) or not area:
            add(place, "missing field 'area' (the wing used by the start-position partition)")

    for (x, y), nodes in at.items():
        if len(nodes) > 1:
            add(f"nodes {_list(nodes)}", f"share the position ({x:g}, {y:g})")
    labelled: dict[str, list[str]] = defaultdict(list)
    for node, data in graph.nodes(data=True):
        label = data.get("label")
        if data.get("kind") == "room" and isinstance(label, str) and label.strip():
            labelled[label.strip()].append(node)
    for label, rooms in labelled.items():
        if len(rooms) > 1:
            add(
                f"nodes {_list(rooms)}",
                f"rooms share the label {label!r} (a goal named by its room number would be ambiguous)",
            )
    starts = graph.graph.get("start_nodes")
    if starts is not None:
        if not isinstance(starts, list | tuple):
            add("graph", f"start_nodes must be a list of hallway nodes, not {type(starts).__name__}")
        else:
            for node in starts:
                if not isinstance(node, str) or node not in graph:
                    add("graph, start_nodes", f"{node!r} is not a node of this map")
                elif graph.nodes[node].get("kind") not in HALL_KINDS:
                    add(
                        "graph, start_nodes",
                        f"{node!r} is a {graph.nodes[node].get('kind')} node; a start pose stands on a hallway",
                    )

    doorways: dict[str, int] = defaultdict(int)
    halls: dict[str, int] = defaultdict(int)
    for u, v, data in graph.edges(data=True):
        place = f"edge {u!r}-{v!r}"
        ekind = data.get("kind")
        ku, kv = kinds.get(u), kinds.get(v)
        if u == v:
            add(place, "edge joins a node to itself")
            continue
        if ekind is None:
            add(place, "missing field 'kind'")
        elif ekind not in EDGE_KINDS:
            add(place, f"unknown edge kind {ekind!r} (expected hall or doorway)")
        elif ekind == "hall":
            rooms = [n for n, k in ((u, ku), (v, kv)) if k == "room"]
            if rooms:
                add(place, f"hall edge touches room {rooms[0]!r} (rooms hang off doors by doorway edges)")
            else:
                halls[u] += 1
                halls[v] += 1
        else:
            if {ku, kv} != {"door", "room"}:
                add(place, f"doorway edge must join a door and a room, not {ku or '?'} and {kv or '?'}")
            else:
                doorways[u] += 1
                doorways[v] += 1

    for node, kind in kinds.items():
        place = f"node {node!r}"
        if kind == "door":
            n = doorways[node]
            if n == 0:
                add(place, "door without a doorway edge to a room")
            elif n > 1:
                add(place, f"door with {n} doorway edges (exactly one allowed)")
            if halls[node] == 0:
                add(place, "door not on any hallway (no hall edge)")
        elif kind == "room":
            if doorways[node] == 0:
                add(place, "room not hanging off a door (no doorway edge)")
        elif kind in ("junction", "end") and halls[node] == 0:
            add(place, f"{kind} without a hall edge")

    if graph.number_of_nodes() == 0:
        add("graph", "the map has no nodes")
    elif not graph.is_directed() and not nx.is_connected(graph):
        parts = sorted(nx.connected_components(graph), key=lambda c: (-len(c), min(map(str, c))))
        for part in parts[1:]:
            add(f"nodes {_list(part)}", f"disconnected from the rest of the map ({len(part)} node(s))")
    return problems


def check_map(graph: nx.Graph, where: str = "") -> nx.Graph:
    """`graph` if valid, else ValidationError carrying every problem."""
    problems = validate_map(graph, where)
    if problems:
        raise ValidationError(problems, "invalid map")
    return graph


# ---------------------------------------------------------------- JSON


def _graph_from_records(
    graph_attrs: dict[str, Any],
    nodes: Iterable[tuple[str, Any, dict[str, Any]]],
    edges: Iterable[tuple[str, Any, Any, dict[str, Any]]],
) -> tuple[nx.Graph, list[Problem]]:
    """Build a graph from (place, id, attrs) and (place, source, target, attrs) records,
    collecting structural problems (ids, duplicates, dangling edges)."""
    problems: list[Problem] = []
    graph = nx.Graph()
    graph.graph.update(graph_attrs)
    for place, node, attrs in nodes:
        if node is None:
            problems.append(Problem(place, "missing field 'id'"))
            continue
        if not isinstance(node, str):
            problems.append(Problem(place, f"node id must be a string, not {node!r}"))
            continue
        if node in graph:
            problems.append(Problem(place, f"duplicate node id {node!r}"))
            continue
        clean = dict(attrs)
        for axis in ("x", "y"):
            if _is_number(clean.get(axis)):
                clean[axis] = float(clean[axis])
        graph.add_node(node, **clean)
    for place, u, v, attrs in edges:
        missing = [f for f, val in (("source", u), ("target", v)) if val is None]
        if missing:
            problems.append(Problem(place, f"missing field {missing[0]!r}"))
            continue
        unknown = [n for n in (u, v) if not isinstance(n, str) or n not in graph]
        if unknown:
            problems.append(Problem(place, f"edge {u!r}-{v!r} names unknown node {unknown[0]!r}"))
            continue
        if graph.has_edge(u, v):
            problems.append(Problem(place, f"duplicate edge {u!r}-{v!r}"))
            continue
        graph.add_edge(u, v, **attrs)
    return graph, problems


def _read_json(path: Path) -> tuple[nx.Graph, list[Problem]]:
    from wayframe.corpus.limits import loads, read_capped

    data = loads(read_capped(path, "map", "WAYFRAME_MAX_MAP_BYTES"), str(path))  # bounded size and depth
    if not isinstance(data, dict):
        raise WayframeError(f"{path}: expected a JSON object with 'nodes' and 'edges', got {type(data).__name__}")
    if data.get("directed"):
        raise WayframeError(f"{path}: 'directed' is true, but a map is an undirected graph")
    if data.get("multigraph"):
        raise WayframeError(f"{path}: 'multigraph' is true, but a map is a simple graph")
    edge_key = "edges" if "edges" in data or "links" not in data else "links"
    for key in ("nodes", edge_key):
        if key not in data:
            raise WayframeError(f"{path}: missing field {key!r}")
        if not isinstance(data[key], list):
            raise WayframeError(f"{path}: field {key!r} must be a list, got {type(data[key]).__name__}")
    graph_attrs = data.get("graph", {})
    if not isinstance(graph_attrs, dict):
        raise WayframeError(f"{path}: field 'graph' must be an object, got {type(graph_attrs).__name__}")
    graph_attrs = dict(graph_attrs)
    graph_attrs.setdefault("name", path.stem)
    problems: list[Problem] = []

    def node_records() -> Iterable[tuple[str, Any, dict[str, Any]]]:
        for i, item in enumerate(data["nodes"]):
            place = f"{path}: nodes[{i}]"
            if not isinstance(item, dict):
                problems.append(Problem(place, f"expected an object, got {type(item).__name__}"))
                continue
            attrs = {k: v for k, v in item.items() if k != "id"}
            yield f"{place} (id {item.get('id')!r})" if "id" in item else place, item.get("id"), attrs

    def edge_records() -> Iterable[tuple[str, Any, Any, dict[str, Any]]]:
        for i, item in enumerate(data[edge_key]):
            place = f"{path}: {edge_key}[{i}]"
            if not isinstance(item, dict):
                problems.append(Problem(place, f"expected an object, got {type(item).__name__}"))
                continue
            attrs = {k: v for k, v in item.items() if k not in ("source", "target")}
            yield place, item.get("source"), item.get("target"), attrs

    graph, more = _graph_from_records(graph_attrs, node_records(), edge_records())
    return graph, problems + more


def map_to_json(graph: nx.Graph) -> str:
    """Node-link JSON, one node or edge per line, in graph order (deterministic, diff-friendly)."""
    data = nx.node_link_data(graph, edges="edges")
    data["nodes"] = [{"id": item["id"], **{k: v for k, v in item.items() if k != "id"}} for item in data["nodes"]]
    head = {k: data[k] for k in ("directed", "multigraph", "graph")}
    lines = ["{"]
    lines += [f"  {json.dumps(k)}: {json.dumps(v, ensure_ascii=False)}," for k, v in head.items()]
    for key in ("nodes", "edges"):
        items = [f"    {json.dumps(item, ensure_ascii=False)}" for item in data[key]]
        lines.append(f'  "{key}": [')
        lines.append(",\n".join(items))
        lines.append("  ]," if key == "nodes" else "  ]")
    lines.append("}")
    return "\n".join(line for line in lines if line) + "\n"


# ---------------------------------------------------------------- Parquet


def _read_parquet(folder: Path) -> tuple[nx.Graph, list[Problem]]:
    import pyarrow.parquet as pq

    from wayframe.corpus.store import open_table

    rows = {}
    for name, table_name in ((NODES_FILE, "map_nodes"), (EDGES_FILE, "map_edges")):
        file = folder / name
        if not file.is_file():
            raise WayframeError(f"{folder}: a map folder needs {NODES_FILE} and {EDGES_FILE}; {name} is missing")
        table, problems = open_table(file, table_name)
        if problems or table is None:
            raise ValidationError(problems or [Problem(str(file), "cannot be read")], "unreadable map")
        rows[name] = table.to_pylist()
    nodes_file, edges_file = folder / NODES_FILE, folder / EDGES_FILE
    meta = (pq.read_schema(nodes_file).metadata or {}).get(GRAPH_META_KEY)
    try:
        graph_attrs = json.loads(meta) if meta else {}
    except json.JSONDecodeError as err:
        raise WayframeError(f"{nodes_file}: metadata wayframe.graph is not valid JSON ({err.msg})") from None
    if not isinstance(graph_attrs, dict):
        raise WayframeError(f"{nodes_file}: metadata wayframe.graph must be a JSON object")
    ids = {r["map_id"] for r in rows[NODES_FILE] + rows[EDGES_FILE] if r["map_id"] is not None}
    if len(ids) > 1:
        raise WayframeError(f"{folder}: rows of several maps ({_list(ids)}); a map folder holds one map")
    if ids and "name" not in graph_attrs:
        graph_attrs["name"] = next(iter(ids))
    graph_attrs.setdefault("name", folder.name)

    def node_records() -> Iterable[tuple[str, Any, dict[str, Any]]]:
        for i, row in enumerate(rows[NODES_FILE]):
            attrs = {f: row[f] for f in NODE_FIELDS if row[f] is not None}
            yield f"{nodes_file} row {i}", row["id"], attrs

    def edge_records() -> Iterable[tuple[str, Any, Any, dict[str, Any]]]:
        for i, row in enumerate(rows[EDGES_FILE]):
            attrs = {"kind": row["kind"]} if row["kind"] is not None else {}
            yield f"{edges_file} row {i}", row["source"], row["target"], attrs

    return _graph_from_records(graph_attrs, node_records(), edge_records())


def _parquet_payloads(graph: nx.Graph, folder: Path) -> dict[str, bytes]:
    """The bytes of nodes.parquet and edges.parquet; graph attributes go in the nodes file metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from wayframe.corpus.store import conform
    from wayframe.schema.tables import MAP_EDGES, MAP_NODES

    map_id = str(graph.graph.get("name", folder.name))
    nodes: dict[str, list[Any]] = {f.name: [] for f in MAP_NODES}
    for n, data in graph.nodes(data=True):
        nodes["map_id"].append(map_id)
        nodes["id"].append(n)
        for f in NODE_FIELDS:
            nodes[f].append(data.get(f, "" if f == "label" else None))
    edges: dict[str, list[Any]] = {f.name: [] for f in MAP_EDGES}
    for u, v, kind in graph.edges(data="kind"):
        for col, val in zip(("map_id", "source", "target", "kind"), (map_id, u, v, kind)):
            edges[col].append(val)
    out = {}
    for name, columns, table_name in ((NODES_FILE, nodes, "map_nodes"), (EDGES_FILE, edges, "map_edges")):
        table = conform(pa.table(columns), table_name)
        if name == NODES_FILE:
            meta = {**table.schema.metadata, GRAPH_META_KEY: json.dumps(graph.graph, sort_keys=True).encode()}
            table = table.replace_schema_metadata(meta)
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink, compression="zstd")
        out[name] = sink.getvalue().to_pybytes()
    return out


# ---------------------------------------------------------------- load / save


def load_map(path: str | os.PathLike[str], *, validate: bool = True) -> nx.Graph:
    """Read a map: a node-link `.json` file or a folder with `nodes.parquet` and `edges.parquet`.

    A malformed file raises WayframeError naming the file and the problem; with `validate` (the
    default) a map that breaks SPEC §2 raises ValidationError carrying every problem.
    """
    p = Path(path)
    if not p.exists():
        raise WayframeError(f"{p}: no such map file or folder")
    if p.is_file() and p.suffix.lower() == ".parquet":
        raise WayframeError(f"{p}: a Parquet map is a folder holding {NODES_FILE} and {EDGES_FILE}; name the folder")
    graph, problems = _read_parquet(p) if p.is_dir() else _read_json(p)
    if problems:
        raise ValidationError(problems, "malformed map")
    if validate:
        check_map(graph, str(p))
    return graph


def save_map(graph: nx.Graph, path: str | os.PathLike[str]) -> Path:
    """Write `graph` atomically: node-link JSON when `path` ends in `.json`, else a Parquet folder.
    Refuses (writes nothing) when the map is invalid."""
    p = Path(path)
    check_map(graph, str(p))
    if p.suffix.lower() == ".json":
        p.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(p, map_to_json(graph))
        return p
    payloads = _parquet_payloads(graph, p)
    if p.exists():
        if not p.is_dir():
            raise WayframeError(f"{p}: exists and is not a folder; a Parquet map is a folder (or name a .json file)")
        other = sorted(f.name for f in p.iterdir() if f.name not in payloads)
        if other:
            raise WayframeError(f"{p}: folder holds other files ({_list(other, 3)}); refusing to replace it")
    p.parent.mkdir(parents=True, exist_ok=True)
    with atomic_folder(p, replace=True) as build:
        for name, data in payloads.items():
            atomic_write_bytes(build / name, data)
    return p
