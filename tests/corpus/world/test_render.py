"""wayframe.corpus.world.render on a tiny hand-drawn map (exact cells) and on the default floor (size, legibility)."""

from __future__ import annotations

import re

import networkx as nx
import pytest

from wayframe.corpus.world.floor import default_map, room_nodes
from wayframe.corpus.world.render import GOAL_MARK, STYLES, render_map
from wayframe.schema.errors import WayframeError
from wayframe.schema.pose import Pose

W, H = 29, 13


@pytest.fixture
def g() -> nx.Graph:
    """J0 -- D1 -- J2 east along y = 0 (room 101 north of D1); J2 -- E3 north; J2 -- E4 diagonal
    south-east. Bounding box 14 x 12 m, so at 29 x 13 cells: 2 columns and 1 row per metre,
    node (x, y) at row 6 - y, column 2 x."""
    graph = nx.Graph(name="tiny")
    for n, kind, x, y, label in [
        ("J0", "end", 0, 0, ""),
        ("D1", "door", 4, 0, ""),
        ("J2", "junction", 8, 0, ""),
        ("E3", "end", 8, 6, ""),
        ("E4", "end", 14, -6, ""),
        ("R1", "room", 4, 2.5, "101"),
    ]:
        graph.add_node(n, kind=kind, x=float(x), y=float(y), label=label, area="A")
    graph.add_edges_from([("J0", "D1"), ("D1", "J2"), ("J2", "E3"), ("J2", "E4")], kind="hall")
    graph.add_edge("D1", "R1", kind="doorway")
    return graph


def test_size_and_style_grid_shape(g: nx.Graph) -> None:
    m = render_map(g, width=W, height=H)
    assert len(m.lines) == H and len(m.styles) == H
    assert all(len(line) == W for line in m.lines) and all(len(s) == W for s in m.styles)
    assert set("".join(m.styles)) <= set(STYLES)
    assert m.cells["J0"] == (6, 0) and m.cells["E4"] == (12, 28) and m.cells["R1"] == (4, 8)


def test_static_drawing(g: nx.Graph) -> None:
    m = render_map(g, width=W, height=H)
    assert m.lines[6][:17] == "────────╨───────┤"
    assert m.style_at(6, 8) == "door" and m.style_at(6, 3) == "hall"
    assert all(m.lines[r][16] == "│" for r in range(1, 6))
    assert m.lines[4][7:10] == "101" and {m.style_at(4, c) for c in (7, 8, 9)} == {"label"}
    diagonal = [m.lines[r][c] for r in range(7, 12) for c in range(17, 28) if m.lines[r][c] != " "]
    assert diagonal and set(diagonal) == {"\\"}


@pytest.mark.parametrize("heading, arrow", [(0, ">"), (90, "^"), (180, "<"), (270, "v"), (45, "↗"), (225, "↙")])
def test_pose_arrow(g: nx.Graph, heading: float, arrow: str) -> None:
    m = render_map(g, width=W, height=H, pose=Pose("J2", heading))
    assert m.lines[6][16] == arrow and m.style_at(6, 16) == "pose"
    assert "".join(m.lines).count(arrow) == 1


def test_pose_in_a_room_sits_on_its_doorway(g: nx.Graph) -> None:
    m = render_map(g, width=W, height=H, pose=Pose("R1", 90))
    assert m.lines[5][8] == "^" and m.lines[4][7:10] == "101"


def test_route_is_drawn_over_the_halls(g: nx.Graph) -> None:
    m = render_map(g, width=W, height=H, route=("J0", "D1", "J2", "E3"))
    assert m.lines[6][1:8] == "━" * 7 and m.lines[6][9:16] == "━" * 7
    assert all(m.lines[r][16] == "┃" and m.style_at(r, 16) == "route" for r in range(1, 6))
    assert m.lines[6][16] == "┫" and m.style_at(6, 8) == "route"
    assert "━" not in "".join(m.lines[7:])  # the diagonal is not on the route


def test_route_into_a_room(g: nx.Graph) -> None:
    m = render_map(g, width=W, height=H, route=("J0", "D1", "R1"), goal="R1")
    assert m.lines[5][8] == "┃" and m.style_at(5, 8) == "route"


