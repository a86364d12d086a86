"""The bundled gold follows docs/guidelines.md wherever a rule can be checked mechanically.

Checked on the bundled corpus (the synthesizer's gold) and on the hand-annotated real sets, so the
three follow one set of rules: the goal's number or description is outside every segment (§2), no
segment opens with leaving the start room or opens or closes with a stop/wait word (§2), and every
segment starts and ends on a word token (§1).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER, Dataset, load_dataset

STOP_WORDS = frozenset({"stop", "wait", "stand", "stay"})
EXIT_OPENINGS = re.compile(r"^(exit|leave|walk out|step out|go out|come out|get out|turn around)\b")
GOAL_TAIL = re.compile(r"\b(that's|that is|this is) (the one|it|your room|your destination)$")
ROOM_NUMBER = re.compile(r"^\d{3,}$")
WORD = re.compile(r"\w")
REAL = Path(DEFAULT_FOLDER).parent


def rule_problems(ds: Dataset) -> list[str]:
    """Every violation of a mechanically checkable guideline, one line each."""
    problems: list[str] = []
    for inst in ds.instructions:
        gold = ds.gold(inst.id)
        if gold is None:
            continue
        label = str(ds.maps[inst.map_id].nodes[inst.goal].get("label") or inst.goal).lower()
        words = [t.text.lower() for t in inst.tokens]
        for s in gold.segments:
            seg = words[s.start : s.end]
            text = " ".join(seg)
            where = f"{inst.id} {s.frame} {text!r}"
            if any(ROOM_NUMBER.match(w) for w in seg) or label in seg:
                problems.append(f"{where}: a room number or the goal label inside a segment")
            if seg[0] in STOP_WORDS or seg[-1] in STOP_WORDS:
                problems.append(f"{where}: starts or ends with a stop/wait word")
            if EXIT_OPENINGS.match(text):
                problems.append(f"{where}: begins by leaving the start room")
            if GOAL_TAIL.search(text):
                problems.append(f"{where}: ends with a description of the goal")
            first, last = inst.tokens[s.start], inst.tokens[s.end - 1]
            if not (WORD.match(first.text) and WORD.match(last.text[-1])):
                problems.append(f"{where}: does not start and end on a word")
            if first.start > 0 and inst.text[first.start - 1].isalnum():
                problems.append(f"{where}: starts inside a token")
            if last.end < len(inst.text) and inst.text[last.end].isalnum():
                problems.append(f"{where}: ends inside a token")
    return problems


def test_bundled_gold_follows_the_guidelines() -> None:
    ds = load_dataset(DEFAULT_FOLDER)
    assert rule_problems(ds) == []


@pytest.mark.parametrize("name", ["dev-real", "real-train"])
def test_real_sets_follow_the_same_rules(name: str) -> None:
    folder = REAL / name
    if not (folder / "instructions.parquet").exists():
        pytest.fail(f"{folder} is missing")
    assert rule_problems(load_dataset(folder, verify=False)) == []


def test_the_checker_finds_each_kind_of_violation() -> None:
    """The rules bite: gold written the old way (room number, exit, stop inside) is reported."""
    from dataclasses import replace

    from wayframe.corpus.datasets.dataset import Annotation
    from wayframe.corpus.datasets.tokenizer import tokenize
    from wayframe.corpus.world.floor import default_map
    from wayframe.schema.frames import Frame
    from wayframe.schema.segments import Segment

    bundled = load_dataset(DEFAULT_FOLDER)
    inst = bundled.instructions[0]
    label = str(default_map().nodes[inst.goal]["label"])
    cases = {
        f"enter the second door on the left, room {label}": "room number",
        "exit the room and take the first right": "leaving the start room",
        "enter the first door on the left and stop": "stop/wait",
        "enter the first door on the right, that's the one": "description of the goal",
    }
    for text, expected in cases.items():
        tokens = tokenize(text)
        one = replace(inst, id="x1", text=text, tokens=tokens)
        segment = Segment(0, len(tokens), Frame.parse("EDL1"))
        ann = Annotation("x1", "t", (segment,), bundled.annotations[0].created, gold=True)
        ds = Dataset((one,), (ann,), dict(bundled.maps))
        found = rule_problems(ds)
        assert len(found) == 1 and expected in found[0], (text, found)
