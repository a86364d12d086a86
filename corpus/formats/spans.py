"""Character spans labelled by frame, the currency of span-labelling tools (doccano, Label Studio):
an instruction's segments as `(char start, char end, "EDL2")` and back, and which of an
instruction's annotations a one-annotation format carries.

A span starts at its first token's first character and ends after its last token's last
character, so spans read back onto the same token segments exactly when the tokenization is the
same; writers therefore add the token offsets whenever the text's own tokenization
(`corpus.datasets.tokenizer.tokenize`) would differ.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from wayframe.corpus.datasets.records import Annotation, Instruction
from wayframe.corpus.datasets.tokenizer import tokenize
from wayframe.schema.segments import Segment

CharSpan = tuple[int, int, str]


def char_spans(instruction: Instruction, segments: Iterable[Segment]) -> list[CharSpan]:
    """The segments as character spans into the instruction's text."""
    toks = instruction.tokens
    return [(toks[s.start].start, toks[s.end - 1].end, str(s.frame)) for s in segments]


def reference(annotations: Iterable[Annotation]) -> Annotation | None:
    """The annotation a one-annotation format carries: the gold one, else the only annotation,
    else the only finished (`done`) one; None when that is not decided."""
    anns = tuple(annotations)
    gold = [a for a in anns if a.gold]
    if gold:
        return gold[0]
    if len(anns) == 1:
        return anns[0]
    done = [a for a in anns if a.status == "done"]
    return done[0] if len(done) == 1 else None


def instruction_metadata(instruction: Instruction) -> dict[str, Any]:
    """The instruction's fields besides its text, under the JSONL record's keys (`corpus.formats.jsonl`),
    with `tokens`/`offsets` only when the text's own tokenization differs."""
    i = instruction
    out: dict[str, Any] = {
        "id": i.id,
        "start": str(i.start),
        "goal": i.goal,
        "map": i.map_id,
        "giver": i.giver,
        "route": i.route,
        "area": i.area,
    }
    if tokenize(i.text) != i.tokens:
        out["tokens"] = [t.text for t in i.tokens]
        out["offsets"] = [[t.start, t.end] for t in i.tokens]
    return out
