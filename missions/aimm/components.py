"""The mission's components (seed 003 Table I), each talking to the world model through one interface.

A component gets its interface at construction — a :mod:`skiros.world.interfaces` object in
one process, or the matching client of :mod:`skiros.remote.interface_services` in its own —
and never sees the world model otherwise. Sensors and actuators (the odometry, the marker
camera, the arm) are the simulated site's (:class:`devices.sim.marker_site.MarkerSite`), passed
in by the mission as what they are: readings and commands, never ground truth.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import yaml

from devices.sim.marker_site import MarkerSighting
from missions.aimm.landmark_fit import PlanarFit, fit_planar_pose
from missions.aimm.site import stone_document
from skiros.world.errors import UnknownElementError
from skiros.world.pose import Pose

ROVER = ":rover"
EFFECTOR = ":ur10_effector"
ARM = ":ur10"
PAN_TILT = ":pan_tilt"
CAMERA = ":nav_camera_left"
WORLD = ":world"
LANDMARK = "aimm:Landmark"
MARKER = "skiros:FiducialMarker"
#: the effector's rest pose on the rover
HOME = Pose((0.6, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0))
#: spacing of the poses navigation tells while it drives (m)
WAYPOINT_SPACING = 2.5


def _average(poses: list[Pose]) -> Pose:
    """A mean pose: positions averaged, the first orientation kept (markers of one body agree to noise)."""
    n = len(poses)
    x = sum(p.position[0] for p in poses) / n
    y = sum(p.position[1] for p in poses) / n
    z = sum(p.position[2] for p in poses) / n
    return Pose((x, y, z), poses[0].orientation)


class FileSystem:
    """Tells the initial state and dumps the current one (file interface)."""

    name = "file_system"

    def __init__(self, file: Any) -> None:
        self.file = file

    def load_prior(self, document: dict[str, Any]) -> list[str]:
        return list(self.file.load_text(yaml.safe_dump(document, sort_keys=False)))

    def dump(self) -> str:
        return str(self.file.dump_text())


class MissionControl:
    """Tells a new scene at a point of interest (file interface), as ROSMC does."""

    name = "mission_control"

    def __init__(self, file: Any) -> None:
        self.file = file

    def add_scene(self, document: dict[str, Any]) -> list[str]:
        return list(self.file.load_text(yaml.safe_dump(document, sort_keys=False)))


class ObjectLocalizer:
    """Detects unknown objects (stones) on the terrain and tells an instance of each from its
    configuration file (file interface)."""

    name = "object_localizer"

    def __init__(self, file: Any) -> None:
        self.file = file
        self.count = 0

    def tell_stones(self, detections: list[Pose], scene: str) -> list[str]:
        """``detections``: stone poses in the scene's frame (from the segmentation)."""
        names = []
        for pose in detections:
            name = f"stone_{self.count}"
            self.count += 1
            self.file.load_text(yaml.safe_dump(stone_document(name, pose, scene), sort_keys=False))
            names.append(f":{name}")
        return names


class MarkerDetector:
    """Computes poses of marker-tagged objects from sightings and the markers' geometry (perception interface)."""

    name = "marker_detector"

    def __init__(self, perception: Any) -> None:
        self.perception = perception

    def update_from_image(
        self, rgb: Any, intrinsics: Any, family: str, camera: str = CAMERA, only: set[str] | None = None
    ) -> list[str]:
        """Find the markers in a camera image (their sizes from the perception interface) and tell the bodies' poses."""
        sizes: dict[int, float | None] = {}

        def size_of(marker_id: int) -> float | None:
            if marker_id not in sizes:
                try:
                    sizes[marker_id] = self.perception.marker_owner(family, marker_id).size
                except UnknownElementError:  # a marker the world model does not know: no pose for it
                    sizes[marker_id] = None
            return sizes[marker_id]

        return self.update(sightings_in_image(rgb, intrinsics, family, size_of), camera, only)

    def update(self, sightings: list[MarkerSighting], camera: str = CAMERA, only: set[str] | None = None) -> list[str]:
        """Tell the pose of every body (of ``only``) seen by a marker; the bodies told."""
        estimates: dict[str, list[Pose]] = {}
        for s in sightings:
            geometry = self.perception.marker_owner(s.family, s.id)
            if only is not None and geometry.body not in only:
                continue
            estimates.setdefault(geometry.body, []).append(s.pose * geometry.pose.inverse())
        for body, poses in sorted(estimates.items()):
            self.perception.tell_body_pose(body, _average(poses), camera)
        return sorted(estimates)


