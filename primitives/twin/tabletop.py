"""Seed 004's pipeline on a tabletop robot: perceive, build the twin, grasp, re-estimate the
object in the hand, sample placements, simulate them in the twin, check, rank, execute.

:class:`TwinPipeline` drives the robot only through its devices (arm, gripper, wrist and base
cameras, and the physics sandbox the twin lives in) and advances its clock through the two
callables it is given. Each stage returns what it found and a stage name on failure — the
failure stages of Table 4.4 (grasp, alignment, sampling, checker, execution) — so a skill can
report them and a benchmark can count them. It never reads the world's ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from primitives.motion.collision import Obstacle
from primitives.motion.kinematics import RobotModel
from primitives.perception.antipodal_grasps import Grasp, select_for_object, top_grasps
from primitives.perception.materials import material_of
from primitives.perception.mesh_alignment import Alignment, Observation, align
from primitives.perception.mesh_library import COLOURS, Mesh, MeshLibrary
from primitives.perception.rgbd_segmentation import Segment, pick, segment_frame
from primitives.twin.arm_motion import TCP_OFFSET, ArmMotion, down_pose, pointing_pose
from primitives.twin.checker import Task, check, checker_camera, clearest_view
from primitives.twin.reachability import ReachabilityMap, farthest_point_rotations, perturb
from primitives.twin.simulate_before_execute import Ranked, simulate_before_execute
from primitives.twin.success_model import phi
from skiros.device.interfaces import CameraIntrinsics, Gripper, Motion, MotionStatus, RGBDCamera
from skiros.device.manager import DeviceManager
from skiros.device.physics_sandbox import BodySpec, PhysicsSandbox, SandboxImage, ShapePart
from skiros.world.pose import Pose

#: Table 4.2
SAMPLES = 9
MARGIN_FACTOR = 0.6
POSITION_TOLERANCE = 0.03
ORIENTATION_TOLERANCE = 0.08
#: how far (m) around the target the reachability map's voxels are pooled for orientations
SEARCH_RANGE = 0.15
#: planner runs per candidate, the shortest path kept (the thesis: 10)
PLANNER_RUNS = 3
#: the longest joint-space path (rad) a placement may take from where the object was shown
MAX_PATH_LENGTH = 12.0
#: whether the rule-based placement is one of the N candidates (our addition to the thesis)
INCLUDE_DEFAULT = True
#: twins each candidate is simulated in: the nominal one and perturbed ones (sizes, friction, restitution)
VARIANTS = 3
#: simulated seconds a placement is left to settle, in the twin and in the world
SETTLE = 1.5
#: the first opening on release (m beyond the grasp width), and the full opening (m)
RELEASE_GAP = 0.02
MAX_OPENING = 0.17
#: the observation pose of the wrist camera, and the presentation pose to the base camera
OBSERVE_FROM, OBSERVE_AT = (0.45, 0.0, 1.0), (0.70, 0.0, 0.0)
PRESENT_TCP = (0.60, 0.0, 0.40)
REGION = (0.35, 1.05, -0.55, 0.55)
CHECKER_INTRINSICS = CameraIntrinsics(320, 240, 300.0, 300.0, 159.5, 119.5, 0.05, 3.0)
#: the nouns' typical largest size (m), to tell same-coloured segments apart
TYPICAL_SIZE = {"banana": 0.2, "basket": 0.27, "cube": 0.05, "cup": 0.09, "box": 0.14}


@dataclass
class TwinObject:
    """An object of the twin: noun, colour, the aligned mesh (scaled), its pose and segment."""

    noun: str
    colour: str
    mesh: Mesh
    pose: Pose
    segment: Segment
    alignment: Alignment

    def spec(self, name: str, *, static: bool = False) -> BodySpec:
        material = material_of(self.noun)
        volume = sum(_volume(p) for p in self.mesh.parts)
        mass = 0.0 if static else material.density * volume
        return BodySpec(name, self.mesh.parts, self.pose, mass, material.friction, material.restitution)

    @property
    def top(self) -> float:
        return float(self.pose.position[2] + _half_height(self.mesh, self.pose))


def _volume(part: ShapePart) -> float:
    d = part.dims
    if part.kind == "box":
        return 8 * d[0] * d[1] * d[2]
    if part.kind == "sphere":
        return 4 / 3 * math.pi * d[0] ** 3
    return math.pi * d[0] ** 2 * d[1] + (4 / 3 * math.pi * d[0] ** 3 if part.kind == "capsule" else 0.0)


def _half_height(mesh: Mesh, pose: Pose) -> float:
    r = np.abs(pose.as_matrix()[2, :3])
    return float(r @ np.asarray(mesh.size)) / 2


@dataclass
class Candidate:
    """A placement: the object's pose, the TCP's, the joint configuration and the planned path."""

    object_pose: Pose
    tcp_pose: Pose
    q: np.ndarray
    path: np.ndarray
    tcp_from_object: Pose


@dataclass(frozen=True)
class TwinOutcome:
    """A simulated candidate: the checker's image, and the twin's final poses (for scoring)."""

    image: SandboxImage
    moved_pose: Pose
    target_pose: Pose
    #: the checker's renderings of the perturbed twins
    variant_images: list[SandboxImage] = field(default_factory=list)


@dataclass(frozen=True)
class PlacementGoal:
    """What an instruction asks, for the pipeline: the moved and the target object (noun,
    colour), the relation (``in`` or ``on``) and whether the moved object ends upside down."""

    moved: tuple[str, str]
    target: tuple[str, str]
    relation: str
    upside_down: bool = False

    @property
    def checker_task(self) -> Task:
        return Task(self.moved[1], self.target[1], self.relation, self.upside_down)


@dataclass
class Trial:
    """What one run found, stage by stage; ``failed`` names the stage that failed (perception,
    grasp, sampling, execution), if one did. ``moved`` and ``target`` are the twin's objects."""

    goal: PlacementGoal
    failed: str = ""
    message: str = ""
    moved: TwinObject | None = None
    target: TwinObject | None = None
    grasp: Grasp | None = None
    in_hand: Pose | None = None
    candidates: list[Candidate] = field(default_factory=list)
    ranked: list[Ranked[Candidate, TwinOutcome]] = field(default_factory=list)
    executed: Candidate | None = None

    def fail(self, stage: str, message: str) -> Trial:
        self.failed, self.message = stage, message
        return self


