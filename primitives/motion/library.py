"""Trajectory library: precomputed motions between named joint poses and grids of tool poses.

The paper's precomputed motions (seed 002 §IV-E). A library holds

* **poses**: named fixed joint configurations (``home``, ``above_kit``, ...) and rectangular
  grids of tool poses (several heights over the pallet area, above each kit compartment),
  each grid pose with a verified, collision-free IK solution;
* **trajectories** between them (the pairs of groups given by ``connect``), planned with
  OMPL RRTConnect and timed with toppra, stored once per unordered pair (the reverse of a
  rest-to-rest trajectory is one too).

On disk (one ``.npz`` per key) it is keyed by the robot model (a hash of the URDF and tool
frame), the poses, and a hash of the *static* scene (the obstacle boxes it was planned in).
Before every use a trajectory is re-validated against the checker's *current* obstacles:
a dense re-check (≤ 1° per joint) of its segments against every obstacle it has not yet been
checked against — obstacles it was planned or already re-checked with cannot have changed
(an obstacle that moves has a new digest; a new box carried by the tool means a full
re-check) — and re-planned when it fails. A move to an
arbitrary tool pose uses the nearest grid pose: IK seeded from the grid pose's configuration,
and only the short residual motions are planned. The move does not stop where its legs meet:
the straight move when it is free, else the joined legs shortcut (:mod:`.shortcut`), blended
through their corners and timed once by toppra (:mod:`.blending`); ``blending`` off gives the
stopped legs (the fallback when toppra fails).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from primitives.motion.blending import Blender
from primitives.motion.collision import CollisionChecker, Obstacle
from primitives.motion.kinematics import RobotModel
from primitives.motion.planner import SEEDED_ITERATIONS, JointPlanner
from primitives.motion.shortcut import shortcut
from primitives.motion.timing import Limits, TimingError, concatenate, or_zero, point_to_point, time_parametrize
from skiros.device.interfaces import JointTrajectory
from skiros.world.pose import Pose

#: Weight (m per rad) of the rotation error in the nearest-grid-pose distance.
ROTATION_WEIGHT = 0.1
#: clearance (m) of what a flowing move adds to its legs (a shortcut, a blend) from every obstacle:
#: a free sample every 1° per joint can still step over a grazing contact with a thin wall
FLOW_CLEARANCE = 0.01
#: 2: trajectories planned seeded and bounded by iterations (version 1 libraries were planned
#: against the wall clock: what a loaded machine built differed)
FORMAT_VERSION = 2
#: the OMPL seed of every library's own trajectories
BUILD_SEED = 0

Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class LibraryPose:
    """A pose of the library: its joint configuration, the tool pose (base frame) and its group."""

    name: str
    group: str
    q: np.ndarray
    pose: Pose


@dataclass
class CachedTrajectory:
    """A stored trajectory ``start`` → ``goal``: its joint waypoints and the timed trajectory;
    ``checked`` holds the digests of the obstacles it has been densely checked against."""

    start: str
    goal: str
    path: np.ndarray
    trajectory: JointTrajectory
    checked: set[str] = field(default_factory=set)


@dataclass(frozen=True)
class LibraryPlan:
    """A move planned with the library: ``ok``, the joint waypoints, the timed trajectory."""

    ok: bool
    message: str
    path: np.ndarray
    trajectory: JointTrajectory | None
    planning_time: float
    info: dict[str, float] = field(default_factory=dict)


@functools.lru_cache(maxsize=4096)
def obstacle_digest(ob: Obstacle) -> str:
    """A stable digest of one box (name, size, pose rounded to 1 µm / 1e-6)."""
    values = [*ob.size, *ob.pose.position, *ob.pose.normalized().orientation]
    text = ob.name + ":" + ",".join(f"{v:.6f}" for v in values)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def scene_hash(obstacles: Iterable[Obstacle]) -> str:
    """The hash of a static scene: its obstacles' digests, order-independent."""
    return hashlib.sha256("|".join(sorted(obstacle_digest(o) for o in obstacles)).encode()).hexdigest()[:16]


def robot_hash(robot: RobotModel) -> str:
    """The hash of a robot model: the URDF's bytes, the tool frame and the locked joints."""
    h = hashlib.sha256(robot.urdf_path.read_bytes())
    h.update(robot.tool_frame.encode())
    h.update(",".join(robot.locked_joints).encode())
    return h.hexdigest()[:16]


