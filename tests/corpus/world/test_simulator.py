"""The simulator (SPEC §3) on small hand-drawn maps: every frame kind and the awkward geometry."""

from __future__ import annotations

import itertools
import math

import networkx as nx
import pytest

from tests.helpers.sim_maps import make_map, polar, transformed
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import VALID_FRAMES, Frame
from wayframe.schema.pose import Pose

F = Frame.parse


def outcomes(sim: Simulator, pose: Pose) -> dict[str, str]:
    """Frame string -> resulting pose string, for every feasible frame."""
    return {str(f): str(p) for f, p in sim.successors(pose).items()}


def close(a: float, b: float, tol: float = 1e-6) -> bool:
    return abs((a - b + 180.0) % 360.0 - 180.0) <= tol


# A straight hall, three doors on the left (north), two on the right (south), x in metres:
#
#        R1      R2      R3
#        |       |       |
#  A-----D1------D2------D3------D4------D5------B
#  0     5       10      15      20      25      30
#                                |       |
#                                R4      R5
def straight_hall() -> nx.Graph:
    coords = {"A": (0, 0), "D1": (5, 0), "D2": (10, 0), "D3": (15, 0), "D4": (20, 0), "D5": (25, 0), "B": (30, 0)}
    rooms = {"R1": ("D1", 5, 3), "R2": ("D2", 10, 3), "R3": ("D3", 15, 3), "R4": ("D4", 20, -3), "R5": ("D5", 25, -3)}
    return make_map(coords, ["A-D1-D2-D3-D4-D5-B"], rooms)


def test_straight_hall_doors_on_both_sides() -> None:
    sim = Simulator(straight_hall())
    assert outcomes(sim, Pose("A", 0)) == {
        "EDL1": "R1@90",
        "EDL2": "R2@90",
        "EDL3": "R3@90",
        "EDLZ": "R3@90",
        "EDR1": "R4@270",
        "EDR2": "R5@270",
        "EDRZ": "R5@270",
        "GHSZ": "B@0",
    }
    assert sim.step(Pose("A", 0), F("EDL2")).path == ("A", "D1", "D2", "R2")
    assert sim.step(Pose("A", 0), F("EDRZ")).path == ("A", "D1", "D2", "D3", "D4", "D5", "R5")
    assert sim.step(Pose("A", 0), F("GHSZ")).path == ("A", "D1", "D2", "D3", "D4", "D5", "B")


def test_walking_the_other_way_swaps_sides_and_skips_the_start_node() -> None:
    sim = Simulator(straight_hall())
    # from D4 heading west: D4 itself is not counted; R3, R2, R1 are now on the right
    assert outcomes(sim, Pose("D4", 180)) == {
        "EDR1": "R3@90",
        "EDR2": "R2@90",
        "EDR3": "R1@90",
        "EDRZ": "R1@90",
        "GHSZ": "A@180",
    }
    assert sim.why_infeasible(Pose("D4", 180), F("EDL1")) == "no door on the left along the hall to A"


def test_infeasible_counts_explained() -> None:
    sim = Simulator(straight_hall())
    a = Pose("A", 0)
    assert sim.step(a, F("EDR3")) is None
    assert sim.why_infeasible(a, F("EDR3")).startswith("only two doors on the right")
    assert sim.why_infeasible(a, F("GHL1")).startswith("no hallway on the left")
    assert sim.why_infeasible(a, F("EDSZ")) == "no door straight ahead at the end of the hall (B)"
    assert sim.why_infeasible(a, F("EDL3")) == ""
    one = Simulator(make_map({"A": (0, 0), "D": (5, 0), "B": (9, 0)}, ["A-D-B"], {"R": ("D", 5, 3)}))
    assert one.why_infeasible(Pose("A", 0), F("EDL2")).startswith("only one door on the left")


def test_room_pose_everything_infeasible() -> None:
    sim = Simulator(straight_hall())
    room = Pose("R2", 90)
    assert sim.successors(room) == {}
    assert sim.walk(room) is None
    for f in VALID_FRAMES:
        assert sim.step(room, f) is None
        assert sim.why_infeasible(room, f) == "R2 is a room: every frame is infeasible from inside a room"


