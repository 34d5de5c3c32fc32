"""Parts the robot does not know about: a randomized pallet load that only the simulator has.

In the kitting experiment (seed 002 §V-A) the robot's world model knows the pallet and the
kitting box, not the parts: it has to find them. :func:`load_pallet` puts bodies of part
templates (``kit:alternator_model`` …: mesh, size, mass from the ontology) on a pallet in
rows at random offsets and yaws, lets them settle, and returns their ground truth.
These bodies are *unmodeled*: the sync with the world model leaves them alone, and the parts
a skill creates from perception (``skiros:fromPerception true``) get no body of their own —
the simulator already has the real one. Ground truth is for scoring and for the harness's
"operator" (who removes a wrong part, or empties a full kit), never for skills.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from devices.sim.world import PART, SimModelError, SimWorld, to_bullet
from skiros.world import namespaces as ns
from skiros.world.pose import Pose

SKIROS = ns.SKIROS
#: the smallest gap (m) between the footprints of two loaded parts
MIN_GAP = 0.025
#: colour of every loaded part (wrong ones look the same: verification is by shape)
PART_COLOR = (0.72, 0.72, 0.75, 1.0)


@dataclass(frozen=True)
class LoadItem:
    """``count`` parts of a template (a ``skiros:fromTemplate`` individual, e.g.
    ``kit:alternator_model``); ``right``: what the order asks for (scoring only)."""

    template: str
    count: int = 1
    right: bool = True


@dataclass
class TruthPart:
    """One simulated part: its name, template, class, body, size and whether it is a right one."""

    name: str
    template: str
    part_class: str
    body: int
    size: tuple[float, float, float]
    right: bool
    removed: bool = False


def template_values(world: SimWorld, template: str) -> dict[str, object]:
    """The data properties (and the rdf:type) of a template individual, by predicate IRI."""
    wm = world.wm
    iri = wm.iri(template)
    onto = wm.ontology
    if iri not in onto.individual_types:
        raise SimModelError(f"unknown part template {template} (no individual of that name in the ontology)")
    values: dict[str, object] = {"type": onto.most_specific(onto.individual_types[iri])[0]}
    for pred, obj, _ in onto.individual_statements(iri):
        values.setdefault(pred, obj)
    return values


def _template_body(world: SimWorld, template: str, pose: Pose) -> tuple[int, tuple[float, float, float], str]:
    values = template_values(world, template)
    try:
        size = tuple(float(values[k]) for k in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z))  # type: ignore[arg-type]
    except KeyError:
        raise SimModelError(f"part template {template} has no skiros:sizeX/Y/Z") from None
    mass = float(values.get(SKIROS + "mass", 1.0))  # type: ignore[arg-type]
    bc = world.bc
    mesh = values.get(SKIROS + "meshUri")
    if mesh:
        path = world.resolve_mesh(str(mesh), template)
        col = world.mesh_collision_shape(path)
        vis = bc.createVisualShape(p.GEOM_MESH, fileName=str(path), rgbaColor=PART_COLOR)
    else:
        half = [s / 2 for s in size]
        col = bc.createCollisionShape(p.GEOM_BOX, halfExtents=half)
        vis = bc.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=PART_COLOR)
    body = bc.createMultiBody(mass, col, vis, *to_bullet(pose))
    bc.changeDynamics(body, -1, lateralFriction=1.0, spinningFriction=0.01, rollingFriction=0.0)
    part_class = str(values.get("type", PART))
    return body, size, part_class  # type: ignore[return-value]


def load_pallet(
    world: SimWorld,
    pallet: str,
    items: Sequence[LoadItem],
    *,
    rng: np.random.Generator | None = None,
    margin: tuple[float, float] = (0.2, 0.13),
    yaw_range: float = math.radians(10.0),
    settle: float = 0.5,
) -> list[TruthPart]:
    """Put the parts of ``items`` on the top of ``pallet`` (a world-model element with a size),
    in rows as on a real pallet: the top shrunk by ``margin`` (x, y) is cut into a grid of
    cells with room for every part, the parts go into randomly chosen cells at a random
    offset inside their cell and a random yaw within ±``yaw_range`` of the pallet's, resting
    on their flat side; then ``settle`` simulated seconds pass. Raises :class:`~devices.sim.robot.SimModelError`
    when they do not fit."""
    wm = world.wm
    rng = rng if rng is not None else world.rng
    pallet = wm.iri(pallet)
    pallet_size = [wm.property(pallet, k) for k in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
    if any(not isinstance(v, int | float) for v in pallet_size):
        raise SimModelError(f"{wm.ns.compact(pallet)} has no size: cannot load parts on it")
    sx, sy, sz = (float(v) for v in pallet_size)  # type: ignore[arg-type]
    top = wm.pose_of(pallet) * Pose((0.0, 0.0, sz / 2))
    order = [item for item in items for _ in range(item.count)]
    sizes = {}
    for item in items:
        values = template_values(world, item.template)
        sizes[item.template] = tuple(float(values[k]) for k in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z))  # type: ignore[arg-type]
    # the largest footprint at the largest yaw decides the cell size
    c, s_ = math.cos(yaw_range), math.sin(yaw_range)
    foot_x = max(a * c + b * s_ for a, b, _ in sizes.values())
    foot_y = max(a * s_ + b * c for a, b, _ in sizes.values())
    region_x, region_y = sx - 2 * margin[0], sy - 2 * margin[1]
    cols, rows = max(1, int(region_x // (foot_x + MIN_GAP))), max(1, int(region_y // (foot_y + MIN_GAP)))
    if cols * rows < len(order):
        raise SimModelError(
            f"{len(order)} parts do not fit on {wm.ns.compact(pallet)} ({sx:g} × {sy:g} m, margin {margin[0]:g} / "
            f"{margin[1]:g} m: room for {cols} × {rows})"
        )
    cell_x, cell_y = region_x / cols, region_y / rows
    cells = rng.permutation(cols * rows)[: len(order)]
    truth: list[TruthPart] = []
    for item, cell in zip((order[int(i)] for i in rng.permutation(len(order))), cells, strict=True):
        size = sizes[item.template]
        col, row = int(cell) % cols, int(cell) // cols
        slack_x, slack_y = max(0.0, (cell_x - foot_x - MIN_GAP) / 2), max(0.0, (cell_y - foot_y - MIN_GAP) / 2)
        x = -region_x / 2 + (col + 0.5) * cell_x + float(rng.uniform(-slack_x, slack_x))
        y = -region_y / 2 + (row + 0.5) * cell_y + float(rng.uniform(-slack_y, slack_y))
        yaw = float(rng.uniform(-yaw_range, yaw_range))
        pose = top * Pose.from_xyz_rpy(x, y, size[2] / 2 + 0.002, yaw=yaw)
        body, size, part_class = _template_body(world, item.template, pose)
        name = f"{wm.ns.compact(item.template).split(':')[-1].removesuffix('_model')}_{len(truth) + 1}"
        truth.append(TruthPart(name, wm.iri(item.template), part_class, body, size, item.right))
    world.unmodeled.update({t.name: t.body for t in truth})
    world.step(max(1, round(settle / world.time_step)))
    return truth


def true_part_pose(world: SimWorld, part: TruthPart) -> Pose:
    """Where a loaded part really is (world frame)."""
    return world.body_pose(part.body)


def remove_part(world: SimWorld, part: TruthPart) -> None:
    """Take a loaded part out of the simulation (an operator lifting it off the pallet or out of the kit)."""
    if part.removed:
        return
    world.bc.removeBody(part.body)
    world.unmodeled.pop(part.name, None)
    part.removed = True


def nearest_part(world: SimWorld, parts: Iterable[TruthPart], position: Sequence[float]) -> TruthPart | None:
    """The loaded part (not removed) whose true centre is nearest to ``position``."""
    best, best_d = None, math.inf
    for part in parts:
        if part.removed:
            continue
        d = float(np.linalg.norm(np.asarray(true_part_pose(world, part).position) - np.asarray(position)))
        if d < best_d:
            best, best_d = part, d
    return best


def part_inside(world: SimWorld, part: TruthPart, container: str, *, tolerance: float = 0.01) -> bool:
    """True if the loaded part's box (true pose) lies within the container's box in x and y,
    its centre between the container's floor and rim (geometry only)."""
    wm = world.wm
    c = wm.iri(container)
    box = [wm.property(c, k) for k in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
    if any(not isinstance(v, int | float) for v in box):
        raise ValueError(f"{container} has no size")
    hx, hy, hz = (float(v) / 2 for v in box)  # type: ignore[arg-type]
    local = wm.pose_of(c).inverse() * true_part_pose(world, part)
    for corner in np.array(np.meshgrid(*[(-s / 2, s / 2) for s in part.size])).T.reshape(-1, 3):
        x, y, _ = local.transform_point(tuple(float(v) for v in corner))  # type: ignore[arg-type]
        if abs(x) > hx + tolerance or abs(y) > hy + tolerance:
            return False
    return -hz - tolerance <= local.position[2] <= hz + part.size[2] / 2 + tolerance


def on_pallet(world: SimWorld, parts: Iterable[TruthPart], pallet: str) -> list[TruthPart]:
    """The loaded parts (not removed) whose centre is above the pallet's top, within its outline."""
    wm = world.wm
    iri = wm.iri(pallet)
    sx, sy, sz = (float(wm.property(iri, k)) for k in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z))  # type: ignore[arg-type]
    inv = wm.pose_of(iri).inverse()
    out = []
    for part in parts:
        if part.removed:
            continue
        x, y, z = (inv * true_part_pose(world, part)).position
        if abs(x) <= sx / 2 and abs(y) <= sy / 2 and sz / 2 - 0.01 <= z <= sz / 2 + 0.3:
            out.append(part)
    return out


__all__ = [
    "LoadItem",
    "TruthPart",
    "load_pallet",
    "nearest_part",
    "on_pallet",
    "part_inside",
    "remove_part",
    "template_values",
    "true_part_pose",
]