class TwinPipeline:
    """The robot's side of seed 004 for one instruction (moved object, target, relation)."""

    def __init__(
        self,
        devices: DeviceManager,
        robot: RobotModel,
        run: Callable[[Motion], Motion],
        wait: Callable[[float], None],
        *,
        robot_name: str = "ur10",
        seed: int = 0,
        reachability: ReachabilityMap | None = None,
    ) -> None:
        self.devices = devices
        arm = devices.of_kind("arm")[0]
        self.gripper: Gripper = devices.of_kind("gripper")[0]  # type: ignore[assignment]
        self.wrist: RGBDCamera = devices.get("wrist_camera")  # type: ignore[assignment]
        self.base_camera: RGBDCamera = devices.get("base_camera")  # type: ignore[assignment]
        self.sandbox: PhysicsSandbox = devices.of_kind("physics_sandbox")[0]  # type: ignore[assignment]
        self.run, self.wait = run, wait
        self.rng = np.random.default_rng(seed)
        self.motion = ArmMotion(robot, arm, run, rng=np.random.default_rng(seed), seed=seed)  # type: ignore[arg-type]
        self.library = MeshLibrary(np.random.default_rng(seed + 7))
        self.reach = reachability or ReachabilityMap.cached(robot, robot_name, tcp=TCP_OFFSET)
        self.table_height = 0.0
        self.segments: list[Segment] = []

    # -- perception and the twin ---------------------------------------------------------
    def observe(self) -> list[Segment]:
        """Look at the table from the observation pose and segment what is there."""
        self.motion.set_obstacles([self._table_box()])
        moved = self.motion.move_to_pose(pointing_pose(OBSERVE_FROM, OBSERVE_AT))
        if not moved.ok:
            raise RuntimeError(f"cannot reach the observation pose: {moved.message}")
        frame = self.wrist.capture()
        self.frame = frame
        self.segments = segment_frame(frame.rgb, frame.depth, self.wrist.intrinsics, frame.camera_pose, region=REGION)
        low = [float(np.percentile(s.points[:, 2], 1)) for s in self.segments]
        self.table_height = float(np.median(low)) - 0.002 if low else 0.0
        return self.segments

    def twin_object(self, noun: str, colour: str, *, exclude: Segment | None = None) -> TwinObject | None:
        """Find the noun's segment, draw its mesh, align it (coarse then fine)."""
        segments = [s for s in self.segments if s is not exclude]
        segment = pick(segments, colour, TYPICAL_SIZE.get(noun, 0.1))
        if segment is None:
            return None
        mesh = self.library.generate(noun, colour)
        obs = Observation(segment.mask, self.frame.rgb, self.frame.depth, self.frame.camera_pose, self.wrist.intrinsics)
        result = align(self.sandbox, mesh, obs, self.table_height, seed=int(self.rng.integers(1 << 30)))
        return TwinObject(noun, colour, mesh.scaled(result.scale), result.pose, segment, result)

    def build_twin(self, objects: dict[str, TwinObject]) -> None:
        """The twin scene: table, the aligned objects, and the other segments as static boxes."""
        sb = self.sandbox
        sb.clear()
        sb.add_body(
            BodySpec(
                "table", (ShapePart("box", (0.8, 0.9, 0.03)),), Pose((0.75, 0.0, self.table_height - 0.03)), 0.0, 0.7
            )
        )
        used = {id(o.segment) for o in objects.values()}
        for i, s in enumerate(self.segments):
            if id(s) in used:
                continue
            lo, hi = s.points.min(axis=0), s.points.max(axis=0)
            hi[2] = max(hi[2], lo[2] + 0.01)
            lo[2] = self.table_height
            half = v3((hi - lo) / 2)
            sb.add_body(
                BodySpec(
                    f"other_{i}",
                    (ShapePart("box", half, rgba=(*COLOURS[s.colour], 1.0)),),
                    Pose(v3((hi + lo) / 2)),
                    0.0,
                    0.6,
                )
            )
        for name, obj in objects.items():
            sb.add_body(obj.spec(name))

    def _table_box(self) -> Obstacle:
        return Obstacle("table", (1.6, 1.8, 0.06), Pose((0.75, 0.0, self.table_height - 0.03)))

    def obstacles(self, skip: tuple[Segment, ...] = ()) -> list[Obstacle]:
        """The table and every segment but ``skip`` as boxes (the base frame is the world's)."""
        out = [self._table_box()]
        for i, s in enumerate(self.segments):
            if any(s is k for k in skip):
                continue
            lo, hi = s.points.min(axis=0), s.points.max(axis=0)
            lo[2] = self.table_height
            out.append(
                Obstacle(
                    f"segment_{i}",
                    v3(hi - lo + 0.01),
                    Pose(v3((hi + lo) / 2)),
                )
            )
        return out

    # -- the whole task, in two halves ------------------------------------------------------
    def prepare(self, goal: PlacementGoal) -> Trial:
        """Perceive, build the twin of the moved and the target object, grasp the moved one and
        re-estimate it in the hand. The trial says where it stopped if it did."""
        trial = Trial(goal)
        try:
            self.observe()
        except RuntimeError as exc:
            return trial.fail("perception", str(exc))
        trial.moved = self.twin_object(*goal.moved)
        if trial.moved is None:
            return trial.fail("perception", f"no {goal.moved[1]} {goal.moved[0]} in view")
        trial.target = self.twin_object(*goal.target, exclude=trial.moved.segment)
        if trial.target is None:
            return trial.fail("perception", f"no {goal.target[1]} {goal.target[0]} in view")
        self.build_twin({"moved": trial.moved, "target": trial.target})
        trial.grasp, why = self.grasp(trial.moved)
        if trial.grasp is None:
            return trial.fail("grasp", why)
        # the prior in the hand: the object where it was seen, the TCP where the fingers closed
        prior = self.grasp_pose(trial.grasp, trial.moved).inverse() * trial.moved.pose
        trial.in_hand = self.reestimate_in_hand(trial.moved, prior)
        return trial

    def place(self, trial: Trial, *, n: int = SAMPLES) -> Trial:
        """Sample N placements, simulate and check them in the twin, rank them, execute the best."""
        goal, moved, target = trial.goal, trial.moved, trial.target
        assert moved is not None and target is not None and trial.in_hand is not None, "place() after prepare()"
        # the rule's placement (centroid + margin, default orientation) is one of the N candidates:
        # the twin judges it like the sampled ones
        default = self.default_candidate(moved, target, goal.relation, trial.in_hand) if INCLUDE_DEFAULT else None
        sampled = self.sample(
            moved, target, goal.relation, trial.in_hand, n - (default is not None), upside_down=goal.upside_down
        )
        trial.candidates = [*([default] if default is not None else []), *sampled]
        if not trial.candidates:
            return trial.fail("sampling", "no reachable, planned candidate")
        trial.ranked = self.rank(trial.candidates, "moved", "target", target, goal.checker_task, moved)
        best = trial.ranked[0]
        if not best.label:
            trial.message = "no candidate passed the checker in the twin; executing the most probable"
        trial.executed = best.candidate
        ok, why = self.execute(best.candidate)
        return trial if ok else trial.fail("execution", why)

    def grasp_pose(self, grasp: Grasp, obj: TwinObject) -> Pose:
        """The TCP pose where the fingers close on a grasp of ``obj``."""
        top = float(np.percentile(obj.segment.points[:, 2], 97))
        z = max(self.table_height + 0.024, min(top - 0.012, float(grasp.centre[2]) + 0.012))
        return down_pose(float(grasp.centre[0]), float(grasp.centre[1]), z, grasp.yaw)

    # -- grasping ------------------------------------------------------------------------
    def grasp(self, obj: TwinObject, attempts: int = 3) -> tuple[Grasp | None, str]:
        """Antipodal candidates over the scene, Eq. 3.3 for the object, then pick it up."""
        scene = [g for s in self.segments for g in top_grasps(s.points)]
        mine = select_for_object(scene, obj.segment.points)
        if not mine:
            return None, "no grasp candidate on the object"
        for g in mine[:attempts]:
            at = self.grasp_pose(g, obj)
            z = at.position[2]
            pre = Pose((at.position[0], at.position[1], z + 0.15), at.orientation)
            self.motion.set_obstacles(self.obstacles(skip=(obj.segment,)))
            self.run(self.gripper.open())
            moved = self.motion.move_to_pose(pre)
            if not moved.ok:
                continue
            self.motion.move_line((0.0, 0.0, z - pre.position[2]))
            self.run(self.gripper.close(25.0))
            self.motion.move_line((0.0, 0.0, 0.2))
            self.wait(0.3)
            if self.gripper.grasp_detected():  # the grasp checker: the fingers stopped on something
                return g, ""
            self.run(self.gripper.open())
        return None, f"no grasp held within {attempts} attempts"

    # -- the object in the hand ------------------------------------------------------------
    def reestimate_in_hand(self, obj: TwinObject, prior_tcp_from_object: Pose) -> Pose:
        """Show the object to the base camera and align its mesh again near the prior pose;
        returns the object's pose in the TCP frame (the prior if the view does not suffice)."""
        self.motion.set_obstacles([self._table_box()], held=[])
        moved = self.motion.move_to_pose(down_pose(*PRESENT_TCP, yaw=_yaw_of(self.motion.tcp())))
        if not moved.ok:
            return prior_tcp_from_object
        self.wait(0.3)
        frame = self.base_camera.capture()
        tcp = self.motion.tcp()
        segs = segment_frame(
            frame.rgb, frame.depth, self.base_camera.intrinsics, frame.camera_pose, table_height=-1.0, min_points=20
        )
        prior = tcp * prior_tcp_from_object
        near = [
            s for s in segs if s.colour == obj.colour and np.linalg.norm(s.centroid - np.asarray(prior.position)) < 0.12
        ]
        if not near:
            return prior_tcp_from_object
        seg = max(near, key=lambda s: len(s.points))
        obs = Observation(seg.mask, frame.rgb, frame.depth, frame.camera_pose, self.base_camera.intrinsics)
        # hypotheses around the prior: the object may have turned in the fingers
        turns = [Pose((0.0, 0.0, 0.0), q) for q in _small_turns()]
        candidates = [
            Pose(prior.position, (tcp * Pose((0, 0, 0), t.orientation) * tcp.inverse() * prior).orientation)
            for t in turns
        ]
        mesh = obj.mesh.scaled(1.0 / max(obj.mesh.size))
        try:
            result = align(self.sandbox, mesh, obs, -1.0, candidates=candidates, seed=int(self.rng.integers(1 << 30)))
        except ValueError:
            return prior_tcp_from_object
        if not math.isfinite(result.rmse) or result.fitness < 0.3:
            return prior_tcp_from_object
        return tcp.inverse() * result.pose

    # -- strategy sampling ---------------------------------------------------------------
    def interaction_area(self, target: TwinObject, relation: str) -> tuple[np.ndarray, np.ndarray]:
        """The centroid and xy half extents of where the moved object should go: inside the
        container's rim, or the support's top face — from the target's observed points (their
        top band), so a twin that came out too tall or too low does not move the area."""
        pts = target.segment.points
        top = float(np.percentile(pts[:, 2], 98))
        band = 0.015 if relation == "in" else 0.008
        area = pts[pts[:, 2] > top - band]
        if len(area) < 3:
            area = pts
        lo, hi = area[:, :2].min(axis=0), area[:, :2].max(axis=0)
        shrink = 0.6 if relation == "in" else 0.3
        return np.array([*(lo + hi) / 2, top]), (hi - lo) / 2 * shrink

    def margin(self, moved: TwinObject) -> float:
        """Table 4.2's dropping margin: 0.6 × the grasped object's largest dimension."""
        return MARGIN_FACTOR * max(moved.mesh.size)

    def sample(
        self,
        moved: TwinObject,
        target: TwinObject,
        relation: str,
        tcp_from_object: Pose,
        n: int = SAMPLES,
        *,
        upside_down: bool = False,
    ) -> list[Candidate]:
        """N reachable, planned candidates: positions over the interaction area, orientations from
        the reachability map (farthest-point sampled, perturbed), IK within Table 4.2's tolerances
        and RRTConnect (best of several runs)."""
        centre, half = self.interaction_area(target, relation)
        object_from_tcp = tcp_from_object.inverse()
        held = [Obstacle("held", v3(np.asarray(moved.mesh.size)), (TCP_OFFSET * tcp_from_object))]
        # the target is no obstacle to the plan: touching it is for the twin to judge
        self.motion.set_obstacles(
            self.obstacles(skip=(moved.segment, target.segment)), held=held, opening=self.gripper.width()
        )
        out: list[Candidate] = []
        target_position = centre + np.array([0.0, 0.0, self.margin(moved)])
        pool = self.reach.rotations_near(target_position, search_range=SEARCH_RANGE, at_least=6 * n)
        pool = pool[_not_upwards(pool)] if len(pool) else pool
        if len(pool) == 0:
            return out
        pool = _with_prior(pool, tcp_from_object, relation, upside_down)
        rotations = perturb(farthest_point_rotations(pool, 6 * n, self.rng), math.radians(3.0), self.rng)
        # last, should the map's orientations leave fewer than N: the TCP pointing down at four
        # quarter turns of its yaw (reachable over the whole table, and the fingers turned away
        # from a neighbour beside the target)
        rotations = np.vstack([rotations, _down_turns(_yaw_of(self.motion.tcp()))])
        for q_tcp in rotations:
            if len(out) >= n:
                break
            jitter = self.rng.uniform(-1.0, 1.0, 2) * half
            p_obj = target_position + np.array([jitter[0], jitter[1], 0.0])
            # the TCP's orientation from the map, the object's from the hand (Eq. 3.9)
            tcp_rot = Pose((0.0, 0.0, 0.0), (float(q_tcp[0]), float(q_tcp[1]), float(q_tcp[2]), float(q_tcp[3])))
            obj_rot = tcp_rot * Pose((0, 0, 0), tcp_from_object.orientation)
            obj_pose = Pose(v3(p_obj), obj_rot.orientation)
            tcp_pose = obj_pose * object_from_tcp
            candidate = self._reach(obj_pose, tcp_pose, tcp_from_object, tolerant=True)
            if candidate is not None:
                out.append(candidate)
        return out

    def _reach(self, obj_pose: Pose, tcp_pose: Pose, tcp_from_object: Pose, *, tolerant: bool) -> Candidate | None:
        ik = self.motion.ik(
            tcp_pose,
            position_tolerance=POSITION_TOLERANCE if tolerant else 1e-3,
            rotation_tolerance=ORIENTATION_TOLERANCE if tolerant else math.radians(0.5),
        )
        if not ik.ok or ik.q is None:
            return None
        planned, path = self.motion.plan(ik.q, runs=PLANNER_RUNS)
        if path is None or planned.path_length > MAX_PATH_LENGTH:
            return None  # unplanned, or a swing of the whole arm to put the object down: not a placement
        reached = self.motion.tcp(ik.q)  # where the arm really puts the TCP, within the tolerances
        return Candidate(reached * tcp_from_object, reached, ik.q, path, tcp_from_object)

    def default_candidate(
        self, moved: TwinObject, target: TwinObject, relation: str, tcp_from_object: Pose
    ) -> Candidate | None:
        """The no-simulation baseline: the object's centre at the interaction area's centroid
        plus the margin, the TCP pointing down at its current yaw (the default orientation)."""
        centre, _ = self.interaction_area(target, relation)
        p_obj = centre + np.array([0.0, 0.0, self.margin(moved)])
        tcp_down = down_pose(0.0, 0.0, 0.0, _yaw_of(self.motion.tcp()))
        offset = tcp_down.rotate_vector(tcp_from_object.position)  # TCP → object, in the world
        tcp_pose = Pose(v3(p_obj - np.asarray(offset)), tcp_down.orientation)
        held = [Obstacle("held", v3(np.asarray(moved.mesh.size)), TCP_OFFSET * tcp_from_object)]
        self.motion.set_obstacles(
            self.obstacles(skip=(moved.segment, target.segment)), held=held, opening=self.gripper.width()
        )
        return self._reach(tcp_pose * tcp_from_object, tcp_pose, tcp_from_object, tolerant=True)

    def simulate(
        self,
        candidate: Candidate,
        moved_name: str,
        target_name: str,
        checker_target: np.ndarray,
        variants: list[tuple[BodySpec, BodySpec]] = (),  # type: ignore[assignment]
        view: Pose | None = None,
    ) -> TwinOutcome:
        """One candidate in the twin: the open gripper at the reached TCP pose, the object in it,
        released; after settling, the twin rendered from the checker's −60° viewpoint (and the
        twin's own final poses, which only a benchmark may use to score the checker). Then the
        same in each perturbed twin of ``variants`` (the moved and the target body replaced):
        their renderings sample the twin's uncertainty, E over p_W in Eq. 1.2."""
        sb = self.sandbox
        saved = sb.save()
        camera = checker_camera(checker_target) if view is None else view
        images = []
        try:
            for k, variant in enumerate([None, *variants]):
                if variant is not None:
                    sb.restore(saved)
                    sb.add_body(variant[0])
                    sb.add_body(variant[1])
                sb.set_pose(moved_name, candidate.object_pose)
                for part in _gripper_parts(candidate.tcp_pose):
                    sb.add_body(part)
                sb.simulate(SETTLE)
                sb.remove_body("__gripper__")  # the gripper retreats before the look, as in the world
                images.append(sb.render(camera, CHECKER_INTRINSICS))
                if k == 0:
                    nominal = (sb.body_pose(moved_name), sb.body_pose(target_name))
            return TwinOutcome(images[0], nominal[0], nominal[1], images[1:])
        finally:
            sb.restore(saved)

    def variants(
        self, moved: TwinObject, target: TwinObject, count: int = VARIANTS - 1
    ) -> list[tuple[BodySpec, BodySpec]]:
        """Perturbed twins of the moved and the target object: sizes ±10 %, friction ±20 %,
        restitution ±0.1, the target shifted up to 4 mm — what the robot is unsure of."""
        out = []
        for _ in range(count):
            pair = []
            for name, obj in (("moved", moved), ("target", target)):
                nominal = obj.spec(name)
                scale = float(self.rng.uniform(0.9, 1.1))
                parts = obj.mesh.scaled(scale).parts
                pose = obj.pose
                if name == "target":
                    dx, dy = self.rng.uniform(-0.004, 0.004, 2)
                    pose = Pose((pose.position[0] + dx, pose.position[1] + dy, pose.position[2]), pose.orientation)
                pair.append(
                    BodySpec(
                        name,
                        parts,
                        pose,
                        nominal.mass * scale**3,
                        nominal.friction * float(self.rng.uniform(0.8, 1.2)),
                        float(np.clip(nominal.restitution + self.rng.uniform(-0.1, 0.1), 0.0, 1.0)),
                    )
                )
            out.append((pair[0], pair[1]))
        return out

    def rank(
        self,
        candidates: list[Candidate],
        moved_name: str,
        target_name: str,
        target: TwinObject,
        task: Task,
        moved: TwinObject | None = None,
    ) -> list[Ranked[Candidate, TwinOutcome]]:
        """simulate_before_execute over the candidates: twin simulation (nominal and perturbed
        twins), image checker, GP; among the accepted, the ones accepted in more twins first."""
        look_at = np.asarray(target.pose.position) + np.array([0.0, 0.0, 0.05])
        variants = self.variants(moved, target) if moved is not None else []
        # the front view that sees the support best, before anything is placed (the moved object
        # is still in the hand, out of the twin's scene)
        saved = self.sandbox.save()
        self.sandbox.set_pose(moved_name, Pose((0.0, 0.0, -5.0)))
        view = clearest_view(lambda cam: self.sandbox.render(cam, CHECKER_INTRINSICS), look_at, task.target_colour)
        self.sandbox.restore(saved)
        return simulate_before_execute(
            candidates,
            lambda c: self.simulate(c, moved_name, target_name, look_at, variants, view),
            lambda c, outcome: check(outcome.image, task),
            features=lambda c: phi(np.asarray(c.tcp_pose.position), np.asarray(c.tcp_pose.orientation))[0],
            score=lambda c, outcome: float(np.mean([check(i, task) for i in [outcome.image, *outcome.variant_images]])),
        )

    # -- execution in the world ------------------------------------------------------------
    def execute(self, candidate: Candidate) -> tuple[bool, str]:
        """Move to the candidate's configuration along its planned path (the shortest of the
        planner's runs, from where the arm still is; re-planned if the arm has moved since), open
        the gripper, let it settle, retreat."""
        q = self.motion.q()
        if len(candidate.path) and np.allclose(candidate.path[0], q, atol=0.01):
            moved = self.motion.execute_path(np.vstack([q, candidate.path[1:]]))
        else:
            moved = self.motion.move_to(candidate.q, runs=PLANNER_RUNS)
        if not moved.ok:
            return False, moved.message
        # release gently: a little first, so that pads sticking to a light object cannot fling it
        self.run(self.gripper.open(min(self.gripper.width() + RELEASE_GAP, MAX_OPENING)))
        self.wait(SETTLE)
        self.run(self.gripper.open())
        self.motion.set_obstacles([], held=[])
        self.motion.move_line((0.0, 0.0, 0.12))
        self.wait(1.0)
        return True, ""


