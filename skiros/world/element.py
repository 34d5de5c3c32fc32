"""Read-only snapshots of world elements, as the ask interface returns them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

from skiros.world.pose import Pose
from skiros.world.rdf_io import Value


class Relation(NamedTuple):
    """One edge of the world graph: ``subject predicate object``."""

    subject: str
    predicate: str
    object: str


@dataclass(frozen=True)
class Element:
    """An element as it was when asked for: changing the world does not change it.

    ``type`` is the most specific asserted class; ``types`` all asserted classes.
    ``properties`` maps each data or annotation property to its values; ``relations``
    lists outgoing object-property edges, the spatial-tree edges to children included.
    ``parent`` and ``pose`` (relative to the parent) are set for spatial elements.
    """

    id: str
    type: str
    types: tuple[str, ...]
    label: str | None
    properties: dict[str, tuple[Value, ...]] = field(default_factory=dict)
    relations: tuple[Relation, ...] = ()
    parent: str | None = None
    parent_relation: str | None = None
    pose: Pose | None = None

    def property(self, name: str, default: Value | None = None) -> Value | None:
        """The first value of a property (full IRI), or ``default``."""
        values = self.properties.get(name)
        return values[0] if values else default
