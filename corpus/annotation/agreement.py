"""Inter-annotator agreement: segment F1 (exact, overlap), token kappa, frame confusion, destinations.

Works on the Arrow tables of a dataset (`instructions`, `annotations`), columnar throughout, so a
workspace of 100,000 doubly-annotated instructions is measured in seconds. Only annotations whose
status counts as finished (`done`) take part; an instruction is measured when two or more
annotators have finished it.

Measures (per annotator pair and pooled over all pairs):
- exact segment F1: a segment of one annotator matches a segment of the other with the same
  boundaries and frame (symmetric: F1 = 2 matches / (segments of a + segments of b));
- overlap segment F1: SPEC §5 overlap semantics, one annotator taken as gold, the other as
  predicted (the F1 is symmetric);
- token-level Cohen's kappa over IOB2 tags (sklearn), and Fleiss' kappa over every annotator of an
  instruction when some instruction has more than two;
- Krippendorff's alpha (the `krippendorff` package, nominal), per pair and over every annotator:
  per token (its IOB2 tag is the value) and per frame slot (the action, entity, side or ordinal of
  the frame of the segment covering the token; `O` outside every segment); units with a single
  rating drop out, as alpha prescribes, so instructions with three annotators count all three;
- frame confusion: each segment of `a` is paired with the segment of `b` it overlaps most (ties:
  the same frame first, then the earlier one; `-` when it overlaps none; segments of `b` that no segment of `a` overlaps appear as `- -> frame`);
- destination agreement: both annotations, followed on the map from the start pose, end at the same
  node (two failures count as agreeing on "nowhere"), and the share where both reach the goal.

Imported corpus gold is not an annotator: `imported_annotators` names the bundled corpora's gold
annotators (`synth`, `real-gold`) and, in a workspace, every annotator with gold rows but no
journal (gold that came in with `corpus import` or the dataset the workspace was made from).
The CLI leaves them out unless asked (`--include-imported`), and then labels them.
"""

from __future__ import annotations

import os
from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass, field, replace
from itertools import combinations

import numpy as np
import pandas as pd
import pyarrow as pa

from wayframe.corpus.datasets.columns import FINISHED, annotation_rows, destinations
from wayframe.schema.frames import FILLERS, SLOTS, VALID_FRAMES
from wayframe.schema.segments import TAGS

NONE = "-"
"""The confusion-matrix label for 'no segment there'."""

_FRAME_CODE = {str(f): i for i, f in enumerate(VALID_FRAMES)}
BUNDLED_GOLD = ("synth", "real-gold")
"""The gold annotators of the bundled corpora (the synthesizer; the hand gold of dev-real, real-train)."""
ALPHA_KINDS = ("token", *SLOTS)
"""What Krippendorff's alpha is measured on: the IOB2 tag, then each frame slot."""
_OUTSIDE_SLOT = 99  # the slot value of a token outside every segment


def _slot_table(slot: str) -> np.ndarray:
    """Tag code -> the value of `slot` in the tag's frame (`_OUTSIDE_SLOT` for O)."""
    table = np.full(len(TAGS), _OUTSIDE_SLOT, dtype=np.int16)
    k = SLOTS.index(slot)
    for f, frame in enumerate(VALID_FRAMES):
        value = FILLERS[slot].index(str(frame)[k])
        table[1 + 2 * f] = table[2 + 2 * f] = value
    return table


_SLOT_TABLES = {slot: _slot_table(slot) for slot in SLOTS}


def imported_annotators(folder: str | os.PathLike[str], annotations: pa.Table) -> frozenset[str]:
    """Annotators whose rows are imported corpus gold rather than someone's work here (module doc)."""
    from pathlib import Path

    names = set(annotations.column("annotator").unique().to_pylist())
    found = {n for n in BUNDLED_GOLD if n in names}
    journals = Path(folder) / "journals"
    if journals.is_dir():
        with_journal = {p.stem for p in journals.glob("*.jsonl")}
        gold = annotations.filter(annotations.column("gold"))
        found |= set(gold.column("annotator").unique().to_pylist()) - with_journal - {"adjudicator"}
    return frozenset(found)


