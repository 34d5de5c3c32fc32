"""Discrete reasoners: computations that turn element data into relations (seed 002 §III-C).

A reasoner is a plugin point (``skiros_reasoners`` in :mod:`skiros.plugins`). It
computes on demand: ``relations(wm, a, b)`` says which of its relations hold from
``a`` to ``b``; ``assert_relations`` writes them into the world model, replacing the
ones it asserted before for the same elements, in one transaction.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

from skiros.world.element import Relation

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel


class Reasoner(ABC):
    """Base class of discrete reasoners."""

    #: name under which ``wm.reasoner(name)`` finds it
    name: str = ""
    #: the relations (property IRIs) this reasoner computes and may assert
    predicates: Sequence[str] = ()
    #: of those, the ones ``assert_relations`` writes (the others follow by inverse)
    asserted_predicates: Sequence[str] = ()

    @abstractmethod
    def relations(self, wm: WorldModel, subject: str, obj: str) -> list[str]:
        """The predicates of this reasoner that hold from ``subject`` to ``obj``."""

    def infer(self, wm: WorldModel, elements: Iterable[str]) -> list[Relation]:
        """Every relation among ``elements`` (all ordered pairs)."""
        items = [wm.iri(e) for e in elements]
        found: list[Relation] = []
        for a in items:
            for b in items:
                if a != b:
                    found.extend(Relation(a, p, b) for p in self.relations(wm, a, b))
        return found

    def assert_relations(self, wm: WorldModel, elements: Iterable[str]) -> list[Relation]:
        """Replace this reasoner's asserted relations among ``elements`` by freshly computed ones."""
        items = [wm.iri(e) for e in elements]
        chosen = set(self.asserted_predicates or self.predicates)
        fresh = [r for r in self.infer(wm, items) if r.predicate in chosen]
        members = set(items)
        with wm.transaction() as tx:
            for e in items:
                for p in chosen:
                    for o in list(wm._index.values(e, p)):
                        if o in members:
                            tx.remove_triple(e, p, o)
            for r in fresh:
                tx.add_triple(*r)
        return fresh
