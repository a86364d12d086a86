"""Model files: one `.npz` (numpy arrays, compressed) plus a JSON metadata entry; never pickle.

Layout: `array.<name>` entries hold the model's arrays, `meta.json` (a uint8 array of UTF-8 JSON)
holds: format tag and version, system, wayframe version, token feature version, training data
(content hash, size, dataset), the model's own JSON metadata, and for every array its dtype, shape
and SHA-256. Loading checks all of it (with `allow_pickle=False`) and refuses a corrupt, truncated,
foreign or incompatible file with one line naming the file and the problem.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wayframe.model.features.tokens import FEATURE_VERSION
from wayframe.model.systems.registry import SYSTEMS, model_from_arrays
from wayframe.schema.errors import WayframeError

if TYPE_CHECKING:
    from wayframe.corpus.datasets.dataset import Example

FORMAT = "wayframe-model"
FORMAT_VERSION = 1
META_KEY = "meta.json"
ARRAY_PREFIX = "array."


def wayframe_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("wayframe")
    except PackageNotFoundError:
        return "0+unknown"


@dataclass(frozen=True)
class TrainingInfo:
    """What a model was trained on: a content hash of the examples, their number, the dataset named."""

    content_hash: str
    size: int
    dataset: str = ""
    dataset_hash: str = ""

    @classmethod
    def of(cls, examples: Sequence[Example], dataset: str = "", dataset_hash: str = "") -> TrainingInfo:
        return cls(examples_hash(examples), len(examples), dataset, dataset_hash)


def examples_hash(examples: Sequence[Example]) -> str:
    """SHA-256 of the training examples' content (words, start, map, gold segments), in order."""
    h = hashlib.sha256()
    for ex in examples:
        inst = ex.instruction
        record = [
            inst.id,
            [t.text for t in inst.tokens],
            str(inst.start),
            inst.map_id,
            [[s.start, s.end, str(s.frame)] for s in ex.segments],
        ]
        h.update(json.dumps(record, ensure_ascii=False, separators=(",", ":")).encode("utf-8"))
        h.update(b"\n")
    return h.hexdigest()


def _digest(a: np.ndarray) -> str:
    """SHA-256 of the array's bytes in C order (hashed in place when already C-contiguous: no copy)."""
    if a.flags.c_contiguous and a.size:
        return hashlib.sha256(a.reshape(-1).view(np.uint8).data).hexdigest()
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def model_bytes(model: Any, training: TrainingInfo | None = None) -> bytes:
    """The file content for `model` (what `save_model` writes)."""
    arrays, model_meta = model.to_arrays()
    arrays = {name: np.asarray(a) for name, a in arrays.items()}
    for name, a in arrays.items():
        if a.dtype == object:
            raise ValueError(f"array {name!r} has dtype object: model files never hold Python objects")
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "system": model.system,
        "wayframe_version": wayframe_version(),
        "feature_version": FEATURE_VERSION,
        "training": asdict(training) if training is not None else None,
        "model": model_meta,
        "arrays": {
            name: {"dtype": a.dtype.str, "shape": list(a.shape), "sha256": _digest(a)} for name, a in arrays.items()
        },
    }
    payload = {ARRAY_PREFIX + name: a for name, a in arrays.items()}
    payload[META_KEY] = np.frombuffer(json.dumps(meta, ensure_ascii=False).encode("utf-8"), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez_compressed(buf, **payload)
    return buf.getvalue()


def save_model(
    model: Any, path: str | os.PathLike[str], training: TrainingInfo | None = None, *, force: bool = True
) -> Path:
    """Write `model` to `path` atomically (temp file in the same folder, fsync, then a rename).
    Through `corpus.destinations`: never over a workspace's or version's file, and with `force`
    False never over any existing file."""
    from wayframe.corpus.destinations import check_output, exclusive_write_bytes

    p = Path(path)
    if p.is_dir():
        raise WayframeError(f"{p}: is a folder; give a file name for the model, e.g. {p / 'model.npz'}")
    check_output(p, force=force, what="model file")
    exclusive_write_bytes(p, model_bytes(model, training), force=force, what="model file")
    return p


@dataclass(frozen=True)
class LoadedModel:
    """A model with the metadata of its file."""

    model: Any
    meta: Mapping[str, Any]

    @property
    def training(self) -> TrainingInfo | None:
        t = self.meta.get("training")
        return TrainingInfo(**t) if t else None


def load_model(path: str | os.PathLike[str]) -> Any:
    """The model saved at `path` (see `read_model` for the checks)."""
    return read_model(path).model


def read_model(path: str | os.PathLike[str]) -> LoadedModel:
    """Load and validate a model file; WayframeError naming the file and the problem otherwise.

    Bounded before anything is decompressed (`corpus.limits`): the file is a regular file within
    its cap, `meta.json` within its cap, and every array's `.npy` header (read from the zip member's
    stream) gives a dtype, shape and size that match the metadata and stay under the caps; only
    then is an array's data read, exactly that many bytes."""
    from wayframe.corpus.limits import check_input_file

    p = Path(path)
    if not p.exists():
        raise WayframeError(f"{p}: no such model file")
    if p.is_dir():
        raise WayframeError(f"{p}: is a folder, not a model file")
    where = str(p)
    check_input_file(p, "", "WAYFRAME_MAX_MODEL_BYTES")
    _check_archive(p, where)
    try:
        with zipfile.ZipFile(p) as archive:
            members = {info.filename: info for info in archive.infolist()}
            names = {n[: -len(".npy")] if n.endswith(".npy") else n for n in members}
            if META_KEY not in names:
                raise WayframeError(f"{where}: not a Wayframe model file (no {META_KEY} entry)")
            if len(names) != len(members) or any(not n.endswith(".npy") for n in members):
                raise WayframeError(f"{where}: corrupt model file (entries other than .npy arrays)")
            meta = _parse_meta(_read_meta(archive, members[META_KEY + ".npy"], where), where)
            arrays = _read_arrays(archive, members, names, meta, where)
    except WayframeError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError, OSError, KeyError, ValueError) as err:
        raise WayframeError(
            f"{where}: not a readable Wayframe model file (corrupt or truncated: "
            f"{type(err).__name__}: {_one_line(err)})"
        ) from None
    system = meta["system"]
    try:
        model = model_from_arrays(system, arrays, meta["model"])
    except WayframeError:
        raise
    except (ValueError, KeyError, TypeError, IndexError, OverflowError, MemoryError) as err:
        raise WayframeError(f"{where}: the data do not make a {system} model ({_one_line(err)})") from None
    return LoadedModel(model, meta)


