"""The back end (SPEC §3): follow action frames on a building map, list feasible frames, plan routes.

A map is a networkx Graph (docs/architecture.md). `Simulator(graph)` precomputes, per node, the hall
neighbours with their directions and the doorway edges, and caches per directed hall edge what the
walk sees on arriving (side halls, doors, the straight continuation); walks, `successors` and
`pose_graph` are cached per pose because decoders call them in their inner loops.

Choices where SPEC §3 leaves room:
- Angles compare with a tolerance of `geometry.EPS_DEG` (1e-6 degrees, the resolution of Pose).
- Ties: when two hall edges are equally close (within EPS_DEG) to the heading on the first step, the
  advance is impossible; when they tie as the straight continuation, the walk ends at that node. A
  tie has no principled winner, and either rule keeps outcomes invariant under rotation and mirroring.
- Loops: the walk never revisits a node (the start included); when the straight continuation would
  lead to a node already walked, the walk ends at the current node.
- Two side halls on the same side of one node count in order of increasing turn from the travel
  direction (sweeping outward from straight ahead), then by neighbour id for exact geometric ties.
- A hall edge or doorway pointing straight back (180 degrees) is on neither side.
- A door node may also be a junction: its side halls and its door both count at that node.
- From a room pose every frame is infeasible, even when the room has a second doorway: SPEC §3
  allows leaving by another doorway but does not say how (the default floor has no such room).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType

import networkx as nx
import numpy as np

from wayframe.corpus.world.geometry import EPS_DEG, direction, side_of, turn, within
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import VALID_FRAMES, Frame
from wayframe.schema.pose import Pose, normalize_heading

FIRST_STEP_LIMIT = 30.0
"""The first step goes along the hall edge closest to the heading, only within this many degrees."""
CONTINUE_LIMIT = 30.0
"""The walk continues along the straightest hall edge only if it deviates at most this much."""
SIDE_MIN_TURN = 45.0
"""A side hall or a door's room turns at least this much from the travel direction."""
AHEAD_LIMIT = 30.0
"""At the end of the walk, a doorway within this many degrees of the travel direction is straight ahead."""

_NUMBER_WORDS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine")
_SIDE_WORDS = {"L": "left", "R": "right"}
_ENTITY_WORDS = {"H": ("hallway", "hallways"), "D": ("door", "doors")}


@dataclass(frozen=True, slots=True)
class SideHall:
    """A hall edge leaving a walked node to one side: `heading` is its direction, `to` its far node."""

    side: str
    heading: float
    to: str


@dataclass(frozen=True, slots=True)
class Door:
    """A doorway at a walked node: `side` is L, R or S (straight ahead at the end); heading door -> room."""

    side: str
    door: str
    room: str
    heading: float


@dataclass(frozen=True, slots=True)
class WalkNode:
    """One node reached by the walk, with the travel direction on arrival and what lies to the sides."""

    node: str
    travel: float
    halls: tuple[SideHall, ...]
    doors: tuple[Door, ...]


@dataclass(frozen=True, slots=True)
class Walk:
    """The advance from `start`: nodes reached in order (start excluded), and the door straight ahead.

    `stop` says why the walk ended at its last node: "end" (no hall edge within 30 degrees of the
    travel direction), "tie" (two equally straight continuations) or "loop" (the continuation
    leads back to a node already walked).
    """

    start: Pose
    nodes: tuple[WalkNode, ...]
    ahead: Door | None
    stop: str

    @property
    def end(self) -> WalkNode:
        return self.nodes[-1]

    def entities(self, entity: str, side: str) -> list[tuple[int, SideHall | Door]]:
        """(index into `nodes`, entity) for every hall (`H`) or door (`D`) on `side`, in walk order."""
        out: list[tuple[int, SideHall | Door]] = []
        for i, wn in enumerate(self.nodes):
            items: Iterable[SideHall | Door] = wn.halls if entity == "H" else wn.doors
            out.extend((i, item) for item in items if item.side == side)
        return out


