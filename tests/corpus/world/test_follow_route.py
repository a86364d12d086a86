"""FollowResult.route: the walked nodes that the CLI, the UI and the error report draw."""

from wayframe.corpus.world.floor import default_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose


def test_route_joins_the_paths_of_each_frame_once_at_each_hand_over() -> None:
    sim = Simulator(default_map())
    start = Pose.parse("J2@0")
    result = sim.follow(start, [Frame.parse("GHL1"), Frame.parse("EDR2")])
    assert result.ok
    first, second = result.paths
    assert result.route == first + second[1:]
    assert result.route[0] == "J2" and result.route[-1] == result.destination
    assert all(a != b for a, b in zip(result.route, result.route[1:]))


def test_route_of_a_failed_follow_stops_at_the_last_feasible_frame() -> None:
    sim = Simulator(default_map())
    result = sim.follow(Pose.parse("J2@0"), [Frame.parse("GHL2"), Frame.parse("EDL3")])
    assert result.failed_at == 1
    assert result.route == result.paths[0]
    assert sim.follow(Pose.parse("J2@0"), []).route == ("J2",)
