"""The mock tomato plant of seed 000 (§V-A, Fig. 7 and 8), built in a :class:`~devices.sim.world.SimWorld`.

A vertical pole stands for the stem; trusses are clusters of red spheres (two rows of 5-7
tomatoes hanging off the stem at a random azimuth); leaves are thin green plates; an occluding
leaf hangs between a truss and the robot, so the truss is hidden from the front and visible only
from the side. The truss heights come from a truncated normal inter-truss distribution (the
"realistic distribution" of the paper: a regular grower-controlled gap with a few centimetres of
spread, scaled to the mock-up), the lowest truss from a uniform band, and the leaf-removal level
above the highest truss. In situations 3.x a truss of a neighbouring plant (with its own stem
pole) hangs in view; the world model knows nothing about it.

Everything is drawn from one ``numpy`` generator seeded per test, so a situation and a seed fix
the plant. The bodies are visual only (no collision shapes, mass 0): the cameras see them, the
arm's physics does not. The world model never learns any of this: :meth:`MockPlant.truth` is
ground truth for scoring (benches and tests) only.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pybullet as p

from devices.sim.plant_realism import make_realistic, needs_texture, tomato_rgba, tomato_texture
from devices.sim.plant_spec import (
    FOUR_TRUSS,
    LEAF_RGBA,
    REALISM,
    SITUATIONS,
    STEM_RGBA,
    THREE_TRUSS,
    TOMATO_RGBA,
    Distractor,
    LeafSpec,
    PlantSpec,
    PlantType,
    TrueTruss,
    TrussSpec,
)
from devices.sim.world import SimWorld, to_bullet
from skiros.world.pose import Pose

if TYPE_CHECKING:
    from skiros.world import WorldModel


def _gap(rng: np.random.Generator, t: PlantType) -> float:
    lo, hi = t.gap_range
    for _ in range(1000):
        g = rng.normal(t.gap_mean, t.gap_sd)
        if lo <= g <= hi:
            return float(g)
    return float(np.clip(t.gap_mean, lo, hi))


def _truss(
    rng: np.random.Generator,
    index: int,
    stem_xy: tuple[float, float],
    height: float,
    azimuth: float,
    plant_type: PlantType = THREE_TRUSS,
) -> TrussSpec:
    """Two rows of tomatoes along the truss's radial direction, starting ``peduncle`` off the stem axis."""
    lo, hi = plant_type.tomatoes
    n = int(rng.integers(lo, hi + 1))
    radius = float(rng.uniform(0.019, 0.023))
    u = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
    v = np.array([-u[1], u[0], 0.0])
    per_row = math.ceil(n / 2)
    pitch = 2.05 * radius
    base = np.array([stem_xy[0], stem_xy[1], height]) + u * (plant_type.peduncle + radius)
    centres = []
    for k in range(n):
        row, col = divmod(k, per_row)
        along = col * pitch + (0.5 * pitch if row else 0.0)
        offset = u * along + v * rng.uniform(-0.006, 0.006) + np.array([0.0, 0.0, (0.5 - row) * 1.9 * radius])
        offset += rng.normal(0.0, 0.002, 3)
        x, y, z = base + offset
        centres.append((float(x), float(y), float(z)))
    return TrussSpec(index, float(azimuth), tuple(centres), radius)


def _occluding_leaf(truss: TrussSpec, facing: float) -> LeafSpec:
    """A plate between the truss and the robot (``facing``: azimuth of the robot from the stem)."""
    c = np.asarray(truss.centre)
    toward = np.array([math.cos(facing), math.sin(facing), 0.0])
    # in front of the truss's nearest tomato, covering its whole front view
    front = max(float(np.dot(np.asarray(t) - c, toward)) for t in truss.tomatoes) + truss.radius
    centre = c + toward * (front + 0.03)
    extent = max(
        float(np.linalg.norm((np.asarray(t) - c)[:2] - np.dot((np.asarray(t) - c), toward) * toward[:2]))
        for t in truss.tomatoes
    )
    width = 2.0 * (extent + truss.radius) + 0.10
    return LeafSpec(tuple(float(x) for x in centre), width, 0.17, facing, truss.index)  # type: ignore[arg-type]


