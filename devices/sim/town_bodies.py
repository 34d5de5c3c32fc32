"""The PyBullet bodies of a generated town (:mod:`devices.sim.town`), with procedural textures.

Every building part is a static textured box (façade colour and a grid of windows), ground
patches are thin textured boxes (grass, asphalt, concrete), cars are a body and a darker cabin,
traffic barrels are orange cylinders with white bands, fire hydrants red or yellow cylinders with a
cap, gas pumps white boxes with a red top band. Textures are drawn once per class and variant from
a fixed seed and written as PNGs into a cache folder (PyBullet loads textures from files).

:attr:`TownWorld.labels` maps body ids to the class labels of :data:`devices.sim.town.CLASSES`:
the simulator's segmentation thereby labels training images and scores perception; the robot's
perception never reads it.
"""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from devices.sim.quiet import quiet_output
from devices.sim.town import Building, GroundPatch, Town, TownObject

#: one collision/visual shape of a body: (pybullet geometry, its keyword arguments, offset from the body origin)
_Shape = tuple[int, dict[str, Any], tuple[float, float, float]]

TEXTURE_SIZE = 64
#: façade, ground, car and hydrant colours per variant (RGB 0-255)
PALETTES: dict[str, list[tuple[int, int, int]]] = {
    "wall": [(196, 182, 156), (150, 150, 156), (165, 102, 78), (214, 212, 202)],
    "grass": [(78, 128, 52), (96, 140, 60), (70, 110, 48)],
    "asphalt": [(74, 74, 78)],
    "concrete": [(178, 176, 168), (190, 186, 176), (165, 165, 160)],
    "car": [(176, 32, 30), (40, 64, 150), (222, 222, 222), (42, 42, 46)],
    "traffic_barrel": [(242, 108, 22)],
    "fire_hydrant": [(200, 36, 28), (222, 186, 34), (200, 36, 28), (222, 186, 34)],
    "gas_pump": [(232, 232, 228)],
}


