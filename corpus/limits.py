"""Bounds on what Wayframe reads: input files must be regular files of bounded size, lines and JSON
documents bounded in size and depth, so that a hostile or broken input is refused with one line
before it can take the machine's memory.

Each cap can be set by an environment variable (bytes, or elements for model arrays):

| variable                        | default  | bounds                                  |
|---------------------------------|----------|-----------------------------------------|
| `WAYFRAME_MAX_IMPORT_BYTES`     | 4 GiB    | a file given to `corpus import`/convert |
| `WAYFRAME_MAX_LINE_BYTES`       | 1 MiB    | one line of a JSONL, CoNLL or CSV file  |
| `WAYFRAME_MAX_MAP_BYTES`        | 8 MiB    | a map (.json) or floor-plan file        |
| `WAYFRAME_MAX_MODEL_META_BYTES` | 4 MiB    | a model file's `meta.json`              |
| `WAYFRAME_MAX_MODEL_ELEMENTS`   | 32 M     | one array of a model file (elements)    |
| `WAYFRAME_MAX_MODEL_BYTES`      | 128 MiB  | a model file, and its arrays decompressed|
| `WAYFRAME_MAX_JSON_CONTAINERS`  | 250,000  | objects + lists in one JSON document    |

The defaults keep the memory a refused input can take under 200 MB (a test measures it) while
leaving room: the bundled map is 53 KB, the shipped model 140 KB with a 74 KB `meta.json`.
| `WAYFRAME_MAX_MANIFEST_BYTES`   | 16 MiB   | a dataset version's manifest.json       |
"""

from __future__ import annotations

import json
import math
import os
import stat
from pathlib import Path
from typing import Any

from wayframe.schema.errors import WayframeError

_DEFAULTS = {
    "WAYFRAME_MAX_IMPORT_BYTES": 4 << 30,
    "WAYFRAME_MAX_LINE_BYTES": 1 << 20,
    "WAYFRAME_MAX_MAP_BYTES": 8 << 20,
    "WAYFRAME_MAX_MODEL_META_BYTES": 4 << 20,
    "WAYFRAME_MAX_MODEL_ELEMENTS": 32_000_000,
    "WAYFRAME_MAX_MODEL_BYTES": 128 << 20,
    "WAYFRAME_MAX_JSON_CONTAINERS": 250_000,
    "WAYFRAME_MAX_MANIFEST_BYTES": 16 << 20,
}
JSON_MAX_DEPTH = 200
"""Nesting deeper than this in any JSON Wayframe reads is refused (no format of ours nests past 10)."""


def cap(variable: str) -> int:
    """The cap named by `variable` (its environment value when set to a positive integer)."""
    raw = os.environ.get(variable, "").strip()
    if raw:
        try:
            value = int(raw)
        except ValueError:
            value = 0
        if value <= 0:
            raise WayframeError(f"{variable}={raw!r}: expected a positive whole number of bytes")
        return value
    return _DEFAULTS[variable]


def human(n: int) -> str:
    for unit, size in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n} B"


def check_input_file(path: str | os.PathLike[str], what: str = "", limit: str = "WAYFRAME_MAX_IMPORT_BYTES") -> int:
    """The size of `path` when it is a regular file within the cap named by `limit`; else a one-line
    WayframeError (no such file, a folder, a device or fifo, too large)."""
    p = Path(path)
    head = f"{what} {p}".strip()
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise WayframeError(f"{head}: no such file") from None
    except OSError as err:
        raise WayframeError(f"{head}: cannot be read ({err.strerror or err})") from None
    if stat.S_ISDIR(st.st_mode):
        raise WayframeError(f"{head}: is a folder, expected a file")
    if not stat.S_ISREG(st.st_mode):
        raise WayframeError(f"{head}: is not a regular file (a device, fifo or socket); refusing to read it")
    most = cap(limit)
    if st.st_size > most:
        raise WayframeError(
            f"{head}: {human(st.st_size)}, more than the {human(most)} allowed (set {limit} to raise it)"
        )
    return st.st_size