def _needs(situation: str, n: int) -> None:
    least = 2 if situation in ("2.3", "3.2") else 1
    if n < least:
        raise ValueError(f"situation {situation} needs a plant of at least {least} trusses, this one has {n}")


def sample_plant(
    situation: str,
    rng: np.random.Generator | int,
    plant_type: PlantType | None = None,
    *,
    facing: float = math.pi,
    realism: str = "clean",
    partial_leaves: int = 2,
) -> PlantSpec:
    """Draw a mock plant for one of :data:`SITUATIONS` (``facing``: the robot's azimuth seen from
    the stem, plant frame; π = the robot on the −x side) at a level of :data:`REALISM`
    (``partial_leaves``: how many trusses a leaf half hides at the realistic level).

    The clean draw comes first and the realistic level draws after it, so a seed gives the same
    trusses, heights and occlusions at both levels."""
    if situation not in SITUATIONS:
        raise ValueError(f"unknown situation {situation!r} (situations: {', '.join(SITUATIONS)})")
    if realism not in REALISM:
        raise ValueError(f"unknown realism {realism!r} (levels: {', '.join(REALISM)})")
    rng = np.random.default_rng(rng) if not isinstance(rng, np.random.Generator) else rng
    plant_type = plant_type or (FOUR_TRUSS if situation == "4" else THREE_TRUSS)
    n = plant_type.n_trusses
    _needs(situation, n)
    heights = [float(rng.uniform(*plant_type.first_height))]
    for _ in range(n - 1):
        heights.append(heights[-1] + _gap(rng, plant_type))
    level = heights[-1] + float(rng.uniform(*plant_type.level_gap))
    # trusses hang towards the robot's half, alternating sides as a truss plant does
    side = 1.0 if rng.random() < 0.5 else -1.0
    trusses = []
    for i, h in enumerate(heights, start=1):
        az = facing + side * (-1) ** i * float(rng.uniform(0.15, 1.0))
        trusses.append(_truss(rng, i, (0.0, 0.0), h, az, plant_type))
    occluded: list[int] = []
    if situation == "2.1":
        occluded = [1]
    elif situation == "2.2":
        occluded = [2] if n == 3 else [int(rng.integers(2, n))] if n > 2 else [n]
    elif situation == "2.3":
        occluded = sorted(int(i) for i in rng.choice(np.arange(1, n + 1), 2, replace=False))
    elif situation in ("3.3", "4"):
        occluded = [int(rng.integers(1, n + 1))]
    extra, neighbour = None, None
    if situation.startswith("3."):
        lateral = 1.0 if rng.random() < 0.5 else -1.0
        toward = np.array([math.cos(facing), math.sin(facing)])
        across = np.array([-toward[1], toward[0]]) * lateral
        stem = across * plant_type.neighbour_distance + toward * 0.02
        if situation == "3.1":
            j = int(rng.integers(0, n))
            h = heights[j] + float(rng.uniform(-0.05, 0.05))
        elif situation == "3.2":
            j = int(rng.integers(0, n - 1))
            h = 0.5 * (heights[j] + heights[j + 1]) + float(rng.uniform(-0.015, 0.015))
        else:
            h = float(rng.uniform(heights[0] - 0.04, heights[-1] + 0.04))
        az = math.atan2(-across[1], -across[0]) + float(rng.uniform(-0.5, 0.5))  # towards our plant
        extra = _truss(rng, 0, (float(stem[0]), float(stem[1])), h, az, plant_type)
        neighbour = (float(stem[0]), float(stem[1]))
    leaves = [_occluding_leaf(trusses[i - 1], facing) for i in occluded]
    for k in range(plant_type.foliage):  # foliage above the leaf-removal level
        az = facing + float(rng.uniform(-1.2, 1.2))
        r = 0.12
        leaves.append(LeafSpec((r * math.cos(az), r * math.sin(az), level + 0.08 + 0.12 * k), 0.22, 0.16, az))
    spec = PlantSpec(
        situation,
        plant_type,
        tuple(trusses),
        tuple(leaves),
        level,
        stem_height=level + 0.45,
        extra=extra,
        neighbour_stem=neighbour,
        occluded=tuple(occluded),
    )
    if realism == "realistic":
        spec = make_realistic(spec, rng, facing, partial_leaves)
    return spec


