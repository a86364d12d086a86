"""Features that span a segment `[q, r)`, decomposed so that all (q, r) scores come from prefix sums.

A segment's feature vector is the sum of these families, each depending on one boundary token, on
the length, or on counts inside the segment:

| family | example | depends on | why |
| --- | --- | --- | --- |
| `seg-bias` | `seg-bias` | nothing | a prior for starting a segment |
| `len:` | `len:7-8` | r - q (bucketed) | segment length prior (Table 1: 7 to 18 tokens) |
| `period-inside` | `period-inside` | a sentence end among tokens q..r-2 | the paper's 389 segments spanning a sentence boundary |
| `has:` | `has:ord:2` | the class occurs in q..r-1 | which keyword classes the segment contains |
| `lacks:` | `lacks:dir` | no direction word (side, straight, ahead) occurs in q..r-1 | a stretch with no side ("and head down the hall" after a turn) is rarely an action of its own |
| `lacks:cue` | | no side, ordinal, entity or end word at all in q..r-1 ("Hi", "hello", "past the kitchen area") | the map-aware decoder must not buy a feasible route with a segment that says nothing |
| `bare-after-exit` | | a bare turn (no ordinal, entity or end word in q..r-1) whose first token has `after_exit` | "exit the room, turn left": the turn out of the start room is outside every segment (guidelines) |
| `first:`, `last:` | `first:lw=take`, `last:kw=ent:door` | token q, token r-1 | how actions are opened and closed |
| `before:`, `after:` | `before:lw=then`, `after:<end>` | token q-1, token r | the words just outside: joiners, punctuation |

Boundary features of a token are its `lw=` (lower-cased word), `kw=` (keyword class), `cue<=` /
`cue>=` (nearest cue before / after) and `after_exit` token features (`model.features`), so everything here is read off the token feature ids: no second
vocabulary, and unknown words are dropped the same way. `SegmentLayout` fixes the rows of the
segment weight matrix for a token vocabulary; `segment_scores` gives every segment's score in every
label column in one pass (prefix counts), `segment_feature_ids` the rows active for one segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wayframe.model.features.tokens import KEYWORDS, SENTENCE_END, Vocabulary
from wayframe.model.jit import njit

SEGMENT_FEATURE_VERSION = 6
"""Bump when the families below change: model files record it and refuse a mismatch."""

LENGTH_BUCKETS: tuple[tuple[int, int], ...] = (
    (1, 1),
    (2, 2),
    (3, 3),
    (4, 4),
    (5, 6),
    (7, 8),
    (9, 11),
    (12, 15),
    (16, 20),
    (21, 30),
    (31, 10**9),
)
KEYWORD_CLASSES: tuple[str, ...] = tuple(
    sorted({f"{cls}:{value}" for cls, words in KEYWORDS.items() for value in words.values()})
)
LACK_GROUPS: tuple[str, ...] = ("dir",)
"""Keyword class groups whose absence from a segment is a feature (`lacks:`). Only `dir`: on the
hand-made test data, absences of entities, ordinals or verbs (or of all three: a bare turn) made the
averaged perceptron absorb leading O text ("please go straight ,") into segments. A bare turn
counts only right after an exit word (`bare-after-exit`)."""
_SPEC = ("ord", "ent", "end")
FIXED: tuple[str, ...] = (
    ("seg-bias", "period-inside")
    + tuple(f"len:{a}" if a == b else f"len:{a}+" if b >= 10**9 else f"len:{a}-{b}" for a, b in LENGTH_BUCKETS)
    + tuple(f"has:{c}" for c in KEYWORD_CLASSES)
    + ("before:<start>", "after:<end>")
    + tuple(f"lacks:{g}" for g in LACK_GROUPS)
    + ("lacks:cue", "bare-after-exit")
)

PERIOD_ROW = 1
LEN_ROW = 2
HAS_ROW = LEN_ROW + len(LENGTH_BUCKETS)
BEFORE_START_ROW = HAS_ROW + len(KEYWORD_CLASSES)
AFTER_END_ROW = BEFORE_START_ROW + 1
LACK_ROW = AFTER_END_ROW + 1
NO_CUE_ROW = LACK_ROW + len(LACK_GROUPS)
BARE_EXIT_ROW = NO_CUE_ROW + 1
N_FIXED = BARE_EXIT_ROW + 1
_GROUP_OF = np.array(
    [LACK_GROUPS.index(c.split(":")[0]) if c.split(":")[0] in LACK_GROUPS else -1 for c in KEYWORD_CLASSES],
    dtype=np.int64,
)
"""Keyword class index -> its `LACK_GROUPS` index, or -1."""
_CUE = np.array([c.split(":")[0] in ("dir", *_SPEC) for c in KEYWORD_CLASSES], dtype=np.bool_)
"""Keyword class index -> whether it says anything about an action (side, ordinal, entity, end)."""
_SPECIFYING = np.array([c.split(":")[0] in _SPEC for c in KEYWORD_CLASSES], dtype=np.bool_)
"""Keyword class index -> whether it specifies an action beyond a side (ordinal, entity, end)."""
_BOUNDARY_PREFIXES = ("lw=", "kw=", "cue<=", "cue>=")
ROLES: tuple[str, ...] = ("first", "last", "before", "after")


def length_bucket(d: int) -> int:
    """Index into LENGTH_BUCKETS of a segment of d tokens."""
    for i, (a, b) in enumerate(LENGTH_BUCKETS):
        if a <= d <= b:
            return i
    raise ValueError(f"segment length {d} must be positive")


_BUCKET = np.array([length_bucket(d) for d in range(1, 257)], dtype=np.int64)


@dataclass(frozen=True)
class SegmentLayout:
    """Rows of the segment weight matrix for one token vocabulary: the fixed families, then one
    row per (role, boundary feature). Maps token feature ids to boundary/class/period."""

    boundary: np.ndarray  # (F,) token feature id -> boundary index, or -1
    keyword: np.ndarray  # (F,) token feature id -> keyword class index, or -1
    period: np.ndarray  # (F,) token feature id -> 1 if it is `lw=` of a sentence end, 2 if `after_exit`
    n_boundary: int

    @classmethod
    def of(cls, vocab: Vocabulary) -> SegmentLayout:
        boundary = np.full(len(vocab), -1, np.int64)
        keyword = np.full(len(vocab), -1, np.int64)
        period = np.zeros(len(vocab), np.int64)
        nb = 0
        kw_index = {c: i for i, c in enumerate(KEYWORD_CLASSES)}
        for i, name in enumerate(vocab.names):
            if name.startswith(_BOUNDARY_PREFIXES) or name == "after_exit":
                boundary[i] = nb
                nb += 1
            if name.startswith("kw="):
                keyword[i] = kw_index.get(name[3:], -1)
            if name.startswith("lw=") and name[3:] in SENTENCE_END:
                period[i] = 1
            if name == "after_exit":
                period[i] = 2
        return cls(boundary, keyword, period, nb)

    @property
    def size(self) -> int:
        """Number of rows (segment features)."""
        return len(FIXED) + len(ROLES) * self.n_boundary

    def role_row(self, role: str, b: int) -> int:
        return len(FIXED) + ROLES.index(role) * self.n_boundary + b

    def names(self, vocab: Vocabulary) -> list[str]:
        """Human-readable name of each row (for inspection and tests)."""
        boundary_names = [n for n in vocab.names if n.startswith(_BOUNDARY_PREFIXES) or n == "after_exit"]
        return list(FIXED) + [f"{role}:{n}" for role in ROLES for n in boundary_names]


@njit(cache=True)
def rows_csr(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`features.tokens.rows_to_csr` compiled: `Vocabulary.token_rows` (ids, -1 unknown, -2 closing
    each token's row) -> CSR `(indptr, indices)` without the unknown ids."""
    n = 0
    for a in range(rows.shape[0]):
        if rows[a] == -2:
            n += 1
    indptr = np.zeros(n + 1, np.int64)
    indices = np.empty(rows.shape[0], np.int64)
    m = 0
    t = 0
    for a in range(rows.shape[0]):
        v = rows[a]
        if v >= 0:
            indices[m] = v
            m += 1
        elif v == -2:
            t += 1
            indptr[t] = m
    return indptr, indices[:m]