def test_goal_marks_room_and_label(g: nx.Graph) -> None:
    m = render_map(g, width=W, height=H, goal="R1")
    text = "\n".join(m.lines)
    assert text.count(GOAL_MARK) == 1
    assert m.lines[4][6] == GOAL_MARK and m.style_at(4, 6) == "goal"
    assert m.lines[4][7:10] == "101" and {m.style_at(4, c) for c in (7, 8, 9)} == {"goal"}


def test_goal_on_a_hall_node(g: nx.Graph) -> None:
    m = render_map(g, width=W, height=H, goal="E3")
    assert m.lines[0][16] == GOAL_MARK


def test_highlight_keeps_the_character(g: nx.Graph) -> None:
    m = render_map(g, width=W, height=H, highlight=("D1",))
    assert m.lines[6][8] == "╨" and m.style_at(6, 8) == "highlight"


def test_overlays_do_not_leak_into_the_cached_layer(g: nx.Graph) -> None:
    plain = render_map(g, width=W, height=H)
    render_map(g, width=W, height=H, pose=Pose("J0", 0), route=("J0", "D1", "J2"), goal="R1", highlight=("E3",))
    assert render_map(g, width=W, height=H) == plain


def test_runs_rebuild_each_line(g: nx.Graph) -> None:
    m = render_map(g, width=W, height=H, route=("J0", "D1"), goal="R1")
    for r in range(H):
        runs = list(m.runs(r))
        assert "".join(t for t, _ in runs) == m.lines[r]
        assert all(s in STYLES.values() for _, s in runs)
    assert (GOAL_MARK + "101", "goal") in list(m.runs(4))


def test_bad_requests(g: nx.Graph) -> None:
    with pytest.raises(WayframeError, match="no node 'Q9'"):
        render_map(g, width=W, height=H, route=("J0", "Q9"))
    with pytest.raises(WayframeError, match="at least 20x8"):
        render_map(g, width=10, height=5)


@pytest.mark.parametrize("width, height, share", [(100, 40, 1.0), (60, 24, 0.8)])
def test_default_floor_sizes_and_labels(width: int, height: int, share: float) -> None:
    g = default_map()
    m = render_map(g, width=width, height=height, pose=Pose("J2", 0), goal="R140")
    assert len(m.lines) == height and {len(line) for line in m.lines} == {width}
    labels = {g.nodes[r]["label"] for r in room_nodes(g)}
    shown = set(re.findall(r"(?<!\d)\d{3}(?!\d)", "\n".join(m.lines)))
    assert shown <= labels
    assert len(shown) >= share * len(labels)
    assert "140" in shown  # the goal's label is always shown


def test_overlays_never_hide_another_rooms_label() -> None:
    g = default_map()
    for width, height in ((100, 40), (60, 24), (40, 16)):
        plain = set(re.findall(r"(?<!\d)\d{3}(?!\d)", "\n".join(render_map(g, width=width, height=height).lines)))
        for room in room_nodes(g):
            m = render_map(g, width=width, height=height, pose=Pose(room, 90), goal=room)
            shown = set(re.findall(r"(?<!\d)\d{3}(?!\d)", "\n".join(m.lines)))
            assert plain <= shown, (width, height, room)
            if width >= 60:  # the goal's label always finds a place at the sizes the UI uses
                assert g.nodes[room]["label"] in shown, (width, height, room)


def test_goal_mark_is_never_put_against_another_rooms_label() -> None:
    """Goal 442's own cell is under room 440's label: its mark goes to the far side of its own
    label (`440 442◆`), not between the two (`440◆442` reads as 440's)."""
    from wayframe.corpus.world.render import _beside

    row = list("440 442    ")
    chars = [list(" " * len(row)), row, list(" " * len(row))]
    styles = [list(" " * len(row)), list("lll lll    "), list(" " * len(row))]
    mark = _beside((1, 1), [(1, 4), (1, 5), (1, 6)], chars, styles)
    assert mark == (1, 7)
    row2 = list("440 442 443")
    chars[1], styles[1] = row2, list("lll lll lll")
    assert _beside((1, 1), [(1, 4), (1, 5), (1, 6)], chars, styles) == (0, 4)  # both sides taken: above it


def test_small_views_draw_doors_as_doors() -> None:
    """A view small enough that doorways run diagonally on screen still draws doors (never `o`)."""
    from wayframe.corpus.world.floor import default_map
    from wayframe.corpus.world.render import render_map

    drawn = render_map(default_map(), width=40, height=8)
    assert "o" not in "".join(drawn.lines)
