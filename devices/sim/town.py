"""A procedurally generated town of seed 001's kind (§8): buildings, cars, barrels, hydrants, gas pumps.

The town is drawn from ``(split, index)``: training towns and test towns come from disjoint seed
ranges (:func:`town_seed`), so a classifier trained on rendered training towns never sees a test
town. Scale 1:1 (metres): a 100 m × 100 m square of asphalt streets around 12 lots, each lot a
concrete or grass patch with one box- or L-shaped building (6–12 m a side, 3–7 m high, turned up
to ±12°), one lot a gas station (pumps, a kiosk); cars parked along the streets, traffic barrels,
fire hydrants at lot corners. Everything is a plain description (numpy only, no PyBullet): the
PyBullet bodies are :mod:`devices.sim.town_bodies`, the robot never reads this (ground truth is
for the independent evaluator of ``skills.navigation``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: the labels of seed 001 §5 (the scene classifier's classes); ``sky`` is what no body covers
CLASSES = ("wall", "grass", "asphalt", "concrete", "traffic_barrel", "car", "gas_pump", "fire_hydrant")
OBJECT_KINDS = ("car", "traffic_barrel", "fire_hydrant", "gas_pump")
GROUND_KINDS = ("grass", "asphalt", "concrete")
SPLITS = {"train": 10_000, "test": 50_000}

#: half the side of the town square (m)
HALF_SIZE = 50.0
#: object sizes (x along the object's heading, y, z), m
OBJECT_SIZES = {
    "car": (4.3, 1.8, 1.5),
    "traffic_barrel": (0.6, 0.6, 1.0),
    "fire_hydrant": (0.35, 0.35, 0.75),
    "gas_pump": (0.9, 0.6, 1.7),
}


def town_seed(split: str, index: int) -> int:
    """The seed of town ``index`` of ``split`` (``train`` or ``test``): disjoint ranges per split."""
    if split not in SPLITS:
        raise ValueError(f"unknown town split {split!r} (splits: {', '.join(SPLITS)})")
    if not 0 <= index < 10_000:
        raise ValueError(f"town index must be in 0..9999, got {index}")
    return SPLITS[split] + index


@dataclass(frozen=True)
class Rect:
    """An oriented rectangle: centre, size along its own x and y, yaw (rad)."""

    cx: float
    cy: float
    sx: float
    sy: float
    yaw: float = 0.0

    def corners(self) -> np.ndarray:
        """(4, 2) corners, counter-clockwise."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.sx / 2, self.sy / 2
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return local @ np.array([[c, s], [-s, c]]) + (self.cx, self.cy)

    def local(self, points: np.ndarray) -> np.ndarray:
        """``points`` (N, 2) in the rectangle's frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        d = np.atleast_2d(points) - (self.cx, self.cy)
        return np.stack([d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c], axis=1)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from each point (N, 2) to the rectangle (0 inside)."""
        q = np.abs(self.local(points)) - (self.sx / 2, self.sy / 2)
        return np.hypot(np.maximum(q[:, 0], 0), np.maximum(q[:, 1], 0))


@dataclass(frozen=True)
class Building:
    """A building: its footprint as rectangles (one for a box, two for an L), its outline polygon
    (counter-clockwise, world frame), height and wall colour variant."""

    id: str
    shape: str  # "box" or "L"
    parts: tuple[Rect, ...]
    outline: tuple[tuple[float, float], ...]
    height: float
    variant: int

    @property
    def centre(self) -> tuple[float, float]:
        xy = np.asarray(self.outline)
        return float(xy[:, 0].mean()), float(xy[:, 1].mean())

    def distance(self, points: np.ndarray) -> np.ndarray:
        return np.min([r.distance(points) for r in self.parts], axis=0)


@dataclass(frozen=True)
class TownObject:
    """A car, traffic barrel, fire hydrant or gas pump standing on the ground."""

    id: str
    kind: str
    x: float
    y: float
    yaw: float
    variant: int

    @property
    def size(self) -> tuple[float, float, float]:
        return OBJECT_SIZES[self.kind]

    @property
    def footprint(self) -> Rect:
        sx, sy, _ = self.size
        return Rect(self.x, self.y, sx, sy, self.yaw)


@dataclass(frozen=True)
class GroundPatch:
    kind: str
    rect: Rect
    variant: int = 0


