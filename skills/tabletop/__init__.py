"""Skills of seed 004's tabletop: an instruction in words, placed by simulating before acting."""

from pathlib import Path

ONTOLOGY = Path(__file__).with_name("tabletop_skills.owl")


def skills() -> tuple[type, ...]:
    from skills.tabletop.place import PlaceBySimulation

    return (PlaceBySimulation,)


__all__ = ["ONTOLOGY", "skills"]
