"""Ground truth of the simulation, for tests and benchmarks only.

Skills and primitives never call this (they see the world through the world model and the
devices' sensors); a benchmark scores their results with it: where a part really is, what
touches what, whether a part lies inside a compartment.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from devices.sim.world import SimWorld, _size
from skiros.world.pose import Pose


@dataclass(frozen=True)
class Contact:
    """One contact point between two simulated elements (or robot links)."""

    a: str
    b: str
    position: tuple[float, float, float]
    depth: float  # negative when penetrating (m)
    normal_force: float  # N


def _name(world: SimWorld, body: int) -> str:
    element = world.element_of(body)
    return element if element is not None else f"body:{body}"


def true_pose(world: SimWorld, element: str) -> Pose:
    """The simulated (true) world pose of an element's body."""
    return world.body_pose(world.body_of(element))


def true_poses(world: SimWorld) -> dict[str, Pose]:
    """Element IRI → true world pose of every simulated element."""
    return {e: world.body_pose(b) for e, b in world.bodies().items()}


def contacts(world: SimWorld, a: str, b: str | None = None) -> list[Contact]:
    """Contact points of element ``a`` (with ``b`` only, when given) after the last step."""
    body_a = world.body_of(a)
    kwargs = {"bodyA": body_a} if b is None else {"bodyA": body_a, "bodyB": world.body_of(b)}
    return [
        Contact(_name(world, c[1]), _name(world, c[2]), tuple(c[5]), float(c[8]), float(c[9]))
        for c in world.bc.getContactPoints(**kwargs)
    ]


def in_contact(world: SimWorld, a: str, b: str) -> bool:
    return bool(contacts(world, a, b))


def touching_links(world: SimWorld, robot_element: str, element: str) -> set[str]:
    """Names of the robot links that touch ``element`` (e.g. both finger links of a grasp)."""
    robot, body = world.body_of(robot_element), world.body_of(element)
    names = {
        world.bc.getJointInfo(robot, i)[0]: world.bc.getJointInfo(robot, i)[12].decode()
        for i in range(world.bc.getNumJoints(robot))
    }
    return {names.get(c[3], "base") for c in world.bc.getContactPoints(bodyA=robot, bodyB=body)}


def is_inside(world: SimWorld, part: str, container: str, *, tolerance: float = 0.005) -> bool:
    """True if the part's bounding box (its size, at its true pose) lies within the container's
    (its size, at its true pose) up to ``tolerance`` in x and y, with its centre between the
    container's floor and rim. Geometry only: no world-model relation is consulted."""
    wm = world.wm
    part_size, box_size = _size(wm, wm.iri(part)), _size(wm, wm.iri(container))
    if part_size is None or box_size is None:
        raise ValueError(f"{part} and {container} need sizes to test containment")
    local = true_pose(world, container).inverse() * true_pose(world, part)
    hx, hy, hz = (s / 2 for s in box_size)
    for corner in itertools.product(*((-s / 2, s / 2) for s in part_size)):
        x, y, _ = local.transform_point(corner)  # type: ignore[arg-type]
        if abs(x) > hx + tolerance or abs(y) > hy + tolerance:
            return False
    return -hz - tolerance <= local.position[2] <= hz + tolerance


def containing(world: SimWorld, part: str, containers: list[str], *, tolerance: float = 0.005) -> str | None:
    """The first of ``containers`` the part lies inside, or None."""
    return next((c for c in containers if is_inside(world, part, c, tolerance=tolerance)), None)