def _write_tga(path: Path, rgb: np.ndarray) -> None:
    """An uncompressed true-colour TGA image (rows top first): a format PyBullet's texture loader
    reads, written without an imaging library."""
    h, w, _ = rgb.shape
    header = bytes([0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, w & 255, w >> 8, h & 255, h >> 8, 24, 0x20])
    path.write_bytes(header + np.ascontiguousarray(rgb[..., ::-1], dtype=np.uint8).tobytes())


class MockPlant:
    """The bodies of a :class:`~devices.sim.plant_spec.PlantSpec` in a :class:`~devices.sim.world.SimWorld`,
    at the plant frame ``frame``.

    At the realistic level the world's ``lighting`` becomes the plant's (a scene has one light).
    """

    def __init__(self, world: SimWorld, spec: PlantSpec, frame: Pose) -> None:
        self.world = world
        self.spec = spec
        self.frame = frame
        self.bodies: list[int] = []
        #: the body ids of each truss's tomatoes (the plant's trusses in order, then the neighbour's)
        self.tomato_bodies: list[list[int]] = []
        with world.lock:
            self._build()
        if spec.lighting is not None:
            world.lighting = spec.lighting.in_frame(frame)

    def _visual(self, shape: int, pose: Pose, rgba: Sequence[float], **kwargs: Any) -> int:
        bc = self.world.bc
        vis = bc.createVisualShape(shape, rgbaColor=list(rgba), **kwargs)
        body = bc.createMultiBody(0.0, -1, vis, *to_bullet(pose))
        self.bodies.append(body)
        return body

    def _build(self) -> None:
        spec, f = self.spec, self.frame
        h = spec.stem_height
        self._visual(p.GEOM_CYLINDER, f * Pose((0.0, 0.0, h / 2)), spec.stem_rgba, radius=0.012, length=h)
        if spec.neighbour_stem:
            x, y = spec.neighbour_stem
            self._visual(p.GEOM_CYLINDER, f * Pose((x, y, h / 2)), spec.neighbour_stem_rgba, radius=0.012, length=h)
        texture_rng = np.random.default_rng([len(spec.trusses), int(spec.level_height * 1e6)])
        with tempfile.TemporaryDirectory(prefix="skiros-plant-") as tmp:
            for truss in (*spec.trusses, *([spec.extra] if spec.extra else [])):
                ids = []
                for k, c in enumerate(truss.tomatoes):
                    ids.append(self._tomato(f * Pose(c), truss, k, texture_rng, Path(tmp) / f"t{len(self.bodies)}.tga"))
                self.tomato_bodies.append(ids)
        for leaf in (*spec.leaves, *spec.backdrop):
            pose = f * Pose(leaf.centre) * Pose.from_xyz_rpy(0.0, 0.0, 0.0, yaw=leaf.yaw)
            self._visual(p.GEOM_BOX, pose, leaf.rgba, halfExtents=[0.002, leaf.width / 2, leaf.height / 2])
        for d in spec.distractors:
            self._distractor(d)

    def _tomato(self, pose: Pose, truss: TrussSpec, k: int, rng: np.random.Generator, texture: Path) -> int:
        r = truss.ripeness_of(k)
        if self.spec.realism == "clean":
            return self._visual(p.GEOM_SPHERE, pose, TOMATO_RGBA, radius=truss.radius)
        if not needs_texture(r):
            return self._visual(p.GEOM_SPHERE, pose, tomato_rgba(r, rng), radius=truss.radius)
        # a half-ripe tomato: its texture's last rows (red) at the sphere's bottom, the blossom end
        body = self._visual(
            p.GEOM_SPHERE, pose * Pose.from_xyz_rpy(0.0, 0.0, 0.0, roll=math.pi), (1, 1, 1, 1), radius=truss.radius
        )
        _write_tga(texture, tomato_texture(r, rng))
        tex = self.world.bc.loadTexture(str(texture))
        self.world.bc.changeVisualShape(body, -1, textureUniqueId=tex)
        return body

    def _distractor(self, d: Distractor) -> int:
        pose = self.frame * Pose(d.centre) * Pose.from_xyz_rpy(0.0, 0.0, 0.0, yaw=d.yaw)
        if d.cylinder:
            return self._visual(p.GEOM_CYLINDER, pose, d.rgba, radius=d.size[0], length=d.size[2])
        return self._visual(p.GEOM_BOX, pose, d.rgba, halfExtents=[s / 2 for s in d.size])

    def truth(self) -> list[TrueTruss]:
        """Every real truss in the scene (the plant's, then the neighbour's), world frame."""
        out = [
            TrueTruss(t.index, self.frame.transform_point(t.centre), t.index in self.spec.occluded)
            for t in self.spec.trusses
        ]
        if self.spec.extra is not None:
            out.append(TrueTruss(0, self.frame.transform_point(self.spec.extra.centre), False))
        return out

    def remove(self) -> None:
        with self.world.lock:
            for b in self.bodies:
                self.world.bc.removeBody(b)
            self.bodies.clear()
            self.tomato_bodies.clear()
        self.world.lighting = None