def _check_archive(p: Path, where: str) -> None:
    """Refuse an empty file or one that is not a zip (.npz) archive before reading it as one."""
    try:
        with p.open("rb") as handle:
            head = handle.read(4)
    except OSError as err:
        raise WayframeError(f"{where}: cannot read the model file ({_one_line(err)})") from None
    if not head:
        raise WayframeError(f"{where}: empty file, not a Wayframe model file")
    if head != b"PK\x03\x04":
        raise WayframeError(f"{where}: not a Wayframe model file (not an .npz archive)")


def _npy_header(stream: Any, name: str, where: str) -> tuple[tuple[int, ...], bool, np.dtype]:
    """(shape, fortran order, dtype) from the header of a `.npy` stream, read without its data."""
    from numpy.lib import format as npy

    try:
        version = npy.read_magic(stream)
        if version == (1, 0):
            shape, fortran, dtype = npy.read_array_header_1_0(stream)
        elif version == (2, 0):
            shape, fortran, dtype = npy.read_array_header_2_0(stream)
        else:
            raise ValueError(f"npy format version {version}")
    except (ValueError, SyntaxError, TypeError, OverflowError) as err:
        raise WayframeError(f"{where}: corrupt model file (array {name!r}: {_one_line(err)})") from None
    if dtype.hasobject:
        raise WayframeError(
            f"{where}: holds pickled (object) data, which a Wayframe model file never does; it is not loaded"
        )
    return tuple(int(n) for n in shape), bool(fortran), dtype


def _read_meta(archive: zipfile.ZipFile, info: zipfile.ZipInfo, where: str) -> bytes:
    from wayframe.corpus.limits import cap, human

    most = cap("WAYFRAME_MAX_MODEL_META_BYTES")
    if info.file_size > most + 4096:
        raise WayframeError(
            f"{where}: {META_KEY} is {human(info.file_size)}, more than the {human(most)} allowed "
            "(set WAYFRAME_MAX_MODEL_META_BYTES to raise it)"
        )
    with archive.open(info) as stream:
        shape, _, dtype = _npy_header(stream, META_KEY, where)
        if dtype != np.uint8 or len(shape) != 1:
            raise WayframeError(f"{where}: not a Wayframe model file ({META_KEY} is not UTF-8 bytes)")
        if shape[0] > most:
            raise WayframeError(f"{where}: {META_KEY} declares {human(shape[0])}, more than the {human(most)} allowed")
        data = stream.read(shape[0])
    if len(data) != shape[0]:
        raise WayframeError(f"{where}: corrupt model file ({META_KEY} is truncated)")
    return data