@dataclass(frozen=True, slots=True)
class Step:
    """The result of one feasible frame: the new pose and the nodes walked (start first, room last for E)."""

    pose: Pose
    path: tuple[str, ...]


@dataclass(frozen=True)
class FollowResult:
    """A frame sequence followed from `start`: one pose and path per executed frame.

    `failed_at` is the index of the first infeasible frame (None when all ran) and `reason` says why
    ("" on success); `destination` is the node of the final pose, None when following failed.
    """

    start: Pose
    frames: tuple[Frame, ...]
    poses: tuple[Pose, ...]
    paths: tuple[tuple[str, ...], ...]
    failed_at: int | None
    reason: str
    destination: str | None

    @property
    def ok(self) -> bool:
        return self.failed_at is None

    @property
    def route(self) -> tuple[str, ...]:
        """Every node walked, start first, each hand-over node once (for drawing the route)."""
        nodes = [self.start.node]
        for path in self.paths:
            nodes.extend(path[1:] if path and path[0] == nodes[-1] else path)
        return tuple(nodes)

    def reaches(self, goal: str) -> bool:
        """True when every frame was feasible and the final pose is at `goal`."""
        return self.destination is not None and self.destination == goal


@dataclass(frozen=True)
class PoseGraph:
    """Every pose reachable from `poses[0]` (closure under successors) as an integer table.

    `succ[p, frame.index]` is the id of the pose after executing the frame from pose `p`, or -1 when
    infeasible. The array is read-only: it is cached and shared between decoders.
    """

    poses: tuple[Pose, ...]
    succ: np.ndarray = field(repr=False)

    @cached_property
    def index(self) -> Mapping[Pose, int]:
        """Pose -> id."""
        return MappingProxyType({p: i for i, p in enumerate(self.poses)})


@dataclass(frozen=True, slots=True)
class _Arrival:
    node: WalkNode  # the walked node reached along one hall edge
    next: str | None  # the straight continuation, if any
    stop: str  # why the walk ends here when there is none: "end" or "tie"


@dataclass(frozen=True, slots=True)
class _NodeGeo:
    kind: str
    halls: tuple[tuple[str, float], ...]  # (neighbour, direction) along hall edges
    doorways: tuple[tuple[str, float], ...]  # (room, direction door -> room)


