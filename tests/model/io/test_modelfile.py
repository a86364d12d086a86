"""Model files: every system reloads to identical predictions; bad files are refused clearly."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from tests.helpers.toydata import START, toy_examples, toy_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.io.modelfile import META_KEY, TrainingInfo, load_model, read_model, save_model
from wayframe.model.systems.registry import SYSTEMS, train_system
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment

MAPS = {"toy": toy_map()}


@pytest.fixture(scope="module")
def train_set():
    return toy_examples(60, seed=0)


@pytest.fixture(scope="module")
def perceptron_file(tmp_path_factory, train_set):
    model = train_system("perceptron", train_set, MAPS, epochs=3)
    path = tmp_path_factory.mktemp("m") / "p.npz"
    save_model(model, path, TrainingInfo.of(train_set, "toy"))
    return path


@pytest.mark.parametrize("system", list(SYSTEMS))
def test_saved_model_reloads_to_identical_predictions(system: str, tmp_path, train_set) -> None:
    short = {k: 3 for k in ("epochs", "max_iterations") if k in SYSTEMS[system].settings}  # quick training
    model = train_system(system, train_set, MAPS, **short)
    path = save_model(model, tmp_path / f"{system}.npz", TrainingInfo.of(train_set, "toy", "abc"))
    loaded = read_model(path)
    again = loaded.model
    assert again.system == system == loaded.meta["system"]
    assert loaded.training == TrainingInfo.of(train_set, "toy", "abc")
    assert loaded.training.size == 60
    sim = Simulator(toy_map())
    for ex in toy_examples(15, seed=7):
        assert again.predict(ex.words, START, sim, k=5) == model.predict(ex.words, START, sim, k=5)


@pytest.mark.parametrize("system", [s for s, spec in SYSTEMS.items() if spec.online])
def test_online_learning_continues_after_reload(system: str, tmp_path, train_set) -> None:
    model = train_system(system, train_set, MAPS, epochs=2)
    again = load_model(save_model(model, tmp_path / "m.npz"))
    sim = Simulator(toy_map())
    tokens = "enter the third office on the left".split()
    gold = (Segment(0, 7, Frame.parse("EDL3")),)
    for m in (model, again):
        for _ in range(3):
            m.learn(tokens, START, sim, gold)
    assert again.state.c == model.state.c
    np.testing.assert_array_equal(again.state.averaged(), model.state.averaged())


def _rewrite(src, dst, change) -> None:
    """Copy the npz at src to dst with `change(entries: dict[name, array])` applied."""
    with np.load(src, allow_pickle=False) as npz:
        entries = {n: npz[n] for n in npz.files}
    change(entries)
    buf = io.BytesIO()
    np.savez(buf, **entries)
    dst.write_bytes(buf.getvalue())


def _meta_change(fn):
    def change(entries):
        meta = json.loads(entries[META_KEY].tobytes())
        fn(meta)
        entries[META_KEY] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)

    return change


def _expect_refused(path, *words: str) -> None:
    with pytest.raises(WayframeError) as err:
        load_model(path)
    message = str(err.value)
    assert str(path) in message and "\n" not in message
    for w in words:
        assert w in message, message


def test_refuses_missing_truncated_and_non_model_files(tmp_path, perceptron_file) -> None:
    _expect_refused(tmp_path / "nope.npz", "no such model file")
    data = perceptron_file.read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    _expect_refused(tmp_path / "cut.npz", "corrupt or truncated")
    (tmp_path / "text.npz").write_text("hello")
    _expect_refused(tmp_path / "text.npz", "not a Wayframe model file (not an .npz archive)")
    buf = io.BytesIO()
    np.savez(buf, weights=np.zeros(3))
    (tmp_path / "foreign.npz").write_bytes(buf.getvalue())
    _expect_refused(tmp_path / "foreign.npz", "not a Wayframe model file")
    with zipfile.ZipFile(tmp_path / "zip.npz", "w") as z:
        z.writestr("readme.txt", "hi")
    _expect_refused(tmp_path / "zip.npz", "not a Wayframe model file")


def test_refuses_a_flipped_byte(tmp_path, perceptron_file) -> None:
    """A byte flipped inside an array's stored data (not in a zip header's unused extra field,
    which changes nothing that is read)."""
    data = bytearray(perceptron_file.read_bytes())
    with zipfile.ZipFile(perceptron_file) as z:
        info = max(z.infolist(), key=lambda i: i.compress_size)
    name_len, extra_len = (
        int.from_bytes(data[info.header_offset + 26 : info.header_offset + 28], "little"),
        int.from_bytes(data[info.header_offset + 28 : info.header_offset + 30], "little"),
    )
    data[info.header_offset + 30 + name_len + extra_len + info.compress_size // 2] ^= 0xFF
    (tmp_path / "flip.npz").write_bytes(bytes(data))
    _expect_refused(tmp_path / "flip.npz")


@pytest.mark.parametrize(
    "change, words",
    [
        (_meta_change(lambda m: m.update(format="other")), ["not a Wayframe model file"]),
        (_meta_change(lambda m: m.update(format_version=99)), ["newer Wayframe"]),
        (_meta_change(lambda m: m.update(system="svm")), ["unknown system 'svm'"]),
        (_meta_change(lambda m: m.update(system="crf")), ["do not make a crf model"]),
        (_meta_change(lambda m: m.update(feature_version=0)), ["retrain"]),
        (_meta_change(lambda m: m.update(training={"size": "many"})), ["training metadata"]),
        (_meta_change(lambda m: m.pop("wayframe_version")), ["wayframe_version"]),
        (_meta_change(lambda m: m["model"].update(vocabulary=m["model"]["vocabulary"][:-1])), ["perceptron"]),
        (lambda e: e.update({"array.w": e["array.w"] + 1.0}), ["checksum"]),
        (lambda e: e.pop("array.u"), ["missing or unexpected"]),
        (lambda e: e.update({"array.w": e["array.w"][:-1]}), ["array 'w'"]),
        (lambda e: e.update({"sneaky": np.zeros(1)}), ["unexpected"]),
        (lambda e: e.update({META_KEY: np.frombuffer(b"{not json", dtype=np.uint8)}), ["corrupt metadata"]),
    ],
)
def test_refuses_inconsistent_content(tmp_path, perceptron_file, change, words) -> None:
    bad = tmp_path / "bad.npz"
    _rewrite(perceptron_file, bad, change)
    _expect_refused(bad, *words)


def test_save_is_atomic_and_checks_the_target(tmp_path, train_set) -> None:
    model = train_system("heuristic", [], {})
    with pytest.raises(WayframeError):
        save_model(model, tmp_path / "missing" / "m.npz")
    with pytest.raises(WayframeError):
        save_model(model, tmp_path)
    target = save_model(model, tmp_path / "h.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["h.npz"]
    assert load_model(target).system == "heuristic"
