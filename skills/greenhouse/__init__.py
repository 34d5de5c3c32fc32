"""Greenhouse skills (seed 000): truss localization with multi-hypothesis tracking in the world model.

Skill A (:class:`~skills.greenhouse.detection.ScanPlant`), skill B
(:class:`~skills.greenhouse.detection.LookAroundTruss`), the association
(:mod:`skills.greenhouse.association`, :class:`~skills.greenhouse.tasking.AssociateTrusses`) and the
task as a query machine (:class:`~skills.greenhouse.tasking.LocalizeTrusses`); their descriptions are
in ``greenhouse_skills.owl``, the domain vocabulary in ``ontology/greenhouse.owl``.
"""

from pathlib import Path

ONTOLOGY = Path(__file__).with_name("greenhouse_skills.owl")
