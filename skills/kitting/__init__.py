"""The kitting skill library (seed 002): detect, localize and verify, pick, place, report, cycle.

Descriptions in ``kitting_skills.owl`` next to this file; implementations in :mod:`.perception`,
:mod:`.manipulation` and :mod:`.supervision`; the plannable skills of kitting orders as goals in
:mod:`.order`.
"""

from pathlib import Path

ONTOLOGY = Path(__file__).with_name("kitting_skills.owl")


def skills() -> tuple:
    from skills.kitting.manipulation import SKILLS as MANIPULATION
    from skills.kitting.order import SKILLS as ORDER
    from skills.kitting.perception import SKILLS as PERCEPTION
    from skills.kitting.supervision import SKILLS as SUPERVISION

    return (*PERCEPTION, *MANIPULATION, *SUPERVISION, *ORDER)


__all__ = ["ONTOLOGY", "skills"]