GH = "http://skiros.dev/ontology/greenhouse.owl#"
PLANT, TRUSS = GH + "Plant", GH + "Truss"
#: what a ``plant:`` mapping may set (a task file's ``simulation.plant``, ``build_sim(plant=...)``)
PLANT_OPTIONS = (
    "situation",
    "realism",
    "plant",
    "trusses",
    "spacing",
    "first_height",
    "tomatoes",
    "peduncle",
    "neighbour_distance",
    "leaves",
    "partial_leaves",
)


def scene_trusses(wm: WorldModel, plant: str) -> list[str]:
    """The ``gh:Truss`` elements the world model places in ``plant`` (its prior: the trusses it expects)."""
    return [e for e in wm.instances_of(TRUSS) if wm.is_inside(e, plant)]


def _pair(name: str, value: Any) -> tuple[float, float]:
    if isinstance(value, int | float):
        return (float(value), float(value))
    if isinstance(value, Sequence) and not isinstance(value, str) and len(value) == 2:
        return (float(value[0]), float(value[1]))
    raise ValueError(f"plant.{name}: a number or [low, high], got {value!r}")


def plant_type_for(
    scene_count: int,
    situation: str,
    *,
    trusses: int | None = None,
    spacing: float | None = None,
    first_height: Any = None,
    tomatoes: Any = None,
    peduncle: float | None = None,
    neighbour_distance: float | None = None,
    leaves: int | None = None,
) -> PlantType:
    """The plant type to draw for a scene that expects ``scene_count`` trusses (0: no prior) and the
    options of a ``plant:`` mapping. The 4-truss type for 4 trusses (and situation 4), else the
    3-truss type's statistics with the scene's count; options override them. A count the scene
    contradicts is a ``ValueError``: the scan would associate against another plant type."""
    base = FOUR_TRUSS if situation == "4" or scene_count == 4 else THREE_TRUSS
    n = trusses if trusses is not None else (scene_count or base.n_trusses)
    if situation == "4" and n != 4:
        raise ValueError(f"situation 4 is the 4-truss plant type, but the plant has {n} trusses")
    if scene_count and n != scene_count:
        raise ValueError(
            f"plant.trusses: the simulated plant has {n} trusses but the scene's plant expects {scene_count} "
            f"(gh:Truss elements): the scan would associate against another plant type"
        )
    t = replace(base, n_trusses=int(n))
    if spacing is not None:
        if not float(spacing) > 0:
            raise ValueError(f"plant.spacing: the mean inter-truss distance must be > 0 m, got {spacing}")
        t = t.with_spacing(float(spacing))
    changes: dict[str, Any] = {}
    if first_height is not None:
        changes["first_height"] = _pair("first_height", first_height)
    if tomatoes is not None:
        lo, hi = _pair("tomatoes", tomatoes)
        changes["tomatoes"] = (int(lo), int(hi))
    if peduncle is not None:
        changes["peduncle"] = float(peduncle)
    if neighbour_distance is not None:
        changes["neighbour_distance"] = float(neighbour_distance)
    if leaves is not None:
        changes["foliage"] = int(leaves)
    return replace(t, **changes)


