"""Qualitative spatial relations from poses and sizes: on, inside, near, left-of, above, in front of.

Each element is its axis-aligned bounding box in a reference frame (the world root
by default): the box ``sizeX/Y/Z`` centred at the element's frame, rotated into the
reference frame. Elements without a size count as points. The viewpoint convention is
the frame's: x forward (away from the viewer), y left, z up.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

from skiros.world import namespaces as ns
from skiros.world.reasoner import Reasoner

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel

ON_TOP_OF = ns.SKIROS + "onTopOf"
INSIDE_OF = ns.SKIROS + "insideOf"
NEAR = ns.SKIROS + "near"
LEFT_OF = ns.SKIROS + "leftOf"
RIGHT_OF = ns.SKIROS + "rightOf"
ABOVE = ns.SKIROS + "above"
BELOW = ns.SKIROS + "below"
IN_FRONT_OF = ns.SKIROS + "inFrontOf"
BEHIND = ns.SKIROS + "behind"


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: lower and upper corners."""

    low: tuple[float, float, float]
    high: tuple[float, float, float]

    def overlaps_xy(self, other: Box) -> bool:
        return all(self.low[i] < other.high[i] and other.low[i] < self.high[i] for i in (0, 1))

    def distance(self, other: Box) -> float:
        gaps = [max(0.0, other.low[i] - self.high[i], self.low[i] - other.high[i]) for i in range(3)]
        return float(sum(g * g for g in gaps) ** 0.5)


class SpatialReasoner(Reasoner):
    """Computes skiros's qualitative relations; thresholds in metres."""

    name = "spatial"
    predicates = (ON_TOP_OF, INSIDE_OF, NEAR, LEFT_OF, RIGHT_OF, ABOVE, BELOW, IN_FRONT_OF, BEHIND)
    asserted_predicates = (ON_TOP_OF, INSIDE_OF, NEAR, LEFT_OF, ABOVE, IN_FRONT_OF)

    def __init__(
        self, *, contact_tolerance: float = 0.02, near_distance: float = 0.10, frame: str | None = None
    ) -> None:
        self.contact_tolerance = contact_tolerance
        self.near_distance = near_distance
        self.frame = frame

    def box(self, wm: WorldModel, element: str) -> Box:
        """The bounding box of ``element`` in the reasoner's frame."""
        pose = wm.pose_of(element, self.frame)
        half = [0.5 * float(wm.property(element, p, 0.0) or 0.0) for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
        corners = [
            pose.transform_point((sx * half[0], sy * half[1], sz * half[2]))
            for sx, sy, sz in itertools.product((-1, 1), repeat=3)
        ]
        xs, ys, zs = zip(*corners, strict=True)
        return Box((min(xs), min(ys), min(zs)), (max(xs), max(ys), max(zs)))

    def relations(self, wm: WorldModel, subject: str, obj: str) -> list[str]:
        a, b = self.box(wm, subject), self.box(wm, obj)
        tol = self.contact_tolerance
        found: list[str] = []
        inside = all(a.low[i] >= b.low[i] - tol and a.high[i] <= b.high[i] + tol for i in range(3))
        if inside:
            found.append(INSIDE_OF)
        elif a.overlaps_xy(b):
            if abs(a.low[2] - b.high[2]) <= tol:
                found.append(ON_TOP_OF)
            if a.low[2] >= b.high[2] - tol:
                found.append(ABOVE)
            elif a.high[2] <= b.low[2] + tol:
                found.append(BELOW)
        if a.distance(b) <= self.near_distance:
            found.append(NEAR)
        if not inside:
            if a.low[1] >= b.high[1] - tol:
                found.append(LEFT_OF)
            elif a.high[1] <= b.low[1] + tol:
                found.append(RIGHT_OF)
            if a.high[0] <= b.low[0] + tol:
                found.append(IN_FRONT_OF)
            elif a.low[0] >= b.high[0] - tol:
                found.append(BEHIND)
        return found