def _parse_meta(raw: bytes, where: str) -> dict[str, Any]:
    from wayframe.corpus.limits import loads

    try:
        meta = loads(raw, f"{where}: {META_KEY}")
    except WayframeError as err:
        raise WayframeError(f"corrupt metadata: {err}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise WayframeError(f"{where}: not a Wayframe model file (format is not {FORMAT!r})")
    version = meta.get("format_version")
    if not isinstance(version, int) or version < 1:
        raise WayframeError(f"{where}: format_version {version!r} is not a positive integer")
    if version > FORMAT_VERSION:
        raise WayframeError(
            f"{where}: written by a newer Wayframe (format {version}; this one reads "
            f"up to {FORMAT_VERSION}); upgrade wayframe or retrain the model"
        )
    system = meta.get("system")
    if not isinstance(system, str) or system not in SYSTEMS:
        raise WayframeError(f"{where}: unknown system {system!r} (known: {', '.join(SYSTEMS)})")
    if meta.get("feature_version") != FEATURE_VERSION:
        raise WayframeError(
            f"{where}: token features version {meta.get('feature_version')!r}, this wayframe "
            f"computes version {FEATURE_VERSION}; retrain the model"
        )
    if not isinstance(meta.get("wayframe_version"), str):
        raise WayframeError(f"{where}: metadata has no wayframe_version")
    training = meta.get("training")
    if training is not None:
        if (
            not isinstance(training, dict)
            or not isinstance(training.get("content_hash"), str)
            or not isinstance(training.get("size"), int)
            or set(training) - {"content_hash", "size", "dataset", "dataset_hash"}
        ):
            raise WayframeError(f"{where}: training metadata must hold content_hash (text) and size (integer)")
    if not isinstance(meta.get("model"), dict) or not isinstance(meta.get("arrays"), dict):
        raise WayframeError(f"{where}: metadata lacks the model description or the array list")
    return meta


def _read_arrays(
    archive: zipfile.ZipFile,
    members: Mapping[str, zipfile.ZipInfo],
    names: set[str],
    meta: Mapping[str, Any],
    where: str,
) -> dict[str, np.ndarray]:
    from wayframe.corpus.limits import cap, human

    listed = meta["arrays"]
    present = {n[len(ARRAY_PREFIX) :] for n in names if n.startswith(ARRAY_PREFIX)}
    extra = names - {META_KEY} - {ARRAY_PREFIX + n for n in present}
    if present != set(listed) or extra:
        odd = sorted((present ^ set(listed)) | extra)
        raise WayframeError(f"{where}: corrupt model file (arrays {', '.join(odd)} missing or unexpected)")
    most_elements, most_bytes = cap("WAYFRAME_MAX_MODEL_ELEMENTS"), cap("WAYFRAME_MAX_MODEL_BYTES")
    total = 0
    headers = {}
    for name, info in listed.items():  # every header first: nothing decompressed for a file refused
        if not isinstance(info, dict) or not isinstance(info.get("shape"), list):
            raise WayframeError(f"{where}: corrupt model file (array {name!r}: metadata {info!r})")
        with archive.open(members[ARRAY_PREFIX + name + ".npy"]) as stream:
            shape, fortran, dtype = _npy_header(stream, name, where)
        if dtype.str != info.get("dtype") or list(shape) != info.get("shape"):
            raise WayframeError(
                f"{where}: corrupt model file (array {name!r} is {dtype.str} {list(shape)}, the metadata say {info})"
            )
        elements = 1
        for n in shape:
            elements *= n
        if elements > most_elements:
            raise WayframeError(
                f"{where}: array {name!r} has {elements:,} elements, more than the {most_elements:,} allowed "
                "(set WAYFRAME_MAX_MODEL_ELEMENTS to raise it)"
            )
        total += elements * dtype.itemsize
        if total > most_bytes:
            raise WayframeError(
                f"{where}: arrays of more than {human(most_bytes)} (set WAYFRAME_MAX_MODEL_BYTES to raise it)"
            )
        headers[name] = (shape, fortran, dtype, elements)
    arrays = {}
    for name, (shape, fortran, dtype, elements) in headers.items():
        with archive.open(members[ARRAY_PREFIX + name + ".npy"]) as stream:
            _npy_header(stream, name, where)
            data = stream.read(elements * dtype.itemsize)
        if len(data) != elements * dtype.itemsize:
            raise WayframeError(f"{where}: corrupt model file (array {name!r} is truncated)")
        a = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
        if _digest(a) != listed[name].get("sha256"):
            raise WayframeError(f"{where}: corrupt model file (array {name!r} fails its checksum)")
        if a.dtype.kind in "fc" and not np.isfinite(a).all():
            raise WayframeError(f"{where}: array {name!r} holds NaN or infinite values; a model's weights are finite")
        arrays[name] = a
    return arrays


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or type(err).__name__
