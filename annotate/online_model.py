"""The workspace's own suggestion model: what the annotators taught it lasts across sessions.

`WORKSPACE/model/online.npz` is a model file in the project's safe format (`model.io.modelfile`:
numpy arrays and JSON, never pickle); `online.json` beside it says what it has learned from (the
model it started from, accepted annotations learned online, gold it was last retrained on). Both
are written together atomically, off the UI thread, every `AnnotateApp.KEEP_EVERY` accepted
annotations, after a retrain and on quit;
opening the workspace again loads them, so the suggestions start where the last session stopped.
Several annotators at once share one file: the last write wins. No Textual here.
"""

from __future__ import annotations

import json
import threading
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wayframe.schema.errors import WayframeError

MODEL_FILE = Path("model") / "online.npz"
INFO_FILE = Path("model") / "online.json"


@dataclass(frozen=True, slots=True)
class Learned:
    """What the workspace model has learned from: `accepted` annotations learned online since
    `base` (the model it started from, or the last retrain on `retrained_on` gold annotations)."""

    base: str
    accepted: int = 0
    retrained_on: int | None = None

    def describe(self) -> str:
        """`learned from 37 accepted · retrained on 120 gold`."""
        text = f"learned from {self.accepted} accepted"
        if self.retrained_on is not None:
            text += f" · retrained on {self.retrained_on} gold"
        return text


class _Frozen:
    """A copy of a model's arrays taken under the suggester's lock, so the file is written (and
    compressed) while the live model goes on learning."""

    def __init__(self, model: Any) -> None:
        arrays, meta = model.to_arrays()
        self._arrays = {k: np.array(v, copy=True) for k, v in arrays.items()}
        self._meta = json.loads(json.dumps(meta))
        self.system = model.system

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return self._arrays, self._meta


def can_keep(model: Any) -> bool:
    """Whether `model` can be written as a model file (a registered system with `to_arrays`)."""
    return callable(getattr(model, "to_arrays", None)) and isinstance(getattr(model, "system", None), str)


class OnlineModelStore:
    """Reads and writes one workspace's model; `save` is safe to call from several threads."""

    def __init__(self, workspace_folder: str | Path) -> None:
        self.folder = Path(workspace_folder)
        self.path = self.folder / MODEL_FILE
        self.info_path = self.folder / INFO_FILE
        self._lock = threading.Lock()

    def exists(self) -> bool:
        return self.path.is_file()

    def load(self) -> tuple[Any, Learned]:
        """The saved model and what it learned from (WayframeError for a bad file)."""
        from wayframe.model.io.modelfile import load_model

        model = load_model(self.path)
        learned = Learned(base=getattr(model, "system", "?"))
        if self.info_path.is_file():
            try:
                raw = json.loads(self.info_path.read_text(encoding="utf-8"))
                learned = Learned(str(raw["base"]), int(raw["accepted"]), raw.get("retrained_on"))
            except (ValueError, KeyError, TypeError) as err:
                raise WayframeError(f"{self.info_path}: not readable ({err})") from None
        return model, learned

    def freeze(self, model: Any) -> _Frozen:
        """Copy `model`'s arrays (call under the lock that guards its learning)."""
        return _Frozen(model)

    def save(self, frozen: _Frozen, learned: Learned) -> Path:
        """Write the model and what it learned from, both or neither (atomically)."""
        from wayframe.corpus.store import atomic_write_files
        from wayframe.model.io.modelfile import model_bytes

        data = model_bytes(frozen)
        info = json.dumps(asdict(learned), indent=1).encode("utf-8")
        with self._lock:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_files({self.path: data, self.info_path: info})
        return self.path


def workspace_gold(ws: Any) -> tuple[Any, ...]:
    """The workspace's gold as training examples: the dataset's gold annotations, with this
    annotator's own done annotations in their place (theirs are newer), in id order."""
    from wayframe.corpus.datasets.records import Example

    out = []
    for inst in sorted(ws.instructions, key=lambda i: i.id):
        rec = ws.record(inst.id)
        if rec is not None and rec.status == "done" and rec.segments:
            out.append(Example(inst, tuple(rec.segments)))
            continue
        gold = ws.dataset.gold(inst.id)
        if gold is not None and gold.segments:
            out.append(Example(inst, tuple(gold.segments)))
    return tuple(out)


def retrain(model: Any, ws: Any, progress: Any = None) -> tuple[Any, int]:
    """A fresh model of `model`'s system trained on the workspace's gold; (model, examples used)."""
    from wayframe.model.systems.registry import train_system

    examples = workspace_gold(ws)
    if not examples:
        raise WayframeError("retrain: the workspace has no gold annotations yet")
    system = getattr(model, "system", None)
    if not isinstance(system, str):
        raise WayframeError(f"retrain: the suggestion model ({type(model).__name__}) is not a trainable system")
    return train_system(system, examples, ws.dataset.maps, progress=progress), len(examples)
