"""Property tests of the simulator over generated grid-ish maps (random jitter, doors, rotations)."""

from __future__ import annotations

import itertools
import math

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.helpers.sim_maps import polar, transformed
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.frames import VALID_FRAMES, Frame
from wayframe.schema.pose import Pose

SETTINGS = settings(max_examples=100, deadline=None)
SWAP = {"L": "R", "R": "L", "S": "S"}


@st.composite
def grid_maps(draw: st.DrawFn) -> nx.Graph:
    """A valid map: a jittered grid of junctions joined by a random connected set of halls, some
    halls kinked in the middle (bends around the 30-degree limit), doors with rooms to either side
    of the others, rooms straight ahead or off by up to 40 degrees at some dead ends, the whole
    turned by a small random angle."""
    w, h = draw(st.integers(2, 4)), draw(st.integers(1, 3))
    jitter = st.integers(-15, 15).map(lambda v: v / 10)
    pts = {(i, j): (10.0 * i + draw(jitter), 10.0 * j + draw(jitter)) for i in range(w) for j in range(h)}
    grid = [((i, j), (i + 1, j)) for i in range(w - 1) for j in range(h)]
    grid += [((i, j), (i, j + 1)) for i in range(w) for j in range(h - 1)]
    parent = {p: p for p in pts}

    def root(p: tuple[int, int]) -> tuple[int, int]:
        while parent[p] != p:
            p = parent[p]
        return p

    kept = []
    for a, b in draw(st.permutations(grid)):  # a random spanning tree, plus some extra halls
        if root(a) != root(b):
            parent[root(a)] = root(b)
            kept.append((a, b))
        elif draw(st.booleans()):
            kept.append((a, b))

    g = nx.Graph(name="generated")
    name = {p: f"J{p[0]}{p[1]}" for p in pts}
    for p, (x, y) in pts.items():
        g.add_node(name[p], kind="junction", x=x, y=y, label="", area="A")

    def clear(x: float, y: float) -> bool:
        return all(math.hypot(x - a["x"], y - a["y"]) > 0.5 for _, a in g.nodes(data=True))

    def add_room(door: str, x: float, y: float) -> None:
        room = f"R{door}"
        g.add_node(room, kind="room", x=x, y=y, label=room, area="A")
        g.add_edge(door, room, kind="doorway")
        g.nodes[door]["kind"] = "door"

    for k, (a, b) in enumerate(sorted(kept)):
        (ax, ay), (bx, by) = pts[a], pts[b]
        d = math.degrees(math.atan2(by - ay, bx - ax))
        chain = [name[a]]
        bend = draw(st.sampled_from([None] * 8 + [20, -28, 33, -40, 60]))
        if bend is not None:  # a kink in the middle of the hall, bending the walk by `bend` degrees
            half = math.hypot(bx - ax, by - ay) / 2
            kx, ky = polar(ax + (bx - ax) / 2, ay + (by - ay) / 2, half * math.tan(math.radians(bend / 2)), d + 90)
            if clear(kx, ky):
                g.add_node(f"K{k}", kind="junction", x=kx, y=ky, label="", area="A")
                chain.append(f"K{k}")
        for t in [] if bend is not None else sorted(draw(st.sets(st.sampled_from([0.25, 0.5, 0.75]), max_size=2))):
            x, y = ax + t * (bx - ax), ay + t * (by - ay)
            rx, ry = polar(x, y, 3.0, d + draw(st.sampled_from([90, -90])))
            if clear(rx, ry):
                door = f"D{k}{int(t * 100)}"
                g.add_node(door, kind="door", x=x, y=y, label="", area="A")
                add_room(door, rx, ry)
                chain.append(door)
        chain.append(name[b])
        for u, v in zip(chain, chain[1:]):
            g.add_edge(u, v, kind="hall")

    for p in sorted(pts):
        n = name[p]
        if g.degree(n) == 1:
            g.nodes[n]["kind"] = "end"
            off = draw(st.sampled_from([None, 0, 20, -20, 33, -33, 40]))
            if off is not None:
                (m,) = g.neighbors(n)
                d = math.degrees(math.atan2(g.nodes[n]["y"] - g.nodes[m]["y"], g.nodes[n]["x"] - g.nodes[m]["x"]))
                rx, ry = polar(g.nodes[n]["x"], g.nodes[n]["y"], 3.0, d + off)
                if clear(rx, ry):
                    add_room(n, rx, ry)
    return transformed(g, rotate=draw(st.integers(-12, 12)))


