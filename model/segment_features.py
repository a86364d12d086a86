"""Features that span a segment `[q, r)`, decomposed so that all (q, r) scores come from prefix sums.

A segment's feature vector is the sum of these families (prefix before `:`), each depending on one
boundary token, on the length, or on counts inside the segment:

| family | example | depends on | why |
| --- | --- | --- | --- |
| `seg-bias` | `seg-bias` | nothing | a prior for starting a segment |
| `first:`, `last:` | `first:w=take`, `last:kw=ent:door` | token q, token r-1 | how actions are opened and closed |
| `before:`, `after:` | `before:w=then`, `after:w=<s>` | token q-1, token r | the words just outside: clause joiners, punctuation |
| `len:` | `len:7-8` | r - q (bucketed) | segment length prior (Table 1: 7 to 18 tokens) |
| `has:` | `has:ord:2` | count of the class in q..r-1 > 0 | which keyword classes the segment contains |
| `period-inside` | `period-inside` | a sentence end in q..r-2 | the paper's 389 segments spanning a sentence boundary |

Boundary features of a token are its lower-cased word (`w=`), its keyword classes (`kw=`, the
`model.features.KEYWORDS` lists) and `w=<s>`/`w=</s>` past the ends. Weights are a matrix
(feature id x label column); `segment_scores` returns the (q, d, column) tensor of every segment's
score in a few vectorised passes, `segment_feature_ids` the ids of one segment (for phi).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit

from model.features import KEYWORDS, SENTENCE_END, Vocabulary, keyword_classes

SEGMENT_FEATURE_VERSION = 1
"""Bump when the families below change: model files record it and refuse a mismatch."""

LENGTH_BUCKETS: tuple[tuple[int, int], ...] = (
    (1, 1), (2, 2), (3, 3), (4, 4), (5, 6), (7, 8), (9, 11), (12, 15), (16, 20), (21, 30), (31, 10**9),
)
KEYWORD_CLASSES: tuple[str, ...] = tuple(
    sorted({f"{cls}:{value}" for cls, words in KEYWORDS.items() for value in words.values()})
)
FIXED_FEATURES: tuple[str, ...] = (
    ("seg-bias", "period-inside")
    + tuple(f"len:{a}" if a == b else f"len:{a}+" if b >= 10**9 else f"len:{a}-{b}" for a, b in LENGTH_BUCKETS)
    + tuple(f"has:{c}" for c in KEYWORD_CLASSES)
)


def length_bucket(d: int) -> int:
    """Index into LENGTH_BUCKETS of a segment of d tokens."""
    for i, (a, b) in enumerate(LENGTH_BUCKETS):
        if a <= d <= b:
            return i
    raise ValueError(f"segment length {d} must be positive")


def boundary_features(tokens: Sequence[str]) -> list[list[str]]:
    """Per token: the lower-cased word and its keyword classes."""
    return [[f"w={t.lower()}"] + [f"kw={c}" for c in keyword_classes(t)] for t in tokens]


@dataclass(frozen=True)
class SegmentFeatureLists:
    """The string features of every boundary role (per token), before encoding."""

    first: list[list[str]]   # [q] features when a segment starts at q
    last: list[list[str]]    # [r-1] when it ends with token r-1
    before: list[list[str]]  # [q] token q-1
    after: list[list[str]]   # [r-1] token r
    classes: list[list[str]]  # keyword classes of each token (for `has:`)
    period: list[bool]       # token is a sentence end


def segment_feature_lists(tokens: Sequence[str]) -> SegmentFeatureLists:
    b = boundary_features(tokens)
    n = len(tokens)
    return SegmentFeatureLists(
        first=[[f"first:{f}" for f in b[i]] for i in range(n)],
        last=[[f"last:{f}" for f in b[i]] for i in range(n)],
        before=[[f"before:{f}" for f in (b[i - 1] if i > 0 else ["w=<s>"])] for i in range(n)],
        after=[[f"after:{f}" for f in (b[i + 1] if i + 1 < n else ["w=</s>"])] for i in range(n)],
        classes=[keyword_classes(t) for t in tokens],
        period=[t.lower() in SENTENCE_END for t in tokens],
    )


def fit_segment_vocabulary(lists: Sequence[SegmentFeatureLists]) -> Vocabulary:
    """The fixed families first, then every boundary feature seen in training."""
    seen: dict[str, None] = dict.fromkeys(FIXED_FEATURES)
    for sfl in lists:
        for role in (sfl.first, sfl.last, sfl.before, sfl.after):
            for feats in role:
                seen.update(dict.fromkeys(feats))
    return Vocabulary(tuple(seen))


@dataclass(frozen=True)
class SegmentInputs:
    """One instruction's segment features as id arrays: CSR rows per role, prefix counts."""

    n: int
    first: tuple[np.ndarray, np.ndarray]
    last: tuple[np.ndarray, np.ndarray]
    before: tuple[np.ndarray, np.ndarray]
    after: tuple[np.ndarray, np.ndarray]
    has_ids: np.ndarray     # (C,) vocabulary ids of the keyword classes present in the instruction
    has_prefix: np.ndarray  # (C, n+1) prefix counts of each present class
    period_prefix: np.ndarray  # (n+1,) prefix counts of sentence ends
    fixed: np.ndarray       # ids: seg-bias, period-inside, then the length buckets