def _texture(kind: str, variant: int) -> np.ndarray:
    """The texture image (H, W, 3) uint8 of a class and variant (deterministic)."""
    palette = PALETTES[kind]
    base = np.array(palette[variant % len(palette)], dtype=float)
    rng = np.random.default_rng(int(hashlib.sha1(f"{kind}:{variant}".encode()).hexdigest()[:8], 16))
    n = TEXTURE_SIZE
    img = np.tile(base, (n, n, 1))
    if kind == "wall":
        img += rng.normal(0, 6, (n, n, 1))
        for r0 in range(8, n - 8, 16):  # a grid of windows
            for c0 in range(6, n - 6, 12):
                img[r0 : r0 + 7, c0 : c0 + 6] = np.array((58.0, 66.0, 80.0)) + rng.normal(0, 4, 3)
    elif kind == "grass":
        img += rng.normal(0, 16, (n, n, 1)) * (0.6, 1.0, 0.5)
    elif kind == "asphalt":
        img += rng.normal(0, 9, (n, n, 1))
    elif kind == "concrete":
        img += rng.normal(0, 5, (n, n, 1))
        img[::16] -= 35
        img[:, ::16] -= 35
    elif kind == "traffic_barrel":
        for r0 in (n // 5, n // 2):  # two reflective bands
            img[r0 : r0 + n // 8] = (238, 238, 232)
        img += rng.normal(0, 4, (n, n, 1))
    elif kind == "gas_pump":
        img[: n // 4] = (190, 30, 30)
        img[n // 3 : n // 3 + n // 6, n // 4 : 3 * n // 4] = (40, 44, 50)  # the display
        img += rng.normal(0, 3, (n, n, 1))
    else:  # car, hydrant: a painted surface
        img += rng.normal(0, 5, (n, n, 1))
    return np.clip(img, 0, 255).astype(np.uint8)


def texture_file(kind: str, variant: int, folder: Path | None = None) -> Path:
    """The PNG of a class's texture in the cache folder (written once)."""
    from PIL import Image

    folder = folder or Path(tempfile.gettempdir()) / "skiros_town_textures"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{kind}_{variant}_{TEXTURE_SIZE}.png"
    if not path.is_file():
        tmp = path.with_suffix(f".{np.random.default_rng().integers(1 << 30)}.tmp.png")
        Image.fromarray(_texture(kind, variant)).save(tmp)
        tmp.replace(path)
    return path


class TownWorld:
    """A PyBullet (DIRECT) world holding one town's static bodies."""

    def __init__(self, town: Town, *, texture_dir: Path | None = None) -> None:
        self.town = town
        with quiet_output():
            self.bc = BulletClient(connection_mode=p.DIRECT)
        self.client: int = self.bc._client
        self.bc.resetSimulation()
        self._texture_dir = texture_dir
        self._textures: dict[tuple[str, int], int] = {}
        #: body id → class label (for training labels and scoring only)
        self.labels: dict[int, str] = {}
        #: body id → the town element it shows (building or object id; ground patches: their kind)
        self.names: dict[int, str] = {}
        for g in town.ground:
            self._ground(g)
        for b in town.buildings:
            self._building(b)
        for o in town.objects:
            self._object(o)

    # -- bodies -----------------------------------------------------------------------
    def _tex(self, kind: str, variant: int) -> int:
        key = (kind, variant % len(PALETTES[kind]))
        if key not in self._textures:
            self._textures[key] = self.bc.loadTexture(str(texture_file(*key, self._texture_dir)))
        return self._textures[key]

    def _body(
        self,
        shapes: list[_Shape],
        position: tuple[float, float, float],
        yaw: float,
        colors: list[tuple[float, float, float, float]],
    ) -> int:
        bc = self.bc
        orn = bc.getQuaternionFromEuler((0.0, 0.0, yaw))
        if len(shapes) == 1:
            kind, args, offset = shapes[0]
            col = bc.createCollisionShape(kind, collisionFramePosition=offset, **_collision_args(kind, args))
            vis = bc.createVisualShape(kind, visualFramePosition=offset, rgbaColor=colors[0], **args)
            return bc.createMultiBody(0.0, col, vis, position, orn)
        # several shapes: a base and fixed links (each link keeps its own colour and texture)
        base_kind, base_args, base_off = shapes[0]
        col0 = bc.createCollisionShape(
            base_kind, collisionFramePosition=base_off, **_collision_args(base_kind, base_args)
        )
        vis0 = bc.createVisualShape(base_kind, visualFramePosition=base_off, rgbaColor=colors[0], **base_args)
        cols, viss, offs = [], [], []
        for (kind, args, off), color in zip(shapes[1:], colors[1:], strict=True):
            cols.append(bc.createCollisionShape(kind, **_collision_args(kind, args)))
            viss.append(bc.createVisualShape(kind, rgbaColor=color, **args))
            offs.append(off)
        n = len(cols)
        return bc.createMultiBody(
            0.0,
            col0,
            vis0,
            position,
            orn,
            linkMasses=[0.0] * n,
            linkCollisionShapeIndices=cols,
            linkVisualShapeIndices=viss,
            linkPositions=offs,
            linkOrientations=[(0.0, 0.0, 0.0, 1.0)] * n,
            linkInertialFramePositions=[(0.0, 0.0, 0.0)] * n,
            linkInertialFrameOrientations=[(0.0, 0.0, 0.0, 1.0)] * n,
            linkParentIndices=[0] * n,
            linkJointTypes=[p.JOINT_FIXED] * n,
            linkJointAxis=[(0.0, 0.0, 1.0)] * n,
        )

    def _register(self, body: int, label: str, name: str) -> None:
        self.labels[body] = label
        self.names[body] = name

    def _ground(self, g: GroundPatch) -> None:
        top = 0.0 if g.kind == "asphalt" else 0.02
        thick = 0.1
        r = g.rect
        box = (p.GEOM_BOX, {"halfExtents": (r.sx / 2, r.sy / 2, thick / 2)}, (0.0, 0.0, 0.0))
        body = self._body([box], (r.cx, r.cy, top - thick / 2), r.yaw, [(1.0, 1.0, 1.0, 1.0)])
        self.bc.changeVisualShape(body, -1, textureUniqueId=self._tex(g.kind, g.variant))
        self._register(body, g.kind, g.kind)

    def _building(self, b: Building) -> None:
        for r in b.parts:
            box = (p.GEOM_BOX, {"halfExtents": (r.sx / 2, r.sy / 2, b.height / 2)}, (0.0, 0.0, 0.0))
            body = self._body([box], (r.cx, r.cy, b.height / 2), r.yaw, [(1.0, 1.0, 1.0, 1.0)])
            self.bc.changeVisualShape(body, -1, textureUniqueId=self._tex("wall", b.variant))
            self._register(body, "wall", b.id)

    def _object(self, o: TownObject) -> None:
        white = (1.0, 1.0, 1.0, 1.0)
        sx, sy, sz = o.size
        if o.kind == "car":
            body_h, cabin_h = 0.8, sz - 0.8 - 0.25
            shapes: list[_Shape] = [
                (p.GEOM_BOX, {"halfExtents": (sx / 2, sy / 2, body_h / 2)}, (0.0, 0.0, 0.25 + body_h / 2)),
                (
                    p.GEOM_BOX,
                    {"halfExtents": (sx * 0.27, sy * 0.45, cabin_h / 2)},
                    (-0.2, 0.0, 0.25 + body_h + cabin_h / 2),
                ),
            ]
            body = self._body(shapes, (o.x, o.y, 0.0), o.yaw, [white, (0.32, 0.36, 0.42, 1.0)])
            self.bc.changeVisualShape(body, -1, textureUniqueId=self._tex("car", o.variant))
        elif o.kind == "traffic_barrel":
            shapes = [(p.GEOM_CYLINDER, {"radius": sx / 2, "length": sz}, (0.0, 0.0, sz / 2))]
            body = self._body(shapes, (o.x, o.y, 0.0), o.yaw, [white])
            self.bc.changeVisualShape(body, -1, textureUniqueId=self._tex("traffic_barrel", 0))
        elif o.kind == "fire_hydrant":
            shapes = [
                (p.GEOM_CYLINDER, {"radius": sx * 0.35, "length": sz * 0.8}, (0.0, 0.0, sz * 0.4)),
                (p.GEOM_CYLINDER, {"radius": sx / 2, "length": sz * 0.2}, (0.0, 0.0, sz * 0.9)),
            ]
            r, g, b_ = PALETTES["fire_hydrant"][o.variant % 4]
            color = (r / 255, g / 255, b_ / 255, 1.0)
            body = self._body(shapes, (o.x, o.y, 0.0), o.yaw, [white, color])
            self.bc.changeVisualShape(body, -1, textureUniqueId=self._tex("fire_hydrant", o.variant))
        else:  # gas pump
            shapes = [(p.GEOM_BOX, {"halfExtents": (sx / 2, sy / 2, sz / 2)}, (0.0, 0.0, sz / 2))]
            body = self._body(shapes, (o.x, o.y, 0.0), o.yaw, [white])
            self.bc.changeVisualShape(body, -1, textureUniqueId=self._tex("gas_pump", 0))
        self._register(body, o.kind, o.id)

    # -- rays -------------------------------------------------------------------------
    def ray_test(self, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cast rays (N, 3) → (N,) hit fractions (1 = no hit) and (N,) body ids (-1 = none)."""
        fractions = np.ones(len(starts))
        bodies = np.full(len(starts), -1, dtype=np.int64)
        batch = 16_000
        for i in range(0, len(starts), batch):
            hits = self.bc.rayTestBatch(starts[i : i + batch].tolist(), ends[i : i + batch].tolist(), numThreads=1)
            for k, h in enumerate(hits):
                if h[0] >= 0:
                    bodies[i + k] = h[0]
                    fractions[i + k] = h[2]
        return fractions, bodies

    def close(self) -> None:
        if self.bc._client >= 0:
            self.bc.disconnect()
            self.bc._client = -1


def _collision_args(kind: int, visual: dict[str, Any]) -> dict[str, Any]:
    if kind == p.GEOM_CYLINDER:
        return {"radius": visual["radius"], "height": visual["length"]}
    return dict(visual)


__all__ = ["PALETTES", "TownWorld", "texture_file"]
