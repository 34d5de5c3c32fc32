"""Collision checking with coal: the arm's links as convex hulls against the scene's boxes.

The arm's collision meshes become coal convex hulls (≈ 100× faster than meshes); pairs of
links on the same or adjacent joints are never checked (they touch by construction).
Scene obstacles come from the world model: every element with ``sizeX/Y/Z`` is a box at
``wm.pose_of(element)`` (a container: a tray open at the top), expressed in the arm's base
frame (the pose of ``base_element``),
except the arm's own elements (the base element, its ancestors and its subtree — a part
in the gripper is in that subtree) and any ``ignore`` list.

Yes/no queries run through coal's dynamic AABB tree (pinocchio's tree broad-phase manager),
which prunes far pairs before the narrow phase: 17 µs instead of 60 µs per configuration in
the lab. Known limit (pinocchio forces ``distance_upper_bound = 1e-6`` on every coal
request): GJK's early exit then misses a few deep convex–convex penetrations depending on its
warm start — ≈ 0.1 % of random UR10 configurations, with or without the broad phase.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from primitives.motion.kinematics import ModelError, RobotModel, pose_to_se3
from skiros.world import namespaces as ns
from skiros.world.interfaces.physical import CollisionObject
from skiros.world.pose import Pose
from skiros.world.world_model import WorldModel

#: Largest joint step (rad) between two configurations checked along a path.
DENSE_STEP = math.radians(1.0)
CONTAINER, COMPARTMENT = ns.SKIROS + "Container", ns.SKIROS + "Compartment"


@dataclass(frozen=True)
class Obstacle:
    """A box obstacle: ``size`` (x, y, z) in metres, centred at ``pose`` (arm base frame)."""

    name: str
    size: tuple[float, float, float]
    pose: Pose


@dataclass(frozen=True)
class Contact:
    """A colliding pair of geometries (link or obstacle names)."""

    first: str
    second: str


@dataclass(frozen=True)
class PathCheck:
    """The result of a dense re-check: ``ok``, and where the first collision is."""

    ok: bool
    checked: int
    first_invalid: int | None = None
    q: np.ndarray | None = None
    contacts: tuple[Contact, ...] = ()

    @property
    def message(self) -> str:
        if self.ok:
            return f"{self.checked} configurations collision-free"
        pairs = ", ".join(f"{c.first}–{c.second}" for c in self.contacts) or "joint limits"
        return f"collision at dense sample {self.first_invalid} of {self.checked}: {pairs}"


def obstacles_from_world(
    wm: WorldModel,
    base_element: str,
    *,
    ignore: Iterable[str] = (),
    scene: str | None = None,
    open_containers: bool = True,
    wall: float = 0.01,
) -> list[Obstacle]:
    """Boxes for every element with a size, in the frame of ``base_element`` (the arm's root).

    The arm's own elements (``base_element``, its ancestors and descendants) and ``ignore``
    are left out; ``scene`` limits the search to one subtree. With ``open_containers`` a
    ``skiros:Compartment``, and a container holding compartments (a kitting box), is a tray
    open at its top — a bottom and four walls ``wall`` thick — so the tool can reach inside;
    everything else (a pallet, a table) is a solid box.
    """
    base = wm.iri(base_element)
    skip = {base, *wm.ancestors(base), *wm.descendants(base), *(wm.iri(e) for e in ignore)}
    base_pose = wm.pose_of(base)
    result: list[Obstacle] = []
    for element in wm.instances_of(ns.SPATIAL_THING, scene=scene):
        if element in skip:
            continue
        size = [wm.property(element, p) for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)]
        positive = [s for s in size if isinstance(s, int | float) and s > 0]
        if len(positive) != 3:
            continue
        pose = base_pose.inverse() * wm.pose_of(element)
        dims = (float(positive[0]), float(positive[1]), float(positive[2]))
        name = wm.ns.compact(element)
        if open_containers and _is_open(wm, element):
            result.extend(_tray(name, dims, pose, wall))
        else:
            result.append(Obstacle(name, dims, pose))
    return result


def obstacles_from_collision_objects(objects: Iterable[CollisionObject]) -> list[Obstacle]:
    """Boxes for the collision objects the world model's physical interface gives
    (:meth:`skiros.world.interfaces.PhysicalInterface.collision_world`, asked in the arm's base
    frame): the seam through which a planner uses the world model's collision world instead of
    walking the world itself. Every shape becomes the box of its extent (a cylinder, a mesh too)."""
    return [Obstacle(o.name, o.size, o.pose) for o in objects]


def inflated(obstacles: Iterable[Obstacle], padding: float) -> list[Obstacle]:
    """The obstacles grown by ``padding`` on every side (a clearance the plans keep)."""
    if padding <= 0.0:
        return list(obstacles)
    grow = 2 * padding
    return [Obstacle(o.name, (o.size[0] + grow, o.size[1] + grow, o.size[2] + grow), o.pose) for o in obstacles]


def _is_open(wm: WorldModel, element: str) -> bool:
    if wm.is_a(element, COMPARTMENT):
        return True
    return wm.is_a(element, CONTAINER) and any(wm.is_a(c, COMPARTMENT) for c in wm.children_of(element))


def _tray(name: str, size: tuple[float, float, float], pose: Pose, wall: float) -> list[Obstacle]:
    """A box open at its top (+z): bottom and four walls inside the outer size, centred on ``pose``."""
    sx, sy, sz = size
    t = min(wall, sx / 2, sy / 2, sz / 2)
    parts = [
        ("bottom", (sx, sy, t), (0.0, 0.0, -sz / 2 + t / 2)),
        ("wall-x+", (t, sy, sz), (sx / 2 - t / 2, 0.0, 0.0)),
        ("wall-x-", (t, sy, sz), (-sx / 2 + t / 2, 0.0, 0.0)),
        ("wall-y+", (sx, t, sz), (0.0, sy / 2 - t / 2, 0.0)),
        ("wall-y-", (sx, t, sz), (0.0, -sy / 2 + t / 2, 0.0)),
    ]
    return [Obstacle(f"{name}/{part}", dims, pose * Pose(offset)) for part, dims, offset in parts]


class CollisionChecker:
    """Self- and scene-collision checks of one arm: ``is_valid(q)``, contacts, distances, paths."""

    def __init__(self, robot: RobotModel, obstacles: Iterable[Obstacle] = (), *, padding: float = 0.0) -> None:
        self.robot = robot
        self.padding = padding
        self._robot_geoms = self._load_robot_geometry(robot)
        self.attached: list[Obstacle] = []
        #: counts the scene's changes (obstacles or carried boxes): what callers cache by
        self.revision = 0
        self.set_obstacles(obstacles)

    # -- geometry -------------------------------------------------------------------------
    @staticmethod
    def _load_robot_geometry(robot: RobotModel) -> pin.GeometryModel:
        """The reduced model's collision geometry, with meshes replaced by their convex hulls."""
        full = robot.full_model if robot.full_model is not None else robot.model
        try:
            geom = pin.buildGeomFromUrdf(
                full, str(robot.urdf_path), pin.COLLISION, package_dirs=list(robot.package_dirs)
            )
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"{robot.urdf_path}: collision geometry could not be loaded: {exc}") from exc
        for g in geom.geometryObjects:
            mesh = Path(g.meshPath) if g.meshPath else None
            if mesh is not None and mesh.suffix and not mesh.is_file():
                raise ModelError(f"mesh not found: {mesh} (in {robot.urdf_path})")
        if robot.full_model is not None and robot.locked_joints:
            lock = [robot.full_model.getJointId(n) for n in robot.locked_joints]
            _, geom = pin.buildReducedModel(robot.full_model, geom, lock, robot.q_reference)
        for g in geom.geometryObjects:
            shape = g.geometry
            if isinstance(shape, coal.BVHModelBase):
                shape.buildConvexRepresentation(False)
                shape.convex.computeLocalAABB()  # coal prunes pairs by AABB: a stale one hides contacts
                g.geometry = shape.convex
        return geom

    def set_obstacles(self, obstacles: Iterable[Obstacle]) -> None:
        """Replace the scene: rebuild the geometry model and its pair list."""
        self.obstacles = list(obstacles)
        self._rebuild()

    def attach(self, boxes: Iterable[Obstacle]) -> None:
        """Replace the boxes carried by the tool (a gripper, a grasped part): ``pose`` is in the
        tool frame. They move with the tool and are checked like links (against the scene and
        the non-adjacent links)."""
        self.attached = list(boxes)
        self._rebuild()

    def _rebuild(self) -> None:
        self.revision += 1
        geom = self._geometry(self.padding)
        model = self.robot.model
        self.geom = geom
        self.geom_data = pin.GeometryData(geom)
        self.data = model.createData()
        # the yes/no queries go through coal's dynamic AABB tree (it keeps the pair list):
        # ≈ 3× fewer narrow-phase calls than testing every pair, same answers (tested)
        self._broad_data = pin.GeometryData(geom)
        self._broad_model_data = model.createData()
        self._broadphase = pin.TreeBroadPhaseManager_DynamicAABBTreeCollisionManager(model, geom, self._broad_data)
        #: batch checkers by clearance, built when first used
        self._pools: dict[float, pin.TreeBroadPhaseManagerPool_DynamicAABBTreeCollisionManager] = {}

    def _geometry(self, padding: float) -> pin.GeometryModel:
        """The arm's links, the carried boxes and the obstacles grown by ``padding``, with the
        pairs to check."""
        geom = self._robot_geoms.copy()
        robot = self.robot
        tool = robot.model.frames[robot.tool_id]
        for box in self.attached:
            placement = tool.placement * pose_to_se3(box.pose)
            obj = pin.GeometryObject(
                f"attached:{box.name}", tool.parentJoint, robot.tool_id, placement, coal.Box(*box.size)
            )
            geom.addGeometryObject(obj)
        n_robot = geom.ngeoms
        for ob in self.obstacles:
            size = np.asarray(ob.size) + 2 * padding
            obj = pin.GeometryObject(f"obstacle:{ob.name}", 0, 0, pose_to_se3(ob.pose), coal.Box(*size))
            geom.addGeometryObject(obj)
        model = robot.model
        joints = [g.parentJoint for g in geom.geometryObjects]
        for i in range(n_robot):  # link vs link, except on the same or adjacent joints
            for j in range(i + 1, n_robot):
                if not _adjacent(model, joints[i], joints[j]):
                    geom.addCollisionPair(pin.CollisionPair(i, j))
        for i in range(n_robot, geom.ngeoms):  # obstacle vs every link that moves
            for j in range(n_robot):
                if joints[j] != 0:
                    geom.addCollisionPair(pin.CollisionPair(j, i))
        return geom

    def locked_links_box(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The box (lowest and highest corner, in the tool frame) around the geometry of the links
        on the model's locked joints — a gripper's fingers, as closed as the planning model holds
        them — or None when the model locks no joint or the tool is not on their joint. Skills size
        what the real fingers span at an opening from it (the planning model cannot open them)."""
        model, robot = self.robot.model, self.robot
        locked = set(robot.locked_joints)
        tool = model.frames[robot.tool_id]
        corners = []
        for g in self._robot_geoms.geometryObjects:
            frame = model.frames[g.parentFrame]
            if model.frames[frame.parentFrame].name not in locked or g.parentJoint != tool.parentJoint:
                continue
            g.geometry.computeLocalAABB()
            lo, hi = np.asarray(g.geometry.aabb_local.min_), np.asarray(g.geometry.aabb_local.max_)
            placement = tool.placement.inverse() * g.placement
            for corner in itertools.product(*zip(lo, hi, strict=True)):
                corners.append(placement.rotation @ np.asarray(corner) + placement.translation)
        if not corners:
            return None
        points = np.asarray(corners)
        return points.min(axis=0), points.max(axis=0)

    def box_contacts(self, size: tuple[float, float, float], pose: Pose) -> list[str]:
        """The obstacles (by name) that a free box of ``size`` centred at ``pose`` (arm base
        frame) touches — for what the planning model does not carry, such as opened fingers."""
        box, placement = coal.Box(*size), _transform(pose_to_se3(pose))
        hits = []
        for ob in self.obstacles:
            result = coal.CollisionResult()
            grown = coal.Box(*(np.asarray(ob.size) + 2 * self.padding))
            if coal.collide(box, placement, grown, _transform(pose_to_se3(ob.pose)), coal.CollisionRequest(), result):
                hits.append(ob.name)
        return hits

    @property
    def pair_names(self) -> list[tuple[str, str]]:
        """The checked pairs, by geometry name."""
        objs = self.geom.geometryObjects
        return [(objs[p.first].name, objs[p.second].name) for p in self.geom.collisionPairs]

    # -- queries --------------------------------------------------------------------------
    def is_valid(self, q: np.ndarray) -> bool:
        """True if ``q`` is within the joint limits and nothing collides."""
        q = np.asarray(q, dtype=float)
        if not self.robot.within_limits(q):
            return False
        return not pin.computeCollisions(self.robot.model, self._broad_model_data, self._broadphase, q, True)

    def collision_free(self, q: np.ndarray) -> bool:
        """``is_valid`` without the joint-limit test, for callers that sample within the limits."""
        return not pin.computeCollisions(self.robot.model, self._broad_model_data, self._broadphase, q, True)

    def contacts(self, q: np.ndarray) -> list[Contact]:
        """Every colliding pair at ``q`` (for messages)."""
        q = np.asarray(q, dtype=float)
        pin.computeCollisions(self.robot.model, self.data, self.geom, self.geom_data, q, False)
        objs = self.geom.geometryObjects
        result = []
        for k, pair in enumerate(self.geom.collisionPairs):
            if self.geom_data.collisionResults[k].isCollision():
                result.append(Contact(objs[pair.first].name, objs[pair.second].name))
        return result

    def min_distance(self, q: np.ndarray) -> tuple[float, Contact | None]:
        """The smallest separation over the checked pairs and which pair it is (≤ 0: contact)."""
        q = np.asarray(q, dtype=float)
        pin.computeDistances(self.robot.model, self.data, self.geom, self.geom_data, q)
        if not self.geom.collisionPairs:
            return math.inf, None
        distances = [r.min_distance for r in self.geom_data.distanceResults]
        k = int(np.argmin(distances))
        pair = self.geom.collisionPairs[k]
        objs = self.geom.geometryObjects
        return float(distances[k]), Contact(objs[pair.first].name, objs[pair.second].name)

    def explain(self, q: np.ndarray) -> str:
        """Why ``q`` is invalid, in words."""
        q = np.asarray(q, dtype=float)
        if not self.robot.within_limits(q):
            names = [
                n
                for n, v, lo, hi in zip(self.robot.joint_names, q, self.robot.lower, self.robot.upper, strict=True)
                if not lo <= v <= hi
            ]
            return f"outside the joint limits: {', '.join(names)}"
        contacts = self.contacts(q)
        if contacts:
            return "in collision: " + ", ".join(f"{c.first}–{c.second}" for c in contacts)
        return "collision-free"

    def segment_free(
        self, a: np.ndarray, b: np.ndarray, max_step: float = DENSE_STEP, *, clearance: float = 0.0
    ) -> bool:
        """The straight joint segment ``a`` → ``b`` within the limits and collision-free at
        ≤ ``max_step`` rad per joint (its ends included), checked coarse to fine: a collision
        anywhere along it is found after a few checks, a free segment costs all of them. The
        limits hold along it when they hold at its ends (they are a box). ``clearance``: the
        obstacles grown by that much (m) for this check."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if not (self.robot.within_limits(a) and self.robot.within_limits(b)):
            return False
        n = max(1, math.ceil(float(np.max(np.abs(b - a))) / max_step))
        fractions = _coarse_to_fine(n) / n
        return self.none_collide(a + fractions[:, None] * (b - a), clearance=clearance)

    def all_valid(self, configurations: np.ndarray, *, clearance: float = 0.0) -> bool:
        """True when every configuration of ``configurations`` (N, dof) is within the joint
        limits and collision-free (one batch call, stopping at the first collision; obstacles
        grown by ``clearance``)."""
        qs = np.atleast_2d(np.asarray(configurations, dtype=float))
        lo, hi = self.robot.lower - 1e-9, self.robot.upper + 1e-9
        return bool(np.all((qs >= lo) & (qs <= hi))) and self.none_collide(qs, clearance=clearance)

    def none_collide(self, configurations: np.ndarray, *, clearance: float = 0.0) -> bool:
        """True when no configuration of ``configurations`` (N, dof) collides with the obstacles
        grown by ``clearance`` (m) or with itself, checked in their order in one call (stopping
        at the first that collides; joint limits not tested)."""
        pool = self._pools.get(clearance)
        if pool is None:  # coal's broad phase over a batch, without a Python call per configuration
            geom = self.geom if clearance == 0.0 else self._geometry(self.padding + clearance)
            pool = self._pools[clearance] = pin.TreeBroadPhaseManagerPool_DynamicAABBTreeCollisionManager(
                self.robot.model, geom, 1
            )
        batch = np.asfortranarray(np.asarray(configurations, dtype=float).T)
        return not np.any(pin.computeCollisionsInParallel(1, pool, batch, True, True))

    def check_path(self, waypoints: np.ndarray, max_step: float = DENSE_STEP) -> PathCheck:
        """Dense re-check of a piecewise-linear joint path at ≤ ``max_step`` rad per joint."""
        dense = densify(np.asarray(waypoints, dtype=float), max_step)
        for k, q in enumerate(dense):
            if not self.is_valid(q):
                return PathCheck(False, len(dense), k, q, tuple(self.contacts(q)))
        return PathCheck(True, len(dense))


def _transform(m: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(np.asarray(m.rotation), np.asarray(m.translation))


def densify(waypoints: np.ndarray, max_step: float = DENSE_STEP) -> np.ndarray:
    """The path through ``waypoints`` (K, dof) with no joint moving more than ``max_step``
    between two consecutive rows (the waypoints themselves are kept)."""
    waypoints = np.atleast_2d(np.asarray(waypoints, dtype=float))
    rows = [waypoints[:1]]
    for a, b in itertools.pairwise(waypoints):
        n = max(1, math.ceil(float(np.max(np.abs(b - a))) / max_step))
        s = np.linspace(0.0, 1.0, n + 1)[1:, None]
        rows.append(a + s * (b - a))
    return np.vstack(rows)


@functools.lru_cache(maxsize=1024)
def _coarse_to_fine(n: int) -> np.ndarray:
    """0 … ``n`` ordered so that every prefix about halves the largest gap (the ends, the middle,
    the quarters, …): van der Corput's sequence scaled to ``n`` steps (read-only)."""
    bits = max(1, (n - 1).bit_length())
    j = np.arange(1 << bits)
    reversed_bits = np.zeros_like(j)
    for b in range(bits):
        reversed_bits |= ((j >> b) & 1) << (bits - 1 - b)
    k = np.concatenate([[0, n], np.rint(reversed_bits * n / (1 << bits)).astype(int)])
    _, first = np.unique(k, return_index=True)
    order = k[np.sort(first)]
    order.setflags(write=False)
    return order


def _adjacent(model: pin.Model, a: int, b: int) -> bool:
    """Links on the same joint or on a joint and its parent (they touch at the joint)."""
    return a == b or model.parents[a] == b or model.parents[b] == a
