"""A floor from GeoJSON that follows OpenStreetMap's Simple Indoor Tagging (docs/maps.md, "OpenStreetMap").

Read: corridor ways (`indoor=corridor` or `highway=corridor` on a LineString) as halls; `door=*`
points (not `door=no`) as doors, snapped onto the nearest corridor; `indoor=room` polygons as rooms,
labelled by `ref` (else `name`), each door joined to the room polygon that contains or touches it;
`building:part` polygons with a `name` (else `ref`) as areas; `level` to pick one floor. Tags are
read from a feature's `properties`, or from `properties.tags` as osmtogeojson writes them.

Geometry is done with shapely in metres: lon/lat are projected with a local equirectangular
projection about the mean of the kept features' coordinates (x east, y north; good to well under
a centimetre per 100 m at building scale). Corridor ways are noded where they cross or share a
point; where three or more hall pieces meet is a junction, where a corridor stops an end, a corner
on a way a junction too (a bend of under `STRAIGHT` degrees is merged away).
"""

from __future__ import annotations

import json
import math
import os
import re
from collections import Counter, defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import networkx as nx

from wayframe.corpus.world.floor import check_map
from wayframe.schema.errors import Problem, ValidationError, WayframeError

EARTH_RADIUS = 6_371_008.8
"""Mean Earth radius in metres (IUGG)."""
SNAP = 3.0
"""A door further than this (metres) from every corridor is ignored: it does not open on a hall."""
TOUCH = 0.5
"""A door within this distance (metres) of a room polygon opens into that room."""
ROOM_OFFSET = 2.5
"""The room node stands this far from its (first) door, square to the hall on the room's side."""
STRAIGHT = 10.0
"""A corner of a corridor way turning less than this (degrees) is not a node of the map."""
DEFAULT_AREA = "A"


@dataclass(frozen=True)
class OsmFloor:
    """The imported map and a note on each kind of feature that was left out (and how many)."""

    graph: nx.Graph
    ignored: tuple[str, ...]


def _tags(feature: dict[str, Any]) -> dict[str, Any]:
    props = feature.get("properties") or {}
    if isinstance(props.get("tags"), dict):
        return {**props, **props["tags"]}
    return dict(props)


def levels_of(value: Any) -> frozenset[float]:
    """The levels a `level` tag names: `1`, `0;1`, `-1`, `0-2` (a range of whole levels), `0.5`."""
    out: set[float] = set()
    for part in str(value).split(";"):
        part = part.strip()
        m = re.fullmatch(r"(-?\d+)-(-?\d+)", part)
        if m:
            lo, hi = sorted((int(m[1]), int(m[2])))
            out.update(float(v) for v in range(lo, hi + 1))
        elif part:
            try:
                out.add(float(part))
            except ValueError:
                continue
    return frozenset(out)


def _level_text(v: float) -> str:
    return f"{v:g}"


