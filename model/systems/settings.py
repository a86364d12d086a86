"""Training settings of the systems: one name, one meaning, one default.

- `epochs`: passes of the averaged perceptron over the training data (perceptron*, semimarkov, fs*);
- `c1`, `c2`: CRFsuite's L1 and L2 coefficients, `max_iterations`: its L-BFGS iterations (crf*).

The heuristic takes none. The defaults are the ones every figure and the shipped model were made with.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from numbers import Integral, Real
from types import MappingProxyType
from typing import Any

DEFAULT_EPOCHS = 30
"""Chosen by mixed cross-validation on the bundled corpus (`bench/bench_epochs.py`): fs-backend gains
up to 30 epochs and then levels off; every perceptron-trained system gains from 10 to 30."""
LEGACY_EPOCHS = 10
"""The epochs of a model file that does not record them: the default when files began to."""
DEFAULT_C1 = 0.0
"""L1 coefficient: none (CRFsuite's default)."""
DEFAULT_C2 = 1.0
"""L2 coefficient (CRFsuite's default)."""
DEFAULT_MAX_ITERATIONS = 100

PERCEPTRON_SETTINGS: Mapping[str, int | float] = MappingProxyType({"epochs": DEFAULT_EPOCHS})
CRF_SETTINGS: Mapping[str, int | float] = MappingProxyType(
    {"c1": DEFAULT_C1, "c2": DEFAULT_C2, "max_iterations": DEFAULT_MAX_ITERATIONS}
)
NO_SETTINGS: Mapping[str, int | float] = MappingProxyType({})

_COUNTS = frozenset({"epochs", "max_iterations"})
_COEFFICIENTS = frozenset({"c1", "c2"})


def setting_problem(key: str, value: Any) -> str:
    """Why `value` is not a valid `key` setting ("" when it is)."""
    if key in _COUNTS:
        if isinstance(value, bool) or not isinstance(value, Integral):
            return "must be a whole number"
        return "" if int(value) >= 1 else "must be at least 1"
    if key in _COEFFICIENTS:
        if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(float(value)):
            return "must be a number"
        return "" if float(value) >= 0 else "must not be negative"
    return "is not a training setting"


def normalized(key: str, value: Any) -> int | float:
    """A checked setting as the plain Python number the systems and model files keep."""
    return int(value) if key in _COUNTS else float(value)