@st.composite
def map_and_start(draw: st.DrawFn) -> tuple[nx.Graph, Pose]:
    g = draw(grid_maps())
    hall_nodes = sorted(n for n, k in g.nodes(data="kind") if k != "room")
    u = draw(st.sampled_from(hall_nodes))
    v = draw(st.sampled_from(sorted(m for m in g.neighbors(u) if g.edges[u, m]["kind"] == "hall")))
    d = math.degrees(math.atan2(g.nodes[v]["y"] - g.nodes[u]["y"], g.nodes[v]["x"] - g.nodes[u]["x"]))
    return g, Pose(u, d + draw(st.sampled_from([0, 0, 10, -10, 25, -29, 35, 90, 180])))


# ---- an independent, naive reading of SPEC §3 (no precomputation, no caches) -------------------


def _dir(g: nx.Graph, a: str, b: str) -> float:
    return math.degrees(math.atan2(g.nodes[b]["y"] - g.nodes[a]["y"], g.nodes[b]["x"] - g.nodes[a]["x"]))


def _dev(h: float, d: float) -> float:
    return (d - h + 180) % 360 - 180


def _best(g: nx.Graph, node: str, h: float, kind: str, skip: str | None) -> str | None:
    cands = sorted(
        (abs(_dev(h, _dir(g, node, m))), m) for m in g.neighbors(node) if g.edges[node, m]["kind"] == kind and m != skip
    )
    if not cands or cands[0][0] > 30 + 1e-6 or (len(cands) > 1 and cands[1][0] - cands[0][0] <= 1e-6):
        return None
    return cands[0][1]


def _side(t: float) -> str | None:
    return None if abs(t) < 45 - 1e-6 or abs(t) > 180 - 1e-6 else ("L" if t > 0 else "R")


def reference_step(g: nx.Graph, pose: Pose, frame: Frame) -> tuple[str, float, tuple[str, ...]] | None:
    """(node, heading, path) after `frame`, or None; the rules read straight off SPEC §3."""
    if g.nodes[pose.node]["kind"] == "room":
        return None
    nxt = _best(g, pose.node, pose.heading, "hall", None)
    if nxt is None:
        return None
    path, prev, seen = [pose.node], pose.node, {pose.node}
    found: list[tuple[str, float, tuple[str, ...]]] = []  # matching entities in walk order
    while True:
        cur, travel = nxt, _dir(g, prev, nxt)
        path.append(cur)
        seen.add(cur)
        nxt = _best(g, cur, travel, "hall", prev)
        if frame.entity == "H":
            halls = [
                (abs(_dev(travel, _dir(g, cur, m))), m)
                for m in g.neighbors(cur)
                if g.edges[cur, m]["kind"] == "hall"
                and m not in (prev, nxt)
                and _side(_dev(travel, _dir(g, cur, m))) == frame.side
            ]
            found += [(cur, _dir(g, cur, m), tuple(path)) for _, m in sorted(halls)]
        else:
            for m in g.neighbors(cur):
                if g.edges[cur, m]["kind"] == "doorway" and _side(_dev(travel, _dir(g, cur, m))) == frame.side:
                    found.append((m, _dir(g, cur, m), tuple(path) + (m,)))
        if nxt is None or nxt in seen:
            break
        prev = cur
    if frame.side == "S":
        if frame.entity == "H":
            return cur, travel, tuple(path)
        room = _best(g, cur, travel, "doorway", None)
        return None if room is None else (room, _dir(g, cur, room), tuple(path) + (room,))
    k = len(found) - 1 if frame.ordinal == "Z" else int(frame.ordinal) - 1
    return found[k] if 0 <= k < len(found) else None


def same_heading(a: float, b: float, tol: float = 1e-4) -> bool:
    return abs((a - b + 180) % 360 - 180) <= tol


# ---- properties ------------------------------------------------------------------------------


@SETTINGS
@given(map_and_start())
def test_successors_agree_with_step_and_with_the_naive_reading(case: tuple[nx.Graph, Pose]) -> None:
    g, start = case
    sim = Simulator(g)
    succ = sim.successors(start)
    for f in VALID_FRAMES:
        s = sim.step(start, f)
        ref = reference_step(g, start, f)
        assert (s is None) == (f not in succ) == (ref is None), f
        if s is not None:
            assert succ[f] == s.pose
            assert s.pose.node == ref[0] and same_heading(s.pose.heading, ref[1]) and s.path == ref[2], f
            assert s.path[0] == start.node and s.path[-1] == s.pose.node
            assert len(set(s.path)) == len(s.path)  # never revisits a node


