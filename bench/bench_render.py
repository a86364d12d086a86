"""Map rendering speed: the UI redraws the map and route on every edit.

Figures, on the default floor, per size (100x40 and 60x24):
- cold: building the static layer (halls, doors, labels) for a fresh graph object, once per size;
- warm: a cached render with pose, a two-frame route and the goal overlaid (what each UI edit costs);
- reference: `"\\n".join` of the cached lines alone (copying the picture, the floor for any overlay).
Then building 2 (170 m) in the UI's map pane (57x25): the whole floor fitted, the automatic view of
a route (`auto_view`), and a zoom or pan step, which draws a new viewport's static layer (cold).
Ratios are against the reference measured in the same run.
Run: `.venv/bin/python bench/bench_render.py`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from wayframe.corpus.world.floor import DEFAULT_MAP_PATH, default_map, load_map
from wayframe.corpus.world.render import auto_view, panned, render_map, zoomed
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose


def per_call(fn: Callable[[], object], min_seconds: float = 0.3) -> float:
    """Seconds per call, best of three rounds of at least `min_seconds` each."""
    best = float("inf")
    for _ in range(3):
        n, start = 0, time.perf_counter()
        while True:
            fn()
            n += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_seconds:
                break
        best = min(best, elapsed / n)
    return best


def main() -> None:
    graph = default_map()
    start = Pose("J2", 0)
    result = Simulator(graph).follow(start, [Frame.parse("GHL2"), Frame.parse("EDR2")])
    route = [n for i, path in enumerate(result.paths) for n in (path if i == 0 else path[1:])]
    print(
        f"default floor: {graph.number_of_nodes()} nodes, {graph.number_of_edges()} edges; route of {len(route)} nodes"
    )
    for width, height in ((100, 40), (60, 24)):
        fresh = [load_map(DEFAULT_MAP_PATH) for _ in range(5)]
        t0 = time.perf_counter()
        for g in fresh:
            render_map(g, width=width, height=height)
        cold = (time.perf_counter() - t0) / len(fresh)
        warm = per_call(
            lambda width=width, height=height: render_map(
                graph, width=width, height=height, pose=start, route=route, goal=result.destination
            )
        )
        lines = render_map(graph, width=width, height=height).lines
        reference = per_call(lambda lines=lines: "\n".join(lines))
        print(
            f"{width}x{height}: cold {cold * 1e3:.2f} ms, warm {warm * 1e3:.3f} ms, reference join {reference * 1e6:.1f} us; "
            f"warm/reference {warm / reference:.0f}x, cold/warm {cold / warm:.0f}x"
        )
    building2(reference)


def building2(reference: float) -> None:
    """Building 2 in the UI's map pane: fitted, the route's view, and zoom / pan steps (new layers)."""
    path = Path(DEFAULT_MAP_PATH).with_name("building2_map.json")
    graph = load_map(path)
    start = Pose("J11", 0)
    result = Simulator(graph).follow(start, [Frame.parse("GHL1"), Frame.parse("EDL2")])
    route = [n for i, path in enumerate(result.paths) for n in (path if i == 0 else path[1:])]
    width, height = 57, 25
    view = auto_view(graph, [*route, start.node], width, height)
    assert view is not None
    print(
        f"building 2: {graph.number_of_nodes()} nodes; the pane's view of a {len(route)}-node route: {view.scale:g} m per cell"
    )

    def draw(v: object) -> None:
        render_map(graph, width=width, height=height, pose=start, route=route, goal=result.destination, view=v)

    for name, v in (("fitted", None), ("route view", view)):
        t0 = time.perf_counter()
        draw(v)
        cold = time.perf_counter() - t0
        warm = per_call(lambda v=v: draw(v))
        print(f"  {name}: cold {cold * 1e3:.2f} ms, warm {warm * 1e3:.3f} ms; warm/reference {warm / reference:.0f}x")
    steps = []
    current = view
    for k in range(8):  # zoom in, out, pan: every step a viewport not drawn before
        current = zoomed(graph, current, 1 if k % 4 == 0 else -1 if k % 4 == 1 else 0, width, height) or view
        current = panned(graph, current, 1 if k % 2 else -1, 0, width, height) or view
        t0 = time.perf_counter()
        draw(current)
        steps.append(time.perf_counter() - t0)
    mean = sum(steps) / len(steps)
    print(
        f"  a zoom or pan step (new layer): {mean * 1e3:.2f} ms mean of {len(steps)}; /reference {mean / reference:.0f}x"
    )


if __name__ == "__main__":
    main()
