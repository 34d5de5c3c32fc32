"""The learned relations agree with the reference semantics on layouts they were not trained on."""

from __future__ import annotations

import numpy as np

from skills.navigation.relations import LEARNED, RelationModels, labelled_examples, train_relations
from skills.navigation.semantics import Footprint


def test_learned_relations_generalize(tmp_path) -> None:
    models = train_relations(800, seed=1)
    path = models.save(tmp_path / "relations.json")
    loaded = RelationModels.load(path)
    for relation in LEARNED:
        x, y = labelled_examples(relation, 400, seed=99)
        accuracy = float(((loaded.models[relation].probability(x) > 0.5) == y).mean())
        assert accuracy > 0.85, (relation, accuracy)


def test_behind_a_car_seen_from_the_robot() -> None:
    models = train_relations(800, seed=2)
    car = Footprint.square(10.0, 0.0, 2.0)
    behind, before, beside = (16.0, 0.0), (4.0, 0.0), (10.0, 6.0)
    p = models.probability("behind", np.array([behind, before, beside]), car, (0.0, 0.0))
    assert p[0] > 0.8 and p[1] < 0.2 and p[2] < 0.5
    left = models.probability("left_of", np.array([beside]), car, (0.0, 0.0))
    assert left[0] > 0.8
