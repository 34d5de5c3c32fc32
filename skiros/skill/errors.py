"""The skill layer's base error: a skill description, an implementation or a tree that
cannot be used, said with the place it was written."""

from __future__ import annotations

from skiros.core.errors import SkirosError


class SkillError(SkirosError):
    """Base class of the skill layer's errors (:class:`~skiros.skill.description.SkillDescriptionError`,
    :class:`~skiros.skill.builder.TreeError`)."""
