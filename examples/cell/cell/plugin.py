"""What the cell plugin contributes to skiros: its ontology and its skills.

skiros finds this module through the entry point in ``pyproject.toml`` (group ``skiros``).
"""

from skiros.plugins import hookimpl
from skiros.skill import skills_in

from . import ONTOLOGY, skills


@hookimpl
def skiros_ontology_files():
    """Loaded into every world built with the plugins: the skill descriptions."""
    return [ONTOLOGY]


@hookimpl
def skiros_ontology_dirs():
    """Where scenes find the ontology when they import it by IRI (owl:imports <http://example.org/skiros/cell.owl>)."""
    return [ONTOLOGY.parent]


@hookimpl
def skiros_skills():
    """Every skill class of the skills module (`skiros new skill` adds more there)."""
    return skills_in(skills)
