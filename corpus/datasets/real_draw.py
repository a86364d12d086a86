"""The seeded draw of real R2R sentences for the real-language sets (dev-real, real-train).

Source: the unlabelled R2R training-split phrasing in `../shared/real-phrasing/` (Anderson et al.,
CVPR 2018; MIT licence). Two steps, both seeded and recorded in `corpus/data/real/`:

1. **Pool split.** Every `path_id` of the sentence file is assigned once to the `dev` or the
   `train` pool (a seeded permutation; the first `DEV_SHARE` of it is dev). All three R2R
   instructions of a path go to the same pool, so no source instruction (nor its sibling
   descriptions of the same route) feeds both sets.
2. **Draw order.** Within a pool, the sentences that pass `KEYWORDS` (they already mention a door,
   doorway, hall, hallway or corridor; the filter keeps those that also turn, count or name an end)
   are put in one seeded random order. Annotators take them in that order and never choose by how
   any model does on them; each drawn sentence is annotated (joined with up to two neighbouring
   sentences of its instruction where that reads naturally) or set aside with a reason.

`python -m wayframe.corpus.datasets.real_draw show dev 0 40` prints drawn rows with the sentences
around them (for annotating); `--check` recomputes the pool split and verifies that every source
row named in the annotation files is in its set's pool and sits at its recorded draw rank.
"""

from __future__ import annotations

import csv
import json
import os
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from wayframe.schema.errors import WayframeError

SEED = 20260510
DEV_SHARE = 0.4
SOURCE_ENV = "WAYFRAME_REAL_PHRASING"
REAL_FOLDER = Path(__file__).parent.parent / "data" / "real"
POOLS_FILE = REAL_FOLDER / "pools.json"
ANNOTATION_FILES = {
    "dev": REAL_FOLDER / "dev-real.annotations.jsonl",
    "train": REAL_FOLDER / "real-train.annotations.jsonl",
}

KEYWORDS = re.compile(
    r"\b(left|right|first|second|third|fourth|1st|2nd|3rd|4th|last|end|next|straight|ahead|front)\b", re.IGNORECASE
)
"""A drawn sentence must turn, count or name an end (every source sentence already names a door or hall)."""
SENTENCE_BREAK = re.compile(r"(?<=[.!?])\s+")
"""How the source file splits an instruction into its numbered sentences (reproduces all 6,800 indexes)."""


@dataclass(frozen=True, slots=True)
class SourceSentence:
    """One source row: sentence `sentence` of instruction `instruction` (0-2) of R2R path `path_id`."""

    path_id: int
    instruction: int
    sentence: int
    text: str


def source_folder() -> Path:
    """The real-phrasing folder: $WAYFRAME_REAL_PHRASING, else `../shared/real-phrasing` beside the repository."""
    env = os.environ.get(SOURCE_ENV)
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3] / "shared" / "real-phrasing"


@cache
def load_sentences(folder: Path) -> tuple[SourceSentence, ...]:
    path = folder / "r2r-train-sentences.tsv"
    if not path.exists():
        raise WayframeError(f"{path}: the R2R sentence file is missing (set {SOURCE_ENV})")
    with path.open(encoding="utf-8", newline="") as f:
        rows = csv.DictReader(f, delimiter="\t", quoting=csv.QUOTE_NONE)
        return tuple(
            SourceSentence(int(r["path_id"]), int(r["instruction"]), int(r["sentence"]), r["text"]) for r in rows
        )


@cache
def load_instructions(folder: Path) -> dict[tuple[int, int], str]:
    """(path_id, instruction) -> whole instruction text (only instructions with two or more such sentences)."""
    path = folder / "r2r-train-instructions.tsv"
    if not path.exists():
        raise WayframeError(f"{path}: the R2R instruction file is missing (set {SOURCE_ENV})")
    with path.open(encoding="utf-8", newline="") as f:
        rows = csv.DictReader(f, delimiter="\t", quoting=csv.QUOTE_NONE)
        return {(int(r["path_id"]), int(r["instruction"])): r["text"] for r in rows}


def sentence_spans(text: str) -> list[tuple[int, int]]:
    """Character spans of the numbered sentences of an instruction (the source file's splitting)."""
    spans = []
    start = len(text) - len(text.lstrip())
    for m in SENTENCE_BREAK.finditer(text):
        spans.append((start, m.start()))
        start = m.end()
    end = len(text.rstrip())
    if start < end:
        spans.append((start, end))
    return spans


def pool_split(sentences: Sequence[SourceSentence], seed: int = SEED) -> dict[str, list[int]]:
    """path_id -> pool: a seeded permutation of the sorted path ids, the first DEV_SHARE of it dev."""
    ids = sorted({s.path_id for s in sentences})
    order = np.random.default_rng([seed, 0x9001]).permutation(len(ids))
    n_dev = round(DEV_SHARE * len(ids))
    dev = sorted(ids[int(i)] for i in order[:n_dev])
    train = sorted(ids[int(i)] for i in order[n_dev:])
    return {"dev": dev, "train": train}


def draw_order(sentences: Sequence[SourceSentence], pool: str, seed: int = SEED) -> list[SourceSentence]:
    """The pool's keyword-filtered sentences in their seeded random draw order."""
    members = set(pool_split(sentences, seed)[pool])
    eligible = [s for s in sentences if s.path_id in members and KEYWORDS.search(s.text)]
    eligible.sort(key=lambda s: (s.path_id, s.instruction, s.sentence))
    order = np.random.default_rng([seed, 0xD4A3, 0 if pool == "dev" else 1]).permutation(len(eligible))
    return [eligible[int(i)] for i in order]


