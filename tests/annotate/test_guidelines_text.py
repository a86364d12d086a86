"""The UI's help states the rules of docs/guidelines.md: every quoted example is in the document."""

from __future__ import annotations

import re
from pathlib import Path

from wayframe.annotate.guidelines import EXAMPLES, RULES

DOC = (Path(__file__).resolve().parents[2] / "docs" / "guidelines.md").read_text()
QUOTED = re.compile(r"'([^']{6,})'")


def _norm(text: str) -> str:
    return re.sub(r"\s+", " ", text.replace("\u2026", "...")).lower()


def test_every_example_quoted_in_the_help_is_in_the_guidelines() -> None:
    doc = _norm(DOC)
    quoted = [q for rule in RULES for q in QUOTED.findall(rule)]
    assert len(quoted) >= 15
    missing = [q for q in quoted if _norm(q) not in doc]
    assert missing == []


def test_every_section_reference_names_a_section_of_the_guidelines() -> None:
    sections = {m for m in re.findall(r"^## (\d+)\.", DOC, flags=re.M)}
    cited = {m for rule in RULES for m in re.findall(r"§(\d+)", rule)}
    assert cited and cited <= sections


def test_the_settled_rules_are_stated() -> None:
    text = " ".join(RULES).lower()
    for rule in ("room number", "exit the room", "stop", "wait", "filler", "relative counting", "correction"):
        assert rule in text, rule


def test_frame_examples_are_the_guidelines_wording_where_it_has_one() -> None:
    doc = _norm(DOC)
    from_doc = [e for e in EXAMPLES.values() if _norm(e) in doc]
    assert len(from_doc) >= 9
