"""Generated malformed inputs for every reader: a valid file of each kind (JSONL, CoNLL, raw CSV,
map JSON, floor plan, OSM GeoJSON, model file, Parquet table, version manifest, journal) is mutated
at seeded random (truncated, bytes flipped or inserted, control characters, lone surrogates, deep
nesting, huge or non-finite numbers, values of the wrong type) and read. Every outcome is a result
or a one-line WayframeError; nothing else escapes, and the inputs and the workspace are unchanged."""

from __future__ import annotations

import json
import random
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.faults.cases import record, snapshot
from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.schema.errors import WayframeError

CASES_PER_READER = 32
INSERTS = [
    b"\x00",
    b"\xff\xfe",
    b"\xed\xa0\x80",  # a lone surrogate in UTF-8 form
    b'"\\ud800"',
    b"\x1b[2J",
    b"[" * 300,
    b"{" * 300,
    b"1" + b"0" * 400,
    b"1e400",
    b"NaN",
    b"-Infinity",
    b"\n\n",
    b"\t",
    b'"',
    b",",
    b"null",
    b"[]",
    b"{}",
    b"-1",
    b"99999999999999999999",
    b"\r",
    b"\xc3",
    b"# id = \n",
    b"@",
    b"../../etc/passwd",
]


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One to three random edits of `data`."""
    out = bytearray(data)
    for _ in range(rng.randint(1, 3)):
        op = rng.randrange(5)
        at = rng.randrange(len(out) + 1)
        if op == 0:
            del out[at:]  # truncated
        elif op == 1 and out:
            out[min(at, len(out) - 1)] ^= 1 << rng.randrange(8)  # a flipped bit
        elif op == 2:
            out[at:at] = rng.choice(INSERTS)
        elif op == 3:
            del out[at : at + rng.randint(1, 40)]
        else:
            out[at:at] = out[max(0, at - 60) : at]  # a duplicated stretch
    return bytes(out)


def json_mutations(doc: object, rng: random.Random) -> object:
    """A value of the JSON document replaced by one of the wrong type or range."""
    wrong = [None, [], {}, "", "x" * 1000, -1, 10**30, 1.5, True, ["a"], {"a": 1}, "\ud800", "J5@nan"]

    def walk(value: object) -> object:
        if isinstance(value, dict) and value:
            key = rng.choice(sorted(value))
            if rng.random() < 0.15:
                return {k: v for k, v in value.items() if k != key}  # a field missing
            return {**value, key: walk(value[key]) if rng.random() < 0.6 else rng.choice(wrong)}
        if isinstance(value, list) and value:
            k = rng.randrange(len(value))
            return [*value[:k], walk(value[k]) if rng.random() < 0.6 else rng.choice(wrong), *value[k + 1 :]]
        return rng.choice(wrong)

    return walk(doc)


@pytest.fixture(scope="module")
def samples(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One valid file of each kind, written by Wayframe itself."""
    from wayframe.api import open_dataset, train
    from wayframe.cli import main
    from wayframe.corpus.annotation.release import export_version
    from wayframe.corpus.annotation.workspace import Workspace
    from wayframe.model.io.modelfile import save_model

    base = tmp_path_factory.mktemp("samples")
    ws = write_dataset(base / "ws", make_dataset(6, ("alice", "bob")))
    for fmt, suffix in (("jsonl", ".jsonl"), ("conll", ".conll"), ("raw", ".csv")):
        assert main(["dataset", "convert", str(ws), "--to", fmt, "--out", str(base / f"sample{suffix}")]) == 0
    shutil.copy(ws / "maps" / "default.json", base / "map.json")
    assert main(["map", "export", str(base / "map.json"), "--out", str(base / "map.plan")]) == 0
    (base / "osm.geojson").write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {"indoor": "corridor", "level": "0"},
                        "geometry": {"type": "LineString", "coordinates": [[0, 0], [0.0002, 0], [0.0002, 0.0002]]},
                    },
                    {
                        "type": "Feature",
                        "properties": {"indoor": "room", "ref": "101", "level": "0"},
                        "geometry": {"type": "Point", "coordinates": [0.0001, 0.00005]},
                    },
                ],
            }
        )
    )
    model = train("heuristic", open_dataset(ws))
    save_model(model.segmenter, base / "model.npz", model.training)
    version = export_version(ws, name="d", root=base / "exports").path
    w = Workspace.open(ws, "alice")
    iid = w.instructions[0].id
    w.open_instruction(iid, 0)
    w.save_annotation(iid, (), status="skipped")
    w.close(compact_now=False)
    return {
        "base": base,
        "ws": ws,
        "jsonl": base / "sample.jsonl",
        "conll": base / "sample.conll",
        "raw": base / "sample.csv",
        "map": base / "map.json",
        "plan": base / "map.plan",
        "osm": base / "osm.geojson",
        "model": base / "model.npz",
        "table": ws / "instructions.parquet",
        "manifest": version / "manifest.json",
        "journal": ws / "journals" / "alice.jsonl",
    }