def test_first_step_only_within_30_degrees() -> None:
    sim = Simulator(straight_hall())
    assert sim.successors(Pose("A", 29.9)) == sim.successors(Pose("A", 0)) != {}
    assert sim.successors(Pose("A", 330)) == sim.successors(Pose("A", 0))
    assert sim.successors(Pose("A", 30)) != {}  # exactly 30 is within
    for h in (30.5, 31, 90, 180, 328):
        assert sim.walk(Pose("A", h)) is None
        assert sim.successors(Pose("A", h)) == {}
    assert sim.why_infeasible(Pose("A", 31), F("GHSZ")) == "no hallway within 30 degrees of heading 31 from A"
    assert sim.why_infeasible(Pose("A", 90), F("EDL1")) == "no hallway within 30 degrees of heading 90 from A"


@pytest.mark.parametrize("angle", range(0, 360, 13))
def test_thresholds_hold_exactly_despite_float_noise(angle: int) -> None:
    # on a rotated map, edge directions carry ~1e-12 degrees of noise and poses round to 1e-6:
    # a heading exactly 30 off the hall still advances, a door exactly 45 off is still a side door
    coords = {"A": (0, 0), "D": (10, 0), "B": (20, 0)}
    g = transformed(make_map(coords, ["A-D-B"], {"R": ("D", *polar(10, 0, 3, -45))}), rotate=angle)
    sim = Simulator(g)
    assert sim.walk(Pose("A", angle + 30)) is not None
    assert sim.walk(Pose("A", angle - 30)) is not None
    assert sim.step(Pose("A", angle + 30), F("EDR1")).pose.node == "R"


def test_first_step_takes_the_closest_hall() -> None:
    #      N
    #      |
    #  W---J---E       from J heading 60: N (90) is 30 off, E (0) 60 off -> go north
    #      |
    #      S
    sim = Simulator(make_map({"J": (0, 0), "N": (0, 5), "E": (5, 0), "S": (0, -5), "W": (-5, 0)}, ["W-J-E", "N-J-S"]))
    assert sim.step(Pose("J", 60), F("GHSZ")).pose == Pose("N", 90)
    assert sim.step(Pose("J", 20), F("GHSZ")).pose == Pose("E", 0)


# T at the end of a hall:
#
#          B
#          |
#  A-------J
#          |
#          C
def test_t_junction_at_the_end() -> None:
    sim = Simulator(make_map({"A": (0, 0), "J": (10, 0), "B": (10, 6), "C": (10, -6)}, ["A-J", "B-J-C"]))
    a = Pose("A", 0)
    assert outcomes(sim, a) == {
        "GHL1": "J@90",
        "GHLZ": "J@90",
        "GHR1": "J@270",
        "GHRZ": "J@270",
        "GHSZ": "J@0",
    }
    w = sim.walk(a)
    assert [n.node for n in w.nodes] == ["J"] and w.stop == "end"
    assert sim.step(a, F("GHLZ")).path == ("A", "J")
    assert sim.why_infeasible(a, F("GHL2")).startswith("only one hallway on the left")
    # then turning into the side hall walks down it
    assert sim.follow(a, [F("GHL1"), F("GHSZ")]).destination == "B"


# T in the middle of a hall; the walk goes on past it:
#
#          B
#          |
#  A-------J-------E
def test_t_junction_in_the_middle() -> None:
    sim = Simulator(make_map({"A": (0, 0), "J": (10, 0), "B": (10, 6), "E": (20, 0)}, ["A-J-E", "J-B"]))
    a = Pose("A", 0)
    assert outcomes(sim, a) == {"GHL1": "J@90", "GHLZ": "J@90", "GHSZ": "E@0"}
    assert [n.node for n in sim.walk(a).nodes] == ["J", "E"]
    assert sim.why_infeasible(a, F("GHR1")) == "no hallway on the right along the hall to E"