# ----------------------------------------------------------------------------- table helpers


def _ranges(starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Concatenation of `arange(s, s + n)` for every (s, n), without a Python loop."""
    starts = np.asarray(starts, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.int64)
    keep = lengths > 0
    starts, lengths = starts[keep], lengths[keep]
    if len(lengths) == 0:
        return np.zeros(0, dtype=np.int64)
    ends = np.cumsum(lengths)
    steps = np.ones(int(ends[-1]), dtype=np.int64)
    steps[0] = starts[0]
    steps[ends[:-1]] = starts[1:] - (starts[:-1] + lengths[:-1] - 1)
    return np.cumsum(steps)


def token_tags(rows: pd.DataFrame, segs: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """IOB2 tag codes (indices into `schema.segments.TAGS`) of every token of every annotation row,
    concatenated in row order, and the offset of each row's first token."""
    n = rows["n_tokens"].to_numpy(dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(n)[:-1]]) if len(n) else np.zeros(0, dtype=np.int64)
    codes = np.zeros(int(n.sum()), dtype=np.int16)
    if len(segs):
        pos = pd.Index(rows["row"]).get_indexer(segs["row"])
        base = offsets[pos] + segs["start"].to_numpy()
        length = (segs["end"] - segs["start"]).to_numpy()
        frame = segs["frame"].map(_FRAME_CODE).to_numpy(dtype=np.int64)
        codes[_ranges(base, length)] = np.repeat(2 + 2 * frame, length)
        codes[base] = 1 + 2 * frame
    return codes, offsets


# ----------------------------------------------------------------------------- measures


def fleiss_kappa(counts: np.ndarray) -> float:
    """Fleiss' kappa of an items x categories count matrix; items may have different numbers of
    raters (each at least two): P_i = (sum_j n_ij^2 - n_i) / (n_i (n_i - 1)), p_j pooled."""
    counts = np.asarray(counts, dtype=np.float64)
    n_i = counts.sum(axis=1)
    if counts.size == 0 or np.any(n_i < 2):
        raise ValueError("Fleiss' kappa needs at least two ratings per item")
    p_i = ((counts**2).sum(axis=1) - n_i) / (n_i * (n_i - 1))
    p_j = counts.sum(axis=0) / n_i.sum()
    p_bar, p_e = p_i.mean(), float((p_j**2).sum())
    return 1.0 if p_e == 1.0 else float((p_bar - p_e) / (1.0 - p_e))


def cohen_kappa(a: np.ndarray, b: np.ndarray) -> float:
    """Cohen's kappa of two label arrays (sklearn); 1.0 when both use one identical label only."""
    from sklearn.metrics import cohen_kappa_score

    if len(a) == 0:
        return float("nan")
    if np.array_equal(a, b):
        return 1.0
    return float(cohen_kappa_score(a, b))


PACKAGE_CELLS = 4_000_000
"""The `krippendorff` package builds a units x values x values array; above this many cells (about
4,000 doubly-annotated instructions' tokens) alpha is computed from the same coincidences without
it, from the reliability matrix directly (the same nominal formula; tests check both agree)."""