class Simulator:
    """Executes frames on one map (SPEC §3). Treat the graph as read-only once a Simulator holds it."""

    def __init__(self, graph: nx.Graph) -> None:
        self.graph = graph
        self.name: str = str(graph.graph.get("name", "map"))
        self._geo: dict[str, _NodeGeo] = _precompute(graph, self.name)
        self._arrivals: dict[tuple[str, str], _Arrival] = {}
        self._walks: dict[Pose, Walk | None] = {}
        self._succ: dict[Pose, Mapping[Frame, Pose]] = {}
        self._steps: dict[Pose, Mapping[Frame, Step]] = {}
        self._pose_graphs: dict[Pose, PoseGraph] = {}

    # ---- the advance -------------------------------------------------------------------------

    def walk(self, pose: Pose) -> Walk | None:
        """The advance from `pose`, or None when it is impossible (a room, or no hall within 30 degrees)."""
        try:
            return self._walks[pose]
        except KeyError:
            pass
        w = self._walk(pose)
        self._walks[pose] = w
        return w

    def _walk(self, pose: Pose) -> Walk | None:
        geo = self._node(pose.node)
        if geo.kind == "room":
            return None
        first = _straightest(geo.halls, pose.heading, FIRST_STEP_LIMIT, exclude=None)
        if first is None or first == "tie":
            return None
        visited = {pose.node}
        edge = (pose.node, first[0])
        nodes: list[WalkNode] = []
        while True:
            arrival = self._arrivals.get(edge) or self._arrive(*edge)
            nodes.append(arrival.node)
            visited.add(edge[1])
            if arrival.next is None:
                stop = arrival.stop
                break
            if arrival.next in visited:
                stop = "loop"
                break
            edge = (edge[1], arrival.next)
        end = nodes[-1]
        ahead = _straightest(self._geo[end.node].doorways, end.travel, AHEAD_LIMIT, exclude=None)
        door = Door("S", end.node, ahead[0], ahead[1]) if isinstance(ahead, tuple) else None  # not None, not "tie"
        return Walk(pose, tuple(nodes), door, stop)

    def _arrive(self, prev: str, cur: str) -> _Arrival:
        """What the walk sees on reaching `cur` from `prev`, and where it goes next (cached per hall edge)."""
        g = self._geo[cur]
        travel = dict(self._geo[prev].halls)[cur]
        nxt = _straightest(g.halls, travel, CONTINUE_LIMIT, exclude=prev)
        straight = None if nxt is None or nxt == "tie" else nxt[0]
        halls = _side_halls(g.halls, travel, prev, straight)
        doors = tuple(Door(s, cur, room, d) for room, d in g.doorways if (s := side_of(travel, d, SIDE_MIN_TURN)))
        stop = "end" if nxt is None else "tie" if nxt == "tie" else ""
        arrival = _Arrival(WalkNode(cur, travel, halls, doors), straight, stop)
        self._arrivals[prev, cur] = arrival
        return arrival

    # ---- frames ------------------------------------------------------------------------------

    def step(self, pose: Pose, frame: Frame) -> Step | None:
        """Execute one frame from `pose`: the new pose and the nodes walked, or None when infeasible."""
        return self._all_steps(pose).get(frame)

    def successors(self, pose: Pose) -> Mapping[Frame, Pose]:
        """Every feasible frame from `pose` and the pose it leads to (cached, read-only)."""
        try:
            return self._succ[pose]
        except KeyError:
            pass
        out = MappingProxyType({f: s.pose for f, s in self._all_steps(pose).items()})
        self._succ[pose] = out
        return out

    def _all_steps(self, pose: Pose) -> Mapping[Frame, Step]:
        try:
            return self._steps[pose]
        except KeyError:
            pass
        w = self.walk(pose)
        proxy = MappingProxyType(_execute_all(w) if w is not None else {})
        self._steps[pose] = proxy
        return proxy

    def why_infeasible(self, pose: Pose, frame: Frame) -> str:
        """One line saying why `frame` cannot be executed from `pose`; "" when it can."""
        geo = self._node(pose.node)
        if geo.kind == "room":
            return f"{pose.node} is a room: every frame is infeasible from inside a room"
        w = self.walk(pose)
        if w is None:
            first = _straightest(geo.halls, pose.heading, FIRST_STEP_LIMIT, exclude=None)
            if first == "tie":
                return f"two hallways are equally close to heading {_deg(pose.heading)} from {pose.node}: the way ahead is ambiguous"
            return f"no hallway within 30 degrees of heading {_deg(pose.heading)} from {pose.node}"
        if frame in self._all_steps(pose):
            return ""
        end = w.end.node
        if frame.side == "S":  # GHSZ is always feasible once the walk exists, so this is EDSZ
            return f"no door straight ahead at the end of the hall ({end})"
        found = len(w.entities(frame.entity, frame.side))
        one, many = _ENTITY_WORDS[frame.entity]
        side = _SIDE_WORDS[frame.side]
        if found == 0:
            return f"no {one} on the {side} along the hall to {end}"
        count = _NUMBER_WORDS[found] if found < len(_NUMBER_WORDS) else str(found)
        return f"only {count} {one if found == 1 else many} on the {side} along the hall to {end}"

    def follow(self, start: Pose, frames: Sequence[Frame]) -> FollowResult:
        """Follow `frames` from `start` frame by frame; stops at the first infeasible one."""
        frames = tuple(frames)
        self._node(start.node)
        poses: list[Pose] = []
        paths: list[tuple[str, ...]] = []
        pose = start
        for i, frame in enumerate(frames):
            s = self.step(pose, frame)
            if s is None:
                reason = f"frame {i + 1} ({frame}) from {pose}: {self.why_infeasible(pose, frame)}"
                return FollowResult(start, frames, tuple(poses), tuple(paths), i, reason, None)
            poses.append(s.pose)
            paths.append(s.path)
            pose = s.pose
        return FollowResult(start, frames, tuple(poses), tuple(paths), None, "", pose.node)

    # ---- search ------------------------------------------------------------------------------

    def pose_graph(self, start: Pose) -> PoseGraph:
        """The closure of `start` under `successors` as an integer table (cached per start pose)."""
        try:
            return self._pose_graphs[start]
        except KeyError:
            pass
        self._node(start.node)
        ids: dict[Pose, int] = {start: 0}
        rows: list[list[int]] = []
        queue: deque[Pose] = deque([start])
        while queue:
            pose = queue.popleft()
            row = [-1] * len(VALID_FRAMES)
            for frame, nxt in self.successors(pose).items():
                j = ids.get(nxt)
                if j is None:
                    j = ids[nxt] = len(ids)
                    queue.append(nxt)
                row[frame.index] = j
            rows.append(row)
        succ = np.array(rows, dtype=np.int32).reshape(len(rows), len(VALID_FRAMES))
        succ.setflags(write=False)
        pg = PoseGraph(tuple(ids), succ)
        self._pose_graphs[start] = pg
        return pg

    def plan(self, start: Pose, goal: str, max_frames: int = 3) -> list[tuple[Frame, ...]]:
        """ALL frame sequences of 1..max_frames frames whose final pose is at node `goal`.

        Sorted by length, then by the frames (Frame order: E before G, D before H, L < R < S,
        1 < 2 < 3 < Z). Searches the pose graph depth-first, pruning poses that cannot reach the
        goal in the frames left.
        """
        if goal not in self._geo:
            raise WayframeError(f"plan: goal node {goal!r} is not on map {self.name!r}")
        if max_frames < 0:
            raise WayframeError(f"plan: max_frames must be 0 or more, not {max_frames}")
        pg = self.pose_graph(start)
        n = len(pg.poses)
        # dist[p] = fewest frames from pose p to a pose at the goal (reverse BFS over the table)
        preds: list[list[int]] = [[] for _ in range(n)]
        for p in range(n):
            for q in pg.succ[p]:
                if q >= 0:
                    preds[int(q)].append(p)
        inf = max_frames + 1
        dist = [inf] * n
        queue = deque(p for p in range(n) if pg.poses[p].node == goal)
        for p in queue:
            dist[p] = 0
        while queue:
            q = queue.popleft()
            for p in preds[q]:
                if dist[p] == inf and dist[q] + 1 < inf:
                    dist[p] = dist[q] + 1
                    queue.append(p)
        out: list[tuple[Frame, ...]] = []
        succ = pg.succ.tolist()

        def dfs(p: int, prefix: tuple[Frame, ...]) -> None:
            left = max_frames - len(prefix)
            for fi, q in enumerate(succ[p]):
                if q < 0 or dist[q] > left - 1:
                    continue
                seq = prefix + (VALID_FRAMES[fi],)
                if dist[q] == 0:
                    out.append(seq)
                if left > 1:
                    dfs(q, seq)

        if max_frames > 0:
            dfs(0, ())
        out.sort(key=lambda seq: (len(seq), seq))
        return out

    # ---- helpers -----------------------------------------------------------------------------

    def _node(self, node: str) -> _NodeGeo:
        try:
            return self._geo[node]
        except KeyError:
            raise WayframeError(f"pose node {node!r} is not on map {self.name!r}") from None


