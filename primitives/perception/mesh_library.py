"""A library of object meshes keyed by noun, each drawn with errors in size and shape.

The thesis generates a mesh per object from one image (Hunyuan3D) — in unit scale, canonical
pose, and sometimes wrong (a cuboid for a cube). Nothing may download a generative model here,
so this library stands in for it: a noun gives a *generic* shape of its class (a banana is a
bent capsule chain, a cup an open cylinder, a basket an open box), drawn with a random
perturbation of its proportions and details, and then normalised to unit scale (its largest
bounding-box side is 1) so that, as with a generated mesh, the scale must come from the
observation. The library knows no object of the world: its banana has its own curvature, its
cup its own wall count and no handle, its cube may come out a cuboid.

A mesh is a compound of convex primitives (:class:`~skiros.device.physics_sandbox.ShapePart`),
which is what the twin's physics needs anyway (dynamic bodies in PyBullet are convex pieces).
The frame is the bounding box's centre, z up as the object stands, the opening of open things
at +z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from skiros.device.physics_sandbox import ShapePart
from skiros.world.pose import Pose

#: the colour a noun's object has when the instruction names none (RGB 0..1)
DEFAULT_COLOURS = {"banana": "yellow", "basket": "red", "box": "brown", "cube": "grey", "cup": "grey"}
#: named colours (RGB 0..1) the segmentation tells apart, and how the twin paints them
COLOURS = {
    "yellow": (0.95, 0.8, 0.15),
    "green": (0.16, 0.72, 0.22),
    "blue": (0.12, 0.3, 0.85),
    "red": (0.78, 0.14, 0.14),
    "brown": (0.62, 0.43, 0.22),
    "grey": (0.5, 0.5, 0.5),
}
#: the inside of open objects, as the twin paints it (lighter than the outside)
INSIDE_TINT = 0.45


@dataclass(frozen=True)
class Mesh:
    """A unit-scale mesh: parts, bounding-box size (largest side 1), the noun, and whether the
    object is open at +z (a container or a cup)."""

    noun: str
    parts: tuple[ShapePart, ...]
    size: tuple[float, float, float]
    open_top: bool = False

    def scaled(self, factor: float) -> Mesh:
        """The mesh scaled uniformly by ``factor``."""
        return Mesh(
            self.noun, tuple(_scale_part(p, factor) for p in self.parts), _mul(self.size, factor), self.open_top
        )

    def painted(self, rgb: tuple[float, float, float]) -> Mesh:
        """The mesh in ``rgb``; inner parts (named by a lighter alpha-1 tint) get the inside tint."""
        r, g, b = rgb
        outside = (r, g, b, 1.0)
        inside = (r + (1 - r) * INSIDE_TINT, g + (1 - g) * INSIDE_TINT, b + (1 - b) * INSIDE_TINT, 1.0)
        parts = tuple(replace(p, rgba=inside if p.rgba[:3] == _INSIDE else outside) for p in self.parts)
        return Mesh(self.noun, parts, self.size, self.open_top)


_INSIDE = (0.999, 0.999, 0.999)  # placeholder colour of inner parts until painted
_OUTSIDE = (0.5, 0.5, 0.5, 1.0)


def _mul(v: tuple[float, ...], f: float) -> tuple[float, float, float]:
    return (v[0] * f, v[1] * f, v[2] * f)


def _scale_part(part: ShapePart, f: float) -> ShapePart:
    pos = _mul(part.pose.position, f)
    return ShapePart(part.kind, tuple(d * f for d in part.dims), Pose(pos, part.pose.orientation), part.rgba)


def _about(axis: str, angle: float) -> tuple[float, float, float, float]:
    s, c = math.sin(angle / 2), math.cos(angle / 2)
    return {"x": (s, 0.0, 0.0, c), "y": (0.0, s, 0.0, c), "z": (0.0, 0.0, s, c)}[axis]


def _normalised(noun: str, parts: list[ShapePart], size: tuple[float, float, float], open_top: bool) -> Mesh:
    return Mesh(noun, tuple(parts), size, open_top).scaled(1.0 / max(size))


def _banana(rng: np.random.Generator) -> Mesh:
    length = 0.19 * rng.uniform(0.9, 1.1)
    bend = math.radians(rng.uniform(70, 110))
    radius = length / bend
    thick = 0.034 * rng.uniform(0.85, 1.15)
    n = 7
    pts = [
        (radius * math.sin(-bend / 2 + bend * (i + 0.5) / n), radius * (1 - math.cos(-bend / 2 + bend * (i + 0.5) / n)))
        for i in range(n)
    ]
    ys = [y for _, y in pts]
    mid = (max(ys) + min(ys)) / 2
    seg = 2 * radius * math.sin(bend / n / 2)
    parts = []
    for i, (x, y) in enumerate(pts):
        a = -bend / 2 + bend * (i + 0.5) / n
        r = thick / 2 * (1.0 - 0.35 * abs(i - (n - 1) / 2) / ((n - 1) / 2))
        q = (Pose((0, 0, 0), _about("z", a)) * Pose((0, 0, 0), _about("y", math.pi / 2))).orientation
        parts.append(ShapePart("capsule", (r, seg * 0.9), Pose((x, y - mid, 0.0), q), _OUTSIDE))
    size = (max(x for x, _ in pts) - min(x for x, _ in pts) + thick, max(ys) - min(ys) + thick, thick)
    return _normalised("banana", parts, size, False)


def _open_box(noun: str, sx: float, sy: float, sz: float, wall: float) -> Mesh:
    hx, hy, hz, t = sx / 2, sy / 2, sz / 2, wall / 2
    parts = [
        ShapePart("box", (hx, hy, t), Pose((0, 0, -hz + t)), (*_INSIDE, 1.0)),
        ShapePart("box", (t, hy, hz), Pose((hx - t, 0, 0)), _OUTSIDE),
        ShapePart("box", (t, hy, hz), Pose((-hx + t, 0, 0)), _OUTSIDE),
        ShapePart("box", (hx - 2 * t, t, hz), Pose((0, hy - t, 0)), _OUTSIDE),
        ShapePart("box", (hx - 2 * t, t, hz), Pose((0, -hy + t, 0)), _OUTSIDE),
    ]
    return _normalised(noun, parts, (sx, sy, sz), True)


def _basket(rng: np.random.Generator) -> Mesh:
    return _open_box(
        "basket", 0.27 * rng.uniform(0.92, 1.08), 0.2 * rng.uniform(0.92, 1.08), 0.1 * rng.uniform(0.85, 1.15), 0.006
    )


def _cube(rng: np.random.Generator) -> Mesh:
    # like a generated mesh, sometimes a cuboid: each side off by up to ±12 %
    s = [0.05 * rng.uniform(0.88, 1.12) for _ in range(3)]
    return _normalised(
        "cube", [ShapePart("box", (s[0] / 2, s[1] / 2, s[2] / 2), Pose.identity(), _OUTSIDE)], (s[0], s[1], s[2]), False
    )


def _box(rng: np.random.Generator) -> Mesh:
    s = (0.14 * rng.uniform(0.92, 1.08), 0.14 * rng.uniform(0.92, 1.08), 0.07 * rng.uniform(0.85, 1.15))
    return _normalised("box", [ShapePart("box", (s[0] / 2, s[1] / 2, s[2] / 2), Pose.identity(), _OUTSIDE)], s, False)


def _cup(rng: np.random.Generator) -> Mesh:
    r = 0.036 * rng.uniform(0.92, 1.08)
    h = 0.09 * rng.uniform(0.9, 1.1)
    t = 0.005
    n = 12
    seg = 2 * r * math.tan(math.pi / n) + 0.002
    parts = [
        ShapePart(
            "box",
            (t / 2, seg / 2, h / 2),
            Pose(
                (math.cos(2 * math.pi * i / n) * (r - t / 2), math.sin(2 * math.pi * i / n) * (r - t / 2), 0.0),
                _about("z", 2 * math.pi * i / n),
            ),
            _OUTSIDE,
        )
        for i in range(n)
    ]
    parts.append(ShapePart("cylinder", (r - t / 2, 0.004), Pose((0, 0, -h / 2 + 0.002)), _OUTSIDE))
    parts.append(ShapePart("cylinder", (r - t, 0.002), Pose((0, 0, -h / 2 + 0.005)), (*_INSIDE, 1.0)))
    return _normalised("cup", parts, (2 * r, 2 * r, h), True)


_BUILDERS = {"banana": _banana, "basket": _basket, "cube": _cube, "box": _box, "cup": _cup}


class MeshLibrary:
    """Meshes by noun; each :meth:`generate` draws a new perturbed one from ``rng``."""

    def __init__(self, rng: np.random.Generator | None = None) -> None:
        self.rng = rng if rng is not None else np.random.default_rng(0)

    @staticmethod
    def nouns() -> list[str]:
        return sorted(_BUILDERS)

    def generate(self, noun: str, colour: str | None = None) -> Mesh:
        """A unit-scale mesh of a ``noun`` painted ``colour`` (default: the noun's usual colour).
        An unknown noun raises ``KeyError`` naming the ones there are."""
        try:
            builder = _BUILDERS[noun]
        except KeyError:
            raise KeyError(f"the mesh library has no '{noun}' (it has: {', '.join(self.nouns())})") from None
        colour = colour or DEFAULT_COLOURS[noun]
        return builder(self.rng).painted(COLOURS[colour])


__all__ = ["COLOURS", "DEFAULT_COLOURS", "Mesh", "MeshLibrary"]