def nominal_alpha(data: np.ndarray, *, package_cells: int = PACKAGE_CELLS) -> float:
    """Krippendorff's alpha (nominal) of a reliability matrix: one row per annotator, one column
    per unit (a token), values >= 0, -1 where the annotator did not rate the unit. 1.0 when every
    pairable rating has one and the same value (no disagreement is possible; the package refuses
    that case); NaN without a unit rated twice.

    Small inputs go to `krippendorff.alpha`; large ones use alpha = 1 - D_o / D_e with
    D_o = sum over units of (m_u^2 - e_u) / (m_u - 1), e_u the ordered pairs of the unit's ratings
    (a rating with itself included) that agree, and D_e = (n^2 - sum_c n_c^2) / (n - 1), n_c the
    pairable ratings of value c (Krippendorff 2011), counted column-wise with no sorting."""
    data = np.asarray(data)
    if not np.issubdtype(data.dtype, np.signedinteger):
        data = data.astype(np.int64)
    rated = data >= 0
    m = rated.sum(axis=0, dtype=np.int64)
    pairable = m >= 2
    if not pairable.all():  # a unit rated once is not pairable
        data, rated, m = data[:, pairable], rated[:, pairable], m[pairable]
    if data.shape[1] == 0:
        return float("nan")
    n_c = np.bincount(data[rated])
    present = np.flatnonzero(n_c)
    if len(present) < 2:
        return 1.0
    if data.shape[1] * len(present) ** 2 <= package_cells:
        import krippendorff

        code = np.full(n_c.shape[0], -1, dtype=np.int64)
        code[present] = np.arange(len(present))
        counts = np.zeros((data.shape[1], len(present)))
        unit = np.broadcast_to(np.arange(data.shape[1]), data.shape)
        np.add.at(counts, (unit[rated], code[data[rated]]), 1.0)
        return float(krippendorff.alpha(value_counts=counts, level_of_measurement="nominal"))
    mf = m.astype(np.float64)
    agree = mf.copy()  # each rating agrees with itself
    for a in range(data.shape[0]):
        for b in range(a + 1, data.shape[0]):
            agree += 2.0 * (rated[a] & rated[b] & (data[a] == data[b]))
    d_o = float(((mf**2 - agree) / (mf - 1)).sum())
    total = float(n_c.sum())
    d_e = (total**2 - float((n_c.astype(np.float64) ** 2).sum())) / (total - 1)
    return 1.0 - d_o / d_e


def _f1(p_hits: int, p_total: int, r_hits: int, r_total: int) -> float:
    p = p_hits / p_total if p_total else 1.0
    r = r_hits / r_total if r_total else 1.0
    return 2 * p * r / (p + r) if p + r else 0.0


@dataclass(frozen=True, slots=True)
class PairAgreement:
    """Agreement of two annotators on the instructions both finished."""

    a: str
    b: str
    instructions: int
    identical: int  # instructions with exactly the same segments
    segments_a: int
    segments_b: int
    exact_matches: int
    overlap_hits_a: int  # segments of a overlapping a same-frame segment of b
    overlap_hits_b: int
    tokens: int
    kappa: float
    same_destination: int
    both_reach_goal: int
    with_goal: int  # shared instructions that have a goal
    alpha: float = float("nan")  # Krippendorff's alpha over the tokens' IOB2 tags

    @property
    def exact_f1(self) -> float:
        return _f1(self.exact_matches, self.segments_b, self.exact_matches, self.segments_a)

    @property
    def overlap_f1(self) -> float:
        return _f1(self.overlap_hits_b, self.segments_b, self.overlap_hits_a, self.segments_a)

    @property
    def destination_agreement(self) -> float:
        return self.same_destination / self.instructions if self.instructions else float("nan")


