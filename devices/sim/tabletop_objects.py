"""The tabletop's real objects (seed 004): their true shapes and the physics nobody tells the robot.

Each object is a :class:`~skiros.device.physics_sandbox.BodySpec` — a compound of convex
primitives with a mass, friction and restitution. These are the *world's* values: hollow rubber
cubes that weigh 12 g and bounce, a soft basket that swallows a drop, a glossy cup. The robot
never reads them; it guesses its own from a material table (``primitives.perception.materials``)
and its own mesh library, so its twin is never exact — the gap the experiment is about.

Frames: every object's frame sits at the centre of its bounding box, z up when it stands as
made (the cup's opening along +z, the basket's and box's top at +z, the banana's arc in the
x–y plane).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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


def banana(pose: Pose) -> TrueObject:
    """A curved, tapered capsule chain: 20 cm along an arc of radius 12 cm, 3.6 cm thick."""
    radius, span, n = 0.12, math.radians(95), 9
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
        r = 0.018 * taper
        # a capsule's axis is its z: turn it to lie along the arc's tangent (x rotated by a)
        q_tangent = _about_z(a)
        q_lie = _about_y(math.pi / 2)
        q = Pose((0, 0, 0), q_tangent) * Pose((0, 0, 0), q_lie)
        parts.append(ShapePart("capsule", (r, seg * 0.9), Pose((x, y - y_mid, 0.0), q.orientation), YELLOW))
    spec = BodySpec("banana", tuple(parts), pose, mass=0.15, friction=0.8, restitution=0.1)
    return TrueObject(spec, (0.21, max(ys) - min(ys) + 0.036, 0.036))


def basket(pose: Pose) -> TrueObject:
    """An open basket 26 × 20 × 10 cm with 6 mm walls; soft: it swallows a drop."""
    sx, sy, sz, t = 0.13, 0.10, 0.05, 0.003
    parts = (
        ShapePart("box", (sx, sy, t), Pose((0, 0, -sz + t)), RED),
        ShapePart("box", (t, sy, sz), Pose((sx - t, 0, 0)), RED),
        ShapePart("box", (t, sy, sz), Pose((-sx + t, 0, 0)), RED),
        ShapePart("box", (sx - 2 * t, t, sz), Pose((0, sy - t, 0)), RED),
        ShapePart("box", (sx - 2 * t, t, sz), Pose((0, -sy + t, 0)), RED),
    )
    spec = BodySpec("basket", parts, pose, mass=0.35, friction=1.0, restitution=0.0, rolling_friction=0.01)
    return TrueObject(spec, (2 * sx, 2 * sy, 2 * sz))


def cube(name: str, pose: Pose, colour: tuple[float, float, float, float]) -> TrueObject:
    """A hollow rubber cube of 5 cm: 12 g, and it bounces (restitution 0.7)."""
    h = 0.025
    spec = BodySpec(name, (ShapePart("box", (h, h, h), Pose.identity(), colour),), pose, 0.012, 0.9, 0.7)
    return TrueObject(spec, (2 * h, 2 * h, 2 * h))


def cup(pose: Pose) -> TrueObject:
    """A glossy cup, 9 cm tall, 7.4 cm across, opening along +z; its inside is a lighter blue."""
    r, h, t, n = 0.037, 0.045, 0.004, 14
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


def wooden_box(pose: Pose) -> TrueObject:
    """A closed wooden box 14 × 14 × 7 cm, 450 g."""
    half = (0.07, 0.07, 0.035)
    spec = BodySpec("wooden_box", (ShapePart("box", half, Pose.identity(), WOOD),), pose, 0.45, 0.7, 0.05)
    return TrueObject(spec, (0.14, 0.14, 0.07))


def resting_pose(name: str, x: float, y: float, yaw: float, table_z: float, flip: bool = False) -> Pose:
    """How each object lies on the table: upright, except the cup, which has fallen on its side
    (its opening towards +x of its yaw, or −x when ``flip``)."""
    sizes = {"banana": 0.036, "basket": 0.10, "green_cube": 0.05, "yellow_cube": 0.05, "wooden_box": 0.07}
    if name == "blue_cup":
        lie = Pose((0, 0, 0), _about_y(math.pi / 2 if not flip else -math.pi / 2))
        return Pose((x, y, table_z + 0.037 + 0.0005), _about_z(yaw)) * lie
    return Pose((x, y, table_z + sizes[name] / 2 + 0.0005), _about_z(yaw))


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


__all__ = ["OBJECTS", "TrueObject", "make", "random_layout", "resting_pose", "table_spec"]
