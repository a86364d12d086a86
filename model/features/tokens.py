"""Token features shared by every learned model, and the vocabulary that turns them into ids.

Each token gets a list of feature strings, grouped in families (prefix before `=`):

| family | example | why |
| --- | --- | --- |
| `bias` | `bias` | a per-label prior |
| `w`, `lw` | `w=Left`, `lw=left` | the word itself, and lower-cased |
| `shape` | `shape=Xx`, `shape=d`, `shape=.` | capitals, digits, punctuation (`2nd` -> `dx`) |
| `pre`, `suf` | `pre2=le`, `suf3=eft` | affixes 1..3 of the lower-cased word: `second`/`2nd`, `hallway`/`hall` |
| `lw[-2..+2]` | `lw[-1]=the` | neighbouring words (window of 2), `<s>`/`</s>` past the ends |
| `bi` | `bi[-1]=the|left` | the bigram with the previous word |
| `kw` | `kw=ord:2` (for `second`, `2nd`, `secnod`), `kw=num:2` (for `two`, `2`), `kw=dir:right` (for `rt`, `RHS`, `rihgt`), `kw[+1]=ord:2` | keyword classes of the cue word the token stands for (`cue_word`: spellings, typos, numerals, abbreviations): direction, ordinal, cardinal number (`num`: "two doorways", "2 chairs" count things, they do not pick one), entity (door/hall), end, action verb, clause joiner, negation, relative counting, correction, stop, exit, landmark (`with`, `keeping`, `towards`) |
| `kwin` | `kwin=neg:not` | keyword classes of the other tokens within 3 either side (a bag of classes): "not the first", "after the next" |
| `sent` | `BOS`, `EOS`, `after_period`, `before_period` | instruction and sentence boundaries |
| `cue<`, `cue>` | `cue<=exit:exit`, `cue>=ord:2` | the classes of the nearest side, ordinal, entity, exit or stop cue before / after the token, at any distance (`<s>`, `</s>` when there is none): the discourse state past the window ("... the room, [turn left]", "... walk down the hall until ... the second") |
| `ent>` | `ent>=door` | the entity (door or hall) of the nearest entity word after the token, at any distance: "take a right and wait in that doorway" (the door said only in the stop clause, outside the segment) |
| `scope` | `scope=neg` | a negation, landmark or relative-counting word earlier in the token's clause (up to a joiner: comma, period, "and", "then"): "ignoring the hallway on the [left]", "with the windows to your [right]" |
| `cl` | `cl=ord:3`, `cl=ord:Z` | an ordinal or end word anywhere in the token's clause (up to a joiner): every word of "take the third right" carries the ordinal, which a chain model's per-token tags otherwise lose to the many words that say nothing about it |
| `after_exit` | `after_exit` | the last side, ordinal or exit cue before the token is an exit word ("exit the room, turn left": the bare turn out of the start room, outside every segment) |

Keyword classes are the same lists the heuristic uses (`KEYWORDS`), looked up for the token's cue
word: its lower-cased form, or else the one cue word (ordinal, side, door or hall word of length >= 4)
it is one edit away from (Damerau-Levenshtein distance 1: a letter dropped, added, changed or two
swapped; "secnod", "rihgt", "hallwya"), found through a precomputed deletion index. Common words one
edit from a cue word ("past", "wall", "head", "light") are never read as typos (`NOT_TYPOS`). All of
it is computed once per distinct token string (cached), so encoding stays a dict look-up per token.
The vocabulary is a plain dict fixed at training time; unknown features are dropped when encoding.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import chain, repeat
from typing import NamedTuple

import numpy as np

FEATURE_VERSION = 5
"""Bump when `token_features` changes: model files record it and refuse a mismatch."""

KEYWORDS: dict[str, dict[str, str]] = {
    "dir": {
        "left": "left",
        "lefthand": "left",
        "left-hand": "left",
        "right": "right",
        "righthand": "right",
        "right-hand": "right",
        "straight": "straight",
        "ahead": "straight",
        "forward": "straight",
        "front": "straight",
        "l": "left",
        "lt": "left",
        "lft": "left",
        "lhs": "left",
        "r": "right",
        "rt": "right",
        "rgt": "right",
        "rht": "right",
        "rhs": "right",
        "rite": "right",
    },
    "ord": {
        "first": "1",
        "1st": "1",
        "next": "1",
        "second": "2",
        "2nd": "2",
        "third": "3",
        "3rd": "3",
        "nxt": "1",
        "closest": "1",
        "nearest": "1",
        "immediate": "1",
        "last": "Z",
        "final": "Z",
        "end": "Z",
        "farthest": "Z",
        "furthest": "Z",
    },
    "num": {"one": "1", "two": "2", "three": "3", "1": "1", "2": "2", "3": "3"},
    "ent": {
        "door": "door",
        "doors": "door",
        "doorway": "door",
        "room": "door",
        "rooms": "door",
        "office": "door",
        "entrance": "door",
        "lab": "door",
        "dr": "door",
        "dor": "door",
        "doorways": "door",
        "classroom": "door",
        "rom": "door",
        "bedroom": "door",
        "bedrooms": "door",
        "bathroom": "door",
        "bathrooms": "door",
        "restroom": "door",
        "closet": "door",
        "hall": "hall",
        "halls": "hall",
        "hallway": "hall",
        "hallways": "hall",
        "corridor": "hall",
        "corridors": "hall",
        "intersection": "hall",
        "junction": "hall",
        "corner": "hall",
        "hal": "hall",
    },
    "end": {"end": "end", "dead": "end", "until": "end", "all": "end", "way": "end", "far": "end", "very": "end"},
    "verb": {
        "enter": "enter",
        "go": "go",
        "walk": "go",
        "head": "go",
        "continue": "go",
        "proceed": "go",
        "turn": "turn",
        "take": "take",
        "make": "take",
        "into": "enter",
        "in": "enter",
    },
    "join": {"then": "then", "and": "and", ",": "comma", ".": "period", "after": "then", "when": "then"},
    "neg": {
        "not": "not",
        "don't": "not",
        "dont": "not",
        "never": "not",
        "ignore": "not",
        "avoid": "not",
        "skip": "not",
        "ignoring": "not",
        "disregard": "not",
        "without": "not",
        "avoiding": "not",
        "skipping": "not",
    },
    "land": {"with": "with", "keeping": "with", "toward": "with", "towards": "with"},
    "rel": {
        "past": "past",
        "pass": "past",
        "passing": "past",
        "after": "after",
        "beyond": "past",
        "skip": "past",
        "next": "next",
        "another": "next",
        "more": "next",
        "again": "next",
    },
    "corr": {
        "sorry": "sorry",
        "mean": "sorry",
        "actually": "sorry",
        "oops": "sorry",
        "no": "sorry",
        "instead": "sorry",
    },
    "stop": {"stop": "stop", "wait": "stop", "stand": "stop", "destination": "stop", "done": "stop"},
    "exit": {"exit": "exit", "leave": "exit", "out": "exit", "outside": "exit", "around": "around"},
}
FUZZY_CLASSES = ("dir", "ord", "ent")
"""Cue words a typo can hide: sides, ordinals, door and hall words (the issue 10 list)."""
NOT_TYPOS = frozenset(
    "past fast vast cast list lost lest lift loft soft west lent felt belt rest test best "
    "wall walls tall call fall ball mall hell held hill halt hold half haul "
    "head heads heat read bead lead "
    "light night might sight tight fight eight fright bright rights lights "
    "poor moor doom dear deer boor odor roof roam boom zoom broom groom rooms "
    "text nest neat seconds thirds font fronts firsts lasts fist fires".split()
)
"""Real words one edit from a cue word: read as themselves, never as a misspelt cue."""
SENTENCE_END = frozenset({".", "!", "?", ";"})
CLAUSE_CLASSES = ("ord", "end")
"""Classes that `cl=` spreads over a whole clause: its ordinal and end words ("take the third
right", "go left at the very end"); side and entity words spread this way cost CV accuracy."""
CONTEXT_CLASSES = ("dir", "ord", "ent", "exit", "stop")
"""Keyword classes that `cue<`/`cue>` look for: the words that say what an action is, or that none is."""
_AFTER_EXIT_RESET = ("dir", "ord")
"""A side or ordinal cue ends the stretch after an exit word (`after_exit`)."""
SCOPES = ("neg", "land", "rel")
"""Classes whose words open a scope to the end of their clause (`scope=`): "ignoring the hallway
on the left", "with the windows to your right", "past the first door on the left"."""
_FLAG = {"exit": 1, "join": 4, **{name: 8 << k for k, name in enumerate(SCOPES)}}
_RESET = 2
WINDOW = 2
KEYWORD_WINDOW = 3


def _deletions(word: str) -> set[str]:
    return {word[:i] + word[i + 1 :] for i in range(len(word))}


def _within_one_edit(a: str, b: str) -> bool:
    """Damerau-Levenshtein (optimal string alignment) distance <= 1."""
    if a == b:
        return True
    la, lb = len(a), len(b)
    if abs(la - lb) > 1:
        return False
    if la == lb:
        diff = [i for i in range(la) if a[i] != b[i]]
        if len(diff) == 1:
            return True
        return len(diff) == 2 and diff[1] == diff[0] + 1 and a[diff[0]] == b[diff[1]] and a[diff[1]] == b[diff[0]]
    short, long = (a, b) if la < lb else (b, a)
    return short in _deletions(long)


_FUZZY_WORDS = sorted({w for cls in FUZZY_CLASSES for w in KEYWORDS[cls] if len(w) >= 4 and w.isalpha()})
_DELETION_INDEX: dict[str, set[str]] = {}
for _w in _FUZZY_WORDS:
    for _key in {_w} | _deletions(_w):
        _DELETION_INDEX.setdefault(_key, set()).add(_w)


@lru_cache(maxsize=1 << 16)
def cue_word(word: str) -> str | None:
    """The cue word `word` stands for: itself (lower-cased) when it is a keyword, else the one
    side, ordinal, door or hall word it is one edit from (length >= 4, not in `NOT_TYPOS`), else None.
    `'Secnod'` -> `'second'`, `'RHS'` -> `'rhs'`, `'hallwya'` -> `'hallway'`, `'past'` -> `'past'`."""
    lw = word.lower()
    if any(lw in words for words in KEYWORDS.values()):
        return lw
    if len(lw) < 4 or lw in NOT_TYPOS or not lw.isalpha():
        return None
    candidates: set[str] = set()
    for key in {lw} | _deletions(lw):
        candidates.update(_DELETION_INDEX.get(key, ()))
    matches = sorted(c for c in candidates if _within_one_edit(lw, c))
    if not matches:
        return None
    values = {(cls, KEYWORDS[cls][m]) for m in matches for cls in FUZZY_CLASSES if m in KEYWORDS[cls]}
    return matches[0] if len(values) == 1 else None  # "dors": door and doors agree; an ambiguous typo is no cue


def keyword_classes(word: str) -> list[str]:
    """`'second'` -> `['ord:2']`, also for `'secnod'`, `'2nd'`, `'two'`; a word can be in several
    classes (`end`: ordinal and end)."""
    cue = cue_word(word)
    if cue is None:
        return []
    return [f"{cls}:{value}" for cls, words in KEYWORDS.items() if (value := words.get(cue)) is not None]


def word_shape(word: str) -> str:
    """Collapsed character classes: `Left` -> `Xx`, `2nd` -> `dx`, `214` -> `d`, `.` -> `.`."""
    out: list[str] = []
    for ch in word:
        c = "X" if ch.isupper() else "x" if ch.isalpha() else "d" if ch.isdigit() else ch
        if not out or out[-1] != c:
            out.append(c)
    return "".join(out)


@lru_cache(maxsize=1 << 16)
def _word(
    token: str,
) -> tuple[
    tuple[str, ...],
    tuple[str, ...],
    tuple[str, ...],
    tuple[tuple[str, ...], ...],
    tuple[str, ...],
    tuple[str, ...],
    int,
    tuple[str, ...],
]:
    """What a token contributes, computed once per distinct token string: its own word features,
    its `kw=` classes, its lower-cased form as seen from each window offset, its keyword classes as
    seen from -1/+1, its `kwin=` strings, its context classes (`CONTEXT_CLASSES`, for `cue<`/`cue>`)
    and its `flags` (bit mask, `_FLAG`: exit word, side or ordinal, clause joiner, negation,
    landmark, relative counting) for `after_exit` and the clause scopes, and its `cl=` strings."""
    lw = token.lower()
    own = ["bias", f"w={token}", f"lw={lw}", f"shape={word_shape(token)}"]
    for k in (1, 2, 3):
        if len(lw) >= k:
            own.append(f"pre{k}={lw[:k]}")
            own.append(f"suf{k}={lw[-k:]}")
    classes = keyword_classes(token)
    kw = tuple(f"kw={c}" for c in classes)
    seen_from = tuple(f"lw[{d:+d}]={lw}" for d in _OFFSETS)  # as the neighbour at offset d
    kw_near = tuple(tuple(f"kw[{d:+d}]={c}" for c in classes) for d in (-1, 1))
    context = tuple(c for c in classes if c.split(":")[0] in CONTEXT_CLASSES)
    groups = {c.split(":")[0] for c in classes}
    flags = sum(bit for name, bit in _FLAG.items() if name in groups)
    if groups & set(_AFTER_EXIT_RESET):
        flags |= _RESET
    clause = tuple(f"cl={c}" for c in classes if c.split(":")[0] in CLAUSE_CLASSES)
    return tuple(own), kw, seen_from, kw_near, tuple(f"kwin={c}" for c in classes), context, flags, clause


_OFFSETS = tuple(d for d in range(-WINDOW, WINDOW + 1) if d)


def token_features(tokens: Sequence[str]) -> list[list[str]]:
    """The feature strings of each token (families in the module docstring)."""
    n = len(tokens)
    info = [_word(t) for t in tokens]
    lower = [t.lower() for t in tokens]
    before, after, exiting, scopes = context_cues([x[5] for x in info], [x[6] for x in info])
    entity_after = entities_after([x[5] for x in info])
    clause = clause_classes([x[7] for x in info], [x[6] for x in info])
    feats: list[list[str]] = []
    for i in range(n):
        own, kw = info[i][0], info[i][1]
        f = list(own)
        for j, d in enumerate(_OFFSETS):
            m = i + d
            f.append(info[m][2][j] if 0 <= m < n else _EDGE[j][m >= n])
        f.append(f"bi[-1]={lower[i - 1] if i else '<s>'}|{lower[i]}")
        f.extend(kw)
        if i > 0:
            f.extend(info[i - 1][3][0])  # the previous token's classes: kw[-1]=
        if i + 1 < n:
            f.extend(info[i + 1][3][1])  # the next token's: kw[+1]=
        near: set[str] = set()
        for m in range(max(0, i - KEYWORD_WINDOW), min(n, i + KEYWORD_WINDOW + 1)):
            if m != i:
                near.update(info[m][4])
        f.extend(sorted(near))
        if i == 0:
            f.append("BOS")
        if i == n - 1:
            f.append("EOS")
        if i > 0 and lower[i - 1] in SENTENCE_END:
            f.append("after_period")
        if i + 1 < n and lower[i + 1] in SENTENCE_END:
            f.append("before_period")
        f.extend(f"cue<={c}" for c in before[i])
        f.extend(f"cue>={c}" for c in after[i])
        f.append(f"ent>={entity_after[i]}")
        if exiting[i]:
            f.append("after_exit")
        f.extend(_SCOPE_NAMES[scopes[i]])
        f.extend(clause[i])
        feats.append(f)
    return feats


def clause_classes(clause: Sequence[Sequence[str]], flags: Sequence[int]) -> list[tuple[str, ...]]:
    """Per token: the `cl=` strings of every token of its clause, sorted (a clause starts at a
    joiner: "and", "then", a comma or a period), so every word of "take the third right" knows
    the ordinal, not only the words within the window of "third"."""
    out: list[tuple[str, ...]] = []
    start, n = 0, len(clause)
    for i in range(n + 1):
        if i == n or (i > start and flags[i] & 4):
            found = tuple(sorted({c for m in range(start, i) for c in clause[m]}))
            out.extend([found] * (i - start))
            start = i
    return out


def entities_after(contexts: Sequence[tuple[str, ...]]) -> list[str]:
    """Per token: the entity class (`door`, `hall`) of the nearest entity word after it, at any
    distance, or `</s>`: "take a right and wait in that [doorway]" names the door after the stop."""
    out = ["</s>"] * len(contexts)
    last = "</s>"
    for i in range(len(contexts) - 1, -1, -1):
        out[i] = last
        for c in contexts[i]:
            if c.startswith("ent:"):
                last = c[4:]
    return out


_SCOPE_NAMES = tuple(
    tuple(f"scope={name}" for k, name in enumerate(SCOPES) if mask >> k & 1) for mask in range(1 << len(SCOPES))
)
"""Scope mask -> its `scope=` feature names."""


def context_cues(
    contexts: Sequence[tuple[str, ...]], flags: Sequence[int]
) -> tuple[list[tuple[str, ...]], list[tuple[str, ...]], list[bool], list[int]]:
    """Per token: the context classes of the nearest cue before it and after it (`<s>` / `</s>`
    when there is none), whether it stands after an exit word with no side or ordinal since, and
    the mask of the scopes (`SCOPES`) opened earlier in its clause (a joiner closes them)."""
    n = len(contexts)
    before: list[tuple[str, ...]] = [("<s>",)] * n
    after: list[tuple[str, ...]] = [("</s>",)] * n
    exiting = [False] * n
    scopes = [0] * n
    last: tuple[str, ...] = ("<s>",)
    state = False
    scope = 0
    for i in range(n):
        before[i] = last
        exiting[i] = state
        scopes[i] = scope
        if contexts[i]:
            last = contexts[i]
        g = flags[i]
        if g & _RESET:
            state = False
        elif g & 1:
            state = True
        scope = 0 if g & 4 else scope | g >> 3
    last = ("</s>",)
    for i in range(n - 1, -1, -1):
        after[i] = last
        if contexts[i]:
            last = contexts[i]
    return before, after, exiting, scopes


_EDGE = tuple((f"lw[{d:+d}]=<s>", f"lw[{d:+d}]=</s>") for d in _OFFSETS)
"""Window features past the start (`<s>`) and the end (`</s>`) of the instruction."""


_KWIN_STRINGS = tuple(sorted({f"kwin={cls}:{value}" for cls, words in KEYWORDS.items() for value in words.values()}))
"""Every possible `kwin=` string, in the order `token_features` sorts them."""
_KWIN_BIT = {name: 1 << b for b, name in enumerate(_KWIN_STRINGS)}

_CUE_WORDS = tuple(sorted({w for words in KEYWORDS.values() for w in words}))
"""Every word `cue_word` can answer: the keyword parts of `_word` of these are all there are."""

ROW_END = -2
"""Closes a token's row in `Vocabulary.token_rows` (feature ids are >= 0, -1 an unknown one)."""


def rows_to_csr(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`Vocabulary.token_rows` as an int64 array -> CSR `(indptr, indices)`, unknown ids dropped."""
    ends = np.flatnonzero(rows == ROW_END)
    known = rows >= 0
    indptr = np.zeros(len(ends) + 1, dtype=np.int64)
    indptr[1:] = np.cumsum(known)[ends]
    return indptr, rows[known]


_CACHE_SIZE = 1 << 16
"""Bound on a vocabulary's per-token and per-bigram id caches (cleared when full)."""


class _TokenIds(NamedTuple):
    """A token's contribution as ids (`Vocabulary.encode_tokens`), -1 for an unknown feature in
    `own` and `seen_from`; `kwin` is a bit mask over `_KWIN_STRINGS`, so the window's union is an
    OR and its string order the bit order. (A named tuple: built once per distinct token, which on
    unseen text is most of them, so it must be cheap to make, unlike a frozen dataclass.)"""

    own: tuple[int, ...]
    seen_from: tuple[int, ...]
    kw: tuple[int, ...]
    kw_prev: tuple[int, ...]
    kw_next: tuple[int, ...]
    kwin: int
    lower: str
    context: tuple[str, ...]
    flags: int
    cue_lt: tuple[int, ...]
    """The `cue<=` ids this token gives the tokens after it (its context classes), () if none."""
    cue_gt: tuple[int, ...]
    """The `cue>=` ids it gives the tokens before it."""
    ent_gt: int
    """The `ent>=` id it gives the tokens before it; -2 when it names no entity."""
    clause: tuple[str, ...] = ()
    """The `cl=` strings it gives every token of its clause."""


_MISSING = repeat(-1)
"""The default of every id look-up (`map(index.get, names, _MISSING)`): -1 for an unknown feature."""
_new_token_ids = tuple.__new__
_KeywordIds = tuple[tuple[int, ...], tuple[int, ...], tuple[int, ...], int, tuple[int, ...], tuple[int, ...], int]
_NO_KEYWORD: _KeywordIds = ((), (), (), 0, (), (), -2)
"""The keyword part of `_TokenIds` (kw .. kwin, then cue_lt, cue_gt, ent_gt) of a token with no
keyword class (most tokens)."""


def _edge_ids(index: dict[str, int], side: int) -> _TokenIds:
    """The pseudo-token past the start (side 0, `<s>`) or the end (side 1, `</s>`) of an
    instruction, as seen by the window features."""
    return _TokenIds((), tuple(index.get(e[side], -1) for e in _EDGE), (), (), (), 0, "", (), 0, (), (), -2)


@dataclass(frozen=True)
class Vocabulary:
    """Feature string -> id, fixed at training time (saved in model files as a JSON list)."""

    names: tuple[str, ...]
    index: dict[str, int] = field(init=False, repr=False, compare=False)
    _token_ids: dict[str, _TokenIds] = field(init=False, repr=False, compare=False)
    _keyword_ids: dict[tuple[str, ...], _KeywordIds] = field(init=False, repr=False, compare=False)
    _bigram_ids: dict[tuple[str, str], int] = field(init=False, repr=False, compare=False)
    _kwin_ids: dict[int, tuple[int, ...]] = field(init=False, repr=False, compare=False)
    _kwin_bit_ids: tuple[int, ...] = field(init=False, repr=False, compare=False)
    _fixed_ids: tuple[_TokenIds, _TokenIds, tuple[int, ...]] = field(init=False, repr=False, compare=False)
    _scope_ids: tuple[tuple[int, ...], ...] = field(init=False, repr=False, compare=False)
    _ent_end: int = field(init=False, repr=False, compare=False)
    _cue_edges: tuple[tuple[int, ...], tuple[int, ...]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        index = {name: i for i, name in enumerate(self.names)}
        if len(index) != len(self.names):
            raise ValueError("vocabulary: duplicate feature names")
        object.__setattr__(self, "index", index)
        object.__setattr__(self, "_token_ids", {})
        # the keyword part of every token with keyword classes, fixed with the vocabulary like the
        # ids below: a keyword token (most of an instruction) then costs a dict look-up, seen or not
        keyword_ids: dict[tuple[str, ...], _KeywordIds] = {}
        object.__setattr__(self, "_keyword_ids", keyword_ids)
        for cue in _CUE_WORDS:
            _, kw, _, kw_near, kwin, context, _, _ = _word(cue)
            if kw and kw not in keyword_ids:
                keyword_ids[kw] = self._keyword_ids_of(kw_near, kwin, context, kw)
        object.__setattr__(self, "_bigram_ids", {})
        object.__setattr__(self, "_kwin_ids", {})
        object.__setattr__(self, "_kwin_bit_ids", tuple(index.get(name, -1) for name in _KWIN_STRINGS))
        scope_ids = tuple(tuple(i for i in map(index.get, names) if i is not None) for names in _SCOPE_NAMES)
        object.__setattr__(self, "_scope_ids", scope_ids)
        object.__setattr__(self, "_ent_end", index.get("ent>=</s>", -1))
        edges = (
            tuple(i for i in (index.get("cue<=<s>"),) if i is not None),
            tuple(i for i in (index.get("cue>=</s>"),) if i is not None),
        )
        object.__setattr__(self, "_cue_edges", edges)
        marks = tuple(index.get(m, -1) for m in ("BOS", "EOS", "after_period", "before_period", "after_exit"))
        object.__setattr__(self, "_fixed_ids", (_edge_ids(index, 0), _edge_ids(index, 1), marks))

    @classmethod
    def fit(cls, feature_lists: Iterable[Sequence[Sequence[str]]], min_count: int = 1) -> Vocabulary:
        """From the token feature lists of many instructions; ids in first-seen order."""
        counts: Counter[str] = Counter()
        for sentence in feature_lists:
            for token in sentence:
                counts.update(token)
        return cls(tuple(name for name, c in counts.items() if c >= min_count))

    def __len__(self) -> int:
        return len(self.names)

    def clear_caches(self) -> None:
        """Empty the id caches of `encode_tokens` (per token, bigram, kwin window), e.g. to
        measure decoding of text never seen before."""
        for cache in (self._token_ids, self._bigram_ids, self._kwin_ids):
            cache.clear()

    def encode(self, feature_lists: Sequence[Sequence[str]]) -> tuple[np.ndarray, np.ndarray]:
        """Token feature lists -> CSR `(indptr, indices)` (int64); unknown features dropped."""
        flat = list(chain.from_iterable(feature_lists))
        # map() over the dict's get runs in C: a generator here cost a quarter of fs-backend's predict
        ids = np.fromiter(map(self.index.get, flat, repeat(-1, len(flat))), dtype=np.int64, count=len(flat))
        lengths = np.fromiter(map(len, feature_lists), dtype=np.int64, count=len(feature_lists))
        known = ids >= 0
        token_of = np.repeat(np.arange(len(feature_lists)), lengths)
        indptr = np.zeros(len(feature_lists) + 1, dtype=np.int64)
        np.cumsum(np.bincount(token_of[known], minlength=len(feature_lists)), out=indptr[1:])
        return indptr, ids[known]

    def _ids_of(self, token: str) -> _TokenIds:
        """The ids of what `token` contributes (see `_word`), unknown features dropped (-1 where a
        single id keeps its place)."""
        cache = self._token_ids
        if len(cache) >= _CACHE_SIZE:
            cache.clear()
        get = self.index.get
        own, kw, seen_from, kw_near, kwin, context, flags, clause = _word(token)
        if kw:
            keyed = self._keyword_ids.get(kw) or self._keyword_ids_of(kw_near, kwin, context, kw)
        else:
            keyed = _NO_KEYWORD
        # tuple.__new__ skips the named tuple's Python-level __new__; own ids keep -1 for an
        # unknown feature, dropped with the rest when the CSR is made
        ids = cache[token] = _new_token_ids(
            _TokenIds,
            (
                tuple(map(get, own, _MISSING)),
                tuple(map(get, seen_from, _MISSING)),
                keyed[0],
                keyed[1],
                keyed[2],
                keyed[3],
                token.lower(),
                context,
                flags,
                keyed[4],
                keyed[5],
                keyed[6],
                clause,
            ),
        )
        return ids

    def _keyword_ids_of(
        self,
        kw_near: tuple[tuple[str, ...], ...],
        kwin: tuple[str, ...],
        context: tuple[str, ...],
        kw: tuple[str, ...],
    ) -> _KeywordIds:
        """The keyword part of `_TokenIds` (kw, kw_prev, kw_next, kwin, then cue_lt, cue_gt,
        ent_gt) of a token whose `_word` has these keyword parts; they all follow from its
        keyword classes, so tokens with the same `kw` share it."""
        get = self.index.get
        return (
            tuple(i for i in map(get, kw) if i is not None),
            tuple(i for i in map(get, kw_near[0]) if i is not None),
            tuple(i for i in map(get, kw_near[1]) if i is not None),
            sum(_KWIN_BIT[c] for c in set(kwin)),
            tuple(i for i in map(get, (f"cue<={c}" for c in context)) if i is not None),
            tuple(i for i in map(get, (f"cue>={c}" for c in context)) if i is not None),
            next((get(f"ent>={c[4:]}", -1) for c in reversed(context) if c.startswith("ent:")), -2),
        )

    def _bigram_id(self, prev: str, cur: str) -> int:
        cache = self._bigram_ids
        if len(cache) >= _CACHE_SIZE:
            cache.clear()
        i = cache[prev, cur] = self.index.get(f"bi[-1]={prev}|{cur}", -1)
        return i

    def _clause_ids(self, info: Sequence[_TokenIds]) -> list[tuple[int, ...]]:
        """Per token: the ids of its clause's `cl=` strings (`clause_classes`, the one clause rule),
        in string order."""
        get = self.index.get
        ids: dict[tuple[str, ...], tuple[int, ...]] = {}
        out: list[tuple[int, ...]] = []
        for names in clause_classes([x.clause for x in info], [x.flags for x in info]):
            found = ids.get(names)
            if found is None:
                found = ids[names] = tuple(k for k in map(get, names) if k is not None)
            out.append(found)
        return out

    def _kwin_id(self, mask: int) -> tuple[int, ...]:
        bit_ids = self._kwin_bit_ids
        found: list[int] = []
        while mask:  # the set bits, lowest first: the order of `_KWIN_STRINGS`
            low = mask & -mask
            i = bit_ids[low.bit_length() - 1]
            if i >= 0:
                found.append(i)
            mask ^= low
        return tuple(found)

    def encode_tokens(self, tokens: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """`encode(token_features(tokens))`, the same ids in the same order, without building the
        feature strings: the ids each distinct token contributes are cached, so prediction only
        assembles integers (the string path cost about half of fs-backend's end-to-end predict)."""
        return rows_to_csr(np.array(self.token_rows(tokens), dtype=np.int64))

    def token_rows(self, tokens: Sequence[str]) -> list[int]:
        """`encode_tokens` before it becomes a CSR: each token's feature ids in order, -1 for an
        unknown one, each token's row closed by `ROW_END` (`rows_to_csr` makes the CSR; a
        compiled decoder may make it itself)."""
        n = len(tokens)
        cache = self._token_ids
        info = [cache.get(t) or self._ids_of(t) for t in tokens]
        start, end, (bos, eos, after, before, exit_id) = self._fixed_ids
        # what `context_cues` and `entities_after` give token_features, as ids in one pass each way
        cue_lt_start, cue_gt_end = self._cue_edges
        cue_before: list[tuple[int, ...]] = [cue_lt_start] * n
        extra: list[tuple[int, ...]] = [()] * n  # after `cue<`, `cue>` and `ent>`: after_exit, scope ids
        last, exiting, scope, scope_ids = cue_lt_start, False, 0, self._scope_ids
        for i, x in enumerate(info):
            cue_before[i] = last
            if exiting:
                extra[i] = (exit_id, *scope_ids[scope])
            elif scope:
                extra[i] = scope_ids[scope]
            if x.context:
                last = x.cue_lt
            g = x.flags
            if g & _RESET:
                exiting = False
            elif g & 1:
                exiting = True
            scope = 0 if g & 4 else scope | g >> 3
        after_ids: list[tuple[int, ...]] = [cue_gt_end] * n
        ent_after = [self._ent_end] * n
        last, ent = cue_gt_end, self._ent_end
        for i in range(n - 1, -1, -1):
            after_ids[i], ent_after[i] = last, ent
            x = info[i]
            if x.context:
                last = x.cue_gt
                if x.ent_gt != -2:
                    ent = x.ent_gt
        clause_ids = self._clause_ids(info)
        pad = (start, start, *info, end, end)  # token m at pad[m + 2]; window offsets -2, -1, +1, +2
        masks = (0, 0, 0, *(x.kwin for x in info), 0, 0, 0)  # token m at masks[m + 3]
        near = [
            a | b | c | d | e | f
            for a, b, c, d, e, f in zip(masks, masks[1:], masks[2:], masks[4:], masks[5:], masks[6:])
        ]
        bigrams, kwin_ids = self._bigram_ids, self._kwin_ids
        flat: list[int] = []  # -1 where a feature is unknown (dropped in the CSR)
        ext, app = flat.extend, flat.append
        prev = "<s>"
        # the neighbours come from `pad` (the edges past either end have `lower` "", never a sentence end)
        rows = zip(info, pad, pad[1:], pad[3:], pad[4:], near, cue_before, after_ids, ent_after, extra, clause_ids)
        for x, x_2, x_1, x1, x2, window, cue_lt, cue_gt, ent_gt, rest, clause in rows:
            ext(x.own)
            app(x_2.seen_from[0])
            app(x_1.seen_from[1])
            app(x1.seen_from[2])
            app(x2.seen_from[3])
            cur = x.lower
            v = bigrams.get((prev, cur))
            app(self._bigram_id(prev, cur) if v is None else v)
            prev = cur
            ext(x.kw)
            ext(x_1.kw_prev)
            ext(x1.kw_next)
            if window:
                found = kwin_ids.get(window)
                if found is None:
                    found = kwin_ids[window] = self._kwin_id(window)
                ext(found)
            if x_1 is start:
                app(bos)
            if x1 is end:
                app(eos)
            if x_1.lower in SENTENCE_END:
                app(after)
            if x1.lower in SENTENCE_END:
                app(before)
            ext(cue_lt)
            ext(cue_gt)
            app(ent_gt)
            ext(rest)
            ext(clause)
            app(ROW_END)
        return flat

    def to_json(self) -> list[str]:
        return list(self.names)

    @classmethod
    def from_json(cls, names: object) -> Vocabulary:
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise ValueError("vocabulary must be a JSON list of strings")
        return cls(tuple(names))
