"""The lab's trajectory library from a world model (``skiros precompute`` builds it ahead of a run).

The library of a scene: named joint poses (``home``; ``above_kit`` and ``above_pallet``, the
IK solutions of tool-down poses over the kitting box and the pallet) and grids of tool-down
poses — ``pallet``: a 3 × 3 grid over the inner part of every pallet at two heights;
``kit``: a pose 0.3 m above each ``kit:KitCompartment`` — connected named ↔ everything and
pallet ↔ kit (the pick-and-place moves). The static scene (the hash key) is every box of the
world model except parts (``skiros:Part``: they move); the checker sees everything.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from primitives.motion.collision import CollisionChecker, Obstacle, inflated, obstacles_from_world
from primitives.motion.kinematics import RobotModel, panda_model, ur10_model
from primitives.motion.library import TrajectoryLibrary
from skiros.world import namespaces as ns
from skiros.world.pose import Pose
from skiros.world.world_model import WorldModel

KIT = "http://skiros.dev/ontology/kitting.owl#"
PALLET, COMPARTMENT = KIT + "Pallet", KIT + "KitCompartment"
ARM, PART = ns.SKIROS + "Arm", ns.SKIROS + "Part"
HOMES = {
    "ur10": np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0]),
    "panda": np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
}
#: heights of the pallet grids above the pallet's top (m, of the tool centre point)
PALLET_HEIGHTS = (0.25, 0.45)
#: heights of the kit poses above a compartment's top (m, of the tool centre point): high enough to carry a part over the walls
KIT_HEIGHTS = (0.3,)
DEFAULT_DIR = Path("out") / "motion_library"


@dataclass
class LabScene:
    """What the library and the benchmark need of a scene, in the arm's base frame."""

    wm: WorldModel
    arm: str
    robot: RobotModel
    checker: CollisionChecker
    static: list[Obstacle]
    pallets: list[tuple[Pose, tuple[float, float, float]]]  # centre of the top face, size
    compartments: list[tuple[Pose, tuple[float, float, float]]]  # centre of the top face, size
    #: distance from the planning tool frame to the tool centre point (a gripper's length), m
    tool_length: float = 0.0


def down(x: float, y: float, z: float) -> Pose:
    """A tool pose at (x, y, z) pointing down (tool z axis along −z)."""
    return Pose.from_xyz_rpy(x, y, z, roll=np.pi)


def home_for(robot: RobotModel) -> np.ndarray:
    """The initial (navigation) pose of an arm, by its number of joints (6: UR10, 7: Panda)."""
    for q in HOMES.values():
        if len(q) == robot.dof:
            return q.copy()
    raise ValueError(f"no home configuration for a {robot.dof}-joint arm")


def robot_model(name: str) -> RobotModel:
    if name == "ur10":
        return ur10_model()
    if name == "panda":
        return panda_model()
    raise ValueError(f"unknown robot '{name}' (known: ur10, panda)")


def lab_scene(
    wm: WorldModel,
    robot: str | RobotModel = "ur10",
    arm: str | None = None,
    *,
    ignore: tuple[str, ...] = (),
    padding: float = 0.0,
) -> LabScene:
    """The arm (the given element or the scene's first ``skiros:Arm``), its checker with every box
    of the scene (but ``ignore``), the static boxes, and the tops of the pallets and kit
    compartments. ``robot``: a shipped model's name or a loaded model (e.g. the arm device's);
    ``padding`` grows every box by that clearance (the stored library then keeps it)."""
    if arm is None:
        arms = sorted(wm.instances_of(ARM))
        if not arms:
            raise ValueError("the scene has no skiros:Arm element")
        arm = arms[0]
    arm = wm.iri(arm)
    model = robot_model(robot) if isinstance(robot, str) else robot
    obstacles = inflated(obstacles_from_world(wm, arm, ignore=ignore), padding)
    static = inflated(obstacles_from_world(wm, arm, ignore=wm.instances_of(PART)), padding)
    base = wm.pose_of(arm)

    def tops(cls: str) -> list[tuple[Pose, tuple[float, float, float]]]:
        out = []
        for e in sorted(wm.instances_of(cls)):
            sx, sy, sz = (float(wm.property(e, p) or 0.0) for p in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z))
            size = (sx, sy, sz)
            pose = base.inverse() * wm.pose_of(e)
            out.append((pose * Pose((0.0, 0.0, size[2] / 2)), size))
        return out

    return LabScene(
        wm, arm, model, CollisionChecker(model, obstacles), static, tops(PALLET), tops(COMPARTMENT), tool_length(model)
    )


