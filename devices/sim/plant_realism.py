"""The ``realistic`` level of the mock plant: what a greenhouse shows a camera that the mock-up does not.

Seed 000's own images come from a mock-up in a lab (red fake trusses, even light), and its Table I
still has 86-99 % precision; real greenhouses are harder (the paper's Fig. 1). On top of a clean
:class:`~devices.sim.plant_spec.PlantSpec`, :func:`make_realistic` adds, all drawn from the plant's
generator:

* **Ripeness.** Trusses ripen from the bottom of the plant up and, within a truss, from the stem
  out: the lowest truss is red to half-red, the ones above it turning and mature green. A tomato
  between green and red is drawn with a texture that is red at its blossom end and green at its
  stem end, with blotches (:func:`tomato_texture`).
* **Red-ish things that are not tomatoes.** A truss-support clip on the stem above each truss
  (red or orange plastic), a red label hanging on the stem, and the reddish-purple stems of the
  neighbour plants on both sides of the row.
* **Leaves that hide part of a truss** (``partial_leaves`` of the trusses no leaf hides
  completely, 30-60 % of each from the front) besides the situation's full occluders.
* **A background**: a white ground cover and the next row's foliage behind the plant.
* **Uneven light**: :meth:`SceneLighting.greenhouse <devices.sim.lighting.SceneLighting.greenhouse>`
  (a low sun with shadows, light and shade patches, exposure, sensor noise).

The robot's camera-pose belief error (:mod:`devices.sim.pose_noise`) is the last part of the level;
:func:`devices.sim.build_sim` sets it on the cameras.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from devices.sim.lighting import SceneLighting
from devices.sim.plant_spec import Distractor, LeafSpec, PlantSpec, TrussSpec

GREEN = np.array([0.47, 0.62, 0.22])  # mature green
TURNING = np.array([0.86, 0.50, 0.14])  # breaker / turning
RED = np.array([0.80, 0.10, 0.06])  # red ripe
NEIGHBOUR_STEM_RGBA = (0.46, 0.22, 0.21, 1.0)
STEM_RGBA = (0.36, 0.44, 0.20, 1.0)
GROUND_RGBA = (0.86, 0.86, 0.83, 1.0)
#: below this ripeness a tomato is uniformly green, above ``1 - UNIFORM`` uniformly red
UNIFORM = 0.12


def ripeness_colour(r: float) -> np.ndarray:
    """RGB (0-1) of a tomato of ripeness ``r``: green (0) → turning (0.5) → red (1)."""
    r = float(np.clip(r, 0.0, 1.0))
    if r < 0.5:
        return GREEN + (TURNING - GREEN) * (r / 0.5)
    return TURNING + (RED - TURNING) * ((r - 0.5) / 0.5)


def tomato_rgba(r: float, rng: np.random.Generator) -> tuple[float, float, float, float]:
    """A uniform tomato's colour, with ±8 % of brightness between fruits."""
    c = np.clip(ripeness_colour(r) * rng.uniform(0.92, 1.08), 0.0, 1.0)
    return (float(c[0]), float(c[1]), float(c[2]), 1.0)


def needs_texture(r: float) -> bool:
    return UNIFORM <= r <= 1.0 - UNIFORM


