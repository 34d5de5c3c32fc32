"""Fixtures of the skill-layer tests: the kitting lab with the common and test skills, a
manager on a simulated clock, and a writer of small Turtle ontologies."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from skills.common import ONTOLOGY as COMMON
from skills.common.basic import ClearRelation, Log, SetRelation, Wait
from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.skill import SimClock, SkillManager
from skiros.world import WorldModel
from tests.conftest import KITTING_LAB
from tests.skill.testskills import ONTOLOGY as TEST_SKILLS
from tests.skill.testskills import Script, make_skills

COMMON_SKILLS = [Wait, Log, SetRelation, ClearRelation, WmPick, WmPlace]

HEADER = """@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix b: <http://skiros.dev/ontology/tests/broken.owl#> .

<http://skiros.dev/ontology/tests/broken.owl> a owl:Ontology ;
    owl:imports <http://skiros.dev/ontology/skiros.owl> .
"""


@pytest.fixture
def world() -> WorldModel:
    """The kitting lab with the common and the test skill descriptions."""
    return WorldModel.from_scene(str(KITTING_LAB), ontologies=[str(COMMON), str(TEST_SKILLS)])


@pytest.fixture
def script() -> Script:
    return Script()


@pytest.fixture
def manager(world: WorldModel, script: Script) -> SkillManager:
    """An arm manager of ``:robot`` at 10 Hz on a simulated clock, with every test skill loaded."""
    m = SkillManager(world, "arm", robot=":robot", clock=SimClock(), rate_hz=10.0)
    m.load([*COMMON_SKILLS, *make_skills(script)])
    return m


@pytest.fixture
def turtle(tmp_path: Path) -> Callable[[str], Path]:
    """Write ``HEADER + body`` to a file in ``tmp_path`` (prefix ``b:``) and return its path."""

    def write(body: str, name: str = "broken.owl") -> Path:
        path = tmp_path / name
        path.write_text(HEADER + body)
        return path

    return write
