"""The default corpus synthesizer: determinism, the bundled corpus, shape, gold follow-ability, alignment."""

from __future__ import annotations

import re
from collections import Counter

import numpy as np
import pytest

from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER, Dataset, load_dataset
from wayframe.corpus.datasets.stats import corpus_stats
from wayframe.corpus.datasets.tokenizer import tokenize
from wayframe.corpus.synth.synthesize import (
    Synthesis,
    SynthesisConfig,
    natural_plans,
    omissions,
    phenomenon_rates,
    plan_weights,
    start_poses,
    synthesize,
)
from wayframe.corpus.world.floor import default_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import PAPER_FRAMES, Frame


@pytest.fixture(scope="module")
def default() -> Synthesis:
    return synthesize(SynthesisConfig())


def test_same_seed_same_rows_and_hash(default: Synthesis) -> None:
    again = synthesize(SynthesisConfig())
    assert again.dataset.content_hash() == default.dataset.content_hash()
    assert [i.text for i in again.dataset.instructions] == [i.text for i in default.dataset.instructions]
    assert again.dataset.annotations == default.dataset.annotations


def test_other_seed_other_corpus(default: Synthesis) -> None:
    other = synthesize(SynthesisConfig(seed=1))
    assert other.dataset.content_hash() != default.dataset.content_hash()
    assert len(other.dataset.instructions) == 840


def test_bundled_corpus_is_the_default_synthesis(default: Synthesis) -> None:
    bundled = load_dataset(DEFAULT_FOLDER)
    assert bundled.content_hash() == default.dataset.content_hash()


def test_regenerated_into_a_folder_has_the_bundled_hash(default: Synthesis, tmp_path) -> None:
    from wayframe.corpus.datasets.dataset import save_dataset

    save_dataset(default.dataset, tmp_path / "regen")
    assert load_dataset(tmp_path / "regen").content_hash() == load_dataset(DEFAULT_FOLDER).content_hash()


def room_goals(syn: Synthesis) -> Dataset:
    """The instructions to a room (the paper's kind of route), without the hall goals."""
    ds = syn.dataset
    keep = tuple(i for i in ds.instructions if hall_goal(i) is None)
    ids = {i.id for i in keep}
    return Dataset(keep, tuple(a for a in ds.annotations if a.instruction_id in ids), ds.maps)


def test_shape_like_the_paper(default: Synthesis) -> None:
    st = corpus_stats(default.dataset)
    assert st.instructions == 840 and st.annotated == 840
    rooms = corpus_stats(room_goals(default))  # routes to rooms: the paper's 45 and their shape
    assert rooms.routes == 45 and rooms.start_poses == 15
    assert rooms.destinations_per_start == pytest.approx(3.0)
    assert 15.0 <= rooms.instructions_per_route <= 17.0  # 18.6 before hall_goals took 15%
    assert st.givers == 40
    assert 1.85 <= st.actions_per_instruction <= 2.05
    assert 0.18 <= st.period_inside_share <= 0.30
    assert 0.30 <= st.memorize <= 0.40
    counts = {r["frame"]: r["count"] for r in st.frames.to_pylist()}
    assert all(counts.get(str(f), 0) > 0 for f in PAPER_FRAMES), counts
    # the paper's 15, plus the third side halls (knob side_halls), rare as Table 1's rarest, and GHSZ
    # (walking on to the end of the hall: hall goals only)
    assert set(counts) == {str(f) for f in PAPER_FRAMES} | {"GHL3", "GHR3", "GHSZ"}
    ranked = sorted(counts, key=counts.get, reverse=True)
    assert set(ranked[:2]) == {"GHR1", "GHL1"}
    common = {"EDL1", "EDL2", "EDR1", "EDSZ", "GHRZ", "EDR2"}
    assert common <= set(ranked[2:9])
    total = sum(counts.values())
    for rare in ("GHL2", "GHR2", "EDR3", "GHL3", "GHR3"):
        assert counts[rare] / total < 0.02


def test_segment_lengths_like_table_1(default: Synthesis) -> None:
    st = corpus_stats(default.dataset)
    means = {r["frame"]: r["mean_length"] for r in st.frames.to_pylist()}
    assert all(6.0 <= m <= 22.0 for m in means.values()), means
    assert means["EDSZ"] > means["GHL1"] + 4
    assert means["GHLZ"] > means["GHL1"] and means["GHRZ"] > means["GHR1"]


def test_start_poses_spread_over_all_areas(default: Synthesis) -> None:
    areas = Counter(r.area for r in default.routes)
    assert set(areas) == {"A", "B", "C", "D"}
    assert all(n >= 2 * 3 for n in areas.values())  # at least two start poses (three routes each) per area
    assert len({r.start for r in default.routes}) == 15
    assert len({(r.start, r.goal) for r in default.routes}) == 45


