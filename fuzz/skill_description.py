"""Fuzz target: ontologies with skill descriptions (a Turtle file read by
:func:`~skiros.world.rdf_io.read_rdf`, built into an :class:`~skiros.world.ontology.Ontology` on top of
the core ontology, then :func:`~skiros.skill.description.load_descriptions`).

The core ontology is parsed once, not per input (parsing it again took 95 % of the time); the
import walk of a fuzzed file is not followed here (scenes import through it: ``fuzz.turtle_scene``).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from fuzz.harness import Check, Target, fuzz, refused

NAME = "fuzz_skills.owl"


def setup() -> Check:
    from skiros.skill.description import load_descriptions
    from skiros.world.ontology import Ontology, core_ontology_dir
    from skiros.world.rdf_io import read_rdf

    path = Path(tempfile.mkdtemp(prefix="skiros-fuzz-")) / NAME
    core = read_rdf(str(core_ontology_dir() / "skiros.owl"))

    def check(data: bytes) -> None:
        path.write_bytes(data)
        try:
            onto = Ontology.from_files([core, read_rdf(str(path))])
        except Exception as exc:
            refused(exc, NAME)
            return
        try:
            load_descriptions(onto)
        except Exception as exc:
            refused(exc)

    return check


TARGET = Target("skill_description", setup)

if __name__ == "__main__":
    fuzz(TARGET)