def tool_length(robot: RobotModel) -> float:
    """How far the tool centre point (a ``tcp`` or ``panda_grasptarget`` frame on the tool's
    joint) lies from the planning tool frame; 0 when the model has none."""
    model = robot.model
    tool = model.frames[robot.tool_id]
    for name in ("tcp", "panda_grasptarget"):
        if model.existFrame(name):
            tcp = model.frames[model.getFrameId(name)]
            if tcp.parentJoint == tool.parentJoint:
                return float(np.linalg.norm((tool.placement.inverse() * tcp.placement).translation))
    return 0.0


def lab_spec(
    scene: LabScene, robot: str = "ur10", *, grid: int = 3, heights: tuple[float, ...] = PALLET_HEIGHTS
) -> tuple[dict[str, np.ndarray], dict[str, list[Pose]]]:
    """The named joint poses and the tool-pose grids of the lab library (``grid`` × ``grid``
    poses over the inner 60 % of each pallet at each of ``heights`` above its top)."""
    model, home = scene.robot, home_for(scene.robot)
    lift = scene.tool_length  # the heights are the tool centre point's: the tool frame is higher
    named = {"home": home}
    rng = np.random.default_rng(0)
    grids: dict[str, list[Pose]] = {"pallet": [], "kit": []}
    for top, size in scene.pallets:
        x0, y0, z0 = top.position
        fractions = np.linspace(-0.3, 0.3, grid) if grid > 1 else np.zeros(1)
        for h in heights:
            for fx in fractions:
                for fy in fractions:
                    grids["pallet"].append(down(x0 + float(fx) * size[0], y0 + float(fy) * size[1], z0 + h + lift))
        ik = model.ik(down(x0, y0, z0 + max(heights) + lift), home, rng=rng)
        if ik.ok and scene.checker.is_valid(ik.q) and "above_pallet" not in named:
            named["above_pallet"] = ik.q
    for top, _ in scene.compartments:
        for h in KIT_HEIGHTS:
            grids["kit"].append(down(*top.position[:2], top.position[2] + h + lift))
    if scene.compartments:
        xs = np.mean([t.position for t, _ in scene.compartments], axis=0)
        ik = model.ik(down(xs[0], xs[1], xs[2] + max(KIT_HEIGHTS) + 0.1 + lift), home, rng=rng)
        if ik.ok and scene.checker.is_valid(ik.q):
            named["above_kit"] = ik.q
    return named, {g: p for g, p in grids.items() if p}


def lab_connect(grids: dict[str, Any]) -> list[tuple[str, str]]:
    connect = [("named", "named"), *(("named", g) for g in grids)]
    if "pallet" in grids and "kit" in grids:
        connect.append(("pallet", "kit"))
    if "kit" in grids:
        connect.append(("kit", "kit"))
    return connect


def open_library(
    scene: LabScene,
    robot: str = "ur10",
    directory: str | Path = DEFAULT_DIR,
    *,
    progress: Any = None,
    timeout: float = 2.0,
    grid: int = 3,
    heights: tuple[float, ...] = PALLET_HEIGHTS,
) -> tuple[TrajectoryLibrary, dict[str, float]]:
    """The scene's library from ``directory`` when stored under the same key, else precomputed
    (and saved). Returns it and stats: ``reused`` (0/1), ``trajectories``, ``seconds``."""
    t0 = time.perf_counter()
    named, grids = lab_spec(scene, robot, grid=grid, heights=heights)
    connect = lab_connect(grids)
    key = TrajectoryLibrary.key_for(scene.robot, scene.static, named, grids, connect)
    lib = TrajectoryLibrary.load(directory, key, scene.robot, scene.checker)
    reused = lib is not None
    if lib is None:
        lib = TrajectoryLibrary.build(
            scene.robot,
            scene.checker,
            named,
            grids,
            connect=connect,
            static_obstacles=scene.static,
            seed_q=home_for(scene.robot),
            timeout=timeout,
            progress=progress,
        )
        lib.save(directory)
    stats = {
        "reused": float(reused),
        "trajectories": float(len(lib.trajectories)),
        "pairs": float(len(lib.pairs())),
        "poses": float(len(lib.poses)),
        "seconds": time.perf_counter() - t0,
    }
    return lib, stats