@SETTINGS
@given(map_and_start(), st.floats(0, 360, allow_nan=False))
def test_rotating_map_and_pose_changes_no_outcome(case: tuple[nx.Graph, Pose], angle: float) -> None:
    g, start = case
    sim, rot = Simulator(g), Simulator(transformed(g, rotate=angle))
    turned = Pose(start.node, start.heading + angle)
    for f in VALID_FRAMES:
        a, b = sim.step(start, f), rot.step(turned, f)
        assert (a is None) == (b is None), f
        if a is not None:
            assert a.path == b.path and same_heading(a.pose.heading + angle, b.pose.heading), f


@SETTINGS
@given(map_and_start())
def test_mirroring_swaps_left_and_right(case: tuple[nx.Graph, Pose]) -> None:
    g, start = case
    sim, mir = Simulator(g), Simulator(transformed(g, mirror=True))
    mirrored = Pose(start.node, 180 - start.heading)
    for f in VALID_FRAMES:
        a = sim.step(start, f)
        b = mir.step(mirrored, Frame(f.action, f.entity, SWAP[f.side], f.ordinal))
        assert (a is None) == (b is None), f
        if a is not None:
            assert a.path == b.path and same_heading(180 - a.pose.heading, b.pose.heading), f


@SETTINGS
@given(map_and_start(), st.data())
def test_a_followed_sequence_is_among_the_planned_ones(case: tuple[nx.Graph, Pose], data: st.DataObject) -> None:
    g, start = case
    sim = Simulator(g)
    seq: list[Frame] = []
    pose = start
    for _ in range(data.draw(st.integers(1, 3))):
        options = sorted(sim.successors(pose))
        # mostly feasible frames (so that sequences get somewhere), sometimes any frame at all
        f = data.draw(
            st.sampled_from(options) if options and data.draw(st.integers(0, 4)) else st.sampled_from(VALID_FRAMES)
        )
        seq.append(f)
        if f not in sim.successors(pose):
            break
        pose = sim.successors(pose)[f]
    r = sim.follow(start, seq)
    if r.failed_at is None:
        assert r.poses[-1] == pose
        assert tuple(seq) in sim.plan(start, r.destination, len(seq))
    else:
        assert r.failed_at == len(seq) - 1 and r.reason and r.destination is None
        for goal in {p.node for p in r.poses} | {start.node}:
            assert tuple(seq) not in sim.plan(start, goal, len(seq))


@settings(max_examples=30, deadline=None)
@given(map_and_start())
def test_plan_equals_brute_force_over_all_sequences(case: tuple[nx.Graph, Pose]) -> None:
    g, start = case
    sim = Simulator(g)
    reached: dict[str, list[tuple[Frame, ...]]] = {}
    for n in (1, 2):
        for seq in itertools.product(VALID_FRAMES, repeat=n):
            r = sim.follow(start, seq)
            if r.destination is not None:
                reached.setdefault(r.destination, []).append(seq)
    for goal in sorted(n for n in g.nodes):
        assert sim.plan(start, goal, 2) == sorted(reached.get(goal, []), key=lambda s: (len(s), s)), goal


@SETTINGS
@given(map_and_start())
def test_pose_graph_is_closed_and_consistent_with_successors(case: tuple[nx.Graph, Pose]) -> None:
    g, start = case
    sim = Simulator(g)
    pg = sim.pose_graph(start)
    assert pg.poses[0] == start and len(set(pg.poses)) == len(pg.poses)
    assert pg.succ.shape == (len(pg.poses), len(VALID_FRAMES))
    ids = {p: i for i, p in enumerate(pg.poses)}
    for i, pose in enumerate(pg.poses):
        succ = sim.successors(pose)
        for f in VALID_FRAMES:
            j = int(pg.succ[i, f.index])
            if f in succ:
                assert j == ids[succ[f]]  # closed: every successor has an id
            else:
                assert j == -1
    reachable = {0} | {int(j) for j in pg.succ.ravel() if j >= 0}
    assert reachable == set(range(len(pg.poses)))  # nothing unreachable from the start
