"""Association on constructed detection sets: the hypothesis sets the paper's situations give."""

from __future__ import annotations

import pytest

from skills.greenhouse.association import (
    Interval,
    PlantModel,
    Reach,
    enumerate_hypotheses,
    feasible,
    gnn_hypothesis,
    predict_height,
    within_reach,
)


def three_truss() -> PlantModel:
    """The 3-truss prior of ``greenhouse_3truss.ttl``: T1 at 0.475 ± 0.1, 0.18 ± 0.09 between trusses."""
    gap = Interval(0.18, 0.09)
    return PlantModel(
        ("T1", "T2", "T3"),
        {"T1": Interval(0.475, 0.1), "T2": Interval(0.655, 0.19), "T3": Interval(0.835, 0.28)},
        {("T1", "T2"): gap, ("T2", "T3"): gap},
    )


def as_sets(hyps: list[dict[int, str]]) -> set[frozenset[tuple[int, str]]]:
    return {frozenset(h.items()) for h in hyps}


def test_all_three_seen_is_one_hypothesis() -> None:
    assert as_sets(enumerate_hypotheses([0.45, 0.62, 0.80], three_truss())) == {
        frozenset({(0, "T1"), (1, "T2"), (2, "T3")})
    }


def test_two_close_trusses_fit_either_neighbouring_pair() -> None:
    # situation 2.1 or a hidden top truss: two trusses 0.15 apart fit T1-T2 and T2-T3 (0.18 ± 0.09),
    # not T1-T3 (0.36 ± 0.18, with the 1 cm margin from 0.17)
    hyps = enumerate_hypotheses([0.55, 0.70], three_truss())
    assert as_sets(hyps) == {frozenset({(0, "T1"), (1, "T2")}), frozenset({(0, "T2"), (1, "T3")})}


def test_the_absolute_heights_hold_for_every_detection() -> None:
    # 0.65 and 0.80 are 0.15 apart like T1-T2, but 0.65 lies above T1's absolute interval (0.475 ± 0.1):
    # only T2-T3 is left, where seed 000 (absolute heights for a single detection only) keeps both
    assert as_sets(enumerate_hypotheses([0.65, 0.80], three_truss())) == {frozenset({(0, "T2"), (1, "T3")})}
    assert not feasible([0.65, 0.80], {0: "T1", 1: "T2"}, three_truss())


def test_two_trusses_far_apart_are_the_outer_ones() -> None:
    # situation 2.2: the middle one is hidden; 0.34 apart only fits T1-T3 (0.36 ± 0.18), not 0.18 ± 0.09 (+1 cm)
    assert as_sets(enumerate_hypotheses([0.48, 0.82], three_truss())) == {frozenset({(0, "T1"), (1, "T3")})}


def test_one_detection_uses_the_absolute_intervals() -> None:
    # situation 2.3: one truss seen; 0.55 is inside T1's, T2's and T3's absolute interval, 0.4 only T1's
    assert as_sets(enumerate_hypotheses([0.55], three_truss())) == {
        frozenset({(0, "T1")}),
        frozenset({(0, "T2")}),
        frozenset({(0, "T3")}),
    }
    assert as_sets(enumerate_hypotheses([0.40], three_truss())) == {frozenset({(0, "T1")})}


def test_an_extra_truss_close_to_one_is_dropped_in_both_feasible_ways() -> None:
    # situation 3.1: an extra truss 2 cm above T1. No mapping keeps both (no connection is that short), so
    # each of the two is dropped in turn: two hypotheses, each explaining all three model trusses.
    heights = [0.45, 0.47, 0.65, 0.83]
    hyps = enumerate_hypotheses(heights, three_truss())
    assert as_sets(hyps) == {
        frozenset({(0, "T1"), (2, "T2"), (3, "T3")}),
        frozenset({(1, "T1"), (2, "T2"), (3, "T3")}),
    }
    assert all(feasible(heights, h, three_truss()) for h in hyps)
    assert not feasible(heights, {0: "T1", 1: "T2", 2: "T3"}, three_truss())


def test_a_far_outlier_is_dropped_alone() -> None:
    assert as_sets(enumerate_hypotheses([0.45, 0.63, 0.81, 1.40], three_truss())) == {
        frozenset({(0, "T1"), (1, "T2"), (2, "T3")})
    }