@dataclass(frozen=True)
class AgreementReport:
    """Per-pair figures, pooled figures, Fleiss' kappa and the frame confusion."""

    pairs: tuple[PairAgreement, ...]
    overall: PairAgreement | None
    fleiss: float | None  # None unless some instruction has more than two annotators
    fleiss_instructions: int
    confusion: pd.DataFrame  # rows: frame of the first annotator of a pair, cols: the second's
    annotators: tuple[str, ...]
    multi_annotated: int  # instructions finished by two or more annotators
    counts: dict[str, int] = field(default_factory=dict)  # finished annotations per annotator
    alpha: dict[str, float] = field(default_factory=dict)  # ALPHA_KINDS -> alpha over every annotator
    imported: frozenset[str] = frozenset()  # annotators that are imported corpus gold (labelled)

    def label(self, name: str) -> str:
        """An annotator's name as reports print it: imported gold is marked."""
        return f"{name} (imported)" if name in self.imported else name

    def to_dict(self) -> dict:
        def pair(p: PairAgreement) -> dict:
            return {
                "a": p.a,
                "b": p.b,
                "instructions": p.instructions,
                "identical": p.identical,
                "exact_f1": p.exact_f1,
                "overlap_f1": p.overlap_f1,
                "kappa": p.kappa,
                "alpha": p.alpha,
                "destination_agreement": p.destination_agreement,
                "both_reach_goal": p.both_reach_goal,
                "with_goal": p.with_goal,
                "segments_a": p.segments_a,
                "segments_b": p.segments_b,
                "tokens": p.tokens,
            }

        conf = self.confusion
        return {
            "annotators": list(self.annotators),
            "finished": self.counts,
            "multi_annotated": self.multi_annotated,
            "pairs": [pair(p) for p in self.pairs],
            "overall": pair(self.overall) if self.overall else None,
            "fleiss_kappa": self.fleiss,
            "krippendorff_alpha": dict(self.alpha),
            "imported": sorted(self.imported),
            "fleiss_instructions": self.fleiss_instructions,
            "confusion": {r: {c: int(v) for c, v in conf.loc[r].items() if v} for r in conf.index},
        }


