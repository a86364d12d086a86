"""The default corpus synthesizer: route instructions with verified gold segments, from a seed.

A synthetic stand-in for the paper's corpus (SPEC §4), built in three steps:

1. Routes. Start poses are spread over the map's areas (round robin over `start_nodes`); for each,
   a seeded hill-climb picks `routes_per_start` goal rooms so that the expected frame distribution
   of the corpus has the shape of the paper's Table 1 and about 1.96 actions per instruction.
2. Gold frames. For each instruction the planner (`Simulator.plan`) lists every frame sequence that
   reaches the goal; the giver picks one, weighted by how natural it is (short, common frames) and
   by the giver's own route preferences. Every gold annotation is therefore follow-able.
3. Text. `corpus.phrasing` writes each segment and the text around it with the giver's habits;
   the text is tokenized and every segment's character span becomes a token span (a segment that
   would start or end inside a token is an internal error, never silently moved).

Everything is drawn from `numpy.random.default_rng` seeded by (seed, purpose, index), so the same
config gives identical rows and the same `Dataset.content_hash()`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from types import MappingProxyType

import networkx as nx
import numpy as np

from wayframe.corpus.datasets.dataset import Annotation, Dataset, Instruction
from wayframe.corpus.datasets.stats import PAPER_COUNTS
from wayframe.corpus.datasets.tokenizer import Token, tokenize
from wayframe.corpus.synth import phrasing
from wayframe.corpus.synth.givers import Style, make_givers
from wayframe.corpus.world.geometry import direction
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import PAPER_FRAMES, Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

PAPER_ACTIONS_PER_INSTRUCTION = 1.96
ANNOTATOR = "synth"
CREATED = datetime(2026, 1, 1, tzinfo=UTC)
"""Fixed annotation time of synthetic gold annotations (the output must not depend on the clock)."""

NATURALNESS: dict[str, float] = {
    "GHL1": 1.0,
    "GHR1": 1.0,
    "GHLZ": 0.8,
    "GHRZ": 0.8,
    "GHL2": 0.25,
    "GHR2": 0.2,
    "EDL1": 1.0,
    "EDR1": 1.0,
    "EDL2": 0.9,
    "EDR2": 0.9,
    "EDL3": 0.45,
    "EDR3": 0.3,
    "EDLZ": 0.6,
    "EDRZ": 0.5,
    "EDSZ": 1.0,
}
"""How readily a giver uses each frame when several routes reach the goal (the paper's 15)."""
SIDE_HALLS: dict[str, float] = {"GHL3": 0.15, "GHR3": 0.15}
"""Naturalness of third side halls, times the `side_halls` knob: rare in the paper's Table 1, common
in buildings. GHSZ stays out (the default floor plans never need it)."""
EXTRA_FRAME = 0.2
"""Weight factor per frame beyond the shortest plan: givers rarely take detours."""


@dataclass(frozen=True, slots=True)
class SynthesisConfig:
    """Knobs of the synthesizer (documented with their effect in docs/corpus.md)."""

    seed: int = 0
    instructions: int = 840
    start_poses: int = 15
    routes_per_start: int = 3
    givers: int = 40
    max_frames: int = 3
    ambiguity: float = 0.25
    """Probability (times the giver's propensity) of leaving out a slot the map resolves."""
    noise: float = 1.0
    """Multiplier on every giver's keyword typo rate."""
    verbosity: float = 1.0
    """Multiplier on clauses that describe no action inside segments."""
    period_inside_rate: float = 0.236
    """Fraction of segments with a sentence boundary inside (the paper: 389 of 1647)."""
    non_action_rate: float = 0.5
    """Scale of text outside segments: greetings, interjections, room descriptions, sign-offs."""
    paraphrase: float = 0.8
    """Probability that a phrasing is drawn from all paraphrases rather than the canonical one."""
    door_turns: float = 0.15
    """Probability that a door on a side is said with a turn verb ("hang a right through the 2nd doorway")."""
    relative_counting: float = 0.2
    """Probability that a count to 2 or 3 is said relatively or negated ("not this hall, the next")."""
    corrections: float = 0.03
    """Probability per segment of a correction or restart inside it ("turn left, sorry, right")."""
    terse: float = 0.12
    """Probability per instruction, times the giver's `terse`, of elliptical text ("2nd door left")."""
    side_landmarks: float = 0.08
    """Probability per segment of a landmark clause with a side word that is no action ("with the windows to your right")."""
    superlatives: float = 0.15
    """Probability that a first/last ordinal is said as "closest", "nearest", "farthest", "far"..."""
    abbreviations: float = 0.3
    """Probability per side word, times the giver's `abbrev` (0 for most givers), of "L", "rt", "RHS"."""
    openings: float = 0.25
    """Probability per instruction of an opening that leaves the start room ("exit the room and turn left.")."""
    closings: float = 0.3
    """Probability per instruction of a closing stop or wait clause ("... and stop", "wait there")."""
    turn_and_go: float = 0.25
    """Probability that a hall turn goes on in its clause ("turn left and walk down the hallway", one segment)."""
    side_halls: float = 1.0
    """Multiplier on the naturalness of third side halls (GHL3, GHR3) as gold frames (0 = never)."""
    hall_goals: float = 0.15
    """Probability per instruction that the walker is sent to a place in a hallway instead of the
    route's room: the final door frame is dropped, and the walk ends at the last hall turn or goes on
    to the end of the hall (GHSZ, "walk to the end of the hallway")."""

    def __post_init__(self) -> None:
        ints = {"instructions": 1, "start_poses": 1, "routes_per_start": 1, "givers": 1, "max_frames": 1}
        for name, low in ints.items():
            v = getattr(self, name)
            if not isinstance(v, int) or v < low:
                raise WayframeError(f"synthesis config: {name} must be an integer >= {low}, not {v!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise WayframeError(f"synthesis config: seed must be an integer >= 0, not {self.seed!r}")
        for name in ("ambiguity", "period_inside_rate", "paraphrase", "hall_goals", *LANGUAGE_KNOBS):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise WayframeError(f"synthesis config: {name} must be between 0 and 1, not {v!r}")
        for name in ("noise", "verbosity", "non_action_rate", "side_halls"):
            v = getattr(self, name)
            if not 0.0 <= v <= 10.0:
                raise WayframeError(f"synthesis config: {name} must be between 0 and 10, not {v!r}")

    def language(self) -> phrasing.Language:
        """The real-language rates handed to `phrasing`."""
        return phrasing.Language(**{k: getattr(self, k) for k in LANGUAGE_KNOBS})


LANGUAGE_KNOBS = (
    "door_turns",
    "relative_counting",
    "corrections",
    "terse",
    "side_landmarks",
    "superlatives",
    "abbreviations",
    "openings",
    "closings",
    "turn_and_go",
)
"""The knobs of the real-language phenomena (probabilities; `phrasing.Language` holds them)."""


@dataclass(frozen=True, slots=True)
class Route:
    """A start pose and a goal room, with every planned frame sequence that gets there."""

    id: str
    start: Pose
    goal: str
    area: str
    plans: tuple[tuple[Frame, ...], ...]


@dataclass(frozen=True)
class Synthesis:
    """The synthesized dataset, its routes and givers, and how often each phenomenon occurred."""

    dataset: Dataset
    routes: tuple[Route, ...]
    givers: tuple[Style, ...]
    phenomena: Mapping[str, int]
    segments: int


# ---- routes --------------------------------------------------------------------------------------


def start_poses(graph: nx.Graph, n: int) -> list[tuple[str, list[Pose]]]:
    """`n` start nodes taken round robin over the areas (in `start_nodes` order), each with the poses
    facing along its hall edges."""
    nodes = list(graph.graph.get("start_nodes") or [])
    if not nodes:
        raise WayframeError(f"map {graph.graph.get('name', '?')!r}: no start_nodes in the graph attributes")
    by_area: dict[str, list[str]] = {}
    for node in nodes:
        by_area.setdefault(str(graph.nodes[node]["area"]), []).append(node)
    if n > len(nodes):
        raise WayframeError(f"synthesis config: start_poses={n} but the map has only {len(nodes)} start nodes")
    chosen: list[str] = []
    queues = [list(v) for _, v in sorted(by_area.items())]
    while len(chosen) < n:
        for q in queues:
            if q and len(chosen) < n:
                chosen.append(q.pop(0))
    out = []
    for node in chosen:
        x, y = graph.nodes[node]["x"], graph.nodes[node]["y"]
        poses = [
            Pose(node, direction(x, y, graph.nodes[nb]["x"], graph.nodes[nb]["y"]))
            for nb in sorted(graph.neighbors(node))
            if graph.edges[node, nb].get("kind") == "hall"
        ]
        out.append((node, sorted(set(poses), key=lambda p: p.heading)))
    return out


def naturalness(side_halls: float = 1.0) -> dict[str, float]:
    """How readily a giver uses each frame: the paper's 15, and GHL3/GHR3 when `side_halls` > 0."""
    extra = {f: w * side_halls for f, w in SIDE_HALLS.items()} if side_halls > 0 else {}
    return {**NATURALNESS, **extra}


def natural_plans(
    sim: Simulator, start: Pose, goal: str, max_frames: int, side_halls: float = 1.0
) -> tuple[tuple[Frame, ...], ...]:
    """The planned sequences a giver might describe: the paper's 15 frames (and GHL3/GHR3 when
    `side_halls` > 0), at most one frame longer than the shortest plan."""
    known = naturalness(side_halls)
    plans = [p for p in sim.plan(start, goal, max_frames) if all(str(f) in known for f in p)]
    if not plans:
        return ()
    shortest = min(len(p) for p in plans)
    return tuple(p for p in plans if len(p) <= shortest + 1)


def plan_weights(plans: Sequence[tuple[Frame, ...]], style: Style | None = None, side_halls: float = 1.0) -> np.ndarray:
    """Probability of each plan being the one described: naturalness, detours, giver preferences."""
    known = naturalness(side_halls)
    shortest = min(len(p) for p in plans)
    w = np.empty(len(plans))
    for i, plan in enumerate(plans):
        v = EXTRA_FRAME ** (len(plan) - shortest)
        for f in plan:
            v *= known[str(f)]
            if style is not None:
                if f.action == "G":
                    v *= style.turns
                elif f.ordinal in ("2", "3"):
                    v /= style.turns
                if f.ordinal == "Z":
                    v *= style.ends
        w[i] = v
    return w / w.sum()


GOLD_FRAMES: tuple[Frame, ...] = (*PAPER_FRAMES, Frame.parse("GHL3"), Frame.parse("GHR3"))
"""Frames that can be gold: the paper's 15 and the third side halls (`SIDE_HALL_TARGET` each in the fit)."""
SIDE_HALL_TARGET = 10
"""Target count of GHL3 and of GHR3 per 1647 frames in the route fit (times `side_halls`): as rare as
Table 1's GHR2 and EDR3."""
_NF = len(GOLD_FRAMES)
LENGTH_SHARES = np.array([0.30, 0.45, 0.25])
"""Target share of instructions with 1, 2 and 3 actions (mean 1.95; the paper gives only the mean)."""


def _expected(plans: Sequence[tuple[Frame, ...]], side_halls: float = 1.0) -> np.ndarray:
    """Expected count of each of the 15 paper frames in one instruction of a route (average giver),
    followed by the probabilities that the instruction has 1, 2 or 3 actions."""
    out = np.zeros(_NF + 3)
    for p, plan in zip(plan_weights(plans, side_halls=side_halls), plans):
        for f in plan:
            out[_PAPER_INDEX[f]] += p
        out[_NF + min(len(plan), 3) - 1] += p
    return out


_PAPER_INDEX = {f: i for i, f in enumerate(GOLD_FRAMES)}


def _target_share(side_halls: float) -> np.ndarray:
    target = np.array([PAPER_COUNTS.get(str(f), SIDE_HALL_TARGET * side_halls) for f in GOLD_FRAMES], dtype=float)
    return target / target.sum()


def _objective(total: np.ndarray, n_routes: int, target_share: np.ndarray) -> float:
    """Distance of summed `_expected` vectors from Table 1's shape, 1.96 actions per instruction and
    a unimodal number of actions per instruction."""
    counts = total[:_NF]
    frames = counts.sum()
    share = counts / frames
    shape = float(np.sum((share - target_share) ** 2 / (target_share + 0.01)))
    per = frames / n_routes
    lengths = float(np.sum((total[_NF:] / n_routes - LENGTH_SHARES) ** 2))
    return shape + 0.5 * (per - PAPER_ACTIONS_PER_INSTRUCTION) ** 2 + 0.3 * lengths


def choose_routes(sim: Simulator, config: SynthesisConfig) -> tuple[Route, ...]:
    """Start poses and goal rooms whose expected frame distribution is closest to Table 1's shape."""
    graph = sim.graph
    rng = np.random.default_rng([config.seed, 0x7011])
    target = _target_share(config.side_halls)
    rooms = sorted(n for n, d in graph.nodes(data=True) if d.get("kind") == "room")
    # candidates[s][h] = list of (goal, plans, expected vector)
    candidates: list[list[list[tuple[str, tuple[tuple[Frame, ...], ...], np.ndarray]]]] = []
    nodes = start_poses(graph, config.start_poses)
    for _, poses in nodes:
        per_pose = []
        for pose in poses:
            reachable = _reachable_rooms(sim, pose, config.max_frames)
            cands = []
            for goal in rooms:
                if goal not in reachable:
                    continue
                plans = natural_plans(sim, pose, goal, config.max_frames, config.side_halls)
                if plans:
                    cands.append((goal, plans, _expected(plans, config.side_halls)))
            if len(cands) >= config.routes_per_start:
                per_pose.append(cands)
            else:
                per_pose.append([])
        if not any(per_pose):
            raise WayframeError(
                f"start node {nodes[len(candidates)][0]!r}: fewer than "
                f"{config.routes_per_start} rooms reachable in {config.max_frames} frames"
            )
        candidates.append(per_pose)
    k = config.routes_per_start
    # state: heading index and k distinct candidate indices per start node
    heading = [int(rng.choice([h for h, c in enumerate(per) if c])) for per in candidates]
    picks = [list(rng.choice(len(candidates[s][heading[s]]), size=k, replace=False)) for s in range(len(candidates))]

    def vec(s: int, j: int) -> np.ndarray:
        return candidates[s][heading[s]][j][2]

    total = sum((vec(s, j) for s in range(len(picks)) for j in picks[s]), np.zeros(_NF + 3))
    n_routes = len(picks) * k
    best = _objective(total, n_routes, target)
    for _ in range(12):  # hill-climb passes; converges in a few
        improved = False
        for s in rng.permutation(len(picks)):
            # try another heading for this start (its goals re-picked greedily)
            for h, cands in enumerate(candidates[s]):
                if h == heading[s] or not cands:
                    continue
                rest = total - sum((vec(s, j) for j in picks[s]), np.zeros(_NF + 3))
                chosen: list[int] = []
                acc = rest.copy()
                for _slot in range(k):
                    scores = [
                        (_objective(acc + c[2], n_routes, target), j) for j, c in enumerate(cands) if j not in chosen
                    ]
                    _, j = min(scores)
                    chosen.append(j)
                    acc = acc + cands[j][2]
                value = _objective(acc, n_routes, target)
                if value < best - 1e-12:
                    heading[s], picks[s], total, best, improved = h, chosen, acc, value, True
            for slot in range(k):
                cands = candidates[s][heading[s]]
                base = total - vec(s, picks[s][slot])
                scores = [
                    (_objective(base + c[2], n_routes, target), j) for j, c in enumerate(cands) if j not in picks[s]
                ]
                if not scores:
                    continue
                value, j = min(scores)
                if value < best - 1e-12:
                    picks[s][slot], total, best, improved = j, base + cands[j][2], value, True
        if not improved:
            break
    routes = []
    for s, (node, poses) in enumerate(nodes):
        pose = poses[heading[s]]
        for j in sorted(picks[s], key=lambda j: candidates[s][heading[s]][j][0]):
            goal, plans, _ = candidates[s][heading[s]][j]
            routes.append((str(graph.nodes[node]["area"]), node, goal, pose, plans))
    routes.sort(key=lambda r: (r[0], r[1], r[2]))
    width = max(2, len(str(len(routes))))
    return tuple(
        Route(f"R{i + 1:0{width}d}", pose, goal, area, plans) for i, (area, _, goal, pose, plans) in enumerate(routes)
    )


def _reachable_rooms(sim: Simulator, start: Pose, max_frames: int) -> set[str]:
    rooms: set[str] = set()
    frontier = [start]
    for _ in range(max_frames):
        nxt = []
        for pose in frontier:
            for q in sim.successors(pose).values():
                if sim.graph.nodes[q.node].get("kind") == "room":
                    rooms.add(q.node)
                else:
                    nxt.append(q)
        frontier = list(dict.fromkeys(nxt))
    return rooms


# ---- one instruction -----------------------------------------------------------------------------


def _resolved(sim: Simulator, pose: Pose, alternative: Frame, rest: Sequence[Frame]) -> bool:
    """True when reading a segment as `alternative` makes the rest of the instruction impossible:
    the map alone rules that reading out."""
    return not sim.follow(pose, (alternative, *rest)).ok


def omissions(sim: Simulator, pose: Pose, frame: Frame, rest: Sequence[Frame]) -> list[phrasing.Omit]:
    """The slots a giver could leave unsaid at this point because the map settles them."""
    out: list[phrasing.Omit] = []
    if frame.side == "S":
        return out
    other_side = "R" if frame.side == "L" else "L"
    if frame.action == "E" and _resolved(sim, pose, Frame("G", "H", frame.side, frame.ordinal), rest):
        out.append(phrasing.Omit(entity=True))
    if _resolved(sim, pose, Frame(frame.action, frame.entity, other_side, frame.ordinal), rest):
        out.append(phrasing.Omit(side=True))
    if frame.ordinal in ("1", "Z"):
        first = sim.step(pose, Frame(frame.action, frame.entity, frame.side, "1"))
        last = sim.step(pose, Frame(frame.action, frame.entity, frame.side, "Z"))
        unique = first is not None and last is not None and first.pose == last.pose
        if unique and (frame.entity == "D" or frame.ordinal == "Z"):
            out.append(phrasing.Omit(ordinal=True))
    return out


GHSZ = Frame("G", "H", "S", "Z")
DOOR_IN_CLOSING = 0.5
"""Probability that a door frame whose words leave the door out ("take the first right") is closed
by a stop clause that names it ("and wait in the doorway"): the door is said only outside the
segment (guidelines: the stop clause stays outside even when it mentions the door)."""
TO_HALL_END = 0.3
"""Share of hall goals that walk on to the end of the hall (GHSZ) when both endings are possible."""


def hall_goal_plan(
    sim: Simulator, start: Pose, plan: tuple[Frame, ...], ch: phrasing.Chooser
) -> tuple[Frame, ...] | None:
    """`plan` sent to a place in a hallway: without its final door frame, it ends at its last hall
    turn or walks on to the end of that hall (GHSZ); None when neither is possible."""
    kept = plan[:-1] if plan and plan[-1].action == "E" else plan
    pose = start
    for frame in kept:
        step = sim.step(pose, frame)
        assert step is not None, f"planned frame {frame} infeasible from {pose}"
        pose = step.pose
    endings: list[tuple[Frame, ...]] = []
    if kept and kept[-1].action == "G":
        endings.append(kept)
    if sim.step(pose, GHSZ) is not None:
        endings.append((*kept, GHSZ))
    if not endings:
        return None
    if len(endings) == 2:
        return endings[1] if ch.chance(TO_HALL_END) else endings[0]
    return endings[0]


def _instruction(
    index: int, route: Route, style: Style, sim: Simulator, config: SynthesisConfig, seen: Counter[str]
) -> tuple[str, tuple[Segment, ...], tuple[Token, ...], str]:
    """One instruction of `route` by `style`: its text, gold segments, tokens and goal node (rng
    from the index). The goal is the route's room unless the instruction has a hall goal."""
    rng = np.random.default_rng([config.seed, 0x1D5, index])
    lang = config.language()
    ch = phrasing.Chooser(rng, style, config.paraphrase, lang.superlatives)
    plans = route.plans
    plan = plans[int(rng.choice(len(plans), p=plan_weights(plans, style, config.side_halls)))]
    room: str | None = str(sim.graph.nodes[route.goal].get("label") or route.goal)
    goal = route.goal
    if config.hall_goals and ch.chance(config.hall_goals):
        to_hall = hall_goal_plan(sim, route.start, plan, ch)
        if to_hall is not None:
            plan, room = to_hall, None
            seen["hall_goal"] += 1
    pieces: list[phrasing.Piece] = []
    seps: list[str] = []
    local: Counter[str] = Counter()
    door_unsaid = False
    terse = bool(style.terse) and ch.chance(min(1.0, lang.terse * style.terse))
    chat = 0.0 if terse else config.non_action_rate * style.chatty

    def add(text: str, segment: int | None, sep: str | None = None) -> None:
        if pieces:
            after_mark = pieces[-1].text.endswith((":", ",", ".", "!", "?")) or pieces[-1].text in ("ok so", "so")
            if sep is None:
                sep = " " if after_mark else phrasing.separator(ch, style, local)
                if terse and sep not in (" ", ", "):
                    sep = " "
            seps.append(sep)
        piece = phrasing.finish(text, style, ch, config.noise, local, lang.abbreviations)
        pieces.append(phrasing.Piece(piece, segment))

    if terse:
        local["terse_instruction"] += 1
    if ch.chance(min(0.9, 0.5 * chat)):
        local["non_action"] += 1
        add(phrasing.non_action("start", ch, room), None)
    bare_opening = False
    if ch.chance(lang.openings):
        local["opening"] += 1
        text = phrasing.opening(ch)
        add(text, None)
        bare_opening = not text.endswith((".", ","))
    pose = route.start
    for i, frame in enumerate(plan):
        rest = plan[i + 1 :]
        omit = phrasing.Omit()
        p_omit = config.ambiguity * style.ambiguity
        for option in omissions(sim, pose, frame, rest):
            if ch.chance(p_omit):
                omit = option
                break
        ctx = phrasing.SegmentContext(
            index=i,
            count=len(plan),
            previous=plan[i - 1] if i else None,
            omit=omit,
            period_inside=ch.chance(config.period_inside_rate),
            verbosity=config.verbosity * style.verbosity,
            room=room if not rest else None,
            lang=lang,
            terse=terse,
            after_opening=bare_opening and i == 0,
        )
        if i > 0 and ch.chance(min(0.5, 0.12 * chat)):
            local["non_action"] += 1
            add(phrasing.non_action("middle", ch, room), None)
        if not terse and lang.side_landmarks and ch.chance(lang.side_landmarks / 2):
            local["side_landmark_outside"] += 1
            add(phrasing.side_landmark(ch, "outside") + ",", None)
        add(phrasing.segment_text(frame, ctx, ch, local), i, " " if ctx.after_opening else None)
        door_unsaid = frame.action == "E" and omit.entity
        if not terse and lang.side_landmarks and ch.chance(lang.side_landmarks / 2):
            local["landmark_after"] += 1
            add(phrasing.trailing_landmark(ch), None, ch.pick("trailsep", (" ", ", ")))
        step = sim.step(pose, frame)
        assert step is not None, f"planned frame {frame} infeasible from {pose}"
        pose = step.pose
    goal = pose.node
    if room is not None and not terse and ch.chance(0.08 * config.verbosity * style.verbosity):
        local["goal_after"] += 1  # the goal's number or description, outside the last segment
        tail = f"room {room}" if ch.chance(0.6) else ch.pick("goaltail", phrasing.GOAL_TAILS)
        add(tail, None, ", ")
    if (
        door_unsaid
        and lang.closings
        and room is not None
        and pieces[-1].segment is not None
        and ch.chance(DOOR_IN_CLOSING)
    ):
        local["closing"] += 1  # "[take the first right] and wait in the doorway": the door said only here
        local["door_in_closing"] += 1
        add(ch.pick("closing.door", phrasing.DOOR_CLOSINGS), None, " ")
    elif ch.chance(lang.closings):
        local["closing"] += 1
        if ch.chance(0.5) and pieces[-1].segment is not None:
            joined = phrasing.CLOSINGS_JOINED if room is not None else phrasing.hall_safe(phrasing.CLOSINGS_JOINED)
            add(ch.pick("closing.joined", joined), None, " ")
        else:
            add(phrasing.closing(ch, hall=room is None), None)
    if ch.chance(min(0.9, 0.7 * chat)):
        local["non_action"] += 1
        add(phrasing.non_action("end", ch, room), None)
    local.update(ch.seen)
    end = "." if ch.chance(style.punctuation) else ""
    if pieces[-1].text.endswith((".", "!", "?")):
        end = ""
    if not end and not pieces[-1].text.endswith((".", "!", "?")):
        local["missing_final_period"] += 1
    text, spans = phrasing.assemble(pieces, seps, end, style)
    tokens = tokenize(text)
    segments = tuple(
        Segment(*_token_span(tokens, a, b, text, f"instruction {index}"), frame) for (a, b), frame in zip(spans, plan)
    )
    seen.update(local)
    return text, segments, tokens, goal


def _token_span(tokens: Sequence[Token], a: int, b: int, text: str, where: str) -> tuple[int, int]:
    """Token indices covering exactly the characters `a .. b` (a segment never cuts a token)."""
    inside = [i for i, t in enumerate(tokens) if t.start >= a and t.end <= b]
    cut = [t for t in tokens if t.start < a < t.end or t.start < b < t.end]
    if not inside or cut:
        raise AssertionError(f"{where}: segment {text[a:b]!r} does not align with the tokens of {text!r}")
    return inside[0], inside[-1] + 1


# ---- the corpus ----------------------------------------------------------------------------------


def synthesize(config: SynthesisConfig = SynthesisConfig(), graph: nx.Graph | None = None) -> Synthesis:
    """A synthetic corpus on `graph` (default: the bundled floor), deterministic for `config`."""
    if graph is None:
        from wayframe.corpus.world.floor import default_map

        graph = default_map()
    sim = Simulator(graph)
    map_id = str(graph.graph.get("name", "default"))
    routes = choose_routes(sim, config)
    givers = make_givers(config.givers, config.seed)
    rng = np.random.default_rng([config.seed, 0xA55])
    counts = np.full(len(routes), config.instructions // len(routes))
    counts[rng.choice(len(routes), size=config.instructions % len(routes), replace=False)] += 1
    weights = np.array([g.weight for g in givers])
    slots: list[tuple[Route, Style]] = []
    for route, n in zip(routes, counts):
        if n <= len(givers):  # distinct givers per route, the prolific ones more often
            who = rng.choice(len(givers), size=int(n), replace=False, p=weights / weights.sum())
        else:
            who = rng.choice(len(givers), size=int(n), replace=True, p=weights / weights.sum())
        slots.extend((route, givers[int(g)]) for g in who)
    order = rng.permutation(len(slots))
    width = max(4, len(str(len(slots))))
    seen: Counter[str] = Counter()
    instructions: list[Instruction] = []
    annotations: list[Annotation] = []
    n_segments = 0
    for index, slot in enumerate(order):
        route, style = slots[int(slot)]
        text, segments, tokens, goal = _instruction(index, route, style, sim, config, seen)
        iid = f"s{index + 1:0{width}d}"
        instructions.append(
            Instruction(
                id=iid,
                text=text,
                tokens=tokens,
                giver=style.id,
                route=route.id if goal == route.goal else f"{route.id}-{goal}",
                map_id=map_id,
                start=route.start,
                goal=goal,
                area=route.area,
            )
        )
        annotations.append(Annotation(iid, ANNOTATOR, segments, CREATED, gold=True))
        n_segments += len(segments)
    dataset = Dataset(tuple(instructions), tuple(annotations), {map_id: graph})
    return Synthesis(dataset, routes, givers, MappingProxyType(dict(sorted(seen.items()))), n_segments)


def phenomenon_rates(synthesis: Synthesis) -> dict[str, float]:
    """Each phenomenon per segment (segment-level ones) or per instruction (the others)."""
    n_i = len(synthesis.dataset.instructions)
    return {k: v / (n_i if k in PER_INSTRUCTION else synthesis.segments) for k, v in synthesis.phenomena.items()}


PER_INSTRUCTION = frozenset(
    {
        "non_action",
        "missing_final_period",
        "run_on",
        "terse_instruction",
        "opening",
        "closing",
        "goal_after",
        "hall_goal",
        "door_in_closing",
    }
)
"""Phenomena counted per instruction (the others are counted per segment)."""


__all__ = [
    "PER_INSTRUCTION",
    "Route",
    "Synthesis",
    "SynthesisConfig",
    "choose_routes",
    "natural_plans",
    "omissions",
    "phenomenon_rates",
    "plan_weights",
    "start_poses",
    "synthesize",
]
