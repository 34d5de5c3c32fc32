"""The digital twin: a PyBullet (DIRECT) world built from a skiros world model.

Every physical element with a size becomes a body at its world pose: furniture, pallets and
other containers are static, a container with compartments is an open box of thin walls (each
compartment adds its divider walls), parts (``skiros:Part``) are dynamic bodies with their
``skiros:mass``, shaped by ``skiros:meshUri`` (a mesh file: found next to the ontology or scene
file that names it, in an installed package with ``package://NAME/...``, or in ``mesh_dirs``, see
:mod:`skiros.world.model_files`; a concave one collides as its convex parts, see
:mod:`devices.sim.collision_mesh`) or ``skiros:shapeType`` (box, cylinder, sphere; default box). The robot comes from its URDF
(:mod:`devices.sim.robot`). Time advances in fixed steps (1/240 s by default) only when the
world is stepped — by a :class:`PhysicsClock`, so a skill manager ticking with that clock
drives the simulation. Nothing here is random unless drawn from ``world.rng`` (seeded).

The sim follows the world model (:meth:`SimWorld.sync_from_world_model`): elements added or
removed there appear or vanish here, static objects moved there move here. It never writes
back; skills and primitives never read it (ground truth is for :mod:`devices.sim.scoring`).
Elements with ``skiros:fromPerception true`` (parts a skill found with a camera) get no body:
the simulator already has the real object (e.g. from :mod:`devices.sim.pallet_load`).
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Iterable
from pathlib import Path
from typing import Protocol

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from devices.sim.collision_mesh import collision_file
from devices.sim.lighting import SceneLighting
from devices.sim.quiet import quiet_output
from devices.sim.robot import MODELS_DIR, MissingModelFileError, SimModelError
from skiros.core.clock import SimClock
from skiros.world import namespaces as ns
from skiros.world.model_files import ModelFileError, model_path, resolve_model_uri
from skiros.world.pose import Pose
from skiros.world.rdf_io import Value
from skiros.world.world_model import WorldModel

log = logging.getLogger(__name__)

SKIROS = ns.SKIROS
PHYSICAL_OBJECT = SKIROS + "PhysicalObject"
PART = SKIROS + "Part"
DEVICE = SKIROS + "Device"
MOBILE_BASE = SKIROS + "MobileBase"
CONTAINER = SKIROS + "Container"
COMPARTMENT = SKIROS + "Compartment"
FROM_PERCEPTION = SKIROS + "fromPerception"

#: thickness of the walls and floor of open boxes (kitting boxes, compartments), metres
WALL = 0.005

_COLORS = {
    PART: (0.85, 0.45, 0.15, 1.0),
    COMPARTMENT: (0.35, 0.55, 0.8, 1.0),
    CONTAINER: (0.55, 0.4, 0.25, 1.0),
    MOBILE_BASE: (0.3, 0.3, 0.3, 1.0),
}
_DEFAULT_COLOR = (0.7, 0.7, 0.68, 1.0)


class StepListener(Protocol):
    """A device that acts on every physics step (sets motor targets, monitors, moves)."""

    def before_step(self, t: float) -> None: ...

    def after_step(self, t: float) -> None: ...


def to_bullet(pose: Pose) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    return tuple(pose.position), tuple(pose.orientation)  # type: ignore[return-value]


def from_bullet(position: Iterable[float], orientation: Iterable[float]) -> Pose:
    return Pose(tuple(float(v) for v in position), tuple(float(v) for v in orientation))  # type: ignore[arg-type]


class SimWorld:
    """A deterministic PyBullet world mirroring the physical elements of a world model.

    ``body_of(element)`` / ``element_of(body)`` map element IRIs to body ids both ways.
    ``mesh_dirs`` are folders where relative ``skiros:meshUri`` values are looked up (after the
    folder of the file that names the mesh and the current directory, before
    ``devices/sim/models``, which ships stand-in meshes of the kitting parts:
    ``parts/alternator.obj``, ``parts/compressor.obj``).
    """

    def __init__(
        self,
        wm: WorldModel,
        *,
        seed: int = 0,
        time_step: float = 1.0 / 240.0,
        gravity: float = -9.81,
        mesh_dirs: Iterable[str | Path] = (),
        auto_sync: bool = True,
        solver_iterations: int = 100,
    ) -> None:
        self.wm = wm
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.time_step = time_step
        self.mesh_dirs = [*(Path(d) for d in mesh_dirs), MODELS_DIR]
        with quiet_output():  # PyBullet prints argv[0]= when it connects
            self.bc = BulletClient(connection_mode=p.DIRECT)
        #: the PyBullet client id (for code that calls pybullet functions directly)
        self.client: int = self.bc._client
        self.bc.resetSimulation()
        self.bc.setPhysicsEngineParameter(
            fixedTimeStep=time_step, numSolverIterations=solver_iterations, deterministicOverlappingPairs=1
        )
        self.bc.setGravity(0.0, 0.0, gravity)
        self.steps = 0
        self.lock = threading.RLock()
        self._bodies: dict[str, int] = {}
        self._elements: dict[int, str] = {}
        self._static_poses: dict[str, Pose] = {}
        self._listeners: list[StepListener] = []
        #: elements whose bodies the mobile base moves (the sync leaves their poses alone)
        self.carried: set[str] = set()
        #: elements simulated otherwise (the robot and its devices): no body from their size
        self.skip: set[str] = set()
        #: bodies the world model does not know (a pallet load, :mod:`devices.sim.pallet_load`), by name
        self.unmodeled: dict[str, int] = {}
        #: how the cameras light the scene (:class:`devices.sim.lighting.SceneLighting`); None: the
        #: renderer's even default light and a noiseless image
        self.lighting: SceneLighting | None = None
        self._dirty = False
        self._subscription = None
        with self.lock:
            self._build()
        if auto_sync and hasattr(wm, "subscribe"):
            self._subscription = wm.subscribe(self._on_change)

    # -- time -------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated seconds since the world was built."""
        return self.steps * self.time_step

    def add_listener(self, listener: StepListener) -> None:
        self._listeners.append(listener)

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` fixed steps (devices act before and after each)."""
        with self.lock:
            for _ in range(n):
                if self._dirty:
                    self.sync_from_world_model()
                t = self.time
                for listener in self._listeners:
                    listener.before_step(t)
                self.bc.stepSimulation()
                self.steps += 1
                t = self.time
                for listener in self._listeners:
                    listener.after_step(t)

    # -- elements and bodies ----------------------------------------------------------
    def body_of(self, element: str) -> int:
        """The body id of an element (full IRI or prefixed name)."""
        iri = self.wm.iri(element)
        try:
            return self._bodies[iri]
        except KeyError:
            raise KeyError(f"no body for {element} in the simulation") from None

    def element_of(self, body: int) -> str | None:
        return self._elements.get(body)

    def bodies(self) -> dict[str, int]:
        """Element IRI → body id of every simulated element."""
        return dict(self._bodies)

    def register(self, element: str, body: int) -> None:
        """Record that ``body`` represents ``element`` (robots register their arm element)."""
        self._bodies[element] = body
        self._elements[body] = element

    def body_pose(self, body: int) -> Pose:
        pos, orn = self.bc.getBasePositionAndOrientation(body)
        return from_bullet(pos, orn)

    def set_body_pose(self, body: int, pose: Pose) -> None:
        self.bc.resetBasePositionAndOrientation(body, *to_bullet(pose))

    # -- building ---------------------------------------------------------------------
    def _wanted(self) -> list[str]:
        wm = self.wm
        out = []
        for e in wm.instances_of(PHYSICAL_OBJECT):
            if e in self.skip:
                continue
            if wm.is_a(e, DEVICE) and not wm.is_a(e, MOBILE_BASE):
                continue  # arms, grippers, cameras: simulated by their models
            if wm.property(e, FROM_PERCEPTION) is True:
                continue  # a part found by perception: the simulator has the real one
            if _size(wm, e) is None:
                continue
            out.append(e)
        return out

    def _build(self) -> None:
        for e in self._wanted():
            self._add(e)

    def _add(self, e: str) -> int:
        wm = self.wm
        size = _size(wm, e)
        assert size is not None
        pose = wm.pose_of(e)
        color = _color(wm, e)
        if wm.is_a(e, PART):
            body = self._part_body(e, size, pose, color)
        else:
            body = self._static_body(e, size, pose, color)
            self._static_poses[e] = pose
        self.register(e, body)
        return body

    def _remove(self, e: str) -> None:
        body = self._bodies.pop(e)
        self._elements.pop(body, None)
        self._static_poses.pop(e, None)
        self.bc.removeBody(body)

    def _static_body(self, e: str, size: tuple[float, float, float], pose: Pose, color: tuple) -> int:
        wm = self.wm
        shape = str(wm.property(e, SKIROS + "shapeType", "") or "").lower()
        compartments = [c for c in wm.children_of(e) if wm.is_a(c, COMPARTMENT) and _size(wm, c)]
        if wm.is_a(e, COMPARTMENT) or shape == "walls":
            boxes = _walls(size, floor=False)
        elif shape in ("open_box", "tray") or (wm.is_a(e, CONTAINER) and compartments and shape != "box"):
            boxes = _walls(size, floor=True)
        else:
            boxes = [((0.0, 0.0, 0.0), (size[0] / 2, size[1] / 2, size[2] / 2))]
        return self._compound(boxes, pose, mass=0.0, color=color)

    def _compound(
        self,
        boxes: list[tuple[tuple[float, float, float], tuple[float, float, float]]],
        pose: Pose,
        mass: float,
        color: tuple,
    ) -> int:
        bc = self.bc
        if len(boxes) == 1 and boxes[0][0] == (0.0, 0.0, 0.0):
            col = bc.createCollisionShape(p.GEOM_BOX, halfExtents=boxes[0][1])
            vis = bc.createVisualShape(p.GEOM_BOX, halfExtents=boxes[0][1], rgbaColor=color)
        else:
            n = len(boxes)
            col = bc.createCollisionShapeArray(
                [p.GEOM_BOX] * n, halfExtents=[b[1] for b in boxes], collisionFramePositions=[b[0] for b in boxes]
            )
            vis = bc.createVisualShapeArray(
                [p.GEOM_BOX] * n,
                halfExtents=[b[1] for b in boxes],
                visualFramePositions=[b[0] for b in boxes],
                rgbaColors=[color] * n,
            )
        return bc.createMultiBody(mass, col, vis, *to_bullet(pose))

    def _part_body(self, e: str, size: tuple[float, float, float], pose: Pose, color: tuple) -> int:
        wm, bc = self.wm, self.bc
        mass = float(_prop(wm, e, SKIROS + "mass") or 1.0)
        mesh = _prop(wm, e, SKIROS + "meshUri")
        shape = str(_prop(wm, e, SKIROS + "shapeType") or "box").lower()
        if mesh:
            path = self.resolve_mesh(str(mesh), e)
            col = self.mesh_collision_shape(path)
            vis = bc.createVisualShape(p.GEOM_MESH, fileName=str(path), rgbaColor=color)
        elif shape == "cylinder":
            radius = min(size[0], size[1]) / 2
            col = bc.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=size[2])
            vis = bc.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=size[2], rgbaColor=color)
        elif shape == "sphere":
            col = bc.createCollisionShape(p.GEOM_SPHERE, radius=min(size) / 2)
            vis = bc.createVisualShape(p.GEOM_SPHERE, radius=min(size) / 2, rgbaColor=color)
        else:
            half = (size[0] / 2, size[1] / 2, size[2] / 2)
            col = bc.createCollisionShape(p.GEOM_BOX, halfExtents=half)
            vis = bc.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=color)
        body = bc.createMultiBody(mass, col, vis, *to_bullet(pose))
        bc.changeDynamics(body, -1, lateralFriction=1.0, spinningFriction=0.01, rollingFriction=0.0)
        return body

    def resolve_mesh(self, uri: str, element: str = "") -> Path:
        """The file of ``element``'s ``skiros:meshUri`` (an element, or the template it comes
        from): ``package://``, absolute, ``file://``, or relative to the file that names it, the
        current folder or one of ``mesh_dirs`` (:func:`skiros.world.model_files.model_path`).
        Raises :class:`MissingModelFileError` naming it and where it looked."""
        try:
            if element:
                return model_path(self.wm, element, uri, self.mesh_dirs)
            return resolve_model_uri(uri, dirs=self.mesh_dirs)
        except ModelFileError as exc:
            raise MissingModelFileError(f"mesh not found: {exc}") from None

    def mesh_collision_shape(self, path: Path) -> int:
        """A collision shape of the mesh: its convex parts when it is concave (V-HACD, cached),
        else its hull (:mod:`devices.sim.collision_mesh`)."""
        return self.bc.createCollisionShape(p.GEOM_MESH, fileName=str(collision_file(path)))

    # -- following the world model ----------------------------------------------------
    def _on_change(self, change: object) -> None:
        self._dirty = True

    def sync_from_world_model(self, wm: WorldModel | None = None) -> None:
        """Follow the world model: add bodies for new elements, remove those of deleted ones,
        move static bodies the world model moved (not those the base carries). Dynamic parts
        keep their simulated state: physics, not the world model, decides where they are."""
        if wm is not None:
            self.wm = wm
        with self.lock:
            self._dirty = False
            wanted = set(self._wanted())
            robots = {e for e in self._bodies if e in self.skip}
            for e in list(self._bodies):
                if e not in wanted and e not in robots:
                    self._remove(e)
            for e in sorted(wanted - set(self._bodies)):
                self._add(e)
            for e, old in list(self._static_poses.items()):
                if e in self.carried:
                    continue
                new = self.wm.pose_of(e)
                if new != old:
                    self.set_body_pose(self._bodies[e], new)
                    self._static_poses[e] = new

    def close(self) -> None:
        """Disconnect from PyBullet and stop following the world model."""
        if self._subscription is not None:
            self._subscription.cancel()
            self._subscription = None
        if self.bc._client >= 0:
            self.bc.disconnect()
            self.bc._client = -1


class PhysicsClock(SimClock):
    """A simulated clock whose :meth:`advance` steps the physics of a :class:`SimWorld`.

    Time that is not a whole number of physics steps carries over to the next call, so the
    physics never runs ahead of the clock and lags it by less than one step.
    """

    def __init__(self, world: SimWorld, start: float = 0.0) -> None:
        super().__init__(start)
        self.world = world
        self._pending = 0.0
        self._step_lock = threading.Lock()

    def advance(self, seconds: float) -> None:
        if seconds < 0 or not math.isfinite(seconds):
            raise ValueError(f"a clock advances by a finite, non-negative time, not {seconds}")
        with self._step_lock:
            self._pending += seconds
            n = int(self._pending / self.world.time_step + 1e-9)
            self._pending -= n * self.world.time_step
            self.world.step(n)
        super().advance(seconds)


# -- helpers ----------------------------------------------------------------------------
def _prop(wm: WorldModel, e: str, prop: str) -> Value | None:
    """A property of an element, else of its ``skiros:fromTemplate`` individual."""
    value = wm.property(e, prop)
    if value is not None:
        return value
    template = wm.property(e, ns.FROM_TEMPLATE)
    if template:
        for pred, obj, _ in wm.ontology.individual_statements(str(template)):
            if pred == prop:
                return obj
    return None


def _size(wm: WorldModel, e: str) -> tuple[float, float, float] | None:
    values = [_prop(wm, e, p_) for p_ in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
    if any(v is None for v in values):
        return None
    size = tuple(float(v) for v in values)  # type: ignore[arg-type]
    if not all(math.isfinite(s) and s > 0 for s in size):
        raise SimModelError(f"{wm.ns.compact(e)}: size {size} must be positive")
    return size  # type: ignore[return-value]


def _color(wm: WorldModel, e: str) -> tuple[float, float, float, float]:
    raw = wm.property(e, SKIROS + "color")
    if raw:
        try:
            rgba = tuple(float(v) for v in str(raw).split())
            if len(rgba) == 4:
                return rgba
        except ValueError:
            pass
        log.warning("%s: ignoring skiros:color %r (want four numbers 0..1)", e, raw)
    for cls in (PART, COMPARTMENT, MOBILE_BASE, CONTAINER):
        if wm.is_a(e, cls):
            return _COLORS[cls]
    return _DEFAULT_COLOR


def _walls(size: tuple[float, float, float], *, floor: bool) -> list[tuple[tuple[float, float, float], tuple]]:
    """Thin boxes (centre, half extents) forming an open-topped box of bounding box ``size``."""
    sx, sy, sz = (s / 2 for s in size)
    t = min(WALL, sx / 4, sy / 4) / 2
    boxes = [
        ((sx - t, 0.0, 0.0), (t, sy, sz)),
        ((-sx + t, 0.0, 0.0), (t, sy, sz)),
        ((0.0, sy - t, 0.0), (sx - 2 * t, t, sz)),
        ((0.0, -sy + t, 0.0), (sx - 2 * t, t, sz)),
    ]
    if floor:
        boxes.append(((0.0, 0.0, -sz + t), (sx - 2 * t, sy - 2 * t, t)))
    return boxes


__all__ = ["MissingModelFileError", "PhysicsClock", "SimModelError", "SimWorld", "StepListener"]