@dataclass(frozen=True)
class Town:
    """One drawn town."""

    split: str
    index: int
    seed: int
    buildings: tuple[Building, ...]
    objects: tuple[TownObject, ...]
    ground: tuple[GroundPatch, ...]
    half_size: float = HALF_SIZE
    lots: tuple[Rect, ...] = field(default=())

    def obstacle_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from each point (N, 2) to the nearest building or object footprint."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        d = np.full(len(pts), np.inf)
        for b in self.buildings:
            d = np.minimum(d, b.distance(pts))
        for o in self.objects:
            d = np.minimum(d, o.footprint.distance(pts))
        return d

    def objects_of(self, kind: str) -> list[TownObject]:
        return [o for o in self.objects if o.kind == kind]

    def ground_kind(self, x: float, y: float) -> str:
        """The ground under a point (the last patch drawn over it wins; asphalt elsewhere)."""
        kind = "asphalt"
        for g in self.ground:
            if g.rect.distance(np.array([[x, y]]))[0] == 0.0:
                kind = g.kind
        return kind


def _l_outline(rect: Rect, cut_x: float, cut_y: float, corner: int) -> tuple[tuple[Rect, ...], np.ndarray]:
    """An L: ``rect`` with a ``cut_x`` × ``cut_y`` notch at corner ``corner`` (0..3, CCW from +x+y)."""
    hx, hy = rect.sx / 2, rect.sy / 2
    sxn, syn = (1, -1, -1, 1)[corner], (1, 1, -1, -1)[corner]
    # local outline with the notch at (+x, +y), then mirrored to the corner
    local = np.array(
        [[hx, hy - cut_y], [hx - cut_x, hy - cut_y], [hx - cut_x, hy], [-hx, hy], [-hx, -hy], [hx, -hy]], dtype=float
    )
    local[:, 0] *= sxn
    local[:, 1] *= syn
    if sxn * syn < 0:  # a mirror reverses the winding
        local = local[::-1]
    # two rectangles: the full-width band without the notch, and the remaining block
    band = ((-cut_y / 2) * syn, rect.sy - cut_y)  # centre y, size y of the band (full width)
    block = ((-cut_x / 2) * sxn, rect.sx - cut_x)  # centre x, size x of the block over the notch row
    c, s = math.cos(rect.yaw), math.sin(rect.yaw)

    def world(lx: float, ly: float) -> tuple[float, float]:
        return rect.cx + lx * c - ly * s, rect.cy + lx * s + ly * c

    p1 = world(0.0, band[0])
    p2 = world(block[0], (hy - cut_y / 2) * syn)
    parts = (Rect(*p1, rect.sx, band[1], rect.yaw), Rect(*p2, block[1], cut_y, rect.yaw))
    outline = np.array([world(x, y) for x, y in local])
    return parts, outline


def _building(rng: np.random.Generator, lot: Rect, k: int) -> Building:
    sx = float(rng.uniform(6.0, min(12.0, lot.sx - 5.0)))
    sy = float(rng.uniform(6.0, min(12.0, lot.sy - 5.0)))
    yaw = float(rng.uniform(-0.21, 0.21))
    cx = lot.cx + float(rng.uniform(-1.0, 1.0))
    cy = lot.cy + float(rng.uniform(-1.0, 1.0))
    rect = Rect(cx, cy, sx, sy, yaw)
    height = float(rng.uniform(3.0, 7.0))
    variant = int(rng.integers(0, 4))
    if rng.random() < 0.45:
        cut_x = float(rng.uniform(0.35, 0.55)) * sx
        cut_y = float(rng.uniform(0.35, 0.55)) * sy
        parts, outline = _l_outline(rect, cut_x, cut_y, int(rng.integers(0, 4)))
        return Building(f"building_{k}", "L", parts, tuple(map(tuple, outline)), height, variant)
    return Building(f"building_{k}", "box", (rect,), tuple(map(tuple, rect.corners())), height, variant)


