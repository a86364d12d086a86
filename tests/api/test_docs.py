"""docs/api.md's worked example runs as written."""

from __future__ import annotations

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[2] / "docs" / "api.md"


def code_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_the_worked_example_runs(capsys) -> None:
    blocks = code_blocks(DOC.read_text(encoding="utf-8"))
    assert blocks, "docs/api.md has no python code block"
    namespace: dict[str, object] = {"__name__": "docs_api_example"}
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), namespace)
    printed = capsys.readouterr().out
    assert "['GHR1', 'EDL2'] R311" in printed
    assert "crf {'c1': 0.0, 'c2': 1.0, 'max_iterations': 30}" in printed
    assert "follow-through" in printed and "heuristic" in printed
