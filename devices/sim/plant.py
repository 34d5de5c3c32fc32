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
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from devices.sim.world import SimWorld, to_bullet
from skiros.world.pose import Pose

#: the situations of the paper's Fig. 8 (4: the 4-truss plant type, one truss occluded)
SITUATIONS = ("1", "2.1", "2.2", "2.3", "3.1", "3.2", "3.3", "4")

TOMATO_RGBA = (0.82, 0.08, 0.06, 1.0)
STEM_RGBA = (0.30, 0.45, 0.18, 1.0)
LEAF_RGBA = (0.18, 0.50, 0.14, 1.0)


@dataclass(frozen=True)
class PlantType:
    """The growth statistics of a plant type (metres, in the plant frame)."""

    n_trusses: int = 3
    #: the lowest truss is uniform in this height band
    first_height: tuple[float, float] = (0.40, 0.55)
    #: inter-truss distance: normal(mean, sd) truncated to ``gap_range``
    gap_mean: float = 0.18
    gap_sd: float = 0.03
    gap_range: tuple[float, float] = (0.12, 0.25)
    #: the leaf-removal level is this far above the highest truss (uniform)
    level_gap: tuple[float, float] = (0.10, 0.20)

    def __post_init__(self) -> None:
        if self.n_trusses < 1:
            raise ValueError(f"PlantType: n_trusses must be ≥ 1, got {self.n_trusses}")
        for name in ("first_height", "gap_range", "level_gap"):
            lo, hi = getattr(self, name)
            if not 0.0 <= lo <= hi:
                raise ValueError(f"PlantType.{name}: need 0 ≤ low ≤ high, got ({lo}, {hi})")


THREE_TRUSS = PlantType()
FOUR_TRUSS = PlantType(4, (0.36, 0.48), 0.16, 0.025, (0.11, 0.22), (0.10, 0.18))


@dataclass(frozen=True)
class TrussSpec:
    """One truss: its tomatoes' centres (plant frame), their radius, and where it hangs."""

    index: int  # 1 = lowest truss of the plant; 0 = a neighbour plant's truss
    azimuth: float  # direction it hangs off its stem (rad, about the plant z; 0 = +x)
    tomatoes: tuple[tuple[float, float, float], ...]
    radius: float

    @property
    def centre(self) -> tuple[float, float, float]:
        c = np.mean(np.asarray(self.tomatoes), axis=0)
        return (float(c[0]), float(c[1]), float(c[2]))

    @property
    def extra(self) -> bool:
        return self.index == 0


@dataclass(frozen=True)
class LeafSpec:
    """A leaf as a thin plate: centre (plant frame), width × height, yaw of its normal."""

    centre: tuple[float, float, float]
    width: float
    height: float
    yaw: float
    occludes: int | None = None  # the truss index it hides, if any


@dataclass(frozen=True)
class PlantSpec:
    """Everything about one mock plant, in its plant frame (x towards the robot is −x)."""

    situation: str
    plant_type: PlantType
    trusses: tuple[TrussSpec, ...]
    leaves: tuple[LeafSpec, ...]
    level_height: float
    stem_height: float
    extra: TrussSpec | None = None
    neighbour_stem: tuple[float, float] | None = None
    occluded: tuple[int, ...] = field(default=())


def _gap(rng: np.random.Generator, t: PlantType) -> float:
    lo, hi = t.gap_range
    for _ in range(1000):
        g = rng.normal(t.gap_mean, t.gap_sd)
        if lo <= g <= hi:
            return float(g)
    return float(np.clip(t.gap_mean, lo, hi))


def _truss(
    rng: np.random.Generator, index: int, stem_xy: tuple[float, float], height: float, azimuth: float
) -> TrussSpec:
    """Two rows of tomatoes along the truss's radial direction, 6-10 cm off the stem axis."""
    n = int(rng.integers(5, 8))
    radius = float(rng.uniform(0.019, 0.023))
    u = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
    v = np.array([-u[1], u[0], 0.0])
    per_row = math.ceil(n / 2)
    pitch = 2.05 * radius
    base = np.array([stem_xy[0], stem_xy[1], height]) + u * (0.035 + radius)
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