def agreement(
    instructions: pa.Table,
    annotations: pa.Table,
    maps: Mapping[str, object] | None = None,
    *,
    statuses: Iterable[str] = FINISHED,
    imported: Collection[str] = (),
) -> AgreementReport:
    """Agreement among the annotators of the instructions finished by two or more of them.
    `maps` (map id -> graph) enables destination agreement; without it those counts are zero.
    `imported` names annotators that are imported gold (they take part; reports label them)."""
    rows, segs = annotation_rows(instructions, annotations, statuses=statuses)
    rows = rows[rows["n_tokens"].notna()]
    # one judgement per (instruction, annotator): the last row wins if a table holds duplicates
    rows = rows.drop_duplicates(["instruction_id", "annotator"], keep="last")
    counts = rows.groupby("annotator").size()
    per_inst = rows.groupby("instruction_id")["annotator"].transform("size")
    rows = rows[per_inst.to_numpy() >= 2].reset_index(drop=True)
    segs = segs[segs["row"].isin(rows["row"])].reset_index(drop=True)
    annotators = tuple(sorted(rows["annotator"].unique()))
    labels = [NONE] + [str(f) for f in VALID_FRAMES]
    confusion = pd.DataFrame(0, index=labels, columns=labels, dtype=np.int64)
    if rows.empty:
        return AgreementReport(
            (),
            None,
            None,
            0,
            confusion,
            annotators,
            0,
            {str(k): int(v) for k, v in counts.items()},
            imported=frozenset(imported) & set(annotators),
        )

    if maps:
        rows["destination"] = destinations(rows, maps).to_numpy()
    else:
        rows["destination"] = None
    codes, offsets = token_tags(rows, segs)
    rows["offset"] = offsets
    seg_cols = ["instruction_id", "start", "end", "frame"]

    pairs: list[PairAgreement] = []
    pooled_a: list[np.ndarray] = []
    pooled_b: list[np.ndarray] = []
    for a, b in combinations(annotators, 2):
        ra = rows[rows["annotator"] == a]
        rb = rows[rows["annotator"] == b]
        both = ra.merge(rb, on="instruction_id", suffixes=("_a", "_b"))
        if both.empty:
            continue
        shared = both["instruction_id"]
        sa = segs[(segs["annotator"] == a) & segs["instruction_id"].isin(shared)]
        sb = segs[(segs["annotator"] == b) & segs["instruction_id"].isin(shared)]
        sa = sa.assign(ida=np.arange(len(sa)))
        sb = sb.assign(idb=np.arange(len(sb)))
        exact = len(sa[seg_cols].merge(sb[seg_cols], on=seg_cols))
        same_frame = sa.merge(sb, on=["instruction_id", "frame"], suffixes=("_a", "_b"))
        hit = (same_frame["start_a"] < same_frame["end_b"]) & (same_frame["start_b"] < same_frame["end_a"])
        same_frame = same_frame[hit]
        n = both["n_tokens_a"].to_numpy()
        ta = codes[_ranges(both["offset_a"].to_numpy(), n)]
        tb = codes[_ranges(both["offset_b"].to_numpy(), n)]
        pooled_a.append(ta)
        pooled_b.append(tb)
        _confuse(confusion, sa, sb)
        goal = both["goal_a"].notna().to_numpy()
        dest_a, dest_b = both["destination_a"].to_numpy(), both["destination_b"].to_numpy()
        same_dest = np.array([x == y for x, y in zip(dest_a, dest_b)], dtype=bool)
        reach = (
            goal
            & np.array([x is not None and x == g for x, g in zip(dest_a, both["goal_a"])], dtype=bool)
            & np.array([y is not None and y == g for y, g in zip(dest_b, both["goal_a"])], dtype=bool)
        )
        pairs.append(
            PairAgreement(
                a=a,
                b=b,
                instructions=len(both),
                identical=int((both["key_a"] == both["key_b"]).sum()),
                segments_a=len(sa),
                segments_b=len(sb),
                exact_matches=exact,
                overlap_hits_a=int(same_frame["ida"].nunique()),
                overlap_hits_b=int(same_frame["idb"].nunique()),
                tokens=len(ta),
                kappa=cohen_kappa(ta, tb),
                alpha=nominal_alpha(np.stack([ta, tb])),
                same_destination=int(same_dest.sum()) if maps else 0,
                both_reach_goal=int(reach.sum()) if maps else 0,
                with_goal=int(goal.sum()),
            )
        )
    alphas = _alphas(rows, codes)
    overall = _pool(pairs, np.concatenate(pooled_a), np.concatenate(pooled_b)) if pairs else None
    if overall is not None:
        overall = replace(overall, alpha=alphas["token"])
    fleiss, fleiss_n = _fleiss(rows, codes)
    return AgreementReport(
        tuple(pairs),
        overall,
        fleiss,
        fleiss_n,
        confusion,
        annotators,
        int(rows["instruction_id"].nunique()),
        {str(k): int(v) for k, v in counts.items()},
        alphas,
        frozenset(imported) & set(annotators),
    )


def _reliability(rows: pd.DataFrame, codes: np.ndarray) -> np.ndarray:
    """The annotators x tokens matrix of tag codes (-1: not annotated) over every token of the
    instructions in `rows` (the unit of alpha: one token of one instruction)."""
    inst_code = pd.factorize(rows["instruction_id"])[0]
    who = pd.factorize(rows["annotator"])[0]
    n = rows["n_tokens"].to_numpy(dtype=np.int64)
    inst_tokens = np.zeros(inst_code.max() + 1, dtype=np.int64)
    inst_tokens[inst_code] = n
    inst_off = np.concatenate([[0], np.cumsum(inst_tokens)[:-1]])
    unit = _ranges(inst_off[inst_code], n)
    data = np.full((who.max() + 1, int(inst_tokens.sum())), -1, dtype=np.int16)
    data[np.repeat(who, n), unit] = codes[_ranges(rows["offset"].to_numpy(), n)]
    return data


def _alphas(rows: pd.DataFrame, codes: np.ndarray) -> dict[str, float]:
    """Krippendorff's alpha over every annotator: per token (IOB2 tag) and per frame slot."""
    data = _reliability(rows, codes)
    out = {"token": nominal_alpha(data)}
    missing = data < 0
    for slot in SLOTS:
        values = _SLOT_TABLES[slot][np.where(missing, 0, data)]
        out[slot] = nominal_alpha(np.where(missing, -1, values))
    return out