def encode_segments(sfl: SegmentFeatureLists, vocab: Vocabulary) -> SegmentInputs:
    n = len(sfl.period)
    present = sorted({c for cs in sfl.classes for c in cs})
    has_ids = np.array([vocab.index[f"has:{c}"] for c in present], dtype=np.int64)
    has_prefix = np.zeros((len(present), n + 1), dtype=np.int64)
    for i, cs in enumerate(sfl.classes):
        for c in cs:
            has_prefix[present.index(c), i + 1] += 1
    has_prefix = np.cumsum(has_prefix, axis=1)
    period_prefix = np.concatenate([[0], np.cumsum(np.asarray(sfl.period, dtype=np.int64))]).astype(np.int64)
    fixed = np.array([vocab.index[f] for f in FIXED_FEATURES[: 2 + len(LENGTH_BUCKETS)]], dtype=np.int64)
    return SegmentInputs(
        n=n,
        first=vocab.encode(sfl.first),
        last=vocab.encode(sfl.last),
        before=vocab.encode(sfl.before),
        after=vocab.encode(sfl.after),
        has_ids=has_ids,
        has_prefix=has_prefix,
        period_prefix=period_prefix,
        fixed=fixed,
    )


@njit(cache=True)
def csr_rows_sum(indptr: np.ndarray, indices: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Row i: the sum of `weights[indices[indptr[i]:indptr[i+1]], :]` (a token's feature scores)."""
    n = indptr.shape[0] - 1
    out = np.zeros((n, weights.shape[1]))
    for i in range(n):
        for a in range(indptr[i], indptr[i + 1]):
            out[i, :] += weights[indices[a], :]
    return out


_BUCKET = np.array([length_bucket(d) for d in range(1, 257)] + [len(LENGTH_BUCKETS) - 1], dtype=np.int64)


@njit(cache=True)
def _segment_scores(
    sf: np.ndarray, sl: np.ndarray, sb: np.ndarray, sa: np.ndarray, has_w: np.ndarray,
    has_prefix: np.ndarray, period_prefix: np.ndarray, fixed_w: np.ndarray, bucket: np.ndarray, dmax: int,
) -> np.ndarray:
    n, ncol = sf.shape
    out = np.full((n, dmax, ncol), -np.inf)
    nb = bucket.shape[0]
    for q in range(n):
        for d in range(1, min(dmax, n - q) + 1):
            r = q + d
            b = bucket[min(d - 1, nb - 1)]
            inside = period_prefix[r - 1] - period_prefix[q] > 0
            for col in range(ncol):
                v = sf[q, col] + sl[r - 1, col] + sb[q, col] + sa[r - 1, col] + fixed_w[0, col]
                v += fixed_w[2 + b, col]
                if inside:
                    v += fixed_w[1, col]
                out[q, d - 1, col] = v
            for c in range(has_prefix.shape[0]):
                if has_prefix[c, r] - has_prefix[c, q] > 0:
                    for col in range(ncol):
                        out[q, d - 1, col] += has_w[c, col]
    return out


def segment_scores(inputs: SegmentInputs, weights: np.ndarray, dmax: int) -> np.ndarray:
    """(n, dmax, columns): score of segment [q, q+d+1) in each label column; -inf past the end.
    `weights` is (segment vocabulary size, columns)."""
    sf = csr_rows_sum(*inputs.first, weights)
    sl = csr_rows_sum(*inputs.last, weights)
    sb = csr_rows_sum(*inputs.before, weights)
    sa = csr_rows_sum(*inputs.after, weights)
    return _segment_scores(
        sf, sl, sb, sa, weights[inputs.has_ids], inputs.has_prefix, inputs.period_prefix,
        weights[inputs.fixed], _BUCKET, dmax,
    )


def segment_feature_ids(inputs: SegmentInputs, q: int, r: int) -> np.ndarray:
    """The segment-vocabulary ids active for segment [q, r) (one entry per active feature)."""
    parts = [
        inputs.first[1][inputs.first[0][q]: inputs.first[0][q + 1]],
        inputs.last[1][inputs.last[0][r - 1]: inputs.last[0][r]],
        inputs.before[1][inputs.before[0][q]: inputs.before[0][q + 1]],
        inputs.after[1][inputs.after[0][r - 1]: inputs.after[0][r]],
        inputs.fixed[[0, 2 + length_bucket(r - q)]],
        inputs.has_ids[inputs.has_prefix[:, r] - inputs.has_prefix[:, q] > 0],
    ]
    if inputs.period_prefix[r - 1] - inputs.period_prefix[q] > 0:
        parts.append(inputs.fixed[[1]])
    return np.concatenate(parts).astype(np.int64)