def _import(fmt: str) -> Callable[[Path, Path], object]:
    def read(path: Path, tmp: Path) -> object:
        from wayframe.corpus.datasets.validate import validate_path
        from wayframe.corpus.formats.importing import import_file

        ws = tmp / "imported"
        try:
            import_file(path, ws, fmt=fmt, skip_bad=True, rejects=tmp / "rejects")
        finally:
            assert not ws.exists() or validate_path(ws) == []  # what was accepted validates
        return None

    return read


def _map(path: Path, tmp: Path) -> object:
    from wayframe.corpus.world.floor import load_map

    return load_map(path)


def _plan(path: Path, tmp: Path) -> object:
    from wayframe.corpus.world.plan import read_plan

    return read_plan(path)


def _osm(path: Path, tmp: Path) -> object:
    from wayframe.corpus.world.osm import read_osm

    return read_osm(path)


def _model(path: Path, tmp: Path) -> object:
    from wayframe.api import load_model

    return load_model(path).predict("go to the second door on the left", "J5@0")


def _table(path: Path, tmp: Path) -> object:
    from wayframe.corpus.datasets.validate import validate_path

    return validate_path(path)


def _journal(path: Path, tmp: Path) -> object:
    from wayframe.corpus.annotation.workspace import read_journal, view_of

    return view_of(read_journal(path))


READERS: dict[str, tuple[str, Callable[[Path, Path], object], bool]] = {
    # kind: (sample, reader, JSON-shaped: also mutate values by type)
    "jsonl": ("jsonl", _import("jsonl"), False),
    "conll": ("conll", _import("conll"), False),
    "raw-csv": ("raw", _import("raw"), False),
    "map-json": ("map", _map, True),
    "plan": ("plan", _plan, False),
    "osm": ("osm", _osm, True),
    "model": ("model", _model, False),
    "parquet": ("table", _table, False),
    "journal": ("journal", _journal, False),
}


@pytest.mark.parametrize("kind", READERS)
def test_malformed_inputs_are_one_line(samples: dict[str, Path], tmp_path: Path, kind: str) -> None:
    sample_key, read, json_shaped = READERS[kind]
    data = samples[sample_key].read_bytes()
    ws_before = snapshot(samples["ws"])
    rng = random.Random(f"faults-{kind}")
    escaped = []
    for k in range(CASES_PER_READER):
        case = tmp_path / f"case{k}"
        case.mkdir()
        path = case / samples[sample_key].name
        if json_shaped and k % 2:
            path.write_text(json.dumps(json_mutations(json.loads(data), rng)), encoding="utf-8", errors="surrogatepass")
        else:
            path.write_bytes(mutate(data, rng))
        result = "accepted"
        try:
            read(path, case)
        except WayframeError as err:
            result = "clean"
            assert "\n" not in str(err).strip() or hasattr(err, "problems"), str(err)
        except Exception as err:  # noqa: BLE001 - what the suite exists to find
            result = "traceback"
            escaped.append((k, f"{type(err).__name__}: {err}"[:300]))
        record("generated", f"{kind} #{k}", result)
    assert not escaped, escaped
    assert snapshot(samples["ws"]) == ws_before


def test_malformed_manifests_never_verify(samples: dict[str, Path], tmp_path: Path) -> None:
    from wayframe.corpus.datasets.versions import verify_version

    manifest = samples["manifest"]
    root = manifest.parents[2]
    original = manifest.read_bytes()
    rng = random.Random("faults-manifest")
    escaped = []
    manifest.chmod(0o644)
    try:
        for k in range(CASES_PER_READER):
            changed = (
                mutate(original, rng)
                if k % 2
                else json.dumps(json_mutations(json.loads(original), rng), ensure_ascii=False).encode(
                    "utf-8", "surrogatepass"
                )
            )
            if changed == original:
                continue
            manifest.write_bytes(changed)
            result = "clean"
            try:
                ok = verify_version("d@v1", root).ok
                if ok and json.loads(changed) != json.loads(original):
                    result = "verified a changed version"
                    escaped.append((k, result))
            except WayframeError:
                pass
            except Exception as err:  # noqa: BLE001
                result = "traceback"
                escaped.append((k, f"{type(err).__name__}: {err}"[:300]))
            record("generated", f"manifest #{k}", result)
    finally:
        manifest.write_bytes(original)
    assert not escaped, escaped