def v3(values: Any) -> tuple[float, float, float]:
    """Three numbers as a 3-tuple of floats (a position, a size)."""
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def _yaw_of(pose: Pose) -> float:
    m = pose.as_matrix()
    x = m[:3, 0]
    return math.atan2(float(x[1]), float(x[0]))


def _not_upwards(quats: np.ndarray) -> np.ndarray:
    """Orientations whose tool z points no more than ~25° above the horizontal (a gripper
    pointing at the sky would hold the object under itself)."""
    from scipy.spatial.transform import Rotation

    z = Rotation.from_quat(quats).as_matrix()[:, :, 2]
    return z[:, 2] < 0.4


def _with_prior(pool: np.ndarray, tcp_from_object: Pose, relation: str, upside_down: bool) -> np.ndarray:
    """The tool orientations whose object orientation the instruction allows — the orientation
    counterpart of the interaction area (our addition; the thesis samples rotations freely):
    *upside down* wants the object's +z within 45° of straight down, *on* a face of the object
    within 25° of horizontal. When the prior leaves fewer than three, the pool is kept whole."""
    from scipy.spatial.transform import Rotation

    if relation != "on" and not upside_down:
        return pool
    hand = Rotation.from_quat(np.asarray(tcp_from_object.orientation))
    obj = (Rotation.from_quat(pool) * hand).as_matrix()
    keep = obj[:, 2, 2] < -0.7 if upside_down else np.abs(obj[:, 2, :]).max(axis=1) > 0.9
    return pool[keep] if keep.sum() >= 3 else pool