def sample_plant(
    situation: str,
    rng: np.random.Generator | int,
    plant_type: PlantType | None = None,
    *,
    facing: float = math.pi,
) -> PlantSpec:
    """Draw a mock plant for one of :data:`SITUATIONS` (``facing``: the robot's azimuth seen from
    the stem, plant frame; π = the robot on the −x side)."""
    if situation not in SITUATIONS:
        raise ValueError(f"unknown situation {situation!r} (situations: {', '.join(SITUATIONS)})")
    rng = np.random.default_rng(rng) if not isinstance(rng, np.random.Generator) else rng
    plant_type = plant_type or (FOUR_TRUSS if situation == "4" else THREE_TRUSS)
    n = plant_type.n_trusses
    heights = [float(rng.uniform(*plant_type.first_height))]
    for _ in range(n - 1):
        heights.append(heights[-1] + _gap(rng, plant_type))
    level = heights[-1] + float(rng.uniform(*plant_type.level_gap))
    # trusses hang towards the robot's half, alternating sides as a truss plant does
    side = 1.0 if rng.random() < 0.5 else -1.0
    trusses = []
    for i, h in enumerate(heights, start=1):
        az = facing + side * (-1) ** i * float(rng.uniform(0.15, 1.0))
        trusses.append(_truss(rng, i, (0.0, 0.0), h, az))
    occluded: list[int] = []
    if situation == "2.1":
        occluded = [1]
    elif situation == "2.2":
        occluded = [2] if n == 3 else [int(rng.integers(2, n))]
    elif situation == "2.3":
        occluded = sorted(int(i) for i in rng.choice(np.arange(1, n + 1), 2, replace=False))
    elif situation in ("3.3", "4"):
        occluded = [int(rng.integers(1, n + 1))]
    extra, neighbour = None, None
    if situation.startswith("3."):
        lateral = 1.0 if rng.random() < 0.5 else -1.0
        toward = np.array([math.cos(facing), math.sin(facing)])
        across = np.array([-toward[1], toward[0]]) * lateral
        stem = across * 0.30 + toward * 0.02
        if situation == "3.1":
            j = int(rng.integers(0, n))
            h = heights[j] + float(rng.uniform(-0.05, 0.05))
        elif situation == "3.2":
            j = int(rng.integers(0, n - 1))
            h = 0.5 * (heights[j] + heights[j + 1]) + float(rng.uniform(-0.015, 0.015))
        else:
            h = float(rng.uniform(heights[0] - 0.04, heights[-1] + 0.04))
        az = math.atan2(-across[1], -across[0]) + float(rng.uniform(-0.5, 0.5))  # towards our plant
        extra = _truss(rng, 0, (float(stem[0]), float(stem[1])), h, az)
        neighbour = (float(stem[0]), float(stem[1]))
    leaves = [_occluding_leaf(trusses[i - 1], facing) for i in occluded]
    for k in range(2):  # foliage above the leaf-removal level
        az = facing + float(rng.uniform(-1.2, 1.2))
        r = 0.12
        leaves.append(LeafSpec((r * math.cos(az), r * math.sin(az), level + 0.08 + 0.12 * k), 0.22, 0.16, az))
    return PlantSpec(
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


@dataclass(frozen=True)
class TrueTruss:
    """Ground truth of one truss (world frame), for scoring."""

    index: int  # 1.. for the plant's trusses, 0 for the neighbour's
    centre: tuple[float, float, float]
    occluded: bool


class MockPlant:
    """The bodies of a :class:`PlantSpec` in a :class:`~devices.sim.world.SimWorld`, at the plant frame ``frame``."""

    def __init__(self, world: SimWorld, spec: PlantSpec, frame: Pose) -> None:
        self.world = world
        self.spec = spec
        self.frame = frame
        self.bodies: list[int] = []
        with world.lock:
            self._build()

    def _visual(self, shape: int, pose: Pose, rgba: Sequence[float], **kwargs: Any) -> int:
        bc = self.world.bc
        vis = bc.createVisualShape(shape, rgbaColor=list(rgba), **kwargs)
        body = bc.createMultiBody(0.0, -1, vis, *to_bullet(pose))
        self.bodies.append(body)
        return body

    def _build(self) -> None:
        spec, f = self.spec, self.frame
        stems = [(0.0, 0.0)] + ([spec.neighbour_stem] if spec.neighbour_stem else [])
        for x, y in stems:
            h = spec.stem_height
            self._visual(p.GEOM_CYLINDER, f * Pose((x, y, h / 2)), STEM_RGBA, radius=0.012, length=h)
        for truss in (*spec.trusses, *([spec.extra] if spec.extra else [])):
            for c in truss.tomatoes:
                self._visual(p.GEOM_SPHERE, f * Pose(c), TOMATO_RGBA, radius=truss.radius)
        for leaf in spec.leaves:
            pose = f * Pose(leaf.centre) * Pose.from_xyz_rpy(0.0, 0.0, 0.0, yaw=leaf.yaw)
            self._visual(p.GEOM_BOX, pose, LEAF_RGBA, halfExtents=[0.002, leaf.width / 2, leaf.height / 2])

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


PLANT = "http://skiros.dev/ontology/greenhouse.owl#Plant"


def add_mock_plant(
    world: SimWorld,
    situation: str = "1",
    seed: int = 0,
    *,
    plant: str | None = None,
    plant_type: PlantType | None = None,
) -> MockPlant:
    """Build a mock plant at the frame of the world model's ``plant`` element (default: its only
    ``gh:Plant``), facing the robot (the first ``skiros:Robot``), drawn for ``situation`` and ``seed``."""
    wm = world.wm
    plants = [wm.iri(plant)] if plant else wm.instances_of(PLANT)
    if not plants or not wm.exists(plants[0]):
        raise ValueError(f"add_mock_plant: the world model has no plant element {plant or '(gh:Plant)'}")
    frame = wm.pose_of(plants[0])
    robots = wm.instances_of("http://skiros.dev/ontology/skiros.owl#Robot")
    facing = math.pi
    if robots:
        x, y, _ = frame.inverse().transform_point(wm.pose_of(robots[0]).position)
        facing = math.atan2(y, x)
    spec = sample_plant(
        situation, np.random.default_rng([seed, SITUATIONS.index(situation)]), plant_type, facing=facing
    )
    return MockPlant(world, spec, frame)


__all__ = [
    "FOUR_TRUSS",
    "SITUATIONS",
    "THREE_TRUSS",
    "LeafSpec",
    "MockPlant",
    "PlantSpec",
    "PlantType",
    "TrueTruss",
    "TrussSpec",
    "add_mock_plant",
    "sample_plant",
]
