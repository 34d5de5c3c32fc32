"""Entry point of the ``skills`` plugin library: its ontologies and skill implementations."""

from __future__ import annotations

from skills.common import ONTOLOGY as COMMON_ONTOLOGY
from skills.common.basic import ClearRelation, Log, SetRelation, Wait
from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.plugins import hookimpl

#: the motion skills' descriptions (arm, gripper, base), next to common.owl
MOTION_ONTOLOGY = COMMON_ONTOLOGY.with_name("motion.owl")


@hookimpl
def skiros_ontology_dirs():
    return [COMMON_ONTOLOGY.parent]


@hookimpl
def skiros_ontology_files():
    return [COMMON_ONTOLOGY, MOTION_ONTOLOGY]


@hookimpl
def skiros_skills():
    from skills.common.motion import SKILLS as MOTION_SKILLS

    return [Wait, Log, SetRelation, ClearRelation, WmPick, WmPlace, *MOTION_SKILLS]