# L-corner at 90 degrees: the walk ends at the corner and offers the turn as a side hall.
#
#          B
#          |
#  A-------J
def test_l_corner_90_ends_the_walk() -> None:
    sim = Simulator(make_map({"A": (0, 0), "J": (10, 0), "B": (10, 6)}, ["A-J-B"]))
    assert outcomes(sim, Pose("A", 0)) == {"GHL1": "J@90", "GHLZ": "J@90", "GHSZ": "J@0"}


# Gentle bends the walk follows (20 degrees at J1, exactly 30 at J2), then a 31-degree bend at J3
# that it does not follow (and that is no side hall either, being under 45):
#
#                         C
#                        /   81 deg
#                  _.J3'     50 deg
#           _.J2'            20 deg
#  A-------J1                 0 deg
def test_gentle_bends_are_followed_and_steep_ones_end_the_walk() -> None:
    j1 = (10.0, 0.0)
    j2 = polar(*j1, 8, 20)  # bend of 20 degrees at J1
    j3 = polar(*j2, 8, 50)  # bend of exactly 30 degrees at J2
    c = polar(*j3, 6, 81)  # bend of 31 degrees at J3: not followed, not a side hall either
    sim = Simulator(make_map({"A": (0, 0), "J1": j1, "J2": j2, "J3": j3, "C": c}, ["A-J1-J2-J3-C"]))
    a = Pose("A", 0)
    w = sim.walk(a)
    assert [n.node for n in w.nodes] == ["J1", "J2", "J3"]
    assert [round(n.travel, 6) for n in w.nodes] == [0, 20, 50]
    assert outcomes(sim, a) == {"GHSZ": "J3@50"}
    assert sim.why_infeasible(a, F("GHL1")).startswith("no hallway on the left")


# A branch at 35 degrees is neither the continuation (> 30) nor a side hall (< 45):
#
#              _.F
#          _.-'  35 deg
#  A-------J-------E
def test_35_degree_branch_is_neither_continuation_nor_side_hall() -> None:
    coords = {"A": (0, 0), "J": (10, 0), "E": (20, 0), "F": polar(10, 0, 8, 35)}
    sim = Simulator(make_map(coords, ["A-J-E", "J-F"]))
    assert outcomes(sim, Pose("A", 0)) == {"GHSZ": "E@0"}
    assert sim.walk(Pose("A", 0)).nodes[0].halls == ()
    # at 45 degrees it is a side hall
    coords["F"] = polar(10, 0, 8, 45)
    sim45 = Simulator(make_map(coords, ["A-J-E", "J-F"]))
    assert outcomes(sim45, Pose("A", 0)) == {"GHL1": "J@45", "GHLZ": "J@45", "GHSZ": "E@0"}


# Cross junction in the middle of a hall:
#
#          N
#          |
#  W-------X-------E
#          |
#          S
def test_cross_junction() -> None:
    sim = Simulator(
        make_map({"W": (0, 0), "X": (10, 0), "E": (20, 0), "N": (10, 6), "S": (10, -6)}, ["W-X-E", "N-X-S"])
    )
    assert outcomes(sim, Pose("W", 0)) == {
        "GHL1": "X@90",
        "GHLZ": "X@90",
        "GHR1": "X@270",
        "GHRZ": "X@270",
        "GHSZ": "E@0",
    }
    assert outcomes(sim, Pose("N", 270)) == {
        "GHL1": "X@0",
        "GHLZ": "X@0",
        "GHR1": "X@180",
        "GHRZ": "X@180",
        "GHSZ": "S@270",
    }