def repeats(order: Sequence[SourceSentence]) -> dict[int, int]:
    """rank -> the earlier rank of a sentence of the same instruction: such a draw is skipped (one
    instruction of the set per R2R instruction, so no source text is used twice)."""
    first: dict[tuple[int, int], int] = {}
    out: dict[int, int] = {}
    for rank, s in enumerate(order):
        key = (s.path_id, s.instruction)
        if key in first:
            out[rank] = first[key]
        else:
            first[key] = rank
    return out


def context(s: SourceSentence, folder: Path) -> list[tuple[int, str]]:
    """The numbered sentences of `s`'s instruction (only `s` itself when the whole text is not in the source)."""
    whole = load_instructions(folder).get((s.path_id, s.instruction))
    if whole is None:
        return [(s.sentence, s.text)]
    return [(i, whole[a:b]) for i, (a, b) in enumerate(sentence_spans(whole))]


def joined_text(path_id: int, instruction: int, sentences: Sequence[int], folder: Path) -> str:
    """Consecutive sentences of one instruction, verbatim (the original spacing between them kept)."""
    whole = load_instructions(folder).get((path_id, instruction))
    if whole is None:
        if len(sentences) != 1:
            raise WayframeError(f"path {path_id}/{instruction}: only one sentence is known, cannot join {sentences}")
        match = [
            r
            for r in load_sentences(folder)
            if (r.path_id, r.instruction, r.sentence) == (path_id, instruction, sentences[0])
        ]
        if not match:
            raise WayframeError(f"path {path_id}/{instruction}: no sentence {sentences[0]}")
        return match[0].text
    spans = sentence_spans(whole)
    if list(sentences) != list(range(sentences[0], sentences[-1] + 1)) or sentences[-1] >= len(spans):
        raise WayframeError(f"path {path_id}/{instruction}: sentences {sentences} are not consecutive sentences of it")
    return whole[spans[sentences[0]][0] : spans[sentences[-1]][1]]


def check(folder: Path) -> list[str]:
    """Problems with the recorded pools and annotation files against a fresh draw ([] when consistent)."""
    sentences = load_sentences(folder)
    pools = pool_split(sentences)
    problems: list[str] = []
    recorded = json.loads(POOLS_FILE.read_text(encoding="utf-8"))
    if recorded.get("seed") != SEED or recorded.get("dev") != pools["dev"] or recorded.get("train") != pools["train"]:
        problems.append(f"{POOLS_FILE}: differs from the seeded pool split (rewrite it with --write-pools)")
    for pool, path in ANNOTATION_FILES.items():
        if not path.exists():
            continue
        order = draw_order(sentences, pool)
        rank = {(s.path_id, s.instruction, s.sentence): i for i, s in enumerate(order)}
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            row = json.loads(line)
            key = (row["path_id"], row["instruction"], row["drawn_sentence"])
            if rank.get(key) != row["draw_rank"]:
                problems.append(f"{path.name}:{n}: drawn sentence {key} is not at draw rank {row['draw_rank']}")
            if row.get("text") is not None:
                want = joined_text(row["path_id"], row["instruction"], row["sentences"], folder)
                if want != row["text"]:
                    problems.append(f"{path.name}:{n}: text is not the verbatim source sentences {row['sentences']}")
    return problems


USAGE = "usage: python -m wayframe.corpus.datasets.real_draw (show {dev,train} START STOP | write-pools | check)"


def main(argv: Sequence[str] | None = None) -> int:
    """`show`, `write-pools` or `check` (plain argv parsing: argparse lives in wayframe/ only)."""
    args = list(sys.argv[1:] if argv is None else argv)
    cmd = args[0] if args else ""
    ok = (
        cmd == "show" and len(args) == 4 and args[1] in ("dev", "train") and args[2].isdigit() and args[3].isdigit()
    ) or (cmd in ("write-pools", "check") and len(args) == 1)
    if not ok:
        print(USAGE, file=sys.stderr)
        return 2
    folder = source_folder()
    if cmd == "show":
        order = draw_order(load_sentences(folder), args[1])
        skipped = repeats(order)
        for rank in range(int(args[2]), min(int(args[3]), len(order))):
            s = order[rank]
            if rank in skipped:
                print(f"## rank {rank}  SKIP: same instruction as rank {skipped[rank]}")
                continue
            print(f"## rank {rank}  path {s.path_id}/{s.instruction}  drawn sentence {s.sentence}")
            for i, text in context(s, folder):
                print(f"   {'>' if i == s.sentence else ' '}{i}: {text}")
        return 0
    if cmd == "write-pools":
        pools = pool_split(load_sentences(folder))
        payload = {"seed": SEED, "dev_share": DEV_SHARE, **pools}
        POOLS_FILE.parent.mkdir(parents=True, exist_ok=True)
        from wayframe.corpus.store import atomic_write_text

        atomic_write_text(POOLS_FILE, json.dumps(payload, separators=(",", ":")) + "\n")
        print(f"{POOLS_FILE}: dev {len(pools['dev'])} paths, train {len(pools['train'])} paths")
        return 0
    problems = check(folder)
    for p in problems:
        print(f"wayframe: error: {p}", file=sys.stderr)
    if not problems:
        print("real draw: pools and annotation files match the seeded draw")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
