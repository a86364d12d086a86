"""The estimators follow scikit-learn's conventions, and their settings reach the training code."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone

import wayframe as w
from tests.api.helpers import subset
from wayframe.schema.errors import WayframeError

DEFAULTS = {
    w.Heuristic: {},
    w.CRF: {"c1": 0.0, "c2": 1.0, "max_iterations": 100, "backend": False},
    w.Perceptron: {"epochs": 30, "backend": False, "seed": 0},
    w.SemiMarkov: {"epochs": 30, "seed": 0},
    w.FrameSegment: {"epochs": 30, "backend": False, "seed": 0},
}


@pytest.mark.parametrize("cls", list(DEFAULTS))
def test_defaults_are_the_shipped_settings_and_params_round_trip(cls) -> None:
    from wayframe.model.systems.registry import system_spec

    est = cls()
    assert est.get_params() == DEFAULTS[cls]
    settings = {k: v for k, v in DEFAULTS[cls].items() if k not in ("backend", "seed")}
    assert settings == dict(system_spec(est.system).settings)  # the registry's defaults, one source
    again = cls(**est.get_params())
    assert again.get_params() == est.get_params()
    copy = clone(est)  # scikit-learn's own check of the conventions
    assert copy is not est and copy.get_params() == est.get_params()


def test_set_params_returns_self_and_refuses_unknown_names() -> None:
    est = w.CRF()
    assert est.set_params(c1=0.25, backend=True) is est
    assert est.get_params()["c1"] == 0.25 and est.system == "crf-backend"
    assert repr(est) == "CRF(c1=0.25, backend=True)"
    with pytest.raises(WayframeError, match="no setting 'epochs'"):
        est.set_params(epochs=3)


def test_estimator_of_a_registry_name() -> None:
    est = w.estimator("fs-backend", epochs=4)
    assert isinstance(est, w.FrameSegment) and est.get_params() == {"epochs": 4, "backend": True, "seed": 0}
    assert w.estimator("semimarkov").system == "semimarkov"
    with pytest.raises(WayframeError, match="unknown"):
        w.estimator("svm")


def test_fit_returns_self_and_predicts_like_the_model() -> None:
    est = w.Perceptron(epochs=2, seed=3)
    with pytest.raises(WayframeError, match="not fitted"):
        est.predict("take the second door on the left", "J6@0")
    assert est.fit(subset(60)) is est
    assert est.model_.system == "perceptron" and est.model_.params == {"epochs": 2}
    text = "take the second door on the left"
    assert est.predict(text, "J6@0", k=2) == est.model_.predict(text, "J6@0", k=2)
    assert est.follow(text, "J6@0").prediction == est.model_.follow(text, "J6@0").prediction
    same = w.train("perceptron", subset(60), epochs=2, seed=3)
    assert est.predict(text, "J6@0", k=2) == same.predict(text, "J6@0", k=2)


def test_bad_settings_are_refused_at_fit() -> None:
    est = w.CRF(max_iterations=0)  # stored as given, like scikit-learn
    with pytest.raises(WayframeError, match="max_iterations 0: must be at least 1"):
        est.fit(subset(20))


def _state(est: w.Estimator) -> np.ndarray:
    return est.model_.segmenter.scorer.state  # type: ignore[attr-defined,no-any-return]


def test_crf_settings_reach_crfsuite() -> None:
    data = subset(150)
    plain = _state(w.CRF(max_iterations=40).fit(data))
    l1 = _state(w.CRF(c1=1.0, max_iterations=40).fit(data))
    assert np.count_nonzero(l1) < 0.5 * np.count_nonzero(plain)  # L1 zeroes weights out
    strong_l2 = _state(w.CRF(c2=20.0, max_iterations=40).fit(data))
    assert np.linalg.norm(strong_l2) < np.linalg.norm(plain)  # L2 shrinks them
    short = _state(w.CRF(max_iterations=2).fit(data))
    assert not np.allclose(short, plain)


def test_epochs_reach_the_perceptron() -> None:
    seen: list[int] = []
    w.FrameSegment(epochs=3).fit(subset(30), progress=lambda epoch, mistakes: seen.append(epoch))
    assert len(seen) == 3