def _down_turns(yaw: float) -> np.ndarray:
    """TCP orientations (x, y, z, w) pointing straight down at ``yaw`` and its quarter turns."""
    return np.asarray([down_pose(0.0, 0.0, 0.0, yaw + k * math.pi / 2).orientation for k in range(4)])


def _small_turns() -> list[tuple[float, float, float, float]]:
    out = [(0.0, 0.0, 0.0, 1.0)]
    for axis in ((1, 0, 0), (0, 1, 0), (0, 0, 1)):
        for a in (-0.35, 0.35, math.pi):
            s = math.sin(a / 2)
            out.append((axis[0] * s, axis[1] * s, axis[2] * s, math.cos(a / 2)))
    return out


def _gripper_parts(tcp: Pose) -> list[BodySpec]:
    """The open parallel gripper as static boxes, in the TCP's frame (base and two fingers)."""
    dark = (0.2, 0.2, 0.22, 1.0)
    parts = (
        ShapePart("box", (0.03, 0.1, 0.025), Pose((0.0, 0.0, -0.085)), dark),
        ShapePart("box", (0.015, 0.006, 0.04), Pose((0.0, 0.091, -0.02)), dark),
        ShapePart("box", (0.015, 0.006, 0.04), Pose((0.0, -0.091, -0.02)), dark),
    )
    return [BodySpec("__gripper__", parts, tcp, 0.0, 0.5)]


def motion_ok(motion: Motion) -> bool:
    return motion.status is MotionStatus.SUCCEEDED


__all__ = ["SAMPLES", "Candidate", "PlacementGoal", "Trial", "TwinObject", "TwinOutcome", "TwinPipeline"]