def sightings_in_image(rgb: Any, intrinsics: Any, family: str, size_of: Any) -> list[MarkerSighting]:
    """The markers of ``family`` an image shows, with their poses in the camera's optical frame
    (OpenCV's aruco and the marker sizes ``size_of(id)`` gives)."""
    from primitives.perception.fiducials import marker_poses  # here: a component process without images starts faster

    return [MarkerSighting(m.family, m.id, m.pose) for m in marker_poses(rgb, family, intrinsics, size_of)]


class Localization:
    """Estimates the rover's pose from landmark markers and tells it (generic interface).

    While the rover stands, it observes (:meth:`observe`) what the camera shows at each look (the head
    turns between looks); :meth:`localize` then fits the planar pose to every landmark marker
    seen, by least squares with outliers left out (:mod:`missions.aimm.landmark_fit`), and tells
    it. One marker alone gives its full pose (orientation and all) instead."""

    name = "localization"

    def __init__(self, generic: Any) -> None:
        self.generic = generic
        self._markers: dict[tuple[str, int], tuple[str, str]] | None = None
        self.sizes: dict[tuple[str, int], float] = {}
        #: the sightings of this stop: (marker in the base frame, marker in the world, weight, full-pose estimate)
        self._seen: list[tuple[Pose, Pose, float, Pose]] = []
        self.last_fit: PlanarFit | None = None

    def _landmark_markers(self) -> dict[tuple[str, int], tuple[str, str]]:
        if self._markers is None:
            found = {}
            for landmark, marker in self.generic.pairs(LANDMARK, MARKER):
                node = self.generic.get_node(marker)
                props = node["properties"]
                family = props["http://skiros.dev/ontology/aimm.owl#markerFamily"][0]
                number = props["http://skiros.dev/ontology/aimm.owl#markerId"][0]
                found[(family, int(number))] = (landmark, marker)
                self.sizes[(family, int(number))] = float(props["http://skiros.dev/ontology/aimm.owl#markerSize"][0])
            self._markers = found
        return self._markers

    def observe_image(self, rgb: Any, intrinsics: Any, family: str, camera: str = CAMERA) -> int:
        """Find the landmarks' markers in a camera image and keep them for :meth:`localize`."""
        self._landmark_markers()
        return self.observe(sightings_in_image(rgb, intrinsics, family, lambda i: self.sizes.get((family, i))), camera)

    def observe(self, sightings: list[MarkerSighting], camera: str = CAMERA) -> int:
        """Keep the landmark sightings (poses in ``camera``'s optical frame) for :meth:`localize`; how many were landmarks'."""
        known = self._landmark_markers()
        landmarks = [s for s in sightings if (s.family, s.id) in known]
        if not landmarks:
            return 0
        camera_in_base = self.generic.pose(camera, ROVER)
        for s in landmarks:
            _, marker = known[(s.family, s.id)]
            marker_world = self.generic.pose(marker)
            in_base = camera_in_base * s.pose
            distance = max(1.0, math.hypot(*s.pose.position))
            full = marker_world * s.pose.inverse() * camera_in_base.inverse()
            self._seen.append((in_base, marker_world, 1.0 / distance**2, full))
        return len(landmarks)

    def localize(self, sightings: list[MarkerSighting] | None = None, camera: str = CAMERA) -> bool:
        """Tell the rover's world pose from what was observed since the last call (and
        ``sightings``); False, and nothing told, when no landmark was seen or no two agree."""
        if sightings:
            self.observe(sightings, camera)
        seen, self._seen = self._seen, []
        self.last_fit = None
        if not seen:
            return False
        if len(seen) == 1:
            full = seen[0][3]
            x, y, yaw = full.position[0], full.position[1], full.rpy()[2]
        else:
            fit = fit_planar_pose(
                np.array([p.position[:2] for p, _, _, _ in seen]),
                np.array([m.position[:2] for _, m, _, _ in seen]),
                np.array([w for _, _, w, _ in seen]),
            )
            if fit is None:
                return False
            self.last_fit = fit
            x, y, yaw = fit.x, fit.y, fit.yaw
        self.generic.set_pose(ROVER, Pose.from_xyz_rpy(x, y, 0.0, yaw=yaw), frame=WORLD)
        return True


class Navigation:
    """Drives the base to navigation locations and tells its pose as it goes (generic interface)."""

    name = "navigation"

    def __init__(self, generic: Any) -> None:
        self.generic = generic

    def drive(self, location: str, scene: str, base: Any) -> None:
        """Drive to ``location`` (in ``scene``): the rover moves to the scene's subtree when it
        enters it, and its pose is told every :data:`~missions.aimm.components.WAYPOINT_SPACING` metres from odometry."""
        goal = self.generic.pose(location)
        start = self.generic.pose(ROVER)
        dx, dy = goal.position[0] - start.position[0], goal.position[1] - start.position[1]
        steps = max(1, math.ceil(math.hypot(dx, dy) / WAYPOINT_SPACING))
        heading = math.atan2(dy, dx)
        reparented = False
        for k in range(1, steps + 1):
            f = k / steps
            yaw = goal.rpy()[2] if k == steps else heading
            waypoint = Pose.from_xyz_rpy(start.position[0] + f * dx, start.position[1] + f * dy, 0.0, yaw=yaw)
            odometry = base.drive(waypoint)
            if not reparented and (f >= 0.5 or k == steps):
                self.generic.reparent(ROVER, scene)  # it entered the scene: one edge changes
                reparented = True
            self.generic.set_pose(ROVER, odometry, frame=WORLD)


