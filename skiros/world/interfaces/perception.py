"""The perception interface (seed 003 §IV-4): marker and feature geometry per object.

A marker detector asks which markers an object carries, their family, id, size and pose on
the object (:meth:`~skiros.world.interfaces.perception.PerceptionInterface.marker_geometry`), finds the object a detected marker
belongs to (:meth:`~skiros.world.interfaces.perception.PerceptionInterface.marker_owner`), and tells the pose it computed for the
object (:meth:`~skiros.world.interfaces.perception.PerceptionInterface.tell_body_pose`): the object's transform to its parent
changes, so everything it carries moves with it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from skiros.world.errors import UnknownElementError
from skiros.world.interfaces.calls import Interface
from skiros.world.interfaces.generic import pose_json
from skiros.world.interfaces.vocabulary import FIDUCIAL_MARKER, MARKER_FAMILY, MARKER_ID, MARKER_SIZE, SHAPE
from skiros.world.pose import Pose

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel


@dataclass(frozen=True)
class MarkerGeometry:
    """One marker of a body: ``family`` and ``id`` as the detector reports them, the edge
    ``size`` (m) of its square, and its ``pose`` in the body's frame."""

    marker: str
    body: str
    family: str
    id: int
    size: float
    pose: Pose


def markers_of(wm: WorldModel, body: str) -> list[MarkerGeometry]:
    """The markers that are children of ``body``."""
    iri = wm.iri(body)
    result = []
    for child in wm.children_of(iri):
        if wm.is_a(child, FIDUCIAL_MARKER):
            family, number, size = (wm.property(child, p) for p in (MARKER_FAMILY, MARKER_ID, MARKER_SIZE))
            if isinstance(family, str) and isinstance(number, int) and isinstance(size, int | float):
                result.append(MarkerGeometry(child, iri, family, number, float(size), wm.local_pose(child)))
    return sorted(result, key=lambda m: (m.family, m.id))


class PerceptionInterface(Interface):
    """Marker and feature geometry for perception components; their detections told back."""

    name = "perception"

    def marker_geometry(self, body: str) -> list[MarkerGeometry]:
        found = markers_of(self.wm, body)
        self._record(
            "marker_geometry",
            "ask",
            {"body": self.wm.iri(body)},
            (self.wm.iri(body), *(m.marker for m in found)),
            {"results": len(found)},
        )
        return found

    def markers(self, *, scene: str | None = None) -> list[MarkerGeometry]:
        """Every marker (under ``scene``), with the body it belongs to."""
        wm = self.wm
        bodies = sorted({p for m in wm.instances_of(FIDUCIAL_MARKER, scene=scene) if (p := wm.parent_of(m))})
        found = [m for b in bodies for m in markers_of(wm, b)]
        self._record(
            "markers", "ask", {"scene": scene}, [e for m in found for e in (m.body, m.marker)], {"results": len(found)}
        )
        return found

    def marker_owner(self, family: str, marker_id: int) -> MarkerGeometry:
        """The marker of ``family`` with ``marker_id`` and the body that carries it."""
        wm = self.wm
        for m in wm.instances_of(FIDUCIAL_MARKER):
            if wm.property(m, MARKER_ID) == marker_id and wm.property(m, MARKER_FAMILY) == family:
                parent = wm.parent_of(m)
                if parent is not None:
                    geometry = next(g for g in markers_of(wm, parent) if g.marker == m)
                    self._record("marker_owner", "ask", {"family": family, "id": marker_id}, (m, parent))
                    return geometry
        raise UnknownElementError(f"marker {family} #{marker_id}")

    def features(self, body: str) -> list[tuple[str, Pose]]:
        """The feature shapes (``skiros:Shape`` children) of ``body`` with their poses on it."""
        wm = self.wm
        iri = wm.iri(body)
        found = [(c, wm.local_pose(c)) for c in wm.children_of(iri) if wm.is_a(c, SHAPE)]
        self._record("features", "ask", {"body": iri}, (iri, *(f for f, _ in found)), {"results": len(found)})
        return found

    def tell_body_pose(self, body: str, pose: Pose, frame: str) -> None:
        """The detected pose of ``body`` in ``frame`` (a camera's, say) becomes its transform to its parent."""
        wm = self.wm
        iri = wm.iri(body)
        with wm.transaction() as tx:
            tx.set_pose(iri, pose, frame=frame)
        self._record(
            "tell_body_pose",
            "tell",
            {
                "node": iri,
                "pose": pose_json(wm.local_pose(iri)),
                "frame": wm.iri(frame),
            },  # the pose left, and the frame it came in
            (iri,),
        )
