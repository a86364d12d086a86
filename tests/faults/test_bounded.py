"""Bounded resources: a bad model file (decompression bomb, huge declared shape, oversized or
overfull meta.json, wrong checksum), map file (/dev/zero, a fifo, too large, nested too deep) or
JSONL line is refused with one line, and the process that refuses it stays under 200 MB (its peak
resident memory, VmHWM, else resource.getrusage, measured in a fresh subprocess)."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from numpy.lib import format as npy

from wayframe.model.features.tokens import FEATURE_VERSION

LIMIT_MB = 200
PROBE = """
import resource, sys
from wayframe.schema.errors import WayframeError
kind, path = sys.argv[1], sys.argv[2]
try:
    if kind == "model":
        from wayframe.model.io.modelfile import read_model
        read_model(path)
    elif kind == "map":
        from wayframe.corpus.world.floor import load_map
        load_map(path)
    elif kind == "plan":
        from wayframe.corpus.world.plan import read_plan
        read_plan(path)
    else:
        from wayframe.corpus.formats.importing import import_file
        import_file(path, sys.argv[3], fmt="jsonl")
    print("ACCEPTED")
except WayframeError as err:
    assert "\\n" not in str(err)
    print("REFUSED", str(err)[:300])
def peak_mb():
    # VmHWM: this process's own high-water mark. ru_maxrss would also count the parent's memory at
    # the fork/vfork before exec (Linux keeps it across execve), i.e. the pytest worker's.
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print("PEAK_MB", peak_mb())
"""


def probe(kind: str, path: Path, *extra: str) -> tuple[str, float]:
    """(outcome, peak RSS in MB) of reading `path` in a fresh process, as `wayframe` would run: the
    environment without the settings other tests' processes leave (NUMBA_*, WAYFRAME_*)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "WAYFRAME_"))}
    done = subprocess.run(
        [sys.executable, "-c", PROBE, kind, str(path), *extra], capture_output=True, text=True, timeout=300, env=env
    )
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr[-2000:]
    lines = done.stdout.splitlines()
    return lines[0], float(lines[-1].split()[1])


def model_file(
    path: Path, arrays: dict[str, tuple[str, tuple[int, ...], int]], *, meta_extra: dict | None = None
) -> Path:
    """A model file whose arrays are (dtype, declared shape, bytes of zeros actually stored), written
    as a stream: a decompression bomb costs the writer no memory either."""
    meta = {
        "format": "wayframe-model",
        "format_version": 1,
        "system": "heuristic",
        "wayframe_version": "0",
        "feature_version": FEATURE_VERSION,
        "training": None,
        "model": {},
        "arrays": {n: {"dtype": d, "shape": list(s), "sha256": "0" * 64} for n, (d, s, _) in arrays.items()},
        **(meta_extra or {}),
    }
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        buf = io.BytesIO()
        np.save(buf, np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8))
        z.writestr("meta.json.npy", buf.getvalue())
        for name, (dtype, shape, stored) in arrays.items():
            with z.open(f"array.{name}.npy", "w", force_zip64=True) as f:
                npy.write_array_header_1_0(f, {"descr": dtype, "fortran_order": False, "shape": shape})
                chunk = bytes(1 << 22)
                while stored > 0:
                    f.write(chunk[: min(stored, len(chunk))])
                    stored -= len(chunk)
    return path


BAD_MODELS = {
    "bomb: 400M zero bytes in 1.7 MB": {"w": ("|u1", (400_000_000,), 400_000_000)},
    "declared 10^12 elements": {"w": ("<f8", (10**6, 10**6), 0)},
    "five arrays of 30 MB each": {f"w{k}": ("|u1", (30_000_000,), 0) for k in range(5)},
    "30 MB that fail their checksum": {"w": ("|u1", (30_000_000,), 30_000_000)},
    "object dtype": {"w": ("|O", (3,), 0)},
}


@pytest.mark.parametrize("case", BAD_MODELS)
def test_bad_models_are_refused_in_bounded_memory(tmp_path: Path, case: str) -> None:
    path = model_file(tmp_path / "m.npz", BAD_MODELS[case])
    outcome, peak = probe("model", path)
    assert outcome.startswith("REFUSED") and peak < LIMIT_MB, (outcome, peak)


@pytest.mark.parametrize(
    "extra",
    [
        {"vocabulary": "x" * (5 << 20)},  # meta.json over its cap
        {"vocabulary": [{}] * 300_000},  # many small objects: over the container cap
        {"system": ["heuristic"]},  # a list where a name belongs
        {"nested": json.loads("[" * 150 + "]" * 150)},
    ],
    ids=["5 MB meta", "300k objects", "system as a list", "nested"],
)
def test_bad_metadata_is_refused_in_bounded_memory(tmp_path: Path, extra: dict) -> None:
    path = model_file(tmp_path / "m.npz", {"w": ("<f8", (3,), 24)}, meta_extra=extra)
    outcome, peak = probe("model", path)
    assert outcome.startswith("REFUSED") and peak < LIMIT_MB, (outcome, peak)


def test_bad_map_files_are_refused_in_bounded_memory(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    big = tmp_path / "big.json"
    with open(big, "wb") as f:  # sparse: 2 GB declared, nothing read
        f.truncate(2 << 30)
    deep = tmp_path / "deep.json"
    deep.write_text('{"nodes": ' + "[" * 100_000 + "]" * 100_000 + ', "edges": []}')
    wide = tmp_path / "wide.json"
    wide.write_text('{"nodes": [' + ",".join(["{}"] * 400_000) + '], "edges": []}')
    huge_number = tmp_path / "num.json"
    huge_number.write_text('{"nodes": [{"id": "a", "x": ' + "9" * 400 + "}], " + '"edges": []}')
    for kind, path in [
        ("map", Path("/dev/zero")),
        ("map", fifo),
        ("map", big),
        ("map", deep),
        ("map", wide),
        ("map", huge_number),
        ("plan", Path("/dev/zero")),
        ("plan", big),
    ]:
        outcome, peak = probe(kind, path)
        assert outcome.startswith("REFUSED") and peak < LIMIT_MB, (path, outcome, peak)


def test_a_50_mb_jsonl_line_is_refused_in_bounded_memory(tmp_path: Path) -> None:
    src = tmp_path / "big.jsonl"
    with open(src, "w") as f:
        f.write('{"id": "a", "start": "J5@0", "text": "')
        for _ in range(50):
            f.write("go " * 349_525)
        f.write('"}\n')
    outcome, peak = probe("jsonl", src, str(tmp_path / "ws"))
    assert outcome.startswith("REFUSED") and "longer than" in outcome and peak < LIMIT_MB, (outcome, peak)
    assert not (tmp_path / "ws").exists()
