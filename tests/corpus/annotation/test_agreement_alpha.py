"""Krippendorff's alpha in `dataset agreement`: per token and per frame slot, checked against the
package fed the reliability matrix directly and against the formula by hand; imported gold named."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import krippendorff
import numpy as np
import pytest

from tests.corpus.annotation.test_agreement import ANNOTATIONS, INSTRUCTIONS, ann, inst, report
from wayframe.corpus.annotation.agreement import agreement, imported_annotators, nominal_alpha
from wayframe.corpus.datasets.dataset import annotations_to_table, instructions_to_table
from wayframe.schema.segments import TAGS, segments_to_bio


def test_token_alpha_equals_the_package_on_the_reliability_matrix() -> None:
    r = report()
    (p,) = r.pairs
    rows = []
    for who in ("al", "bo"):
        tags = []
        for a in ANNOTATIONS[:4]:
            if a.annotator == who:
                n = 6 if a.instruction_id == "i1" else 4
                tags += [TAGS.index(t) for t in segments_to_bio(a.segments, n)]
        rows.append(tags)
    expected = krippendorff.alpha(reliability_data=np.array(rows, dtype=float), level_of_measurement="nominal")
    assert p.alpha == pytest.approx(expected) and r.alpha["token"] == pytest.approx(expected)
    assert 0 < p.alpha < 1


def test_nominal_alpha_by_hand() -> None:
    # 3 units rated twice: (a, a), (a, b), (b, b). Coincidences: aa 2, ab 1+1, bb 2; n = 6, n_a = n_b = 3.
    # D_o = 2 / 6, D_e = (3 * 3 * 2) / (6 * 5) = 0.6, alpha = 1 - (1/3) / 0.6 = 4/9
    data = np.array([[0, 0, 1], [0, 1, 1]])
    assert nominal_alpha(data) == pytest.approx(4 / 9)
    assert nominal_alpha(data, package_cells=0) == pytest.approx(4 / 9)
    assert nominal_alpha(np.array([[5, 5], [5, 5]])) == 1.0  # one value only: no disagreement
    assert np.isnan(nominal_alpha(np.array([[0, -1], [-1, 1]])))  # no unit rated twice


def test_slot_alpha_sees_only_the_slot_that_differs() -> None:
    instructions = [inst("i1", 6), inst("i2", 5), inst("i3", 4)]
    anns = [
        ann("i1", "al", (0, 3, "EDL1"), (3, 6, "GHR2")),
        ann("i1", "bo", (0, 3, "EDL2"), (3, 6, "GHR1")),  # ordinals differ
        ann("i2", "al", (0, 5, "EDR3")),
        ann("i2", "bo", (0, 5, "EDR3")),
        ann("i3", "al", (0, 2, "GHLZ")),
        ann("i3", "bo", (0, 2, "GHLZ")),
    ]
    r = report(anns, instructions)
    assert r.alpha["action"] == r.alpha["entity"] == r.alpha["side"] == 1.0
    assert r.alpha["ordinal"] < 1.0 and r.alpha["token"] < 1.0
    assert set(r.to_dict()["krippendorff_alpha"]) == {"token", "action", "entity", "side", "ordinal"}


def test_three_annotators_count_in_one_alpha() -> None:
    anns = [*ANNOTATIONS[:4], ann("i1", "cy", (0, 2, "GHR1"), (3, 6, "EDL2")), ann("i2", "cy", (0, 4, "EDSZ"))]
    r = report(anns)
    assert len(r.pairs) == 3 and r.fleiss is not None
    rows = []
    for who in ("al", "bo", "cy"):
        tags = []
        for iid, n in (("i1", 6), ("i2", 4)):
            (a,) = [x for x in anns if x.annotator == who and x.instruction_id == iid]
            tags += [TAGS.index(t) for t in segments_to_bio(a.segments, n)]
        rows.append(tags)
    expected = krippendorff.alpha(reliability_data=np.array(rows, dtype=float), level_of_measurement="nominal")
    assert r.alpha["token"] == pytest.approx(expected)


def test_imported_gold_is_named(tmp_path: Path) -> None:
    synth = ann("i1", "synth", (0, 6, "EDL2"))
    assert imported_annotators(tmp_path, annotations_to_table([*ANNOTATIONS, synth])) == {"synth"}
    vendor = replace(ann("i1", "vendor", (0, 6, "EDL2")), gold=True)
    (tmp_path / "journals").mkdir()
    (tmp_path / "journals" / "al.jsonl").write_text("")
    # gold without a journal came in with the data; al and bo (no gold) are annotators here
    assert imported_annotators(tmp_path, annotations_to_table([*ANNOTATIONS, vendor])) == {"vendor"}
    r = agreement(
        instructions_to_table(INSTRUCTIONS), annotations_to_table([*ANNOTATIONS, vendor]), imported={"vendor"}
    )
    assert r.label("vendor") == "vendor (imported)" and r.label("al") == "al"


def test_the_formula_without_the_package_equals_it() -> None:
    rng = np.random.default_rng(0)
    for raters, values, units in ((2, 3, 50), (3, 5, 40), (4, 2, 30)):
        data = rng.integers(0, values, size=(raters, units))
        data[:, ::7] = data[0, 0]  # some agreement
        data[rng.random(data.shape) < 0.15] = -1  # missing ratings; some units rated once
        via_package = nominal_alpha(data)
        assert nominal_alpha(data, package_cells=0) == pytest.approx(via_package, abs=1e-12)
        reliability = np.where(data < 0, np.nan, data).astype(float)
        assert via_package == pytest.approx(
            krippendorff.alpha(reliability_data=reliability, level_of_measurement="nominal")
        )
