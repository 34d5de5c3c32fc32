"""The physical interface (seed 003 §IV-3): collision geometry and mass properties.

:meth:`~skiros.world.interfaces.physical.PhysicalInterface.collision_world` extracts the concrete objects of a scene (or of the
whole state) and their shapes — what a motion planner builds its collision environment from,
so that no planner walks the world model itself. :meth:`~skiros.world.interfaces.physical.PhysicalInterface.mass_properties`
sums the mass and the centre of gravity of a subtree — what an arm's controller needs for the
payload at its end effector.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from skiros.world import namespaces as ns
from skiros.world.interfaces.calls import Interface
from skiros.world.interfaces.vocabulary import MASS, MESH_URI, PHYSICAL_OBJECT, SHAPE, SHAPE_TYPE, VOXEL_URI
from skiros.world.pose import Pose

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel


@dataclass(frozen=True)
class CollisionObject:
    """One shape of a concrete object: ``kind`` box / cylinder / sphere / mesh / voxel, the
    extent of its bounding box ``size`` (x, y, z), centred at ``pose`` in the requested frame;
    ``uri`` the mesh or voxel file when it has one; ``body`` the concrete object it belongs to."""

    name: str
    body: str
    kind: str
    size: tuple[float, float, float]
    pose: Pose
    uri: str | None = None


@dataclass(frozen=True)
class MassProperties:
    """The total ``mass`` (kg) of the bodies of a subtree and their ``center`` of gravity
    (in the subtree root's frame); ``bodies`` how many carried a mass."""

    mass: float
    center: tuple[float, float, float]
    bodies: int


def _size(wm: WorldModel, e: str) -> tuple[float, float, float] | None:
    values = [wm.property(e, p) for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
    if all(isinstance(v, int | float) and v > 0 for v in values):
        return (float(values[0]), float(values[1]), float(values[2]))  # type: ignore[arg-type]
    return None


def collision_objects(
    wm: WorldModel, *, scene: str | None = None, frame: str | None = None, exclude: Iterable[str] = ()
) -> tuple[list[CollisionObject], int]:
    """The collision objects of the concrete objects under ``scene`` (default: the whole state),
    posed in ``frame`` (default: the world root); and how many nodes were searched.

    A concrete object's ``skiros:Shape`` children are its geometry; one without shapes but with
    a size is its own box. The subtrees of ``exclude`` (the robot itself, say) are left out.
    """
    root = wm.iri(scene) if scene else wm.root
    if root is None:
        return [], 0
    skip = {wm.iri(e) for e in exclude}
    base = wm.pose_of(frame).inverse() if frame else None
    found: list[CollisionObject] = []
    searched = 0
    stack = [root]
    children, is_a = wm.children_of, wm.is_a
    while stack:
        node = stack.pop()
        searched += 1
        if node in skip:
            continue
        kids = children(node)
        stack.extend(reversed(kids))
        if not is_a(node, PHYSICAL_OBJECT):
            continue
        shapes = [k for k in kids if is_a(k, SHAPE)]
        targets = shapes if shapes else [node]
        for target in targets:
            size = _size(wm, target)
            if size is None:
                continue
            pose = wm.pose_of(target)
            if base is not None:
                pose = base * pose
            kind = wm.property(target, SHAPE_TYPE)
            uri = wm.property(target, MESH_URI) or wm.property(target, VOXEL_URI)
            found.append(
                CollisionObject(
                    wm.ns.compact(target), node, str(kind or "box"), size, pose, None if uri is None else str(uri)
                )
            )
    return found, searched


def mass_properties(wm: WorldModel, root: str, *, include_root: bool = False) -> MassProperties:
    """The total mass and centre of gravity of the bodies below ``root`` (and ``root`` itself
    when ``include_root``), in ``root``'s frame. A body's mass sits at its frame origin."""
    top = wm.iri(root)
    nodes = ([top] if include_root else []) + wm.descendants(top)
    total, moment, bodies = 0.0, [0.0, 0.0, 0.0], 0
    for e in nodes:
        mass = wm.property(e, MASS)
        if not isinstance(mass, int | float) or isinstance(mass, bool) or mass <= 0:
            continue
        x, y, z = wm.pose_of(e, top).position
        total += mass
        moment[0] += mass * x
        moment[1] += mass * y
        moment[2] += mass * z
        bodies += 1
    if total == 0.0:
        return MassProperties(0.0, (0.0, 0.0, 0.0), 0)
    return MassProperties(total, (moment[0] / total, moment[1] / total, moment[2] / total), bodies)


class PhysicalInterface(Interface):
    """Collision worlds for motion planners, mass properties for controllers."""

    name = "physical"

    def collision_world(
        self, *, scene: str | None = None, frame: str | None = None, exclude: Iterable[str] = ()
    ) -> list[CollisionObject]:
        """See :func:`~skiros.world.interfaces.physical.collision_objects`; logs how many nodes the scene and the state hold."""
        skip = list(exclude)
        found, searched = collision_objects(self.wm, scene=scene, frame=frame, exclude=skip)
        self._record(
            "collision_world",
            "ask",
            {"scene": scene, "frame": frame, "exclude": skip},
            sorted({o.body for o in found}),
            facts={"searched_nodes": searched, "state_nodes": len(self.wm), "objects": len(found)},
        )
        return found

    def mass_properties(self, root: str, *, include_root: bool = False) -> MassProperties:
        result = mass_properties(self.wm, root, include_root=include_root)
        self._record(
            "mass_properties", "ask", {"root": self.wm.iri(root), "include_root": include_root}, (self.wm.iri(root),)
        )
        return result