def poses_hash(
    named: dict[str, np.ndarray], grids: Mapping[str, Sequence[Pose]], connect: Sequence[tuple[str, str]]
) -> str:
    """The hash of the library's poses (named configurations, grid tool poses) and connections."""
    items = {
        "named": {k: [round(float(v), 6) for v in q] for k, q in sorted(named.items())},
        "grids": {
            g: [[round(float(v), 6) for v in (*p.position, *p.normalized().orientation)] for p in poses]
            for g, poses in sorted(grids.items())
        },
        "connect": sorted(sorted(pair) for pair in connect),
    }
    return hashlib.sha256(json.dumps(items, sort_keys=True).encode()).hexdigest()[:16]


def reverse_trajectory(tr: JointTrajectory) -> JointTrajectory:
    """The same rest-to-rest motion backwards in time (within the same symmetric limits)."""
    times = tr.duration - tr.times[::-1]
    vel = None if tr.velocities is None else -tr.velocities[::-1]
    acc = None if tr.accelerations is None else tr.accelerations[::-1].copy()
    return JointTrajectory(tr.joint_names, times, tr.positions[::-1].copy(), vel, acc)


class TrajectoryLibrary:
    """Precomputed trajectories between library poses, re-validated before use (see module doc)."""

    def __init__(
        self,
        robot: RobotModel,
        checker: CollisionChecker,
        poses: list[LibraryPose],
        connect: Sequence[tuple[str, str]],
        key: dict[str, str],
        *,
        limits: Limits | None = None,
    ) -> None:
        self.robot = robot
        self.checker = checker
        self.poses = {p.name: p for p in poses}
        self.connect = [tuple(pair) for pair in connect]
        self.key = dict(key)
        self.limits = limits or Limits.from_velocity(robot.velocity_limits)
        self.trajectories: dict[tuple[str, str], CachedTrajectory] = {}
        #: bound the searches of residual moves and re-plans by iterations, not by their timeout,
        #: with OMPL's sampling seeded (a seeded run: see :mod:`primitives.motion.planner`)
        self.iterations: int | None = None
        self.seed: int | None = None
        self.loaded = False  # True when read from disk
        self.replanned = 0  # trajectories re-planned after failing re-validation
        self.revalidations = 0
        #: moves flow through the poses they are joined at (shortcut, blended, timed once)
        self.blending = True
        self.flow_clearance = FLOW_CLEARANCE
        self.blender = Blender(self.limits, robot.joint_names)
        self.skipped: list[str] = []  # grid poses without a collision-free IK solution
        self._aux: CollisionChecker | None = None
        self._last_residual: tuple[frozenset[str], np.ndarray] | None = None
        self._grid = [p for p in poses if p.group != "named"]
        self._digests: tuple[tuple[CollisionChecker, int], frozenset[str]] | None = None
        self._valid: tuple[tuple[CollisionChecker, int], frozenset[str]] | None = None

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def key_for(
        cls,
        robot: RobotModel,
        static_obstacles: Iterable[Obstacle],
        named: dict[str, np.ndarray],
        grids: Mapping[str, Sequence[Pose]],
        connect: Sequence[tuple[str, str]],
    ) -> dict[str, str]:
        return {
            "robot": robot_hash(robot),
            "poses": poses_hash(named, grids, connect),
            "scene": scene_hash(static_obstacles),
        }

    @classmethod
    def build(
        cls,
        robot: RobotModel,
        checker: CollisionChecker,
        named: dict[str, np.ndarray],
        grids: Mapping[str, Sequence[Pose]],
        *,
        connect: Sequence[tuple[str, str]] | None = None,
        static_obstacles: Iterable[Obstacle] | None = None,
        limits: Limits | None = None,
        seed_q: np.ndarray | None = None,
        timeout: float = 2.0,
        progress: Progress | None = None,
        plan: bool = True,
    ) -> TrajectoryLibrary:
        """Solve IK for the grid poses and plan the trajectories of every connected pair of groups.

        ``connect`` pairs group names (``"named"`` or a grid's name; a group with itself connects
        its members); default: named with everything. ``static_obstacles`` (default: the
        checker's) give the scene hash.
        """
        groups = ["named", *grids]
        connect = list(connect) if connect is not None else [("named", g) for g in groups]
        static = list(static_obstacles) if static_obstacles is not None else list(checker.obstacles)
        key = cls.key_for(robot, static, named, grids, connect)
        seed = np.asarray(seed_q if seed_q is not None else next(iter(named.values()), robot.neutral()), dtype=float)
        poses = [LibraryPose(n, "named", np.asarray(q, dtype=float), robot.fk(q)) for n, q in named.items()]
        skipped = []
        rng = np.random.default_rng(0)
        for group, targets in grids.items():
            for i, target in enumerate(targets):
                name = f"{group}/{i}"
                q = _valid_ik(robot, checker, target, seed, rng)
                if q is None:
                    skipped.append(name)
                    continue
                poses.append(LibraryPose(name, group, q, target))
        lib = cls(robot, checker, poses, connect, key, limits=limits)
        lib.skipped = skipped
        if plan:
            lib.plan_all(timeout=timeout, progress=progress)
        return lib

    def pairs(self) -> list[tuple[str, str]]:
        """The unordered pairs of poses the library connects (each once, sorted by name)."""
        result: set[tuple[str, str]] = set()
        by_group: dict[str, list[str]] = {}
        for p in self.poses.values():
            by_group.setdefault(p.group, []).append(p.name)
        for ga, gb in self.connect:
            for a in by_group.get(ga, []):
                for b in by_group.get(gb, []):
                    if a != b:
                        result.add((min(a, b), max(a, b)))
        return sorted(result)

    def plan_all(self, *, timeout: float = 2.0, progress: Progress | None = None) -> int:
        """Plan every missing pair; returns how many were planned (failures are left out)."""
        todo = [p for p in self.pairs() if p not in self.trajectories]
        planned = 0
        for k, (a, b) in enumerate(todo):
            if progress is not None:
                progress(k, len(todo), f"{a} → {b}")
            entry = self._plan_entry(a, b, timeout, self._build_planner())
            if entry is not None:
                self.trajectories[(a, b)] = entry
                planned += 1
        if progress is not None:
            progress(len(todo), len(todo), "done")
        return planned

    def _build_planner(self) -> JointPlanner:
        """The planner of the library's own trajectories: seeded and bounded by iterations, so a
        library is a function of its key (its scene) — not of the machine's load when it was built."""
        return JointPlanner(self.checker, iterations=SEEDED_ITERATIONS, seed=BUILD_SEED)

    def _run_planner(self) -> JointPlanner:
        """The planner of a run's residual moves and re-plans (seeded in a seeded run)."""
        return JointPlanner(self.checker, iterations=self.iterations, seed=self.seed)

    def _plan_entry(self, a: str, b: str, timeout: float, planner: JointPlanner) -> CachedTrajectory | None:
        result = planner.plan(self.poses[a].q, self.poses[b].q, timeout=timeout)
        if not result.ok:
            return None
        try:
            trajectory = time_parametrize(result.path, self.limits, self.robot.joint_names)
        except TimingError:
            return None
        return CachedTrajectory(a, b, result.path, trajectory, set(self._scene_digests()))

    # -- disk --------------------------------------------------------------------------------
    @staticmethod
    def file_name(key: dict[str, str]) -> str:
        return f"library-{key['robot']}-{key['poses']}-{key['scene']}.npz"

    def save(self, directory: str | Path) -> Path:
        """Write the library to ``directory`` (one file named by its key); returns the path."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / self.file_name(self.key)
        meta: dict[str, Any] = {
            "version": FORMAT_VERSION,
            "key": self.key,
            "connect": [list(c) for c in self.connect],
            "skipped": self.skipped,
            "poses": [
                {"name": p.name, "group": p.group, "q": p.q.tolist(), "pose": [*p.pose.position, *p.pose.orientation]}
                for p in self.poses.values()
            ],
            "trajectories": [],
        }
        arrays: dict[str, np.ndarray] = {}
        for k, ((a, b), entry) in enumerate(sorted(self.trajectories.items())):
            meta["trajectories"].append({"start": a, "goal": b, "checked": sorted(entry.checked)})
            tr = entry.trajectory
            arrays[f"path_{k}"] = entry.path
            arrays[f"times_{k}"] = tr.times
            arrays[f"pos_{k}"] = tr.positions
            arrays[f"vel_{k}"] = or_zero(tr.velocities, tr)
            arrays[f"acc_{k}"] = or_zero(tr.accelerations, tr)
        tmp = path.with_suffix(".tmp.npz")
        # numpy's stub takes a ** mapping to maybe hold allow_pickle, which these keys never are
        np.savez_compressed(tmp, meta=np.array(json.dumps(meta)), **arrays)  # type: ignore[arg-type]
        tmp.replace(path)
        return path

    @classmethod
    def load(
        cls,
        directory: str | Path,
        key: dict[str, str],
        robot: RobotModel,
        checker: CollisionChecker,
        *,
        limits: Limits | None = None,
    ) -> TrajectoryLibrary | None:
        """The library stored under ``key`` in ``directory``, or None (no file, other key or version)."""
        path = Path(directory) / cls.file_name(key)
        if not path.is_file():
            return None
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            if meta.get("version") != FORMAT_VERSION or meta.get("key") != key:
                return None
            poses = [
                LibraryPose(
                    p["name"],
                    p["group"],
                    np.asarray(p["q"], dtype=float),
                    Pose(tuple(p["pose"][:3]), tuple(p["pose"][3:])),
                )
                for p in meta["poses"]
            ]
            lib = cls(robot, checker, poses, [tuple(c) for c in meta["connect"]], key, limits=limits)
            lib.skipped = list(meta.get("skipped", []))
            names = robot.joint_names
            for k, t in enumerate(meta["trajectories"]):
                tr = JointTrajectory(names, data[f"times_{k}"], data[f"pos_{k}"], data[f"vel_{k}"], data[f"acc_{k}"])
                lib.trajectories[(t["start"], t["goal"])] = CachedTrajectory(
                    t["start"], t["goal"], data[f"path_{k}"], tr, set(t["checked"])
                )
        lib.loaded = True
        return lib

    # -- use ---------------------------------------------------------------------------------
    def revalidate(self, entry: CachedTrajectory, *, full: bool = False) -> bool:
        """Densely re-check ``entry`` against the current obstacles it was not yet checked
        against (``full``: against the whole current scene, self-collisions included)."""
        self.revalidations += 1
        digests = self._scene_digests()
        if not full and digests <= entry.checked:
            return True  # checked against every obstacle and carried box there is
        if not full and any(d.startswith("attached:") and d not in entry.checked for d in digests):
            full = True  # the tool carries something new: the robot's own geometry changed
        if full:
            ok = self.checker.check_path(entry.path).ok
        else:
            new = [o for o in self.checker.obstacles if obstacle_digest(o) not in entry.checked]
            if not new:
                return True
            ok = self._aux_checker(new).check_path(entry.path).ok
        if ok:
            entry.checked |= digests
        return ok

    def _scene_digests(self) -> frozenset[str]:
        """Digests of the checker's obstacles and (prefixed ``attached:``) of the tool's boxes
        (kept while the checker's scene stays the same)."""
        key = self._scene_key()
        if self._digests is None or self._digests[0][0] is not key[0] or self._digests[0][1] != key[1]:
            digests = frozenset({obstacle_digest(o) for o in self.checker.obstacles}) | {
                "attached:" + obstacle_digest(o) for o in self.checker.attached
            }
            self._digests = (key, digests)
        return self._digests[1]

    def _scene_key(self) -> tuple[CollisionChecker, int]:
        """What the per-scene caches are kept by: the checker itself (held, so that no other
        checker can be mistaken for it) and its scene's revision."""
        return (self.checker, self.checker.revision)

    def _valid_names(self) -> frozenset[str]:
        """The library poses valid in the checker's current scene (kept while it stays the same)."""
        key = self._scene_key()
        if self._valid is None or self._valid[0][0] is not key[0] or self._valid[0][1] != key[1]:
            self._valid = (key, frozenset(p.name for p in self.poses.values() if self.checker.is_valid(p.q)))
        return self._valid[1]

    def _aux_checker(self, obstacles: list[Obstacle]) -> CollisionChecker:
        if self._aux is None:
            self._aux = CollisionChecker(self.robot, obstacles)
        elif [obstacle_digest(o) for o in self._aux.obstacles] != [obstacle_digest(o) for o in obstacles]:
            self._aux.set_obstacles(obstacles)
        return self._aux

    def trajectory(self, start: str, goal: str, *, timeout: float = 2.0, full: bool = False) -> CachedTrajectory | None:
        """The stored trajectory ``start`` → ``goal`` after re-validation against the current
        scene; re-planned (and stored) when it fails; None if not connected or not plannable."""
        key = (min(start, goal), max(start, goal))
        entry = self.trajectories.get(key)
        if entry is None:
            return None
        if not self.revalidate(entry, full=full):
            replanned = self._plan_entry(*key, timeout, self._run_planner())
            self.replanned += 1
            if replanned is None:
                del self.trajectories[key]
                return None
            self.trajectories[key] = entry = replanned
        if entry.start == start:
            return entry
        return CachedTrajectory(
            goal, start, entry.path[::-1].copy(), reverse_trajectory(entry.trajectory), entry.checked
        )

    def nearest(self, target: Pose) -> LibraryPose:
        """The grid pose nearest to a tool pose (position plus ``ROTATION_WEIGHT`` × rotation)."""
        valid = self._valid_names()
        candidates = [p for p in (self._grid or list(self.poses.values())) if p.name in valid]
        candidates = candidates or self._grid or list(self.poses.values())
        best, best_d = candidates[0], math.inf
        tx = np.asarray(target.position)
        for p in candidates:
            d = float(np.linalg.norm(np.asarray(p.pose.position) - tx))
            if d - best_d >= 0:
                continue
            _, rot = p.pose.distance_to(target)
            d += ROTATION_WEIGHT * rot
            if d < best_d:
                best, best_d = p, d
        return best

    def nearest_configuration(self, q: np.ndarray) -> LibraryPose:
        """The library pose whose configuration is nearest to ``q`` (max joint difference) and
        valid in the current scene (a carried part may make some invalid); the nearest of all
        when none is."""
        ranked = sorted(self.poses.values(), key=lambda p: float(np.max(np.abs(p.q - q))))
        valid = self._valid_names()
        return next((p for p in ranked if p.name in valid), ranked[0])

    def plan_to(self, start_q: np.ndarray, target: Pose, *, timeout: float = 1.0, seeds: int = 8) -> LibraryPlan:
        """A move from ``start_q`` to a tool pose: residual to the nearest library configuration,
        the stored trajectory to the grid pose nearest the target, residual to the target —
        joined, shortcut and blended into one trajectory (:attr:`blending`), or stopping at
        every pose it was joined at (``blending`` off, or the blend could not be timed)."""
        t0 = time.perf_counter()
        start_q = np.asarray(start_q, dtype=float)
        empty = np.zeros((0, self.robot.dof))
        goal_node = self.nearest(target)
        rng = np.random.default_rng(0)
        goal_q = _valid_ik(self.robot, self.checker, target, goal_node.q, rng, seeds=seeds)
        if goal_q is None:
            return LibraryPlan(
                False, "no collision-free IK solution for the target", empty, None, time.perf_counter() - t0
            )
        direct_free = self.blending and self._flow_segment_free(start_q, goal_q)
        if direct_free:
            # the straight move is free: the shortest shortcut of any joined path, nothing to join
            direct = self._blended(np.vstack([start_q, goal_q]), {"legs": 1.0})
            if direct is not None:
                path, trajectory = direct
                return LibraryPlan(True, "direct", path, trajectory, time.perf_counter() - t0, {"legs": 1.0})
        start_node = self.nearest_configuration(start_q)
        legs: list[tuple[np.ndarray, JointTrajectory | None]] = []  # joint path, its stored timing
        replans = self.replanned
        # leg 1: residual from the start to its nearest library configuration
        residual = self._residual(start_q, start_node.q, timeout)
        if residual is None:
            return self._fail("no residual move from the start to the library", t0)
        legs.append((residual, None))
        if start_node.name != goal_node.name:
            stored = self._route(start_node.name, goal_node.name, timeout)
            if stored is None:
                return self._fail(f"no trajectory {start_node.name} → {goal_node.name}", t0)
            legs.extend((entry.path, entry.trajectory) for entry in stored)
        residual = self._residual(goal_node.q, goal_q, timeout)
        if residual is None:
            return self._fail("no residual move from the grid pose to the target", t0)
        legs.append((residual, None))
        legs = [(p, tr) for p, tr in legs if len(p) > 1]
        if not legs:
            tr = JointTrajectory(self.robot.joint_names, np.zeros(1), start_q[None].copy())
            return LibraryPlan(True, "already there", start_q[None].copy(), tr, time.perf_counter() - t0)
        path = np.vstack([legs[0][0], *(p[1:] for p, _ in legs[1:])])
        info = {
            "legs": float(len(legs)),
            "replanned": float(self.replanned - replans),
            "residual_goal_distance": float(np.max(np.abs(goal_q - goal_node.q))),
        }
        flowing = self._blended(path, info, direct_blocked=not direct_free) if self.blending else None
        if flowing is not None:
            path, trajectory = flowing
        else:
            try:
                trajectory = concatenate([tr if tr is not None else self._stopped(p) for p, tr in legs])
            except TimingError as exc:
                return self._fail(f"the joined move could not be timed: {exc}", t0)
        return LibraryPlan(
            True, f"via {start_node.name} → {goal_node.name}", path, trajectory, time.perf_counter() - t0, info
        )

    def _blended(
        self, path: np.ndarray, info: dict[str, float], *, direct_blocked: bool = False
    ) -> tuple[np.ndarray, JointTrajectory] | None:
        """The joined path shortcut where straight segments are free (``direct_blocked``: its
        first to its last waypoint is known not to be), its corners blended and timed in one
        pass (a blend that collides is a stop); None when toppra fails."""
        blocked = {(0, len(path) - 1)} if direct_blocked else set()
        short = shortcut(path, self._flow_segment_free, blocked=blocked)
        try:
            result = self.blender.blend(short, lambda qs: self.checker.all_valid(qs, clearance=self.flow_clearance))
        except TimingError:
            return None
        info.update(
            {"shortcut_waypoints": float(len(path) - len(short)), "blends": float(result.blended)},
            stops=float(result.stops),
        )
        return short, result.trajectory

    def _flow_segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        return self.checker.segment_free(a, b, clearance=self.flow_clearance)

    def _stopped(self, path: np.ndarray) -> JointTrajectory:
        """A residual leg timed rest to rest: ruckig on a straight segment when it stays on it,
        else toppra segment by segment."""
        if len(path) == 2:
            tr = point_to_point(path[0], path[1], self.limits, self.robot.joint_names)
            if _off_segment(tr.positions, path[0], path[1]) <= 1e-6:
                return tr
        return time_parametrize(path, self.limits, self.robot.joint_names)

    def _route(self, start: str, goal: str, timeout: float) -> list[CachedTrajectory] | None:
        """The stored trajectory ``start`` → ``goal``, or two through a named pose when the pair
        is not connected (or its re-planning failed)."""
        entry = self.trajectory(start, goal, timeout=timeout)
        if entry is not None:
            return [entry]
        for via in (p.name for p in self.poses.values() if p.group == "named"):
            if via in (start, goal):
                continue
            first = self.trajectory(start, via, timeout=timeout)
            second = self.trajectory(via, goal, timeout=timeout) if first is not None else None
            if first is not None and second is not None:
                return [first, second]
        return None

    def _fail(self, message: str, t0: float) -> LibraryPlan:
        return LibraryPlan(False, message, np.zeros((0, self.robot.dof)), None, time.perf_counter() - t0)

    def _residual(self, a: np.ndarray, b: np.ndarray, timeout: float) -> np.ndarray | None:
        """The joint path of a short move ``a`` → ``b``: the straight segment if it is free,
        else a short RRTConnect plan (both checked densely)."""
        if float(np.max(np.abs(b - a))) < 1e-9:
            return np.vstack([a])
        scene = self._scene_digests()
        last = self._last_residual
        if last is not None and last[0] == scene and np.array_equal(last[1][-1], a) and np.array_equal(last[1][0], b):
            return last[1][::-1].copy()  # the previous move's final residual backwards, checked in this scene
        if self.checker.segment_free(a, b):
            path = np.vstack([a, b])
        else:
            result = self._run_planner().plan(a, b, timeout=timeout)
            if not result.ok:
                return None
            path = result.path
        self._last_residual = (scene, path)
        return path


def _off_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance (rad) of ``points`` from the segment ``a`` → ``b``."""
    d = b - a
    s = np.clip((points - a) @ d / float(d @ d), 0.0, 1.0)
    return float(np.max(np.linalg.norm(points - (a + s[:, None] * d), axis=1)))


def _valid_ik(
    robot: RobotModel,
    checker: CollisionChecker,
    target: Pose,
    seed: np.ndarray,
    rng: np.random.Generator,
    *,
    seeds: int = 8,
) -> np.ndarray | None:
    """A verified IK solution near ``seed`` that is collision-free, or None."""
    ik = robot.ik(target, seed, seeds=1, rng=rng)
    if ik.ok and checker.is_valid(ik.q):
        return ik.q
    found = []  # the seed's solution collides: solutions from random seeds, the nearest to the seed wins
    for _ in range(seeds):
        ik = robot.ik(target, robot.random_configuration(rng), seeds=1, rng=rng)
        if ik.ok and checker.is_valid(ik.q):
            found.append(ik.q)
            if len(found) >= 3:
                break
    return min(found, key=lambda q: float(np.max(np.abs(q - seed)))) if found else None
