"""Simulator speed: successors() calls per second cold and cached, and pose_graph build time.

Maps: a generated jittered grid (deterministic, seed 0) and the default floor when
`corpus.floor.default_map` exists. Poses: every hallway node facing along each of its halls, plus
every pose reachable from them (the closure decoders query). Figures are ratios against references
measured in the same run: a plain `dict` lookup of the same poses (the floor for a cached call)
and cold successors() over the same poses (for the pose-graph build).
Run: `.venv/bin/python bench/bench_simulator.py [GRID_WIDTH]`.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable

import networkx as nx
import numpy as np

from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.pose import Pose


def grid_map(width: int, height: int, seed: int = 0) -> nx.Graph:
    """A jittered width x height grid of junctions, ~80% of grid halls, doors on both sides."""
    rng = np.random.default_rng(seed)
    g = nx.Graph(name=f"grid{width}x{height}")
    pos = {
        (i, j): (20.0 * i + rng.uniform(-1, 1), 20.0 * j + rng.uniform(-1, 1))
        for i in range(width)
        for j in range(height)
    }
    for (i, j), (x, y) in pos.items():
        g.add_node(f"J{i}_{j}", kind="junction", x=x, y=y, label="", area="A")
    pairs = [((i, j), (i + 1, j)) for i in range(width - 1) for j in range(height)]
    pairs += [((i, j), (i, j + 1)) for i in range(width) for j in range(height - 1)]
    tree = nx.minimum_spanning_tree(nx.Graph([(a, b, {"weight": rng.random()}) for a, b in pairs]))
    for k, (a, b) in enumerate(pairs):
        if not tree.has_edge(a, b) and rng.random() > 0.6:
            continue
        (ax, ay), (bx, by) = pos[a], pos[b]
        d = math.atan2(by - ay, bx - ax)
        chain = [f"J{a[0]}_{a[1]}"]
        for t in (0.2, 0.4, 0.6, 0.8):
            if rng.random() < 0.6:
                x, y = ax + t * (bx - ax), ay + t * (by - ay)
                side = 1 if rng.random() < 0.5 else -1
                door, room = f"D{k}_{int(t * 10)}", f"R{k}_{int(t * 10)}"
                g.add_node(door, kind="door", x=x, y=y, label="", area="A")
                g.add_node(
                    room, kind="room", x=x - side * 3 * math.sin(d), y=y + side * 3 * math.cos(d), label=room, area="A"
                )
                g.add_edge(door, room, kind="doorway")
                chain.append(door)
        chain.append(f"J{b[0]}_{b[1]}")
        nx.add_path(g, chain, kind="hall")
    for n in list(g.nodes):
        if g.nodes[n]["kind"] == "junction" and g.degree(n) == 1:
            g.nodes[n]["kind"] = "end"
    return g


def start_poses(graph: nx.Graph) -> list[Pose]:
    out = []
    for u, v, kind in graph.edges(data="kind"):
        if kind == "hall":
            for a, b in ((u, v), (v, u)):
                pa, pb = graph.nodes[a], graph.nodes[b]
                out.append(Pose(a, math.degrees(math.atan2(pb["y"] - pa["y"], pb["x"] - pa["x"]))))
    return sorted(out, key=str)


def measure(name: str, graph: nx.Graph) -> None:
    starts = start_poses(graph)
    closure: set[Pose] = set()
    probe = Simulator(graph)
    for s in starts:
        closure.update(probe.pose_graph(s).poses)
    poses = sorted(closure, key=str)

    cold = best_of(3, lambda: _calls(Simulator(graph), poses, 1))
    sim = Simulator(graph)
    _calls(sim, poses, 1)
    reps = max(1, 200_000 // len(poses))
    cached = best_of(3, lambda: _calls(sim, poses, reps)) / reps
    table = {p: sim.successors(p) for p in poses}
    plain = best_of(3, lambda: _lookups(table, poses, reps)) / reps

    def build_all() -> float:
        fresh = Simulator(graph)
        t0 = time.perf_counter()
        for s in starts:
            fresh.pose_graph(s)
        return time.perf_counter() - t0

    def build_first() -> float:
        fresh = Simulator(graph)
        t0 = time.perf_counter()
        fresh.pose_graph(starts[0])
        return time.perf_counter() - t0

    build = best_of(3, build_all)
    first = best_of(3, build_first)
    sizes = [len(sim.pose_graph(s).poses) for s in starts]
    again = best_of(3, lambda: _graphs(sim, starts)) / len(starts)

    n = len(poses)
    per_pose = build / sum(sizes)
    print(f"== {name}: {graph.number_of_nodes()} nodes, {len(starts)} start poses, {n} distinct poses in their closure")
    print(f"successors cold    {n / cold:12,.0f} calls/s")
    print(
        f"successors cached  {n / cached:12,.0f} calls/s   ({cold / cached:,.0f}x cold; {cached / plain:.1f}x the time of a plain dict lookup)"
    )
    print(
        f"pose_graph build   {1000 * build / len(starts):12.2f} ms per start over all starts in turn (mean {np.mean(sizes):.0f} poses, max {max(sizes)}), "
        f"{per_pose / cached * n:.1f}x a cached successors() call per pose"
    )
    print(
        f"pose_graph first   {1000 * first:12.2f} ms (fresh simulator, every successors() call cold); cached lookup {1e6 * again:.2f} us"
    )


def best_of(k: int, fn: Callable[[], float]) -> float:
    """The fastest of k runs (the machine is shared: the minimum is the least disturbed)."""
    return min(fn() for _ in range(k))


def _calls(sim: Simulator, poses: list[Pose], reps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(reps):
        for p in poses:
            sim.successors(p)
    return time.perf_counter() - t0


def _lookups(table: dict[Pose, object], poses: list[Pose], reps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(reps):
        for p in poses:
            table[p]
    return time.perf_counter() - t0


def _graphs(sim: Simulator, starts: list[Pose]) -> float:
    t0 = time.perf_counter()
    for s in starts:
        sim.pose_graph(s)
    return time.perf_counter() - t0


def main() -> None:
    width = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    measure(f"generated grid {width}x{max(2, width * 2 // 3)}", grid_map(width, max(2, width * 2 // 3)))
    try:
        from wayframe.corpus.world.floor import default_map
    except ImportError:
        return
    measure("default floor", default_map())


if __name__ == "__main__":
    main()
