"""Suggestion latency in the annotation UI (issue 5 target: p95 <= 100 ms on this 2-core machine).

On a fresh workspace made from the bundled corpus, with the bundled `fs-backend` model (trained
once and cached by `model.default_model`), driven headless with Textual's Pilot at 120x36:
- move: `n` (next instruction) until that instruction's k=5 suggestions are on screen; the app
  prefetches the next three in the queue, so this is the path an annotator walks;
- jump: open an instruction far down the queue (the `g` key), where nothing was prefetched: the
  cold path, suggestion computed after the move;
- accept: press enter on the pre-applied suggestion and time until the next instruction's
  suggestions are on screen, while the online `learn` step runs in its own worker;
- model: `Suggester.suggest` alone (k=5 decode plus following each analysis on the map);
- cursor: moving the token cursor (no model at all): the floor for any visible reaction of the UI;
- reference: the model's `predict(k=1)` alone, the floor for any suggestion; ratios against it.
Run: `.venv/bin/python bench/bench_suggest.py [N]` (N instructions per figure, default 120).
"""

from __future__ import annotations

import asyncio
import os
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path


def pct(values: list[float], q: float) -> float:
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q * (len(values) - 1))))]


def show(name: str, ms: list[float], ref: float) -> None:
    p50, p95 = statistics.median(ms), pct(ms, 0.95)
    print(
        f"{name:<10} n={len(ms):<4} p50 {p50:7.1f} ms   p95 {p95:7.1f} ms   max {max(ms):7.1f} ms"
        f"   p95/ref {p95 / ref:5.1f}x"
    )


async def in_app(folder: Path, n: int) -> tuple[list[float], ...]:
    """Latency from the key's action to the first screen paint that shows the new suggestions.

    The action is called as the binding would call it; painting is timed by wrapping the screen's
    compositor refresh (headless, so the terminal write itself is not included). Pilot's own
    key-press round trip (tens of ms of idle waiting) is deliberately left out."""
    from wayframe.annotate.app import AnnotateApp
    from wayframe.annotate.suggest import load_suggestion_model
    from wayframe.corpus.annotation.workspace import Workspace

    ws = Workspace.open(folder, "bench")
    app = AnnotateApp(ws, model_loader=lambda say: load_suggestion_model(None, say))
    moves: list[float] = []
    accepts: list[float] = []
    cursor: list[float] = []
    jumps: list[float] = []
    painted = [0.0]

    async def idle() -> None:
        while any(not w.is_finished for w in app.workers):
            await asyncio.sleep(0.005)

    async with app.run_test(size=(120, 36)) as pilot:
        await idle()
        await pilot.pause()
        screen = app.screen
        scr, se = app.annotation_screen, app.session
        paint = screen._compositor_refresh

        def timed_paint() -> None:
            paint()
            painted[0] = time.perf_counter()

        screen._compositor_refresh = timed_paint  # type: ignore[method-assign]

        async def timed(action, suggestions: bool = True) -> float:
            t = time.perf_counter()
            action()
            while suggestions and se.suggestions_for != se.current.id:
                await asyncio.sleep(0.0005)
            ready = time.perf_counter()
            while painted[0] < ready:
                await asyncio.sleep(0.0005)
            return (painted[0] - t) * 1000

        for _ in range(n):
            await idle()
            cursor.append(await timed(lambda: scr.action_move(1), suggestions=False))
        for _ in range(n):
            moves.append(await timed(scr.action_next))
        far = [i.id for i in ws.instructions][len(ws.instructions) // 2 :]
        random.Random(0).shuffle(far)
        for iid in far[: n // 2]:  # `g` jump: nothing prefetched for it
            await idle()
            jumps.append(await timed(lambda iid=iid: scr.load(iid)))
        for _ in range(n):
            await pilot.pause()  # the suggestion is painted (an accept needs it on screen)

            def accept() -> None:
                scr.action_accept()
                if se.message.startswith("the route does not reach"):
                    scr.action_accept()
                elif se.message.startswith("nothing to accept"):
                    scr.action_skip()

            accepts.append(await timed(accept))
        await idle()
    ws.close(compact_now=False)
    return moves, accepts, cursor, jumps


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 120
    from wayframe.annotate.suggest import Suggester, load_suggestion_model
    from wayframe.corpus.annotation.workspace import create_workspace
    from wayframe.corpus.datasets.dataset import load_dataset
    from wayframe.corpus.world.simulator import Simulator

    t = time.perf_counter()
    model, name = load_suggestion_model(None, print)
    print(f"model {name} ready in {time.perf_counter() - t:.1f} s")
    ds = load_dataset(None)
    sims = {m: Simulator(g) for m, g in ds.maps.items()}
    insts = list(ds.instructions)
    probe = insts[-n:]  # instructions the in-app runs below do not visit
    for inst in probe[:5]:  # compile the decoders once
        model.predict([x.text for x in inst.tokens], inst.start, sims[inst.map_id], 1)
    ref = []
    for inst in probe:
        t = time.perf_counter()
        model.predict([x.text for x in inst.tokens], inst.start, sims[inst.map_id], 1)
        ref.append((time.perf_counter() - t) * 1000)
    sug = Suggester(model, sims.__getitem__, k=5)
    alone = []
    for inst in probe:
        t = time.perf_counter()
        sug.suggest(inst)
        alone.append((time.perf_counter() - t) * 1000)
    with tempfile.TemporaryDirectory() as tmp:
        folder = create_workspace(Path(tmp) / "workspace")
        moves, accepts, cursor, jumps = asyncio.run(in_app(folder, n))
    r = statistics.median(ref)
    c = pct(cursor, 0.95)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"reference  predict k=1 p50 {r:.1f} ms")
    show("model", alone, r)
    show("cursor", cursor, r)
    show("move", moves, r)
    show("accept", accepts, r)
    show("jump", jumps, r)
    print(f"move p95 / cursor-move p95 {pct(moves, 0.95) / c:.1f}x  (a cursor move repaints the screen, no model)")
    print(f"target: p95 of move <= 100 ms: {'met' if pct(moves, 0.95) <= 100 else 'NOT met'}")


if __name__ == "__main__":
    main()
