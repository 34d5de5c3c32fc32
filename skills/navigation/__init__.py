"""Navigation skills (seed 001): a robot told "Stay to the right of the car; navigate quickly to a
traffic barrel that is behind the car" in a town it has no map of.

The command language (:mod:`~skills.navigation.grammar`), the learned spatial relations
(:mod:`~skills.navigation.relations`), grounding and prediction from linguistic context
(:mod:`~skills.navigation.grounding`), the world-model view (:mod:`~skills.navigation.town_model`)
and the skills with their compound ``navskills:NavigateByCommand`` (:mod:`~skills.navigation.skills`).
:mod:`~skills.navigation.semantics` (the reference meaning of the relations) and
:mod:`~skills.navigation.evaluator` (the independent judge of a run) are kept apart from the learned
models: they label training examples and score runs; no skill imports them.
"""

from pathlib import Path

ONTOLOGY = Path(__file__).with_name("navigation_skills.owl")