def test_no_detection_is_one_empty_hypothesis_and_nonsense_is_all_outliers() -> None:
    assert enumerate_hypotheses([], three_truss()) == [{}]
    assert enumerate_hypotheses([3.0], three_truss()) == [{}]


def test_a_four_truss_model_needs_no_code_change() -> None:
    gap = Interval(0.16, 0.08)
    model = PlantModel(
        ("A", "B", "C", "D"),
        {"A": Interval(0.42, 0.08), "B": Interval(0.58, 0.16), "C": Interval(0.74, 0.24), "D": Interval(0.9, 0.32)},
        {("A", "B"): gap, ("B", "C"): gap, ("C", "D"): gap},
    )
    # B hidden: A, C, D seen; the gap A→C (0.32) only fits two steps
    assert as_sets(enumerate_hypotheses([0.40, 0.72, 0.88], model)) == {frozenset({(0, "A"), (1, "C"), (2, "D")})}
    assert predict_height([0.40, 0.72, 0.88], {0: "A", 1: "C", 2: "D"}, model, "B").mean == pytest.approx(0.56)


def test_relations_chain_and_reverse() -> None:
    m = three_truss()
    assert m.relation("T1", "T3") == Interval(0.36, 0.18)
    assert m.relation("T3", "T2") == Interval(-0.18, 0.09)
    assert PlantModel(("X",), {"X": Interval(0.5, 0.1)}).relation("X", "Y") is None


def test_prediction_follows_the_hypothesis() -> None:
    m = three_truss()
    # under {0.65→T1, 0.83→T2} T3 is ~1.01; under {0.65→T2, 0.83→T3} T1 is ~0.47
    assert predict_height([0.65, 0.83], {0: "T1", 1: "T2"}, m, "T3").mean == pytest.approx(1.01)
    assert predict_height([0.65, 0.83], {0: "T2", 1: "T3"}, m, "T1").mean == pytest.approx(0.47)
    assert predict_height([], {}, m, "T2") == m.absolute["T2"]


def test_gnn_picks_one_nearest_assignment() -> None:
    m = three_truss()
    # the lowest hidden: GNN puts 0.65 on T2 (mean 0.655) and 0.83 on T3 (mean 0.835)
    assert gnn_hypothesis([0.65, 0.83], m) == {0: "T2", 1: "T3"}
    assert gnn_hypothesis([0.45, 0.47, 0.65, 0.83], m) == {1: "T1", 2: "T2", 3: "T3"}
    assert gnn_hypothesis([], m) == {}


def with_reach(model: PlantModel, axis: tuple[float, float], distance: Interval) -> PlantModel:
    """The model with every truss hanging ``distance`` from a stem at ``axis`` (plant frame)."""
    return PlantModel(model.trusses, model.absolute, model.relative, {t: Reach(axis, distance) for t in model.trusses})


def test_a_truss_beyond_the_stems_reach_is_in_no_hypothesis() -> None:
    # situation 3.1: the neighbour's truss 2 cm above T1, but 0.22 m from our stem (reach 0.11 ± 0.05):
    # without the reach it makes two hypotheses, with it one, and GNN cannot take it either
    heights = [0.45, 0.47, 0.65, 0.83]
    xy = [(-0.1, 0.02), (-0.05, 0.21), (-0.09, -0.06), (-0.1, 0.05)]
    model = with_reach(three_truss(), (0.0, 0.0), Interval(0.11, 0.05))
    assert within_reach(model, xy, 4) == [True, False, True, True]
    assert as_sets(enumerate_hypotheses(heights, model, xy=xy)) == {frozenset({(0, "T1"), (2, "T2"), (3, "T3")})}
    assert not feasible(heights, {1: "T1", 2: "T2", 3: "T3"}, model, xy=xy)
    assert gnn_hypothesis([0.47, 0.65, 0.83], model, xy=xy[1:]) == {1: "T2", 2: "T3"}
    # the same reach gates another plant layout alike: trusses hanging 0.15 m off a stem at (0.3, 0)
    far = with_reach(three_truss(), (0.3, 0.0), Interval(0.15, 0.04))
    assert within_reach(far, [(0.3, 0.15), (0.0, 0.0)], 2) == [True, False]


def test_bad_models_are_refused() -> None:
    with pytest.raises(ValueError, match="no absolute interval for T2"):
        PlantModel(("T1", "T2"), {"T1": Interval(0.4, 0.1)})
    with pytest.raises(ValueError, match="tolerance"):
        Interval(0.4, -0.1)
