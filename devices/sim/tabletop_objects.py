"""The tabletop's real objects (seed 004): their true shapes and the physics nobody tells the robot.

Each object is a :class:`~skiros.device.physics_sandbox.BodySpec` — a compound of convex
primitives with a mass, friction and restitution. These are the *world's* values: hollow rubber
cubes that weigh a shell's few grams and bounce, a soft basket that swallows a drop, a glossy cup;
:func:`devices.sim.tabletop_objects.draw` varies their sizes and bounce per trial
(:data:`devices.sim.tabletop_objects.VARIATION`). The robot
never reads them; it guesses its own from a material table (``primitives.perception.materials``)
and its own mesh library, so its twin is never exact — the gap the experiment is about.

Frames: every object's frame sits at the centre of its bounding box, z up when it stands as
made (the cup's opening along +z, the basket's and box's top at +z, the banana's arc in the
x–y plane).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from skiros.device.physics_sandbox import BodySpec, ShapePart
from skiros.world.pose import Pose

YELLOW = (0.95, 0.82, 0.18, 1.0)
CUBE_YELLOW = (0.97, 0.74, 0.06, 1.0)
GREEN = (0.16, 0.72, 0.22, 1.0)
BLUE = (0.12, 0.3, 0.85, 1.0)
CUP_INSIDE = (0.62, 0.74, 0.95, 1.0)
RED = (0.78, 0.14, 0.14, 1.0)
WOOD = (0.62, 0.43, 0.22, 1.0)
TABLE = (0.82, 0.82, 0.8, 1.0)


@dataclass(frozen=True)
class TrueObject:
    """An object as it is: its body and its bounding-box size (as made, object frame)."""

    spec: BodySpec
    size: tuple[float, float, float]


def _about_y(angle: float) -> tuple[float, float, float, float]:
    return (0.0, math.sin(angle / 2), 0.0, math.cos(angle / 2))


def _about_z(angle: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2))


def banana(pose: Pose, *, length: float = 0.2, bend: float = math.radians(95), thickness: float = 0.036) -> TrueObject:
    """A curved, tapered capsule chain: ``length`` along an arc bent by ``bend``, ``thickness``
    thick in the middle (20 cm, 95°, 3.6 cm as made by default)."""
    n = 9
    radius, span = length / bend, bend
    parts = []
    pts = []
    for i in range(n):
        a = -span / 2 + span * (i + 0.5) / n
        x, y = radius * math.sin(a), radius * (1 - math.cos(a))
        pts.append((x, y))
    ys = [y for _, y in pts]
    y_mid = (max(ys) + min(ys)) / 2
    seg = 2 * radius * math.sin(span / n / 2)
    for i, (x, y) in enumerate(pts):
        a = -span / 2 + span * (i + 0.5) / n
        taper = 1.0 - 0.45 * abs(i - (n - 1) / 2) / ((n - 1) / 2)
        r = thickness / 2 * taper
        # a capsule's axis is its z: turn it to lie along the arc's tangent (x rotated by a)
        q_tangent = _about_z(a)
        q_lie = _about_y(math.pi / 2)
        q = Pose((0, 0, 0), q_tangent) * Pose((0, 0, 0), q_lie)
        parts.append(ShapePart("capsule", (r, seg * 0.9), Pose((x, y - y_mid, 0.0), q.orientation), YELLOW))
    spec = BodySpec("banana", tuple(parts), pose, mass=0.15 * length / 0.2, friction=0.8, restitution=0.1)
    ends = 2 * thickness / 2 * 0.55  # the tapered tips stick out beyond the end capsules' centres
    size = (
        max(x for x, _ in pts) - min(x for x, _ in pts) + seg * 0.9 + ends,
        max(ys) - min(ys) + thickness,
        thickness,
    )
    return TrueObject(spec, size)


def basket(pose: Pose, *, size: tuple[float, float, float] = (0.26, 0.2, 0.1)) -> TrueObject:
    """An open basket (26 × 20 × 10 cm as made) with 6 mm walls; soft: it swallows a drop."""
    sx, sy, sz, t = size[0] / 2, size[1] / 2, size[2] / 2, 0.003
    parts = (
        ShapePart("box", (sx, sy, t), Pose((0, 0, -sz + t)), RED),
        ShapePart("box", (t, sy, sz), Pose((sx - t, 0, 0)), RED),
        ShapePart("box", (t, sy, sz), Pose((-sx + t, 0, 0)), RED),
        ShapePart("box", (sx - 2 * t, t, sz), Pose((0, sy - t, 0)), RED),
        ShapePart("box", (sx - 2 * t, t, sz), Pose((0, -sy + t, 0)), RED),
    )
    spec = BodySpec("basket", parts, pose, mass=0.35, friction=1.0, restitution=0.0, rolling_friction=0.01)
    return TrueObject(spec, (2 * sx, 2 * sy, 2 * sz))


def cube(
    name: str,
    pose: Pose,
    colour: tuple[float, float, float, float],
    *,
    edge: float = 0.05,
    restitution: float = 0.7,
) -> TrueObject:
    """A hollow rubber cube (5 cm as made): a shell's mass (12 g at 5 cm, growing with its area),
    and it bounces (restitution 0.7 as made)."""
    h = edge / 2
    mass = 0.012 * (edge / 0.05) ** 2
    spec = BodySpec(name, (ShapePart("box", (h, h, h), Pose.identity(), colour),), pose, mass, 0.9, restitution)
    return TrueObject(spec, (2 * h, 2 * h, 2 * h))


def cup(pose: Pose, *, radius: float = 0.037, height: float = 0.09) -> TrueObject:
    """A glossy cup (9 cm tall, 7.4 cm across as made), opening along +z; its inside is a lighter blue."""
    r, h, t, n = radius, height / 2, 0.004, 14
    seg = 2 * r * math.tan(math.pi / n) + 0.002
    parts = []
    for i in range(n):
        a = 2 * math.pi * i / n
        parts.append(
            ShapePart(
                "box",
                (t / 2, seg / 2, h),
                Pose((math.cos(a) * (r - t / 2), math.sin(a) * (r - t / 2), 0.0), _about_z(a)),
                BLUE,
            )
        )
    # the floor in two layers: blue underneath, the inside colour above (seen through the opening)
    parts.append(ShapePart("cylinder", (r - t / 2, 0.004), Pose((0, 0, -h + 0.002)), BLUE))
    parts.append(ShapePart("cylinder", (r - t, 0.002), Pose((0, 0, -h + 0.005)), CUP_INSIDE))
    spec = BodySpec("blue_cup", tuple(parts), pose, mass=0.09, friction=0.4, restitution=0.25)
    return TrueObject(spec, (2 * r, 2 * r, 2 * h))


def wooden_box(pose: Pose, *, size: tuple[float, float, float] = (0.14, 0.14, 0.07)) -> TrueObject:
    """A closed wooden box (14 × 14 × 7 cm, 450 g as made; the mass grows with its volume)."""
    half = (size[0] / 2, size[1] / 2, size[2] / 2)
    mass = 0.45 * (size[0] * size[1] * size[2]) / (0.14 * 0.14 * 0.07)
    spec = BodySpec("wooden_box", (ShapePart("box", half, Pose.identity(), WOOD),), pose, mass, 0.7, 0.05)
    return TrueObject(spec, (size[0], size[1], size[2]))


#: how the objects of one trial vary from the ones as made (seed 004 works with objects it has never
#: seen: the scenes vary in the objects' sizes and bounce, as real bananas, baskets and cubes do).
#: name → {parameter: (low, high)}, drawn uniformly per trial.
VARIATION: dict[str, dict[str, tuple[float, float]]] = {
    # bananas from short to long: a long one fits the basket only along its length
    "banana": {"length": (0.17, 0.25), "bend": (math.radians(80), math.radians(110)), "thickness": (0.032, 0.04)},
    # within the ±8 % the robot's mesh library allows for its generic basket
    "basket": {"x": (0.24, 0.28), "y": (0.185, 0.215), "z": (0.09, 0.11)},
    # cubes of different sizes (the thesis' two cubes differ), hollow rubber that bounces more or less
    "green_cube": {"edge": (0.04, 0.065), "restitution": (0.55, 0.8)},
    "yellow_cube": {"edge": (0.04, 0.065), "restitution": (0.55, 0.8)},
    "blue_cup": {"radius": (0.034, 0.04), "height": (0.083, 0.097)},
    "wooden_box": {"x": (0.13, 0.15), "y": (0.13, 0.15), "z": (0.065, 0.075)},
}


def draw(name: str, rng: np.random.Generator | None = None) -> TrueObject:
    """The object ``name`` of one trial at the origin: its parameters drawn from :data:`VARIATION`
    with ``rng``, or as made when ``rng`` is None."""
    if rng is None:
        return make(name, Pose.identity())
    v = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in VARIATION[name].items()}
    origin = Pose.identity()
    if name == "banana":
        return banana(origin, length=v["length"], bend=v["bend"], thickness=v["thickness"])
    if name == "basket":
        return basket(origin, size=(v["x"], v["y"], v["z"]))
    if name in ("green_cube", "yellow_cube"):
        colour = GREEN if name == "green_cube" else CUBE_YELLOW
        return cube(name, origin, colour, edge=v["edge"], restitution=v["restitution"])
    if name == "blue_cup":
        return cup(origin, radius=v["radius"], height=v["height"])
    return wooden_box(origin, size=(v["x"], v["y"], v["z"]))


def placed(obj: TrueObject, x: float, y: float, yaw: float, table_z: float, flip: bool = False) -> TrueObject:
    """``obj`` resting on the table at (x, y) turned ``yaw``: upright, except the cup, which has
    fallen on its side (its opening towards +x of its yaw, or −x when ``flip``)."""
    if obj.spec.name == "blue_cup":
        lie = Pose((0, 0, 0), _about_y(math.pi / 2 if not flip else -math.pi / 2))
        pose = Pose((x, y, table_z + obj.size[0] / 2 + 0.0005), _about_z(yaw)) * lie
    else:
        pose = Pose((x, y, table_z + obj.size[2] / 2 + 0.0005), _about_z(yaw))
    return TrueObject(replace(obj.spec, pose=pose), obj.size)


def make(name: str, pose: Pose) -> TrueObject:
    """The true object called ``name`` at ``pose``."""
    if name == "banana":
        return banana(pose)
    if name == "basket":
        return basket(pose)
    if name == "green_cube":
        return cube(name, pose, GREEN)
    if name == "yellow_cube":
        return cube(name, pose, CUBE_YELLOW)
    if name == "blue_cup":
        return cup(pose)
    if name == "wooden_box":
        return wooden_box(pose)
    raise KeyError(f"no tabletop object '{name}' (objects: {', '.join(OBJECTS)})")


#: every object of the scenes, and the radius (m) each keeps free around it on the table
OBJECTS = {
    "banana": 0.11,
    "basket": 0.165,
    "green_cube": 0.045,
    "yellow_cube": 0.045,
    "blue_cup": 0.06,
    "wooden_box": 0.1,
}


def footprint_radius(name: str) -> float:
    return OBJECTS[name]


def table_spec(centre: tuple[float, float, float], half: tuple[float, float, float]) -> BodySpec:
    """The static table."""
    return BodySpec("table", (ShapePart("box", half, Pose.identity(), TABLE),), Pose(centre), 0.0, 0.8, 0.0)


def random_layout(
    rng: np.random.Generator, region: tuple[float, float, float, float], names: tuple[str, ...] = tuple(OBJECTS)
) -> dict[str, tuple[float, float, float, bool]]:
    """Non-overlapping (x, y, yaw, flip) for ``names`` in ``region`` (x0, x1, y0, y1), by rejection."""
    for _ in range(200):
        placed: dict[str, tuple[float, float, float, bool]] = {}
        for name in names:
            r = footprint_radius(name)
            for _ in range(200):
                x = rng.uniform(region[0] + r * 0.6, region[1] - r * 0.6)
                y = rng.uniform(region[2] + r * 0.6, region[3] - r * 0.6)
                if all(
                    math.hypot(x - px, y - py) > r + footprint_radius(o) + 0.02 for o, (px, py, _, _) in placed.items()
                ):
                    placed[name] = (x, y, float(rng.uniform(-math.pi, math.pi)), bool(rng.random() < 0.5))
                    break
            else:
                break
        if len(placed) == len(names):
            return placed
    raise RuntimeError(f"could not place {len(names)} objects in region {region}")


__all__ = ["OBJECTS", "VARIATION", "TrueObject", "draw", "make", "placed", "random_layout", "table_spec"]
