"""A tiny document model for the reports: sections of paragraphs, tables, pre-formatted blocks and
PNG figures, rendered both to Markdown (figures as files beside it) and to one self-contained
HTML page (figures embedded as base64), so the two always say the same thing."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Table:
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""


@dataclass(frozen=True)
class Figure:
    name: str  # file name stem, e.g. "follow_through"
    png: bytes
    caption: str


@dataclass(frozen=True)
class Pre:
    text: str


@dataclass
class Section:
    title: str
    blocks: list[str | Table | Figure | Pre] = field(default_factory=list)
    level: int = 2

    def add(self, *blocks: str | Table | Figure | Pre) -> Section:
        self.blocks.extend(blocks)
        return self


def table(header: Sequence[str], rows: Sequence[Sequence[object]], caption: str = "") -> Table:
    return Table(tuple(header), tuple(tuple(str(c) for c in r) for r in rows), caption)


_MD_ESCAPES = str.maketrans({"&": "&amp;", "<": "&lt;", ">": "&gt;", "[": "\\[", "]": "\\]"})


def _md_text(text: str, *, one_line: bool = False) -> str:
    """Report text for Markdown: HTML and link syntax escaped (no raw `<script>`, no live `[x](javascript:...)`
    link), control characters escaped, and with `one_line` no newline (a heading or cell stays one)."""
    from wayframe.schema.printable import printable

    lines = text.translate(_MD_ESCAPES).split("\n")
    if one_line:
        return printable(" ".join(lines))
    # a user's text cannot start a heading, quote or list inside a paragraph
    return "\n".join(
        printable(line)
        if not line.lstrip().startswith(("#", ">", "-", "+", "=")) or k == 0
        else "\\" + printable(line.lstrip())
        for k, line in enumerate(lines)
    )


def _md_cell(text: str) -> str:
    return _md_text(text, one_line=True).replace("|", "\\|")


def _fence(text: str) -> str:
    """A code fence longer than any run of backticks in `text`, so the text cannot close it."""
    longest = run = 0
    for c in text:
        run = run + 1 if c == "`" else 0
        longest = max(longest, run)
    return "`" * max(3, longest + 1)


def to_markdown(title: str, sections: Sequence[Section], figure_folder: str = "plots") -> str:
    out = [f"# {_md_text(title, one_line=True)}", ""]
    for s in sections:
        out += [f"{'#' * s.level} {_md_text(s.title, one_line=True)}", ""]
        for b in s.blocks:
            if isinstance(b, str):
                out += [_md_text(b), ""]
            elif isinstance(b, Table):
                if b.caption:
                    out += [f"*{_md_text(b.caption, one_line=True)}*", ""]
                out.append("| " + " | ".join(_md_cell(h) for h in b.header) + " |")
                out.append("|" + "|".join(" --- " for _ in b.header) + "|")
                out += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in b.rows]
                out.append("")
            elif isinstance(b, Figure):
                caption = _md_text(b.caption, one_line=True)
                out += [f"![{caption}]({figure_folder}/{b.name}.png)", "", f"*{caption}*", ""]
            else:
                body = b.text.rstrip("\n")
                fence = _fence(body)
                out += [fence, body, fence, ""]
    return "\n".join(out).rstrip() + "\n"


_CSS = """
body{font-family:system-ui,sans-serif;max-width:72rem;margin:2rem auto;padding:0 1rem;color:#222}
table{border-collapse:collapse;margin:.5rem 0 1.2rem;font-size:.9rem}
th,td{border:1px solid #ccc;padding:.25rem .5rem;text-align:right}
th{background:#f3f3f3} td:first-child,th:first-child{text-align:left}
caption{caption-side:top;text-align:left;font-style:italic;padding:.2rem 0}
pre{background:#f8f8f8;padding:.5rem;overflow-x:auto;font-size:.75rem;line-height:1.1}
img{max-width:100%} figure{margin:1rem 0} figcaption{font-style:italic}
"""


def _inline(text: str) -> str:
    """Markdown-ish inline text to HTML: escapes, `code` and **bold**."""
    import re

    t = html.escape(text)
    t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
    return re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", t)


def to_html(title: str, sections: Sequence[Section]) -> str:
    out = [
        "<!DOCTYPE html>",
        "<html lang='en'><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
    ]
    for s in sections:
        h = min(s.level, 6)
        out.append(f"<h{h}>{html.escape(s.title)}</h{h}>")
        for b in s.blocks:
            if isinstance(b, str):
                out.append(f"<p>{_inline(b)}</p>")
            elif isinstance(b, Table):
                out.append("<table>")
                if b.caption:
                    out.append(f"<caption>{_inline(b.caption)}</caption>")
                out.append("<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in b.header) + "</tr>")
                out += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in b.rows]
                out.append("</table>")
            elif isinstance(b, Figure):
                data = base64.b64encode(b.png).decode("ascii")
                out.append(
                    f"<figure><img alt='{html.escape(b.caption)}' src='data:image/png;base64,{data}'>"
                    f"<figcaption>{html.escape(b.caption)}</figcaption></figure>"
                )
            else:
                out.append(f"<pre>{html.escape(b.text)}</pre>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def write_report(
    folder: Path, stem: str, title: str, sections: Sequence[Section], *, force: bool = True
) -> tuple[Path, Path]:
    """`<stem>.md` with its PNGs in `plots/`, and a self-contained `<stem>.html`, each written atomically
    through `corpus.destinations` (never into a version or over a workspace's file; an existing
    report file only with `force`). Every file is checked before any is written."""
    from wayframe.corpus.destinations import exclusive_write_files, output_folder

    figures = [b for s in sections for b in s.blocks if isinstance(b, Figure)]
    md, page = folder / f"{stem}.md", folder / f"{stem}.html"
    output_folder(folder, [md.name, page.name], force=force)
    if figures:
        (folder / "plots").mkdir(exist_ok=True)
    files = {folder / "plots" / f"{f.name}.png": f.png for f in figures}
    files[md] = to_markdown(title, sections).encode("utf-8")
    files[page] = to_html(title, sections).encode("utf-8")
    exclusive_write_files(files, force=force, what="report file")
    return md, page