# Dead ends: one with a room straight ahead (EDSZ), one without; a room 25 degrees off ahead still
# counts as straight ahead, one 40 degrees off is neither ahead (> 30) nor to a side (< 45).
#
#  A-------D-------X ==R (room 3 m beyond the end X)        A-------E   (plain dead end)
@pytest.mark.parametrize(
    "angle, ahead", [(0, True), (25, True), (-25, True), (30, True), (33, False), (40, False), (-40, False)]
)
def test_dead_end_door_straight_ahead(angle: float, ahead: bool) -> None:
    r = polar(20, 0, 3, angle)
    sim = Simulator(make_map({"A": (0, 0), "D": (10, 0), "X": (20, 0)}, ["A-D-X"], {"R": ("X", *r), "Q": ("D", 10, 3)}))
    a = Pose("A", 0)
    got = outcomes(sim, a)
    assert got["GHSZ"] == "X@0" and got["EDL1"] == "Q@90"
    if ahead:
        assert got["EDSZ"] == f"R@{angle % 360}"
        assert sim.step(a, F("EDSZ")).path == ("A", "D", "X", "R")
    else:
        assert "EDSZ" not in got
        assert sim.why_infeasible(a, F("EDSZ")) == "no door straight ahead at the end of the hall (X)"
    # the door straight ahead counts on neither side
    assert "EDL2" not in got and "EDR1" not in got and got["EDLZ"] == "Q@90"


def test_dead_end_without_door_and_ghsz() -> None:
    sim = Simulator(make_map({"A": (0, 0), "E": (10, 0)}, ["A-E"]))
    assert outcomes(sim, Pose("A", 0)) == {"GHSZ": "E@0"}
    assert outcomes(sim, Pose("E", 180)) == {"GHSZ": "A@180"}
    assert sim.successors(Pose("E", 0)) == {}  # facing the wall at the dead end


def test_door_at_the_end_facing_sideways_is_a_side_door_not_straight_ahead() -> None:
    #          R
    #          |
    #  A-------D   (D ends the hall; its room is to the left)
    sim = Simulator(make_map({"A": (0, 0), "D": (10, 0)}, ["A-D"], {"R": ("D", 10, 3)}))
    assert outcomes(sim, Pose("A", 0)) == {"EDL1": "R@90", "EDLZ": "R@90", "GHSZ": "D@0"}


def test_non_axis_aligned_hall_rotated_37_degrees() -> None:
    base = straight_hall()
    sim = Simulator(transformed(base, rotate=37))
    got = {str(f): p for f, p in sim.successors(Pose("A", 37)).items()}
    assert set(got) == {"EDL1", "EDL2", "EDL3", "EDLZ", "EDR1", "EDR2", "EDRZ", "GHSZ"}
    assert got["EDL2"].node == "R2" and close(got["EDL2"].heading, 127)
    assert got["EDR2"].node == "R5" and close(got["EDR2"].heading, 307)
    assert got["GHSZ"].node == "B" and close(got["GHSZ"].heading, 37)
    assert sim.walk(Pose("A", 37 + 31)) is None


# Two side halls on the left of one node, and a third left at a later node:
#
#     P   Q                 K
#      \  |                 |
#  A----J-+--------J2-------+... (J2 has K on the left, the hall goes on to E)
#
# At J the hall to Q turns 90 degrees, the one to P turns 120: they count by increasing turn.
def test_two_side_halls_on_one_side_of_a_node() -> None:
    coords = {
        "A": (0, 0),
        "J": (10, 0),
        "Q": (10, 6),
        "P": polar(10, 0, 6, 120),
        "J2": (20, 0),
        "K": (20, 6),
        "E": (30, 0),
    }
    sim = Simulator(make_map(coords, ["A-J-J2-E", "J-Q", "J-P", "J2-K"]))
    a = Pose("A", 0)
    got = outcomes(sim, a)
    assert got["GHL1"] == "J@90" and got["GHL2"] == "J@120" and got["GHL3"] == "J2@90" and got["GHLZ"] == "J2@90"
    assert "GHR1" not in got
    assert sim.step(a, F("GHL3")).path == ("A", "J", "J2")
    # walked from the other end they are on the right: K first, then at J the hall to P (a 60-degree
    # right turn from heading 180) before the one to Q (a 90-degree turn)
    back = outcomes(sim, Pose("E", 180))
    assert back["GHR1"] == "J2@90" and back["GHR2"] == "J@120" and back["GHR3"] == "J@90"


