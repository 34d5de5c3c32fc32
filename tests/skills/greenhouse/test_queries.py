"""World-model queries of the truss task, and hypotheses over truss measurements stored in the graph."""

from __future__ import annotations

import pytest

from skills.greenhouse import queries as q
from skills.greenhouse.association import Interval, enumerate_hypotheses
from skiros.world.pose import Pose


def test_the_plant_model_comes_from_the_connections(greenhouse) -> None:
    wm = greenhouse()
    model = q.plant_model(wm, ":plant")
    assert [wm.ns.compact(t) for t in model.trusses] == [":truss_1", ":truss_2", ":truss_3"]
    t1, _, t3 = model.trusses
    assert model.absolute[t1] == Interval(0.475, 0.1)
    assert model.absolute[t3].mean == pytest.approx(0.835) and model.absolute[t3].tol == pytest.approx(0.28)
    assert model.relation(t1, t3).mean == pytest.approx(0.36)
    low, high = q.scan_range(wm, ":plant")  # lowest truss to the highest leaf-removal level
    assert low == pytest.approx(0.375) and high == pytest.approx(0.835 + 0.15 + 0.28 + 0.06)
    assert model.max_tomatoes == 7  # the grower prunes trusses to 7 tomatoes
    # every truss hangs within reach of the stem (on the plant frame's axis): 0.11 ± 0.05 m
    assert {t: (r.axis, r.distance) for t, r in model.reach.items()} == {
        t: ((0.0, 0.0), Interval(0.11, 0.05)) for t in model.trusses
    }


def test_the_four_truss_plant_is_only_another_scene(greenhouse) -> None:
    wm = greenhouse("greenhouse_4truss.ttl")
    model = q.plant_model(wm, ":plant")
    assert len(model.trusses) == 4
    assert model.absolute[model.trusses[3]].mean == pytest.approx(0.42 + 3 * 0.16)


def test_a_plant_without_connections_is_reported(greenhouse) -> None:
    wm = greenhouse()
    with wm.transaction() as tx:
        tx.remove_element(":truss_1_in_plant")
    with pytest.raises(q.PlantQueryError, match="no geometric connection places"):
        q.plant_model(wm, ":plant")


def _measure(wm, heights: list[float]) -> list[str]:
    with wm.transaction() as tx:
        out = []
        for z in heights:
            m = tx.add_element(q.TRUSS_MEASUREMENT, parent=":robot", relations=[(q.OF_PLANT, wm.iri(":plant"))])
            tx.set_pose(m, wm.pose_of(":plant") * Pose((0.0, 0.05, z)), frame=wm.root)
            out.append(m)
    return out


def test_hypotheses_in_the_graph_answer_what_is_missing_and_where(greenhouse) -> None:
    wm = greenhouse()
    model = q.plant_model(wm, ":plant")
    t1, t2, t3 = model.trusses
    d = _measure(wm, [0.55, 0.70])  # two trusses 15 cm apart: T1-T2 or T2-T3
    hyps = enumerate_hypotheses(q.measurement_heights(wm, ":plant", d), model)
    h1, h2 = wm.hypotheses.create_alternatives([{d[i]: t for i, t in h.items()} for h in hyps], about=model.trusses)
    assert q.open_hypotheses(wm, ":plant") == [h1, h2]
    assert wm.hypotheses.alternatives_of(h1) == [h2]
    missing = {wm.hypotheses.missing_under(h)[0] for h in (h1, h2)}
    assert missing == {t1, t3}
    preds = {p.truss: p for p in q.predictions(wm, ":plant")}
    assert preds[t3].height.mean == pytest.approx(0.88)  # above the upper detection under {T1, T2}
    assert preds[t1].height.mean == pytest.approx(0.37)  # below the lower one under {T2, T3}
    # the test closest to its prior goes first: T3 at 0.88 (prior 0.835 ± 0.28) before T1 at 0.37
    # (prior 0.475 ± 0.1); a searched region covers a prediction: then the other one, then none
    first = q.next_search(wm, ":plant")
    assert first is not None and first.truss == t3 and first.hypothesis == h1
    with wm.transaction() as tx:
        tx.add_element(q.SEARCHED, parent=":plant", pose=Pose((0, 0, first.height.mean)))
    second = q.next_search(wm, ":plant")
    assert second is not None and second.truss == t1 and second.hypothesis == h2
    with wm.transaction() as tx:
        tx.add_element(q.SEARCHED, parent=":plant", pose=Pose((0, 0, second.height.mean)))
    assert q.next_search(wm, ":plant") is None
    # resolving anchors the measurements and drops the alternative, in the graph
    wm.hypotheses.resolve(h2)
    assert q.open_hypotheses(wm, ":plant") == [] and not wm.exists(h1)
    assert wm.related(d[0], q.MEASUREMENT_OF) == [t2] and wm.related(d[1], q.MEASUREMENT_OF) == [t3]


@pytest.mark.parametrize(
    ("scene", "layout"),
    [
        ("greenhouse_3truss.ttl", {}),
        ("greenhouse_4truss.ttl", {}),
        ("greenhouse_3truss_long.ttl", {"peduncle": 0.07, "tomatoes": [6, 8], "neighbour_distance": 0.45}),
    ],
)
def test_each_scenes_reach_holds_its_plants_trusses_and_not_the_neighbours(greenhouse, scene, layout) -> None:
    """The lateral regularity is the plant type's (its scene), not the mock's: on each layout the drawn
    trusses' centres lie within the scene's reach of the stem, the neighbour plant's truss beyond it."""
    from devices.sim.plant import plant_type_for, sample_plant

    wm = greenhouse(scene)
    model = q.plant_model(wm, ":plant")
    reach = next(iter(model.reach.values()))
    plant_type = plant_type_for(len(model.trusses), "3.1", **layout)
    for seed in range(30):
        spec = sample_plant("3.1", seed, plant_type)
        assert all(reach.contains(t.centre) for t in spec.trusses)
        assert not reach.contains(spec.extra.centre, 0.01)  # the association's margin
