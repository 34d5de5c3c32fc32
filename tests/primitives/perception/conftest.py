"""Fixtures of the perception tests: the table-top scene, rendered by the simulated camera."""

from __future__ import annotations

from collections.abc import Iterator

import pybullet as p
import pytest

from tests.primitives.perception.scene import TableScene, make_table_scene


@pytest.fixture(scope="module")
def table_scene() -> Iterator[TableScene]:
    scene = make_table_scene()
    yield scene
    p.disconnect(scene.client)
