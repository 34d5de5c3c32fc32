"""Material of an object from a table, and the physics the twin gives it.

The thesis asks GPT-4o which material a masked object is made of and looks its physical
properties up in a curated library. Here the material comes from a table keyed by noun (what
a language model would answer for "banana", "cube", ...), and each material has the density,
friction and restitution the twin simulates with. They are textbook guesses: the world's objects
are what they are (hollow rubber cubes, a soft basket), and the table does not know it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Physical properties the twin uses: density of the solid (kg/m³), friction, restitution."""

    name: str
    density: float
    friction: float
    restitution: float


MATERIALS = {
    "fruit": Material("fruit", 950.0, 0.7, 0.15),
    "plastic": Material("plastic", 1100.0, 0.5, 0.35),
    "rubber": Material("rubber", 1100.0, 0.9, 0.6),
    "ceramic": Material("ceramic", 2300.0, 0.45, 0.15),
    "wood": Material("wood", 600.0, 0.6, 0.1),
    "wicker": Material("wicker", 500.0, 0.8, 0.05),
}

#: what the objects of a noun are made of (the stand-in for asking a language model)
NOUN_MATERIAL = {"banana": "fruit", "basket": "plastic", "cube": "rubber", "cup": "ceramic", "box": "wood"}


def material_of(noun: str) -> Material:
    """The material of a noun's objects; an unknown noun is plastic (the commonest answer)."""
    return MATERIALS[NOUN_MATERIAL.get(noun, "plastic")]


__all__ = ["MATERIALS", "NOUN_MATERIAL", "Material", "material_of"]