def generate_town(split: str = "test", index: int = 0) -> Town:
    """Draw town ``index`` of ``split``: the same arguments give the same town."""
    seed = town_seed(split, index)
    rng = np.random.default_rng(seed)
    h = HALF_SIZE
    # 4 × 3 lots between streets 8 m wide (a street also runs around the square)
    cols, rows, street = 4, 3, 8.0
    lot_w = (2 * h - (cols + 1) * street) / cols
    lot_h = (2 * h - (rows + 1) * street) / rows
    lots = [
        Rect(
            -h + street + lot_w / 2 + i * (lot_w + street), -h + street + lot_h / 2 + j * (lot_h + street), lot_w, lot_h
        )
        for j in range(rows)
        for i in range(cols)
    ]
    ground: list[GroundPatch] = [GroundPatch("asphalt", Rect(0.0, 0.0, 2 * h + 30.0, 2 * h + 30.0), 0)]
    station = int(rng.integers(0, len(lots)))
    buildings: list[Building] = []
    for k, lot in enumerate(lots):
        kind = "concrete" if k == station or rng.random() < 0.5 else "grass"
        ground.append(GroundPatch(kind, lot, int(rng.integers(0, 3))))
        if k == station:
            kiosk = Rect(lot.cx + lot.sx / 2 - 3.5, lot.cy + lot.sy / 2 - 3.0, 5.0, 4.0, 0.0)
            buildings.append(Building(f"building_{k}", "box", (kiosk,), tuple(map(tuple, kiosk.corners())), 3.0, 0))
        else:
            buildings.append(_building(rng, lot, k))

    objects: list[TownObject] = []

    def clear(x: float, y: float, radius: float) -> bool:
        if abs(x) > h + 2 or abs(y) > h + 2:
            return False
        p = np.array([[x, y]])
        if any(b.distance(p)[0] < radius + 1.2 for b in buildings):
            return False
        return all(o.footprint.distance(p)[0] >= radius + 1.5 for o in objects)

    def place(kind: str, x: float, y: float, yaw: float) -> bool:
        radius = 0.5 * math.hypot(*OBJECT_SIZES[kind][:2])
        if not clear(x, y, radius):
            return False
        objects.append(TownObject(f"{kind}_{len(objects)}", kind, x, y, yaw, int(rng.integers(0, 4))))
        return True

    # gas pumps: an island of 2–3 in the station lot
    slot = lots[station]
    n_pumps = int(rng.integers(2, 4))
    for i in range(n_pumps):
        place("gas_pump", slot.cx - 2.5 + 2.5 * i, slot.cy - 1.5, 0.0)
    # cars parked along the streets, heading along them
    street_x = [-h + street / 2 + i * (lot_w + street) for i in range(cols + 1)]
    street_y = [-h + street / 2 + j * (lot_h + street) for j in range(rows + 1)]
    target, tries = int(rng.integers(7, 11)), 0
    while sum(o.kind == "car" for o in objects) < target and tries < 400:
        tries += 1
        side = float(rng.choice([-2.2, 2.2]))
        if rng.random() < 0.5:
            x, y, yaw = float(rng.choice(street_x)) + side, float(rng.uniform(-h + 4, h - 4)), math.pi / 2
        else:
            x, y, yaw = float(rng.uniform(-h + 4, h - 4)), float(rng.choice(street_y)) + side, 0.0
        place("car", x, y, yaw + float(rng.choice([0.0, math.pi])) + float(rng.normal(0, 0.05)))
    # barrels anywhere free; hydrants near lot corners
    target, tries = int(rng.integers(10, 15)), 0
    while sum(o.kind == "traffic_barrel" for o in objects) < target and tries < 600:
        tries += 1
        place("traffic_barrel", float(rng.uniform(-h + 1, h - 1)), float(rng.uniform(-h + 1, h - 1)), 0.0)
    target, tries = int(rng.integers(5, 8)), 0
    while sum(o.kind == "fire_hydrant" for o in objects) < target and tries < 400:
        tries += 1
        lot = lots[int(rng.integers(0, len(lots)))]
        cx, cy = lot.corners()[int(rng.integers(0, 4))]
        place("fire_hydrant", float(cx + rng.normal(0, 0.8)), float(cy + rng.normal(0, 0.8)), 0.0)
    return Town(split, index, seed, tuple(buildings), tuple(objects), tuple(ground), h, tuple(lots))


__all__ = [
    "CLASSES",
    "GROUND_KINDS",
    "OBJECT_KINDS",
    "OBJECT_SIZES",
    "Building",
    "GroundPatch",
    "Rect",
    "Town",
    "TownObject",
    "generate_town",
    "town_seed",
]