def test_every_gold_annotation_is_followable_to_its_goal(default: Synthesis) -> None:
    sim = Simulator(default_map())
    ds = default.dataset
    for inst in ds.instructions:
        gold = ds.gold(inst.id)
        assert gold is not None and gold.gold
        result = sim.follow(inst.start, gold.frames)
        assert result.reaches(inst.goal), (inst.id, result.reason)
        kind = default_map().nodes[inst.goal]["kind"]
        assert kind == "room" if hall_goal(inst) is None else kind in ("junction", "end", "door"), inst.id


def hall_goal(inst) -> str | None:
    """The route a hall-goal instruction was cut from (its id is `<route>-<goal node>`), else None."""
    route, _, node = inst.route.partition("-")
    return route if node else None


def test_hall_goals_end_in_a_hallway_at_their_rate(default: Synthesis) -> None:
    ds = default.dataset
    hall = [i for i in ds.instructions if hall_goal(i) is not None]
    assert 0.10 <= len(hall) / len(ds.instructions) <= 0.20  # hall_goals 0.15
    assert default.phenomena["hall_goal"] == len(hall)
    last = Counter(ds.gold(i.id).frames[-1].action for i in hall)
    assert set(last) == {"G"}
    ghsz = sum(ds.gold(i.id).frames[-1] == Frame("G", "H", "S", "Z") for i in hall)
    assert 0 < ghsz < len(hall)  # both endings: the last turn, and on to the end of the hall
    for i in hall:  # nothing names a room: no goal tail, no room number
        assert not re.search(r"\broom \d|that'?s (the one|it|your room)", i.text.lower()), i.text
    off = synthesize(SynthesisConfig(instructions=200, seed=2, hall_goals=0.0))
    assert not any(hall_goal(i) for i in off.dataset.instructions) and "hall_goal" not in off.phenomena


def test_gold_frames_are_among_the_planned_sequences(default: Synthesis) -> None:
    sim = Simulator(default_map())
    plans = {(r.start, r.goal): set(sim.plan(r.start, r.goal, 3)) for r in default.routes}
    ds = default.dataset
    for inst in ds.instructions:
        frames = ds.gold(inst.id).frames
        if hall_goal(inst) is None:
            assert frames in plans[(inst.start, inst.goal)]
        else:  # a route's plan without its final door frame, maybe walking on to the end of the hall
            route = next(r for r in default.routes if r.id == hall_goal(inst))
            kept = frames[:-1] if frames[-1] == Frame("G", "H", "S", "Z") else frames
            assert any(plan[:-1] == kept for plan in route.plans), (inst.id, frames)


def test_segments_are_token_aligned_and_start_and_end_on_words(default: Synthesis) -> None:
    ds = default.dataset
    word = re.compile(r"\w")
    for inst in ds.instructions:
        assert inst.tokens == tokenize(inst.text)
        segs = ds.gold(inst.id).segments
        assert list(segs) == sorted(segs)
        for a, b in zip(segs, segs[1:]):
            assert a.end <= b.start
        for s in segs:
            assert 0 <= s.start < s.end <= len(inst.tokens)
            first, last = inst.tokens[s.start], inst.tokens[s.end - 1]
            assert word.match(first.text) and word.match(last.text[-1]), (inst.text, first, last)
            # the characters just outside the segment are not part of the same token
            assert first.start == 0 or not inst.text[first.start - 1].isalnum()
            assert last.end == len(inst.text) or not inst.text[last.end].isalnum()


def test_instruction_records_are_complete(default: Synthesis) -> None:
    graph = default_map()
    for inst in default.dataset.instructions:
        assert inst.map_id == "default"
        assert inst.area == graph.nodes[inst.start.node]["area"]
        assert inst.route.startswith("R") and inst.giver.startswith("g")
        assert graph.nodes[inst.start.node]["kind"] in ("junction", "end", "door")
    routes = {}
    for inst in default.dataset.instructions:  # a route id means one start pose and one goal
        routes.setdefault(inst.route, set()).add((inst.start, inst.goal))
    assert all(len(v) == 1 for v in routes.values())
    assert len([r for r in routes if "-" not in r]) == 45  # room routes; `R07-J3`: a hall goal cut from R07


def test_givers_write_several_routes_and_never_one_route_twice(default: Synthesis) -> None:
    seen = Counter((i.giver, i.route) for i in default.dataset.instructions)
    assert max(seen.values()) == 1
    per_giver = Counter(i.giver for i in default.dataset.instructions)
    assert len(per_giver) == 40 and min(per_giver.values()) >= 5


