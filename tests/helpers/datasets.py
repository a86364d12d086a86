"""Dataset builders shared by the tests: generated follow-able datasets on the default map (`make_dataset`),
a slice of the bundled corpus (`corpus_slice`), a dataset folder writer, and the `seg` shorthand.
The toy floor's dataset is in toydata.py, the annotation workspace in workspace.py; fixtures in conftest.py."""

from __future__ import annotations

import random
from datetime import UTC, datetime, timedelta
from functools import cache
from pathlib import Path

from wayframe.corpus.datasets.dataset import Annotation, Dataset, Instruction, load_dataset, save_dataset
from wayframe.corpus.datasets.tokenizer import tokenize
from wayframe.corpus.world.floor import default_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

T0 = datetime(2026, 12, 1, 12, 0, tzinfo=UTC)
_SIM: Simulator | None = None


def seg(start: int, end: int, frame: str) -> Segment:
    """Segment(start, end, Frame.parse(frame))."""
    return Segment(start, end, Frame.parse(frame))


def sim() -> Simulator:
    global _SIM
    if _SIM is None:
        _SIM = Simulator(default_map())
    return _SIM


def start_poses() -> list[Pose]:
    """Start poses on the default floor from which some frame is feasible."""
    s = sim()
    out = []
    for node in default_map().graph["start_nodes"]:
        for heading in (0, 90, 180, 270):
            pose = Pose(node, heading)
            if s.successors(pose):
                out.append(pose)
    return out


def walk(rng: random.Random, start: Pose, n: int) -> tuple[Frame, ...]:
    """A random feasible frame sequence of up to `n` frames ending in a room (E) when possible."""
    s = sim()
    frames: list[Frame] = []
    pose = start
    for k in range(n):
        options = dict(s.successors(pose))
        if not options:
            break
        if k == n - 1 and any(f.action == "E" for f in options):
            options = {f: p for f, p in options.items() if f.action == "E"}
        frame = rng.choice(sorted(options))
        frames.append(frame)
        pose = options[frame]
        if frame.action == "E":
            break
    return tuple(frames)


def instruction_for(
    iid: str, start: Pose, frames: tuple[Frame, ...], rng: random.Random, **fields: str
) -> tuple[Instruction, tuple[Segment, ...]]:
    """English-ish text for `frames`, its tokens, and the gold segments (token spans)."""
    pieces = ["Hello."] if rng.random() < 0.3 else []
    spans = []
    for n, f in enumerate(frames):
        phrase = f.describe() + ("," if n + 1 < len(frames) else ".")
        if n:
            phrase = "then " + phrase
        pieces.append(phrase)
        spans.append((len(" ".join(pieces)) - len(phrase), f))
    text = " ".join(pieces)
    tokens = tokenize(text)
    starts = [t.start for t in tokens]
    segments = []
    for k, (char, frame) in enumerate(spans):
        s = starts.index(char)
        e = starts.index(spans[k + 1][0]) if k + 1 < len(spans) else len(tokens)
        if tokens[e - 1].text in ",.":
            e -= 1
        segments.append(Segment(s, e, frame))
    goal = sim().follow(start, frames).destination
    inst = Instruction(
        iid,
        text,
        tokens,
        fields.get("giver", f"g{rng.randrange(5)}"),
        fields.get("route", "r0"),
        "default",
        start,
        goal,
        fields.get("area", "A"),
    )
    return inst, tuple(segments)


def make_dataset(
    n: int = 12, annotators: tuple[str, ...] = ("alice",), *, seed: int = 0, disagree: float = 0.0, gold: bool = True
) -> Dataset:
    """`n` instructions annotated by every annotator; the first annotator's annotation is gold
    (when `gold`), others differ from the truth (last segment's frame changed or shortened) with
    probability `disagree`."""
    rng = random.Random(seed)
    poses = start_poses()
    instructions, annotations = [], []
    for k in range(n):
        start = rng.choice(poses)
        frames = walk(rng, start, rng.choice((1, 2, 2, 3)))
        inst, truth = instruction_for(f"i{k:04d}", start, frames, rng)
        instructions.append(inst)
        for j, who in enumerate(annotators):
            segs = truth
            if j and rng.random() < disagree:
                segs = perturb(truth, rng)
            annotations.append(
                Annotation(inst.id, who, segs, T0 + timedelta(minutes=k, seconds=j), gold=gold and j == 0)
            )
    return Dataset(tuple(instructions), tuple(annotations), {"default": default_map()})


def perturb(segments: tuple[Segment, ...], rng: random.Random) -> tuple[Segment, ...]:
    """Another annotator's reading: the last segment shortened by one token or given another frame."""
    last = segments[-1]
    if len(last) > 1 and rng.random() < 0.5:
        changed = Segment(last.start, last.end - 1, last.frame)
    else:
        other = [f for f in (Frame.parse("EDL1"), Frame.parse("EDR1"), Frame.parse("GHR1")) if f != last.frame]
        changed = Segment(last.start, last.end, rng.choice(other))
    return segments[:-1] + (changed,)


def write_dataset(folder: Path, ds: Dataset) -> Path:
    """Save `ds` as a dataset folder at `folder` (parents created); returns the folder."""
    folder.mkdir(parents=True, exist_ok=True)
    return save_dataset(ds, folder)


@cache
def corpus_slice(n: int = 96) -> Dataset:
    """The first `n` instructions of the bundled corpus with their annotations and maps."""
    ds = load_dataset()
    keep = [i for i in ds.instructions][:n]
    ids = {i.id for i in keep}
    return Dataset(keep, [a for a in ds.annotations if a.instruction_id in ids], ds.maps)
