"""Replay a gold set as an annotator would, through the annotation `Session` (no terminal): how
often the top suggestion is right as the online model learns, and how many keys each instruction
takes.

For each instruction of the set (corpus order), on a fresh workspace made from it, with the
bundled `fs-backend` model: open it, take the model's k=5 suggestions (the best is pre-applied, as
in the UI), then
- accept (enter, 1 key) when the top suggestion equals the gold segments;
- else correct it with the fewest keys among what the UI offers: another suggestion (its digit),
  nudging boundaries (`[ ] { }`) or moving one to the cursor (`(` `)`), retyping frames (`f` + the letters the frame entry needs)
  from any suggestion, deleting wrong segments and making missing ones (moving with h/l/w/b/home/
  end and > < between segments, selecting with `v` + moves or the phrase keys `a`/`e`, `m` + the frame), or from scratch
  (`X`); each plan is run on the editor and kept only if it ends on the gold; then enter;
- and the model learns from the accepted gold (one online step), as on enter in the UI.
Before learning, the top suggestion's follow-through is recorded (following its frames on the map
ends where the gold's frames end, without an impossible step); the same replay without learning
is the reference. Prints keys per instruction (median, p90) for accepted and corrected ones, and
for corrections of exactly one wrong boundary or frame; plots follow-through against the number
of instructions accepted to docs/replay_curve.png.

Run: `.venv/bin/python bench/bench_replay.py [DATASET] [--plot PATH]` (default corpus/data/dev-real).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wayframe.annotate.session import Session  # noqa: E402
from wayframe.annotate.state import Editor, EditRefused, FrameEntry, Snapshot, Span, word_class  # noqa: E402
from wayframe.annotate.suggest import Suggester  # noqa: E402
from wayframe.schema.segments import Segment  # noqa: E402

Step = tuple[int, Callable[[Editor], None]]  # (keys, the edit they make)


# ---- what the keys cost ---------------------------------------------------------------------------
def frame_keys(frame: object) -> int:
    """Letters typed in the frame entry until the frame is whole (completed slots are not typed)."""
    entry, typed = FrameEntry(), 0
    for k, ch in enumerate(str(frame)):
        if len(entry.slots) > k:
            continue  # completed for the annotator
        entry.type(ch)
        typed += 1
    assert entry.frame is not None and str(entry.frame) == str(frame)
    return typed


def moves_from(tokens: tuple[str, ...], pos: int, starts: tuple[int, ...] = ()) -> list[int]:
    """Where one cursor key goes from `pos`: h, l, w, b, home, end, and > < (segment starts)."""
    n = len(tokens)
    out = [max(0, pos - 1), min(n - 1, pos + 1), 0, n - 1]
    out += [min((s for s in starts if s > pos), default=pos), max((s for s in starts if s < pos), default=pos)]
    for direction in (1, -1):
        i = pos + direction
        while 0 <= i < n and not word_class(tokens[i]):
            i += direction
        out.append(i if 0 <= i < n else (n - 1 if direction > 0 else 0))
    return out


def distances(tokens: tuple[str, ...], start: int, starts: tuple[int, ...] = ()) -> list[int]:
    """Fewest cursor keys from `start` to every token (breadth-first over the moves)."""
    dist = [-1] * len(tokens)
    dist[start] = 0
    todo = deque([start])
    while todo:
        p = todo.popleft()
        for q in moves_from(tokens, p, starts):
            if dist[q] < 0:
                dist[q] = dist[p] + 1
                todo.append(q)
    return dist


def go_to(ed: Editor, targets: set[int]) -> Step:
    """The cheapest cursor move onto one of `targets`."""
    dist = distances(ed.tokens, ed.cursor, tuple(s.start for s in ed.spans))
    best = min(targets, key=lambda t: (dist[t], t))
    return dist[best], lambda e, t=best: e.move_to(t)


def select_keys(ed: Editor, lo: int, hi: int) -> int:
    """Keys to select tokens lo..hi-1 with the cursor on lo: `v` + moves, or `a`/`e` + nudges."""
    dist = distances(ed.tokens, lo)
    by_moves = 1 + dist[hi - 1] if hi - 1 != lo else 0
    scratch = Editor(ed.tokens, Snapshot(cursor=lo))
    scratch.select_phrase()
    phrase, keys = 1, scratch.cursor
    best = by_moves if hi - 1 != lo else 0
    for grows in range(8):
        best = min(best, phrase + grows + abs(keys - (hi - 1)))
        if keys >= hi - 1 or keys >= ed.n - 1:
            break
        scratch.grow_phrase()
        keys = scratch.cursor
    return best


# ---- plans ------------------------------------------------------------------------------------------
def run(ed: Editor, steps: list[Step]) -> None:
    for _, change in steps:
        change(ed)


def copy_of(ed: Editor) -> Editor:
    return Editor(ed.tokens, Snapshot(ed.spans, ed.cursor, None, ed.suggested))


def fix_in_place(ed: Editor, gold: tuple[Segment, ...]) -> list[Step]:
    """Same number of segments: move each boundary with nudges, retype each wrong frame."""
    if len(ed.spans) != len(gold):
        raise EditRefused("not the same number of segments")
    steps: list[Step] = []
    for i, g in enumerate(gold):
        for edge in ("start", "end"):
            span = ed.spans[i]
            now, want = (span.start, g.start) if edge == "start" else (span.end, g.end)
            if now == want:
                continue
            outside = {span.start - 1} if edge == "start" and span.start > 0 else set()
            if edge == "end" and span.end < ed.n:
                outside = {span.end}
            move = go_to(ed, set(range(span.start, span.end)) | outside)
            here = want if edge == "start" else want - 1  # `(` / `)`: the boundary to the cursor
            jump = go_to(ed, {here})
            if jump[0] + 1 < move[0] + abs(want - now):
                jump[1](ed)
                step: Step = (1, lambda e, edge=edge: e.edge_to_cursor(edge))  # type: ignore[misc]
                step[1](ed)
                steps += [jump, step]
                continue
            steps.append(move)
            move[1](ed)
            delta = 1 if want > now else -1
            for _ in range(abs(want - now)):
                step = (1, lambda e, edge=edge, d=delta: e.nudge(edge, d))  # type: ignore[misc]
                step[1](ed)
                steps.append(step)
        span = ed.spans[i]
        if span.frame != g.frame:
            move = go_to(ed, set(range(span.start, span.end)))
            steps.append(move)
            move[1](ed)
            step = (1 + frame_keys(g.frame), lambda e, f=g.frame: e.set_frame(f))
            step[1](ed)
            steps.append(step)
    return steps


def rebuild(ed: Editor, gold: tuple[Segment, ...], *, scratch: bool) -> list[Step]:
    """Delete the segments that are not gold (or all: `X`), then make each missing one."""
    steps: list[Step] = []
    wanted = {(g.start, g.end, g.frame) for g in gold}
    if scratch and ed.spans:
        step: Step = (1, lambda e: e.clear())
        step[1](ed)
        steps.append(step)
    while True:
        wrong = [s for s in ed.spans if (s.start, s.end, s.frame) not in wanted]
        if not wrong:
            break
        move = go_to(ed, set(range(wrong[0].start, wrong[0].end)))
        steps.append(move)
        move[1](ed)
        step = (1, lambda e: e.delete_segment())
        step[1](ed)
        steps.append(step)
    have = {(s.start, s.end, s.frame) for s in ed.spans}
    for g in gold:
        if (g.start, g.end, g.frame) in have:
            continue
        move = go_to(ed, {g.start})
        steps.append(move)
        move[1](ed)
        keys = select_keys(ed, g.start, g.end) + 1 + frame_keys(g.frame)

        def make(e: Editor, g: Segment = g) -> None:
            e.move_to(g.start)
            if g.end - 1 != g.start:
                e.toggle_anchor()
                e.move_to(g.end - 1)
            e.make_segment(g.frame)

        make(ed)
        steps.append((keys, make))
    return steps


def cheapest(session: Session, gold: tuple[Segment, ...]) -> tuple[int, list[Step], str]:
    """The fewest keys (enter included) that turn the open instruction into `gold`, with the plan."""
    ed = session.editor
    assert ed is not None
    options: list[tuple[int, list[Step], str]] = []
    for s in session.suggestions:
        start: list[Step] = []
        if s.rank > 1:
            start = [(1, lambda e, s=s: e.apply([Span(x.start, x.end, x.frame) for x in s.segments], suggested=True))]
        for name, plan in (
            ("nudge", lambda e: fix_in_place(e, gold)),
            ("remake", lambda e: rebuild(e, gold, scratch=False)),
        ):
            trial = copy_of(ed)
            try:
                run(trial, start)
                steps = start + plan(trial)
            except EditRefused:
                continue
            if tuple(Segment(x.start, x.end, x.frame) for x in trial.spans) == gold:
                options.append((sum(k for k, _ in steps) + 1, steps, name if steps != start else "alternative"))
    trial = copy_of(ed)
    steps = rebuild(trial, gold, scratch=True)
    options.append((sum(k for k, _ in steps) + 1, steps, "scratch"))
    return min(options, key=lambda o: o[0])


# ---- the replay ------------------------------------------------------------------------------------
@dataclass
class Outcome:
    iid: str
    keys: int
    top_right: bool
    follows: bool
    how: str
    one_off: bool


def follows_through(sim: object, inst: object, segments: tuple[Segment, ...], gold: tuple[Segment, ...]) -> bool:
    got = sim.follow(inst.start, [s.frame for s in segments])  # type: ignore[attr-defined]
    want = sim.follow(inst.start, [s.frame for s in gold])  # type: ignore[attr-defined]
    return got.failed_at is None and got.destination == want.destination


def one_off(top: tuple[Segment, ...], gold: tuple[Segment, ...]) -> bool:
    """The top suggestion differs from gold by exactly one boundary or one frame."""
    if len(top) != len(gold):
        return False
    diffs = sum((a.start != b.start) + (a.end != b.end) + (a.frame != b.frame) for a, b in zip(top, gold))
    return diffs == 1


def replay(dataset: str, model: object, *, learn: bool) -> list[Outcome]:
    from wayframe.corpus.annotation.workspace import Workspace, create_workspace

    with tempfile.TemporaryDirectory() as tmp:
        folder = create_workspace(Path(tmp) / "ws", dataset)
        ws = Workspace.open(folder, "replay")
        session = Session(ws)
        suggester = Suggester(model, ws.simulator, k=5)
        session.model_ready(suggester)
        out = []
        for inst in ws.instructions:
            gold_ann = ws.dataset.gold(inst.id)
            if gold_ann is None or not gold_ann.segments:
                continue
            gold = tuple(sorted(gold_ann.segments))
            session.open(inst.id)
            suggestions = suggester.suggest(inst)
            session.receive(inst.id, session.editor.generation, suggestions)
            top = tuple(sorted(suggestions[0].segments)) if suggestions else ()
            sim = ws.simulator(inst.map_id)
            right = top == gold
            if not learn:
                out.append(Outcome(inst.id, 0, right, follows_through(sim, inst, top, gold), "", False))
                continue
            if right:
                keys, steps, how = 1, [], "accept"
            else:
                keys, steps, how = cheapest(session, gold)
                for _, change in steps:
                    session.edit(change)
            got = session.framed_segments()
            assert tuple(sorted(got)) == gold, (inst.id, got, gold, how)
            session.finish("done", got, "suggestion" if right else "edited")
            suggester.learn(inst, got)
            out.append(Outcome(inst.id, keys, right, follows_through(sim, inst, top, gold), how, one_off(top, gold)))
        ws.close(compact_now=False)
    return out


def pct(values: list[int], q: float) -> float:
    values = sorted(values)
    return float(values[min(len(values) - 1, int(round(q * (len(values) - 1))))]) if values else float("nan")


def rolling(flags: list[bool], window: int) -> list[float]:
    out, run_sum = [], 0
    for i, f in enumerate(flags):
        run_sum += f
        if i >= window:
            run_sum -= flags[i - window]
        out.append(run_sum / min(i + 1, window))
    return out


def plot(learned: list[Outcome], frozen: list[Outcome], path: Path, window: int, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = list(range(1, len(learned) + 1))
    fig, ax = plt.subplots(figsize=(7.5, 4.2), dpi=110)
    ax.plot(x, rolling([o.follows for o in learned], window), label="top suggestion follows through, learning online")
    ax.plot(x, rolling([o.follows for o in frozen], window), "--", label="same, without learning (shipped model)")
    ax.plot(x, rolling([o.top_right for o in learned], window), ":", label="top suggestion equals gold, learning")
    ax.set_xlabel("instructions accepted")
    ax.set_ylabel(f"share (rolling mean over {window})")
    ax.set_ylim(0, 1)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", nargs="?", default=str(ROOT / "corpus" / "data" / "dev-real"))
    parser.add_argument("--plot", default=str(ROOT / "docs" / "replay_curve.png"))
    parser.add_argument("--window", type=int, default=25)
    args = parser.parse_args(argv)
    from wayframe.model.io.default_model import default_model
    from wayframe.model.io.modelfile import load_model, model_bytes

    base = model_bytes(default_model("fs-backend"))
    with tempfile.NamedTemporaryFile(suffix=".npz") as f:
        f.write(base)
        f.flush()
        t0 = time.perf_counter()
        learned = replay(args.dataset, load_model(f.name), learn=True)
        t1 = time.perf_counter()
        frozen = replay(args.dataset, load_model(f.name), learn=False)
    name = Path(args.dataset).name
    n = len(learned)
    accepted = [o.keys for o in learned if o.top_right]
    corrected = [o.keys for o in learned if not o.top_right]
    single = [o.keys for o in learned if o.one_off]
    print(f"replay of {name}: {n} instructions with gold, fs-backend (bundled), k=5 ({t1 - t0:.0f} s)")
    print(
        f"  top suggestion = gold: {len(accepted)} / {n} learning online "
        f"({sum(o.top_right for o in frozen)} without learning)"
    )
    follows = sum(o.follows for o in learned)
    print(f"  top suggestion follows through: {follows} / {n} learning ({sum(o.follows for o in frozen)} without)")
    half = n // 2
    for label, part in (("first half", learned[:half]), ("second half", learned[half:])):
        print(
            f"    {label}: follows through {sum(o.follows for o in part) / len(part):.0%}, "
            f"equals gold {sum(o.top_right for o in part) / len(part):.0%}"
        )
    print("  keys per instruction (enter included):")
    print(
        f"    accepted as suggested  n={len(accepted):<4} median {pct(accepted, 0.5):.0f}  p90 {pct(accepted, 0.9):.0f}"
    )
    print(
        f"    corrected              n={len(corrected):<4} median {pct(corrected, 0.5):.0f}  "
        f"p90 {pct(corrected, 0.9):.0f}  max {max(corrected, default=0)}"
    )
    print(
        f"    one wrong boundary/frame n={len(single):<4} median {pct(single, 0.5):.0f}  "
        f"p90 {pct(single, 0.9):.0f}  max {max(single, default=0)}  "
        f"(within 6 keys: {sum(k <= 6 for k in single)} / {len(single)})"
    )
    hows: dict[str, int] = {}
    for o in learned:
        hows[o.how] = hows.get(o.how, 0) + 1
    print("  how: " + ", ".join(f"{k} {v}" for k, v in sorted(hows.items(), key=lambda kv: -kv[1])))
    everything = [o.keys for o in learned]
    print(f"  all: {sum(everything)} keys, {statistics.mean(everything):.1f} per instruction")
    plot(learned, frozen, Path(args.plot), args.window, f"Replay of {name} ({n} instructions)")
    print(f"  plot: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