def add_mock_plant(
    world: SimWorld,
    situation: str = "1",
    seed: int = 0,
    *,
    plant: str | None = None,
    plant_type: PlantType | None = None,
    realism: str = "clean",
    partial_leaves: int = 2,
    **layout: Any,
) -> MockPlant:
    """Build a mock plant at the frame of the world model's ``plant`` element (default: its only
    ``gh:Plant``), facing the robot (the first ``skiros:Robot``), drawn for ``situation`` and ``seed``
    at a level of :data:`REALISM`.

    ``plant_type`` fixes the statistics; otherwise :func:`plant_type_for` picks them from the scene's
    truss count and the ``layout`` options (``trusses``, ``spacing``, ``first_height``, ``tomatoes``,
    ``peduncle``, ``neighbour_distance``, ``leaves``). An unknown option, or a plant the scene
    contradicts, is a ``ValueError`` that says which."""
    unknown = sorted(set(layout) - set(PLANT_OPTIONS))
    if unknown:
        raise ValueError(f"plant: unknown option {', '.join(unknown)} (options: {', '.join(PLANT_OPTIONS)})")
    situation = str(situation)
    wm = world.wm
    plants = [wm.iri(plant)] if plant else wm.instances_of(PLANT)
    if not plants or not wm.exists(plants[0]):
        raise ValueError(f"add_mock_plant: the world model has no plant element {plant or '(gh:Plant)'}")
    if plant_type is None:
        plant_type = plant_type_for(len(scene_trusses(wm, plants[0])), situation, **layout)
    frame = wm.pose_of(plants[0])
    robots = wm.instances_of("http://skiros.dev/ontology/skiros.owl#Robot")
    facing = math.pi
    if robots:
        x, y, _ = frame.inverse().transform_point(wm.pose_of(robots[0]).position)
        facing = math.atan2(y, x)
    if situation not in SITUATIONS:
        raise ValueError(f"unknown situation {situation!r} (situations: {', '.join(SITUATIONS)})")
    spec = sample_plant(
        situation,
        np.random.default_rng([seed, SITUATIONS.index(situation)]),
        plant_type,
        facing=facing,
        realism=realism,
        partial_leaves=partial_leaves,
    )
    return MockPlant(world, spec, frame)


__all__ = [
    "FOUR_TRUSS",
    "LEAF_RGBA",
    "PLANT_OPTIONS",
    "REALISM",
    "SITUATIONS",
    "STEM_RGBA",
    "THREE_TRUSS",
    "Distractor",
    "LeafSpec",
    "MockPlant",
    "PlantSpec",
    "PlantType",
    "TrueTruss",
    "TrussSpec",
    "add_mock_plant",
    "plant_type_for",
    "sample_plant",
    "scene_trusses",
]