def _precompute(graph: nx.Graph, name: str) -> dict[str, _NodeGeo]:
    """Per node: kind, hall neighbours with directions, doorways with directions (door -> room)."""
    xy: dict[str, tuple[float, float]] = {}
    for n, attrs in graph.nodes(data=True):
        try:
            xy[n] = (float(attrs["x"]), float(attrs["y"]))
        except (KeyError, TypeError, ValueError):
            raise WayframeError(f"map {name!r}, node {n!r}: missing or non-numeric coordinate x/y") from None
    halls: dict[str, list[tuple[str, float]]] = {n: [] for n in graph.nodes}
    doorways: dict[str, list[tuple[str, float]]] = {n: [] for n in graph.nodes}
    kind = {n: str(graph.nodes[n].get("kind", "")) for n in graph.nodes}
    for u, v, attrs in graph.edges(data=True):
        ek = attrs.get("kind")
        if xy[u] == xy[v]:
            raise WayframeError(f"map {name!r}, edge {u!r}-{v!r}: both ends share a position")
        if ek == "hall":
            halls[u].append((v, direction(*xy[u], *xy[v])))
            halls[v].append((u, direction(*xy[v], *xy[u])))
        elif ek == "doorway":
            if kind[v] == "room" and kind[u] != "room":
                door, room = u, v
            elif kind[u] == "room" and kind[v] != "room":
                door, room = v, u
            else:
                raise WayframeError(f"map {name!r}, doorway edge {u!r}-{v!r}: must join a room to a hallway node")
            doorways[door].append((room, direction(*xy[door], *xy[room])))
        else:
            raise WayframeError(f"map {name!r}, edge {u!r}-{v!r}: kind {ek!r} is neither 'hall' nor 'doorway'")
    return {n: _NodeGeo(kind[n], tuple(sorted(halls[n])), tuple(sorted(doorways[n]))) for n in graph.nodes}


