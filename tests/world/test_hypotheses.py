"""Hypotheses in the graph, on seed 000's Fig. 6 example: H1 = {D1→T1, D2→T2}, H2 = {D1→T2, D2→T3}."""

from __future__ import annotations

import pytest

from skiros.world import Pose, SanityCheckError, WorldModel
from skiros.world import namespaces as ns


@pytest.fixture
def plant(empty: WorldModel):
    with empty.transaction() as tx:
        stem = tx.add_element("skiros:PhysicalObject", label="stem")
        trusses = [
            tx.add_element("skiros:PhysicalObject", parent=stem, pose=Pose((0.0, 0.0, 0.3 * i)), label=f"T{i}")
            for i in (1, 2, 3)
        ]
        camera = tx.add_element("skiros:RGBDCamera", pose=Pose((-1.0, 0.0, 0.5)))
        d1 = tx.add_element("skiros:Measurement", parent=camera, pose=Pose((1.0, 0.0, -0.2)), label="D1")
        d2 = tx.add_element("skiros:Measurement", parent=camera, pose=Pose((1.0, 0.0, 0.1)), label="D2")
    h1, h2 = empty.hypotheses.create_alternatives(
        [{d1: trusses[0], d2: trusses[1]}, {d1: trusses[1], d2: trusses[2]}], about=trusses, confidences=[0.7, 0.3]
    )
    return empty, trusses, (d1, d2), (h1, h2)


def test_queries_under_a_hypothesis(plant) -> None:
    wm, (t1, t2, t3), (d1, d2), (h1, h2) = plant
    hyp = wm.hypotheses
    assert set(hyp.detected_under(h1)) == {t1, t2} and hyp.missing_under(h1) == [t3]
    assert set(hyp.detected_under(h2)) == {t2, t3} and hyp.missing_under(h2) == [t1]
    assert hyp.alternatives_of(h1) == [h2] and hyp.alternatives_of(h2) == [h1]
    assert set(hyp.associations(h2)) == {(d1, t2), (d2, t3)}
    assert set(hyp.hypotheses_of(d1)) == {h1, h2}
    assert set(hyp.all("open")) == {h1, h2}
    assert wm.property(h1, ns.CONFIDENCE) == 0.7
    # the associations are explicit help-elements, so SPARQL can ask the same
    rows = wm.sparql(f"SELECT ?o WHERE {{ ?a skiros:underHypothesis <{h1}> ; skiros:associatedObject ?o }}")
    assert {r["o"] for r in rows} == {t1, t2}


def test_resolving_anchors_measurements_and_removes_alternatives_in_one_transaction(plant) -> None:
    wm, (t1, t2, _t3), (d1, d2), (h1, h2) = plant
    events = []
    wm.subscribe(events.append)
    wm.hypotheses.resolve(h1, update_poses=True)
    assert len(events) == 1
    assert not wm.exists(h2)
    assert wm.instances_of("skiros:Association") == []
    assert wm.related(d1, "skiros:measurementOf") == [t1] and wm.related(d2, "skiros:measurementOf") == [t2]
    assert wm.property(h1, ns.HYPOTHESIS_STATE) == "accepted"
    assert wm.pose_of(t1).distance_to(wm.pose_of(d1))[0] < 1e-12
    assert wm.parent_of(t1) == wm.parent_of(t2)  # anchored, not re-parented


def test_a_failed_resolve_changes_nothing(plant) -> None:
    wm, trusses, (d1, _), (h1, h2) = plant
    with pytest.raises(SanityCheckError):
        with wm.transaction() as tx:
            wm.hypotheses.resolve(h1)
            tx.set_pose(trusses[0], Pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 3.0)))
    assert wm.exists(h2) and wm.related(d1, "skiros:measurementOf") == []
    assert len(wm.instances_of("skiros:Association")) == 4


def test_reject_keeps_the_measurements(plant) -> None:
    wm, _, (d1, d2), (h1, h2) = plant
    wm.hypotheses.reject(h2)
    assert not wm.exists(h2) and wm.exists(d1) and wm.exists(d2)
    assert wm.hypotheses.alternatives_of(h1) == []
    assert len(wm.instances_of("skiros:Association")) == 2
