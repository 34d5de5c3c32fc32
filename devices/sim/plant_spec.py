"""What a mock tomato plant is made of (seed 000, Fig. 7 and 8): plant types, trusses, leaves, distractors.

Plain data, in the plant frame (at the foot of the stem, z up): :mod:`devices.sim.plant` draws a
:class:`PlantSpec` for a situation and builds its bodies; :mod:`devices.sim.plant_realism` adds what
the ``realistic`` level has on top of the clean mock-up (ripeness, red-ish objects that are not
tomatoes, partial leaves, a background, the light).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from devices.sim.lighting import SceneLighting

#: the situations of the paper's Fig. 8 (4: the 4-truss plant type, one truss occluded)
SITUATIONS = ("1", "2.1", "2.2", "2.3", "3.1", "3.2", "3.3", "4")
#: the levels of the mock: ``clean`` is the paper's mock-up (red spheres, green plates, even light);
#: ``realistic`` adds what a greenhouse has (see :mod:`devices.sim.plant_realism`)
REALISM = ("clean", "realistic")

TOMATO_RGBA = (0.82, 0.08, 0.06, 1.0)
STEM_RGBA = (0.30, 0.45, 0.18, 1.0)
LEAF_RGBA = (0.18, 0.50, 0.14, 1.0)


def _band(name: str, value: Any) -> tuple[float, float]:
    lo, hi = value
    if not (math.isfinite(lo) and math.isfinite(hi)) or not 0.0 <= lo <= hi:
        raise ValueError(f"PlantType.{name}: need 0 ≤ low ≤ high, got ({lo}, {hi})")
    return float(lo), float(hi)


@dataclass(frozen=True)
class PlantType:
    """The growth statistics and layout of a plant type (metres, in the plant frame)."""

    n_trusses: int = 3
    #: the lowest truss is uniform in this height band
    first_height: tuple[float, float] = (0.40, 0.55)
    #: inter-truss distance: normal(mean, sd) truncated to ``gap_range``
    gap_mean: float = 0.18
    gap_sd: float = 0.03
    gap_range: tuple[float, float] = (0.12, 0.25)
    #: the leaf-removal level is this far above the highest truss (uniform)
    level_gap: tuple[float, float] = (0.10, 0.20)
    #: tomatoes per truss (uniform, inclusive)
    tomatoes: tuple[int, int] = (5, 7)
    #: from the stem's axis to the surface of a truss's first tomato (the peduncle)
    peduncle: float = 0.035
    #: in-row distance from this plant's stem to a neighbour plant's
    neighbour_distance: float = 0.30
    #: leaves above the leaf-removal level
    foliage: int = 2

    def __post_init__(self) -> None:
        if self.n_trusses < 1:
            raise ValueError(f"PlantType: n_trusses must be ≥ 1, got {self.n_trusses}")
        for name in ("first_height", "gap_range", "level_gap"):
            _band(name, getattr(self, name))
        lo, hi = self.tomatoes
        if not 1 <= lo <= hi:
            raise ValueError(f"PlantType.tomatoes: need 1 ≤ fewest ≤ most, got ({lo}, {hi})")
        if not self.gap_range[0] <= self.gap_mean <= self.gap_range[1] or self.gap_sd < 0:
            raise ValueError(
                f"PlantType: the inter-truss distance {self.gap_mean} must lie in gap_range {self.gap_range} "
                f"(sd ≥ 0, got {self.gap_sd})"
            )
        if self.peduncle < 0 or self.neighbour_distance <= 0 or self.foliage < 0:
            raise ValueError(
                f"PlantType: peduncle ≥ 0, neighbour_distance > 0 and foliage ≥ 0 needed, got "
                f"{self.peduncle}, {self.neighbour_distance}, {self.foliage}"
            )

    def with_spacing(self, spacing: float) -> PlantType:
        """This type with another mean inter-truss distance (the spread and the band move along)."""
        shift = spacing - self.gap_mean
        lo, hi = self.gap_range
        return replace(self, gap_mean=spacing, gap_range=(max(0.0, lo + shift), hi + shift))


THREE_TRUSS = PlantType()
FOUR_TRUSS = PlantType(4, (0.36, 0.48), 0.16, 0.025, (0.11, 0.22), (0.10, 0.18))


@dataclass(frozen=True)
class TrussSpec:
    """One truss: its tomatoes' centres (plant frame), their radius, where it hangs, how ripe each is."""

    index: int  # 1 = lowest truss of the plant; 0 = a neighbour plant's truss
    azimuth: float  # direction it hangs off its stem (rad, about the plant z; 0 = +x)
    tomatoes: tuple[tuple[float, float, float], ...]
    radius: float
    #: per tomato, 0 = mature green … 1 = red (the clean mock: all red)
    ripeness: tuple[float, ...] = ()

    @property
    def centre(self) -> tuple[float, float, float]:
        c = np.mean(np.asarray(self.tomatoes), axis=0)
        return (float(c[0]), float(c[1]), float(c[2]))

    @property
    def extra(self) -> bool:
        return self.index == 0

    def ripeness_of(self, k: int) -> float:
        return self.ripeness[k] if self.ripeness else 1.0


@dataclass(frozen=True)
class LeafSpec:
    """A leaf as a thin plate: centre (plant frame), width × height, yaw of its normal."""

    centre: tuple[float, float, float]
    width: float
    height: float
    yaw: float
    occludes: int | None = None  # the truss index it hides from the front, if any
    covers: int | None = None  # the truss index it hides a part of, if any
    rgba: tuple[float, float, float, float] = LEAF_RGBA


@dataclass(frozen=True)
class Distractor:
    """Something in view that is not a tomato: a clip, a label, a neighbour's stem (plant frame).

    ``size`` is the box's full extents (x along ``yaw``'s normal, y across, z up), or for a
    cylinder (radius, radius, length).
    """

    kind: str  # "clip", "label", "stem", "floor"
    centre: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float
    rgba: tuple[float, float, float, float]
    cylinder: bool = False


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
    realism: str = "clean"
    #: what the realistic level adds: objects that are not tomatoes, background leaves, the light
    distractors: tuple[Distractor, ...] = field(default=())
    backdrop: tuple[LeafSpec, ...] = field(default=())
    lighting: SceneLighting | None = None
    stem_rgba: tuple[float, float, float, float] = STEM_RGBA
    neighbour_stem_rgba: tuple[float, float, float, float] = STEM_RGBA


@dataclass(frozen=True)
class TrueTruss:
    """Ground truth of one truss (world frame), for scoring."""

    index: int  # 1.. for the plant's trusses, 0 for the neighbour's
    centre: tuple[float, float, float]
    occluded: bool


__all__ = [
    "FOUR_TRUSS",
    "LEAF_RGBA",
    "REALISM",
    "SITUATIONS",
    "STEM_RGBA",
    "THREE_TRUSS",
    "TOMATO_RGBA",
    "Distractor",
    "LeafSpec",
    "PlantSpec",
    "PlantType",
    "TrueTruss",
    "TrussSpec",
]