def _straightest(
    edges: tuple[tuple[str, float], ...], heading: float, limit: float, exclude: str | None
) -> tuple[str, float] | str | None:
    """The edge deviating least from `heading` if within `limit`; "tie" when two are equally close."""
    best: tuple[str, float] | None = None
    best_dev = 0.0
    tie = False
    for to, d in edges:
        if to == exclude:
            continue
        dev = abs(turn(heading, d))
        if best is None or dev < best_dev - EPS_DEG:
            best, best_dev, tie = (to, d), dev, False
        elif dev <= best_dev + EPS_DEG:
            tie = True
    if best is None or not within(heading, best[1], limit):
        return None
    return "tie" if tie else best


def _side_halls(
    edges: tuple[tuple[str, float], ...], travel: float, arrived_from: str, straight: str | None
) -> tuple[SideHall, ...]:
    """Hall edges other than the arrival edge and the continuation, turning >= 45 degrees, ordered
    by side then by increasing turn (then neighbour id)."""
    found: list[tuple[str, float, str, float]] = []
    for to, d in edges:
        if to == arrived_from or to == straight:
            continue
        s = side_of(travel, d, SIDE_MIN_TURN)
        if s is not None:
            found.append((s, abs(turn(travel, d)), to, d))
    found.sort()
    return tuple(SideHall(s, d, to) for s, _, to, d in found)


def _execute_all(w: Walk) -> dict[Frame, Step]:
    """Every feasible frame along walk `w` and its step, in VALID_FRAMES order (one pass over the walk)."""
    full = (w.start.node,) + tuple(n.node for n in w.nodes)
    found: dict[tuple[str, str], list[tuple[int, SideHall | Door]]] = {k: [] for k in _KINDS}
    for i, wn in enumerate(w.nodes):
        for hall in wn.halls:
            found["H", hall.side].append((i, hall))
        for door in wn.doors:
            found["D", door.side].append((i, door))
    out: dict[Frame, Step] = {}
    for frame in VALID_FRAMES:
        if frame.side == "S":
            if frame.entity == "H":
                out[frame] = Step(Pose(w.end.node, w.end.travel), full)
            elif w.ahead is not None:
                out[frame] = Step(Pose(w.ahead.room, w.ahead.heading), full + (w.ahead.room,))
            continue
        items = found[frame.entity, frame.side]
        k = len(items) if frame.ordinal == "Z" else int(frame.ordinal)
        if not items or k > len(items):
            continue
        i, item = items[k - 1]
        path = full[: i + 2]
        if isinstance(item, Door):
            out[frame] = Step(Pose(item.room, item.heading), path + (item.room,))
        else:
            out[frame] = Step(Pose(full[i + 1], item.heading), path)
    return out


_KINDS = (("H", "L"), ("H", "R"), ("D", "L"), ("D", "R"))


def _deg(h: float) -> str:
    h = normalize_heading(h)
    return str(int(h)) if h == int(h) else f"{h:g}"
