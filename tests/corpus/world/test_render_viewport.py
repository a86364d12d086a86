"""Viewports of wayframe.corpus.world.render: scale and centre, cropping, diagonals drawn connected at
any scale, labels left out rather than overlapping, the UI's default view, zooming and panning."""

from __future__ import annotations

import re
from pathlib import Path

import networkx as nx
import pytest

from wayframe.cli import main
from wayframe.corpus.world.floor import default_map, load_map
from wayframe.corpus.world.render import (
    MIN_SCALE,
    Viewport,
    auto_view,
    fit_scale,
    floor_bounds,
    legible_scale,
    panned,
    render_map,
    view_around,
    zoomed,
)
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose

BUILDING2 = Path(__file__).parents[3] / "corpus" / "data" / "building2_map.json"
LINE = set("─│/\\┌┐└┘├┤┬┴┼•")


@pytest.fixture(scope="module")
def b2() -> nx.Graph:
    return load_map(BUILDING2)


def route_of(g: nx.Graph, pose: Pose, frames: str) -> list[str]:
    result = Simulator(g).follow(pose, [Frame.parse(f) for f in frames.split(",")])
    route: list[str] = []
    for path in result.paths:
        route.extend(path if not route else path[1:])
    return route


def test_scale_and_centre_place_nodes(b2: nx.Graph) -> None:
    j6 = b2.nodes["J6"]
    m = render_map(b2, width=41, height=21, view=Viewport(1.0, (j6["x"], j6["y"])))
    assert m.cells["J6"] == (10, 20)
    for n, (r, c) in m.cells.items():  # one metre per cell across and down, y up the screen
        assert abs(c - (20 + b2.nodes[n]["x"] - j6["x"])) <= 0.5 + 1e-9
        assert abs(r - (10 - (b2.nodes[n]["y"] - j6["y"]))) <= 0.5 + 1e-9
    # a 170 m floor at 1 m per cell does not fit 41 columns: the nodes outside are not drawn
    assert "J1" not in m.cells and len(m.cells) < b2.number_of_nodes() / 2
    assert len(m.lines) == 21 and {len(line) for line in m.lines} == {41}


def test_out_of_range_scale_is_refused(b2: nx.Graph) -> None:
    with pytest.raises(WayframeError, match="metres per"):
        render_map(b2, view=Viewport(MIN_SCALE / 2, (0.0, 0.0)))


def hall_paths(g: nx.Graph, m) -> list[list[tuple[int, int]]]:
    """The cells of each hall edge whose two ends are on screen, ends included (Bresenham, as drawn)."""
    from wayframe.corpus.world.render import _line

    return [
        [m.cells[u], *_line(m.cells[u], m.cells[v]), m.cells[v]]
        for u, v, kind in g.edges(data="kind")
        if kind == "hall" and u in m.cells and v in m.cells
    ]


VIEWS = [None, 0.5, 1.0, 1.7, 3.0]


@pytest.mark.parametrize("scale", VIEWS)
def test_halls_are_connected_and_diagonals_step_with_slashes(b2: nx.Graph, scale: float | None) -> None:
    width, height = 100, 40
    view = None if scale is None else view_around(b2, ["J6"], width, height, scale=scale)
    m = render_map(b2, width=width, height=height, view=view)
    paths = hall_paths(b2, m)
    assert paths
    for path in paths:
        for (r0, c0), (r1, c1) in zip(path, path[1:]):
            assert max(abs(r1 - r0), abs(c1 - c0)) <= 1  # 8-connected: no gap
        for r, c in path[1:-1]:
            assert m.style_at(r, c) in ("hall", "door")
            assert m.lines[r][c] != " "
        for (r0, c0), (r1, c1) in zip(path, path[1:]):
            if r0 != r1 and c0 != c1:  # a sideways step is drawn as a slash (or a door / junction)
                pair = {m.lines[r0][c0], m.lines[r1][c1]}
                assert pair & set("/\\o╨╥╞╡┌┐└┘├┤┬┴┼•"), (path, pair)
                assert not pair <= {"─", "│"}


@pytest.mark.parametrize("scale", VIEWS)
@pytest.mark.parametrize("mapname", ["default", "building2"])
def test_labels_never_touch_and_cropped_ones_are_left_out(b2: nx.Graph, mapname: str, scale: float | None) -> None:
    g = default_map() if mapname == "default" else b2
    labels = {str(a["label"]) for _, a in g.nodes(data=True) if a.get("kind") == "room"}
    for width, height in ((100, 40), (57, 25)):
        view = (
            None if scale is None else view_around(g, [sorted(g.graph["start_nodes"])[0]], width, height, scale=scale)
        )
        m = render_map(g, width=width, height=height, view=view)
        for row in range(m.height):
            col = 0
            for text, style in m.runs(row):
                if style == "label":  # every run of label cells is exactly one whole room label
                    assert text in labels, (width, height, scale, row, col, text)
                col += len(text)


