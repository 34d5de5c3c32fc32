"""Skill layer: skill descriptions (OWL), conditions, implementations, behaviour trees, managers."""

from skiros.core.clock import SimClock, WallClock
from skiros.skill.behaviour import NullRecorder, Recorder, SkillRunner
from skiros.skill.builder import SkillEntry, TreeBuilder, TreeError
from skiros.skill.conditions import Condition, ConditionCheck
from skiros.skill.description import ParameterSpec, ParameterUsage, SkillDescription, SkillDescriptionError
from skiros.skill.errors import SkillError
from skiros.skill.manager import SkillManager, TreeRun
from skiros.skill.result import FailureKind, Outcome, SkillResult, Status
from skiros.skill.scope import Scope
from skiros.skill.skill import CompoundSkill, Skill, SkillContext, skills_in
from skiros.skill.tree_spec import (
    CompositeNode,
    SkillNode,
    no_fail,
    parallel,
    repeat_until,
    retry,
    selector,
    sequence,
    skill,
    timeout,
)

__all__ = [
    "CompositeNode",
    "CompoundSkill",
    "Condition",
    "ConditionCheck",
    "FailureKind",
    "NullRecorder",
    "Outcome",
    "ParameterSpec",
    "ParameterUsage",
    "Recorder",
    "Scope",
    "SimClock",
    "Skill",
    "SkillContext",
    "SkillDescription",
    "SkillDescriptionError",
    "SkillEntry",
    "SkillError",
    "SkillManager",
    "SkillNode",
    "SkillResult",
    "SkillRunner",
    "Status",
    "TreeBuilder",
    "TreeError",
    "TreeRun",
    "WallClock",
    "no_fail",
    "parallel",
    "repeat_until",
    "retry",
    "selector",
    "sequence",
    "skill",
    "skills_in",
    "timeout",
]
