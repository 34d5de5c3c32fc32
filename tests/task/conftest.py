"""Fixtures of the task-layer tests: task files written to ``tmp_path`` with line numbers
computed from their text, and a plugin whose skill description names an unknown property."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from skiros.plugins import hookimpl
from skiros.skill import Outcome, Skill

REPO = Path(__file__).resolve().parents[2]
TASKS = REPO / "tasks"

#: a valid task: pick a part from the pallet, wait, place it into compartment A
BASE_TASK = """\
name: base task
scene: kitting_lab.ttl
robot: ":robot"
params:
  part: null
  gripper: ":gripper"
sequence:
  - skill: common:WmPick
    params: {gripper: $gripper}
    remap: {object: part}
  - skill: common:Wait
    params: {duration: 0.1}
  - skill: common:WmPlace
    params:
      gripper: $gripper
      target: ":compartment_a"
    remap: {object: part}
"""


def line_of(text: str, needle: str, occurrence: int = 1) -> int:
    """1-based line of the ``occurrence``-th line of ``text`` that contains ``needle``."""
    seen = 0
    for number, line in enumerate(text.splitlines(), start=1):
        if needle in line:
            seen += 1
            if seen == occurrence:
                return number
    raise AssertionError(f"{needle!r} not in the text")


def edit(text: str, old: str, new: str) -> str:
    assert old in text, f"{old!r} not in the task"
    return text.replace(old, new, 1)


@pytest.fixture
def write_task(tmp_path: Path) -> Callable[..., Path]:
    """Write task text to ``tmp_path/NAME`` (scenes by name resolve to the shipped ones)."""

    def _write(text: str, name: str = "task.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return _write


BROKEN_OWL = """\
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix skiros: <http://skiros.dev/ontology/skiros.owl#> .
@prefix bk: <http://example.org/tests/broken_task.owl#> .

<http://example.org/tests/broken_task.owl> a owl:Ontology ;
    owl:imports <http://skiros.dev/ontology/skiros.owl> .

bk:Weigh a owl:Class ; rdfs:subClassOf skiros:Skill ;
    rdfs:label "weigh" ;
    skiros:hasParameter bk:Weigh_part ;
    skiros:hasPreCondition bk:Weigh_has_weight .
bk:Weigh_part a owl:NamedIndividual , skiros:Parameter ;
    skiros:parameterName "part" ; skiros:parameterType skiros:Part ; skiros:parameterUsage "required" .
bk:Weigh_has_weight a owl:NamedIndividual , skiros:HasPropertyCondition ;
    skiros:conditionSubject bk:Weigh_part ; skiros:conditionProperty skiros:noSuchWeight .
"""


class Weigh(Skill):
    description = "http://example.org/tests/broken_task.owl#Weigh"

    def tick(self) -> Outcome:
        return self.success()


class BrokenPlugin:
    """Offers one skill whose pre-condition names an unknown property."""

    def __init__(self, owl: Path) -> None:
        self.owl = owl

    @hookimpl
    def skiros_ontology_files(self):
        return [self.owl]

    @hookimpl
    def skiros_skills(self):
        return [Weigh]


def make_broken_plugin(folder: Path) -> tuple[BrokenPlugin, Path, int]:
    """The plugin, its ontology file (written to ``folder``), and the line of the broken condition."""
    owl = folder / "broken_task.owl"
    owl.write_text(BROKEN_OWL, encoding="utf-8")
    return BrokenPlugin(owl), owl, line_of(BROKEN_OWL, "bk:Weigh_has_weight a owl:NamedIndividual")


@pytest.fixture
def broken_plugin(tmp_path: Path) -> tuple[BrokenPlugin, Path, int]:
    return make_broken_plugin(tmp_path)
