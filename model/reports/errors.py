"""Error analysis of one system against another from a results table, without retraining
(`wayframe report errors`): frame confusion, per-slot error rates, failure categories, success by
giver / route / start area / length / number of actions, instructions one system gets wrong and
the other right (with both routes drawn on the map), and the worst givers and routes.

Failure categories. Each failed instruction gets one *cause*, checked in this order on the graph
of overlaps between gold and predicted segments:
`split segment` (a gold segment overlaps two or more predicted ones), `merged segments` (a
predicted segment overlaps two or more gold ones), `missing segment` (a gold segment overlaps
none), `extra segment` (a predicted segment overlaps none); otherwise the segments pair up one to
one and the cause is `one slot wrong: <slot>` (one frame differs, in one slot), `one frame wrong
(several slots)` or `several frames wrong`. Its *outcome* is `infeasible frame` (following stopped
at a frame impossible from the pose reached) or `feasible but wrong place`.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wayframe.model.reports.confusion import confusion
from wayframe.model.reports.confusion import result_segments as _segs
from wayframe.model.reports.document import Pre, Section, table, write_report
from wayframe.schema.frames import SLOTS
from wayframe.schema.segments import Segment

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.model.evaluation.runs import LoadedResults

LENGTH_BINS: tuple[tuple[int, int], ...] = ((1, 10), (11, 20), (21, 30), (31, 40), (41, 10**9))


def shared(a: Segment, b: Segment) -> int:
    """Tokens two segments share."""
    return max(0, min(a.end, b.end) - max(a.start, b.start))


def best_matches(gold: Sequence[Segment], pred: Sequence[Segment]) -> list[tuple[Segment, Segment]]:
    """Each gold segment with the predicted segment sharing most tokens with it (earliest on ties);
    gold segments that overlap nothing are left out."""
    out = []
    for g in gold:
        hits = [p for p in pred if g.overlaps(p)]
        if hits:
            out.append((g, max(hits, key=lambda p: (shared(g, p), -p.start))))
    return out


def slot_errors(rows: Sequence[Mapping[str, Any]]) -> dict[str, tuple[int, int, int]]:
    """slot -> (wrong, wrong alone, matched gold segments) over each gold segment's best match;
    'alone' = the frames differ in that slot only. The 'frame' entry counts any difference."""
    wrong: Counter[str] = Counter()
    alone: Counter[str] = Counter()
    n = 0
    for r in rows:
        for g, p in best_matches(_segs(r, "gold_segments"), _segs(r, "pred_segments")):
            n += 1
            diff = [s for s in SLOTS if g.frame.slot(s) != p.frame.slot(s)]
            wrong.update(diff)
            wrong["frame"] += bool(diff)
            if len(diff) == 1:
                alone[diff[0]] += 1
    alone["frame"] = sum(alone[s] for s in SLOTS)
    return {s: (wrong[s], alone[s], n) for s in (*SLOTS, "frame")}


def cause(gold: Sequence[Segment], pred: Sequence[Segment]) -> str:
    """The failure cause of one instruction (order in the module docstring)."""
    g_hits = [sum(g.overlaps(p) for p in pred) for g in gold]
    p_hits = [sum(p.overlaps(g) for g in gold) for p in pred]
    if any(h >= 2 for h in g_hits):
        return "segmentation: split segment"
    if any(h >= 2 for h in p_hits):
        return "segmentation: merged segments"
    if any(h == 0 for h in g_hits):
        return "segmentation: missing segment"
    if any(h == 0 for h in p_hits):
        return "segmentation: extra segment"
    pairs = best_matches(gold, pred)
    diffs = [[s for s in SLOTS if g.frame.slot(s) != p.frame.slot(s)] for g, p in pairs]
    wrong = [d for d in diffs if d]
    if not wrong:
        return "frames right, still failed"
    if len(wrong) == 1:
        return f"one slot wrong: {wrong[0][0]}" if len(wrong[0]) == 1 else "one frame wrong (several slots)"
    return "several frames wrong"


def outcome(row: Mapping[str, Any]) -> str:
    if row["success"]:
        return "reached the goal"
    return "infeasible frame" if row["failed_at"] is not None else "feasible but wrong place"


def length_bin(n: int) -> str:
    for lo, hi in LENGTH_BINS:
        if lo <= n <= hi:
            return f"{lo}+ tokens" if hi >= 10**9 else f"{lo}-{hi} tokens"
    return "0 tokens"


def _rate(xs: Sequence[bool]) -> str:
    return f"{100 * float(np.mean(xs)):.1f}" if len(xs) else "–"


def breakdown(
    rows: Sequence[Mapping[str, Any]],
    other: Mapping[str, Mapping[str, Any]],
    key: str,
    system: str,
    against: str,
    *,
    sort_by_value: bool = True,
):
    """Success of both systems grouped by one property of the instruction."""
    keyf = {
        "giver": lambda r: r["giver"],
        "route": lambda r: r["route"],
        "start area": lambda r: r["area"],
        "length": lambda r: length_bin(len(r["tokens"])),
        "actions": lambda r: f"{len(r['gold_segments'])} action(s)",
    }[key]
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(keyf(r), []).append(r)
    numeric = key in ("length", "actions")  # "11-20 tokens", "41+ tokens", "2 action(s)": by the leading number
    order = sorted(groups, key=lambda k: (int(re.match(r"\d+", k).group()), k) if numeric else (0, k))  # type: ignore[union-attr]
    out = [
        (
            k,
            len(groups[k]),
            _rate([r["success"] for r in groups[k]]),
            _rate([other[r["instruction_id"]]["success"] for r in groups[k] if r["instruction_id"] in other]),
        )
        for k in order
    ]
    return table((key, "instructions", f"{system} %", f"{against} %"), out, f"Follow-through by {key}")


def worst(rows: Sequence[Mapping[str, Any]], key: str, limit: int = 5, min_n: int = 3):
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r[key], []).append(r)
    ranked = sorted(
        (k for k, v in groups.items() if len(v) >= min_n),
        key=lambda k: (np.mean([r["success"] for r in groups[k]]), -len(groups[k]), k),
    )[:limit]
    out = []
    for k in ranked:
        failed = [r for r in groups[k] if not r["success"]]
        causes = Counter(cause(_segs(r, "gold_segments"), _segs(r, "pred_segments")) for r in failed)
        top = ", ".join(f"{c} ({n})" for c, n in causes.most_common(2)) or "–"
        out.append((k, len(groups[k]), _rate([r["success"] for r in groups[k]]), top))
    return table(
        (key, "instructions", "follow-through %", "most common causes"),
        out,
        f"Worst {key}s (at least {min_n} instructions)",
    )


def show_segments(tokens: Sequence[str], segments: Sequence[Segment]) -> str:
    return "  ".join(f"[{' '.join(tokens[s.start : s.end])}] {s.frame}" for s in segments) or "(no segments)"


def route_nodes(sim: Any, start: Any, frames: Sequence[Any]) -> list[str]:
    """The nodes walked following `frames` from `start`, up to the first infeasible frame."""
    return list(sim.follow(start, tuple(frames)).route)


def drawn(graph: nx.Graph, sim: Any, row: Mapping[str, Any], frames: Sequence[Any], width: int, height: int) -> str:
    from wayframe.corpus.world.render import render_map
    from wayframe.model.evaluation.runs import pose_of

    start = pose_of(row["start"])
    return render_map(
        graph, width=width, height=height, pose=start, route=route_nodes(sim, start, frames), goal=row["goal"]
    ).text


def contrast_section(
    title: str,
    wrong_rows: Sequence[Mapping[str, Any]],
    other: Mapping[str, Mapping[str, Any]],
    system: str,
    against: str,
    maps: Mapping[str, nx.Graph],
    limit: int,
    width: int,
    height: int,
) -> Section:
    from wayframe.corpus.world.simulator import Simulator

    sec = Section(title)
    sec.add(
        f"{len(wrong_rows)} instruction(s); showing {min(limit, len(wrong_rows))} (by instruction id). "
        "Maps: the arrow is the start pose, heavy lines the route walked, the goal is marked."
    )
    sims: dict[str, Simulator] = {}
    for r in wrong_rows[:limit]:
        o = other[r["instruction_id"]]
        toks = r["tokens"]
        sub = Section(f"{r['instruction_id']} — giver {r['giver']}, route {r['route']}, area {r['area']}", level=3)
        sub.add(
            f"Text: {r['text']}",
            f"Gold: `{show_segments(toks, _segs(r, 'gold_segments'))}` (goal {r['goal']})",
            f"{system}: `{show_segments(toks, _segs(r, 'pred_segments'))}` → {_where(r)}; cause: "
            f"{cause(_segs(r, 'gold_segments'), _segs(r, 'pred_segments')) if not r['success'] else '–'}",
            f"{against}: `{show_segments(toks, _segs(o, 'pred_segments'))}` → {_where(o)}",
        )
        graph = maps.get(r["map_id"])
        if graph is not None:
            sim = sims.get(r["map_id"]) or sims.setdefault(r["map_id"], Simulator(graph))
            for name, row in ((system, r), (against, o)):
                frames = [s.frame for s in _segs(row, "pred_segments")]
                sub.add(f"Route of {name}:", Pre(drawn(graph, sim, r, frames, width, height)))
        sec.blocks.append(sub)  # type: ignore[arg-type]
    return sec


def _where(row: Mapping[str, Any]) -> str:
    if row["success"]:
        return f"reaches {row['goal']}"
    if row["failed_at"] is not None:
        return f"frame {row['failed_at'] + 1} infeasible"
    return f"ends at {row['pred_destination']}"


def _flatten(sections: Sequence[Section]) -> list[Section]:
    out: list[Section] = []
    for s in sections:
        subs = [b for b in s.blocks if isinstance(b, Section)]
        out.append(Section(s.title, [b for b in s.blocks if not isinstance(b, Section)], s.level))
        out += subs
    return out


def build_sections(
    loaded: LoadedResults,
    system: str,
    against: str,
    partition: str | None = None,
    *,
    limit: int = 8,
    width: int = 110,
    height: int = 34,
) -> tuple[list[Section], str]:
    """The error report's sections and the partition analysed."""
    from wayframe.model.reports.evaluation_report import PARTITION_TITLES, SYNTHETIC_NOTE, plot_confusion, rows_by
    from wayframe.schema.errors import WayframeError

    groups = rows_by(loaded.table)
    parts = sorted({p for p, _ in groups})
    systems = sorted({s for _, s in groups})
    part = partition or ("mixed" if "mixed" in parts else parts[0] if parts else "")
    if part not in parts:
        raise WayframeError(f"--partition {part}: not in the results (they hold {', '.join(parts) or 'nothing'})")
    for name, flag in ((system, "--system"), (against, "--against")):
        if (part, name) not in groups:
            raise WayframeError(
                f"{flag} {name}: not in the results for partition {part} (they hold {', '.join(systems)})"
            )
    if system == against:
        raise WayframeError(f"--system and --against are both {system}; choose two different systems")
    rows, other_rows = groups[(part, system)], groups[(part, against)]
    other = {r["instruction_id"]: r for r in other_rows}
    n, ok = len(rows), sum(r["success"] for r in rows)
    info = loaded.info
    intro = Section("About").add(
        SYNTHETIC_NOTE,
        f"`{system}` against `{against}` on the {PARTITION_TITLES.get(part, part)} "
        f"({info.folds} folds, seed {info.seed}, dataset `{info.dataset}`, hash `{info.dataset_hash[:16]}…`): "
        f"{system} reaches the goal on {ok}/{n} ({100 * ok / max(n, 1):.1f}%), {against} on "
        f"{sum(r['success'] for r in other_rows)}/{len(other_rows)}.",
    )
    matrix, labels = confusion(rows)
    conf = Section("Frame confusion").add(
        table(
            ("gold \\ predicted", *labels),
            [(lab, *(str(int(v)) if v else "·" for v in matrix[i])) for i, lab in enumerate(labels)],
            f"{system}: gold frame (rows) vs predicted frame (columns) over overlapping segments",
        ),
        plot_confusion(matrix, labels, f"Frame confusion of {system} ({part}), log colour scale", "error_confusion"),
    )
    se, so = slot_errors(rows), slot_errors(other_rows)
    slots = Section("Per-slot error rates").add(
        "Over each gold segment paired with the predicted segment sharing most tokens with it: how often "
        "each slot is wrong, and how often it is the only wrong slot ('alone'). Row 'frame': any slot wrong "
        "(its 'alone' column: exactly one slot wrong). Action and entity can only change together "
        "(G goes with H, E with D), so neither is ever wrong alone.",
        table(
            (
                "slot",
                f"{system} wrong %",
                f"{system} alone %",
                f"{against} wrong %",
                f"{against} alone %",
                "matched segments",
            ),
            [
                (
                    s,
                    _pct(se[s][0], se[s][2]),
                    _pct(se[s][1], se[s][2]),
                    _pct(so[s][0], so[s][2]),
                    _pct(so[s][1], so[s][2]),
                    f"{se[s][2]} / {so[s][2]}",
                )
                for s in se
            ],
        ),
    )
    cats: dict[str, Counter[str]] = {}
    for name, rs in ((system, rows), (against, other_rows)):
        c: Counter[str] = Counter()
        for r in rs:
            if not r["success"]:
                c[cause(_segs(r, "gold_segments"), _segs(r, "pred_segments"))] += 1
                c[f"→ {outcome(r)}"] += 1
        cats[name] = c
    keys = sorted(set(cats[system]) | set(cats[against]), key=lambda k: (k.startswith("→"), k))
    failures = Section("Failure categories").add(
        "Causes (one per failed instruction, first that applies: split, merged, missing, extra segment, "
        "then wrong slots) and outcomes (→ rows).",
        table(("category", system, against), [(k, cats[system][k], cats[against][k]) for k in keys]),
    )
    by = Section("Success by instruction property")
    for key in ("giver", "route", "start area", "length", "actions"):
        by.add(breakdown(rows, other, key, system, against))
    wrong_right = [r for r in rows if not r["success"] and other.get(r["instruction_id"], {}).get("success")]
    right_wrong = [
        o
        for o in other_rows
        if not o["success"] and {r["instruction_id"]: r for r in rows}.get(o["instruction_id"], {}).get("success")
    ]
    mine = {r["instruction_id"]: r for r in rows}
    c1 = contrast_section(
        f"{system} wrong, {against} right", wrong_right, other, system, against, loaded.maps, limit, width, height
    )
    c2 = contrast_section(
        f"{against} wrong, {system} right", right_wrong, mine, against, system, loaded.maps, limit, width, height
    )
    worst_sec = Section("Worst givers and routes (to guide annotation)").add(worst(rows, "giver"), worst(rows, "route"))
    return _flatten([intro, conf, slots, failures, by, worst_sec, c1, c2]), part


def _pct(a: int, b: int) -> str:
    return f"{100 * a / b:.1f}" if b else "–"


def write_error_report(
    loaded: LoadedResults,
    out: str | Path,
    system: str = "fs-backend",
    against: str = "crf",
    partition: str | None = None,
    *,
    limit: int = 8,
    force: bool = True,
) -> tuple[Path, Path]:
    """Write `errors.md` (+ plots) and the self-contained `errors.html` into `out`."""
    sections, part = build_sections(loaded, system, against, partition, limit=limit)
    title = f"Error analysis: {system} vs {against} ({part} partition)"
    return write_report(Path(out), "errors", title, sections, force=force)