def test_symmetric_fork_is_a_tie_and_ends_the_walk() -> None:
    #            _.B
    #  A-------J<      (B and C both 20 degrees off: no straight continuation)
    #            `-C
    coords = {"A": (0, 0), "J": (10, 0), "B": polar(10, 0, 8, 20), "C": polar(10, 0, 8, -20)}
    sim = Simulator(make_map(coords, ["A-J-B", "J-C"]))
    w = sim.walk(Pose("A", 0))
    assert [n.node for n in w.nodes] == ["J"] and w.stop == "tie"
    assert outcomes(sim, Pose("A", 0)) == {"GHSZ": "J@0"}
    # starting at J heading between the two: ambiguous, no advance
    assert sim.walk(Pose("J", 0)) is None
    assert "equally close" in sim.why_infeasible(Pose("J", 0), F("GHSZ"))
    assert sim.step(Pose("J", 5), F("GHSZ")).pose.node == "B"


def test_loop_of_halls_stops_before_revisiting() -> None:
    # A 15-sided ring: each corner bends 24 degrees, so the walk would go round for ever.
    n = 15
    coords = {f"V{i}": (10 * math.cos(2 * math.pi * i / n), 10 * math.sin(2 * math.pi * i / n)) for i in range(n)}
    sim = Simulator(make_map(coords, ["-".join(f"V{i}" for i in range(n)) + "-V0"]))
    h = math.degrees(math.atan2(coords["V1"][1] - coords["V0"][1], coords["V1"][0] - coords["V0"][0]))
    w = sim.walk(Pose("V0", h))
    assert [x.node for x in w.nodes] == [f"V{i}" for i in range(1, n)]
    assert w.stop == "loop"
    assert sim.step(Pose("V0", h), F("GHSZ")).pose.node == f"V{n - 1}"


def test_door_node_that_is_also_a_junction() -> None:
    #          B
    #          |
    #  A-------D-------E      D has a side hall to the north and a room to the south
    #          |
    #          R
    sim = Simulator(
        make_map({"A": (0, 0), "D": (10, 0), "B": (10, 6), "E": (20, 0)}, ["A-D-E", "D-B"], {"R": ("D", 10, -3)})
    )
    assert outcomes(sim, Pose("A", 0)) == {
        "GHL1": "D@90",
        "GHLZ": "D@90",
        "EDR1": "R@270",
        "EDRZ": "R@270",
        "GHSZ": "E@0",
    }


# A small building for follow and plan:
#
#            R1   R2                R5
#            |    |                 |
#  A---------D1---D2-------J--------D5-------E2
#                          |
#                          D3--R3 (room east)
#                          |
#                          D4--R4 (room west... see coords)
#                          |
#                          E1 ==R6 (room straight ahead, south)
def building() -> nx.Graph:
    coords = {
        "A": (0, 0),
        "D1": (5, 0),
        "D2": (10, 0),
        "J": (20, 0),
        "D5": (30, 0),
        "E2": (40, 0),
        "D3": (20, -5),
        "D4": (20, -10),
        "E1": (20, -15),
    }
    rooms = {
        "R1": ("D1", 5, 3),
        "R2": ("D2", 10, 3),
        "R5": ("D5", 30, 3),
        "R3": ("D3", 23, -5),
        "R4": ("D4", 17, -10),
        "R6": ("E1", 20, -18),
    }
    return make_map(coords, ["A-D1-D2-J-D5-E2", "J-D3-D4-E1"], rooms, name="building")


def test_follow_success_and_paths() -> None:
    sim = Simulator(building())
    r = sim.follow(Pose("A", 0), [F("GHR1"), F("EDSZ")])
    assert r.failed_at is None and r.reason == "" and r.ok
    assert r.poses == (Pose("J", 270), Pose("R6", 270))
    assert r.paths == (("A", "D1", "D2", "J"), ("J", "D3", "D4", "E1", "R6"))
    assert r.destination == "R6" and r.reaches("R6") and not r.reaches("R3")


