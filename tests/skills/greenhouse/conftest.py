"""The greenhouse scenes, loaded with the plugins' ontologies (the skills' descriptions included)."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.world import WorldModel
from skiros.world.ontology import OntologyCatalog
from tests.conftest import SCENES


@pytest.fixture(scope="module")
def plugins():
    return plugin_manager()


@pytest.fixture
def greenhouse(plugins) -> Callable[[str], WorldModel]:
    def load(name: str = "greenhouse_3truss.ttl") -> WorldModel:
        return WorldModel.from_scene(
            str(SCENES / name), ontologies=ontology_files(plugins), catalog=OntologyCatalog(ontology_dirs(plugins))
        )

    return load