def test_natural_plans_are_at_most_one_frame_longer_than_the_shortest(default: Synthesis) -> None:
    sim = Simulator(default_map())
    for route in default.routes:
        plans = natural_plans(sim, route.start, route.goal, 3)
        assert plans == route.plans and plans
        shortest = min(len(p) for p in plans)
        assert all(len(p) <= shortest + 1 for p in plans)
        assert all(str(f) != "GHSZ" for p in plans for f in p)
        assert set(plans) <= set(sim.plan(route.start, route.goal, 3))
        w = plan_weights(plans)
        assert w.sum() == pytest.approx(1.0) and (w > 0).all()


def test_omissions_are_resolved_by_the_map() -> None:
    """A slot may be left unsaid only where the other reading cannot be followed on the map."""
    sim = Simulator(default_map())
    checked = 0
    for _, poses in start_poses(default_map(), 15):
        for pose in poses:
            for frame in sim.successors(pose):
                for omit in omissions(sim, pose, frame, ()):
                    checked += 1
                    if omit.entity:
                        alt = Frame("G", "H", frame.side, frame.ordinal)
                        assert sim.step(pose, alt) is None
                    if omit.side:
                        other = "R" if frame.side == "L" else "L"
                        assert sim.step(pose, Frame(frame.action, frame.entity, other, frame.ordinal)) is None
                    if omit.ordinal:
                        one = sim.step(pose, Frame(frame.action, frame.entity, frame.side, "1"))
                        last = sim.step(pose, Frame(frame.action, frame.entity, frame.side, "Z"))
                        assert one is not None and last is not None and one.pose == last.pose
    assert checked > 20


def test_config_rejects_bad_values_with_the_field_name() -> None:
    with pytest.raises(WayframeError, match="ambiguity"):
        SynthesisConfig(ambiguity=1.5)
    with pytest.raises(WayframeError, match="instructions"):
        SynthesisConfig(instructions=0)
    with pytest.raises(WayframeError, match="start_poses"):
        synthesize(SynthesisConfig(start_poses=40, instructions=10))


def test_instruction_count_is_exact_for_other_sizes() -> None:
    syn = synthesize(SynthesisConfig(instructions=97, seed=3))
    assert len(syn.dataset.instructions) == 97
    counts = Counter(hall_goal(i) or i.route for i in syn.dataset.instructions)  # hall goals: their route
    assert max(counts.values()) - min(counts.values()) <= 1


def test_phenomena_are_reported_per_segment_and_instruction(default: Synthesis) -> None:
    rates = phenomenon_rates(default)
    for name in (
        "period_inside",
        "typo",
        "verbose_inside",
        "distractor",
        "ambiguous_entity",
        "ambiguous_side",
        "counting_pass",
        "counting_after",
        "end_phrase",
        "non_action",
        "run_on",
    ):
        assert rates.get(name, 0) > 0, name
    assert default.segments == sum(len(a.segments) for a in default.dataset.annotations)
    assert np.isclose(rates["period_inside"] * default.segments, default.phenomena["period_inside"])


def test_side_halls_zero_keeps_to_the_papers_fifteen_frames() -> None:
    syn = synthesize(SynthesisConfig(instructions=200, side_halls=0.0, hall_goals=0.0))
    paper = {str(f) for f in PAPER_FRAMES}
    assert all(str(f) in paper for route in syn.routes for plan in route.plans for f in plan)
    assert all(str(f) in paper for a in syn.dataset.annotations for f in a.frames)


def test_a_door_left_unsaid_is_named_in_the_closing_outside_the_segment(default: Synthesis) -> None:
    """ "[take the first right] and wait in the doorway": the door frame's words leave the door out,
    the stop clause names it, and it stays outside (guidelines); no closings, no such clause."""
    from wayframe.corpus.synth.phrasing import DOOR_CLOSINGS

    ds = default.dataset
    found = 0
    for inst in ds.instructions:
        text = inst.text.lower()
        tail = next((c for c in DOOR_CLOSINGS if c in text), None)
        if tail is None:
            continue
        gold = ds.gold(inst.id)
        last = gold.segments[-1]
        words = [w.lower() for w in inst.words]
        assert gold.frames[-1].action == "E", inst.text
        assert tail not in " ".join(words[last.start : last.end]), inst.text  # the clause is outside
        found += 1
    assert found >= 10 and default.phenomena["door_in_closing"] <= found
    off = synthesize(SynthesisConfig(instructions=200, seed=2, closings=0.0))
    assert "door_in_closing" not in off.phenomena
