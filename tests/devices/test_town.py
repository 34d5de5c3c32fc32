"""The town generator: deterministic, disjoint train and test towns, no overlapping bodies."""

from __future__ import annotations

import numpy as np
import pytest

from devices.sim.town import generate_town, town_seed


def test_towns_are_drawn_from_their_seed() -> None:
    a, b = generate_town("test", 2), generate_town("test", 2)
    assert a == b
    assert generate_town("train", 2) != a
    assert {town_seed("train", i) for i in range(100)}.isdisjoint(town_seed("test", i) for i in range(100))
    with pytest.raises(ValueError, match="unknown town split"):
        generate_town("validation", 0)


def test_a_town_has_the_papers_kind_of_objects() -> None:
    town = generate_town("test", 0)
    assert len(town.buildings) == 12 and {b.shape for b in town.buildings} <= {"box", "L"}
    for kind in ("car", "traffic_barrel", "fire_hydrant", "gas_pump"):
        assert town.objects_of(kind)
    for o in town.objects:  # objects stand free of buildings
        assert min(b.distance(np.array([[o.x, o.y]]))[0] for b in town.buildings) > 0.5