def read_osm(path: str | os.PathLike[str], *, level: str | None = None, name: str | None = None) -> OsmFloor:
    """The floor in the GeoJSON file at `path` (one `level`, needed when it holds several).

    Raises WayframeError for an unreadable file, ValidationError listing every problem otherwise."""
    import shapely
    from shapely.geometry import Point, shape

    from wayframe.corpus.limits import loads, read_capped

    p = Path(path)
    try:
        data = loads(read_capped(p, "", "WAYFRAME_MAX_MAP_BYTES"), str(p))
    except FileNotFoundError:
        raise WayframeError(f"{p}: no such file") from None
    except UnicodeDecodeError as err:
        raise WayframeError(f"{p}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    except json.JSONDecodeError as err:
        raise WayframeError(f"{p}: bad JSON at line {err.lineno}, column {err.colno}: {err.msg}") from None
    if (
        not isinstance(data, dict)
        or data.get("type") != "FeatureCollection"
        or not isinstance(data.get("features"), list)
    ):
        raise WayframeError(f"{p}: expected a GeoJSON FeatureCollection")
    problems: list[Problem] = []
    ignored: Counter[str] = Counter()

    # ---- pick the features of one level
    features = []
    for i, feature in enumerate(data["features"]):
        place = f"{p}: features[{i}]"
        if not isinstance(feature, dict) or not isinstance(feature.get("geometry"), dict):
            problems.append(Problem(place, "not a GeoJSON feature with a geometry"))
            continue
        tags = _tags(feature)
        fid = feature.get("id", tags.get("@id", tags.get("id")))
        if fid is not None:
            place += f" ({fid})"
        try:
            geom = shape(feature["geometry"])
        except Exception as err:  # shapely raises several types for bad coordinates
            problems.append(Problem(place, f"bad geometry: {err}"))
            continue
        features.append((place, tags, geom))
    all_levels = {lv for _, tags, _ in features if "level" in tags for lv in levels_of(tags["level"])}
    if level is not None:
        wanted = levels_of(level)
        if len(wanted) != 1:
            raise WayframeError(f"--level {level!r}: name one level, e.g. 0 or 1")
        if not wanted <= all_levels:
            shown = ", ".join(map(_level_text, sorted(all_levels))) or "none"
            raise WayframeError(f"{p}: no feature on level {level} (levels: {shown})")
    elif len(all_levels) > 1:
        shown = ", ".join(map(_level_text, sorted(all_levels)))
        raise WayframeError(f"{p}: features on several levels ({shown}); choose one with --level")
    else:
        wanted = frozenset(all_levels)
    kept = []
    for place, tags, geom in features:
        if all_levels and ("level" not in tags or not levels_of(tags["level"]) & wanted):
            ignored["features on another level or without a level"] += 1
            continue
        kept.append((place, tags, geom))
    if not kept:
        raise WayframeError(f"{p}: no features to import")

    # ---- project to metres about the mean coordinate
    coords = [c for _, _, g in kept for c in shapely.get_coordinates(g).tolist()]
    lon0 = sum(c[0] for c in coords) / len(coords)
    lat0 = sum(c[1] for c in coords) / len(coords)
    kx = EARTH_RADIUS * math.radians(1.0) * math.cos(math.radians(lat0))
    ky = EARTH_RADIUS * math.radians(1.0)

    def metres(lonlat: Any) -> Any:
        return (lonlat - (lon0, lat0)) * (kx, ky)

    corridors, doors, rooms, parts = [], [], [], []
    for place, tags, geom in kept:
        g = shapely.transform(geom, metres)
        kind = geom.geom_type
        if kind in ("LineString", "MultiLineString") and (
            tags.get("indoor") == "corridor" or tags.get("highway") == "corridor"
        ):
            corridors.append(g)
        elif kind == "Point" and "door" in tags and tags["door"] != "no":
            doors.append((place, tags, g))
        elif kind in ("Polygon", "MultiPolygon") and tags.get("indoor") == "room":
            label = str(tags.get("ref") or tags.get("name") or "").strip()
            if not label:
                problems.append(Problem(place, "indoor=room without ref (or name): a room needs its number"))
            else:
                rooms.append((place, label, g))
        elif kind in ("Polygon", "MultiPolygon") and tags.get("building:part", "no") != "no":
            label = str(tags.get("name") or tags.get("ref") or "").strip()
            if label:
                parts.append((label, g))
            else:
                ignored["building:part without name or ref"] += 1
        elif kind == "Point" and tags.get("door") == "no":
            ignored["door=no points"] += 1
        elif kind in ("Polygon", "MultiPolygon") and tags.get("indoor") == "corridor":
            ignored["corridor areas (the corridor ways are the halls)"] += 1
        else:
            ignored[f"other features ({kind})"] += 1
    if not corridors:
        raise WayframeError(f"{p}: no corridor ways (indoor=corridor or highway=corridor on a LineString)")
    labels = Counter(label for _, label, _ in rooms)
    for place, label, _ in rooms:
        if labels[label] > 1:
            problems.append(Problem(place, f"room ref {label!r} is used by {labels[label]} rooms"))

    # ---- the hall network: corridor vertices, noded where ways meet or cross
    def key(x: float, y: float) -> tuple[float, float]:
        return (round(x, 3) + 0.0, round(y, 3) + 0.0)

    net = nx.Graph()
    noded = shapely.union_all(corridors)
    for line in getattr(noded, "geoms", [noded]):
        pts = [key(x, y) for x, y in line.coords]
        for a, b in zip(pts, pts[1:]):
            if a != b:
                net.add_edge(a, b)
    segments = [(a, b) for a, b in net.edges]
    tree = shapely.STRtree([shapely.LineString([a, b]) for a, b in segments])

    door_at: dict[tuple[float, float], tuple[str, Any]] = {}
    for place, _, pt in doors:
        i = int(tree.query_nearest(pt)[0])
        a, b = segments[i]
        seg = shapely.LineString([a, b])
        dist = seg.distance(pt)
        if dist > SNAP:
            ignored[f"doors more than {SNAP:g} m from every corridor"] += 1
            continue
        q = seg.interpolate(seg.project(pt))
        spot = key(q.x, q.y)
        for end in (a, b):
            if math.dist(spot, end) < 0.01:
                spot = end
        if spot in door_at:
            problems.append(Problem(place, f"door at the same corridor spot as {door_at[spot][0]}"))
            continue
        if spot not in (a, b):
            net.remove_edge(a, b)
            net.add_edge(a, spot)
            net.add_edge(spot, b)
            segments[i] = (a, spot)
            segments.append((spot, b))
            tree = shapely.STRtree([shapely.LineString([u, v]) for u, v in segments])
        elif net.degree(spot) > 2:
            problems.append(Problem(place, "door on a corridor junction (a door node lies on one hall)"))
            continue
        door_at[spot] = (place, pt)

    # merge corners of a way that barely turn (not doors)
    for n in sorted(list(net.nodes)):
        if n in door_at or net.degree(n) != 2:
            continue
        u, v = list(net[n])
        turn = abs(
            (math.degrees(math.atan2(v[1] - n[1], v[0] - n[0]) - math.atan2(n[1] - u[1], n[0] - u[0])) + 180) % 360
            - 180
        )
        if turn < STRAIGHT and not net.has_edge(u, v):
            net.remove_node(n)
            net.add_edge(u, v)

    # ---- ids: junctions and ends in reading order (north to south, west to east)
    graph = nx.Graph(name=name or p.stem.removesuffix(".geojson"))
    order = sorted(net.nodes, key=lambda n: (-n[1], n[0]))
    ids: dict[tuple[float, float], str] = {}
    counts: Counter[str] = Counter()
    for n in order:
        if n in door_at:
            continue
        kind = "end" if net.degree(n) == 1 else "junction"
        counts[kind] += 1
        ids[n] = f"{'E' if kind == 'end' else 'J'}{counts[kind]}"
        graph.add_node(ids[n], kind=kind, x=n[0], y=n[1], label="")

    # ---- doors and their rooms
    room_node: dict[str, str] = {}
    door_count: Counter[str] = Counter()
    for spot in sorted(door_at, key=lambda n: (-n[1], n[0])):
        place, pt = door_at[spot]
        near = sorted((poly.distance(pt), label, poly) for _, label, poly in rooms if poly.distance(pt) <= TOUCH)
        if not near:
            ignored["doors that touch no room (e.g. to stairs or outside)"] += 1
            # the spot stays a plain hall point
            kind = "end" if net.degree(spot) == 1 else "junction"
            counts[kind] += 1
            ids[spot] = f"{'E' if kind == 'end' else 'J'}{counts[kind]}"
            graph.add_node(ids[spot], kind=kind, x=spot[0], y=spot[1], label="")
            continue
        if len(near) > 1 and near[1][0] - near[0][0] < 1e-6:
            problems.append(
                Problem(place, f"door touches rooms {near[0][1]} and {near[1][1]}; a door opens into one room")
            )
            continue
        _, label, poly = near[0]
        door_count[label] += 1
        door = f"D{label}" + ("" if door_count[label] == 1 else f"-{door_count[label]}")
        ids[spot] = door
        graph.add_node(door, kind="door", x=spot[0], y=spot[1], label="")
        if label not in room_node:
            rx, ry = _room_spot(net, spot, poly.representative_point())
            room_node[label] = f"R{label}"
            graph.add_node(f"R{label}", kind="room", x=round(rx, 3) + 0.0, y=round(ry, 3) + 0.0, label=label)
        graph.add_edge(door, room_node[label], kind="doorway")
    for u, v in net.edges:
        if u in ids and v in ids:
            graph.add_edge(ids[u], ids[v], kind="hall")
    doorless = [label for _, label, _ in rooms if label not in room_node]
    if doorless:
        ignored["rooms with no door on a corridor"] += len(doorless)

    # ---- areas
    for _, d in graph.nodes(data=True):
        d["area"] = _area(Point(d["x"], d["y"]), parts)
    graph.graph["start_nodes"] = [n for n, k in graph.nodes(data="kind") if k in ("junction", "end")]
    if problems:
        raise ValidationError(problems, "invalid OpenStreetMap floor")
    check_map(graph, str(p))
    notes = tuple(f"{n} {what}" for what, n in sorted(ignored.items()))
    return OsmFloor(graph, notes)


def _room_spot(net: nx.Graph, spot: tuple[float, float], inside: Any) -> tuple[float, float]:
    """Where a room node stands: `ROOM_OFFSET` from its door, straight on at a corridor's end when the
    room lies ahead, else square to the hall on the room's side (so the simulator sees it clearly)."""
    x, y = spot
    rx, ry = inside.x - x, inside.y - y
    nbrs = list(net[spot])
    if len(nbrs) == 1:
        ax, ay = x - nbrs[0][0], y - nbrs[0][1]  # the way on, past the corridor's end
    else:
        ax, ay = nbrs[1][0] - nbrs[0][0], nbrs[1][1] - nbrs[0][1]
    length = math.hypot(ax, ay)
    ux, uy = ax / length, ay / length
    if len(nbrs) == 1 and rx * ux + ry * uy >= math.cos(math.radians(60)) * math.hypot(rx, ry):
        return x + ROOM_OFFSET * ux, y + ROOM_OFFSET * uy
    nx_, ny_ = (-uy, ux) if ux * ry - uy * rx >= 0 else (uy, -ux)
    return x + ROOM_OFFSET * nx_, y + ROOM_OFFSET * ny_


def _area(pt: Any, parts: list[tuple[str, Any]]) -> str:
    """The name of the building part holding `pt` (the nearest when none does)."""
    if not parts:
        return DEFAULT_AREA
    by_distance: dict[float, list[str]] = defaultdict(list)
    for label, poly in parts:
        by_distance[poly.distance(pt)].append(label)
    return sorted(by_distance[min(by_distance)])[0]


__all__ = ["OsmFloor", "levels_of", "read_osm"]
