"""Hypotheses as world-model elements (seed 000, §IV-F and Fig. 6).

A hypothesis is one interpretation of a set of measurements: each of its
``skiros:Association`` help-elements links a measurement (``associatedMeasurement``)
to a model object (``associatedObject``) *under* it (``underHypothesis``). A
hypothesis names the model objects it is about (``hypothesisAbout``, the prediction
set), and hypotheses that exclude each other are linked by ``alternativeOf``. So
"what is detected under H", "what is missing under H" and "what are H's
alternatives" are plain graph queries, and resolving H is one transaction.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING

from skiros.world import namespaces as ns
from skiros.world.transaction import Transaction

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel

OPEN, ACCEPTED, REJECTED = "open", "accepted", "rejected"


class Hypotheses:
    """The hypothesis interface of one world model (``wm.hypotheses``)."""

    def __init__(self, wm: WorldModel) -> None:
        self._wm = wm

    # -- tell -------------------------------------------------------------------------
    def create(
        self,
        associations: Mapping[str, str] | Iterable[tuple[str, str]],
        *,
        about: Iterable[str] = (),
        alternatives: Iterable[str] = (),
        confidence: float | None = None,
        label: str | None = None,
    ) -> str:
        """Add a hypothesis associating measurements to model objects; return its id.

        ``associations`` maps measurement -> model object; ``about`` is the prediction set
        (the model objects the hypothesis explains, detected or not); ``alternatives`` are
        hypotheses that exclude this one.
        """
        pairs = list(associations.items()) if isinstance(associations, Mapping) else list(associations)
        wm = self._wm
        with wm.transaction() as tx:
            h = tx.add_element(ns.HYPOTHESIS, label=label)
            tx.set_property(h, ns.HYPOTHESIS_STATE, OPEN)
            if confidence is not None:
                tx.set_property(h, ns.CONFIDENCE, float(confidence))
            for measurement, obj in pairs:
                a = tx.add_element(ns.ASSOCIATION)
                tx.relate(a, ns.ASSOCIATED_MEASUREMENT, measurement)
                tx.relate(a, ns.ASSOCIATED_OBJECT, obj)
                tx.relate(a, ns.UNDER_HYPOTHESIS, h)
            for obj in {wm.iri(o): None for o in [*about, *(o for _, o in pairs)]}:
                tx.relate(h, ns.HYPOTHESIS_ABOUT, obj)
            for other in alternatives:
                tx.relate(h, ns.ALTERNATIVE_OF, other)
        return h

    def create_alternatives(
        self,
        hypotheses: Iterable[Mapping[str, str]],
        *,
        about: Iterable[str] = (),
        confidences: Iterable[float] | None = None,
    ) -> list[str]:
        """Add several mutually exclusive hypotheses over the same prediction set in one transaction."""
        about = list(about)
        scores = list(confidences) if confidences is not None else None
        created: list[str] = []
        with self._wm.transaction():
            for i, associations in enumerate(hypotheses):
                created.append(
                    self.create(
                        associations, about=about, alternatives=created, confidence=scores[i] if scores else None
                    )
                )
        return created

    def resolve(self, hypothesis: str, *, update_poses: bool = False) -> None:
        """Believe ``hypothesis``: anchor its measurements to their objects (``measurementOf``),
        remove its alternatives, and mark it accepted — all in one transaction.

        With ``update_poses`` each anchored object takes its measurement's world pose.
        """
        wm = self._wm
        h = wm._require(hypothesis)
        with wm.transaction() as tx:
            for measurement, obj in self.associations(h):
                tx.relate(measurement, ns.MEASUREMENT_OF, obj)
                if update_poses and wm.is_spatial(obj) and wm.is_spatial(measurement):
                    tx.set_pose(obj, wm.pose_of(measurement), frame=wm.root)
            for alternative in self.alternatives_of(h):
                self._remove(tx, alternative)
            for a in self._association_elements(h):
                tx.remove_element(a)
            tx.set_property(h, ns.HYPOTHESIS_STATE, ACCEPTED)

    def reject(self, hypothesis: str) -> None:
        """Remove a hypothesis and its associations (the measurements stay)."""
        with self._wm.transaction() as tx:
            self._remove(tx, self._wm._require(hypothesis))

    def _remove(self, tx: Transaction, h: str) -> None:
        for a in self._association_elements(h):
            tx.remove_element(a)
        tx.remove_element(h)

    # -- ask --------------------------------------------------------------------------
    def all(self, state: str | None = None) -> list[str]:
        """Every hypothesis, or those in ``state`` (open / accepted)."""
        hs = self._wm.instances_of(ns.HYPOTHESIS)
        return hs if state is None else [h for h in hs if self._wm.property(h, ns.HYPOTHESIS_STATE) == state]

    def _association_elements(self, h: str) -> list[str]:
        return self._wm.related_to(ns.UNDER_HYPOTHESIS, h)

    def associations(self, hypothesis: str) -> list[tuple[str, str]]:
        """(measurement, model object) pairs under ``hypothesis``."""
        wm = self._wm
        index = wm._index
        pairs = []
        for a in self._association_elements(wm.iri(hypothesis)):
            m = index.first(a, ns.ASSOCIATED_MEASUREMENT)
            o = index.first(a, ns.ASSOCIATED_OBJECT)
            if isinstance(m, str) and isinstance(o, str):  # IRIs: both are object properties
                pairs.append((m, o))
        return pairs

    def detected_under(self, hypothesis: str) -> list[str]:
        """Model objects that some measurement is associated to under ``hypothesis``."""
        return list({o: None for _, o in self.associations(hypothesis)})

    def missing_under(self, hypothesis: str) -> list[str]:
        """Model objects the hypothesis is about that no measurement explains under it."""
        detected = set(self.detected_under(hypothesis))
        return [o for o in self._wm.related(hypothesis, ns.HYPOTHESIS_ABOUT) if o not in detected]

    def measurements_under(self, hypothesis: str) -> list[str]:
        return list({m: None for m, _ in self.associations(hypothesis)})

    def alternatives_of(self, hypothesis: str) -> list[str]:
        """Hypotheses that exclude ``hypothesis`` (if it is true, they are false)."""
        return self._wm.related(hypothesis, ns.ALTERNATIVE_OF)

    def hypotheses_of(self, measurement: str) -> list[str]:
        """Hypotheses under which ``measurement`` is associated to something."""
        wm = self._wm
        result: dict[str, None] = {}
        for a in wm.related_to(ns.ASSOCIATED_MEASUREMENT, measurement):
            for h in wm._index.objects(a, ns.UNDER_HYPOTHESIS):
                result.setdefault(h, None)
        return list(result)