def test_view_around_shows_the_nodes(b2: nx.Graph) -> None:
    route = route_of(b2, Pose("J1", 0), "GHRZ,EDL2")
    width, height = 60, 20
    view = view_around(b2, route, width, height)
    assert view.scale >= legible_scale(b2)
    m = render_map(b2, width=width, height=height, view=view, route=route, pose=Pose("J1", 0))
    x0, y0, x1, y1 = floor_bounds(b2)
    half_w, half_h = (width - 1) / 2 * view.scale, (height - 1) / 2 * view.scale
    # clamped: no empty space beyond the floor's edge across (170 m), centred down (32.5 m fit)
    assert x1 - x0 > 2 * half_w and x0 - 1e-9 <= view.center[0] - half_w and view.center[0] + half_w <= x1 + 1e-9
    assert y1 - y0 <= 2 * half_h and view.center[1] == pytest.approx((y0 + y1) / 2)
    assert "J1" in m.cells and m.lines[m.cells["J1"][0]][m.cells["J1"][1]] == ">"  # the route's start
    near = view_around(b2, ["D433", "R433"], width, height)
    m = render_map(b2, width=width, height=height, view=near, goal="R433")
    assert "R433" in m.cells and "D433" in m.cells and "◆" in m.text and "433" in m.text
    assert near.scale == pytest.approx(legible_scale(b2))  # a small box: no closer than legible


def test_auto_view_keeps_the_legible_default_floor_whole(b2: nx.Graph) -> None:
    g = default_map()
    assert auto_view(g, ["J2", "J5"], 57, 25) is None  # the README's map pane: the whole floor, as before
    assert auto_view(g, ["J2"], 100, 40) is None
    route = route_of(b2, Pose("E6", 90), "EDR1")
    view = auto_view(b2, route, 57, 25)  # 170 m in 57 columns is not legible: show the route
    assert view is not None
    m = render_map(b2, width=57, height=25, view=view, route=route, goal=route[-1], pose=Pose("E6", 90))
    assert set(route) <= set(m.cells)
    assert auto_view(b2, list(b2.nodes), 57, 25) is None  # a route all over the floor: the fitted floor


def test_zoom_and_pan(b2: nx.Graph) -> None:
    width, height = 60, 20
    whole = fit_scale(floor_bounds(b2), width, height)
    view = zoomed(b2, None, 1, width, height)
    assert view is not None and view.scale == pytest.approx(whole / 1.5)
    assert zoomed(b2, view, -1, width, height) is None  # back out to the whole floor
    deep = zoomed(b2, view, 50, width, height)
    assert deep is not None and deep.scale == pytest.approx(MIN_SCALE)
    moved = panned(b2, deep, 1, 0, width, height)
    assert moved is not None and moved.center[0] == pytest.approx(deep.center[0] + (width - 1) / 4 * deep.scale)
    assert moved.center[1] == deep.center[1]
    far = deep
    for _ in range(10_000):
        far = panned(b2, far, 1, 1, width, height)
    x0, y0, x1, y1 = floor_bounds(b2)
    assert far.center[0] == pytest.approx(x1 - (width - 1) / 2 * deep.scale)  # stops at the floor's edge
    assert far.center[1] == pytest.approx(y1 - (height - 1) / 2 * deep.scale)
    assert panned(b2, None, 1, 0, width, height) is None


def test_map_show_scale_and_center(capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(["map", "show", str(BUILDING2), "--scale", "1", "--center", "J6", "--width", "60", "--height", "20"]) == 0
    )
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("1 m per cell")
    drawing = out[1:21]
    assert len(drawing) == 20 and {len(line) for line in drawing} == {60}
    shown = set(re.findall(r"\d{3}", "\n".join(drawing)))
    assert "241" in shown and "101" not in shown  # J6's neighbourhood, not the west end
    assert main(["map", "show", str(BUILDING2), "--fit"]) == 0
    fitted = capsys.readouterr().out
    assert main(["map", "show", str(BUILDING2)]) == 0
    assert capsys.readouterr().out == fitted


def test_map_show_scale_follows_the_route(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["map", "show", str(BUILDING2), "--pose", "E6@90", "--frames", "EDR1", "--scale", "0.8"]
    assert main([*args, "--width", "60", "--height", "20"]) == 0
    out = capsys.readouterr().out
    assert "◆" in out and "433" in out and "^" in out


@pytest.mark.parametrize(
    "args, message",
    [
        (["--center", "J6"], "--center needs --scale"),
        (["--scale", "0"], "--scale 0: give"),
        (["--scale", "2", "--center", "Q9"], "no node 'Q9'"),
    ],
)
def test_map_show_view_errors(args: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "show", str(BUILDING2), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
