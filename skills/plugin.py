"""Entry point of the ``skills`` plugin library: its ontologies and skill implementations."""

from __future__ import annotations

from skills.common import ONTOLOGY as COMMON_ONTOLOGY
from skills.common.basic import ClearRelation, Log, SetRelation, Wait
from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.plugins import hookimpl


@hookimpl
def skiros_ontology_dirs():
    return [COMMON_ONTOLOGY.parent]


@hookimpl
def skiros_ontology_files():
    return [COMMON_ONTOLOGY]


@hookimpl
def skiros_skills():
    return [Wait, Log, SetRelation, ClearRelation, WmPick, WmPlace]
