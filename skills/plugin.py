"""Entry point of the ``skills`` plugin library: its ontologies and skill implementations."""

from __future__ import annotations

from skills.common import ONTOLOGY as COMMON_ONTOLOGY
from skills.common.basic import ClearRelation, Log, SetRelation, Wait
from skills.common.wm_pick_place import WmPick, WmPlace
from skills.greenhouse import ONTOLOGY as GREENHOUSE_ONTOLOGY
from skills.kitting import ONTOLOGY as KITTING_ONTOLOGY
from skills.kitting import skills as kitting_skills
from skills.navigation import ONTOLOGY as NAVIGATION_ONTOLOGY
from skills.tabletop import ONTOLOGY as TABLETOP_ONTOLOGY
from skills.tabletop import skills as tabletop_skills
from skiros.plugins import hookimpl

#: the motion skills' descriptions (arm, gripper, base), next to common.owl
MOTION_ONTOLOGY = COMMON_ONTOLOGY.with_name("motion.owl")


@hookimpl
def skiros_ontology_dirs():
    return [
        COMMON_ONTOLOGY.parent,
        GREENHOUSE_ONTOLOGY.parent,
        KITTING_ONTOLOGY.parent,
        TABLETOP_ONTOLOGY.parent,
        NAVIGATION_ONTOLOGY.parent,
    ]


@hookimpl
def skiros_ontology_files():
    return [
        COMMON_ONTOLOGY,
        MOTION_ONTOLOGY,
        GREENHOUSE_ONTOLOGY,
        KITTING_ONTOLOGY,
        TABLETOP_ONTOLOGY,
        NAVIGATION_ONTOLOGY,
    ]


@hookimpl
def skiros_skills():
    from skills.common.motion import SKILLS as MOTION_SKILLS
    from skills.greenhouse.detection import SKILLS as GREENHOUSE_DETECTION
    from skills.greenhouse.tasking import SKILLS as GREENHOUSE_TASKING
    from skills.navigation.skills import SKILLS as NAVIGATION_SKILLS

    return [
        Wait,
        Log,
        SetRelation,
        ClearRelation,
        WmPick,
        WmPlace,
        *MOTION_SKILLS,
        *GREENHOUSE_DETECTION,
        *GREENHOUSE_TASKING,
        *kitting_skills(),
        *tabletop_skills(),
        *NAVIGATION_SKILLS,
    ]