def tomato_texture(r: float, rng: np.random.Generator, size: tuple[int, int] = (32, 64)) -> np.ndarray:
    """(H, W, 3) uint8 texture of a half-ripe tomato: riper towards the blossom end (the texture's
    last rows, the sphere's bottom), green towards the stem end, with smooth blotches."""
    h, w = size
    lat = np.linspace(0.0, 1.0, h)[:, None]  # 0 = stem end (top), 1 = blossom end (bottom)
    blotch = rng.normal(0.0, 1.0, (h // 4 + 2, w // 8 + 2))
    # bilinear upsampling of the coarse noise: smooth blotches
    ys = np.linspace(0, blotch.shape[0] - 1.001, h)
    xs = np.linspace(0, blotch.shape[1] - 1.001, w)
    y0, x0 = ys.astype(int), xs.astype(int)
    fy, fx = (ys - y0)[:, None], (xs - x0)[None, :]
    b = (
        blotch[y0][:, x0] * (1 - fy) * (1 - fx)
        + blotch[y0 + 1][:, x0] * fy * (1 - fx)
        + blotch[y0][:, x0 + 1] * (1 - fy) * fx
        + blotch[y0 + 1][:, x0 + 1] * fy * fx
    )
    local = np.clip(r + 0.6 * (lat - 0.5) + 0.12 * b, 0.0, 1.0)
    low = GREEN + (TURNING - GREEN) * np.clip(local / 0.5, 0.0, 1.0)[..., None]
    high = TURNING + (RED - TURNING) * np.clip((local - 0.5) / 0.5, 0.0, 1.0)[..., None]
    rgb = np.where((local < 0.5)[..., None], low, high) * rng.uniform(0.92, 1.08)
    return np.clip(np.rint(rgb * 255.0), 0, 255).astype(np.uint8)


def _ripen(rng: np.random.Generator, trusses: tuple[TrussSpec, ...], stem_of: dict[int, tuple[float, float]]) -> list:
    """The trusses with ripeness: the lowest plant truss ripest, each higher one greener; within a
    truss the tomatoes near the stem first. A neighbour's truss ripens on its own plant's clock."""
    out = []
    stage = float(rng.uniform(0.55, 1.05))
    for t in sorted(trusses, key=lambda t: (t.extra, t.index)):
        own = float(rng.uniform(0.0, 1.0)) if t.extra else stage
        sx, sy = stem_of.get(t.index, (0.0, 0.0))
        dist = np.array([math.hypot(c[0] - sx, c[1] - sy) for c in t.tomatoes])
        span = max(float(dist.max() - dist.min()), 1e-6)
        rel = (dist - dist.min()) / span  # 0 at the stem, 1 at the tip
        r = np.clip(own + 0.2 * (1.0 - 2.0 * rel) + rng.normal(0.0, 0.08, len(dist)), 0.0, 1.0)
        out.append(replace(t, ripeness=tuple(float(x) for x in r)))
        if not t.extra:
            stage -= float(rng.uniform(0.25, 0.5))
    by_index = {t.index: t for t in out}
    return [by_index[t.index] for t in trusses]


def _across(facing: float) -> tuple[np.ndarray, np.ndarray]:
    toward = np.array([math.cos(facing), math.sin(facing)])
    return toward, np.array([-toward[1], toward[0]])


def _partial_leaf(rng: np.random.Generator, truss: TrussSpec, facing: float) -> LeafSpec:
    """A plate in front of ``truss`` (seen from ``facing``) that hides 30-60 % of its width, from one side."""
    toward, across = _across(facing)
    pts = np.asarray(truss.tomatoes)
    a = pts[:, :2] @ across
    front = float(np.max(pts[:, :2] @ toward)) + truss.radius
    lo, hi = float(a.min()) - truss.radius, float(a.max()) + truss.radius
    share = float(rng.uniform(0.3, 0.6))
    width = share * (hi - lo)
    mid = lo + width / 2 if rng.random() < 0.5 else hi - width / 2
    centre = toward * (front + 0.03) + across * mid
    z = truss.centre[2] + float(rng.uniform(-0.02, 0.02))
    shade = float(rng.uniform(0.85, 1.1))
    rgba = (0.18 * shade, 0.50 * shade, 0.14 * shade, 1.0)
    return LeafSpec((float(centre[0]), float(centre[1]), z), width, 0.14, facing, covers=truss.index, rgba=rgba)


def _clip(truss: TrussSpec, stem: tuple[float, float], rng: np.random.Generator) -> Distractor:
    """A truss-support clip around the stem just above where the truss leaves it."""
    u = np.array([math.cos(truss.azimuth), math.sin(truss.azimuth)])
    centre = np.asarray(stem) + u * 0.016
    red = (0.80, 0.12, 0.10, 1.0) if rng.random() < 0.6 else (0.90, 0.34, 0.10, 1.0)
    z = max(c[2] for c in truss.tomatoes) + 0.02
    return Distractor("clip", (float(centre[0]), float(centre[1]), z), (0.016, 0.026, 0.03), truss.azimuth, red)


def make_realistic(spec: PlantSpec, rng: np.random.Generator, facing: float, partial_leaves: int = 2) -> PlantSpec:
    """``spec`` (a clean draw) with the realistic level's additions (see the module docstring)."""
    if partial_leaves < 0:
        raise ValueError(f"partial_leaves must be ≥ 0, got {partial_leaves}")
    toward, across = _across(facing)
    t = spec.plant_type
    stems = {i: (0.0, 0.0) for i in range(1, len(spec.trusses) + 1)}
    if spec.extra is not None and spec.neighbour_stem is not None:
        stems[0] = spec.neighbour_stem
    everything = (*spec.trusses, *([spec.extra] if spec.extra else []))
    ripe = _ripen(rng, everything, stems)
    trusses, extra = tuple(ripe[: len(spec.trusses)]), (ripe[-1] if spec.extra else None)

    distractors: list[Distractor] = [_clip(tr, (0.0, 0.0), rng) for tr in trusses]
    if extra is not None and spec.neighbour_stem is not None:
        distractors.append(_clip(extra, spec.neighbour_stem, rng))
    # a red label on the stem, facing the robot, somewhere in the scanned band
    heights = [tr.centre[2] for tr in trusses]
    z = float(rng.uniform(heights[0] - 0.05, spec.level_height))
    side = float(rng.uniform(-0.03, 0.03))
    c = toward * 0.022 + across * side
    distractors.append(
        Distractor("label", (float(c[0]), float(c[1]), z), (0.002, 0.06, 0.035), facing, (0.86, 0.16, 0.12, 1.0))
    )
    # the neighbours' stems, left and right in the row (the 3.x neighbour's among them)
    for lateral in (-1.0, 1.0):
        xy = across * lateral * t.neighbour_distance + toward * 0.02
        if spec.neighbour_stem is not None and np.linalg.norm(xy - np.asarray(spec.neighbour_stem)) < 1e-6:
            continue
        radius = float(rng.uniform(0.011, 0.015))
        distractors.append(
            Distractor(
                "stem",
                (float(xy[0]), float(xy[1]), spec.stem_height / 2),
                (radius, radius, spec.stem_height),
                0.0,
                NEIGHBOUR_STEM_RGBA,
                cylinder=True,
            )
        )
    distractors.append(Distractor("floor", (0.0, 0.0, -0.005), (4.0, 4.0, 0.01), 0.0, GROUND_RGBA))

    hidden = set(spec.occluded)
    candidates = [tr for tr in trusses if tr.index not in hidden]
    chosen: list[int] = (
        [int(i) for i in rng.permutation(len(candidates))[: min(partial_leaves, len(candidates))]] if candidates else []
    )
    partial = [_partial_leaf(rng, candidates[int(i)], facing) for i in sorted(chosen)]

    # the next row: leaves 0.9-1.3 m behind the stem, across the camera's view
    backdrop = []
    for _ in range(14):
        depth = float(rng.uniform(0.9, 1.3))
        side = float(rng.uniform(-1.0, 1.0))
        xy = -toward * depth + across * side
        shade = float(rng.uniform(0.7, 1.15))
        backdrop.append(
            LeafSpec(
                (float(xy[0]), float(xy[1]), float(rng.uniform(0.15, spec.stem_height))),
                float(rng.uniform(0.3, 0.6)),
                float(rng.uniform(0.2, 0.4)),
                facing + float(rng.uniform(-0.6, 0.6)),
                rgba=(0.16 * shade, 0.42 * shade, 0.13 * shade, 1.0),
            )
        )
    around = (0.0, 0.0, 0.5 * (heights[0] + spec.level_height))
    return replace(
        spec,
        trusses=trusses,
        extra=extra,
        leaves=(*spec.leaves, *partial),
        realism="realistic",
        distractors=tuple(distractors),
        backdrop=tuple(backdrop),
        lighting=SceneLighting.greenhouse(rng, around),
        stem_rgba=STEM_RGBA,
        neighbour_stem_rgba=NEIGHBOUR_STEM_RGBA,
    )


__all__ = ["make_realistic", "needs_texture", "ripeness_colour", "tomato_rgba", "tomato_texture"]