def read_capped(path: str | os.PathLike[str], what: str = "", limit: str = "WAYFRAME_MAX_MAP_BYTES") -> bytes:
    """The bytes of a regular file no larger than the cap (checked on the open file, read at most
    cap + 1 bytes, so a file that grows meanwhile is refused too)."""
    p = Path(path)
    head = f"{what} {p}".strip()
    check_input_file(p, what, limit)
    most = cap(limit)
    try:
        with open(p, "rb") as handle:
            if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
                raise WayframeError(f"{head}: is not a regular file; refusing to read it")
            data = handle.read(most + 1)
    except OSError as err:
        raise WayframeError(f"{head}: cannot be read ({err.strerror or err})") from None
    if len(data) > most:
        raise WayframeError(f"{head}: more than the {human(most)} allowed (set {limit} to raise it)")
    return data


def json_depth_problem(text: str | bytes, most: int = JSON_MAX_DEPTH) -> str | None:
    """A message when `text`'s brackets nest deeper than `most` (a cheap scan that skips strings),
    else None: checked before parsing, so parsing never recurses deep."""
    data = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text
    if data.count(b"[") + data.count(b"{") <= most:
        return None
    depth = 0
    in_string = escaped = False
    for byte in data:
        if in_string:
            if escaped:
                escaped = False
            elif byte == 0x5C:
                escaped = True
            elif byte == 0x22:
                in_string = False
        elif byte == 0x22:
            in_string = True
        elif byte in (0x5B, 0x7B):
            depth += 1
            if depth > most:
                return f"JSON nested more than {most} levels deep"
        elif byte in (0x5D, 0x7D):
            depth -= 1
    return None


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def loads(text: str | bytes, where: str, *, one_line: bool = False) -> Any:
    """`json.loads` that refuses, with one line naming `where`: deep nesting, NaN/Infinity,
    integers of more than 100 digits, numbers out of float range, invalid UTF-8 and lone
    surrogates. `one_line`: the text is one line of a file (errors name the column only)."""
    problem = json_depth_problem(text)
    if problem:
        raise WayframeError(f"{where}: {problem}")
    raw = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text
    most = cap("WAYFRAME_MAX_JSON_CONTAINERS")
    if raw.count(b"{") + raw.count(b"[") > most:  # an over-count (brackets in strings too): cheap and safe
        raise WayframeError(f"{where}: more than {most:,} JSON objects and lists (set WAYFRAME_MAX_JSON_CONTAINERS)")
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as err:
            raise WayframeError(f"{where}: not UTF-8 ({err.reason} at byte {err.start})") from None
    try:
        value = json.loads(text, parse_constant=_no_constant, parse_int=_bounded_int, parse_float=_finite_float)
    except RecursionError:
        raise WayframeError(f"{where}: JSON nested too deep") from None
    except json.JSONDecodeError as err:
        if one_line:
            raise WayframeError(f"{where}: not valid JSON ({err.msg} at column {err.colno})") from None
        raise WayframeError(f"{where}: bad JSON at line {err.lineno}, column {err.colno}: {err.msg}") from None
    except (ValueError, TypeError) as err:
        raise WayframeError(f"{where}: not valid JSON ({' '.join(str(err).split())})") from None
    bad = _lone_surrogate(value)
    if bad:
        raise WayframeError(f"{where}: {bad}")
    return value


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"the number {text[:20]}{'...' if len(text) > 20 else ''} is out of range")
    return value


def _bounded_int(text: str) -> int:
    if len(text.lstrip("-")) > 100:
        raise ValueError(f"an integer of {len(text.lstrip('-'))} digits (at most 100)")
    return int(text)


def _lone_surrogate(value: Any, depth: int = 0) -> str | None:
    """A message when a string in `value` holds a lone surrogate (not text: cannot be written)."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, str):
            if any(0xD800 <= ord(c) <= 0xDFFF for c in v) if not v.isascii() else False:
                return "a string holds a lone surrogate (\\ud800-\\udfff), which is not text"
        elif isinstance(v, dict):
            stack.extend(v.keys())
            stack.extend(v.values())
        elif isinstance(v, list):
            stack.extend(v)
    return None