def test_follow_fails_at_the_right_index() -> None:
    sim = Simulator(building())
    r = sim.follow(Pose("A", 0), [F("GHR1"), F("EDL2"), F("EDSZ")])
    assert r.failed_at == 1
    assert r.poses == (Pose("J", 270),) and len(r.paths) == 1
    assert r.destination is None and not r.reaches("R6")
    assert r.reason == "frame 2 (EDL2) from J@270: only one door on the left along the hall to E1"
    # the frame after a room always fails
    r2 = sim.follow(Pose("A", 0), [F("EDL1"), F("GHSZ")])
    assert r2.failed_at == 1 and "is a room" in r2.reason
    assert sim.follow(Pose("A", 0), []).destination == "A"


def brute_force(sim: Simulator, start: Pose, goal: str, k: int) -> list[tuple[Frame, ...]]:
    found = []
    for n in range(1, k + 1):
        for seq in itertools.product(VALID_FRAMES, repeat=n):
            if sim.follow(start, seq).reaches(goal):
                found.append(seq)
    return sorted(found, key=lambda s: (len(s), s))


@pytest.mark.parametrize("goal", ["R6", "R2", "R5", "J", "E2"])
def test_plan_finds_every_sequence(goal: str) -> None:
    sim = Simulator(building())
    start = Pose("A", 0)
    planned = sim.plan(start, goal, max_frames=3)
    assert planned == brute_force(sim, start, goal, 3)
    assert planned  # each of these goals is reachable within 3 frames


def test_plan_examples_and_order() -> None:
    sim = Simulator(building())
    got = [" ".join(map(str, s)) for s in sim.plan(Pose("A", 0), "R6", 2)]
    assert got == ["GHR1 EDSZ", "GHRZ EDSZ"]
    assert [" ".join(map(str, s)) for s in sim.plan(Pose("A", 0), "R1", 1)] == ["EDL1"]
    assert sim.plan(Pose("A", 0), "R4", 1) == []
    assert sim.plan(Pose("A", 0), "R4", 0) == []
    with pytest.raises(WayframeError, match="goal node 'nowhere'"):
        sim.plan(Pose("A", 0), "nowhere")


def test_pose_graph_closed_and_consistent() -> None:
    sim = Simulator(building())
    start = Pose("A", 0)
    pg = sim.pose_graph(start)
    assert pg.poses[0] == start and len(set(pg.poses)) == len(pg.poses)
    assert pg.succ.shape == (len(pg.poses), 18) and pg.succ.dtype.name == "int32"
    for p, pose in enumerate(pg.poses):
        succ = sim.successors(pose)
        for f in VALID_FRAMES:
            q = int(pg.succ[p, f.index])
            assert (q == -1) == (f not in succ)
            if q >= 0:
                assert pg.poses[q] == succ[f]
    assert sim.pose_graph(start) is pg
    with pytest.raises(ValueError):
        pg.succ[0, 0] = 5  # shared and cached: read-only
    assert pg.index[pg.poses[3]] == 3


def test_successors_cached_and_read_only() -> None:
    sim = Simulator(building())
    s = sim.successors(Pose("A", 0))
    assert sim.successors(Pose("A", 0)) is s
    with pytest.raises(TypeError):
        s[F("GHSZ")] = Pose("A", 0)  # type: ignore[index]


def test_unknown_node_and_bad_maps_are_clear_errors() -> None:
    sim = Simulator(building())
    with pytest.raises(WayframeError, match="pose node 'Q9' is not on map 'building'"):
        sim.successors(Pose("Q9", 0))
    with pytest.raises(WayframeError, match="pose node 'Q9'"):
        sim.follow(Pose("Q9", 0), [])
    g = building()
    del g.nodes["D3"]["x"]
    with pytest.raises(WayframeError, match="node 'D3': missing or non-numeric coordinate"):
        Simulator(g)
    g = building()
    g.edges["A", "D1"]["kind"] = "corridor"
    with pytest.raises(WayframeError, match="edge 'A'-'D1': kind 'corridor'"):
        Simulator(g)
    g = building()
    g.add_edge("A", "E2", kind="doorway")
    with pytest.raises(WayframeError, match="doorway edge 'A'-'E2': must join a room"):
        Simulator(g)