@njit(cache=True)
def segment_input_arrays(
    indptr: np.ndarray,
    indices: np.ndarray,
    boundary: np.ndarray,
    keyword: np.ndarray,
    period: np.ndarray,
    n_classes: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    n = indptr.shape[0] - 1
    bptr = np.zeros(n + 1, np.int64)
    bidx = np.empty(indices.shape[0], np.int64)
    has = np.zeros((n_classes, n + 1), np.int64)
    per = np.zeros(n + 1, np.int64)
    exits = np.zeros(n, np.int64)
    m = 0
    for t in range(n):
        is_period = 0
        for a in range(indptr[t], indptr[t + 1]):
            f = indices[a]
            if boundary[f] >= 0:
                bidx[m] = boundary[f]
                m += 1
            if keyword[f] >= 0:
                has[keyword[f], t + 1] = 1
            if period[f] == 1:
                is_period = 1
            elif period[f] == 2:
                exits[t] = 1
        bptr[t + 1] = m
        per[t + 1] = per[t] + is_period
        for c in range(n_classes):
            has[c, t + 1] += has[c, t]
    return bptr, bidx[:m].copy(), has, per, exits


@dataclass(frozen=True)
class SegmentInputs:
    """One instruction's boundary feature rows (CSR) and prefix counts of classes and periods."""

    n: int
    bptr: np.ndarray
    bidx: np.ndarray
    has_prefix: np.ndarray  # (C, n+1)
    period_prefix: np.ndarray  # (n+1,)
    after_exit: np.ndarray  # (n,) 1 where the token has `after_exit`
    n_boundary: int


def segment_inputs(tokens: tuple[np.ndarray, np.ndarray], layout: SegmentLayout) -> SegmentInputs:
    """From an instruction's token feature CSR (`Vocabulary.encode`)."""
    indptr, indices = tokens
    bptr, bidx, has, per, exits = segment_input_arrays(
        indptr, indices, layout.boundary, layout.keyword, layout.period, len(KEYWORD_CLASSES)
    )
    return SegmentInputs(indptr.shape[0] - 1, bptr, bidx, has, per, exits, layout.n_boundary)


@njit(cache=True, inline="always")  # inlined: a call with constant flags would compile a copy of its own
def _absence_rows(found: np.ndarray, specified: bool, cued: bool, exit_first: int, rows: np.ndarray) -> int:
    """The fixed rows a segment turns on by what it lacks (`lacks:` groups not found, `lacks:cue`,
    `bare-after-exit`), written to `rows`; returns how many. One rule for `segment_scores_kernel`
    and `write_segment_rows`, which must agree."""
    m = 0
    for g in range(found.shape[0]):
        if found[g] == 0:
            rows[m] = LACK_ROW + g
            m += 1
    if not cued:
        rows[m] = NO_CUE_ROW
        m += 1
    if not specified and exit_first:
        rows[m] = BARE_EXIT_ROW
        m += 1
    return m


@njit(cache=True)
def _boundary_scores(
    bptr: np.ndarray, bidx: np.ndarray, weights: np.ndarray, nb: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(first, last, before, after), each (n, columns): the boundary rows a segment turns on by
    its first token q (`first[q]`), its last token r - 1 (`last[r - 1]`), the token before it
    (`before[q]`, `before:<start>` at 0) and the token after it (`after[r - 1]`, `after:<end>`
    at n - 1)."""
    n = bptr.shape[0] - 1
    ncol = weights.shape[1]
    nfix = N_FIXED
    first = np.zeros((n, ncol))
    last = np.zeros((n, ncol))
    before = np.zeros((n, ncol))  # [q]: token q-1
    after = np.zeros((n, ncol))  # [r-1]: token r
    for t in range(n):
        for a in range(bptr[t], bptr[t + 1]):
            b = bidx[a]
            for col in range(ncol):
                first[t, col] += weights[nfix + b, col]
                last[t, col] += weights[nfix + nb + b, col]
                if t + 1 < n:
                    before[t + 1, col] += weights[nfix + 2 * nb + b, col]
                if t > 0:
                    after[t - 1, col] += weights[nfix + 3 * nb + b, col]
    for col in range(ncol):
        if n > 0:
            before[0, col] += weights[BEFORE_START_ROW, col]
            after[n - 1, col] += weights[AFTER_END_ROW, col]
    return first, last, before, after


@njit(cache=True)
def segment_scores_kernel(
    bptr: np.ndarray,
    bidx: np.ndarray,
    has_prefix: np.ndarray,
    period_prefix: np.ndarray,
    exits: np.ndarray,
    weights: np.ndarray,
    nb: int,
    dmax: int,
) -> np.ndarray:
    """(n, dmax, columns) segment scores; -inf past the end. See `segment_scores`."""
    n = bptr.shape[0] - 1
    ncol = weights.shape[1]
    ngroups = NO_CUE_ROW - LACK_ROW
    found = np.zeros(ngroups, np.int64)
    absent = np.zeros(N_FIXED, np.int64)
    first, last, before, after = _boundary_scores(bptr, bidx, weights, nb)
    out = np.full((n, dmax, ncol), -np.inf)
    nbk = _BUCKET.shape[0]
    ncls = has_prefix.shape[0]
    present = np.zeros(ncls, np.int64)
    npresent = 0
    for c in range(ncls):
        if n > 0 and has_prefix[c, n] > 0:
            present[npresent] = c
            npresent += 1
    for q in range(n):
        for d in range(1, min(dmax, n - q) + 1):
            r = q + d
            bucket = _BUCKET[min(d, nbk) - 1]
            inside = period_prefix[r - 1] - period_prefix[q] > 0
            for col in range(ncol):
                v = first[q, col] + last[r - 1, col] + before[q, col] + after[r - 1, col] + weights[0, col]
                v += weights[LEN_ROW + bucket, col]
                if inside:
                    v += weights[PERIOD_ROW, col]
                out[q, d - 1, col] = v
            found[:] = 0
            specified = False
            cued = False
            for i in range(npresent):
                c = present[i]
                if has_prefix[c, r] - has_prefix[c, q] > 0:
                    if _CUE[c]:
                        cued = True
                    if _SPECIFYING[c]:
                        specified = True
                    if _GROUP_OF[c] >= 0:
                        found[_GROUP_OF[c]] = 1
                    for col in range(ncol):
                        out[q, d - 1, col] += weights[HAS_ROW + c, col]
            for j in range(_absence_rows(found, specified, cued, exits[q], absent)):
                for col in range(ncol):
                    out[q, d - 1, col] += weights[absent[j], col]
    return out


@njit(cache=True)
def segment_scores_integral_kernel(
    bptr: np.ndarray,
    bidx: np.ndarray,
    has_prefix: np.ndarray,
    period_prefix: np.ndarray,
    exits: np.ndarray,
    weights: np.ndarray,
    nb: int,
    dmax: int,
) -> np.ndarray:
    """`segment_scores_kernel` for integer weights (the perceptron's raw weights in training): the
    same features, summed in another order. From each start q the segment grows one token at a
    time, so the `has:` classes and the absence rows are added as they change instead of afresh
    per (q, r), and the boundary rows are added once per start and once per end. Integer sums
    below 2**53 are exact in any order, so the scores are the same floats; the raw weights are
    sums of integer counts over at most epochs x examples updates, far below that."""
    n = bptr.shape[0] - 1
    ncol = weights.shape[1]
    ngroups = NO_CUE_ROW - LACK_ROW
    # per start q: first(q) + before(q) + seg-bias; per end r - 1: last(r - 1) + after(r - 1)
    first, last, before, after = _boundary_scores(bptr, bidx, weights, nb)
    opening = first + before + weights[0]
    closing = last + after
    # the keyword classes each token brings (from the prefix counts)
    ncls = has_prefix.shape[0]
    cptr = np.zeros(n + 1, np.int64)
    cidx = np.empty(n * ncls if n > 0 else 1, np.int64)
    m = 0
    for t in range(n):
        for c in range(ncls):
            if has_prefix[c, t + 1] > has_prefix[c, t]:
                cidx[m] = c
                m += 1
        cptr[t + 1] = m
    out = np.full((n, dmax, ncol), -np.inf)
    nbk = _BUCKET.shape[0]
    seen = np.zeros(ncls, np.bool_)
    found = np.zeros(ngroups, np.int64)
    absent = np.zeros(N_FIXED, np.int64)
    has_sum = np.zeros(ncol)
    lack_sum = np.zeros(ncol)
    for q in range(n):
        seen[:] = False
        found[:] = 0
        has_sum[:] = 0.0
        specified = False
        cued = False
        stale = True
        for d in range(1, min(dmax, n - q) + 1):
            r = q + d
            for a in range(cptr[r - 1], cptr[r]):
                c = cidx[a]
                if seen[c]:
                    continue
                seen[c] = True
                for col in range(ncol):
                    has_sum[col] += weights[HAS_ROW + c, col]
                if _CUE[c] and not cued:
                    cued = True
                    stale = True
                if _SPECIFYING[c] and not specified:
                    specified = True
                    stale = True
                g = _GROUP_OF[c]
                if g >= 0 and found[g] == 0:
                    found[g] = 1
                    stale = True
            if stale:
                lack_sum[:] = 0.0
                for j in range(_absence_rows(found, specified, cued, exits[q], absent)):
                    for col in range(ncol):
                        lack_sum[col] += weights[absent[j], col]
                stale = False
            bucket = _BUCKET[min(d, nbk) - 1]
            inside = period_prefix[r - 1] - period_prefix[q] > 0
            for col in range(ncol):
                v = (
                    opening[q, col]
                    + closing[r - 1, col]
                    + weights[LEN_ROW + bucket, col]
                    + has_sum[col]
                    + lack_sum[col]
                )
                if inside:
                    v += weights[PERIOD_ROW, col]
                out[q, d - 1, col] = v
    return out


def segment_scores(inputs: SegmentInputs, weights: np.ndarray, dmax: int, integral: bool = False) -> np.ndarray:
    """(n, dmax, columns): score of segment [q, q+d+1) in each label column; -inf past the end.
    `weights` is (layout.size, columns); `integral`: every weight is an integer (the faster kernel,
    the same scores)."""
    kernel = segment_scores_integral_kernel if integral else segment_scores_kernel
    return kernel(
        inputs.bptr,
        inputs.bidx,
        inputs.has_prefix,
        inputs.period_prefix,
        inputs.after_exit,
        np.ascontiguousarray(weights),
        inputs.n_boundary,
        dmax,
    )


@njit(cache=True)
def write_segment_rows(
    bptr: np.ndarray,
    bidx: np.ndarray,
    has_prefix: np.ndarray,
    period_prefix: np.ndarray,
    exits: np.ndarray,
    nb: int,
    q: int,
    r: int,
    out: np.ndarray,
    pos: int,
) -> int:
    """Write the segment weight rows active for segment [q, r) into `out[pos:]`; returns the new
    end. At most `max_segment_rows` entries."""
    n = bptr.shape[0] - 1
    nfix = N_FIXED
    ngroups = NO_CUE_ROW - LACK_ROW
    found = np.zeros(ngroups, np.int64)
    out[pos] = 0
    out[pos + 1] = LEN_ROW + _BUCKET[min(r - q, _BUCKET.shape[0]) - 1]
    pos += 2
    for a in range(bptr[q], bptr[q + 1]):
        out[pos] = nfix + bidx[a]
        pos += 1
    for a in range(bptr[r - 1], bptr[r]):
        out[pos] = nfix + nb + bidx[a]
        pos += 1
    if q > 0:
        for a in range(bptr[q - 1], bptr[q]):
            out[pos] = nfix + 2 * nb + bidx[a]
            pos += 1
    else:
        out[pos] = BEFORE_START_ROW
        pos += 1
    if r < n:
        for a in range(bptr[r], bptr[r + 1]):
            out[pos] = nfix + 3 * nb + bidx[a]
            pos += 1
    else:
        out[pos] = AFTER_END_ROW
        pos += 1
    specified = False
    cued = False
    for c in range(has_prefix.shape[0]):
        if has_prefix[c, r] - has_prefix[c, q] > 0:
            out[pos] = HAS_ROW + c
            pos += 1
            if _CUE[c]:
                cued = True
            if _SPECIFYING[c]:
                specified = True
            if _GROUP_OF[c] >= 0:
                found[_GROUP_OF[c]] = 1
    pos += _absence_rows(found, specified, cued, exits[q], out[pos:])
    if period_prefix[r - 1] - period_prefix[q] > 0:
        out[pos] = PERIOD_ROW
        pos += 1
    return pos


@njit(cache=True)
def max_segment_rows(bptr: np.ndarray, n_classes: int) -> int:
    """An upper bound on the rows of any one segment of this instruction."""
    widest = 1
    for t in range(bptr.shape[0] - 1):
        widest = max(widest, bptr[t + 1] - bptr[t])
    return 4 + 4 * widest + n_classes + (N_FIXED - LACK_ROW) + 2


def segment_feature_ids(inputs: SegmentInputs, q: int, r: int) -> np.ndarray:
    """The segment weight rows active for segment [q, r) (one entry per active feature)."""
    if not 0 <= q < r <= inputs.n:
        raise ValueError(f"segment [{q}, {r}) is not inside the {inputs.n} tokens")
    out = np.empty(max_segment_rows(inputs.bptr, inputs.has_prefix.shape[0]), np.int64)
    m = write_segment_rows(
        inputs.bptr,
        inputs.bidx,
        inputs.has_prefix,
        inputs.period_prefix,
        inputs.after_exit,
        inputs.n_boundary,
        q,
        r,
        out,
        0,
    )
    return out[:m]


@njit(cache=True)
def csr_rows_sum(indptr: np.ndarray, indices: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Row i: the sum of `weights[indices[indptr[i]:indptr[i+1]], :]` (a token's feature scores)."""
    n = indptr.shape[0] - 1
    out = np.zeros((n, weights.shape[1]))
    for i in range(n):
        for a in range(indptr[i], indptr[i + 1]):
            for c in range(weights.shape[1]):
                out[i, c] += weights[indices[a], c]
    return out