def _confuse(confusion: pd.DataFrame, sa: pd.DataFrame, sb: pd.DataFrame) -> None:
    """Add to `confusion` each segment of a against the segment of b it overlaps most."""
    cross = sa.merge(sb, on="instruction_id", suffixes=("_a", "_b"))
    overlap = np.minimum(cross["end_a"], cross["end_b"]) - np.maximum(cross["start_a"], cross["start_b"])
    cross = cross.assign(overlap=overlap, differ=cross["frame_a"] != cross["frame_b"])[overlap > 0]
    # largest overlap; on a tie the same frame, then the earlier segment
    best = cross.sort_values(
        ["ida", "overlap", "differ", "start_b"], ascending=[True, False, True, True]
    ).drop_duplicates("ida")
    matched = pd.crosstab(best["frame_a"], best["frame_b"])
    for fa, row in matched.iterrows():
        for fb, v in row.items():
            confusion.loc[fa, fb] += int(v)
    lone_a = sa.loc[~sa["ida"].isin(best["ida"]), "frame"].value_counts()
    lone_b = sb.loc[~sb["idb"].isin(cross["idb"]), "frame"].value_counts()
    for f, v in lone_a.items():
        confusion.loc[f, NONE] += int(v)
    for f, v in lone_b.items():
        confusion.loc[NONE, f] += int(v)


def _pool(pairs: list[PairAgreement], tags_a: np.ndarray, tags_b: np.ndarray) -> PairAgreement:
    """Micro-average over pairs; the pooled kappa is Cohen's kappa over all pairs' token pairs."""
    tot = {
        f: sum(getattr(p, f) for p in pairs)
        for f in (
            "instructions",
            "identical",
            "segments_a",
            "segments_b",
            "exact_matches",
            "overlap_hits_a",
            "overlap_hits_b",
            "tokens",
            "same_destination",
            "both_reach_goal",
            "with_goal",
        )
    }
    return PairAgreement(a="all", b="pairs", kappa=cohen_kappa(tags_a, tags_b), **tot)


def _fleiss(rows: pd.DataFrame, codes: np.ndarray) -> tuple[float | None, int]:
    """Fleiss' kappa over every token of the instructions finished by 2+ annotators, computed
    only when some instruction has more than two (for two it is Scott's pi, close to Cohen's).
    Counted sparsely: (token, tag) pairs, never a tokens x 37 matrix."""
    raters = rows.groupby("instruction_id")["annotator"].transform("size").to_numpy()
    if raters.max(initial=0) <= 2:
        return None, 0
    inst_code = pd.factorize(rows["instruction_id"])[0]
    n = rows["n_tokens"].to_numpy(dtype=np.int64)
    inst_tokens = np.zeros(inst_code.max() + 1, dtype=np.int64)
    inst_tokens[inst_code] = n
    inst_off = np.concatenate([[0], np.cumsum(inst_tokens)[:-1]])
    token = _ranges(inst_off[inst_code], n)
    tag = codes[_ranges(rows["offset"].to_numpy(), n)].astype(np.int64)
    pair, count = np.unique(token * len(TAGS) + tag, return_counts=True)
    n_i = np.bincount(token).astype(np.float64)
    n_i = n_i[n_i > 0]
    sumsq = np.bincount(pair // len(TAGS), weights=count.astype(np.float64) ** 2)
    sumsq = sumsq[np.bincount(token) > 0]
    p_i = (sumsq - n_i) / (n_i * (n_i - 1))
    p_j = np.bincount(tag, minlength=len(TAGS)) / len(tag)
    p_e = float((p_j**2).sum())
    kappa = 1.0 if p_e == 1.0 else float((p_i.mean() - p_e) / (1.0 - p_e))
    return kappa, int(rows["instruction_id"].nunique())