class PanTilt:
    """Turns the head towards objects to look at (generic interface)."""

    name = "pan_tilt"

    def __init__(self, generic: Any) -> None:
        self.generic = generic
        self.rest = Pose((-0.3, 0.0, 1.2))

    def look_at(self, target: str) -> None:
        seen = self.generic.pose(target, ROVER)
        yaw = math.atan2(seen.position[1] - self.rest.position[1], seen.position[0] - self.rest.position[0])
        self.generic.set_pose(PAN_TILT, Pose.from_xyz_rpy(*self.rest.position, yaw=yaw))


class SamplingPointGenerator:
    """Tells poses on stones usable for measurements (generic interface)."""

    name = "sampling_point_generator"

    def __init__(self, generic: Any) -> None:
        self.generic = generic

    def generate(self, stone: str, count: int = 2) -> list[str]:
        points = []
        for k in range(count):
            angle = 2 * math.pi * k / count
            pose = Pose.from_xyz_rpy(0.03 * math.cos(angle), 0.03 * math.sin(angle), 0.03, pitch=math.pi)
            points.append(self.generic.add_node("aimm:SamplingPoint", stone, pose=pose, id=f"{stone}_point_{k}"))
        return points


class EnvironmentMap:
    """Asks the known objects in its region of interest, so the map models only the rest (physical interface)."""

    name = "environment_map"

    def __init__(self, physical: Any) -> None:
        self.physical = physical

    def known_objects(self, scene: str) -> int:
        return len(self.physical.collision_world(scene=scene, exclude=[ROVER]))


class MotionPlanner:
    """Builds its collision environment from the concrete objects of the current scene (physical interface)."""

    name = "motion_planner"

    def __init__(self, physical: Any) -> None:
        self.physical = physical

    def prepare(self, scene: str) -> int:
        return len(self.physical.collision_world(scene=scene, frame=ARM, exclude=[ROVER]))


class ArmController:
    """Asks the payload at the end effector, to compensate its load (physical interface)."""

    name = "arm_controller"

    def __init__(self, physical: Any) -> None:
        self.physical = physical

    def payload(self) -> float:
        return float(self.physical.mass_properties(EFFECTOR).mass)


class Executive:
    """Runs the manipulation: tells the effector's poses as the arm moves (generic interface)."""

    name = "executive"

    def __init__(self, generic: Any) -> None:
        self.generic = generic

    def move_effector(self, frame: str) -> Pose:
        """Bring the effector to ``frame`` (an approach, a grasp); its pose on the rover."""
        pose = self.generic.pose(frame, ROVER)
        self.generic.set_pose(EFFECTOR, pose)
        return pose

    def home(self) -> None:
        self.generic.set_pose(EFFECTOR, HOME)


class Decision:
    """Chooses what to move where and tells the expected result (decision-making interface)."""

    name = "decision"

    def __init__(self, decision: Any) -> None:
        self.decision = decision

    def loaded_lander_storages(self, scene: str) -> list[str]:
        return list(self.decision.marked_storages(scene=scene, empty=False))

    def free_marked_storages(self, scene: str) -> list[str]:
        return list(self.decision.marked_storages(scene=scene, empty=True))

    def free_robot_storage(self) -> str | None:
        free = self.decision.robot_storages(ROVER, empty=True)
        return free[0] if free else None

    def full_robot_storages(self) -> list[str]:
        return list(self.decision.robot_storages(ROVER, empty=False))

    def grasp_of(self, body: str) -> tuple[str, str]:
        grasp, approach = self.decision.grasp_approaches(body)[0]
        return str(grasp), str(approach)

    def approach_of(self, storage: str) -> str:
        return str(self.decision.storage_approaches(storage)[0])

    def support_of(self, body: str) -> tuple[str | None, str | None]:
        storage, holder = self.decision.support_of(body)
        return storage, holder

    def picked(self, body: str) -> None:
        """The expected result of a grasp: ``body`` hangs below the effector, its storage is free."""
        self.decision.expect_placed(body, EFFECTOR)

    def placed(self, body: str, target: str) -> None:
        self.decision.expect_placed(body, target)

    def empty_storages(self, scene: str) -> list[str]:
        return list(self.decision.empty_storages(scene=scene))
